"""The 81-action bijection and the level update of 000 §III-B-1."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given
from hypothesis import strategies as st

from regard.behavior.modulation.actions import (
    DELTAS,
    KEEP,
    N_ACTIONS,
    action_label,
    action_to_delta,
    apply_action,
    delta_to_action,
)
from regard.errors import ConfigError
from regard.types import BEHAVIOR_BOUNDS, BehaviorLevels


def test_there_are_81_distinct_deltas_covering_every_combination() -> None:
    assert N_ACTIONS == 81
    assert {tuple(int(v) for v in row) for row in DELTAS} == set(
        itertools.product((-1, 0, 1), repeat=4)
    )


@pytest.mark.parametrize(
    ("action", "delta"),
    [
        pytest.param(0, (-1, -1, -1, -1), id="first-all-down"),
        pytest.param(40, (0, 0, 0, 0), id="keep"),
        pytest.param(80, (1, 1, 1, 1), id="last-all-up"),
        pytest.param(27 * 2 + 9 + 3 + 1, (1, 0, 0, 0), id="head-up-only"),
        pytest.param(27 + 9 + 3 + 0, (0, 0, 0, -1), id="volume-down-only"),
        pytest.param(0 + 18 + 3 + 2, (-1, 1, 0, 1), id="mixed"),
    ],
)
def test_action_to_delta_by_hand(action: int, delta: tuple[int, int, int, int]) -> None:
    assert action_to_delta(action) == delta
    assert delta_to_action(delta) == action


def test_keep_is_the_zero_delta() -> None:
    assert action_to_delta(KEEP) == (0, 0, 0, 0)
    assert action_label(KEEP) == "0000"
    assert action_label(80) == "++++"
    assert action_label(delta_to_action((-1, 1, 0, 1))) == "-+0+"


@given(st.integers(0, 80))
def test_round_trip(action: int) -> None:
    assert delta_to_action(action_to_delta(action)) == action


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        pytest.param(81, "action 81 is outside 0..80", id="too-high"),
        pytest.param(-1, "action -1 is outside 0..80", id="negative"),
        pytest.param(1.5, "an action must be an integer 0..80, got 1.5", id="float"),
        pytest.param(True, "an action must be an integer 0..80, got True", id="bool"),
    ],
)
def test_bad_action_raises(bad: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace(".", r"\.").replace("(", r"\(")):
        action_to_delta(bad)  # type: ignore[arg-type]


def test_bad_delta_raises() -> None:
    with pytest.raises(ConfigError, match=r"four values in \{-1, 0, \+1\}, got \(2, 0, 0, 0\)"):
        delta_to_action((2, 0, 0, 0))
    with pytest.raises(ConfigError, match="four values"):
        delta_to_action((0, 0, 0))


@pytest.mark.parametrize(
    ("levels", "action", "expected"),
    [
        pytest.param((1, 2, 5, 5), 80, (2, 3, 6, 6), id="all-up"),
        pytest.param((2, 4, 10, 10), 80, (2, 4, 10, 10), id="clipped-at-top"),
        pytest.param((0, 0, 0, 0), 0, (0, 0, 0, 0), id="clipped-at-bottom"),
        pytest.param((0, 2, 0, 3), delta_to_action((1, -1, 0, -1)), (1, 1, 0, 2), id="mixed"),
    ],
)
def test_apply_action_clips_at_bounds(
    levels: tuple[int, int, int, int], action: int, expected: tuple[int, int, int, int]
) -> None:
    assert apply_action(BehaviorLevels(*levels), action).as_tuple() == expected


@given(
    st.tuples(*(st.integers(lo, hi) for lo, hi in BEHAVIOR_BOUNDS.values())),
    st.integers(0, 80),
)
def test_apply_action_moves_at_most_one_unit_and_stays_in_bounds(
    levels: tuple[int, int, int, int], action: int
) -> None:
    after = apply_action(BehaviorLevels(*levels), action).as_tuple()
    for before_v, after_v, (lo, hi) in zip(levels, after, BEHAVIOR_BOUNDS.values(), strict=True):
        assert abs(after_v - before_v) <= 1
        assert lo <= after_v <= hi
