"""The real-time loop's slack: waiters wake as a tick ends; the loop pays nothing unwatched."""

from __future__ import annotations

import threading
import time

from regard.runtime.config import SessionConfig
from regard.runtime.session import Session
from regard.runtime.slack import TickSlack


class Ticker:
    """A stand-in real-time loop: announces a tick every millisecond until stopped."""

    def __init__(self, slack: TickSlack) -> None:
        self.slack = slack
        self.stopped = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stopped.wait(0.001):
            self.slack.tick_done()

    def stop(self) -> None:
        self.stopped.set()
        self.thread.join(5.0)


def test_a_tick_nobody_waits_for_is_not_counted() -> None:
    slack = TickSlack()
    for _ in range(100):
        slack.tick_done()
    assert slack.ticks == 0 and slack.waiting == 0


def test_without_a_loop_the_wait_times_out() -> None:
    slack = TickSlack()
    start = time.monotonic()
    assert slack.wait(0.05) is False
    assert time.monotonic() - start >= 0.04
    assert slack.waiting == 0


def test_waiters_wake_as_a_tick_ends() -> None:
    slack = TickSlack()
    ticker = Ticker(slack)
    try:
        woken = [slack.wait(10.0) for _ in range(5)]
    finally:
        ticker.stop()
    assert woken == [True] * 5
    assert slack.ticks >= 5 and slack.waiting == 0


def test_every_waiter_of_one_tick_wakes() -> None:
    slack = TickSlack()
    results: list[bool] = []
    waiters = [threading.Thread(target=lambda: results.append(slack.wait(10.0))) for _ in range(3)]
    for waiter in waiters:
        waiter.start()
    deadline = time.monotonic() + 5.0
    while slack.waiting < 3 and time.monotonic() < deadline:
        time.sleep(0.001)
    slack.tick_done()
    for waiter in waiters:
        waiter.join(5.0)
    assert results == [True, True, True] and slack.ticks == 1


def test_a_wall_clock_session_announces_its_animation_ticks() -> None:
    config = SessionConfig(policy="heuristic", clock="wall", duration_s=1.0, record=False)
    session = Session(config)
    runner = threading.Thread(target=session.run)
    runner.start()
    try:
        woken = [session.slack.wait(30.0) for _ in range(3)]
    finally:
        session.stop()
        runner.join(10.0)
    assert woken == [True, True, True]
