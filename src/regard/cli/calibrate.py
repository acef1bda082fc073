"""``regard calibrate``: the guided AOI calibration of one person, and its check.

``regard calibrate camera:0 --aois robot_head,robot_body,screen --out aois.toml`` asks the person
to look at each target in turn (printed, and spoken by the robot with ``--robot pepper:IP``),
fits the AOIs, prints the held-out accuracy per target and writes the map; a calibration that is
too poor is refused (exit status 1) with the target and the reason, and nothing is written.
``regard calibrate --check aois.toml camera:0`` runs one round against a saved map. Every
prompt, the person's gaze and the per-target report are recorded next to the map, in
``aois-calibration-<UTC time>.mcap`` (:mod:`regard.runtime.live_recording`). With ``--ui`` the
operator console shows the same prompts, a countdown, the camera image, per-target progress
and the result or refusal, and can pause, stop, or stop the robot.
"""

from __future__ import annotations

import logging
import math
import signal
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from regard.cli.console import fail, print_error
from regard.errors import RegardError

__all__ = ["register"]


def _table(result: Any) -> Table:
    table = Table(title="held-out accuracy per AOI")
    for column in ("AOI", "samples", "seen", "accuracy °", "precision °", "assigned right", ""):
        table.add_column(column)
    for t in result.targets:
        acc = "-" if math.isnan(t.accuracy_deg) else f"{t.accuracy_deg:.1f}"
        prec = "-" if math.isnan(t.precision_deg) else f"{t.precision_deg:.1f}"
        verdict = "[red]fails[/red]" if t.problem else "ok"
        table.add_row(
            t.target, str(t.samples), f"{t.valid_share:.0%}", acc, prec,
            f"{t.share_correct:.0%}", verdict,
        )  # fmt: skip
    return table


def register(app: typer.Typer) -> None:
    """Add the ``calibrate`` command to ``app``."""

    @app.command("calibrate")
    def calibrate(
        source: Annotated[
            str,
            typer.Argument(help="camera:INDEX, video:PATH, images:DIR or pepper-camera:IP."),
        ],
        aois: Annotated[
            str, typer.Option(help="Targets, comma-separated, in the order they are visited.")
        ] = "robot_head,robot_body,screen",
        out: Annotated[Path, typer.Option(help="Where the fitted AOI map goes (TOML).")] = Path(
            "aois.toml"
        ),
        check: Annotated[
            Path | None, typer.Option(help="Check this saved map instead of fitting a new one.")
        ] = None,
        robot: Annotated[
            str | None, typer.Option(help="pepper:IP: the robot also speaks the prompts.")
        ] = None,
        settle: Annotated[float, typer.Option(help="Seconds discarded after each prompt.")] = 1.0,
        fixation: Annotated[float, typer.Option(help="Seconds of gaze per target.")] = 3.0,
        rounds: Annotated[int, typer.Option(help="Visits per target (1st fitted).")] = 2,
        max_accuracy: Annotated[
            float, typer.Option(help="Worst accepted held-out accuracy, degrees.")
        ] = 8.0,
        min_share: Annotated[
            float, typer.Option(help="Least share of held-out samples assigned right.")
        ] = 0.7,
        calibration: Annotated[
            Path | None, typer.Option(help="Camera intrinsics file (OpenCV YAML/JSON, TOML).")
        ] = None,
        hfov: Annotated[float, typer.Option(help="Horizontal field of view, degrees.")] = 60.0,
        fps: Annotated[float, typer.Option(help="Camera frame rate, Hz.")] = 15.0,
        ui: Annotated[
            bool, typer.Option("--ui", help="Show the prompts and progress in the web console.")
        ] = False,
        ui_host: Annotated[
            str, typer.Option(help="Console address; beyond 127.0.0.1 a token is required.")
        ] = "127.0.0.1",
        ui_port: Annotated[int, typer.Option(help="Console port (0: any free one).")] = 8765,
        ui_token: Annotated[str | None, typer.Option(help="Console token.")] = None,
        ui_hold: Annotated[
            float, typer.Option(help="Seconds the console stays open on the result.")
        ] = 0.0,
    ) -> None:
        """Calibrate a person's areas of interest (or --check a saved calibration).

        Example: ``regard calibrate camera:0 --aois robot_head,robot_body,screen --out aois.toml``
        (add ``--ui`` to follow it in the web console)
        """
        from regard.cli.progress_view import TerminalProgress, UiOptions, linger, open_console
        from regard.engagement.aoi import load_aoi_map, save_aoi_map
        from regard.robots.base import make_robot
        from regard.robots.reconnect import ReconnectingRobot
        from regard.runtime.calibration import (
            CalibrationProcedure,
            CalibrationRefused,
            check_calibration,
            run_calibration,
        )
        from regard.runtime.camera_stage import CameraSettings
        from regard.runtime.live import open_camera_participant
        from regard.runtime.live_recording import (
            CalibrationOutcome,
            LiveParticipant,
            LiveRecorder,
            RecordingRobot,
        )
        from regard.runtime.operator import HaltableRobot, RunControl, RunStopped
        from regard.runtime.progress import ProgressHub

        console = Console()
        logging.basicConfig(level=logging.ERROR)
        connected = None
        participant = None
        live = None
        guard = None
        server = None
        hub = ProgressHub()
        hub.subscribe(TerminalProgress(console))
        control = RunControl(raise_on_stop=True)

        def terminate(signum: int, frame: Any) -> None:
            if live is None:
                raise KeyboardInterrupt  # the robot rests in `finally`, as on Ctrl-C
            live.interrupt()  # the same, once the message being written is written

        previous = {s: signal.signal(s, terminate) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            saved = None if check is None else load_aoi_map(check)
            targets = (
                tuple(a.name for a in saved.aois)
                if saved is not None
                else tuple(t.strip() for t in aois.split(",") if t.strip())
            )
            procedure = CalibrationProcedure(
                targets=targets, settle_s=settle, fixation_s=fixation,
                rounds=1 if saved is not None else rounds,
                max_accuracy_deg=max_accuracy, min_share=min_share,
            )  # fmt: skip
            target_file = out if check is None else check
            live = LiveRecorder.open(
                target_file.parent, f"{target_file.stem}-calibration", "calibration",
                {"source": source, "targets": list(targets), "check": check is not None,
                 "robot": robot, "settle_s": settle, "fixation_s": fixation,
                 "rounds": procedure.rounds},
            )  # fmt: skip
            if robot is not None:
                guard = ReconnectingRobot(make_robot(robot), on_event=live.health)
                connected = HaltableRobot(RecordingRobot(guard, live))
                state = connected.connect()
                if not state.ok:
                    raise RegardError(f"robot {robot}: {state.message}")
            settings = CameraSettings(
                calibration=None if calibration is None else str(calibration), hfov_deg=hfov,
                emotion=False,
            )  # fmt: skip
            participant = LiveParticipant(
                open_camera_participant(
                    source, lambda yaw, pitch: None, settings=settings, fps=fps
                ),
                live,
                guard,
            )
            recording = live

            def say(text: str) -> None:  # printed by the terminal's view of the progress
                recording.prompt(text)

            def outcome(result: Any, message: str) -> None:
                recording.write("/calibration/result", recording.now, CalibrationOutcome(
                    recording.now, "fit" if saved is None else "check", not message, message,
                    result.targets, str(target_file)))  # fmt: skip

            if ui:
                from regard.console.progress_feed import watch_participant

                hub.hold = control.hold
                server, feed = open_console(
                    console, hub, control, connected,
                    UiOptions(ui_host, ui_port, ui_token, ui_hold), procedure="calibration",
                    info={"source": source, "robot": robot, "mode": "check" if saved else "fit"},
                )  # fmt: skip
                watch_participant(feed, hub, participant)
            try:
                if saved is not None:
                    result = check_calibration(
                        participant, saved, procedure, say=say, robot=connected, progress=hub
                    )
                else:
                    result = run_calibration(
                        participant, procedure, say=say, robot=connected, progress=hub
                    )
            except RunStopped as stopped:
                recording.end("stop", False, str(stopped))
                print_error(stopped)
                raise typer.Exit(1) from stopped
            except CalibrationRefused as refused:
                outcome(refused.result, str(refused))
                recording.end("refused", False, str(refused))
                if refused.result.targets:
                    console.print(_table(refused.result))
                print_error(refused)
                raise typer.Exit(1) from refused
            outcome(result, "")
            console.print(_table(result))
            if saved is None:
                save_aoi_map(result.aoi_map, out)
                console.print(f"calibration written to {out}")
            else:
                console.print(f"{check}: calibration holds")
        except RegardError as exc:
            if live is not None:
                live.end("error", False, str(exc))
            fail(exc)
        except KeyboardInterrupt:
            if live is not None:
                live.end("stop", False, "interrupted (Ctrl-C or SIGTERM)")
            raise
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            if participant is not None:
                participant.close()
            if connected is not None:
                connected.rest()
            if live is not None:
                live.end("done", True)
                live.close()
                console.print(f"recording {live.path}", highlight=False)
            if server is not None:
                linger(server, control, ui_hold)
