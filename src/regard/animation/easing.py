"""Easing curves: how a move goes from 0 to 1 over normalised time (001 §I "slow in and slow out").

Each curve maps normalised time ``tau`` in [0, 1] to progress in [0, 1] with ``f(0) = 0`` and
``f(1) = 1``; inputs outside [0, 1] are clamped, so a curve never overshoots its end points and a
move built on it never leaves the interval between its start and its goal.
"""

from __future__ import annotations

import enum
import math

__all__ = ["Easing", "ease"]


class Easing(enum.Enum):
    """The easing curves a move can use.

    ``LINEAR`` constant speed; ``SMOOTHSTEP`` cubic 3τ²-2τ³ (zero end velocity);
    ``MIN_JERK`` quintic 10τ³-15τ⁴+6τ⁵ (zero end velocity and acceleration, the minimum-jerk
    profile of human reaching and of gaze controllers); ``SINE`` half a cosine;
    ``STEP`` jumps to the goal at τ > 0 (for instantaneous cuts).
    """

    LINEAR = "linear"
    SMOOTHSTEP = "smoothstep"
    MIN_JERK = "min_jerk"
    SINE = "sine"
    STEP = "step"

    def __call__(self, tau: float) -> float:
        """Progress in [0, 1] at normalised time ``tau`` (clamped into [0, 1])."""
        return ease(self, tau)


def ease(easing: Easing, tau: float) -> float:
    """Progress of ``easing`` at normalised time ``tau``; NaN stays NaN."""
    if tau <= 0.0:
        return 0.0
    if tau >= 1.0:
        return 1.0
    if easing is Easing.MIN_JERK:
        return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
    if easing is Easing.SMOOTHSTEP:
        return tau * tau * (3.0 - 2.0 * tau)
    if easing is Easing.LINEAR:
        return tau
    if easing is Easing.SINE:
        return 0.5 - 0.5 * math.cos(math.pi * tau)
    if easing is Easing.STEP:
        return 1.0 if tau > 0.0 else 0.0
    return tau  # NaN falls through every comparison above
