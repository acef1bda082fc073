"""The console's feed and controls during a calibration or an online training run."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("starlette")

from regard.console.commands import CommandError, execute, parse_command
from regard.console.progress_feed import ProgressControls, ProgressFeed
from regard.robots.simulated import SimulatedRobot
from regard.runtime.operator import HaltableRobot, RunControl
from regard.runtime.progress import ProgressHub
from regard.types import BehaviorLevels


def _step(hub: ProgressHub, step: int, goal: str = "high", valid: bool = True) -> None:
    levels = {"head": 2, "navigation": 1, "gesture": 4, "volume": 3}
    hub.emit("online.step", step=step, t_s=3.0 * step, limit_s=60.0, goal=goal,
             band=[67.0, 100.0], score=70.0 + step, in_band=True, **levels, levels=levels,
             action=7, reward=-2.5 * step, valid=valid)  # fmt: skip


def _online() -> tuple[ProgressHub, RunControl, HaltableRobot, ProgressFeed, ProgressControls]:
    hub, control = ProgressHub(), RunControl()
    robot = HaltableRobot(SimulatedRobot())
    feed = ProgressFeed(control, robot, info={"procedure": "online"})
    hub.subscribe(feed)
    controls = ProgressControls(hub, control, robot, procedure="online")
    return hub, control, robot, feed, controls


def test_training_steps_become_plot_points_and_progress() -> None:
    hub, _control, _robot, feed, _controls = _online()
    hub.emit("online.start", limit_s=60.0, steps=0, t_s=0.0, out="runs/p")
    _step(hub, 1)
    update = feed.sample()
    assert update["points"]["/dgei"] == {"t": 3.0, "score": 71.0, "ar": None, "h_norm": None,
                                         "c": None, "d": None}  # fmt: skip
    assert update["points"]["/levels"]["gesture"] == 4
    assert update["points"]["/action"]["reward"] == -2.5
    assert update["goal"] == {"goal": "high", "source": "episode"}
    online = update["progress"]["online"]
    assert online["step"]["step"] == 1 and online["limit_s"] == 60.0
    assert update["facts"]["t"] == 3.0 and update["facts"]["duration_s"] == 60.0
    _step(hub, 2, valid=False)
    hub.emit("online.checkpoint", step=2, t_s=6.0, path="runs/p/checkpoint")
    update = feed.sample()
    assert set(update["points"]) == {"/dgei", "/levels", "/action"}  # the goal did not change
    assert update["progress"]["online"]["invalid"] == 1
    assert update["progress"]["online"]["checkpoints"][-1]["step"] == 2
    history = feed.history()
    assert [p["score"] for p in history["series"]["/dgei"]] == [71.0, 72.0]
    assert [e["kind"] for e in history["progress"]["log"]][:2] == ["online.start", "online.step"]
    json.dumps(update, allow_nan=False)


def test_robot_stop_rests_the_robot_and_holds_the_training_until_released() -> None:
    _hub, control, robot, feed, controls = _online()
    robot.apply_behavior(BehaviorLevels(head=2, navigation=4, gesture=6, volume=3))
    execute(parse_command('{"command": "robot_stop"}'), controls)
    assert robot.halted and control.paused
    assert robot.state().behavior == BehaviorLevels()
    assert not robot.apply_behavior(BehaviorLevels(head=2)).ok
    first = feed.sample()
    assert first["facts"]["robot_stopped"] and first["facts"]["paused"]
    with pytest.raises(CommandError, match="release it first"):
        controls.resume()
    execute(parse_command('{"command": "robot_release"}'), controls)
    assert not robot.halted and not control.paused
    events = first["events"] + feed.sample()["events"]
    assert [e["data"]["command"] for e in events if e["topic"] == "/runtime/control"] == [
        "robot_stop",
        "robot_release",
    ]


def test_pause_stop_and_marks_reach_the_procedure_and_the_page() -> None:
    hub, control, _robot, feed, controls = _online()
    told: list[str] = []
    hub.subscribe(lambda e: told.append(e.data["command"]) if e.kind == "operator" else None)
    for message in (
        '{"command": "pause"}',
        '{"command": "resume"}',
        '{"command": "mark", "note": "participant left"}',
        '{"command": "stop"}',
    ):
        execute(parse_command(message), controls)  # fmt: skip
    assert told == ["pause", "resume", "mark", "stop"]
    assert control.stopping
    events = feed.sample()["events"]
    marks = [e["data"]["note"] for e in events if e["topic"] == "/events/mark"]
    assert marks == ["participant left"]
    assert feed.sample()["facts"]["stopping"]


@pytest.mark.parametrize(
    ("procedure", "message"),
    [
        pytest.param("online", "chooses each episode's goal itself", id="online"),
        pytest.param("calibration", "a calibration has no goal to set", id="calibration"),
    ],
)
def test_the_goal_is_refused_with_the_reason(procedure: str, message: str) -> None:
    controls = ProgressControls(ProgressHub(), RunControl(), None, procedure=procedure)
    with pytest.raises(CommandError, match=message):
        execute(parse_command('{"command": "goal", "goal": "low"}'), controls)
    with pytest.raises(CommandError, match="no robot is driven"):
        controls.robot_stop()


def test_a_calibration_shows_its_prompt_and_result() -> None:
    hub, control = ProgressHub(), RunControl()
    feed = ProgressFeed(control, info={"procedure": "calibration"})
    hub.subscribe(feed)
    hub.emit("calibration.start", mode="fit", targets=["robot_head", "screen"], rounds=2,
             settle_s=1.0, fixation_s=3.0)  # fmt: skip
    hub.emit("calibration.prompt", target="screen", text="Please look at the screen.", visit=2,
             visits=4, round=1, rounds=2)  # fmt: skip
    hub.emit("calibration.countdown", target="screen", phase="fixation", remaining_s=1.25)
    c = feed.sample()["progress"]["calibration"]
    assert c["prompt"]["text"] == "Please look at the screen." and c["remaining_s"] == 1.25
    assert feed.sample()["facts"]["finished"] is False
    hub.emit("calibration.result", ok=False, targets=[], refusal="calibration refused; screen: x")
    update = feed.sample()
    assert update["progress"]["calibration"]["result"]["refusal"].endswith("screen: x")
    assert update["facts"]["finished"] and update["motor"] == {}
