"""What the robot remembers of the last few steps: the ``"history"`` observation's memory.

A single DGEI 2.0 score is a noisy reading of a person's engagement: over one 3-s window the
gaze of a person whose engagement is steady still swings the score by tens of points. And a
change of levels triggers a novelty response that fades over several seconds, so the score just
after a change says little about where the new levels settle. Neither can be seen in the
``"rich"`` observation (the current and the previous score, the current levels), so a policy
fed only that must react to every swing. :class:`StepHistory` keeps what a controller needs to
average the noise and to wait out a novelty response, the way frame stacking makes Atari frames
Markov for a DQN (Mnih et al., 2015): the last :attr:`StepHistory.depth` scores, the levels of
the step before, and how many steps the levels have stayed unchanged.

:class:`regard.behavior.modulation.loop.GazeLoop` keeps one for the environment and the study
protocols; the runtime's ``ModulationStage`` keeps its own, updated the same way: one
:meth:`StepHistory.record` per step, after the levels were held and scored.
"""

from __future__ import annotations

from collections import deque

from regard.errors import ConfigError
from regard.types import BehaviorLevels

__all__ = ["StepHistory"]


class StepHistory:
    """The last ``depth`` scores, the levels one step ago, and steps since the last change.

    Parameters
    ----------
    depth
        Scores remembered, newest first (>= 2: the current and the previous one).
    """

    def __init__(self, depth: int = 5) -> None:
        if depth < 2:
            raise ConfigError(f"StepHistory.depth must be >= 2, got {depth}")
        self.depth = int(depth)
        self._scores: deque[float] = deque([0.0] * self.depth, maxlen=self.depth)
        self.levels = BehaviorLevels()
        """The levels held during the latest step."""
        self.previous_levels = BehaviorLevels()
        """The levels held during the step before it."""
        self.steps_unchanged = 0
        """Steps since the levels last changed (0: they changed at the latest step)."""

    def reset(self, score: float, levels: BehaviorLevels) -> None:
        """Start a session: every remembered score is ``score``, the levels never changed."""
        self._scores.extend([float(score)] * self.depth)
        self.levels = levels
        self.previous_levels = levels
        self.steps_unchanged = 0

    def record(self, levels: BehaviorLevels, score: float) -> None:
        """One step: ``levels`` were held and scored ``score`` (0-100)."""
        self.steps_unchanged = self.steps_unchanged + 1 if levels == self.levels else 0
        self.previous_levels = self.levels
        self.levels = levels
        self._scores.appendleft(float(score))

    @property
    def scores(self) -> tuple[float, ...]:
        """The remembered scores, newest first, 0-100 (the session's first score repeated
        until there are ``depth`` of them)."""
        return tuple(self._scores)
