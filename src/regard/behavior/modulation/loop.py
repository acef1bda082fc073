"""The closed loop of one step: hold behaviour levels, collect gaze, update DGEI 2.0.

This is what the environment, the study protocols and online training share: the robot holds
its levels for ``step_s`` seconds, the participant's gaze samples of that interval go through
the streaming DGEI 2.0 estimator (000 §III-A), and the latest score is the new state. With a
:class:`regard.types.Clock` the loop waits for the interval to pass (a wall clock for a live
robot and camera, a simulated clock in simulation); with a :class:`regard.types.Robot` it sends
the levels to the robot first.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from regard.behavior.modulation.history import StepHistory
from regard.types import BehaviorLevels, Clock, GazeSample, Participant, Robot

__all__ = ["GazeLoop", "ScoreEstimator"]

logger = logging.getLogger(__name__)


class ScoreEstimator(Protocol):
    """What the loop needs of an engagement estimator: :class:`regard.engagement.dgei.DGEI`."""

    def update_many(self, samples: Sequence[GazeSample]) -> list[Any]:
        """Consume samples, returning the scores that became due."""
        ...

    def reset(self) -> None:
        """Forget all samples."""
        ...


class GazeLoop:
    """Hold levels, collect a participant's gaze and score it with DGEI 2.0.

    Parameters
    ----------
    participant
        Whose gaze responds to the robot.
    estimator
        The engagement estimator; default a fresh :class:`regard.engagement.dgei.DGEI` with
        its default configuration (000 §III-A, W = 3 s).
    warmup_s
        Seconds of gaze collected at the initial levels on :meth:`reset`, so that the first
        observation already has a score; default the estimator's window (3 s).
    clock
        Session time source; ``None`` runs as fast as the CPU allows (simulation).
    robot
        Receives the levels before each interval; ``None`` for pure simulation.

    Attributes
    ----------
    t
        Session time at the end of the last interval, seconds.
    score, previous_score
        The latest smoothed DGEI score and the one before the last interval, 0-100 (0 until the
        estimator has produced a score).
    history
        The last few steps' scores and levels (:class:`StepHistory`), one record per
        :meth:`hold` after :meth:`reset`.
    """

    def __init__(
        self,
        participant: Participant,
        *,
        estimator: ScoreEstimator | None = None,
        warmup_s: float | None = None,
        clock: Clock | None = None,
        robot: Robot | None = None,
    ) -> None:
        if estimator is None:
            from regard.engagement.dgei import DGEI

            estimator = DGEI()
        self.participant = participant
        self.estimator = estimator
        window = getattr(getattr(estimator, "config", None), "window_s", 3.0)
        self.warmup_s = float(window if warmup_s is None else warmup_s)
        self.clock = clock
        self.robot = robot
        self.levels = BehaviorLevels()
        self.t = 0.0
        self.score = 0.0
        self.previous_score = 0.0
        self.history = StepHistory()
        self._origin = 0.0

    def reset(self, rng: np.random.Generator, levels: BehaviorLevels | None = None) -> float:
        """Start a session at ``levels`` (default the inactive levels) and return the score."""
        self.participant.reset(rng)
        self.estimator.reset()
        self.levels = BehaviorLevels() if levels is None else levels
        self.t = 0.0
        self.score = 0.0
        self._origin = 0.0 if self.clock is None else self.clock.now()
        if self.warmup_s > 0:
            self.hold(self.levels, self.warmup_s)
        self.previous_score = self.score
        self.history.reset(self.score, self.levels)
        return self.score

    def hold(self, levels: BehaviorLevels, duration_s: float) -> list[Any]:
        """Hold ``levels`` for ``duration_s`` seconds; return the estimator's new scores.

        Bad samples (a time that is not finite or goes backwards) are the estimator's to drop
        and count (``DGEI.stats``); the loop passes the participant's samples on unfiltered.
        """
        self.levels = levels
        if self.robot is not None:
            result = self.robot.apply_behavior(levels)
            if not result.ok:
                logger.warning("robot refused levels %s: %s", levels, result.message)
        if self.clock is not None:
            self.clock.sleep_until(self._origin + self.t + duration_s)
        samples = self.participant.respond(levels, self.t, duration_s)
        scores = self.estimator.update_many(samples)
        self.t += duration_s
        self.previous_score = self.score
        if scores:
            self.score = float(scores[-1].score)
        self.history.record(levels, self.score)
        return scores
