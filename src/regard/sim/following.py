"""A simulated person following the robot that guides them (002 §4.4's "where is X").

When the robot starts guiding someone (``regard run --source sim:shop``: a customer asked where
the batteries are and the robot leads the way), the scene hands that person a :class:`Follow`:
their script is suspended and they walk after the robot until the trip ends. The follow model,
every figure in :class:`FollowConfig`:

- **Reaction**: they stand, looking at the robot, for ``reaction_s`` before setting off (the
  "follow me" has to be understood; a step back to let the robot turn).
- **Following**: they keep a preferred distance ``lag_m`` behind the robot and ``side_m`` to
  the side of its track: they walk towards that point (behind the base along its direction of
  travel) at
  ``gain_per_s x`` their distance to it, capped at their walking speed ``speed_mps``, so at
  the robot's 0.35 m/s they trail that point by ``0.35 / gain_per_s`` (about 0.2 m with the
  defaults). Someone standing in the robot's way steps past it to get behind, on their side
  (nobody collides in the simulated world). They look at the robot in bouts, as they did when
  they asked (:mod:`regard.sim.people`).
- **Giving up**: with probability ``give_up_prob`` per trip they stop following after
  ``give_up_after_s`` (a shelf caught their eye, they changed their mind): they stand looking
  away for ``linger_s``, then leave, walking ``leave_m`` away from the robot.
- **Arrival**: when the robot says it has arrived (or the trip ends otherwise) they stand looking
  at it for ``thank_s`` and leave the same way.

Ground truth: engaged (intention ``attention``, 002 Table 3) from the start of the trip until they
give up or turn to leave.

While the robot drives, the scene's frame stays the robot's rest frame (the robot at its home on
the site map, facing +x) and the robot's pose in it is :attr:`regard.sim.robot.RobotView.pose`;
:func:`to_robot_frame` turns each person's truth into the moving robot's frame for its camera.
The robot keeps the person it leads in view: its holonomic base drives along the route turned to
them (Pepper's omnidirectional base moves in any direction whatever its heading), so the camera
sees them following, and the scene turns the robot's pose to face them (:func:`facing`).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass

import numpy as np

from regard.errors import ConfigError
from regard.sim.people import (
    HEAD_HEIGHT_M,
    STRIDE_M,
    TEMPLATE_HEIGHT_M,
    PersonTruth,
    SyntheticPerson,
    Waypoint,
    skeleton_points,
)
from regard.sim.robot import RobotView
from regard.types import GroundTruth

__all__ = ["Follow", "FollowConfig", "FollowPhase", "facing", "to_robot_frame"]

Range = tuple[float, float]


@dataclass(frozen=True, slots=True)
class FollowConfig:
    """How a simulated person follows a guiding robot (module docstring); ranges are drawn
    uniformly once per trip."""

    speed_mps: Range = (0.9, 1.3)
    """Their walking speed, the cap of their following pace, m/s (shoppers stroll at about
    1 m/s; adults walk at 1.2-1.4 m/s)."""
    lag_m: Range = (1.0, 1.6)
    """The distance they keep behind the robot, m (within Hall's social distance, 1.2-3.6 m,
    at its near end: following a guide is closer than talking to one)."""
    side_m: float = 1.0
    """... and this far to the side of its track, m, on the side they started from (people
    walk beside-behind a guide, not in line; it also keeps someone who stood in the robot's way
    clear of it as it passes them)."""
    gain_per_s: float = 1.5
    """How quickly they close a gap beyond ``lag_m``, 1/s (walking speed per metre of gap)."""
    reaction_s: Range = (0.5, 2.0)
    """How long before they set off after the robot does, s."""
    give_up_prob: float = 0.2
    """Probability that they stop following during a trip, in [0, 1]."""
    give_up_after_s: Range = (3.0, 12.0)
    """When those who give up do so, s after setting off."""
    linger_s: Range = (2.0, 5.0)
    """How long they stand looking away after giving up, s, before leaving."""
    thank_s: Range = (2.0, 5.0)
    """How long they stay looking at the robot after it arrives, s, before leaving."""
    leave_m: float = 11.0
    """How far they walk away from the robot when they leave, m (out of the camera's 10-m
    range)."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple):
                lo, hi = value
                if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
                    raise ConfigError(
                        f"FollowConfig.{f.name}={value!r} must be a finite (low, high) with "
                        "0 <= low <= high"
                    )
        if self.speed_mps[0] <= 0.05 or self.speed_mps[1] > 10.0:
            raise ConfigError(f"FollowConfig.speed_mps={self.speed_mps!r} is outside (0.05, 10]")
        if not 0.0 <= self.give_up_prob <= 1.0:
            raise ConfigError(f"FollowConfig.give_up_prob={self.give_up_prob!r} is outside [0, 1]")
        if not (math.isfinite(self.gain_per_s) and self.gain_per_s > 0):
            raise ConfigError(f"FollowConfig.gain_per_s={self.gain_per_s!r} must be > 0")
        if not (math.isfinite(self.side_m) and self.side_m >= 0):
            raise ConfigError(f"FollowConfig.side_m={self.side_m!r} must be >= 0")
        if not (math.isfinite(self.leave_m) and self.leave_m > 0):
            raise ConfigError(f"FollowConfig.leave_m={self.leave_m!r} must be > 0")


class FollowPhase(enum.Enum):
    """Where a follower is in their trip."""

    REACTING = "reacting"
    FOLLOWING = "following"
    GAVE_UP = "gave_up"
    THANKING = "thanking"
    LEAVING = "leaving"


_LOOKING = Waypoint(0.0, 0.0, look="robot", approach_look="robot", engaged=True,
                    intention="attention")  # fmt: skip
_AWAY = Waypoint(0.0, 0.0, look="away", approach_look="path")


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class Follow:
    """One person following the robot on one trip; :meth:`step` replaces their script's.

    Parameters
    ----------
    t
        When the trip starts, s.
    rng
        Draws this trip's speed, lag, reaction and whether (and when) they give up.
    config
        The follow model.
    """

    def __init__(self, t: float, rng: np.random.Generator, config: FollowConfig | None = None):
        c = config if config is not None else FollowConfig()
        self.config = c
        self.speed_mps = float(rng.uniform(*c.speed_mps))
        self.lag_m = float(rng.uniform(*c.lag_m))
        self.start_t = t
        self.set_off_t = t + float(rng.uniform(*c.reaction_s))
        gives_up = bool(rng.random() < c.give_up_prob)
        after = float(rng.uniform(*c.give_up_after_s))
        self.give_up_t = self.set_off_t + after if gives_up else math.inf
        """When they stop following, s (``inf``: they follow to the end)."""
        self._linger_s = float(rng.uniform(*c.linger_s))
        self._thank_s = float(rng.uniform(*c.thank_s))
        self.phase = FollowPhase.REACTING
        self._phase_t = t
        self._exit: tuple[float, float] | None = None
        self.distances_m: list[float] = []
        """Their distance to the robot's base at each frame of the trip while following, m."""
        self._side = 0.0
        self.travel_heading = 0.0
        """The robot's direction of travel in the scene, rad (set by the scene each frame)."""

    @property
    def engaged(self) -> bool:
        """Ground truth: with the robot (reacting, following or thanking)."""
        return self.phase in (FollowPhase.REACTING, FollowPhase.FOLLOWING, FollowPhase.THANKING)

    def end(self, t: float) -> None:
        """The trip ended (arrived, or the robot stopped guiding): thank and leave."""
        if self.phase in (FollowPhase.REACTING, FollowPhase.FOLLOWING):
            self._enter(FollowPhase.THANKING, t)

    def _enter(self, phase: FollowPhase, t: float) -> None:
        self.phase, self._phase_t = phase, t

    def step(
        self, person: SyntheticPerson, t: float, dt: float, robot: RobotView
    ) -> PersonTruth | None:
        """Advance ``person`` to ``t`` (after ``dt`` s) following ``robot``: their truth, or
        ``None`` once they have left."""
        rx, ry, _ = robot.pose
        x, y = person.position
        distance = math.hypot(rx - x, ry - y)
        if self.phase is FollowPhase.REACTING and t >= self.set_off_t:
            self._enter(FollowPhase.FOLLOWING, t)
        if self.phase is FollowPhase.FOLLOWING and t >= self.give_up_t:
            self._enter(FollowPhase.GAVE_UP, t)
        if self.phase is FollowPhase.GAVE_UP and t - self._phase_t >= self._linger_s:
            self._leave(person, robot, t)
        if self.phase is FollowPhase.THANKING and t - self._phase_t >= self._thank_s:
            self._leave(person, robot, t)
        speed = 0.0
        target = (rx, ry)
        if self.phase is FollowPhase.FOLLOWING:
            self.distances_m.append(distance)
            back = self.travel_heading
            c, s = math.cos(back), math.sin(back)
            if self._side == 0.0:  # which side of the robot's track they are on
                self._side = 1.0 if -s * (x - rx) + c * (y - ry) >= 0.0 else -1.0
            side = self._side * self.config.side_m
            target = (rx - self.lag_m * c - side * s, ry - self.lag_m * s + side * c)
            gap = math.hypot(target[0] - x, target[1] - y)
            speed = min(self.speed_mps, self.config.gain_per_s * gap)
        elif self.phase is FollowPhase.LEAVING:
            assert self._exit is not None
            target, speed = self._exit, self.speed_mps
        walking = speed > 0.05
        if walking:
            dx, dy = target[0] - x, target[1] - y
            gap = math.hypot(dx, dy)
            step = min(speed * dt, gap)
            if gap > 1e-9:
                person.position = (x + dx / gap * step, y + dy / gap * step)
                person.heading = math.atan2(dy, dx)
                person._walked_m += step
            if self.phase is FollowPhase.LEAVING and gap - step <= 1e-6:
                person.gone = True
                return None
        wp = _LOOKING if self.engaged else _AWAY
        script = person.script
        head_z = HEAD_HEIGHT_M * script.height_m / TEMPLATE_HEIGHT_M
        head = (person.position[0], person.position[1], head_z)
        robot_looks = robot.looks_at(head) < script.mutual_gaze_rad
        on_robot, gaze, _ = person._look(t, dt, wp, walking, robot, robot_looks, head)
        head_yaw_rel, head_pitch, head_dir = person._head(gaze)
        phase = 2.0 * math.pi * person._walked_m / STRIDE_M if walking else None
        skeleton = skeleton_points(
            person.position, person.heading, script.height_m, head_yaw_rel, head_pitch,
            phase, None, t,
        )  # fmt: skip
        engaged = self.engaged
        return PersonTruth(
            key=script.key,
            t=t,
            position=person.position,
            heading=person.heading,
            head_direction=head_dir,
            gaze_direction=gaze,
            looking_at_robot=on_robot,
            skeleton=skeleton,
            actions=frozenset(),
            emotion=wp.emotion,
            utterance=None,
            truth=GroundTruth(engaged=engaged, intention="attention" if engaged else "unawareness"),
            familiar=script.familiar,
            walking=walking,
        )

    def _leave(self, person: SyntheticPerson, robot: RobotView, t: float) -> None:
        """Turn away from the robot and walk ``leave_m`` further along that line."""
        rx, ry, _ = robot.pose
        x, y = person.position
        away = math.atan2(y - ry, x - rx) if math.hypot(x - rx, y - ry) > 1e-6 else math.pi
        reach = self.config.leave_m
        self._exit = (x + reach * math.cos(away), y + reach * math.sin(away))
        self._enter(FollowPhase.LEAVING, t)


def facing(pose: tuple[float, float, float], target: tuple[float, float]) -> float:
    """The heading (rad) at which a base at ``pose`` faces ``target``; its own heading when on
    top of it."""
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    if math.hypot(dx, dy) < 1e-6:
        return pose[2]
    return math.atan2(dy, dx)


def to_robot_frame(truth: PersonTruth, pose: tuple[float, float, float]) -> PersonTruth:
    """``truth`` (scene frame) as seen from a robot base at ``pose`` (x, y, heading; m, m,
    rad): positions shifted and turned by -heading, directions turned by -heading.

    Examples
    --------
    >>> import numpy as np
    >>> from regard.types import Emotion, GroundTruth
    >>> truth = PersonTruth("a", 0.0, (2.0, 1.0), 0.0, (0.0, 0.0), (0.0, 0.0), False,
    ...                     np.zeros((24, 3)), frozenset(), Emotion.NEUTRAL, None,
    ...                     GroundTruth(False, None), False, False)
    >>> seen = to_robot_frame(truth, (1.0, 1.0, math.pi / 2))
    >>> [round(v, 6) for v in seen.position], round(seen.heading, 6)
    ([0.0, -1.0], -1.570796)
    """
    px, py, heading = pose
    c, s = math.cos(heading), math.sin(heading)

    def point(x: float, y: float) -> tuple[float, float]:
        dx, dy = x - px, y - py
        return (c * dx + s * dy, -s * dx + c * dy)

    skeleton = truth.skeleton.copy()
    dx, dy = skeleton[:, 0] - px, skeleton[:, 1] - py
    skeleton[:, 0], skeleton[:, 1] = c * dx + s * dy, -s * dx + c * dy
    return dataclasses.replace(
        truth,
        position=point(*truth.position),
        heading=_wrap(truth.heading - heading),
        head_direction=(_wrap(truth.head_direction[0] - heading), truth.head_direction[1]),
        gaze_direction=(_wrap(truth.gaze_direction[0] - heading), truth.gaze_direction[1]),
        skeleton=skeleton,
    )
