"""Smoke test of bench.guiding: one seeded trip, and its distance-only baseline by hand."""

from __future__ import annotations

import math

import pytest
from bench.guiding import _distance_only, run_seed

from regard.sim.following import FollowConfig


def test_distance_only_baseline_by_hand() -> None:
    """Beyond 3 m from 2.0 s (and out of view at 3.0 s): "not following" at 5.0 s, 3 s later;
    a return within 3 m resets the count."""
    samples = [(0.0, 1.5), (1.0, 3.5), (1.5, 2.0), (2.0, 3.1), (3.0, None), (4.0, math.nan)]
    samples += [(5.0, 4.0), (6.0, 4.0)]
    assert _distance_only(samples, 0.0) == 5.0
    assert _distance_only([(t, 1.0) for t in range(10)], 0.0) is None


@pytest.mark.slow
def test_a_seeded_trip_whose_follower_gives_up() -> None:
    trip = run_seed(0, FollowConfig(give_up_prob=1.0, give_up_after_s=(3.0, 3.0)))
    assert trip is not None and trip.gave_up_t is not None
    assert not trip.route.followed
    assert trip.waiting_t is not None and trip.waiting_t > trip.gave_up_t
