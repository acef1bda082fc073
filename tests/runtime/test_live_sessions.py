"""Live commands on a video of a person and a Pepper over qi (stand-in NAOqi on loopback):
everything recorded, a lost robot reconnected or the session ended cleanly, signals."""

from __future__ import annotations

import importlib.util
import io
import json
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from regard.runtime.recorder import read_recording

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not all(
            importlib.util.find_spec(m)
            for m in ("cv2", "mediapipe", "skimage", "norfair", "stable_baselines3", "qi")
        ),
        reason="needs the camera, rl and pepper extras",
    ),
]
FPS = 5.0


def _video(path: Path, seconds: float) -> Path:
    import cv2

    from regard.perception.synthetic import Placement, astronaut_bgr, photo_frame

    face = photo_frame(astronaut_bgr(), [Placement(320, 240, 0.9)])
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (640, 480))
    for _ in range(int(seconds * FPS)):
        writer.write(face)
    writer.release()
    return path


def _aois(path: Path) -> Path:
    from regard.engagement.aoi import AOI, AOIMap, save_aoi_map

    # the picture's gaze is within a few degrees of the camera axis
    return save_aoi_map(AOIMap((AOI("robot_head", 0.0, math.radians(4.0), 0.2, 0.2),)), path)


@pytest.fixture
def naoqi() -> Iterator[object]:
    from regard.robots.naoqi_standin import StandInNaoqi

    server = StandInNaoqi()
    server.start()
    yield server
    server.close()


class Restarts:
    """Starts the stand-in NAOqi again on the first one's address, once per call (an action
    for :func:`after_step`); the servers started are closed when the test ends."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.servers: list[Any] = []

    def __call__(self) -> None:
        from regard.robots.naoqi_standin import StandInNaoqi

        server = StandInNaoqi(listen=self.url)
        server.start()
        self.servers.append(server)


@pytest.fixture
def restarts(naoqi: object) -> Iterator[Restarts]:
    restarter = Restarts(naoqi.url)  # type: ignore[attr-defined]
    yield restarter
    for server in restarter.servers:
        server.close()


@pytest.fixture
def after_step(monkeypatch: pytest.MonkeyPatch) -> Callable[[dict[int, Callable[[], None]]], None]:
    """Run ``actions[n]`` right after the n-th step (from 1) is recorded."""
    from regard.runtime.live_recording import LiveRecorder

    def install(actions: dict[int, Callable[[], None]]) -> None:
        original = LiveRecorder.write
        count = [0]

        def write(self: LiveRecorder, topic: str, t: float, payload: object) -> None:
            original(self, topic, t, payload)
            if topic == "/live/step":
                count[0] += 1
                action = actions.get(count[0])
                if action is not None:
                    action()

        monkeypatch.setattr(LiveRecorder, "write", write)

    return install


def _real_time(first: int, last: int) -> dict[int, Callable[[], None]]:
    """Steps ``first..last`` last at least 0.3 s of wall time, as a camera's do (a video runs
    as fast as the CPU allows), so the reconnection window is seen to pass on any machine."""
    return {k: lambda: time.sleep(0.3) for k in range(first, last + 1)}


def _only(folder: Path, pattern: str = "*.mcap") -> Path:
    found = sorted(folder.glob(pattern))
    assert len(found) == 1, found
    return found[0]


def test_online_run_reconnects_to_a_restarted_naoqi(
    tmp_path: Path,
    naoqi: object,
    restarts: Restarts,
    after_step: Callable[[dict[int, Callable[[], None]]], None],
) -> None:
    from rich.console import Console

    from regard.cli.train_online import train_online

    url = naoqi.url  # type: ignore[attr-defined]
    after_step({2: naoqi.close, 3: restarts, **_real_time(4, 10)})  # type: ignore[attr-defined]
    video = _video(tmp_path / "p.avi", 60.0)
    result = train_online(
        Console(file=io.StringIO()), source=f"video:{video}",
        robot=f"pepper:{url}", aois=_aois(tmp_path / "aois.toml"), start_from="default",
        minutes=0.5, out=tmp_path / "run", resume=False, max_volume=6, max_minutes=30.0,
        config_path=None,
    )  # fmt: skip
    assert result.stopped_by == "minutes" and result.steps == 10
    recording = read_recording(_only(tmp_path / "run"))
    assert recording.complete
    health = [m.data["kind"] for m in recording.of("/runtime/health")]
    assert health == ["robot-lost", "robot-reconnected"]
    steps = [m.data for m in recording.of("/live/step")]
    lost = [s for s in steps if s["reason"] == "robot connection lost"]
    assert lost and not any(s["valid"] for s in lost)
    assert steps[-1]["valid"] and steps[-1]["robot_connected"]
    assert result.skipped >= len(lost)  # never learned from
    report = json.loads(result.report_path.read_text())
    assert report["replay_buffer_skipped"] == result.skipped
    # the second NAOqi was taken over again, driven, and the robot rested on it
    second = restarts.servers[0]
    assert second.calls_to("ALAutonomousLife", "setState")[0].args == ("disabled",)
    assert second.calls_to("ALMotion", "wakeUp") and second.calls_to("ALMotion", "rest")
    assert recording.of("/live/end")[0].data["reason"] == "minutes"
    assert recording.of("/action") and recording.of("/goal") and recording.of("/dgei")
    # what reads recordings today reads this one
    from typer.testing import CliRunner

    from regard.cli.main import build_app
    from regard.study.report import write_report

    path = _only(tmp_path / "run")
    replayed = CliRunner().invoke(build_app(), ["replay", str(path)])
    assert replayed.exit_code == 0, replayed.output
    assert "replay reproduces the recorded outputs exactly" in replayed.output
    exported = CliRunner().invoke(
        build_app(), ["export", str(path), "--out", str(tmp_path / "csv")]
    )
    assert exported.exit_code == 0, exported.output
    assert (tmp_path / "csv").is_dir() and any((tmp_path / "csv").iterdir())
    assert "<h2>Engagement modulation (000)</h2>" in write_report(path).read_text()


def test_online_run_on_the_robots_own_camera_survives_a_naoqi_restart(
    tmp_path: Path, after_step: Callable[[dict[int, Callable[[], None]]], None]
) -> None:
    """``pepper-camera:`` and ``pepper:`` on one stand-in NAOqi: when it goes, the camera stalls
    and the robot is lost; when it is back, the robot is taken over again, the camera
    subscribes again, and the run goes on."""
    from rich.console import Console

    from regard.cli.train_online import train_online
    from regard.robots.naoqi_standin import StandInNaoqi

    video = _video(tmp_path / "p.avi", 30.0)
    servers = [StandInNaoqi()]
    url = servers[0].start()
    servers[0].services["ALVideoDevice"].serve_video(video, fps=FPS)

    def restart() -> None:
        servers.append(StandInNaoqi(listen=url))
        servers[-1].start()
        servers[-1].services["ALVideoDevice"].serve_video(video, fps=FPS)

    after_step({2: servers[0].close, 3: restart})
    try:
        result = train_online(
            Console(file=io.StringIO()), source=f"pepper-camera:{url}", robot=f"pepper:{url}",
            aois=_aois(tmp_path / "aois.toml"), start_from="default", minutes=0.3,
            out=tmp_path / "run", resume=False, max_volume=6, max_minutes=30.0, config_path=None,
        )  # fmt: skip
    finally:
        for server in servers:
            server.close()
    assert result.stopped_by == "minutes" and result.skipped >= 1
    recording = read_recording(_only(tmp_path / "run"))
    assert [m.data["kind"] for m in recording.of("/runtime/health")] == [
        "robot-lost", "robot-reconnected",
    ]  # fmt: skip
    steps = [m.data for m in recording.of("/live/step")]
    assert not all(s["valid"] for s in steps) and steps[-1]["valid"]
    again = servers[1]
    assert again.calls_to("ALVideoDevice", "subscribeCamera")
    assert again.calls_to("ALVideoDevice", "getImageRemote")
    assert again.calls_to("ALMotion", "wakeUp") and again.calls_to("ALMotion", "rest")


def test_online_run_past_the_window_ends_with_the_reason(
    tmp_path: Path, naoqi: object, after_step: Callable[[dict[int, Callable[[], None]]], None]
) -> None:
    from typer.testing import CliRunner

    from regard.cli.main import build_app

    after_step({2: naoqi.close, **_real_time(3, 10)})  # type: ignore[attr-defined]
    video = _video(tmp_path / "p.avi", 60.0)
    out = tmp_path / "run"
    result = CliRunner().invoke(
        build_app(),
        ["train", "--online", "--source", f"video:{video}", "--robot",
         f"pepper:{naoqi.url}", "--aois", str(_aois(tmp_path / "aois.toml")),  # type: ignore[attr-defined]
         "--minutes", "0.5", "--out", str(out), "--reconnect-window", "0.5"],
    )  # fmt: skip
    assert result.exit_code == 2, result.output
    assert "robot connection lost and not regained within 0.5 s" in result.output
    assert "robot not reachable" in result.output
    report = json.loads((out / "report.json").read_text())
    assert report["stopped_by"] == "robot" and "not regained" in report["reason"]
    assert report["steps"] < 10 and report["robot_rested"] is False
    assert (out / "policy.npz").is_file()
    recording = read_recording(_only(out))
    assert recording.complete
    assert [m.data["kind"] for m in recording.of("/runtime/health")] == [
        "robot-lost", "robot-gave-up",
    ]  # fmt: skip
    end = recording.of("/live/end")[0].data
    assert end["reason"] == "robot" and "not regained" in end["message"]
    rest = [m.data for m in recording.of("/robot/command") if m.data["command"] == "rest"]
    assert rest and not rest[-1]["ok"]


def test_experiment_reconnects_and_combines_from_the_recordings(
    tmp_path: Path,
    naoqi: object,
    restarts: Restarts,
    after_step: Callable[[dict[int, Callable[[], None]]], None],
) -> None:
    from typer.testing import CliRunner

    from regard.cli.main import build_app

    url = naoqi.url  # type: ignore[attr-defined]
    after_step({3: naoqi.close, 4: restarts, **_real_time(5, 14)})  # type: ignore[attr-defined]
    video = _video(tmp_path / "p.avi", 60.0)
    out = tmp_path / "exp02"
    runner = CliRunner()
    result = runner.invoke(
        build_app(),
        ["experiment", "02", "--source", f"video:{video}", "--robot", f"pepper:{url}",
         "--aois", str(_aois(tmp_path / "aois.toml")), "--participant", "P01", "--out",
         str(out), "--inactive-s", "9", "--active-s", "30", "--settle", "0"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    recording = read_recording(_only(out / "P01"))
    assert recording.complete
    assert [m.data["kind"] for m in recording.of("/runtime/health")] == [
        "robot-lost", "robot-reconnected",
    ]  # fmt: skip
    steps = [m.data for m in recording.of("/live/step")]
    assert any(s["reason"] == "robot connection lost" for s in steps)
    session = json.loads((out / "P01" / "session.json").read_text())
    assert session["invalid_reasons"]["robot connection lost"] >= 1
    assert restarts.servers[0].calls_to("ALMotion", "rest")
    # the phases on /study/phase are the recording's own DGEI 2.0 scores in each phase
    dgei = {round(m.data["t"], 6): m.data["score"] for m in recording.of("/dgei")}
    start = 3.0  # the warm-up
    for m in recording.of("/study/phase"):
        phase = m.data
        got = [dgei[round(start + t, 6)] for t in phase["times"]]
        assert got == pytest.approx(phase["scores"])
        start += 3.0 * len(phase["actions"])
    combined = runner.invoke(build_app(), ["experiment", "02", "--combine", "--out", str(out)])
    assert combined.exit_code == 0, combined.output
    assert "1 session(s) combined" in combined.output
    from regard.study.live import combine_sessions
    from regard.study.protocols import Experiment02

    results = combine_sessions(out, Experiment02())
    phases = {m.data["name"]: m.data for m in recording.of("/study/phase")}
    for name, trace in results.traces.items():
        assert np.asarray(trace.scores[0]).tolist() == phases[name]["scores"]


def test_experiment_past_the_window_ends_and_is_left_out_of_the_combination(
    tmp_path: Path, naoqi: object, after_step: Callable[[dict[int, Callable[[], None]]], None]
) -> None:
    from typer.testing import CliRunner

    from regard.cli.main import build_app
    from regard.errors import DataFormatError
    from regard.study.live import combine_sessions
    from regard.study.protocols import Experiment02

    after_step({2: naoqi.close, **_real_time(3, 10)})  # type: ignore[attr-defined]
    video = _video(tmp_path / "p.avi", 60.0)
    out = tmp_path / "exp02"
    result = CliRunner().invoke(
        build_app(),
        ["experiment", "02", "--source", f"video:{video}", "--robot",
         f"pepper:{naoqi.url}", "--aois", str(_aois(tmp_path / "aois.toml")),  # type: ignore[attr-defined]
         "--participant", "P02", "--out", str(out), "--inactive-s", "9", "--active-s", "30",
         "--settle", "0", "--reconnect-window", "0.5"],
    )  # fmt: skip
    assert result.exit_code == 2, result.output
    assert "not regained within 0.5 s" in result.output and "session of P02 ended" in result.output
    recording = read_recording(_only(out / "P02"))
    assert recording.complete and not recording.of("/study/phase")
    assert recording.of("/live/end")[0].data["reason"] == "robot"
    session = json.loads((out / "P02" / "session.json").read_text())
    assert session["finished"] is False and "not regained" in session["reason"]
    with pytest.raises(DataFormatError, match="no finished session"):
        combine_sessions(out, Experiment02())


def _spawn(args: list[str]) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    code = "from regard.cli.main import main; main()"
    return subprocess.Popen(
        [sys.executable, "-c", code, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, env=env,
    )  # fmt: skip


def _terminate_when(child: subprocess.Popen[str], marker: str, signum: int = signal.SIGTERM) -> str:
    """Signal the child (SIGTERM) once it printed ``marker``; all it printed."""
    assert child.stdout is not None
    seen = []
    try:
        for line in child.stdout:
            seen.append(line)
            if marker in line:
                child.send_signal(signum)
                break
        rest, _ = child.communicate(timeout=120)
        seen.append(rest)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    return "".join(seen)


def test_sigterm_ends_an_online_run_with_a_complete_recording(tmp_path: Path) -> None:
    video = _video(tmp_path / "p.avi", 60.0)
    out = tmp_path / "run"
    child = _spawn(
        ["train", "--online", "--source", f"video:{video}", "--robot", "sim", "--aois",
         str(_aois(tmp_path / "aois.toml")), "--minutes", "0.5", "--out", str(out)]
    )  # fmt: skip
    printed = _terminate_when(child, "step    2")
    assert child.returncode == 0, printed
    assert "stop:" in printed
    recording = read_recording(_only(out))
    assert recording.complete
    end = recording.of("/live/end")[0].data
    assert end["reason"] == "stop" and end["message"] == "SIGTERM"
    assert recording.of("/gaze") and len(recording.of("/action")) >= 2
    commands = [m.data["command"] for m in recording.of("/robot/command")]
    assert commands[0] == "connect" and commands[-1] == "rest"
    assert [m.data["note"] for m in recording.of("/events/mark")] == [
        "SIGTERM: stopped after the step"
    ]


SIGNALS = [pytest.param(signal.SIGTERM, id="sigterm"), pytest.param(signal.SIGINT, id="ctrl-c")]


@pytest.mark.parametrize("signum", SIGNALS)
def test_a_signal_ends_a_live_experiment_and_rests_pepper(
    tmp_path: Path, naoqi: object, signum: int
) -> None:
    video = _video(tmp_path / "p.avi", 200.0)
    out = tmp_path / "exp01"
    child = _spawn(
        ["experiment", "01", "--source", f"video:{video}", "--aois",
         str(_aois(tmp_path / "aois.toml")), "--participant", "P01", "--out", str(out),
         "--phase-s", "30", "--settle", "0", "--robot", f"pepper:{naoqi.url}"]  # type: ignore[attr-defined]
    )  # fmt: skip
    folder = out / "P01"
    printed = _terminate_when(child, "starting in 1...", signum)
    assert child.returncode != 0, printed
    recording = read_recording(_only(folder))
    assert recording.complete
    end = recording.of("/live/end")[0].data
    assert end["reason"] == "stop" and "SIGTERM" in end["message"]
    assert not recording.of("/study/phase")
    commands = [m.data for m in recording.of("/robot/command")]
    assert commands[-1]["command"] == "rest" and commands[-1]["ok"]
    assert naoqi.calls_to("ALMotion", "rest")  # type: ignore[attr-defined]
    assert naoqi.services["ALAutonomousLife"].state == "solitary"  # type: ignore[attr-defined]


@pytest.mark.parametrize("signum", SIGNALS)
def test_a_signal_during_calibration_rests_pepper(
    tmp_path: Path, naoqi: object, signum: int
) -> None:
    from tests.runtime.test_calibration import _calibration_video

    video = _calibration_video(tmp_path / "calibration.avi")
    child = _spawn(
        ["calibrate", f"video:{video}", "--settle", "1", "--fixation", "2", "--out",
         str(tmp_path / "aois.toml"), "--robot", f"pepper:{naoqi.url}"]  # type: ignore[attr-defined]
    )  # fmt: skip
    printed = _terminate_when(child, "robot's body", signum)
    assert child.returncode != 0, printed
    assert not (tmp_path / "aois.toml").exists()
    recording = read_recording(_only(tmp_path, "aois-calibration-*.mcap"))
    assert recording.complete
    assert recording.of("/live/end")[0].data["reason"] == "stop"
    assert recording.of("/calibration/prompt") and not recording.of("/calibration/result")
    assert naoqi.calls_to("ALMotion", "rest")  # type: ignore[attr-defined]
    assert naoqi.services["ALAutonomousLife"].state == "solitary"  # type: ignore[attr-defined]


def test_calibration_is_recorded(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from regard.cli.main import build_app
    from tests.runtime.test_calibration import _calibration_video

    video = _calibration_video(tmp_path / "calibration.avi")
    out = tmp_path / "aois.toml"
    result = CliRunner().invoke(
        build_app(),
        ["calibrate", f"video:{video}", "--settle", "1", "--fixation", "2", "--out", str(out),
         "--robot", "sim"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    recording = read_recording(_only(tmp_path, "aois-calibration-*.mcap"))
    assert recording.complete
    prompts = [m.data["note"] for m in recording.of("/calibration/prompt")]
    assert prompts == ["Please look at the robot's face.", "Please look at the robot's body.",
                       "Please look at the screen."] * 2  # fmt: skip
    said = [m.data["detail"] for m in recording.of("/robot/command") if m.data["command"] == "say"]
    assert said == prompts
    outcome = recording.of("/calibration/result")[0].data
    assert outcome["ok"] and outcome["kind"] == "fit" and outcome["aois"] == str(out)
    assert [t["target"] for t in outcome["targets"]] == ["robot_head", "robot_body", "screen"]
    assert len(recording.of("/live/step")) == 12  # settle + fixation per target and round
    assert recording.of("/live/end")[0].data["reason"] == "done"
