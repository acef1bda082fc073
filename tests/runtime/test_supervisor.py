"""Stage restarts and stall detection, and the goal timeline and wall clock they run with."""

from __future__ import annotations

import pytest

from regard.behavior.modulation.goals import Goal
from regard.errors import ConfigError
from regard.runtime.clock import WallClock
from regard.runtime.stages import GoalTimeline
from regard.runtime.supervisor import StallDetector, Supervisor, SupervisorConfig


class Flaky:
    name = "flaky"
    period_s = 0.1

    def __init__(self, fail_steps: set[int], fail_reset: bool = False) -> None:
        self.fail_steps = fail_steps
        self.fail_reset = fail_reset
        self.calls = 0
        self.resets = 0

    def step(self, t: float) -> None:
        self.calls += 1
        if self.calls in self.fail_steps:
            raise ValueError(f"bad step {self.calls}")

    def reset(self) -> None:
        self.resets += 1
        if self.fail_reset:
            raise RuntimeError("cannot reset")


def test_failure_takes_the_stage_down_for_the_restart_delay() -> None:
    supervisor = Supervisor(SupervisorConfig(restart_delay_s=0.25))
    stage = Flaky({2})
    results = [supervisor.run(stage, t / 10) for t in range(8)]
    # step 2 fails at t=0.1; down until 0.35; reset and resumed at t=0.4
    assert results == [True, False, False, False, True, True, True, True]
    health = supervisor.health["flaky"]
    assert (health.failures, health.restarts, stage.resets) == (1, 1, 1)
    assert health.last_error == "ValueError: bad step 2"
    assert health.errors == [(0.1, "ValueError: bad step 2")]


def test_stage_is_disabled_after_max_restarts() -> None:
    supervisor = Supervisor(SupervisorConfig(restart_delay_s=0.0, max_restarts=2))
    stage = Flaky(set(range(1, 100)))
    for t in range(10):
        supervisor.run(stage, float(t))
    health = supervisor.health["flaky"]
    assert health.disabled
    assert health.restarts == 2
    assert not supervisor.run(stage, 11.0)


def test_a_stage_that_cannot_reset_is_disabled() -> None:
    supervisor = Supervisor(SupervisorConfig(restart_delay_s=0.0))
    stage = Flaky({1}, fail_reset=True)
    supervisor.run(stage, 0.0)
    assert not supervisor.run(stage, 1.0)
    assert supervisor.health["flaky"].disabled


def test_stall_is_detected_after_the_timeout_and_ends_with_data() -> None:
    stall = StallDetector(0.5)
    stall.feed(1.0)
    assert not stall.check(1.5)
    assert stall.check(1.51)
    assert stall.check(2.0)
    stall.feed(2.2)
    assert not stall.stalled
    assert stall.stalls == [(1.51, 2.2)]


def test_a_source_that_never_delivers_stalls_too() -> None:
    stall = StallDetector(0.5)
    assert not stall.check(0.0)
    assert stall.check(0.6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        pytest.param(
            {"stall_timeout_s": 0.0}, r"stall_timeout_s=0.0 is outside \(0, 60\] s", id="stall"
        ),
        pytest.param(
            {"restart_delay_s": -1.0}, "restart_delay_s=-1.0 is outside 0..60 s", id="delay"
        ),
        pytest.param({"max_restarts": -1}, "max_restarts=-1 must be >= 0", id="restarts"),
    ],
)
def test_config_ranges(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        SupervisorConfig(**kwargs)  # type: ignore[arg-type]


def test_goal_timeline_schedule_and_override() -> None:
    goals = GoalTimeline(((0.0, "low"), (60.0, "HGM")))
    assert goals.at(10.0) == (Goal.LOW, "schedule")
    assert goals.set("medium", 20.0) is Goal.MEDIUM
    assert goals.at(30.0) == (Goal.MEDIUM, "api")
    assert goals.at(61.0) == (Goal.HIGH, "schedule")  # the next scheduled change wins
    with pytest.raises(ConfigError, match="unknown goal 'max'"):
        goals.set("max", 70.0)


def test_wall_clock_speed() -> None:
    now = [100.0]
    slept: list[float] = []
    clock = WallClock(monotonic=lambda: now[0], sleep=slept.append, speed=4.0)
    now[0] = 101.0
    assert clock.now() == pytest.approx(4.0)
    clock.sleep_until(6.0)
    assert slept == [pytest.approx(0.5)]  # 2 session seconds at 4x
    with pytest.raises(ConfigError, match="WallClock.speed must be > 0, got 0"):
        WallClock(speed=0.0)
