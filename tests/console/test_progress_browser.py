"""The console of a live calibration and of online training, in a real browser, on test-made
videos of a face (the calibration video looks at three targets in turn)."""

from __future__ import annotations

import importlib.util
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("uvicorn")

from regard.console.progress_feed import serve_progress, watch_participant
from regard.runtime.operator import HaltableRobot, RunControl
from regard.runtime.progress import ProgressEvent, ProgressHub
from regard.types import BehaviorLevels

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not all(importlib.util.find_spec(m) for m in ("cv2", "mediapipe", "skimage", "norfair")),
        reason="needs the camera extra",
    ),
]


PROMPT = "document.getElementById('cal-prompt').textContent"


def _until(condition: Callable[[], bool], timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("condition not met in time")
        time.sleep(0.05)


def _text(page: Any, selector: str) -> str:
    return str(page.text_content(selector) or "")


@dataclass
class Rig:
    """A live procedure's console on a test-made video: the robot (a simulated one behind an
    operator's stop and the safety caps), the camera participant, the control, the hub and
    the console serving them."""

    hardware: Any
    halting: HaltableRobot
    participant: Any
    control: RunControl
    hub: ProgressHub
    server: Any


def _rig(video: Path, procedure: str, *, raise_on_stop: bool = False) -> Rig:
    from regard.engagement.aoi import AOI, AOIMap
    from regard.robots.simulated import SimulatedRobot
    from regard.runtime.live import open_camera_participant
    from regard.runtime.online import CappedRobot, SafetyCaps

    hardware = SimulatedRobot()
    halting = HaltableRobot(hardware)
    aois = AOIMap((AOI("robot_head", 0.0, math.radians(4.0), 0.2, 0.2),))
    participant = open_camera_participant(
        f"video:{video}", aois, robot=CappedRobot(halting, SafetyCaps())
    )
    control = RunControl(raise_on_stop=raise_on_stop, on_resume=participant.resync)
    hub = ProgressHub(hold=control.hold)
    server, feed = serve_progress(hub, control, halting, procedure=procedure, port=0)
    watch_participant(feed, hub, participant)
    return Rig(hardware, halting, participant, control, hub, server)


def _robot_stop_and_release(page: Any, rig: Rig, screenshot: Path) -> None:
    """Robot stop from the page rests the robot at once and shows it; release lets it go."""
    page.click("#robot-stop")
    _until(lambda: rig.halting.halted, 5.0)
    assert rig.hardware.state().behavior == BehaviorLevels()
    page.wait_for_function("document.getElementById('status').textContent === 'robot stopped'")
    page.screenshot(path=str(screenshot), full_page=True)
    page.click("#robot-stop")  # Release robot
    _until(lambda: not rig.halting.halted, 5.0)


def _calibrate(video: Path, hub: ProgressHub, result: dict[str, Any]) -> threading.Thread:
    from regard.runtime.calibration import CalibrationProcedure, run_calibration
    from regard.runtime.live import open_camera_participant
    from tests.runtime.test_calibration import FIXATION_S, SETTLE_S, TARGETS

    participant = open_camera_participant(f"video:{video}", lambda y, p: None)
    procedure = CalibrationProcedure(targets=tuple(TARGETS), settle_s=SETTLE_S,
                                     fixation_s=FIXATION_S)  # fmt: skip
    result["participant"] = participant

    def run() -> None:
        try:
            result["result"] = run_calibration(participant, procedure, progress=hub)
        except Exception as exc:
            result["error"] = exc
        finally:
            participant.close()

    return threading.Thread(target=run, daemon=True)


def test_the_calibration_prompt_appears_advances_and_ends_in_the_result(
    browser: Any, tmp_path: Path, screenshot_dir: Path
) -> None:
    from tests.runtime.test_calibration import _calibration_video

    video = _calibration_video(tmp_path / "calibration.avi")
    control = RunControl(raise_on_stop=True)
    hub = ProgressHub(hold=control.hold)

    def operator_pauses_at_the_second_target(event: ProgressEvent) -> None:
        if event.kind == "calibration.prompt" and event.data["visit"] == 2:
            control.pause()

    hub.subscribe(operator_pauses_at_the_second_target)
    server, feed = serve_progress(hub, control, procedure="calibration", port=0,
                                  info={"source": str(video)})  # fmt: skip
    outcome: dict[str, Any] = {}
    thread = _calibrate(video, hub, outcome)
    watch_participant(feed, hub, outcome["participant"])
    control.pause()  # held at the first prompt until the operator resumes from the page
    thread.start()
    page = browser.new_page(viewport={"width": 1300, "height": 1000})
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    try:
        page.goto(server.url)
        page.wait_for_function(f'{PROMPT} === "Please look at the robot\'s face."')
        page.wait_for_function("document.getElementById('status').textContent === 'paused'")
        assert _text(page, "#cal-visit") == "target 1 of 6, round 1 of 2"
        assert page.locator("#scene-card").is_hidden()  # a session's cards are not shown
        assert page.locator("#cal-targets tbody tr").count() == 3
        page.screenshot(path=str(screenshot_dir / "calibration-prompt.png"), full_page=True)
        page.click("#pause")  # Resume
        page.wait_for_function(f'{PROMPT} === "Please look at the robot\'s body."')
        page.wait_for_function("document.getElementById('status').textContent === 'paused'")
        assert _text(page, "#cal-visit") == "target 2 of 6, round 1 of 2"
        seen = _text(page, "#cal-targets tbody tr[data-target=robot_head] td:nth-child(2)")
        assert seen.endswith("/16")  # the first fixation's frames, counted
        page.wait_for_function("!document.getElementById('camera-card').hidden")
        page.click("#pause")
        page.wait_for_function(
            "document.getElementById('cal-result').textContent.includes('accepted')",
            timeout=60000,
        )
        thread.join(30.0)
        assert "result" in outcome and outcome["result"].ok
        assert _text(page, "#cal-prompt") == "Calibration done."
        verdicts = page.locator("#cal-targets tbody td:last-child").all_text_contents()
        assert verdicts == ["ok", "ok", "ok"]
        accuracy = page.locator("#cal-targets tbody td:nth-child(3)").all_text_contents()
        assert all(float(a) < 1.0 for a in accuracy)
        assert feed.board.snapshot()["calibration"]["result"]["ok"]
        countdowns = [e for e in feed.board.events_since(0) if e["kind"].endswith("countdown")]
        assert countdowns == []  # countdowns are shown, not logged
        page.screenshot(path=str(screenshot_dir / "calibration-result.png"), full_page=True)
        assert errors == []
    finally:
        control.stop()
        thread.join(30.0)
        page.close()
        server.stop()


def test_a_refused_calibration_shows_the_reason(
    browser: Any, tmp_path: Path, screenshot_dir: Path
) -> None:
    from tests.runtime.test_calibration import _calibration_video

    video = _calibration_video(tmp_path / "no-body.avi", blank="robot_body")
    control = RunControl(raise_on_stop=True)
    hub = ProgressHub(hold=control.hold)
    server, _feed = serve_progress(hub, control, procedure="calibration", port=0)
    outcome: dict[str, Any] = {}
    thread = _calibrate(video, hub, outcome)
    thread.start()
    page = browser.new_page(viewport={"width": 1300, "height": 1000})
    try:
        page.goto(server.url)
        page.wait_for_function(
            "document.getElementById('cal-prompt').textContent === 'Calibration refused.'",
            timeout=60000,
        )
        reason = _text(page, "#cal-result")
        assert "robot_body: the face/gaze was never seen" in reason
        page.screenshot(path=str(screenshot_dir / "calibration-refused.png"), full_page=True)
    finally:
        thread.join(30.0)
        page.close()
        server.stop()


@pytest.mark.skipif(
    importlib.util.find_spec("stable_baselines3") is None, reason="needs the rl extra"
)
def test_online_training_progress_updates_and_robot_stop_reaches_the_robot(
    browser: Any, tmp_path: Path, screenshot_dir: Path
) -> None:
    from regard.behavior.modulation.loading import load_policy
    from regard.runtime.online import OnlineConfig, run_online
    from tests.runtime.test_online import _short_episodes, _video

    rig = _rig(_video(tmp_path / "p.avi", 60.0), "online")
    participant, control, hub, halting = rig.participant, rig.control, rig.hub, rig.halting
    outcome: dict[str, Any] = {}

    def run() -> None:
        try:
            outcome["result"] = run_online(
                load_policy("default"), participant, tmp_path / "run",
                OnlineConfig(minutes=0.5, learning_starts=5), train_config=_short_episodes(),
                stop=lambda: control.stopping, progress=hub,
            )  # fmt: skip
        except Exception as exc:
            outcome["error"] = exc

    control.pause()  # holds once its first step is shown
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    page = browser.new_page(viewport={"width": 1300, "height": 1100})
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    try:
        page.goto(rig.server.url)
        steps = "document.querySelector('[data-fact=steps]')"
        page.wait_for_function(f"{steps} && {steps}.textContent.startsWith('1 ')", timeout=60000)
        page.wait_for_function("document.getElementById('status').textContent === 'paused'")
        assert _text(page, "[data-fact=elapsed]") == "3 s of 30 s"
        assert "band" in _text(page, "[data-fact=goal]")
        page.wait_for_function("+(document.getElementById('plot-dgei').dataset.points || 0) >= 1")
        # robot stop: at rest at once, and nothing moves it until released
        _robot_stop_and_release(page, rig, screenshot_dir / "online-robot-stopped.png")
        page.click("#pause")  # Resume
        page.wait_for_function(
            f"+{steps}.textContent.split(' ')[0] >= 3", timeout=60000, polling=100
        )
        page.wait_for_function("+(document.getElementById('plot-dgei').dataset.points || 0) >= 3")
        page.on("dialog", lambda dialog: dialog.accept())
        page.click("#stop")
        thread.join(60.0)
        assert "result" in outcome, outcome.get("error")
        result = outcome["result"]
        assert result.stopped_by == "stop" and 3 <= result.steps < 10
        page.wait_for_function(
            "document.querySelector('[data-fact=state]').textContent === 'ended: stop'"
        )
        assert _text(page, "[data-fact=checkpoints]").startswith("1, last at step")
        assert halting.refused == 0  # the robot was stopped between steps, never overridden
        page.screenshot(path=str(screenshot_dir / "online-progress.png"), full_page=True)
        assert errors == []
    finally:
        control.stop()
        thread.join(60.0)
        participant.close()
        page.close()
        rig.server.stop()


def test_a_live_experiment_shows_its_lines_and_steps_and_stops_the_robot(
    browser: Any, tmp_path: Path, screenshot_dir: Path
) -> None:
    from regard.behavior.modulation.loading import load_policy
    from regard.runtime.progress import TellingParticipant
    from regard.study.live import run_live_session
    from regard.study.protocols import Experiment02
    from tests.study.test_live import _video

    rig = _rig(_video(tmp_path / "p.avi", 40.0), "experiment", raise_on_stop=True)
    person, control, hub = rig.participant, rig.control, rig.hub
    outcome: dict[str, Any] = {}

    def say(text: str) -> None:
        hub.emit("experiment.say", text=text)

    def run() -> None:
        try:
            outcome["result"] = run_live_session(
                load_policy("default"), TellingParticipant(person, hub),
                Experiment02(inactive_s=6.0, active_s=9.0), "P07", tmp_path / "exp",
                settle_s=0.0, say=say,
            )  # fmt: skip
            hub.emit("experiment.end", folder=str(outcome["result"][1]), steps=person.steps,
                     invalid_steps=person.invalid_steps)  # fmt: skip
        except Exception as exc:
            outcome["error"] = exc

    control.pause()  # holds after its first step
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    page = browser.new_page(viewport={"width": 1300, "height": 1000})
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    try:
        page.goto(rig.server.url)
        steps = "document.querySelector('[data-fact=steps]')"
        page.wait_for_function(f"{steps} && {steps}.textContent.startsWith('1 ')", timeout=60000)
        page.wait_for_function("document.getElementById('status').textContent === 'paused'")
        lines = page.locator("#exp-lines li").all_text_contents()
        assert lines[0] == "Experiment 02, participant P07: condition LGM"
        assert "starting in 1..." in lines
        assert _text(page, "[data-fact='last step']").startswith("scored")
        _robot_stop_and_release(page, rig, screenshot_dir / "experiment-robot-stopped.png")
        page.click("#pause")  # Resume
        page.wait_for_function(
            "document.getElementById('exp-line').textContent.startsWith('session done')",
            timeout=90000,
        )
        thread.join(30.0)
        assert "result" in outcome, outcome.get("error")
        assert (tmp_path / "exp" / "P07" / "session.json").is_file()
        assert page.locator("#plot-dgei").is_hidden() and page.locator("#plot-levels").is_visible()
        page.wait_for_function(
            "document.querySelector('[data-fact=state]').textContent.startsWith('ended: ')"
        )
        page.wait_for_function("document.getElementById('status').textContent === 'finished'")
        page.screenshot(path=str(screenshot_dir / "experiment-done.png"), full_page=True)
        assert errors == []
    finally:
        control.stop()
        thread.join(30.0)
        person.close()
        page.close()
        rig.server.stop()
