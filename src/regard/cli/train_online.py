"""``regard train --online``: personalise the policy with a real person behind a camera.

``regard train --online --source camera:0 --robot pepper:IP --aois aois.toml --start-from default
--minutes 10 --out runs/P07`` fine-tunes the shipped policy on the person in front of the camera
(:func:`regard.runtime.online.run_online`), printing score, goal and levels at every step.
Ctrl-C or SIGTERM ends the run after the current step, saves a checkpoint and rests the robot;
the same command with ``--resume`` continues. Volume and navigation are capped, and the session
ends after ``--minutes`` (at most ``--max-minutes``). With ``--ui`` the operator console shows
the same progress live (elapsed time, steps, score in its goal band, levels, rewards,
checkpoints) and can pause, stop, or stop the robot.
"""

from __future__ import annotations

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
    ui: UiOptions | None = None,
) -> Any:
    """Run the online session; returns the :class:`regard.runtime.online.OnlineResult`."""
    from regard.behavior.modulation.loading import load_policy
    from regard.behavior.modulation.training import load_train_config
    from regard.engagement.aoi import load_aoi_map
    from regard.robots.base import make_robot
    from regard.runtime.live import open_camera_participant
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
    policy = load_policy(start_from)
    hardware = make_robot(robot)
    connected = hardware.connect()
    if not connected.ok:
        raise RegardError(f"robot {robot}: {connected.message}")
    halting = HaltableRobot(hardware)
    capped = CappedRobot(halting, config.caps)
    stopping = [False]
    control = RunControl()

    def request_stop(signum: int, frame: Any) -> None:
        if stopping[0]:
            raise KeyboardInterrupt
        stopping[0] = True
        control.stop()  # a paused run ends too
        console.print("[yellow]stopping after this step (again to abort)...[/yellow]")

    previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    participant = None
    server = None
    hub = ProgressHub()
    hub.subscribe(TerminalProgress(console))
    hub.subscribe(MarkLog(out / "marks.csv"))
    try:
        participant = open_camera_participant(source, aoi_map, robot=capped)
        control.on_resume = getattr(participant, "resync", None)
        if ui is not None:
            from regard.console.progress_feed import watch_participant

            hub.hold = control.hold
            server, feed = open_console(
                console, hub, control, halting, ui, procedure="online",
                info={"source": source, "robot": robot, "policy": start_from},
            )  # fmt: skip
            watch_participant(feed, hub, participant)
        return run_online(
            policy, participant, out, config, train_config=load_train_config(config_path),
            resume=resume, stop=lambda: stopping[0] or control.stopping, progress=hub,
        )  # fmt: skip
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if participant is not None:
            participant.close()
        hardware.rest()
        if server is not None:
            linger(server, control, ui.hold_s if ui is not None else 0.0)
