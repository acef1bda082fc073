"""StepHistory and the ``"history"`` observation: what the robot remembers of the last steps."""

from __future__ import annotations

import numpy as np
import pytest

from regard.behavior.modulation.env import (
    HISTORY_DEPTH,
    GazeModulationEnv,
    build_observation,
    observation_size,
)
from regard.behavior.modulation.goals import Goal, GoalBands
from regard.behavior.modulation.history import StepHistory
from regard.behavior.modulation.loop import GazeLoop
from regard.errors import ConfigError
from regard.types import BehaviorLevels
from tests.behavior.modulation.doubles import FractionEstimator, ScriptedParticipant


def test_history_keeps_scores_newest_first_and_counts_unchanged_steps() -> None:
    history = StepHistory(depth=3)
    start = BehaviorLevels(1, 2, 3, 4)
    history.reset(40.0, start)
    assert history.scores == (40.0, 40.0, 40.0)
    assert history.steps_unchanged == 0
    history.record(start, 45.0)
    history.record(start, 50.0)
    assert history.scores == (50.0, 45.0, 40.0)
    assert history.steps_unchanged == 2
    assert history.previous_levels == start
    moved = BehaviorLevels(2, 2, 3, 4)
    history.record(moved, 60.0)
    assert history.scores == (60.0, 50.0, 45.0)
    assert (history.levels, history.previous_levels) == (moved, start)
    assert history.steps_unchanged == 0
    history.record(moved, 61.0)
    assert history.steps_unchanged == 1
    assert history.previous_levels == moved


def test_history_needs_two_scores() -> None:
    with pytest.raises(ConfigError, match="depth must be >= 2, got 1"):
        StepHistory(depth=1)


def test_history_observation_by_hand() -> None:
    """Category, levels / span, 5 scores / 100 (clipped), previous levels / span, unchanged / 4."""
    history = StepHistory()
    before = BehaviorLevels(0, 2, 5, 10)
    now = BehaviorLevels(1, 2, 5, 10)
    history.reset(20.0, before)
    history.record(before, 30.0)
    history.record(now, 104.0)  # a score above 100 is clipped to 1
    obs = build_observation(
        "history",
        score=104.0,
        previous_score=30.0,
        levels=now,
        goal=Goal.LOW,
        bands=GoalBands(),
        history=history,
    )
    expected = [0, 0, 1, 0.5, 0.5, 0.5, 1.0, 1.0, 0.3, 0.2, 0.2, 0.2, 0.0, 0.5, 0.5, 1.0, 0.0]
    np.testing.assert_allclose(obs["observation"], expected, rtol=1e-6)
    assert obs["observation"].shape == (observation_size("history"),)
    assert observation_size("history") == 3 + 4 + HISTORY_DEPTH + 4 + 1


def test_history_observation_needs_a_history() -> None:
    with pytest.raises(ConfigError, match="'history' observation needs the StepHistory"):
        build_observation(
            "history",
            score=1.0,
            previous_score=1.0,
            levels=BehaviorLevels(),
            goal=Goal.LOW,
            bands=GoalBands(),
        )


def test_loop_records_one_step_per_hold_after_the_warm_up() -> None:
    loop = GazeLoop(ScriptedParticipant(), estimator=FractionEstimator())  # type: ignore[arg-type]
    loop.reset(np.random.default_rng(0), BehaviorLevels(head=1))
    assert loop.history.scores == (loop.score,) * HISTORY_DEPTH
    loop.hold(BehaviorLevels(head=2), 3.0)
    assert loop.history.scores[0] == loop.score
    assert loop.history.previous_levels == BehaviorLevels(head=1)
    assert loop.history.steps_unchanged == 0


def test_env_history_observation_sees_the_last_action() -> None:
    env = GazeModulationEnv(
        ScriptedParticipant(),  # type: ignore[arg-type]
        observation="history",
        estimator=FractionEstimator(),
        goal_schedule=Goal.MEDIUM,
    )
    env.reset(seed=0)
    obs, *_ = env.step(80)  # every dimension +1 from the inactive levels
    levels, previous = obs["observation"][3:7], obs["observation"][12:16]
    np.testing.assert_allclose(levels - previous, [1 / 2, 1 / 4, 1 / 10, 1 / 10], rtol=1e-6)
    assert obs["observation"][16] == 0.0
    obs, *_ = env.step(40)  # keep
    assert obs["observation"][16] == pytest.approx(0.25)
