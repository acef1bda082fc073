"""Scripted test doubles for the modulation tests: a participant and a score estimator."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from regard.types import BehaviorLevels, GazeSample


class ScriptedParticipant:
    """Looks at the robot with a probability that grows with the robot's behaviour intensity.

    ``p(robot) = clip(bias + gain * intensity, 0, 1)`` with intensity the ``weights``-weighted
    mean of the four levels scaled to [0, 1]; samples at ``rate_hz``, AOI ``robot_head`` or
    ``screen``.
    """

    def __init__(
        self,
        bias: float = 0.0,
        gain: float = 1.0,
        rate_hz: float = 30.0,
        weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0),
    ) -> None:
        self.bias = bias
        self.gain = gain
        self.weights = np.asarray(weights, dtype=np.float64)
        self.rate_hz = rate_hz
        self._rng = np.random.default_rng(0)
        self.calls = 0

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self.calls = 0

    def p_robot(self, behavior: BehaviorLevels) -> float:
        scaled = np.asarray(behavior.as_tuple()) / np.array([2.0, 4.0, 10.0, 10.0])
        intensity = float(np.dot(scaled, self.weights) / self.weights.sum())
        return float(np.clip(self.bias + self.gain * intensity, 0.0, 1.0))

    def respond(self, behavior: BehaviorLevels, t: float, dt: float) -> list[GazeSample]:
        self.calls += 1
        n = round(dt * self.rate_hz)
        at_robot = self._rng.random(n) < self.p_robot(behavior)
        return [
            GazeSample(t=t + i / self.rate_hz, person_id="p", aoi="robot_head" if r else "screen")
            for i, r in enumerate(at_robot)
        ]


@dataclass(frozen=True)
class _Score:
    t: float
    score: float


class FractionEstimator:
    """Score = 100 x the fraction of robot-AOI samples in each batch (a stand-in for DGEI)."""

    def __init__(self) -> None:
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def update_many(self, samples: Sequence[GazeSample]) -> list[_Score]:
        if not samples:
            return []
        hits = sum(1 for s in samples if s.aoi is not None and s.aoi.startswith("robot"))
        return [_Score(samples[-1].t, 100.0 * hits / len(samples))]
