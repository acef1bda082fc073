"""A robot connection that is watched, reconnected within a bounded window, or given up cleanly.

A live session (``regard train --online``, ``regard experiment --source``, ``regard calibrate``)
must never carry on as if a robot that dropped off the network were still there, nor spin
forever trying to reach it. :class:`ReconnectingRobot` wraps any :class:`regard.types.Robot` and

1. detects a lost connection: ``state().connected`` turns false (for Pepper, the ``qi`` session
   reports the socket closed), or a command fails while the state says disconnected;
2. retries ``connect()`` with an exponential backoff (``initial_s`` doubling up to ``max_s``),
   for at most ``window_s`` of wall time from the moment the loss was seen (the defaults of
   :class:`ReconnectPolicy`: 0.5 s, 1 s, 2 s, 4 s, then 5 s apart for 30 s: at most eight
   attempts; an attempt is made when :meth:`ReconnectingRobot.check` runs and one is due, and
   the live participant checks at the start and end of every step, and with every command).
   ``connect()`` takes the robot over again (Pepper: autonomous life off, wake up, head
   stiffness), and the last behaviour levels are sent again, so the session goes on where it
   was;
3. past the window it gives up: :attr:`ReconnectingRobot.gave_up` is set and
   :attr:`ReconnectingRobot.reason` says why; the caller ends the session (the live commands
   rest the robot if it is reachable, close the recording and exit with a non-zero status).

Commands sent while the connection is down return a failed :class:`regard.types.CommandResult`
and are not sent; the live participant (:mod:`regard.runtime.live_recording`) marks every step
that overlaps an outage invalid, so nothing is learned from it. Every change (``robot-lost``,
``robot-reconnected``, ``robot-gave-up``) is reported to ``on_event``, which the live recording
writes on ``/runtime/health``.

The backoff runs on an injected wall clock (``monotonic``), never on session time: a video
source runs faster than real time, a robot's network does not.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

from regard.errors import ConfigError, RobotError
from regard.robots.wrapper import RobotWrapper
from regard.types import BehaviorLevels, CommandResult, MotorFrame, Robot

__all__ = ["ReconnectPolicy", "ReconnectingRobot", "RobotConnectionLost"]

logger = logging.getLogger(__name__)


class RobotConnectionLost(RobotError):
    """The robot's connection was lost and not regained within the reconnection window."""


@dataclass(frozen=True, slots=True)
class ReconnectPolicy:
    """How long and how often a lost robot connection is retried.

    Attributes
    ----------
    window_s
        Wall time from the loss after which the session gives up, s (0 < value <= 600).
    initial_s
        Wait before the first reconnection attempt, s.
    max_s
        Longest wait between two attempts, s (the wait doubles from ``initial_s`` up to it).
    """

    window_s: float = 30.0
    initial_s: float = 0.5
    max_s: float = 5.0

    def __post_init__(self) -> None:
        if not 0.0 < self.window_s <= 600.0:
            raise ConfigError(f"ReconnectPolicy.window_s={self.window_s} is outside (0, 600] s")
        if not 0.0 < self.initial_s <= self.max_s:
            raise ConfigError(
                f"ReconnectPolicy needs 0 < initial_s <= max_s, got initial_s={self.initial_s} "
                f"and max_s={self.max_s}"
            )

    def delays(self) -> list[float]:
        """The waits before each attempt within the window, s (what the docs promise).

        Examples
        --------
        >>> ReconnectPolicy(window_s=10.0, initial_s=1.0, max_s=4.0).delays()
        [1.0, 2.0, 4.0]
        """
        out: list[float] = []
        wait, elapsed = self.initial_s, 0.0
        while elapsed + wait <= self.window_s:
            out.append(wait)
            elapsed += wait
            wait = min(2.0 * wait, self.max_s)
        return out


class ReconnectingRobot(RobotWrapper):
    """A :class:`regard.types.Robot` whose lost connection is retried, then given up.

    ``rest`` and ``state`` pass straight through: a rest is tried whatever the connection (the
    adapter attempts one reconnection itself).

    Parameters
    ----------
    robot
        The adapter (``PepperRobot``, ``SimulatedRobot``...).
    policy
        The reconnection window and backoff.
    on_event
        Called with ``(kind, message)`` on ``robot-lost``, ``robot-reconnected`` and
        ``robot-gave-up``.
    monotonic
        Wall clock for the backoff and the window, s (tests inject one).
    """

    def __init__(
        self,
        robot: Robot,
        policy: ReconnectPolicy | None = None,
        *,
        on_event: Callable[[str, str], None] | None = None,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> None:
        super().__init__(robot)
        self.policy = policy or ReconnectPolicy()
        self.on_event = on_event
        self._monotonic = monotonic
        self._started = False
        self.lost_since: float | None = None
        """Wall time the current outage was seen (``None``: connected)."""
        self._next_attempt = 0.0
        self._wait = self.policy.initial_s
        self.outages = 0
        """Connections lost so far."""
        self.reconnections = 0
        """Connections regained so far."""
        self.attempts = 0
        """Reconnection attempts so far."""
        self.gave_up = False
        """Whether the window passed without a connection (the session must end)."""
        self.reason = ""
        """Why it gave up (``""`` while it has not)."""
        self._levels: BehaviorLevels | None = None

    # -- watching ------------------------------------------------------------------------

    @property
    def up(self) -> bool:
        """Whether the connection is believed up (as of the last :meth:`check`)."""
        return self.lost_since is None and not self.gave_up

    def _emit(self, kind: str, message: str) -> None:
        log = logger.info if kind == "robot-reconnected" else logger.warning
        log("%s: %s", kind, message)
        if self.on_event is not None:
            self.on_event(kind, message)

    def _lost(self, why: str) -> None:
        if self.lost_since is not None or self.gave_up:
            return
        now = self._monotonic()
        self.lost_since = now
        self.outages += 1
        self._wait = self.policy.initial_s
        self._next_attempt = now + self._wait
        self._emit(
            "robot-lost",
            f"{why}; retrying for up to {self.policy.window_s:g} s "
            f"(first attempt in {self._wait:g} s, at most {self.policy.max_s:g} s apart)",
        )

    def check(self) -> bool:
        """Probe the connection; reconnect when an attempt is due; give up past the window.

        Returns whether the robot is connected now. Never raises.
        """
        if self.gave_up or not self._started:
            return not self.gave_up and self._started
        if self.lost_since is None:
            if self.robot.state().connected:
                return True
            self._lost("the robot's connection dropped")
        now = self._monotonic()
        assert self.lost_since is not None
        if now >= self._next_attempt:
            self.attempts += 1
            result = self.robot.connect()
            if result.ok and self.robot.state().connected:
                down = now - self.lost_since
                self.lost_since = None
                self.reconnections += 1
                self._emit(
                    "robot-reconnected",
                    f"reconnected after {down:.1f} s ({self.attempts} attempt(s) so far)",
                )
                if self._levels is not None:  # take up the levels where the session was
                    self.robot.apply_behavior(self._levels)
                return True
            self._wait = min(2.0 * self._wait, self.policy.max_s)
            self._next_attempt = self._monotonic() + self._wait
            logger.info("reconnection attempt failed: %s", result.message)
        if self._monotonic() - self.lost_since >= self.policy.window_s:
            self.gave_up = True
            self.reason = (
                f"robot connection lost and not regained within {self.policy.window_s:g} s "
                f"({self.attempts} attempt(s))"
            )
            self._emit("robot-gave-up", self.reason)
        return False

    def _down(self) -> CommandResult:
        if self.gave_up:
            return CommandResult(False, self.reason)
        return CommandResult(False, "robot connection lost; reconnecting")

    def _after(self, result: CommandResult) -> CommandResult:
        if not result.ok and not self.robot.state().connected:
            self._lost(f"a command failed: {result.message}")
        return result

    # -- Robot ---------------------------------------------------------------------------

    def connect(self) -> CommandResult:
        """Connect the first time (a failure here is the caller's: nothing is retried yet)."""
        result = self.robot.connect()
        if result.ok:
            self._started = True
            self.lost_since = None
        return result

    def apply_motor_frame(self, frame: MotorFrame) -> CommandResult:
        if not self.check():
            return self._down()
        return self._after(self.robot.apply_motor_frame(frame))

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        self._levels = levels
        if not self.check():
            return self._down()
        return self._after(self.robot.apply_behavior(levels))

    def say(self, text: str, volume: float) -> CommandResult:
        if not self.check():
            return self._down()
        return self._after(self.robot.say(text, volume))
