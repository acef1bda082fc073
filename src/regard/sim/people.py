"""Synthetic people who walk, stop, wave, raise a hand and look at the robot or away.

A :class:`PersonScript` says what one person does (enter at a point, walk through waypoints at
given speeds, stand, look, gesture, speak, and what they intend meanwhile); a
:class:`SyntheticPerson` plays it frame by frame and produces a :class:`PersonTruth`: where the
person really is, their 3-D skeleton with the joints of 001 §III-B in the robot frame, head and
eye direction, actions, emotion, utterance and the ground-truth labels of 002 (engaged,
intention). The sensor model (:mod:`regard.sim.sensor`) turns truths into what the camera sees.

How people react to the robot (:class:`~regard.sim.robot.RobotView`):

- While walking, people look along their path and glance at the robot now and then (a Poisson
  process, ``glance_rate_per_min``); a loud robot multiplies that rate by ``1 + volume_boost x
  volume``, a moving one by ``1 + motion_boost x motion``, and a robot looking at them (mutual
  gaze within ``mutual_gaze_rad``) by ``mutual_gaze_boost``: being looked at draws a look back.
- Looking at the robot on purpose (``look="robot"`` standing, ``approach_look="robot"`` while
  walking up) they hold mutual gaze in log-normal bouts around ``mutual_gaze_s`` (3.3 s by
  default, the preferred eye-contact duration, Binetti et al. 2016) with log-normal look-aways
  around ``look_away_s`` in between: down at a product with probability ``look_down_share``
  (002 §2.2: "looking downward in contemplation"), otherwise aside at a shelf. Standing, their
  body turns to the robot, offset by ``stance_yaw_rad`` (a person who stands at an angle).
- A waypoint may wait for the robot's attention (``wait_for_gaze_s``): the person stays until the
  robot has looked at them for ``gaze_needed_s`` (or the wait runs out), then speaks.

Gaze is split between head and eyes: the head takes ``head_share`` of a gaze shift and the eyes
the rest, clipped to ±35 degrees (eye-head coordination, Freedman 2008).

Ground truth, the labelling rule (how a human annotator of 002's videos labels engagement):

- A leg whose :class:`Waypoint` has ``engaged=True`` is one interaction episode. Within it the
  person is labelled engaged from the first frame in which they turn to the robot -- their head
  within :data:`ANNOTATOR_FACING_RAD` (45 degrees) of the direction to the robot's head -- or do
  an interaction action (wave, raised hand) or speak, until the leg ends, i.e. until they turn
  away to leave. Brief look-aways (down at a product, aside) inside the episode stay engaged
  (002 §2.2: people "do not maintain constant eye contact").
- Walking up with the back or side turned to the robot is not engaged, even on an engaged leg;
  every frame outside an engaged leg is not engaged. The intention label of an engaged leg
  applies only while engaged; before that it is ``"unawareness"`` (002 Table 3).

What is not modelled: collisions and avoidance between people, groups walking together, sitting,
occlusion of one person by another, arm motions other than walking swing, waving and a raised
hand, facial expression dynamics (the emotion is a label per waypoint).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Protocol

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError
from regard.sim.robot import RobotView
from regard.types import JOINTS, Emotion, GroundTruth

__all__ = [
    "ANNOTATOR_FACING_RAD",
    "BODY_TEMPLATE",
    "LOOK_MODES",
    "PersonScript",
    "PersonTruth",
    "SyntheticPerson",
    "Waypoint",
    "skeleton_points",
]

FloatArray = npt.NDArray[np.float64]

LOOK_MODES: tuple[str, ...] = ("path", "robot", "away")
"""Where a person looks at a waypoint: along the path (walking) / straight ahead, at the robot's
head, or away (at a shelf, a book, the other side)."""

ANNOTATOR_FACING_RAD = math.radians(45.0)
"""Ground truth: on an engaged leg a person counts as turned to the robot once their head points
within this angle of the robot's head (an annotator's "facing it"), radians."""

BODY_TEMPLATE = np.array(
    [
        (0.10, 0.000, 1.60),  # nose
        (0.08, 0.032, 1.64),  # left_eye
        (0.08, -0.032, 1.64),  # right_eye
        (0.00, 0.075, 1.62),  # left_ear
        (0.00, -0.075, 1.62),  # right_ear
        (0.00, 0.000, 1.45),  # neck
        (0.00, 0.190, 1.42),  # left_shoulder
        (0.00, -0.190, 1.42),  # right_shoulder
        (0.00, 0.210, 1.12),  # left_elbow
        (0.00, -0.210, 1.12),  # right_elbow
        (0.02, 0.220, 0.85),  # left_wrist
        (0.02, -0.220, 0.85),  # right_wrist
        (0.00, 0.100, 0.92),  # left_hip
        (0.00, -0.100, 0.92),  # right_hip
        (0.02, 0.100, 0.50),  # left_knee
        (0.02, -0.100, 0.50),  # right_knee
        (0.00, 0.100, 0.08),  # left_ankle
        (0.00, -0.100, 0.08),  # right_ankle
        (0.18, 0.110, 0.02),  # left_big_toe
        (0.18, -0.110, 0.02),  # right_big_toe
        (0.16, 0.150, 0.02),  # left_small_toe
        (0.16, -0.150, 0.02),  # right_small_toe
        (-0.05, 0.100, 0.02),  # left_heel
        (-0.05, -0.100, 0.02),  # right_heel
    ],
    dtype=np.float64,
)
BODY_TEMPLATE.setflags(write=False)
"""regard's one synthetic body: the joints of a 1.70-m person standing, metres, in body
coordinates (forward, left, up), in the order of :data:`regard.types.JOINTS`. Proportions after
Drillis & Contini's segment ratios. Scenes scale it to each person's height; the scripted people
of :mod:`regard.sim.scripted` use it as it is."""
_J = {name: i for i, name in enumerate(JOINTS)}


def _rows(*names: str) -> npt.NDArray[np.intp]:
    rows = np.array([_J[n] for n in names], dtype=np.intp)
    rows.setflags(write=False)
    return rows


_HEAD_JOINTS = _rows("nose", "left_eye", "right_eye", "left_ear", "right_ear")
_NECK = _J["neck"]
_LEGS = MappingProxyType(
    {
        side: _rows(
            *(f"{side}_{part}" for part in ("knee", "ankle", "big_toe", "small_toe", "heel"))
        )
        for side in ("left", "right")
    }
)
_EYE_LIMIT = math.radians(35.0)

TEMPLATE_HEIGHT_M = 1.70
"""Height of :data:`BODY_TEMPLATE`, m; a person's skeleton is scaled from it."""
HEAD_HEIGHT_M = 1.62
"""Height of the template's head (ears, the centre of head rotation), m."""
AWAY_YAW_RAD = 0.6
"""Where a person on an ``"away"`` leg looks: this far to the left of their heading, rad
(about 34 degrees: at a shelf or an exhibit beside their path)."""
AWAY_PITCH_RAD = -0.35
"""... and this far down, rad (about 20 degrees: at something held or on a table)."""
WALKING_PITCH_RAD = -0.15
"""Gaze pitch of a walker looking ahead, rad (about 9 degrees down: at the path); 0 standing."""
STRIDE_M = 1.4
"""Distance walked per gait cycle (two steps), m: the arm and leg swing's period."""

_NECK_POINT = BODY_TEMPLATE[_NECK]
_RIGHT_ARM = _rows("right_elbow", "right_wrist")


def _gait_basis() -> tuple[FloatArray, FloatArray, FloatArray]:
    """Joint displacements per unit of sin(gait phase): legs swing forward and back (knees
    0.12 m, feet 0.25 m), the foot in swing lifts 5 cm, arms swing opposite to the legs."""
    swing = np.zeros_like(BODY_TEMPLATE)
    lift_left = np.zeros_like(BODY_TEMPLATE)
    lift_right = np.zeros_like(BODY_TEMPLATE)
    for side, sign, lift in (("left", 1.0, lift_left), ("right", -1.0, lift_right)):
        legs = _LEGS[side]
        swing[legs[0], 0] = 0.12 * sign
        swing[legs[1:], 0] = 0.25 * sign
        lift[legs[1:], 2] = 0.05
    swing[_J["left_wrist"], 0] = -0.15
    swing[_J["right_wrist"], 0] = 0.15
    swing[_J["left_elbow"], 0] = -0.06
    swing[_J["right_elbow"], 0] = 0.06
    for array in (swing, lift_left, lift_right):
        array.setflags(write=False)
    return swing, lift_left, lift_right


_SWING, _LIFT_LEFT, _LIFT_RIGHT = _gait_basis()


@dataclass(frozen=True, slots=True)
class Waypoint:
    """One leg of a script: walk to (x, y), then stand there doing something."""

    x: float
    """Target position along the robot's x axis (forward), metres."""
    y: float
    """Target position along y (the robot's left), metres."""
    speed_mps: float = 1.3
    """Walking speed to get there, m/s (1.2-1.4 m/s is the typical adult pace)."""
    dwell_s: float = 0.0
    """How long to stand at the waypoint, seconds."""
    look: str = "path"
    """Where to look while standing: one of :data:`LOOK_MODES`."""
    approach_look: str = "path"
    """Where to look while walking to the waypoint: one of :data:`LOOK_MODES` (``"robot"``:
    turned to the robot while walking up to it)."""
    action: str | None = None
    """Action while standing: ``"wave"``, ``"raise_hand"`` or None."""
    action_s: float = math.inf
    """How long the action lasts from arrival, seconds (inf: the whole dwell)."""
    emotion: Emotion = Emotion.NEUTRAL
    """Facial expression on the way to and at this waypoint."""
    engaged: bool = False
    """Ground truth (002): is this leg an interaction with the robot? The frames are labelled
    engaged from the person's turn to the robot until the leg ends (the module's labelling
    rule), not from the leg's first frame."""
    intention: str | None = "unawareness"
    """Ground-truth intention state of 002 Table 3 during this leg."""
    utterance: str | None = None
    """Said on arrival (or, with ``wait_for_gaze_s``, once the robot has looked)."""
    wait_for_gaze_s: float = 0.0
    """Extra time the person waits for the robot to look at them before giving up, seconds."""
    gaze_needed_s: float = 1.0
    """How long the robot must look at the person to end the wait, seconds."""

    def __post_init__(self) -> None:
        if not (self.action_s > 0):
            raise ConfigError(f"Waypoint.action_s={self.action_s!r} must be > 0 s")
        for name in ("x", "y", "speed_mps", "dwell_s", "wait_for_gaze_s", "gaze_needed_s"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ConfigError(f"Waypoint.{name}={value!r} must be finite")
        if not 0.05 <= self.speed_mps <= 10.0:
            raise ConfigError(f"Waypoint.speed_mps={self.speed_mps} is outside [0.05, 10] m/s")
        if self.dwell_s < 0 or self.wait_for_gaze_s < 0 or self.gaze_needed_s < 0:
            raise ConfigError("Waypoint dwell_s, wait_for_gaze_s and gaze_needed_s must be >= 0")
        if self.look not in LOOK_MODES:
            raise ConfigError(f"Waypoint.look={self.look!r} is not one of {', '.join(LOOK_MODES)}")
        if self.approach_look not in LOOK_MODES:
            raise ConfigError(
                f"Waypoint.approach_look={self.approach_look!r} is not one of "
                f"{', '.join(LOOK_MODES)}"
            )
        if self.action not in (None, "wave", "raise_hand"):
            raise ConfigError(
                f"Waypoint.action={self.action!r} is not None, 'wave' or 'raise_hand'"
            )


@dataclass(frozen=True, slots=True)
class PersonScript:
    """What one person does, from entering the scene to leaving it (after the last waypoint)."""

    key: str
    """A name for the person in ground truth and logs (``"familiar"``, ``"passer-3"``)."""
    enter_t: float
    """When the person appears at ``start``, seconds of scene time."""
    start: tuple[float, float]
    """Where the person appears, robot frame, metres."""
    waypoints: tuple[Waypoint, ...]
    """The legs, in order; the person leaves the scene after the last one."""
    height_m: float = TEMPLATE_HEIGHT_M
    """Body height, metres (skeleton scale)."""
    glance_rate_per_min: float = 2.0
    """Spontaneous glances at the robot per minute while not looking at it on purpose."""
    glance_s: float = 0.8
    """Duration of a glance, seconds."""
    volume_boost: float = 4.0
    """A robot at full volume multiplies the glance rate by ``1 + volume_boost``."""
    motion_boost: float = 2.0
    """A robot moving at full intensity multiplies the glance rate by ``1 + motion_boost``
    (motion in the periphery draws the eyes, as the curiosity score of 001 assumes for people)."""
    mutual_gaze_boost: float = 5.0
    """Being looked at by the robot multiplies the glance rate by this."""
    mutual_gaze_rad: float = math.radians(10.0)
    """The robot looks at the person when its gaze passes within this angle of their head."""
    head_share: float = 0.7
    """Share of a gaze shift taken by the head; the eyes take the rest."""
    mutual_gaze_s: float = 3.3
    """Median bout of mutual gaze while looking at the robot on purpose, seconds (log-normal,
    sigma 0.4; 3.3 s is the preferred eye-contact duration, Binetti et al. 2016)."""
    look_away_s: float = 0.7
    """Median look-away between two bouts of mutual gaze, seconds (log-normal, sigma 0.5)."""
    look_down_share: float = 0.5
    """Share of look-aways that go down (at a product, "in contemplation", 002 §2.2); the rest
    go aside (a shelf), in [0, 1]."""
    stance_yaw_rad: float = 0.0
    """Standing for the robot, the body turns to it offset by this, radians (0: squarely;
    the head and eyes make up the rest of the turn)."""
    familiar: bool = False
    """Ground truth for 001's Acknowledge state: the robot knows this person."""

    def __post_init__(self) -> None:
        if not self.waypoints:
            raise ConfigError(f"PersonScript {self.key!r} needs at least one waypoint")
        if not 1.0 <= self.height_m <= 2.3:
            raise ConfigError(f"PersonScript.height_m={self.height_m} is outside [1.0, 2.3] m")
        if not 0.0 <= self.head_share <= 1.0:
            raise ConfigError(f"PersonScript.head_share={self.head_share} is outside [0, 1]")
        if self.glance_rate_per_min < 0 or self.glance_s <= 0:
            raise ConfigError("PersonScript glance_rate_per_min must be >= 0 and glance_s > 0")
        if not (self.mutual_gaze_s > 0 and self.look_away_s > 0):
            raise ConfigError(
                f"PersonScript mutual_gaze_s={self.mutual_gaze_s} and "
                f"look_away_s={self.look_away_s} must be > 0 s"
            )
        if not 0.0 <= self.look_down_share <= 1.0:
            raise ConfigError(
                f"PersonScript.look_down_share={self.look_down_share} is outside [0, 1]"
            )
        if not abs(self.stance_yaw_rad) <= math.pi / 2:
            raise ConfigError(
                f"PersonScript.stance_yaw_rad={self.stance_yaw_rad} is outside [-pi/2, pi/2]"
            )


@dataclass(frozen=True, slots=True, eq=False)
class PersonTruth:
    """Where a synthetic person really is and what they really do, one frame."""

    key: str
    t: float
    position: tuple[float, float]
    """Feet position, robot frame, metres."""
    heading: float
    """Body heading, radians in the robot frame (0 = facing +x, away from the robot)."""
    head_direction: tuple[float, float]
    """Head yaw and pitch in the robot frame, radians."""
    gaze_direction: tuple[float, float]
    """Eye-gaze yaw and pitch in the robot frame, radians."""
    looking_at_robot: bool
    skeleton: FloatArray
    """(24, 3) joint positions in the robot frame, metres (order of regard.types.JOINTS)."""
    actions: frozenset[str]
    emotion: Emotion
    utterance: str | None
    truth: GroundTruth
    familiar: bool
    walking: bool

    @property
    def head_point(self) -> tuple[float, float, float]:
        """Midpoint between the eyes, metres."""
        le = self.skeleton[_J["left_eye"]]
        re = self.skeleton[_J["right_eye"]]
        return (
            float(le[0] + re[0]) / 2,
            float(le[1] + re[1]) / 2,
            float(le[2] + re[2]) / 2,
        )


def skeleton_points(
    position: tuple[float, float],
    heading: float,
    height_m: float,
    head_yaw_rel: float,
    head_pitch: float,
    walk_phase: float | None,
    action: str | None,
    t: float,
) -> FloatArray:
    """The 24 joints of a person, robot frame, metres.

    Parameters
    ----------
    position, heading
        Feet position (m) and body heading (rad) in the robot frame.
    height_m
        Body height; the 1.70-m template is scaled uniformly.
    head_yaw_rel, head_pitch
        Head rotation relative to the body, radians (yaw left positive, pitch up positive).
    walk_phase
        Gait phase, radians, while walking (legs and arms swing), None when standing.
    action
        ``"wave"`` (right hand above the shoulder, waving at 2 Hz), ``"raise_hand"`` or None.
    t
        Scene time, seconds (for the waving motion).
    """
    if walk_phase is not None:
        swing = math.sin(walk_phase)
        body = BODY_TEMPLATE + swing * _SWING
        if swing > 0:
            body += swing * _LIFT_LEFT
        else:
            body -= swing * _LIFT_RIGHT
    else:
        body = BODY_TEMPLATE.copy()
    if head_yaw_rel or head_pitch:
        cy, sy = math.cos(head_yaw_rel), math.sin(head_yaw_rel)
        cp, sp = math.cos(head_pitch), math.sin(head_pitch)
        # Pitch about the left axis (up positive tilts the face up), then yaw about up.
        rotation = np.array([[cy * cp, -sy, -cy * sp], [sy * cp, cy, -sy * sp], [sp, 0.0, cp]])
        body[_HEAD_JOINTS] = _NECK_POINT + (body[_HEAD_JOINTS] - _NECK_POINT) @ rotation.T
    if action == "wave":
        wave = 0.12 * math.sin(2.0 * math.pi * 2.0 * t)
        body[_RIGHT_ARM] = ((0.08, -0.32, 1.45), (0.12, -0.32 + wave, 1.75))
    elif action == "raise_hand":
        body[_RIGHT_ARM] = ((0.04, -0.22, 1.68), (0.06, -0.20, 1.95))
    k = height_m / TEMPLATE_HEIGHT_M
    c, s = math.cos(heading) * k, math.sin(heading) * k
    # Scale, turn to the heading and stand at the position, in one affine map.
    placed: FloatArray = body @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, k]]) + (
        position[0],
        position[1],
        0.0,
    )
    return placed


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(slots=True)
class _Leg:
    index: int = 0
    arrived_t: float | None = None
    leave_t: float | None = None
    spoken: bool = False
    robot_gaze_s: float = 0.0
    engaged_from: float | None = None


class Leading(Protocol):
    """What a person follows instead of their script (:class:`regard.sim.following.Follow`)."""

    def step(
        self, person: SyntheticPerson, t: float, dt: float, robot: RobotView
    ) -> PersonTruth | None:
        """Advance ``person`` to ``t``: their truth, or ``None`` once they have left."""
        ...


@dataclass(slots=True)
class SyntheticPerson:
    """Plays a :class:`PersonScript`; call :meth:`step` once per frame.

    Parameters
    ----------
    script
        What the person does.
    rng
        Randomness of glances and look-aways.
    """

    script: PersonScript
    rng: np.random.Generator
    position: tuple[float, float] = field(init=False)
    heading: float = field(init=False, default=0.0)
    gone: bool = field(init=False, default=False)
    _leg: _Leg = field(init=False, default_factory=_Leg)
    _walked_m: float = field(init=False, default=0.0)
    _glance_until: float = field(init=False, default=-math.inf)
    _away_until: float = field(init=False, default=-math.inf)
    _next_away: float = field(init=False, default=math.inf)
    _away_dir: tuple[float, float] = field(init=False, default=(0.6, -0.1))
    _bouts_started: bool = field(init=False, default=False)
    _t: float | None = field(init=False, default=None)
    follow: Leading | None = field(init=False, default=None)
    """While set, the person follows the guiding robot instead of their script
    (:mod:`regard.sim.following`)."""

    def __post_init__(self) -> None:
        self.position = self.script.start
        first = self.script.waypoints[0]
        self.heading = math.atan2(first.y - self.position[1], first.x - self.position[0])

    @property
    def present(self) -> bool:
        """Whether the person has entered and not yet left."""
        return self._t is not None and not self.gone

    def step(self, t: float, dt: float, robot: RobotView) -> PersonTruth | None:
        """Advance to time ``t`` (after ``dt`` seconds); the truth now, or None when absent.

        One frame is: walk (:meth:`_walk`), stand and decide when to leave (:meth:`_stand`),
        choose where to look (:meth:`_look`), split the gaze between head and eyes
        (:meth:`_head`), pose the skeleton, and label the frame as an annotator would
        (:meth:`_annotate`).
        """
        script = self.script
        if self.gone or t < script.enter_t:
            return None
        if self._t is None:
            dt = 0.0
        self._t = t
        if self.follow is not None:
            return self.follow.step(self, t, dt, robot)
        wp = script.waypoints[self._leg.index]
        walking, utterance = self._walk(t, dt, wp)
        head_z = HEAD_HEIGHT_M * script.height_m / TEMPLATE_HEIGHT_M
        head = (self.position[0], self.position[1], head_z)
        robot_looks = robot.looks_at(head) < script.mutual_gaze_rad
        if not walking:
            stood = self._stand(t, dt, wp, robot_looks, utterance)
            if stood is None:
                return None
            wp, walking, utterance = stood
        on_robot, gaze, to_robot_yaw = self._look(t, dt, wp, walking, robot, robot_looks, head)
        head_yaw_rel, head_pitch, head_dir = self._head(gaze)
        arrived = self._leg.arrived_t
        action = None
        if not walking and arrived is not None and t - arrived < wp.action_s:
            action = wp.action
        phase = 2.0 * math.pi * self._walked_m / STRIDE_M if walking else None
        skeleton = skeleton_points(
            self.position,
            self.heading,
            script.height_m,
            head_yaw_rel,
            head_pitch,
            phase,
            action,
            t,
        )
        actions = frozenset() if action is None else frozenset({action})
        engaged, intention = self._annotate(t, wp, action, utterance, head_dir, to_robot_yaw)
        return PersonTruth(
            key=script.key,
            t=t,
            position=self.position,
            heading=self.heading,
            head_direction=head_dir,
            gaze_direction=gaze,
            looking_at_robot=on_robot,
            skeleton=skeleton,
            actions=actions,
            emotion=wp.emotion,
            utterance=utterance,
            truth=GroundTruth(engaged=engaged, intention=intention),
            familiar=script.familiar,
            walking=walking,
        )

    def _walk(self, t: float, dt: float, wp: Waypoint) -> tuple[bool, str | None]:
        """Walk towards ``wp`` for ``dt`` seconds: (still walking, utterance on arrival)."""
        if self._leg.arrived_t is not None:
            return False, None
        dx, dy = wp.x - self.position[0], wp.y - self.position[1]
        dist = math.hypot(dx, dy)
        step = wp.speed_mps * dt
        if dist <= step or dist < 1e-6:
            self.position = (wp.x, wp.y)
            self._walked_m += dist
            self._leg.arrived_t = t
            if wp.utterance and wp.wait_for_gaze_s <= 0:
                self._leg.spoken = True
                return False, wp.utterance
            return False, None
        self.position = (
            self.position[0] + dx / dist * step,
            self.position[1] + dy / dist * step,
        )
        self._walked_m += step
        self.heading = math.atan2(dy, dx)
        return True, None

    def _stand(
        self, t: float, dt: float, wp: Waypoint, robot_looks: bool, utterance: str | None
    ) -> tuple[Waypoint, bool, str | None] | None:
        """Stand at ``wp``: wait to be noticed, dwell, then set off for the next leg.

        Returns the current waypoint, whether walking and the utterance of this frame, or
        ``None`` once the person has left after their last leg.
        """
        leg = self._leg
        assert leg.arrived_t is not None
        if robot_looks:
            leg.robot_gaze_s += dt
        if leg.leave_t is None:
            if wp.wait_for_gaze_s <= 0:
                leg.leave_t = leg.arrived_t + wp.dwell_s
            elif leg.robot_gaze_s >= wp.gaze_needed_s:
                # Noticed: say it, then stay for the dwell.
                utterance = wp.utterance
                leg.spoken = True
                leg.leave_t = t + wp.dwell_s
            elif t - leg.arrived_t >= wp.wait_for_gaze_s:
                leg.leave_t = t  # nobody came: give up and move on
        if leg.leave_t is not None and t >= leg.leave_t:
            self._advance_leg()
            if self.gone:
                return None
            return self.script.waypoints[self._leg.index], True, utterance
        return wp, False, utterance

    def _look(
        self,
        t: float,
        dt: float,
        wp: Waypoint,
        walking: bool,
        robot: RobotView,
        robot_looks: bool,
        head: tuple[float, float, float],
    ) -> tuple[bool, tuple[float, float], float]:
        """Where the person looks: (on the robot, gaze (yaw, pitch) rad, yaw towards the robot's
        eyes rad). Turns a standing person towards the robot they look at on purpose."""
        script = self.script
        look = wp.approach_look if walking else wp.look
        if look == "robot":
            if not self._bouts_started:
                self._bouts_started = True
                self._next_away = t + self._bout()
            if t >= self._next_away:
                self._away_until = t + self._look_away()
                self._next_away = self._away_until + self._bout()
            on_robot = t >= self._away_until
        else:
            self._bouts_started = False
            rate = script.glance_rate_per_min / 60.0
            rate *= 1.0 + script.volume_boost * robot.volume
            rate *= 1.0 + script.motion_boost * robot.motion
            if robot_looks:
                rate *= script.mutual_gaze_boost
            if t >= self._glance_until and self.rng.random() < rate * dt:
                self._glance_until = t + script.glance_s
            on_robot = t < self._glance_until
        ex, ey, ez = robot.eyes
        to_robot_yaw = math.atan2(ey - head[1], ex - head[0])
        to_robot_pitch = math.atan2(ez - head[2], math.hypot(ex - head[0], ey - head[1]))
        if on_robot:
            gaze = (to_robot_yaw, to_robot_pitch)
        elif look == "robot":
            gaze = (_wrap(to_robot_yaw + self._away_dir[0]), self._away_dir[1])
        elif look == "away":
            gaze = (_wrap(self.heading + AWAY_YAW_RAD), AWAY_PITCH_RAD)
        else:
            gaze = (self.heading, WALKING_PITCH_RAD if walking else 0.0)
        # Body heading when standing: towards the robot when looking at it on purpose.
        if not walking and look == "robot":
            self.heading = _wrap(to_robot_yaw + script.stance_yaw_rad)
        return on_robot, gaze, to_robot_yaw

    def _head(self, gaze: tuple[float, float]) -> tuple[float, float, tuple[float, float]]:
        """Split ``gaze`` between head and eyes (eyes within ±35 degrees of the head): (head
        yaw relative to the body, head pitch, head direction (yaw, pitch)), rad."""
        rel_yaw = _wrap(gaze[0] - self.heading)
        head_yaw_rel = rel_yaw * self.script.head_share
        if abs(rel_yaw - head_yaw_rel) > _EYE_LIMIT:
            head_yaw_rel = rel_yaw - math.copysign(_EYE_LIMIT, rel_yaw)
        head_pitch = gaze[1] * self.script.head_share
        return head_yaw_rel, head_pitch, (_wrap(self.heading + head_yaw_rel), head_pitch)

    def _annotate(
        self,
        t: float,
        wp: Waypoint,
        action: str | None,
        utterance: str | None,
        head_dir: tuple[float, float],
        to_robot_yaw: float,
    ) -> tuple[bool, str | None]:
        """Ground truth as an annotator labels it: (engaged, intention). On an engaged leg the
        person is engaged from their first action, word or turn to the robot on."""
        engaged = False
        if wp.engaged:
            leg = self._leg
            if leg.engaged_from is None and (
                action is not None
                or utterance is not None
                or abs(_wrap(head_dir[0] - to_robot_yaw)) <= ANNOTATOR_FACING_RAD
            ):
                leg.engaged_from = t
            engaged = leg.engaged_from is not None
        intention = wp.intention if engaged or not wp.engaged else "unawareness"
        return engaged, intention

    def _bout(self) -> float:
        """Length of a bout of mutual gaze, s: log-normal around ``mutual_gaze_s``."""
        return self.script.mutual_gaze_s * math.exp(0.4 * float(self.rng.standard_normal()))

    def _look_away(self) -> float:
        """Start a look-away: pick its direction (down or aside) and return its length, s."""
        rng = self.rng
        if rng.random() < self.script.look_down_share:
            # Down at a product held or on the counter, a little to either side.
            self._away_dir = (float(rng.normal(0.0, 0.15)), -float(rng.uniform(0.5, 0.8)))
        else:
            side = 1.0 if rng.random() < 0.5 else -1.0
            self._away_dir = (side * float(rng.uniform(0.6, 1.2)), -0.1)
        return self.script.look_away_s * math.exp(0.5 * float(rng.standard_normal()))

    def _advance_leg(self) -> None:
        if self._leg.index + 1 >= len(self.script.waypoints):
            self.gone = True
            return
        self._leg = _Leg(index=self._leg.index + 1)
