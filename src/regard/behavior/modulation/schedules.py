"""Goal schedules: which goal the environment asks for at each step.

000 §III-B-3 trains one policy for all goals; §IV-A's dynamic mode cycles LGM, MGM and HGM
for 60 s each. A schedule is reset with the episode's generator and then asked for the goal of
each step, so a goal can change inside an episode as it does in Experiment 01.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from regard.behavior.modulation.goals import Goal, parse_goal
from regard.errors import ConfigError

__all__ = ["FixedGoal", "GoalSchedule", "GoalSequence", "RandomGoals", "as_schedule"]


@runtime_checkable
class GoalSchedule(Protocol):
    """The goal of each step of an episode."""

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new episode, drawing any randomness from ``rng``."""
        ...

    def goal(self, step: int) -> Goal:
        """The goal at step ``step`` (0 = the first observation of the episode)."""
        ...


class FixedGoal:
    """The same goal throughout."""

    def __init__(self, goal: Goal | str | int) -> None:
        self.fixed = parse_goal(goal)

    def reset(self, rng: np.random.Generator) -> None:
        """Nothing to draw."""

    def goal(self, step: int) -> Goal:
        """The fixed goal."""
        return self.fixed


class RandomGoals:
    """A uniformly drawn goal for every segment of ``segment_steps`` steps.

    Parameters
    ----------
    segment_steps
        Steps per goal (20 steps of 3 s is Experiment 01's 60 s per mode); ``None``, the
        default, draws one goal per episode.
    """

    def __init__(self, segment_steps: int | None = None) -> None:
        if segment_steps is not None and segment_steps < 1:
            raise ConfigError(f"RandomGoals.segment_steps must be >= 1, got {segment_steps}")
        self.segment_steps = segment_steps
        self._rng = np.random.default_rng(0)
        self._goals: list[Goal] = []

    def reset(self, rng: np.random.Generator) -> None:
        """Forget the drawn goals; new ones come from ``rng``."""
        self._rng = rng
        self._goals = []

    def goal(self, step: int) -> Goal:
        """The goal of the segment that holds ``step``."""
        segment = 0 if self.segment_steps is None else max(step, 0) // self.segment_steps
        while len(self._goals) <= segment:
            self._goals.append(Goal(int(self._rng.integers(len(Goal)))))
        return self._goals[segment]


class GoalSequence:
    """Goals in a fixed order, ``steps_each`` steps each, repeating (Experiment 01's cycle)."""

    def __init__(self, goals: Sequence[Goal | str | int], steps_each: int) -> None:
        if not goals:
            raise ConfigError("GoalSequence needs at least one goal")
        if steps_each < 1:
            raise ConfigError(f"GoalSequence.steps_each must be >= 1, got {steps_each}")
        self.goals = tuple(parse_goal(g) for g in goals)
        self.steps_each = steps_each

    def reset(self, rng: np.random.Generator) -> None:
        """Nothing to draw."""

    def goal(self, step: int) -> Goal:
        """The goal of the block that holds ``step``."""
        return self.goals[(max(step, 0) // self.steps_each) % len(self.goals)]


def as_schedule(value: GoalSchedule | Goal | str | int | None) -> GoalSchedule:
    """A schedule from a schedule, a single goal, or ``None`` (:class:`RandomGoals`)."""
    if value is None:
        return RandomGoals()
    if isinstance(value, GoalSchedule):
        return value
    return FixedGoal(value)
