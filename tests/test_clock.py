"""Clocks: simulated time jumps and never goes back; wall time sleeps the remainder."""

from __future__ import annotations

import pytest

from regard.errors import ConfigError
from regard.runtime.clock import SimulatedClock, WallClock
from regard.types import Clock


def test_simulated_clock_jumps_forward_only() -> None:
    clock = SimulatedClock(1.0)
    clock.sleep_until(2.5)
    assert clock.now() == 2.5
    clock.sleep_until(2.0)
    assert clock.now() == 2.5
    clock.advance(0.5)
    assert clock.now() == 3.0
    with pytest.raises(ConfigError, match="dt >= 0"):
        clock.advance(-1.0)
    assert isinstance(clock, Clock)


def test_wall_clock_sleeps_only_the_remaining_time() -> None:
    now = [100.0]
    slept: list[float] = []
    clock = WallClock(monotonic=lambda: now[0], sleep=slept.append)
    now[0] = 100.25
    assert clock.now() == pytest.approx(0.25)
    clock.sleep_until(1.0)
    clock.sleep_until(0.1)
    assert slept == [pytest.approx(0.75)]
