"""``regard experiment 01|02 --source ... --participant P07``: one live session, and
``--combine``: the results and figures of all recorded participants together.

``regard experiment 02 --source camera:0 --robot pepper:IP --aois aois.toml --participant P07
--out runs/exp02`` runs participant P07's session (:func:`regard.study.live.run_live_session`) and
writes ``runs/exp02/P07/``; ``regard experiment 02 --combine --out runs/exp02`` writes the table
and figures of every participant recorded there (from the sessions' recordings). Everything is
recorded in ``runs/exp02/P07/session-<UTC time>.mcap``. Ctrl-C and SIGTERM rest the robot and
close the recording; a robot connection lost for longer than ``--reconnect-window`` seconds ends
the session the same way, with an error that says so. With ``--ui`` the operator console shows
the same lines, each step's levels and whether it could be scored, and the camera image, and can
pause, stop, or stop the robot.
"""

from __future__ import annotations

import logging
import signal
import time
from pathlib import Path
from typing import Any

from rich.console import Console

from regard.cli.progress_view import TerminalProgress, UiOptions, linger, open_console
from regard.errors import ConfigError, RegardError

__all__ = ["combine", "live_session"]


def _protocol(name: str, phase_s: float | None, inactive_s: float | None,
              active_s: float | None) -> Any:  # fmt: skip
    from regard.study.protocols import Experiment01, Experiment02, get_protocol

    protocol = get_protocol(name)
    if protocol.name == "01" and phase_s is not None:
        return Experiment01(phase_s)
    if protocol.name == "02" and (inactive_s is not None or active_s is not None):
        return Experiment02(inactive_s or 60.0, active_s or 180.0)
    return protocol


def live_session(
    console: Console,
    *,
    name: str,
    source: str,
    robot: str,
    aois: Path | None,
    participant: str,
    policy: str,
    out: Path,
    settle: float,
    countdown: int,
    max_volume: int,
    phase_s: float | None = None,
    inactive_s: float | None = None,
    active_s: float | None = None,
    reconnect_window: float = 30.0,
    ui: UiOptions | None = None,
) -> list[Path]:
    """Run one participant's session live; returns the files written."""
    from regard.behavior.modulation.loading import load_policy
    from regard.engagement.aoi import load_aoi_map
    from regard.robots.base import make_robot
    from regard.robots.reconnect import ReconnectingRobot, ReconnectPolicy, RobotConnectionLost
    from regard.runtime.live import open_camera_participant
    from regard.runtime.live_recording import LiveParticipant, LiveRecorder, RecordingRobot
    from regard.runtime.online import CappedRobot, SafetyCaps
    from regard.runtime.operator import HaltableRobot, RunControl, RunStopped
    from regard.runtime.progress import MarkLog, ProgressHub, TellingParticipant
    from regard.study.live import participant_index, run_live_session

    logging.basicConfig(level=logging.WARNING)
    if aois is None:
        raise ConfigError(
            "a live experiment needs the participant's calibration: run `regard calibrate "
            "SOURCE --out aois.toml` first and pass --aois aois.toml"
        )
    participant_index(participant)
    protocol = _protocol(name, phase_s, inactive_s, active_s)
    aoi_map = load_aoi_map(aois)
    chosen = load_policy(policy)
    reconnect = ReconnectPolicy(window_s=reconnect_window)
    settings = {"protocol": protocol.name, "participant": participant, "source": source,
                "robot": robot, "aois": str(aois), "policy": policy, "settle_s": settle,
                "max_volume": max_volume, "reconnect_window_s": reconnect_window}  # fmt: skip
    live = LiveRecorder.open(out / participant, "session", "experiment", settings,
                             person=participant)  # fmt: skip
    console.print(f"recording {live.path}", highlight=False)

    def stop(signum: int, frame: Any) -> None:
        live.interrupt()  # as Ctrl-C, once the message being written is written

    with live:
        guard = ReconnectingRobot(make_robot(robot), reconnect, on_event=live.health)
        hardware = HaltableRobot(RecordingRobot(guard, live))
        state = hardware.connect()
        if not state.ok:
            raise RegardError(f"robot {robot}: {state.message}")
        previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
        person = None
        server = None
        control = RunControl(raise_on_stop=True)
        hub = ProgressHub()
        hub.subscribe(TerminalProgress(console))
        hub.subscribe(MarkLog(out / participant / "marks.csv"))
        try:
            capped = CappedRobot(hardware, SafetyCaps(max_volume=max_volume))
            camera = open_camera_participant(source, aoi_map, robot=capped)
            # the recorder outermost (the protocol records through it), each step told inside
            person = LiveParticipant(TellingParticipant(camera, hub), live, guard)
            is_live = source.split(":", 1)[0] in ("camera", "pepper-camera")
            if ui is not None:
                from regard.console.progress_feed import watch_participant

                control.on_resume = camera.resync
                hub.hold = control.hold
                server, feed = open_console(
                    console, hub, control, hardware, ui, procedure="experiment",
                    info={"source": source, "robot": robot, "policy": policy,
                          "participant": participant},
                )  # fmt: skip
                watch_participant(feed, hub, camera)

            def say(text: str) -> None:
                hub.emit("experiment.say", text=text)

            try:
                _, folder = run_live_session(
                    chosen, person, protocol, participant, out,
                    settle_s=settle, countdown_s=countdown, say=say,
                    wait=time.sleep if is_live else (lambda s: None), policy_name=policy,
                    live=live,
                )  # fmt: skip
            except RunStopped as exc:
                live.end("stop", False, str(exc))
                raise RegardError(
                    f"{exc}: participant {participant}'s session is incomplete"
                ) from exc
            hub.emit("experiment.end", folder=str(folder), steps=person.steps,
                     invalid_steps=person.invalid_steps)  # fmt: skip
            console.print(
                f"{person.invalid_steps} of {person.steps} steps invalid (person lost, camera "
                "stalled or robot connection down)"
            )
            return sorted(folder.iterdir())
        except RobotConnectionLost as exc:
            lost: RobotConnectionLost | None = exc
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            if person is not None:
                person.close()
            rested = hardware.rest()
            if server is not None:
                linger(server, control, ui.hold_s if ui is not None else 0.0)
        assert lost is not None and person is not None
        note = "robot rested" if rested.ok else f"robot not reachable ({rested.message})"
        raise RobotConnectionLost(
            f"{lost}: the session of {participant} ended after {person.steps} steps ({note}); "
            f"recording {live.path}"
        ) from lost


def combine(console: Console, *, name: str, out: Path) -> tuple[Any, list[Path]]:
    """The results and figures of every session recorded under ``out``."""
    from regard.study.figures import write_figures
    from regard.study.live import combine_sessions
    from regard.study.protocols import get_protocol

    results = combine_sessions(out, get_protocol(name))
    files = results.write(out)
    files += write_figures(results, out)
    return results, files
