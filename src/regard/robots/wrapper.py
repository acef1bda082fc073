"""The base of a robot adapter that wraps another: every command passes through unchanged.

A session stacks such wrappers around the adapter (safety caps, an operator's robot stop, the
live recording, reconnection); each overrides only the commands it changes. The volume ladder's
mute (:class:`regard.runtime.voice.LadderMute`) passes through when the wrapped robot has one,
so a stack of wrappers keeps it. Other capabilities (``navigate_to``) are deliberately not
forwarded: a wrapper that may refuse motion must see every motion command it lets through.
"""

from __future__ import annotations

from regard.types import BehaviorLevels, CommandResult, MotorFrame, Robot, RobotState

__all__ = ["RobotWrapper"]


class RobotWrapper:
    """A :class:`regard.types.Robot` that passes every command to ``robot``.

    Parameters
    ----------
    robot
        The robot wrapped.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot

    def connect(self) -> CommandResult:
        return self.robot.connect()

    def apply_motor_frame(self, frame: MotorFrame) -> CommandResult:
        return self.robot.apply_motor_frame(frame)

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        return self.robot.apply_behavior(levels)

    def say(self, text: str, volume: float) -> CommandResult:
        return self.robot.say(text, volume)

    def rest(self) -> CommandResult:
        return self.robot.rest()

    def state(self) -> RobotState:
        return self.robot.state()

    def mute_ladder(self, muted: bool) -> None:
        """Mute the wrapped robot's volume ladder, when it has one."""
        mute = getattr(self.robot, "mute_ladder", None)
        if callable(mute):
            mute(muted)
