"""The simulated robot adapter and the spec factory."""

from __future__ import annotations

import pytest

from regard.errors import ConfigError
from regard.robots.base import make_robot
from regard.robots.pepper import PepperRobot
from regard.robots.simulated import SimulatedRobot
from regard.runtime.voice import LadderMute
from regard.types import BehaviorLevels, MotorFrame, Robot


def test_clamps_to_the_model() -> None:
    robot = SimulatedRobot("pepper")
    assert isinstance(robot, Robot)
    assert robot.connect().ok
    robot.apply_motor_frame(MotorFrame(0.0, {"HeadYaw": 5.0}))
    assert robot.state().positions["HeadYaw"] == pytest.approx(2.08567)
    assert robot.clamped == 1


def test_volume_speaks_the_ladder_when_the_voice_is_free() -> None:
    """000 §III-B-1: utterances from "hi" to "look at me" as the volume rises."""
    said: list[tuple[str, float]] = []
    robot = SimulatedRobot(on_say=lambda text, v: said.append((text, v)))
    robot.connect()
    robot.apply_behavior(BehaviorLevels(volume=1))
    robot.apply_behavior(BehaviorLevels(volume=10))  # still saying "hi": not interrupted
    assert said == [("hi", 0.1)]
    robot.apply_motor_frame(MotorFrame(1.0, {}))  # a second later "hi" is over
    robot.apply_behavior(BehaviorLevels(volume=10))
    assert said[-1] == ("look at me!", 1.0)
    assert robot.view().volume == pytest.approx(1.0)
    robot.apply_behavior(BehaviorLevels(volume=0))
    assert len(said) == 2


def test_a_muted_ladder_holds_the_levels_but_says_nothing() -> None:
    """One voice: while 002's dialogue holds a conversation the ladder is muted, the levels
    (loudness included) are still held, and the dialogue's own lines are said."""
    said: list[tuple[str, float]] = []
    robot = SimulatedRobot(on_say=lambda text, v: said.append((text, v)))
    robot.connect()
    assert isinstance(robot, LadderMute)
    robot.mute_ladder(True)
    robot.apply_behavior(BehaviorLevels(head=1, gesture=3, volume=6))
    assert said == []
    assert robot.state().behavior == BehaviorLevels(head=1, gesture=3, volume=6)
    assert robot.say("Hello! How can I help you?", 0.7).ok
    assert said == [("Hello! How can I help you?", 0.7)]
    robot.mute_ladder(False)
    robot.apply_motor_frame(MotorFrame(5.0, {}))  # the greeting is over
    robot.apply_behavior(BehaviorLevels(volume=1))
    assert said[-1] == ("hi", 0.1)


@pytest.mark.parametrize(
    ("spec", "kind"),
    [
        pytest.param("sim", SimulatedRobot, id="sim"),
        pytest.param("sim:bust", SimulatedRobot, id="sim-bust"),
        pytest.param("pepper:10.0.0.2", PepperRobot, id="pepper-ip"),
    ],
)
def test_make_robot(spec: str, kind: type) -> None:
    assert isinstance(make_robot(spec), kind)


def test_pepper_ip_becomes_a_naoqi_url() -> None:
    robot = make_robot("pepper:10.0.0.2")
    assert isinstance(robot, PepperRobot)
    assert robot.config.url == "tcp://10.0.0.2:9559"


def test_unknown_spec() -> None:
    with pytest.raises(ConfigError, match="unknown robot 'nao'; use one of: sim, sim:MODEL"):
        make_robot("nao")
