"""Steering a running session: goal, robot stop and release, pause, marks, all recorded."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from regard.runtime.clock import WallClock
from regard.runtime.config import SessionConfig
from regard.runtime.control import SessionControls
from regard.runtime.recorder import read_recording
from regard.runtime.session import Session
from tests.console.operator import Operator


def _session(tmp_path: Path, **overrides: object) -> Session:
    config = SessionConfig(
        source="sim:seated",
        duration_s=8.0,
        seed=3,
        policy="heuristic",
        out_dir=str(tmp_path),
        goals=((0.0, "low"),),
    ).replace(**overrides)  # type: ignore[arg-type]
    return Session(config)


def test_goal_robot_stop_release_and_mark_reach_the_session(tmp_path: Path) -> None:
    session = _session(tmp_path)
    controls = SessionControls(session)
    neutral = session.animation.model.neutral_pose()
    seen: dict[str, object] = {}

    def halted(t: float) -> None:
        seen["robot"] = dict(session.robot.state().positions)
        seen["motor"] = dict(session.bus.latest("/motor").payload.positions)  # type: ignore[union-attr]
        seen["facts"] = controls.facts()

    def released(t: float) -> None:
        seen["after"] = dict(session.robot.state().positions)
        seen["motor_after"] = dict(session.bus.latest("/motor").payload.positions)  # type: ignore[union-attr]

    session.stages.append(
        Operator(
            {
                2.0: lambda t: controls.set_goal("high"),
                3.0: lambda t: controls.robot_stop(),
                5.0: halted,
                5.5: lambda t: controls.robot_release(),
                6.5: released,
                7.0: lambda t: controls.mark("participant laughed"),
            }
        )
    )
    summary = session.run()
    assert summary.recording is not None
    # robot stop: every DOF at rest while the animation itself moves on
    assert seen["robot"] == neutral
    assert seen["motor"] != neutral
    assert seen["facts"]["robot_stopped"] is True  # type: ignore[index]
    # released: the robot follows the motor frames again
    assert seen["after"] == seen["motor_after"]
    recording = read_recording(summary.recording)
    goals = [(m.t, m.data["goal"], m.data["source"]) for m in recording.of("/goal")]
    assert goals[0] == (0.0, "low", "schedule")
    assert goals[1][1:] == ("high", "api") and 2.0 <= goals[1][0] <= 2.1
    commands = [
        (m.data["command"], m.data["detail"], m.data["source"])
        for m in recording.of("/runtime/control")
    ]
    assert commands == [
        ("goal", "high", "console"),
        ("robot_stop", "resting", "console"),
        ("robot_release", "", "console"),
    ]
    marks = recording.of("/events/mark")
    assert [(m.t, m.data["note"]) for m in marks] == [(7.0, "participant laughed")]


@pytest.mark.slow
def test_a_paused_session_waits_and_then_runs_to_its_end(tmp_path: Path) -> None:
    session = _session(tmp_path, record=False, duration_s=4.0)
    controls = SessionControls(session)
    state: dict[str, float] = {}

    def pause(t: float) -> None:
        controls.pause()
        state["paused_at"] = time.perf_counter()
        threading.Timer(0.3, controls.resume).start()

    session.stages.append(Operator({1.0: pause}))
    start = time.perf_counter()
    summary = session.run()
    assert summary.duration_s == 4.0 and not summary.interrupted
    assert time.perf_counter() - start >= 0.3  # it really waited for the resume
    assert not session.paused


def test_stop_ends_a_paused_session(tmp_path: Path) -> None:
    session = _session(tmp_path, record=False, duration_s=30.0)
    controls = SessionControls(session)
    session.stages.append(
        Operator(
            {
                1.0: lambda t: (controls.pause(), threading.Timer(0.1, controls.stop).start()),
            }
        )
    )
    summary = session.run()
    assert summary.interrupted and summary.duration_s < 2.0


def test_facts_describe_the_session(tmp_path: Path) -> None:
    session = _session(tmp_path, record=False, goals=((0.0, "low"), (60.0, "high")))
    facts = SessionControls(session).facts()
    assert facts["paused"] is False and facts["robot_stopped"] is False
    assert facts["phase"] == {"goal": "low", "set_by": "schedule", "next_change_s": 60.0}
    assert facts["duration_s"] == 8.0


class FakeTime:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_a_paused_wall_clock_stands_still_and_resumes_where_it_was() -> None:
    fake = FakeTime()
    clock = WallClock(fake, lambda s: None, speed=2.0)
    fake.now = 101.0
    assert clock.now() == 2.0
    clock.pause()
    fake.now = 111.0
    assert clock.now() == 2.0 and clock.paused
    clock.resume()
    assert clock.now() == 2.0 and not clock.paused
    fake.now = 112.0
    assert clock.now() == 4.0
