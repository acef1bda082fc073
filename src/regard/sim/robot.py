"""The simulated robot of the simulated world, and what people can perceive of it.

:class:`WorldRobot` implements :class:`regard.types.Robot` in memory: it holds the
:class:`~regard.types.BehaviorLevels` of 000, the joint positions of the last
:class:`~regard.types.MotorFrame` (clamped to a robot model's limits when it has one), what it
said and how loudly, and reports it all through :meth:`WorldRobot.state`. Its
:meth:`~WorldRobot.view` is a :class:`RobotView`: the part of the robot a simulated person
can perceive (where its head points, where its base stands, how loud and how much it moves), so
that mutual gaze and approach affect the people of :mod:`regard.sim.scenes`.

``regard.robots.simulated.SimulatedRobot`` is the pipeline's robot adapter (motor frames under
velocity limits); this one is the world's side. :meth:`RobotView.from_state` derives a view
from any robot's :class:`~regard.types.RobotState`, so scenes work with either.

What is not modelled: the robot's body geometry (people look at a point, its head), occlusion
by the robot, sound propagation (volume is perceived equally at every distance in the scene).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

from regard.errors import ConfigError
from regard.types import BehaviorLevels, CommandResult, MotorFrame, RobotState

if TYPE_CHECKING:  # pragma: no cover
    from regard.animation.model import RobotModel

__all__ = ["HEAD_PITCH_BY_LEVEL", "RobotView", "WorldRobot"]

HEAD_PITCH_BY_LEVEL: tuple[float, float, float] = (-0.5, -0.25, 0.0)
"""Head pitch, radians, for head levels 0 (looking down), 1 (intermediate) and 2 (directly at
the person) of 000 §III-B-1, when no motor frame says otherwise. 0.5 rad (29 degrees) down puts
the gaze on the floor a metre ahead: clearly not looking at anyone."""

_HEAD_DOF_ALIASES: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "yaw": ("head_lr", "head_yaw", "HeadYaw", "neck_yaw"),
        "pitch": ("head_ud", "head_pitch", "HeadPitch", "neck_pitch"),
    }
)


@dataclass(frozen=True, slots=True)
class RobotView:
    """What a person nearby can perceive of the robot.

    Attributes
    ----------
    head_yaw, head_pitch
        Direction the robot's head (and eyes) point, robot frame, radians (0, 0 = straight ahead
        along x; yaw positive to the robot's left, pitch positive up).
    head_position
        The robot's head (the point people look at), robot frame at rest, metres.
    base_x
        Offset of the base along x from its rest position, metres (000's navigation band).
    volume
        Loudness of the robot's voice in [0, 1] (0 = silent).
    motion
        How much the robot moves, in [0, 1] (gestures, head motion).
    speaking
        What it is saying now, if anything.
    pose
        Where the base stands in the scene, (x, y, heading), m, m, rad: (0, 0, 0) at its rest
        place, where the scene's frame is the robot frame; elsewhere while it drives (guiding,
        :mod:`regard.sim.following`). ``head_yaw`` and ``head_position`` stay relative to
        the base.
    """

    head_yaw: float = 0.0
    head_pitch: float = 0.0
    head_position: tuple[float, float, float] = (0.0, 0.0, 1.2)
    base_x: float = 0.0
    volume: float = 0.0
    motion: float = 0.0
    speaking: str | None = None
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("head_yaw", "head_pitch", "base_x", "volume", "motion"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ConfigError(f"RobotView.{name}={value!r} must be finite")
        if len(self.pose) != 3 or not all(math.isfinite(v) for v in self.pose):
            raise ConfigError(f"RobotView.pose={self.pose!r} must be 3 finite numbers")
        if not (0.0 <= self.volume <= 1.0 and 0.0 <= self.motion <= 1.0):
            raise ConfigError(
                f"RobotView volume={self.volume} and motion={self.motion} must lie in [0, 1]"
            )

    @property
    def eyes(self) -> tuple[float, float, float]:
        """The robot's head point including the base offset (and pose), metres."""
        x, y, z = self.head_position
        if self.pose == (0.0, 0.0, 0.0):
            return (x + self.base_x, y, z)
        px, py, heading = self.pose
        c, s = math.cos(heading), math.sin(heading)
        forward = x + self.base_x
        return (px + c * forward - s * y, py + s * forward + c * y, z)

    def looks_at(self, point: tuple[float, float, float]) -> float:
        """Angle, radians, between the robot's gaze and the direction to ``point``."""
        ex, ey, ez = self.eyes
        dx, dy, dz = point[0] - ex, point[1] - ey, point[2] - ez
        norm = math.sqrt(dx * dx + dy * dy + dz * dz)
        if norm == 0:
            return 0.0
        cp = math.cos(self.head_pitch)
        yaw = self.head_yaw + self.pose[2]
        gx = cp * math.cos(yaw)
        gy = cp * math.sin(yaw)
        gz = math.sin(self.head_pitch)
        cosine = (gx * dx + gy * dy + gz * dz) / norm
        return math.acos(max(-1.0, min(1.0, cosine)))

    @classmethod
    def from_state(
        cls, state: RobotState, *, head_position: tuple[float, float, float] = (0.0, 0.0, 1.2)
    ) -> RobotView:
        """The view of any robot from its reported state.

        The head direction comes from a DOF named like a head yaw/pitch (``head_lr``,
        ``HeadYaw``, ...; Pepper's ``HeadPitch`` is positive down and is negated) when the
        state has one, otherwise from the head level (:data:`HEAD_PITCH_BY_LEVEL`).
        """
        levels = state.behavior
        yaw = _find(state.positions, _HEAD_DOF_ALIASES["yaw"])
        pitch = _find(state.positions, _HEAD_DOF_ALIASES["pitch"])
        if pitch is not None and "HeadPitch" in state.positions:
            pitch = -pitch
        return cls(
            head_yaw=yaw if yaw is not None else 0.0,
            head_pitch=pitch if pitch is not None else HEAD_PITCH_BY_LEVEL[levels.head],
            head_position=head_position,
            base_x=levels.navigation_m,
            volume=levels.volume / 10.0,
            motion=levels.gesture / 10.0,
            speaking=state.speaking,
        )


def _find(positions: Mapping[str, float], names: tuple[str, ...]) -> float | None:
    for name in names:
        if name in positions and math.isfinite(positions[name]):
            return float(positions[name])
    return None


class WorldRobot:
    """An in-memory robot for the simulated world; implements :class:`regard.types.Robot`.

    Parameters
    ----------
    model
        Optional robot model (a :class:`regard.animation.model.RobotModel` or a shipped model's
        name such as ``"pepper"``): motor frames are then clamped to its DOF limits and unknown
        DOFs are refused. Without one, any DOF name is accepted as given.
    head_position
        Where the robot's head is at rest, robot frame, metres.
    speech_s_per_word
        How long an utterance occupies the voice, seconds per word (about 150 words/min).
    """

    def __init__(
        self,
        model: RobotModel | str | None = None,
        *,
        head_position: tuple[float, float, float] = (0.0, 0.0, 1.2),
        speech_s_per_word: float = 0.4,
    ) -> None:
        if isinstance(model, str):
            from regard.animation.model import load_robot_model

            model = load_robot_model(model)
        self.model = model
        self.head_position = head_position
        self.speech_s_per_word = speech_s_per_word
        self._connected = False
        self._behavior = BehaviorLevels()
        self._positions: dict[str, float] = dict(model.neutral_pose()) if model else {}
        self._t = 0.0
        self._speech: tuple[str, float, float] | None = None  # text, volume, end time
        self.utterances: list[tuple[float, str, float]] = []
        """Everything said: (time, text, volume in [0, 1])."""
        self.clamped = 0
        """Motor-frame positions clamped to the model's limits."""

    def connect(self) -> CommandResult:
        """Always succeeds: there is nothing to connect to."""
        self._connected = True
        return CommandResult(True, "simulated robot ready")

    def apply_motor_frame(self, frame: MotorFrame) -> CommandResult:
        """Take the frame's positions (clamped to the model's limits when there is a model)."""
        if not self._connected:
            return CommandResult(False, "not connected: call connect() first")
        unknown = []
        for name, value in frame.positions.items():
            if not math.isfinite(value):
                return CommandResult(False, f"DOF {name!r}: position {value!r} is not finite")
            if self.model is not None:
                if name not in self.model.names:
                    unknown.append(name)
                    continue
                clipped = self.model.clip(name, value)
                self.clamped += clipped != value
                value = clipped
            self._positions[name] = float(value)
        self._t = max(self._t, frame.t)
        if unknown:
            return CommandResult(False, f"unknown DOF(s) ignored: {', '.join(sorted(unknown))}")
        return CommandResult(True)

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        """Hold the four behaviour levels of 000 §III-B-1."""
        if not isinstance(levels, BehaviorLevels):
            return CommandResult(False, f"expected BehaviorLevels, got {levels!r}")
        self._behavior = levels
        return CommandResult(True)

    def say(self, text: str, volume: float) -> CommandResult:
        """Speak ``text`` at ``volume`` in [0, 1]; it lasts ``speech_s_per_word`` per word."""
        if not 0.0 <= volume <= 1.0:
            return CommandResult(False, f"volume {volume!r} is outside [0, 1]")
        duration = self.speech_s_per_word * max(1, len(text.split()))
        self._speech = (text, float(volume), self._t + duration)
        self.utterances.append((self._t, text, float(volume)))
        return CommandResult(True)

    def advance(self, t: float) -> None:
        """Move the robot's clock to ``t`` (ends utterances whose time is up)."""
        self._t = max(self._t, t)
        if self._speech is not None and self._t >= self._speech[2]:
            self._speech = None

    def rest(self) -> CommandResult:
        """Back to the neutral pose and the rest levels, silent."""
        self._behavior = BehaviorLevels()
        self._positions = dict(self.model.neutral_pose()) if self.model else {}
        self._speech = None
        return CommandResult(True, "resting")

    def state(self) -> RobotState:
        """Levels, positions and what it is saying."""
        return RobotState(
            connected=self._connected,
            behavior=self._behavior,
            positions=dict(self._positions),
            speaking=self._speech[0] if self._speech else None,
        )

    def view(self) -> RobotView:
        """What people around can perceive; speech raises the volume to the utterance's."""
        view = RobotView.from_state(self.state(), head_position=self.head_position)
        yaw, pitch = view.head_yaw, view.head_pitch
        if self.model is not None and self.model.role("head_lr"):
            # The model's roles say which DOFs turn the gaze and with which sign.
            def role_sum(*roles: str) -> float:
                assert self.model is not None
                return sum(
                    sign * self._positions.get(name, 0.0)
                    for role in roles
                    for name, sign in self.model.role(role)
                )

            yaw = role_sum("head_lr", "eyes_lr")
            if self.model.role("head_ud"):
                pitch = role_sum("head_ud", "eyes_ud")
        volume = view.volume
        if self._speech is not None:
            volume = max(volume, self._speech[1])
        return RobotView(
            yaw, pitch, view.head_position, view.base_x, volume, view.motion, view.speaking
        )
