"""An operator's hand on a guided procedure (calibration, online training): pause, stop, robot stop.

:class:`RunControl` is shared by the procedure's thread and whoever steers it (the operator
console, a signal handler): the procedure calls :meth:`RunControl.hold` at its hold points (each
calibration prompt, each training step, through :class:`regard.runtime.progress.ProgressHub`),
which waits while paused and, during a calibration, ends the procedure with
:class:`RunStopped` once stop is asked for; online training polls :attr:`RunControl.stopping`
and ends after the current step, saving its checkpoint.

:class:`HaltableRobot` wraps the robot so that a robot stop takes effect at once, from any state:
the robot rests and every later motion or level is refused (and counted) until released, while
speech and state reads go on.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

from regard.errors import RegardError
from regard.robots.wrapper import RobotWrapper
from regard.types import BehaviorLevels, CommandResult, MotorFrame, Robot, RobotState

__all__ = ["HaltableRobot", "RunControl", "RunStopped"]

logger = logging.getLogger(__name__)


class RunStopped(RegardError):
    """The operator stopped the procedure."""


class RunControl:
    """Pause, resume and stop of one procedure, from any thread.

    Parameters
    ----------
    raise_on_stop
        Whether :meth:`hold` raises :class:`RunStopped` once stop is asked for (a calibration
        has nothing to save and ends there); otherwise it returns and the procedure polls
        :attr:`stopping` (online training ends after its step and saves).
    on_resume
        Called once after each pause ends (a camera participant re-anchors its time:
        :meth:`regard.perception.participant.CameraParticipant.resync`).
    """

    def __init__(
        self,
        *,
        raise_on_stop: bool = False,
        on_resume: Callable[[], None] | None = None,
    ) -> None:
        self._running = threading.Event()
        self._running.set()
        self._stop = threading.Event()
        self.raise_on_stop = raise_on_stop
        self.on_resume = on_resume
        self.holds = 0
        """Hold points at which the procedure waited for a resume."""

    @property
    def paused(self) -> bool:
        """Whether the procedure holds at its next hold point."""
        return not self._running.is_set()

    @property
    def stopping(self) -> bool:
        """Whether stop has been asked for."""
        return self._stop.is_set()

    def pause(self) -> None:
        """Hold at the next hold point (the current fixation or step completes)."""
        self._running.clear()

    def resume(self) -> None:
        """Go on from the hold point."""
        self._running.set()

    def stop(self) -> None:
        """End the procedure at its next hold point (a pause is lifted)."""
        self._stop.set()
        self._running.set()

    def hold(self, poll_s: float = 0.05) -> None:
        """Wait while paused; raise :class:`RunStopped` on stop when :attr:`raise_on_stop`."""
        if not self._running.is_set():
            self.holds += 1
            logger.info("paused by the operator")
            while not self._running.wait(poll_s):
                pass
            if not self._stop.is_set() and self.on_resume is not None:
                self.on_resume()
        if self._stop.is_set() and self.raise_on_stop:
            raise RunStopped("stopped by the operator")


class HaltableRobot(RobotWrapper):
    """A :class:`regard.types.Robot` that an operator can stop at once and release.

    Parameters
    ----------
    robot
        The robot driven.
    """

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self._lock = threading.Lock()
        self.halted = False
        self.refused = 0
        """Motion commands refused while halted."""

    def halt(self) -> CommandResult:
        """Every motion to rest now; refuse motion until :meth:`release`."""
        with self._lock:
            self.halted = True
            result = self.robot.rest()
        logger.warning("robot stopped by the operator: %s", result.message or "at rest")
        return result

    def release(self) -> None:
        """Let the robot take commands again."""
        with self._lock:
            self.halted = False

    def _refusal(self) -> CommandResult:
        self.refused += 1
        return CommandResult(False, "the robot is stopped by the operator")

    def apply_motor_frame(self, frame: MotorFrame) -> CommandResult:
        with self._lock:
            return self._refusal() if self.halted else self.robot.apply_motor_frame(frame)

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        with self._lock:
            return self._refusal() if self.halted else self.robot.apply_behavior(levels)

    def rest(self) -> CommandResult:
        with self._lock:
            return self.robot.rest()

    def state(self) -> RobotState:
        return self.robot.state()
