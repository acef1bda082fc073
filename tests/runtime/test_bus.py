"""The in-process bus: latest value, bounded queues that drop the oldest, taps."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from regard.errors import ConfigError
from regard.runtime.bus import Bus, Envelope


def test_latest_is_the_newest_message() -> None:
    bus = Bus()
    assert bus.latest("gaze") is None
    bus.publish("gaze", 0.0, "a")
    bus.publish("gaze", 0.1, "b")
    latest = bus.latest("gaze")
    assert latest == Envelope("gaze", 0.1, "b")
    assert bus.counts == {"gaze": 2}


def test_subscription_sees_only_later_messages_in_order() -> None:
    bus = Bus()
    bus.publish("t", 0.0, 0)
    sub = bus.subscribe("t", maxlen=10)
    for i in range(1, 4):
        bus.publish("t", float(i), i)
    bus.publish("other", 9.0, 9)
    assert [e.payload for e in sub.drain()] == [1, 2, 3]
    assert len(sub) == 0


@given(n=st.integers(0, 200), maxlen=st.integers(1, 50))
def test_bounded_queue_keeps_the_newest_and_counts_the_dropped(n: int, maxlen: int) -> None:
    bus = Bus()
    sub = bus.subscribe("t", maxlen=maxlen)
    for i in range(n):
        bus.publish("t", float(i), i)
    kept = [e.payload for e in sub]
    assert kept == list(range(max(0, n - maxlen), n))
    assert sub.dropped == max(0, n - maxlen) == bus.dropped


def test_tap_sees_every_topic() -> None:
    bus = Bus()
    seen: list[str] = []
    bus.tap(lambda e: seen.append(e.topic))
    bus.publish("a", 0.0, 1)
    bus.publish("b", 0.0, 2)
    assert seen == ["a", "b"]


def test_maxlen_must_be_positive() -> None:
    with pytest.raises(ConfigError, match="subscription to 'x' needs maxlen >= 1, got 0"):
        Bus().subscribe("x", maxlen=0)
