"""The simulated robot: limits, velocity, levels and the spec factory."""

from __future__ import annotations

import pytest

from regard.errors import ConfigError
from regard.robots.base import make_robot
from regard.robots.pepper import PepperRobot
from regard.robots.simulated import SimulatedRobot
from regard.types import BehaviorLevels, MotorFrame, Robot


def test_follows_within_range_and_velocity() -> None:
    robot = SimulatedRobot("pepper")
    assert isinstance(robot, Robot)
    assert robot.connect().ok
    robot.apply_motor_frame(MotorFrame(0.0, {"HeadYaw": 0.0}))
    robot.apply_motor_frame(MotorFrame(0.01, {"HeadYaw": 5.0}))  # past the limit, too fast
    yaw = robot.state().positions["HeadYaw"]
    assert yaw == pytest.approx(7.33998 * 0.01)  # max_velocity * dt
    assert (robot.clamped, robot.rate_limited) == (1, 1)
    for i in range(2, 100):
        robot.apply_motor_frame(MotorFrame(i * 0.01, {"HeadYaw": 5.0}))
    assert robot.state().positions["HeadYaw"] == pytest.approx(2.08567)


def test_nan_and_unknown_dofs_are_skipped() -> None:
    robot = SimulatedRobot()
    robot.connect()
    robot.apply_motor_frame(MotorFrame(0.0, {"HeadYaw": float("nan"), "tail": 1.0}))
    assert robot.state().positions["HeadYaw"] == 0.0


def test_levels_move_the_base_and_speak() -> None:
    said: list[tuple[str, float]] = []
    robot = SimulatedRobot(on_say=lambda text, v: said.append((text, v)))
    assert not robot.apply_behavior(BehaviorLevels()).ok  # not connected
    robot.connect()
    robot.apply_behavior(BehaviorLevels(navigation=4, volume=10))
    state = robot.state()
    assert state.positions["base_x"] == pytest.approx(0.15)
    assert state.speaking == "look at me!"
    assert said == [("look at me!", 1.0)]
    robot.rest()
    assert robot.state().behavior == BehaviorLevels()
    assert robot.state().positions["base_x"] == 0.0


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
