"""The session's stages on a bare bus: animation fallback, robot forwarding, modulation reward."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest

from regard.animation.model import load_robot_model
from regard.animation.stack import AnimationState
from regard.behavior.modulation.actions import KEEP
from regard.behavior.modulation.policy import Observation
from regard.behavior.selection import SelectionState
from regard.behavior.selection.output import GazeTargets, SelectionOutput
from regard.engagement.dgei import DGEIComponents, DGEIScore, EngagementCategory
from regard.robots.simulated import SimulatedRobot
from regard.runtime.bus import Bus
from regard.runtime.stages import AnimationStage, GoalTimeline, ModulationStage, RobotStage
from regard.types import BehaviorLevels, MotorFrame


def _engage(t: float) -> SelectionOutput:
    targets = GazeTargets((1.5, 0.05, 1.5), (1.5, -0.05, 1.5), (1.5, 0.0, 1.45))
    return SelectionOutput(t, SelectionState.ENGAGE, "p1", 0.4, 1.0, targets, 0.0)


def test_animation_follows_selection_and_idles_on_a_stall() -> None:
    bus = Bus()
    stalled = [False]
    stage = AnimationStage(
        bus, load_robot_model("pepper"), np.random.default_rng(0), is_stalled=lambda: stalled[0]
    )
    stage.step(0.0)
    assert stage.stack.state is AnimationState.READ  # nothing selected yet: idle layers
    bus.publish("/selection", 0.01, _engage(0.01))
    stage.step(0.01)
    assert stage.stack.state is AnimationState.ENGAGE
    stalled[0] = True
    stage.step(0.02)
    assert stage.stack.state is AnimationState.READ  # L0-L2 only while the source is stalled
    stalled[0] = False
    stage.step(0.03)
    assert stage.stack.state is AnimationState.ENGAGE
    motor = bus.latest("/motor")
    assert motor is not None and motor.t == 0.03
    assert set(motor.payload.positions) >= {"HeadYaw", "HeadPitch"}


def test_robot_stage_forwards_changes_and_idles_on_a_stall() -> None:
    bus = Bus()
    robot = SimulatedRobot()
    robot.connect()
    stalled = [False]
    stage = RobotStage(bus, robot, is_stalled=lambda: stalled[0])
    bus.publish("/levels", 0.0, BehaviorLevels(head=2, navigation=3))
    bus.publish("/motor", 0.0, MotorFrame(0.0, {"HeadYaw": 0.3}))
    stage.step(0.0)
    state = robot.state()
    assert state.behavior == BehaviorLevels(head=2, navigation=3)
    assert state.positions["HeadYaw"] == pytest.approx(0.3)
    stalled[0] = True
    stage.step(0.01)
    assert robot.state().behavior == BehaviorLevels()
    stalled[0] = False
    stage.step(0.02)
    assert robot.state().behavior == BehaviorLevels(head=2, navigation=3)
    assert stage.failed == 0


class Keep:
    kind: ClassVar[str] = "keep"

    def act(self, observation: Observation) -> int:
        return KEEP

    def reset(self) -> None:
        pass


def _score(t: float, value: float, person: str = "p0") -> DGEIScore:
    components = DGEIComponents(90, *([0.0] * 9))
    return DGEIScore(t, value, value, EngagementCategory.MEDIUM, components, person)


def test_modulation_rewards_progress_with_eq_4() -> None:
    """000 eq. (2)-(4), goal high [67, 100]: G* = 83.5; 40 -> 50 closes D by 10: R = 10 / 2."""
    bus = Bus()
    stage = ModulationStage(bus, Keep(), GoalTimeline(((0.0, "high"),)), person_id="p0", step_s=3.0)
    stage.step(0.0)  # no score yet: nothing happens
    assert bus.latest("/action") is None
    bus.publish("/dgei", 1.0, _score(1.0, 40.0))
    stage.step(3.0)
    first = bus.latest("/action")
    assert first is not None and first.payload.reward == -2.0  # first step: no change
    bus.publish("/dgei", 4.0, _score(4.0, 50.0))
    bus.publish("/dgei", 5.0, _score(5.0, 20.0, person="p1"))  # not the modulated person
    stage.step(6.0)
    record = bus.latest("/action")
    assert record is not None
    assert (record.payload.previous_score, record.payload.score) == (40.0, 50.0)
    assert record.payload.reward == pytest.approx(5.0)
    assert record.payload.delta == (0, 0, 0, 0)
    bus.publish("/dgei", 8.0, _score(8.0, 70.0))
    stage.step(9.0)
    assert bus.latest("/action").payload.reward == 50.0  # type: ignore[union-attr]


def test_every_policy_step_reaches_the_robot_even_unchanged() -> None:
    """000 §III-B: one action per step; a kept gesture level is performed again."""
    bus = Bus()
    said: list[str] = []
    robot = SimulatedRobot(on_say=lambda text, v: said.append(text))
    robot.connect()
    stage = RobotStage(bus, robot)
    for step in range(3):
        bus.publish("/levels", 3.0 * step, BehaviorLevels(volume=2))
        stage.step(3.0 * step)
        stage.step(3.0 * step + 0.01)  # nothing new: nothing sent
        robot.advance(3.0 * step + 2.9)  # the voice is free again
    assert said == ["hello there"] * 3


class Recorder(Keep):
    observation_mode = "history"

    def __init__(self) -> None:
        self.seen: list[Observation] = []

    def act(self, observation: Observation) -> int:
        self.seen.append(observation)
        return KEEP


def test_modulation_feeds_a_history_policy_the_scores_it_saw() -> None:
    """The runtime keeps the same StepHistory as GazeLoop: newest score first, one per step."""
    bus = Bus()
    policy = Recorder()
    stage = ModulationStage(bus, policy, GoalTimeline(((0.0, "medium"),)), person_id="p0")
    for k, value in enumerate((40.0, 50.0, 20.0)):
        bus.publish("/dgei", 3.0 * k + 1.0, _score(3.0 * k + 1.0, value))
        stage.step(3.0 * k + 3.0)
    scores = [obs["observation"][7:12].tolist() for obs in policy.seen]
    assert scores[0] == pytest.approx([0.4] * 5)
    assert scores[2] == pytest.approx([0.2, 0.5, 0.4, 0.4, 0.4])
    assert policy.seen[2]["observation"][16] == pytest.approx(0.5)  # kept twice: 2 / 4
