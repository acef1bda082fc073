"""Online personalisation on a video of a person: steps, invalid steps, caps, stop and resume."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from regard.runtime.online import CappedRobot, OnlineConfig, SafetyCaps
from regard.types import BehaviorLevels

needs_camera = pytest.mark.skipif(
    not all(
        importlib.util.find_spec(m)
        for m in ("cv2", "mediapipe", "skimage", "norfair", "stable_baselines3")
    ),
    reason="needs the camera and rl extras",
)
FPS = 5.0


def test_capped_robot_clips_volume_and_navigation() -> None:
    from regard.robots.simulated import SimulatedRobot

    robot = SimulatedRobot()
    capped = CappedRobot(robot, SafetyCaps(max_volume=4, max_navigation=1))
    capped.apply_behavior(BehaviorLevels(head=2, navigation=3, gesture=5, volume=9))
    assert robot.state().behavior == BehaviorLevels(head=2, navigation=1, gesture=5, volume=4)
    assert capped.clipped == 1
    capped.apply_behavior(BehaviorLevels(head=1, navigation=0, gesture=0, volume=2))
    assert capped.clipped == 1


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        pytest.param({"minutes": 40.0}, "above the cap of 30.0 minutes", id="over-cap"),
        pytest.param({"minutes": 0.0}, "minutes=0.0 must be > 0", id="zero"),
    ],
)
def test_config_rejects(kwargs: dict[str, float], message: str) -> None:
    from regard.errors import ConfigError

    with pytest.raises(ConfigError, match=message):
        OnlineConfig(**kwargs)  # type: ignore[arg-type]


def _video(path: Path, seconds: float, blank: tuple[float, float] | None = None) -> Path:
    import cv2

    from regard.perception.synthetic import Placement, astronaut_bgr, photo_frame

    face = photo_frame(astronaut_bgr(), [Placement(320, 240, 0.9)])
    empty = np.full((480, 640, 3), 90, np.uint8)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (640, 480))
    for i in range(int(seconds * FPS)):
        t = i / FPS
        writer.write(empty if blank and blank[0] <= t < blank[1] else face)
    writer.release()
    return path


def _short_episodes() -> object:
    import dataclasses

    from regard.behavior.modulation.training import load_train_config

    return dataclasses.replace(load_train_config(), episode_steps=5, eval_settle_steps=2)


def _participant(path: Path, robot: object) -> object:
    from regard.engagement.aoi import AOI, AOIMap
    from regard.runtime.live import open_camera_participant

    # the picture's gaze is within a few degrees of the camera axis
    aois = AOIMap((AOI("robot_head", 0.0, math.radians(4.0), 0.2, 0.2),))
    return open_camera_participant(f"video:{path}", aois, robot=robot)  # type: ignore[arg-type]


@pytest.mark.slow
@needs_camera
def test_online_run_skips_invalid_steps_and_writes_its_files(tmp_path: Path) -> None:
    from regard.behavior.modulation.loading import load_policy
    from regard.robots.simulated import SimulatedRobot
    from regard.runtime.online import run_online

    video = _video(tmp_path / "p.avi", 60.0, blank=(12.0, 20.0))
    robot = CappedRobot(SimulatedRobot(), SafetyCaps(max_volume=3))
    participant = _participant(video, robot)
    rows: list[dict[str, object]] = []
    result = run_online(
        load_policy("default"), participant, tmp_path / "run",
        OnlineConfig(minutes=0.5, learning_starts=5), on_step=rows.append,
        train_config=_short_episodes(),
    )  # fmt: skip
    participant.close()  # type: ignore[attr-defined]
    assert result.stopped_by == "minutes"
    assert result.steps == 10 and len(rows) == 10
    assert result.skipped >= 1 and result.valid_steps == result.steps - result.skipped
    report = json.loads(result.report_path.read_text())
    assert report["replay_buffer_skipped"] == result.skipped
    assert robot.state().behavior.volume <= 3
    with (tmp_path / "run" / "steps.csv").open() as handle:
        logged = list(csv.DictReader(handle))
    assert [r["valid"] for r in logged].count("False") == result.skipped
    assert result.policy_path.is_file()
    saved = {f.name for f in (tmp_path / "run" / "checkpoint").iterdir()}
    assert {"arrays.npz", "state.json"} <= saved  # data only: no pickle to run on resume
    assert not saved & {"model.zip", "replay_buffer.pkl"}


@pytest.mark.slow
@needs_camera
def test_stop_saves_and_resume_continues(tmp_path: Path) -> None:
    from regard.behavior.modulation.loading import load_policy
    from regard.robots.simulated import SimulatedRobot
    from regard.runtime.online import run_online

    video = _video(tmp_path / "p.avi", 60.0)
    first = _participant(video, SimulatedRobot())
    steps = [0]

    def stop() -> bool:
        steps[0] += 1
        return steps[0] >= 3

    config = OnlineConfig(minutes=0.5, learning_starts=5)
    short = _short_episodes()
    paused = run_online(
        load_policy("default"), first, tmp_path / "run", config, stop=stop, train_config=short
    )
    first.close()  # type: ignore[attr-defined]
    assert paused.stopped_by == "stop" and paused.steps == 3
    second = _participant(video, SimulatedRobot())
    done = run_online(
        load_policy("default"), second, tmp_path / "run", config, resume=True, train_config=short
    )
    second.close()  # type: ignore[attr-defined]
    assert done.stopped_by == "minutes" and done.steps == 10
    with (tmp_path / "run" / "steps.csv").open() as handle:
        assert [int(r["step"]) for r in csv.DictReader(handle)] == list(range(1, 11))


@pytest.mark.slow
@needs_camera
def test_cli_online(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from regard.cli.main import build_app
    from regard.engagement.aoi import AOI, AOIMap, save_aoi_map

    video = _video(tmp_path / "p.avi", 30.0)
    aois = save_aoi_map(
        AOIMap((AOI("robot_head", 0.0, math.radians(4.0), 0.2, 0.2),)), tmp_path / "aois.toml"
    )
    result = CliRunner().invoke(
        build_app(),
        ["train", "--online", "--source", f"video:{video}", "--robot", "sim", "--aois", str(aois),
         "--minutes", "0.2", "--out", str(tmp_path / "run")],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "step    1" in result.output and "levels h" in result.output
    assert (tmp_path / "run" / "report.json").is_file()


@pytest.mark.slow
@needs_camera
def test_ctrl_c_ends_after_the_step_and_restores_the_handler(tmp_path: Path) -> None:
    import signal

    from rich.console import Console

    from regard.cli.train_online import train_online
    from regard.engagement.aoi import AOI, AOIMap, save_aoi_map

    class Interrupting(Console):
        """A console that presses Ctrl-C when step 2 is shown."""

        def print(self, *objects: object, **kwargs: object) -> None:  # type: ignore[override]
            super().print(*objects, **kwargs)  # type: ignore[arg-type]
            if any("step    2" in str(o) for o in objects):
                signal.raise_signal(signal.SIGINT)

    video = _video(tmp_path / "p.avi", 60.0)
    aois = save_aoi_map(
        AOIMap((AOI("robot_head", 0.0, math.radians(4.0), 0.2, 0.2),)), tmp_path / "aois.toml"
    )
    before = signal.getsignal(signal.SIGINT)
    outcome = train_online(
        Interrupting(), source=f"video:{video}", robot="sim", aois=aois, start_from="default",
        minutes=0.5, out=tmp_path / "run", resume=False, max_volume=6, max_minutes=30.0,
        config_path=None,
    )  # fmt: skip
    assert outcome.stopped_by == "stop" and outcome.steps == 2
    assert signal.getsignal(signal.SIGINT) is before
    assert (tmp_path / "run" / "checkpoint" / "state.json").is_file()
    from regard.runtime.recorder import read_recording

    (path,) = (tmp_path / "run").glob("online-*.mcap")
    recording = read_recording(path)
    assert recording.complete
    assert recording.of("/live/end")[0].data["message"] == "SIGINT"
    assert recording.of("/robot/command")[-1].data["command"] == "rest"  # the robot rested
