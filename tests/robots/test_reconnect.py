"""A lost robot connection: detected, retried with a bounded backoff, regained or given up."""

from __future__ import annotations

import time

import pytest

from regard.errors import ConfigError
from regard.robots.reconnect import ReconnectingRobot, ReconnectPolicy
from regard.robots.simulated import SimulatedRobot
from regard.types import BehaviorLevels, Robot


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def _guarded(
    policy: ReconnectPolicy,
) -> tuple[ReconnectingRobot, SimulatedRobot, FakeClock, list[tuple[str, str]]]:
    clock = FakeClock()
    events: list[tuple[str, str]] = []
    robot = SimulatedRobot()
    guard = ReconnectingRobot(
        robot, policy, on_event=lambda kind, msg: events.append((kind, msg)), monotonic=clock
    )
    assert guard.connect().ok
    return guard, robot, clock, events


def test_backoff_doubles_up_to_the_cap_within_the_window() -> None:
    # 0.5 + 1 + 2 + 4 + 5 + 5 + 5 = 22.5 <= 30; one more 5 s wait would end at 27.5 <= 30;
    # the next at 32.5 > 30
    assert ReconnectPolicy().delays() == [0.5, 1.0, 2.0, 4.0, 5.0, 5.0, 5.0, 5.0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        pytest.param({"window_s": 0.0}, "window_s=0.0 is outside", id="window"),
        pytest.param({"initial_s": 6.0}, "0 < initial_s <= max_s", id="initial"),
    ],
)
def test_policy_rejects(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        ReconnectPolicy(**kwargs)


def test_is_a_robot() -> None:
    assert isinstance(ReconnectingRobot(SimulatedRobot()), Robot)


def test_a_dropped_connection_is_retried_and_regained() -> None:
    guard, robot, clock, events = _guarded(ReconnectPolicy(window_s=10.0, initial_s=1.0))
    assert guard.apply_behavior(BehaviorLevels(head=2, volume=3)).ok
    robot.drop_connection(refuse=1)  # the first attempt fails, the second succeeds
    refused = guard.apply_behavior(BehaviorLevels(head=1, volume=3))
    assert not refused.ok and "reconnecting" in refused.message
    assert [kind for kind, _ in events] == ["robot-lost"]
    assert guard.check() is False and guard.attempts == 0  # first attempt due after 1 s
    clock.t += 1.0
    assert guard.check() is False and guard.attempts == 1  # refused; next in 2 s
    clock.t += 1.0
    assert guard.check() is False and guard.attempts == 1
    clock.t += 1.0
    assert guard.check() is True and guard.attempts == 2
    assert [kind for kind, _ in events] == ["robot-lost", "robot-reconnected"]
    assert "after 3.0 s" in events[-1][1]
    # the levels asked for during the outage are taken up on reconnection
    assert robot.state().behavior == BehaviorLevels(head=1, volume=3)
    assert guard.outages == 1 and guard.reconnections == 1 and not guard.gave_up


def test_past_the_window_it_gives_up_and_says_why() -> None:
    guard, robot, clock, events = _guarded(ReconnectPolicy(window_s=5.0, initial_s=1.0))
    robot.drop_connection(refuse=-1)
    assert not guard.check()
    for _ in range(5):
        clock.t += 1.0
        guard.check()
    assert guard.gave_up
    assert guard.reason == "robot connection lost and not regained within 5 s (2 attempt(s))"
    assert [kind for kind, _ in events] == ["robot-lost", "robot-gave-up"]
    assert guard.say("hello", 0.5).message == guard.reason
    assert not guard.rest().ok  # unreachable: nothing to rest


def test_simulated_fault_injection() -> None:
    robot = SimulatedRobot()
    robot.connect()
    robot.drop_connection(refuse=2)
    assert not robot.state().connected
    assert not robot.apply_behavior(BehaviorLevels()).ok
    assert not robot.connect().ok and not robot.connect().ok
    assert robot.connect().ok and robot.apply_behavior(BehaviorLevels()).ok


def test_pepper_over_qi_reconnects_to_a_restarted_naoqi() -> None:
    """The real qi protocol: the stand-in NAOqi stops, comes back on the same port, and the
    robot is taken over again (autonomous life off, wake up) and rests on it at the end."""
    pytest.importorskip("qi")
    from regard.robots.naoqi_standin import StandInNaoqi
    from regard.robots.pepper import PepperConfig, PepperRobot

    first = StandInNaoqi()
    url = first.start()
    events: list[str] = []
    guard = ReconnectingRobot(
        PepperRobot(PepperConfig(url=url)),
        ReconnectPolicy(window_s=60.0, initial_s=0.05, max_s=0.2),
        on_event=lambda kind, msg: events.append(kind),
    )
    assert guard.connect().ok
    assert guard.apply_behavior(BehaviorLevels(head=1)).ok
    first.close()
    deadline = time.monotonic() + 20.0
    while guard.check() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert events == ["robot-lost"]
    with StandInNaoqi(listen=url) as second:
        while not guard.check() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert events == ["robot-lost", "robot-reconnected"]
        assert second.calls_to("ALAutonomousLife", "setState")[0].args == ("disabled",)
        assert second.calls_to("ALMotion", "wakeUp")
        # the head is sent its level's pitch again (wakeUp moved it)
        guard.robot.wait()  # type: ignore[attr-defined]
        (head,) = second.calls_to("ALMotion", "setAngles")
        assert head.args[0] == ["HeadPitch"] and head.args[1] == [pytest.approx(0.218)]
        assert guard.rest().ok
        assert second.calls_to("ALMotion", "rest")
        # what the first connection found is what the robot gets back
        assert second.calls_to("ALAutonomousLife", "setState")[-1].args == ("solitary",)
