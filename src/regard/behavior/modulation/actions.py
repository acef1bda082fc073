"""The 81 behaviour-delta actions of 000 §III-B-1 and their effect on the behaviour levels.

000 §III-B-1: "This space comprises 81 discrete actions (3^4), each representing a unique
combination of incremental modifications to the four parameters: head movement (δ_h),
navigation (δ_n), gesture (δ_m), and vocal volume (δ_v). Each parameter can vary by -1, 0, +1
units per time step."

The bijection used here reads an action index as a four-digit base-3 number, head first, each
digit being ``delta + 1``::

    action = 27 (δ_h + 1) + 9 (δ_n + 1) + 3 (δ_m + 1) + (δ_v + 1)

so action 0 is (-1, -1, -1, -1), :data:`KEEP` = 40 is (0, 0, 0, 0) and 80 is (+1, +1, +1, +1).
Levels are clipped at the bounds of :data:`regard.types.BEHAVIOR_BOUNDS`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError
from regard.types import BEHAVIOR_BOUNDS, BehaviorLevels

__all__ = [
    "DELTAS",
    "DIMENSIONS",
    "KEEP",
    "LEVEL_HIGH",
    "LEVEL_LOW",
    "N_ACTIONS",
    "action_label",
    "action_to_delta",
    "apply_action",
    "apply_delta",
    "delta_to_action",
]

DIMENSIONS: tuple[str, ...] = ("head", "navigation", "gesture", "volume")
"""The four behaviour dimensions, in the order of the action digits (000 §III-B-1)."""

N_ACTIONS = 3 ** len(DIMENSIONS)
"""81 actions: every combination of -1/0/+1 on four dimensions."""

KEEP = 40
"""The action that keeps every level: delta (0, 0, 0, 0)."""

_PLACE = np.array([27, 9, 3, 1], dtype=np.int64)


def _all_deltas() -> npt.NDArray[np.int64]:
    index = np.arange(N_ACTIONS, dtype=np.int64)
    digits = (index[:, None] // _PLACE[None, :]) % 3
    deltas = digits - 1
    deltas.setflags(write=False)
    return deltas


DELTAS: npt.NDArray[np.int64] = _all_deltas()
"""``DELTAS[a]`` is the (δ_h, δ_n, δ_m, δ_v) of action ``a``; shape (81, 4), read-only."""

LEVEL_LOW: npt.NDArray[np.int64] = np.array([BEHAVIOR_BOUNDS[d][0] for d in DIMENSIONS])
"""Lower bound of each dimension, in :data:`DIMENSIONS` order."""

LEVEL_HIGH: npt.NDArray[np.int64] = np.array([BEHAVIOR_BOUNDS[d][1] for d in DIMENSIONS])
"""Upper bound of each dimension, in :data:`DIMENSIONS` order."""


def _check_action(action: int) -> int:
    if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
        raise ConfigError(f"an action must be an integer 0..{N_ACTIONS - 1}, got {action!r}")
    if not 0 <= int(action) < N_ACTIONS:
        raise ConfigError(f"action {action} is outside 0..{N_ACTIONS - 1}")
    return int(action)


def action_to_delta(action: int) -> tuple[int, int, int, int]:
    """The (δ_h, δ_n, δ_m, δ_v) deltas of ``action`` (000 §III-B-1).

    Raises
    ------
    ConfigError
        If ``action`` is not an integer in 0..80.
    """
    row = DELTAS[_check_action(action)]
    return (int(row[0]), int(row[1]), int(row[2]), int(row[3]))


def delta_to_action(delta: tuple[int, ...] | list[int]) -> int:
    """The action index of a (δ_h, δ_n, δ_m, δ_v) delta, each -1, 0 or +1.

    Raises
    ------
    ConfigError
        If the delta does not have four entries in {-1, 0, +1}.
    """
    if len(delta) != len(DIMENSIONS) or any(
        isinstance(d, bool) or d not in (-1, 0, 1) for d in delta
    ):
        raise ConfigError(f"a delta needs four values in {{-1, 0, +1}}, got {tuple(delta)!r}")
    return int(np.dot(np.asarray(delta, dtype=np.int64) + 1, _PLACE))


def apply_delta(levels: BehaviorLevels, delta: tuple[int, ...]) -> BehaviorLevels:
    """``levels`` moved by ``delta`` (any integers) and clipped at the bounds."""
    moved = np.clip(np.asarray(levels.as_tuple()) + np.asarray(delta), LEVEL_LOW, LEVEL_HIGH)
    return BehaviorLevels(*(int(v) for v in moved))


def apply_action(levels: BehaviorLevels, action: int) -> BehaviorLevels:
    """The behaviour levels after ``action``: each level moves by its delta, clipped at its bounds.

    000 §III-B-1: head 0-2, navigation 0-4, gesture 0-10, volume 0-10; a delta that would leave
    a range leaves the level at the bound.

    Examples
    --------
    >>> apply_action(BehaviorLevels(head=2, navigation=2, gesture=0, volume=5), 80)
    BehaviorLevels(head=2, navigation=3, gesture=1, volume=6)
    """
    return apply_delta(levels, action_to_delta(action))


def action_label(action: int) -> str:
    """The paper's "four digit vector" of an action's deltas (000 Figs. 4, 6, 8): ``"+0-+"``."""
    return "".join("-0+"[d + 1] for d in action_to_delta(action))
