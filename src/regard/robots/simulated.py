"""The simulated robot: a robot model's DOFs followed within their limits, in memory.

:class:`SimulatedRobot` implements :class:`regard.types.Robot` on a
:class:`regard.animation.model.RobotModel` (``"pepper"`` by default): every commanded position is
clamped to its DOF's range and reached no faster than the DOF's ``max_velocity`` allows over the
time between frames, so what it reports is what a real head could have done. It keeps the
behaviour levels, the base offset of 000's navigation band and what it said, and counts the
frames it had to clamp or rate-limit (a healthy animation stack produces none). It is the default
robot of ``regard run`` and ``regard demo``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from regard.animation.model import RobotModel, load_robot_model
from regard.robots.pepper_gestures import utterance_for_level
from regard.types import BehaviorLevels, CommandResult, MotorFrame, RobotState

__all__ = ["SimulatedRobot"]


class SimulatedRobot:
    """An in-memory robot on a robot model; implements :class:`regard.types.Robot`.

    Parameters
    ----------
    model
        The robot model, or the name of a shipped one; default ``"pepper"``.
    on_say
        Called with ``(text, volume)`` for every utterance (the demo prints them).
    """

    def __init__(
        self,
        model: RobotModel | str = "pepper",
        *,
        on_say: Callable[[str, float], None] | None = None,
    ) -> None:
        self.model = load_robot_model(model) if isinstance(model, str) else model
        self._on_say = on_say
        self._connected = False
        self._positions: dict[str, float] = self.model.neutral_pose()
        self._t: float | None = None
        self._behavior = BehaviorLevels()
        self._speaking: str | None = None
        self.utterances: list[tuple[str, float]] = []
        """Everything said, with its volume in [0, 1]."""
        self.clamped = 0
        """Positions outside a DOF's range that were clamped."""
        self.rate_limited = 0
        """Positions that a DOF could not reach in time at its maximum velocity."""
        self.frames = 0
        """Motor frames applied."""

    def connect(self) -> CommandResult:
        """Power up at the neutral pose."""
        self._connected = True
        return CommandResult(True, f"simulated {self.model.name} ready")

    def apply_motor_frame(self, frame: MotorFrame) -> CommandResult:
        """Follow ``frame`` within range and velocity limits; unknown or NaN DOFs are skipped."""
        if not self._connected:
            return CommandResult(False, "not connected")
        dt = None if self._t is None else frame.t - self._t
        for name, value in frame.positions.items():
            if name not in self._positions or not math.isfinite(value):
                continue
            dof = self.model.dof(name)
            target = min(max(float(value), dof.lower), dof.upper)
            if target != value:
                self.clamped += 1
            if dt is not None and dt > 0:
                step = dof.max_velocity * dt
                current = self._positions[name]
                if abs(target - current) > step + 1e-12:
                    self.rate_limited += 1
                    target = current + math.copysign(step, target - current)
            self._positions[name] = target
        self._t = frame.t
        self.frames += 1
        return CommandResult(True)

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        """Take the four levels; volume > 0 says the level's utterance (000 §III-B-1)."""
        if not self._connected:
            return CommandResult(False, "not connected")
        self._behavior = levels
        if "base_x" in self._positions:
            self._positions["base_x"] = levels.navigation_m
        utterance = utterance_for_level(levels.volume)
        if utterance is not None:
            self.say(utterance, levels.volume / 10)
        else:
            self._speaking = None
        return CommandResult(True)

    def say(self, text: str, volume: float) -> CommandResult:
        """Record ``text`` at ``volume`` (clamped to [0, 1])."""
        volume = min(max(float(volume), 0.0), 1.0)
        self._speaking = text
        self.utterances.append((text, volume))
        if self._on_say is not None:
            self._on_say(text, volume)
        return CommandResult(True)

    def rest(self) -> CommandResult:
        """Back to the neutral pose and the inactive levels."""
        self._positions = self.model.neutral_pose()
        self._behavior = BehaviorLevels()
        self._speaking = None
        self._connected = False
        return CommandResult(True, "at rest")

    def state(self) -> RobotState:
        """Positions, levels and counters."""
        return RobotState(
            connected=self._connected,
            behavior=self._behavior,
            positions=dict(self._positions),
            speaking=self._speaking,
            message=(
                f"{self.frames} frames, {self.clamped} clamped, {self.rate_limited} rate-limited"
            ),
        )
