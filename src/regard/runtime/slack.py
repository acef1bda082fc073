"""The real-time loop's slack: when its tick has just ended, so that other threads can work then.

On the wall clock the animation and robot loop ticks at 100 Hz on its own thread and takes a
few tenths of a millisecond of each 10-ms period. Python runs one thread at a time (the GIL),
so a thread that holds the interpreter when a tick falls due delays it, by up to the switch
interval (5 ms) for pure-Python work and for as long as a C call runs (a JSON encoder, say).
A thread with periodic work of its own, such as the operator console building an update ten
times a second, can avoid that altogether by doing its work right after a tick: it waits on
:meth:`TickSlack.wait`, which returns as the loop finishes a tick, and then has most of a
period (9.7 ms at 0.3 ms a tick) before the next one is due.

The loop pays one attribute read per tick while nobody waits, and one notify while somebody
does. No library does this for CPython threads; it is a condition variable and a counter.
"""

from __future__ import annotations

import threading

__all__ = ["WAIT_S", "TickSlack"]

WAIT_S = 0.05
"""How long periodic work waits for a tick before going ahead anyway (s): five periods of the
100-Hz loop; a paused or ended session has no ticks."""


class TickSlack:
    """Tells waiting threads that the real-time loop has just finished a tick.

    Examples
    --------
    >>> slack = TickSlack()
    >>> slack.wait(0.001)  # no loop ticking: times out
    False
    >>> slack.ticks
    0
    """

    def __init__(self) -> None:
        self._condition = threading.Condition(threading.Lock())
        self._waiting = 0
        self.ticks = 0
        """Ticks announced while somebody waited (not every tick: a tick nobody waits for is
        not counted, so the loop pays nothing for it)."""

    @property
    def waiting(self) -> int:
        """Threads waiting now."""
        return self._waiting

    def tick_done(self) -> None:
        """Announce the end of a tick (called by the real-time loop, after its stages)."""
        if not self._waiting:  # read without the lock: a waiter that arrives now gets the next
            return
        with self._condition:
            self.ticks += 1
            self._condition.notify_all()

    def wait(self, timeout_s: float) -> bool:
        """Block until the next tick ends; ``False`` after ``timeout_s`` (s) without one (no
        real-time loop running: a recording played back, a session not started or ended)."""
        with self._condition:
            self._waiting += 1
            try:
                start = self.ticks
                return self._condition.wait_for(lambda: self.ticks != start, timeout_s)
            finally:
                self._waiting -= 1
