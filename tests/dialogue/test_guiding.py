"""Guiding with the simulated robot: lines on the way, following checked, waiting, giving up."""

from __future__ import annotations

import numpy as np
import pytest

from regard.dialogue.chat import Chat
from regard.dialogue.guiding import Guide, GuideConfig, GuideState
from regard.errors import ConfigError
from regard.robots.simulated import SimulatedRobot
from regard.types import MotorFrame

FIELDS = {"name": "milk", "location": "in aisle 3"}


def _drive(robot: SimulatedRobot, guide: Guide, t0: float, t1: float, engaged, dt: float = 0.25):  # type: ignore[no-untyped-def]
    said = []
    t = t0
    while t < t1 - 1e-9:
        t += dt
        robot.apply_motor_frame(MotorFrame(t, {}))
        for line in guide.update(t, engaged(t)):
            said.append((t, line))
    return said


@pytest.fixture
def robot() -> SimulatedRobot:
    r = SimulatedRobot()
    r.connect()
    return r


def test_a_follower_is_led_to_the_place(robot: SimulatedRobot) -> None:
    guide = Guide(robot)
    assert guide.start("milk", 0.0, FIELDS) == ["Follow me, I will show you the milk."]
    trip = robot.navigation_status().route.length_m / robot.navigation.speed_m_s
    said = _drive(robot, guide, 0.0, trip + 1.0, lambda t: True)
    assert [line for _, line in said] == ["This way, it is not far.", "Here we are: the milk."]
    assert said[0][0] == pytest.approx(GuideConfig().on_the_way_after_s, abs=0.25)
    assert said[-1][0] == pytest.approx(trip, abs=0.25)
    assert guide.state is GuideState.ARRIVED and not guide.active


def test_the_robot_waits_for_someone_who_stops_following(robot: SimulatedRobot) -> None:
    """Disengaged from 2 s: after lost_after_s (3 s) the robot stops and says it waits; back at
    8 s it resumes from where it stopped and arrives."""
    guide = Guide(robot, GuideConfig(on_the_way_after_s=float("inf")))
    guide.start("milk", 0.0, FIELDS)
    said = _drive(robot, guide, 0.0, 7.0, lambda t: t < 2.0)
    assert said == [(5.0, "I will wait for you here.")]
    stopped = robot.navigation_status()
    assert stopped.state == "stopped"
    assert _drive(robot, guide, 7.0, 7.5, lambda t: False) == []
    assert robot.navigation_status().pose == stopped.pose  # it did not move while waiting
    said = _drive(robot, guide, 7.5, 40.0, lambda t: True)
    assert said[0] == (7.75, "There you are. This way.")
    assert said[-1][1] == "Here we are: the milk."
    assert [s.value for _, s in guide.history] == ["leading", "waiting", "leading", "arrived"]


def test_too_far_counts_as_not_following(robot: SimulatedRobot) -> None:
    guide = Guide(robot)
    guide.start("milk", 0.0, FIELDS)
    robot.apply_motor_frame(MotorFrame(1.0, {}))
    assert guide.update(1.0, True, distance_m=5.0) == []
    robot.apply_motor_frame(MotorFrame(4.0, {}))
    assert guide.update(4.0, True, distance_m=5.0) == ["I will wait for you here."]


def test_gives_directions_after_waiting_too_long(robot: SimulatedRobot) -> None:
    guide = Guide(robot, GuideConfig(give_up_after_s=5.0))
    guide.start("milk", 0.0, FIELDS)
    said = _drive(robot, guide, 0.0, 12.0, lambda t: False)
    assert [line for _, line in said] == [
        "I will wait for you here.",
        "No problem: you will find the milk in aisle 3.",
    ]
    assert guide.state is GuideState.GAVE_UP


def test_no_route_gives_directions(robot: SimulatedRobot) -> None:
    guide = Guide(robot)
    assert guide.start("caviar", 0.0, {"name": "caviar", "location": "at the deli"}) == [
        "No problem: you will find the caviar at the deli."
    ]
    assert guide.state is GuideState.FAILED and "no place 'caviar'" in guide.message


def test_config_checks() -> None:
    with pytest.raises(ConfigError, match=r"GuideConfig.lost_after_s=-1.0 must be >= 0 s"):
        GuideConfig(lost_after_s=-1.0)


def test_chat_turn_from_request_to_guide(robot: SimulatedRobot) -> None:
    """A typed request names the catalogue entry the guide drives to."""
    chat = Chat("shop", rng=np.random.default_rng(0))
    turn = chat.ask("Where can I get coffee?", 2.0, "you")
    assert turn.entry is not None and turn.entry.name == "coffee"
    guide = Guide(robot)
    guide.start(turn.entry.name, 2.0, {"name": turn.entry.name, **turn.entry.fields})
    assert robot.navigation_status().state == "moving"
    assert chat.ask("what time is it", 3.0).entry is None
