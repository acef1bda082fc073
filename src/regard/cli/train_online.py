"""``regard train --online``: personalise the policy with a real person behind a camera.

``regard train --online --source camera:0 --robot pepper:IP --aois aois.toml --start-from default
--minutes 10 --out runs/P07`` fine-tunes the shipped policy on the person in front of the camera
(:func:`regard.runtime.online.run_online`), printing score, goal and levels at every step.
Ctrl-C or SIGTERM ends the run after the current step, saves a checkpoint and rests the robot;
the same command with ``--resume`` continues. Volume and navigation are capped, and the session
ends after ``--minutes`` (at most ``--max-minutes``). Everything is recorded in
``OUT/online-<UTC time>.mcap`` (:mod:`regard.runtime.live_recording`). A lost robot connection is
retried for ``--reconnect-window`` seconds (:mod:`regard.robots.reconnect`), the steps meanwhile
invalid and not learned from; past it the run ends: policy and report saved, the robot rested if
it can be reached, the recording closed, and the command fails with the reason. With ``--ui``
the operator console shows
the same progress live (elapsed time, steps, score in its goal band, levels, rewards,
checkpoints) and can pause, stop, or stop the robot.
"""

from __future__ import annotations

import json
import logging
import signal
from pathlib import Path
from typing import Any

from rich.console import Console

from regard.cli.progress_view import TerminalProgress, UiOptions, linger, open_console
from regard.errors import ConfigError, RegardError

__all__ = ["train_online"]


def train_online(
    console: Console,
    *,
    source: str,
    robot: str,
    aois: Path | None,
    start_from: str,
    minutes: float,
    out: Path,
    resume: bool,
    max_volume: int,
    max_minutes: float,
    config_path: Path | None,
    reconnect_window: float = 30.0,
    ui: UiOptions | None = None,
) -> Any:
    """Run the online session; returns the :class:`regard.runtime.online.OnlineResult`."""
    from regard.behavior.modulation.loading import load_policy
    from regard.behavior.modulation.training import load_train_config
    from regard.engagement.aoi import load_aoi_map
    from regard.robots.base import make_robot
    from regard.robots.reconnect import ReconnectingRobot, ReconnectPolicy, RobotConnectionLost
    from regard.runtime.live import open_camera_participant
    from regard.runtime.live_recording import LiveParticipant, LiveRecorder, RecordingRobot
    from regard.runtime.online import CappedRobot, OnlineConfig, SafetyCaps, run_online
    from regard.runtime.operator import HaltableRobot, RunControl
    from regard.runtime.progress import MarkLog, ProgressHub

    logging.basicConfig(level=logging.WARNING)
    if aois is None:
        raise ConfigError(
            "--online needs the person's calibration: run `regard calibrate SOURCE --out "
            "aois.toml` first and pass --aois aois.toml"
        )
    aoi_map = load_aoi_map(aois)
    caps = SafetyCaps(max_volume=max_volume, max_minutes=max_minutes)
    config = OnlineConfig(minutes=minutes, caps=caps)
    reconnect = ReconnectPolicy(window_s=reconnect_window)
    policy = load_policy(start_from)
    train_config = load_train_config(config_path)
    settings = {"source": source, "robot": robot, "aois": str(aois), "start_from": start_from,
                "minutes": minutes, "resume": resume, "max_volume": max_volume,
                "max_minutes": max_minutes, "reconnect_window_s": reconnect_window}  # fmt: skip
    live = LiveRecorder.open(out, "online", "online", settings)
    console.print(f"recording {live.path}", highlight=False)
    with live:
        guard = ReconnectingRobot(make_robot(robot), reconnect, on_event=live.health)
        hardware = RecordingRobot(guard, live)
        connected = hardware.connect()
        if not connected.ok:
            raise RegardError(f"robot {robot}: {connected.message}")
        halting = HaltableRobot(hardware)
        capped = CappedRobot(halting, config.caps)
        stopping: list[str] = []
        control = RunControl()

        def request_stop(signum: int, frame: Any) -> None:
            if stopping:
                live.interrupt()
                return
            stopping.append(signal.Signals(signum).name)
            control.stop()  # a paused run ends too
            console.print("[yellow]stopping after this step (again to abort)...[/yellow]")

        previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
        participant = None
        server = None
        hub = ProgressHub()
        hub.subscribe(TerminalProgress(console))
        hub.subscribe(MarkLog(out / "marks.csv"))
        try:
            participant = LiveParticipant(
                open_camera_participant(source, aoi_map, robot=capped), live, guard
            )
            control.on_resume = getattr(participant, "resync", None)
            if ui is not None:
                from regard.console.progress_feed import watch_participant

                hub.hold = control.hold
                server, feed = open_console(
                    console, hub, control, halting, ui, procedure="online",
                    info={"source": source, "robot": robot, "policy": start_from},
                )  # fmt: skip
                watch_participant(feed, hub, participant)

            def record(row: dict[str, Any]) -> None:
                live.online_step(row, train_config.reward_scale)

            result: Any = run_online(
                policy, participant, out, config, train_config=train_config, resume=resume,
                stop=lambda: bool(stopping) or control.stopping or guard.gave_up,
                on_step=record, progress=hub,
            )  # fmt: skip
        except RobotConnectionLost:
            # given up inside an episode's reset (its warm-up): no policy written, the
            # checkpoint is (run_online saves it on the way out)
            result = None
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            if participant is not None:
                participant.close()
            rested = hardware.rest()
            if stopping:
                live.event(f"{stopping[0]}: stopped after the step", "signal")
            if server is not None:
                linger(server, control, ui.hold_s if ui is not None else 0.0)
        if guard.gave_up or result is None:
            report_path = out / "report.json"
            report = {} if result is None else json.loads(report_path.read_text(encoding="utf-8"))
            steps = participant.steps if result is None and participant is not None else None
            report.update(stopped_by="robot", reason=guard.reason, recording=str(live.path),
                          robot_rested=rested.ok)  # fmt: skip
            if result is None:
                report["camera_steps"] = steps
            report_path.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
            rest_note = "robot rested" if rested.ok else f"robot not reachable ({rested.message})"
            done = "" if result is None else f" after {result.steps} steps"
            policy_note = "" if result is None else f"policy {result.policy_path}, "
            raise RobotConnectionLost(
                f"{guard.reason}: the session ended{done} ({rest_note}); {policy_note}"
                f"report {report_path}, recording {live.path}"
            )
        live.end(result.stopped_by, True, stopping[0] if stopping else "")
        report = json.loads(result.report_path.read_text(encoding="utf-8"))
        report["recording"] = str(live.path)
        result.report_path.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
        return result
