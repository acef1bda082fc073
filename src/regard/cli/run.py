"""``regard run / demo / replay / export``: whole sessions."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from regard.cli.console import (
    check_output_dir,
    err_console,
    escape,
    fail,
    out_console,
    print_error,
)
from regard.cli.session_summary import (
    exit_unless_healthy,
    print_routes,
    print_summary,
    recorded_routes,
)
from regard.errors import RegardError

if TYPE_CHECKING:
    from regard.runtime.config import SessionConfig

DEMO_GOALS = ((0.0, "low"), (60.0, "medium"), (120.0, "high"))
"""The demo's goal schedule: a minute each of low, medium and high engagement."""


def _parse_goals(entries: list[str]) -> tuple[tuple[float, str], ...]:
    goals = []
    for entry in entries:
        start, sep, goal = entry.partition(":")
        try:
            if not sep:
                raise ValueError(entry)
            goals.append((float(start), goal))
        except ValueError:
            raise typer.BadParameter(
                f"{entry!r} is not START:GOAL (seconds:low|medium|high), e.g. 60:high",
                param_hint="--goal",
            ) from None
    return tuple(goals)


def _parse_outages(entries: list[str]) -> tuple[tuple[float, float], ...]:
    outages = []
    for entry in entries:
        try:
            start, end = (float(v) for v in entry.split(":"))
        except ValueError:
            raise typer.BadParameter(
                f"{entry!r} is not START:END in seconds, e.g. 30:32", param_hint="--outage"
            ) from None
        outages.append((start, end))
    return tuple(outages)


_DEMO_LEGEND = """\
[bold]what happened[/bold]
 000  a goal-conditioned policy moved the robot's head, base, gestures and voice
      to drive a seated participant's gaze engagement (DGEI 2.0) to low, medium,
      then high
 001  the attention engine scored everyone walking by; the selection machine
      read, glanced, engaged, and acknowledged familiar guests
 002  the engagement HMM tracked who wanted to interact (look, face, actions);
      the dialogue greeted each at their point of engagement, answered, closed
      the topic before eye-contact anxiety and said goodbye (one voice: the
      policy's volume ladder is muted while a conversation is held)"""


def _demo_policy(console: Console, name: str) -> str:
    """``name``, or the heuristic when the shipped default policy is not installed."""
    if name != "default":
        return name
    from regard.behavior.modulation.loading import load_policy

    try:
        load_policy("default")
    except RegardError as exc:
        err_console().print(
            f"[yellow]the shipped default policy cannot be loaded ({escape(exc)}); "
            "the demo uses the rule-based heuristic instead[/yellow]"
        )
        return "heuristic"
    return name


def _export_bag(console: Console, session: Path, target: Path) -> None:
    from regard.runtime.ros2bag import export_ros2bag

    try:
        result = export_ros2bag(session, target)
    except RegardError as exc:
        fail(exc)
    for topic, count in sorted(result.messages.items()):
        console.print(f"{topic:>40} {count:>7} messages")
    if result.skipped:
        skipped = ", ".join(f"{t} ({n})" for t, n in sorted(result.skipped.items()))
        console.print(f"no ROS form, left out: {skipped}")
    console.print(f"ROS 2 bag: {result.path}")


def _with_zenoh(
    cfg: SessionConfig,
    listen: list[str] | None,
    connect: list[str] | None,
    config_file: Path | None,
    node: str | None,
) -> SessionConfig:
    """``cfg`` with the command line's Zenoh endpoints over the session file's."""
    import dataclasses

    changes: dict[str, Any] = {}
    if listen:
        changes["listen"] = tuple(listen)
    if connect:
        changes["connect"] = tuple(connect)
    if config_file is not None:
        changes["config_file"] = str(config_file)
    if node is not None:
        changes["node_name"] = node
    if not changes:
        return cfg
    return cfg.replace(zenoh=dataclasses.replace(cfg.zenoh, **changes))


def _console_relay(session: Any) -> Any:
    """With ``--publish zenoh``, what a console on another machine needs (``regard ui
    --zenoh-connect``), sent beside the session's streams."""
    if session.config.publish != "zenoh" or session.transport is None:
        return None
    from regard.console.relay import ConsoleRelay

    node = session.config.zenoh.node_name
    return ConsoleRelay(session, session.transport, node=node).start()


def register(app: typer.Typer) -> None:
    """Add this module's commands to ``app``."""

    @app.command("run")
    def run(
        config: Annotated[
            Path | None,
            typer.Option(
                "--config",
                "-c",
                help="Session TOML file: a \\[session] table (SessionConfig) and optionally a "
                "\\[dialogue] table (DialogueConfig: domain, min_gap_s, volume, ...).",
            ),
        ] = None,
        source: Annotated[
            str | None,
            typer.Option(
                help="sim:seated (default), sim:reading, sim:shop, sim:crowd, a .mcap file, or "
                "a camera: camera:INDEX, video:PATH, images:DIR, or zenoh (the people another "
                "process publishes)."
            ),
        ] = None,
        robot: Annotated[
            str | None, typer.Option(help="sim (default), sim:bust, pepper:IP or pepper:URL.")
        ] = None,
        duration: Annotated[float | None, typer.Option(help="Session time, seconds.")] = None,
        seed: Annotated[int | None, typer.Option(help="Seed of every random draw.")] = None,
        clock: Annotated[
            str | None,
            typer.Option(help="simulated (as fast as possible, default) or wall (real time)."),
        ] = None,
        speed: Annotated[
            float | None, typer.Option(help="Wall-clock speed-up (with --clock wall).")
        ] = None,
        policy: Annotated[
            str | None, typer.Option(help="default, heuristic, random, or a policy .npz file.")
        ] = None,
        goal: Annotated[
            list[str] | None,
            typer.Option(help="Goal schedule entry START:GOAL (repeat), e.g. --goal 60:high."),
        ] = None,
        participants: Annotated[
            int | None, typer.Option(help="Number of simulated seated participants.")
        ] = None,
        outage: Annotated[
            list[str] | None,
            typer.Option(help="Inject a source outage START:END, seconds (repeat)."),
        ] = None,
        out: Annotated[
            Path | None, typer.Option(help="Folder of the recording (default ./runs).")
        ] = None,
        dialogue: Annotated[
            bool | None,
            typer.Option(
                "--dialogue/--no-dialogue",
                help="Run 002's conversation (comfort, intention, dialogue manager) on the "
                "people of a scene source; on by default, no effect on sim:seated.",
            ),
        ] = None,
        no_record: Annotated[
            bool, typer.Option("--no-record", help="Do not write a recording.")
        ] = False,
        calibration: Annotated[
            Path | None,
            typer.Option(help="Camera intrinsics (OpenCV YAML/JSON or TOML) of a camera source."),
        ] = None,
        hfov: Annotated[
            float, typer.Option(help="Horizontal field of view of an uncalibrated camera, deg.")
        ] = 60.0,
        bodies: Annotated[
            bool, typer.Option("--bodies", help="Fit bodies (skeletons, action cues) per person.")
        ] = False,
        save_frames: Annotated[
            Path | None,
            typer.Option(help="Write the camera frames to this folder (off: frames are dropped)."),
        ] = None,
        voice: Annotated[
            str | None,
            typer.Option(
                help="Who says the robot's lines aloud: robot (its own voice, default), pepper, "
                "espeak[:VOICE] (espeak-ng on this machine) or silent (logged and recorded).",
            ),
        ] = None,
        publish: Annotated[
            str | None,
            typer.Option(
                help="none (default) or zenoh: also send the session's streams on Zenoh "
                "(REP-155 /humans/... topics and /regard/...), and serve a console on another "
                "machine (regard ui --zenoh-connect)."
            ),
        ] = None,
        zenoh_listen: Annotated[
            list[str] | None,
            typer.Option(
                help="Zenoh endpoint to listen on (repeat), e.g. tcp/127.0.0.1:7447 "
                "(default: loopback, any port)."
            ),
        ] = None,
        zenoh_connect: Annotated[
            list[str] | None,
            typer.Option(help="Zenoh endpoint of a peer or router to connect to (repeat)."),
        ] = None,
        zenoh_config: Annotated[
            Path | None,
            typer.Option(
                help="A Zenoh JSON5 configuration file (router, TLS, access control); it "
                "replaces the loopback defaults."
            ),
        ] = None,
        node: Annotated[
            str | None,
            typer.Option(help="ROS node name on Zenoh; also this robot's name in the guestbase."),
        ] = None,
        share_guestbase: Annotated[
            bool | None,
            typer.Option(
                "--share-guestbase/--no-share-guestbase",
                help="Share the people this robot meets with the other robots on Zenoh.",
            ),
        ] = None,
        guide: Annotated[
            bool | None,
            typer.Option(
                "--guide/--no-guide",
                help="Lead the way on the site map when the dialogue answers a where-is "
                "request (on by default; the person's following is checked).",
            ),
        ] = None,
        listen: Annotated[
            str | None,
            typer.Option(
                help="Listen to mic (wall clock) or a .wav file: voice activity holds the robot's "
                "lines; with --vosk-model the words are answered too.",
            ),
        ] = None,
        vosk_model: Annotated[
            Path | None, typer.Option(help="The unzipped Vosk model folder for --listen.")
        ] = None,
        verbose: Annotated[
            bool, typer.Option("--verbose", "-v", help="Log the stages' warnings.")
        ] = False,
        ui: Annotated[
            bool,
            typer.Option(
                "--ui",
                help="Serve the operator console (a live web page) while the session runs; "
                "the clock defaults to wall. --robot browser implies it.",
            ),
        ] = False,
        ui_host: Annotated[
            str,
            typer.Option(
                help="Address the console listens on; beyond 127.0.0.1 a token is required."
            ),
        ] = "127.0.0.1",
        ui_port: Annotated[int, typer.Option(help="Console port (0: any free one).")] = 8765,
        ui_token: Annotated[
            str | None,
            typer.Option(help="Console token (made up and printed when --ui-host needs one)."),
        ] = None,
    ) -> None:
        """Run a session: perception -> engagement -> attention -> behaviour -> robot.

        Every stream is recorded to an MCAP file (Foxglove opens it). Ctrl-C or SIGTERM stop
        cleanly: the robot goes to rest and the recording is closed.
        """
        from regard.runtime.camera_stage import CameraSettings
        from regard.runtime.config import load_session_config
        from regard.runtime.session import Session

        console = out_console()
        logging.basicConfig(level=logging.INFO if verbose else logging.ERROR)
        try:
            cfg = load_session_config(config).replace(
                source=source,
                robot=robot,
                duration_s=duration,
                seed=seed,
                clock=clock,
                speed=speed,
                policy=policy,
                participants=participants,
                goals=_parse_goals(goal) if goal else None,
                outages=_parse_outages(outage) if outage else None,
                out_dir=None if out is None else str(out),
                record=False if no_record else None,
                dialogue=dialogue,
                voice=voice,
                publish=publish,
                share_guestbase=share_guestbase,
                listen=listen,
                vosk_model=None if vosk_model is None else str(vosk_model),
                guide=guide,
            )
            cfg = _with_zenoh(cfg, zenoh_listen, zenoh_connect, zenoh_config, node)
            camera = CameraSettings(
                calibration=None if calibration is None else str(calibration),
                hfov_deg=hfov,
                bodies=bodies,
                save_frames=None if save_frames is None else str(save_frames),
            )
            ui = ui or cfg.robot.partition(":")[0] == "browser"
            if ui and clock is None and config is None:
                cfg = cfg.replace(clock="wall")
            if cfg.record:
                check_output_dir(Path(cfg.out_dir), "recording folder")
            session = Session(cfg, camera=camera)
            server = None
            relay = _console_relay(session)
            if ui:
                from regard.console.launch import serve_session

                try:
                    server = serve_session(session, host=ui_host, port=ui_port, token=ui_token)
                except RegardError:
                    session.close()
                    raise
                console.print(f"console: {server.url}", markup=False, soft_wrap=True)
            try:
                summary = session.run()
            finally:
                if server is not None:
                    server.stop()
                if relay is not None:
                    relay.close()
        except RegardError as exc:
            fail(exc)
        print_summary(console, summary)
        exit_unless_healthy(summary)

    @app.command("demo")
    def demo(
        out: Annotated[Path, typer.Option(help="Folder of the recording and the report.")] = Path(
            "runs"
        ),
        duration: Annotated[
            float, typer.Option(help="Session time, seconds (a third per goal).")
        ] = 180.0,
        seed: Annotated[int, typer.Option(help="Seed of the simulated world.")] = 0,
        policy: Annotated[str, typer.Option(help="The modulation policy.")] = "default",
    ) -> None:
        """The whole system in a few seconds: simulated world, robot, report.

        A seated participant's engagement is driven to low, then medium, then high by the
        shipped goal-conditioned policy (000), while passers-by and a familiar guest walk past
        and catch the robot's attention (001) and each person's engagement is tracked (002).
        """
        from regard.runtime.config import SessionConfig
        from regard.runtime.session import Session
        from regard.study.report import write_report

        console = out_console()
        logging.basicConfig(level=logging.ERROR)
        scale = duration / 180.0
        goals = tuple((start * scale, goal) for start, goal in DEMO_GOALS)
        try:
            check_output_dir(out, "demo folder")
            policy = _demo_policy(console, policy)
            cfg = SessionConfig(
                source="sim:reading",
                duration_s=duration,
                seed=seed,
                policy=policy,
                goals=goals,
                out_dir=str(out),
            )
            console.print(
                f"[bold]regard demo[/bold]: {duration:.0f} s of a simulated reading scene "
                f"(policy {escape(repr(policy))}, seed {seed})"
            )
            summary = Session(cfg).run()
            assert summary.recording is not None
            report = write_report(summary.recording, summary=summary)
            console.print(_DEMO_LEGEND)
        except RegardError as exc:
            fail(exc)
        print_summary(console, summary, report)

    @app.command("replay")
    def replay(
        session: Annotated[Path, typer.Argument(help="A recording (.mcap) written by regard.")],
    ) -> None:
        """Re-run engagement, attention and dialogue on a recording's inputs; check the outputs
        match (DGEI; 002's HMM, comfort, intention and dialogue; 001's attention, selection)."""
        from regard.runtime.replay import replay_recording

        console = out_console()
        try:
            result = replay_recording(session)
        except RegardError as exc:
            fail(exc)
        table = Table(title=f"replay of {escape(session)}")
        for column in ("topic", "recorded", "replayed"):
            table.add_column(column, justify="right" if column != "topic" else "left")
        for topic, (recorded, replayed) in result.compared.items():
            table.add_row(topic, str(recorded), str(replayed))
        console.print(table)
        errors = err_console()
        for span in result.damaged:
            errors.print(f"[yellow]damaged recording: {escape(span.describe())}", highlight=False)
        if result.damaged:
            errors.print("[yellow]compared the outputs before the first damage only")
        elif not result.complete:
            console.print("[yellow]the recording ends early (crash?): compared its prefix[/yellow]")
        if result.invalid:
            errors.print(f"[yellow]{result.invalid} malformed input messages skipped")
        for line in result.mismatches:
            console.print(f"[red]mismatch[/red] {escape(line)}")
        routes = recorded_routes(session)
        if routes:
            print_routes(console, routes)
        if not result.equal:
            raise typer.Exit(1)
        if not result.checked_all:
            print_error("not every recorded output could be checked (see above)")
            raise typer.Exit(1)
        console.print("[green]replay reproduces the recorded outputs exactly[/green]")

    @app.command("report")
    def report(
        session: Annotated[Path, typer.Argument(help="A recording (.mcap) written by regard.")],
        out: Annotated[
            Path | None, typer.Option(help="The HTML file (default: SESSION.html).")
        ] = None,
    ) -> None:
        """Write the HTML report of a recording (each stage's plot, the conversation, the
        guided trips on the site map) and print the guided trips."""
        from regard.study.report import write_report

        console = out_console()
        try:
            page = write_report(session, out)
        except RegardError as exc:
            fail(exc)
        routes = recorded_routes(session)
        if routes:
            print_routes(console, routes)
        console.print(f"report: {escape(page)}", highlight=False)

    @app.command("export")
    def export(
        session: Annotated[Path, typer.Argument(help="A recording (.mcap) written by regard.")],
        to: Annotated[
            str, typer.Option("--to", help="csv, parquet or ros2bag (ROS 2 bag, MCAP storage).")
        ] = "csv",
        out: Annotated[
            Path | None,
            typer.Option(help="Output folder (default: SESSION-csv/ next to the recording)."),
        ] = None,
    ) -> None:
        """Export every topic of a recording to a table (one file per topic), or the whole
        session as a ROS 2 bag (--to ros2bag: REP-155 and /regard/ topics in CDR)."""
        from regard.runtime.export import export_recording

        console = out_console()
        target = out if out is not None else session.with_name(f"{session.stem}-{to}")
        if to == "ros2bag":
            _export_bag(console, session, target)
            return
        status: dict[str, object] = {}
        try:
            check_output_dir(target, "export folder")
            written = export_recording(session, target, to=to, status=status)  # type: ignore[arg-type]
        except RegardError as exc:
            fail(exc)
        for topic, path in written.items():
            console.print(f"{escape(topic):>18} -> {escape(path)}", highlight=False)
        damaged = list(status.get("damaged") or [])  # type: ignore[call-overload]
        for span in damaged:
            print_error(f"{session}: {span.describe()}; exported every readable message")
        if damaged:
            raise typer.Exit(1)
