"""Eye gaze from the iris, the eye corners and the lids, combined with head pose; confidence.

Geometry (a simple eyeball model, as in model-based gaze estimation; Hansen & Ji, "In the eye of
the beholder", IEEE TPAMI 32(3), 2010, §5): each eyeball is a sphere of radius
``eyeball_radius_cm`` whose centre sits ``eyeball_depth_cm`` behind the midpoint of the eye's
corners in the canonical face model. The corners are on the skull, so once PnP has placed the
head (:mod:`regard.perception.face_model`) the eyeball centre is known in the camera frame. The
viewing ray through the iris centre meets the sphere at the iris; the gaze direction is from the
eyeball centre through that point. Head pose is thereby part of the gaze: the direction is in the
camera frame, and :class:`regard.types.GazeAngles` follow :mod:`regard.types` (0, 0 = looking
into the lens; yaw > 0 towards the camera's left, pitch > 0 up)::

    d = (-cos(pitch) sin(yaw), -sin(pitch), -cos(pitch) cos(yaw))

The lids give each eye's openness, the eye aspect ratio (Soukupová & Čech, "Real-time eye blink
detection using facial landmarks", CVWW 2016): ``(|p2 - p6| + |p3 - p5|) / (2 |p1 - p4|)`` over
the corners and two lid points on each lid. An eye below ``closed_ear`` is closed: its iris is
not gaze. Both eyes closed (a blink) makes the sample invalid.

Confidence (:func:`gaze_confidence`) is the product of four factors in [0, 1], each a linear ramp
between two documented thresholds: the face's size in the image (the outer eye corners'
distance, px), the head's turn away from the camera, the eyes' openness and the detector's
score. A sample under ``min_confidence`` is marked invalid; no low-quality sample is silently
given full weight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError
from regard.perception.camera_model import Intrinsics
from regard.perception.face_model import (
    LEFT_EYE,
    MODEL_UNIT_M,
    RIGHT_EYE,
    EyeLandmarks,
    HeadPoseEstimate,
    canonical_face_model,
)
from regard.types import GazeAngles, HeadPose

__all__ = [
    "EyeState",
    "GazeConfig",
    "GazeEstimate",
    "angles_to_direction",
    "direction_to_angles",
    "estimate_gaze",
    "eye_aspect_ratio",
    "eyeball_centres_model",
    "gaze_confidence",
]

FloatArray = npt.NDArray[np.float64]


def _ramp(value: float, low: float, high: float) -> float:
    """0 at ``low``, 1 at ``high``, linear between (either order)."""
    if high == low:
        return float(value >= high)
    return float(min(1.0, max(0.0, (value - low) / (high - low))))


@dataclass(frozen=True, slots=True)
class GazeConfig:
    """Eye model and confidence thresholds.

    Attributes
    ----------
    eyeball_radius_cm
        Radius of the eyeball, cm (adult average about 1.2 cm).
    eyeball_depth_cm
        Depth of the eyeball's centre behind the midpoint of the eye corners in the canonical
        model, cm (puts the iris at rest on the lids' surface).
    closed_ear
        Eye aspect ratio below which an eye is closed (the canonical open eye has 0.23).
    open_ear
        Eye aspect ratio from which an eye counts as fully open for the confidence.
    small_face_px, good_face_px
        Distance between the outer eye corners at which the size factor is 0 and 1, px.
    turn_full_rad, turn_zero_rad
        Head turn from the camera (angle between the head's forward axis and the line to the
        camera) at which the turn factor starts falling and reaches 0, radians.
    min_confidence
        Below this the sample is marked invalid.
    """

    eyeball_radius_cm: float = 1.2
    eyeball_depth_cm: float = 0.8
    closed_ear: float = 0.12
    open_ear: float = 0.18
    small_face_px: float = 12.0
    good_face_px: float = 40.0
    turn_full_rad: float = math.radians(30.0)
    turn_zero_rad: float = math.radians(75.0)
    min_confidence: float = 0.2

    def __post_init__(self) -> None:
        if not 0.5 <= self.eyeball_radius_cm <= 2.0:
            raise ConfigError(f"eyeball_radius_cm={self.eyeball_radius_cm} is outside 0.5..2 cm")
        if not 0.0 <= self.eyeball_depth_cm <= 2.0:
            raise ConfigError(f"eyeball_depth_cm={self.eyeball_depth_cm} is outside 0..2 cm")
        if not 0.0 < self.closed_ear < self.open_ear:
            raise ConfigError(
                f"need 0 < closed_ear < open_ear, got {self.closed_ear}, {self.open_ear}"
            )
        if not 0.0 <= self.small_face_px < self.good_face_px:
            raise ConfigError(
                f"need 0 <= small_face_px < good_face_px, got {self.small_face_px}, "
                f"{self.good_face_px}"
            )
        if not 0.0 <= self.turn_full_rad < self.turn_zero_rad <= math.pi / 2:
            raise ConfigError("need 0 <= turn_full_rad < turn_zero_rad <= pi/2")
        if not 0.0 <= self.min_confidence <= 1.0:
            raise ConfigError(f"min_confidence={self.min_confidence} is outside 0..1")


_DEFAULT = GazeConfig()


def angles_to_direction(angles: GazeAngles) -> FloatArray:
    """The unit gaze vector (camera frame) of :class:`GazeAngles`."""
    cp = math.cos(angles.pitch)
    return np.array(
        [-cp * math.sin(angles.yaw), -math.sin(angles.pitch), -cp * math.cos(angles.yaw)]
    )


def direction_to_angles(direction: FloatArray) -> GazeAngles:
    """:class:`GazeAngles` of a gaze vector in the camera frame (inverse of the above)."""
    x, y, z = (float(v) for v in direction)
    return GazeAngles(yaw=math.atan2(-x, -z), pitch=math.atan2(-y, math.hypot(x, z)))


def eyeball_centres_model(config: GazeConfig | None = None) -> tuple[FloatArray, FloatArray]:
    """The (right, left) eyeball centres in the model frame, m."""
    return _eyeball_centres(config or _DEFAULT)


@lru_cache(maxsize=8)
def _eyeball_centres_stacked(config: GazeConfig) -> FloatArray:
    stacked = np.stack(_eyeball_centres(config))
    stacked.setflags(write=False)
    return stacked


@lru_cache(maxsize=8)
def _eyeball_centres(config: GazeConfig) -> tuple[FloatArray, FloatArray]:
    model = canonical_face_model()
    centres = []
    for eye in (RIGHT_EYE, LEFT_EYE):
        mid = (model[eye.outer] + model[eye.inner]) / 2.0
        centres.append(mid - np.array([0.0, 0.0, config.eyeball_depth_cm * MODEL_UNIT_M]))
    return centres[0], centres[1]


def eye_aspect_ratio(landmarks_px: FloatArray, eye: EyeLandmarks) -> float:
    """Soukupová & Čech's eye aspect ratio from the image landmarks (x, y used)."""
    p = np.asarray(landmarks_px, dtype=np.float64)
    index = (eye.outer, eye.inner, eye.upper[0], eye.lower[0], eye.upper[1], eye.lower[1])
    (ox, oy), (ix, iy), (u0x, u0y), (l0x, l0y), (u1x, u1y), (l1x, l1y) = p[index, :2].tolist()
    width = math.hypot(ox - ix, oy - iy)
    if width <= 0:
        return 0.0
    a = math.hypot(u0x - l0x, u0y - l0y)
    b = math.hypot(u1x - l1x, u1y - l1y)
    return (a + b) / (2.0 * width)


@dataclass(frozen=True, slots=True)
class EyeState:
    """One eye: openness and where its iris points.

    Attributes
    ----------
    ear
        Eye aspect ratio.
    closed
        Whether the eye is closed (``ear < closed_ear``).
    direction
        Unit gaze vector, camera frame (``None`` when closed or without iris landmarks).
    on_sphere
        Whether the iris ray met the eyeball (``False``: the nearest point was used).
    """

    ear: float
    closed: bool
    direction: FloatArray | None
    on_sphere: bool


@dataclass(frozen=True, slots=True)
class GazeEstimate:
    """The gaze of one face.

    Attributes
    ----------
    angles
        Gaze direction relative to the camera, or ``None`` when the eyes were not usable.
    confidence
        In [0, 1] (:func:`gaze_confidence`).
    valid
        ``False`` for a blink, closed eyes, missing irises or a confidence under the minimum.
    right, left
        The two eyes.
    reason
        Why the sample is invalid (``"blink"``, ``"no_iris"``, ``"low_confidence"``), else "".
    """

    angles: GazeAngles | None
    confidence: float
    valid: bool
    right: EyeState
    left: EyeState
    reason: str = ""


def _undistort(intrinsics: Intrinsics, uv: FloatArray) -> FloatArray:
    if not intrinsics.distortion:
        return uv
    import cv2

    points = cv2.undistortPoints(
        uv.reshape(1, 1, 2), intrinsics.matrix, intrinsics.dist_coeffs, P=intrinsics.matrix
    )
    return np.asarray(points, dtype=np.float64).reshape(2)


def _eye_direction(
    centre_cam: FloatArray, iris_px: FloatArray, intrinsics: Intrinsics, radius_m: float
) -> tuple[FloatArray, bool]:
    """The unit vector from the eyeball centre to where the iris ray meets the eyeball."""
    u, v = _undistort(intrinsics, iris_px)
    # the viewing ray through the iris, in plain floats (this runs per eye per frame)
    rx, ry = (float(u) - intrinsics.cx) / intrinsics.fx, (float(v) - intrinsics.cy) / intrinsics.fy
    norm = math.sqrt(rx * rx + ry * ry + 1.0)
    rx, ry, rz = rx / norm, ry / norm, 1.0 / norm
    cx, cy, cz = (float(c) for c in centre_cam)
    along = rx * cx + ry * cy + rz * cz
    disc = along * along - (cx * cx + cy * cy + cz * cz) + radius_m * radius_m
    if disc >= 0.0:
        t = along - math.sqrt(disc)
        dx, dy, dz = rx * t - cx, ry * t - cy, rz * t - cz
        on_sphere = True
    else:  # the ray misses the eyeball: the sphere's point nearest to the ray
        dx, dy, dz = rx * along - cx, ry * along - cy, rz * along - cz
        on_sphere = False
    length = max(math.sqrt(dx * dx + dy * dy + dz * dz), 1e-12)
    return np.array([dx / length, dy / length, dz / length]), on_sphere


def gaze_confidence(
    *,
    eye_span_px: float,
    head: HeadPose,
    ear: float,
    score: float,
    config: GazeConfig,
) -> float:
    """Confidence in [0, 1]: size x head turn x openness x detector score.

    Parameters
    ----------
    eye_span_px
        Distance between the outer eye corners in the image, px.
    head
        Head pose relative to the camera (its turn is the angle between the head's forward axis
        and the camera axis, ``acos(cos(yaw) cos(pitch))``).
    ear
        The more open eye's aspect ratio.
    score
        The detector's score in [0, 1].
    config
        Thresholds.
    """
    turn = math.acos(max(-1.0, min(1.0, math.cos(head.yaw) * math.cos(head.pitch))))
    size = _ramp(eye_span_px, config.small_face_px, config.good_face_px)
    facing = _ramp(turn, config.turn_zero_rad, config.turn_full_rad)
    openness = _ramp(ear, config.closed_ear, config.open_ear)
    return size * facing * openness * min(1.0, max(0.0, score))


def estimate_gaze(
    landmarks_px: FloatArray,
    head: HeadPoseEstimate,
    intrinsics: Intrinsics,
    *,
    score: float = 1.0,
    config: GazeConfig | None = None,
) -> GazeEstimate:
    """The gaze of one face from its refined landmarks and fitted head.

    Parameters
    ----------
    landmarks_px
        ``(478, 2|3)`` refined face-mesh landmarks in full-image pixels (iris 468-477).
    head
        The head fitted to those landmarks (:func:`regard.perception.face_model.solve_head_pose`).
    intrinsics
        The camera.
    score
        The face detector's score in [0, 1].
    config
        Eye model and thresholds.
    """
    config = config or _DEFAULT
    points = np.asarray(landmarks_px, dtype=np.float64)
    has_iris = points.shape[0] >= 478 and np.isfinite(points[468:478, :2]).all()
    radius = config.eyeball_radius_cm * MODEL_UNIT_M
    centres = head.to_camera(_eyeball_centres_stacked(config))  # (right, left), camera frame
    forward = head.rotation[:, 2]
    states: list[EyeState] = []
    weights: list[float] = []
    for k, eye in enumerate((RIGHT_EYE, LEFT_EYE)):
        ear = eye_aspect_ratio(points, eye)
        closed = ear < config.closed_ear
        direction = None
        on_sphere = False
        if has_iris and not closed:
            centre = centres[k]
            iris = points[eye.iris_centre, :2]
            direction, on_sphere = _eye_direction(centre, iris, intrinsics, radius)
            # the eye turned away from the camera is seen obliquely and measured worse
            facing = -float(forward @ centre) / math.sqrt(float(centre @ centre))
            weights.append(max(0.05, facing) * (1.0 if on_sphere else 0.5))
        states.append(EyeState(ear, closed, direction, on_sphere))
    right, left = states
    ear = max(right.ear, left.ear)
    (ax, ay), (bx, by) = points[RIGHT_EYE.outer, :2], points[LEFT_EYE.outer, :2]
    eye_span = math.hypot(float(ax - bx), float(ay - by))
    confidence = gaze_confidence(
        eye_span_px=eye_span, head=head.pose, ear=ear, score=score, config=config
    )
    usable = [s.direction for s in states if s.direction is not None]
    if not has_iris:
        return GazeEstimate(None, 0.0, False, right, left, "no_iris")
    if not usable:
        return GazeEstimate(None, 0.0, False, right, left, "blink")
    mean = (
        weights[0] * usable[0]
        if len(usable) == 1
        else weights[0] * usable[0] + weights[1] * usable[1]
    )
    angles = direction_to_angles(mean)  # atan2 needs no unit vector
    if not all(s.on_sphere for s in states if s.direction is not None):
        confidence *= 0.5
    valid = confidence >= config.min_confidence
    return GazeEstimate(angles, confidence, valid, right, left, "" if valid else "low_confidence")
