"""Body pose per person: MediaPipe Pose on each tracked person's region, mapped to a Skeleton.

MediaPipe's pose solution fits one body per image, so regard runs it once per tracked person,
on that person's region of the full frame (:func:`body_roi_from_face`,
:func:`body_roi_from_bbox`), and maps the result back to full-image pixels
(:class:`BodyDetection`). :func:`skeleton_from_body` turns MediaPipe's 33 landmarks into the 24
joints of :data:`regard.types.JOINTS` in the robot frame.

MediaPipe 0.10.21 ships only the pose model of ``model_complexity=1`` ("full") inside its wheel;
the lite (0) and heavy (2) models are downloaded on first use, which regard never does, so
:class:`PoseConfig` accepts 1 only.

Speed: in its tracking mode (``static_image_mode=False``) MediaPipe pose skips its person
detector and reuses the previous call's landmarks to place its region of interest, which
roughly halves its cost. That holds while the image it sees keeps its geometry, so
:class:`PoseEstimator` keeps one pose graph per tracked person (``key``) and keeps that
person's crop window fixed while the requested region stays mostly inside it. When the window
has to move, the graph goes on tracking in the new window (the person is still near where the
last landmarks put them, in window coordinates); the graph is never reset, because a reset
restarts it and reloads its models (about ten times the cost of a tracked call). When the
graph loses the person, it runs its detector on the next call, which is made at once.

MediaPipe is imported lazily inside :class:`PoseEstimator`; the data types and geometry here
need only numpy (OpenCV only to undistort points of a camera with distortion).
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import OrderedDict
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError, DependencyNotInstalled
from regard.perception.camera_model import Extrinsics, Intrinsics
from regard.perception.landmarks import landmarks_array
from regard.perception.mediapipe_call import run_solution
from regard.types import JOINTS, Skeleton

__all__ = [
    "MEDIAPIPE_POSE_LANDMARKS",
    "N_POSE_LANDMARKS",
    "POSE_TO_JOINTS",
    "BodyDetection",
    "BodyRoiConfig",
    "PoseConfig",
    "PoseEstimator",
    "body_from_landmarks",
    "body_roi_from_bbox",
    "body_roi_from_face",
    "body_translation_cam",
    "clip_roi",
    "skeleton_from_body",
]

_log = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]
Box = tuple[float, float, float, float]

N_POSE_LANDMARKS = 33
"""Number of MediaPipe pose landmarks."""

MEDIAPIPE_POSE_LANDMARKS: tuple[str, ...] = (
    "nose",
    "left_eye_inner", "left_eye", "left_eye_outer",
    "right_eye_inner", "right_eye", "right_eye_outer",
    "left_ear", "right_ear", "mouth_left", "mouth_right",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_pinky", "right_pinky",
    "left_index", "right_index", "left_thumb", "right_thumb",
    "left_hip", "right_hip", "left_knee", "right_knee",
    "left_ankle", "right_ankle", "left_heel", "right_heel",
    "left_foot_index", "right_foot_index",
)  # fmt: skip
"""MediaPipe's ``PoseLandmark`` names in index order ("left" is the person's own left)."""

POSE_TO_JOINTS: tuple[tuple[int, ...], ...] = (
    (0,),  # nose
    (2,),  # left_eye
    (5,),  # right_eye
    (7,),  # left_ear
    (8,),  # right_ear
    (11, 12),  # neck: midpoint of the shoulders (MediaPipe has no neck landmark)
    (11,), (12,),  # shoulders
    (13,), (14,),  # elbows
    (15,), (16,),  # wrists
    (23,), (24,),  # hips
    (25,), (26,),  # knees
    (27,), (28,),  # ankles
    (31,), (32,),  # big toes: MediaPipe's "foot index", the tip of the foot
    (), (),  # small toes: MediaPipe has none; left NaN
    (29,), (30,),  # heels
)  # fmt: skip
"""For each joint of :data:`regard.types.JOINTS`, the MediaPipe landmarks it is the mean of;
empty where MediaPipe has no counterpart (the small toes stay NaN)."""

if len(POSE_TO_JOINTS) != len(JOINTS):  # pragma: no cover - a guard on the table above
    raise RuntimeError("POSE_TO_JOINTS must have one entry per joint of regard.types.JOINTS")

_SINGLE_ROWS = np.array([row for row, src in enumerate(POSE_TO_JOINTS) if len(src) == 1])
_SINGLE_SOURCES = np.array([src[0] for src in POSE_TO_JOINTS if len(src) == 1])
_MEAN_ROWS = tuple((row, src) for row, src in enumerate(POSE_TO_JOINTS) if len(src) > 1)
_HEAD_CENTRE = (7, 8)  # the ears: the head's centre, where a face model's origin sits
_SCORE_LANDMARKS = (0, 11, 12)  # nose and shoulders: a person is there


@dataclass(frozen=True, slots=True, eq=False)
class BodyDetection:
    """One body found by MediaPipe pose, in full-image coordinates.

    Attributes
    ----------
    bbox_px
        ``(x0, y0, x1, y1)`` of the landmarks with visibility >= 0.5 (all of them when none
        is), clipped to the image, pixels.
    landmarks_px
        Shape (33, 3): x px, y px, visibility in [0, 1], in MediaPipe's landmark order
        (:data:`MEDIAPIPE_POSE_LANDMARKS`).
    world_m
        Shape (33, 3): MediaPipe's world landmarks, metres, origin between the hips, axes
        aligned with the camera's (x right, y down, z away from the camera).
    score
        Mean visibility of the nose and both shoulders, in [0, 1].
    roi_px
        The region of the image pose ran on, ``(x0, y0, x1, y1)`` px.
    """

    bbox_px: Box
    landmarks_px: FloatArray
    world_m: FloatArray
    score: float
    roi_px: Box = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("landmarks_px", "world_m"):
            value = np.array(getattr(self, name), dtype=np.float64)
            if value.shape != (N_POSE_LANDMARKS, 3):
                raise ConfigError(
                    f"BodyDetection.{name} must have shape ({N_POSE_LANDMARKS}, 3), "
                    f"got {value.shape}"
                )
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def visibility(self) -> FloatArray:
        """Per-landmark visibility, shape (33,)."""
        return np.asarray(self.landmarks_px[:, 2])

    def head_box_px(self, min_visibility: float = 0.5) -> Box | None:
        """A face-sized square box around the head, px.

        Centred on the visible face landmarks (nose, eyes, ears, mouth) and as wide as the ears
        (1.6 times the eye span when an ear is hidden). With fewer than two face landmarks
        visible (a person seen from behind) but both shoulders, the head is placed above the
        shoulders' midpoint, 0.45 shoulder spans wide and 0.6 spans up; otherwise None.
        """
        face = self.landmarks_px[:11]
        seen = face[:, 2] >= min_visibility
        shoulders = self.landmarks_px[11:13]
        span = float(np.hypot(*(shoulders[0, :2] - shoulders[1, :2])))
        shoulders_seen = bool((shoulders[:, 2] >= min_visibility).all())
        if np.count_nonzero(seen) >= 2:
            centre = face[seen, :2].mean(axis=0)
            if seen[7] and seen[8]:
                width = float(np.hypot(*(face[7, :2] - face[8, :2])))
            elif seen[2] and seen[5]:
                width = 1.6 * float(np.hypot(*(face[2, :2] - face[5, :2])))
            else:
                width = float(np.ptp(face[seen, 0])) * 2.0
            if width < 1.0 and shoulders_seen:
                width = 0.4 * span
        elif shoulders_seen and span >= 4.0:
            centre = shoulders[:, :2].mean(axis=0) - (0.0, 0.6 * span)
            width = 0.45 * span
        else:
            return None
        half = max(width, 4.0) / 2.0
        return (
            float(centre[0] - half),
            float(centre[1] - half),
            float(centre[0] + half),
            float(centre[1] + half),
        )


# --------------------------------------------------------------------------------------------
# Regions of interest
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class BodyRoiConfig:
    """How far around a face the body region reaches, in face sizes (the face box's larger side).

    A standing adult is about 7.5 head heights tall and spans about as much with the arms out;
    the defaults leave room for a hand raised above the head and arms held out to the side.
    """

    half_width_faces: float = 3.0
    """Half the region's width, from the face's centre, in face sizes."""
    above_faces: float = 2.0
    """How far above the top of the face the region starts (raised hands), in face sizes."""
    below_faces: float = 7.0
    """How far below the bottom of the face the region ends (the feet), in face sizes."""
    bbox_pad: float = 0.25
    """Padding around a previous body box on each side, as a fraction of its larger side."""

    def __post_init__(self) -> None:
        for name in ("half_width_faces", "above_faces", "below_faces", "bbox_pad"):
            value = getattr(self, name)
            if not 0.0 <= value < math.inf:
                raise ConfigError(f"BodyRoiConfig.{name}={value!r} must be finite and >= 0")
        if self.half_width_faces == 0.0:
            raise ConfigError("BodyRoiConfig.half_width_faces must be > 0")


def clip_roi(roi_px: Box, image_shape: tuple[int, ...]) -> Box | None:
    """``roi_px`` clipped to an image of shape (H, W, ...); None when nothing is left."""
    height, width = image_shape[0], image_shape[1]
    x0, y0 = max(0.0, float(roi_px[0])), max(0.0, float(roi_px[1]))
    x1, y1 = min(float(width), float(roi_px[2])), min(float(height), float(roi_px[3]))
    if not (x1 - x0 >= 2.0 and y1 - y0 >= 2.0):
        return None
    return (x0, y0, x1, y1)


def body_roi_from_face(
    face_bbox_px: Box, image_shape: tuple[int, ...], config: BodyRoiConfig | None = None
) -> Box | None:
    """The region of the image where the body under a face should be, px, clipped.

    Parameters
    ----------
    face_bbox_px
        ``(x0, y0, x1, y1)`` of the face, px.
    image_shape
        Shape of the full image, (H, W[, 3]).
    config
        The region's extent in face sizes (:class:`BodyRoiConfig` defaults).

    Returns
    -------
    ``(x0, y0, x1, y1)`` px, or None when the region falls outside the image.
    """
    c = config if config is not None else BodyRoiConfig()
    x0, y0, x1, y1 = (float(v) for v in face_bbox_px)
    size = max(x1 - x0, y1 - y0)
    if not size > 0.0:
        return None
    cx = 0.5 * (x0 + x1)
    roi = (
        cx - c.half_width_faces * size,
        y0 - c.above_faces * size,
        cx + c.half_width_faces * size,
        y1 + c.below_faces * size,
    )
    return clip_roi(roi, image_shape)


def body_roi_from_bbox(
    body_bbox_px: Box, image_shape: tuple[int, ...], config: BodyRoiConfig | None = None
) -> Box | None:
    """A previous body box padded by :attr:`BodyRoiConfig.bbox_pad` on each side, clipped."""
    c = config if config is not None else BodyRoiConfig()
    x0, y0, x1, y1 = (float(v) for v in body_bbox_px)
    pad = c.bbox_pad * max(x1 - x0, y1 - y0)
    return clip_roi((x0 - pad, y0 - pad, x1 + pad, y1 + pad), image_shape)


def _intersection(a: Box, b: Box) -> Box:
    return (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))


def _area(box: Box) -> float:
    return max(0.0, box[2] - box[0]) * max(0.0, box[3] - box[1])


# --------------------------------------------------------------------------------------------
# The estimator
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class PoseConfig:
    """Settings of :class:`PoseEstimator` (MediaPipe pose, legacy solutions API)."""

    model_complexity: int = 1
    """MediaPipe's pose model; only 1 ("full") ships inside the mediapipe 0.10.21 wheel."""
    min_detection_confidence: float = 0.5
    """MediaPipe's person-detector threshold, [0, 1]."""
    min_tracking_confidence: float = 0.5
    """MediaPipe's landmark-tracking threshold below which it re-detects, [0, 1]."""
    track_in_region: bool = True
    """Keep one tracking-mode graph per person key (about half the cost per call); False runs
    every call in static-image mode (the detector every time)."""
    smooth_landmarks: bool = False
    """MediaPipe's own landmark filter; off by default because a scheduled person is not seen
    every frame and the filter assumes 30 Hz input."""
    max_graphs: int = 8
    """Most per-person graphs kept at once; the least recently used is closed beyond that."""
    keep_window_min_coverage: float = 0.85
    """A person's crop window is kept while it holds at least this fraction of the requested
    region (which jitters with the face box from frame to frame)..."""
    keep_window_min_area: float = 0.5
    """... and the region covers at least this fraction of the window's area; otherwise the
    window moves to the region (the graph goes on tracking in it)."""

    def __post_init__(self) -> None:
        if self.model_complexity != 1:
            raise ConfigError(
                f"PoseConfig.model_complexity={self.model_complexity!r}: only 1 ships inside "
                "mediapipe 0.10.21 (0 and 2 would be downloaded at run time)"
            )
        for name in ("min_detection_confidence", "min_tracking_confidence"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"PoseConfig.{name}={value!r} is outside [0, 1]")
        if self.max_graphs < 1:
            raise ConfigError(f"PoseConfig.max_graphs={self.max_graphs!r} must be >= 1")
        if not 0.0 < self.keep_window_min_coverage <= 1.0:
            raise ConfigError(
                f"PoseConfig.keep_window_min_coverage={self.keep_window_min_coverage!r} is "
                "outside (0, 1]"
            )
        if not 0.0 < self.keep_window_min_area <= 1.0:
            raise ConfigError(
                f"PoseConfig.keep_window_min_area={self.keep_window_min_area!r} is outside (0, 1]"
            )


@dataclass(slots=True)
class _Graph:
    pose: Any
    window: Box | None = None
    tracking: bool = False


class PoseEstimator:
    """MediaPipe pose on a region of the full image, one body per call.

    Parameters
    ----------
    config
        MediaPipe settings and the per-person graph policy (:class:`PoseConfig`).

    Notes
    -----
    Call :meth:`close` (or use the estimator as a context manager) to free MediaPipe's graphs;
    :meth:`forget` frees one person's graph when its track ends.
    """

    def __init__(self, config: PoseConfig | None = None) -> None:
        self.config = config if config is not None else PoseConfig()
        try:
            import cv2
            from mediapipe.python.solutions import pose as mp_pose
        except ImportError as exc:  # pragma: no cover - depends on the installation
            raise DependencyNotInstalled("mediapipe", "camera", "body pose") from exc
        self._cv2 = cv2
        self._mp_pose = mp_pose
        self._graphs: OrderedDict[Hashable, _Graph] = OrderedDict()
        self._static: _Graph | None = None
        self.calls = 0
        """Number of :meth:`estimate` calls that ran MediaPipe."""
        self.detections = 0
        """Number of calls in which MediaPipe ran its person detector (static or re-detect)."""
        self.model_s = 0.0
        """Seconds spent inside MediaPipe's pose graphs, cumulative."""
        self._lock = threading.Lock()

    def _new_graph(self, static: bool) -> _Graph:
        c = self.config
        pose = self._mp_pose.Pose(
            static_image_mode=static,
            model_complexity=c.model_complexity,
            smooth_landmarks=c.smooth_landmarks,
            enable_segmentation=False,
            min_detection_confidence=c.min_detection_confidence,
            min_tracking_confidence=c.min_tracking_confidence,
        )
        return _Graph(pose)

    def _graph_for(self, key: Hashable | None) -> _Graph:
        with self._lock:
            return self._graph_locked(key)

    def _graph_locked(self, key: Hashable | None) -> _Graph:
        if key is None or not self.config.track_in_region:
            if self._static is None:
                self._static = self._new_graph(static=True)
            return self._static
        graph = self._graphs.get(key)
        if graph is None:
            graph = self._new_graph(static=False)
            self._graphs[key] = graph
            while len(self._graphs) > self.config.max_graphs:
                _, old = self._graphs.popitem(last=False)
                old.pose.close()
        self._graphs.move_to_end(key)
        return graph

    def estimate(
        self,
        image_bgr: npt.NDArray[np.uint8],
        roi_px: Box | None = None,
        key: Hashable | None = None,
    ) -> BodyDetection | None:
        """Fit one body inside ``roi_px`` of ``image_bgr``.

        Parameters
        ----------
        image_bgr
            The full frame, (H, W, 3) uint8, BGR (OpenCV order).
        roi_px
            ``(x0, y0, x1, y1)`` px of the region to search (clipped to the image); the whole
            image when None.
        key
            The person this region belongs to (a track id): with
            :attr:`PoseConfig.track_in_region` their own tracking graph and crop window are
            used. None runs a static-image pass.

        Returns
        -------
        BodyDetection or None
            The body in full-image pixels, or None when MediaPipe found none (or the region is
            empty).

        Notes
        -----
        Calls for different keys may run at once on different threads (each key has its own
        graph); calls for one key, or without a key, must not overlap.
        """
        image = np.asarray(image_bgr)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ConfigError(
                f"PoseEstimator.estimate needs an (H, W, 3) uint8 BGR image, got shape "
                f"{image.shape} dtype {image.dtype}"
            )
        full: Box = (0.0, 0.0, float(image.shape[1]), float(image.shape[0]))
        roi = clip_roi(roi_px if roi_px is not None else full, image.shape)
        if roi is None:
            return None
        graph = self._graph_for(key)
        window = roi
        if graph is not self._static:
            keep = (
                graph.window is not None
                and _area(_intersection(graph.window, roi))
                >= self.config.keep_window_min_coverage * _area(roi)
                and _area(roi) >= self.config.keep_window_min_area * _area(graph.window)
            )
            if keep and graph.window is not None:
                window = graph.window
            graph.window = window
        was_tracking = graph.tracking
        body = self._run(graph, image, window)
        if body is None and graph is not self._static and was_tracking:
            # Lost while tracking: MediaPipe runs its detector on its next call, so call now.
            body = self._run(graph, image, window)
        return body

    def _run(
        self, graph: _Graph, image: npt.NDArray[np.uint8], window: Box
    ) -> BodyDetection | None:
        x0, y0 = math.floor(window[0]), math.floor(window[1])
        x1, y1 = math.ceil(window[2]), math.ceil(window[3])
        crop = np.asarray(
            self._cv2.cvtColor(image[y0:y1, x0:x1], self._cv2.COLOR_BGR2RGB), dtype=np.uint8
        )
        start = time.perf_counter()
        result = run_solution(graph.pose, crop)
        elapsed = time.perf_counter() - start
        with self._lock:
            self.calls += 1
            self.detections += graph is self._static or not graph.tracking
            self.model_s += elapsed
        if result.pose_landmarks is None or result.pose_world_landmarks is None:
            graph.tracking = False
            return None
        graph.tracking = graph is not self._static
        height, width = crop.shape[0], crop.shape[1]
        points = landmarks_array(result.pose_landmarks, ("x", "y", "visibility"))
        points[:, 0] = points[:, 0] * width + x0
        points[:, 1] = points[:, 1] * height + y0
        world = landmarks_array(result.pose_world_landmarks)
        return body_from_landmarks(points, world, image.shape, (x0, y0, x1, y1))

    def discover(
        self,
        image_bgr: npt.NDArray[np.uint8],
        exclude_px: Sequence[Box] = (),
        fill: int = 114,
    ) -> BodyDetection | None:
        """Look for a body outside the people already tracked (one static-image pass).

        The regions in ``exclude_px`` (tracked people's body regions) are painted grey on a
        copy of the frame, so MediaPipe, which fits the most prominent body in an image, has
        to find someone else: a person whose face was not detected (seen from behind, in
        profile, too far). One call finds at most one new body; the pose schedule spaces the
        calls out (:meth:`regard.perception.pose_schedule.RoundRobinPoseSchedule.discovery_due`).

        Parameters
        ----------
        image_bgr
            The full frame, (H, W, 3) uint8 BGR; it is not modified.
        exclude_px
            Boxes ``(x0, y0, x1, y1)`` px to hide.
        fill
            The grey level painted over them.
        """
        image = np.asarray(image_bgr)
        if exclude_px:
            image = image.copy()
            for box in exclude_px:
                clipped = clip_roi(box, image.shape)
                if clipped is not None:
                    x0, y0 = math.floor(clipped[0]), math.floor(clipped[1])
                    x1, y1 = math.ceil(clipped[2]), math.ceil(clipped[3])
                    image[y0:y1, x0:x1] = fill
        return self.estimate(image, None, key=None)

    def forget(self, key: Hashable) -> None:
        """Close the graph of a person whose track ended."""
        with self._lock:
            graph = self._graphs.pop(key, None)
        if graph is not None:
            graph.pose.close()

    def close(self) -> None:
        """Free every MediaPipe graph."""
        for graph in self._graphs.values():
            graph.pose.close()
        self._graphs.clear()
        if self._static is not None:
            self._static.pose.close()
            self._static = None

    def __enter__(self) -> PoseEstimator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def body_from_landmarks(
    landmarks_px: FloatArray,
    world_m: FloatArray,
    image_shape: tuple[int, ...],
    roi_px: Box = (0.0, 0.0, 0.0, 0.0),
    min_visibility: float = 0.5,
) -> BodyDetection:
    """A :class:`BodyDetection` from full-image landmarks (33, 3) and world landmarks (33, 3).

    The box spans the landmarks with visibility >= ``min_visibility`` (all of them when none
    is), clipped to the image; the score is the mean visibility of the nose and shoulders.
    """
    points = np.asarray(landmarks_px, dtype=np.float64)
    seen = points[:, 2] >= min_visibility
    use = points[seen] if seen.any() else points
    box = (
        float(use[:, 0].min()), float(use[:, 1].min()),
        float(use[:, 0].max()), float(use[:, 1].max()),
    )  # fmt: skip
    height, width = image_shape[0], image_shape[1]
    box = (
        min(max(box[0], 0.0), width), min(max(box[1], 0.0), height),
        min(max(box[2], 0.0), width), min(max(box[3], 0.0), height),
    )  # fmt: skip
    score = float(points[list(_SCORE_LANDMARKS), 2].mean())
    roi = tuple(float(v) for v in roi_px)
    return BodyDetection(box, points, np.asarray(world_m, dtype=np.float64), score, roi)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# Skeletons in the robot frame
# --------------------------------------------------------------------------------------------


def _undistort(points_px: FloatArray, intrinsics: Intrinsics) -> FloatArray:
    if not intrinsics.distortion:
        return points_px
    import cv2

    undistorted = cv2.undistortPoints(
        points_px.reshape(-1, 1, 2),
        intrinsics.matrix,
        intrinsics.dist_coeffs,
        P=intrinsics.matrix,
    )
    return np.asarray(undistorted, dtype=np.float64).reshape(-1, 2)


def body_translation_cam(
    body: BodyDetection, intrinsics: Intrinsics, min_visibility: float = 0.5
) -> FloatArray | None:
    """Where the body's hip centre is in the camera frame, from its apparent size, m.

    MediaPipe's world landmarks give the body's shape in metres with camera-aligned axes; the
    translation ``T`` that makes their pinhole projection best match the image landmarks solves
    a linear least-squares problem, two equations per visible landmark ``i``:

    ``fx Tx - (u_i - cx) Tz = (u_i - cx) Z_i - fx X_i`` and
    ``fy Ty - (v_i - cy) Tz = (v_i - cy) Z_i - fy Y_i``,

    weighted by visibility. The depth is only as good as MediaPipe's metric body size (it
    assumes an average adult: a child reads as farther away) and the focal length.

    Returns None with fewer than three visible landmarks or a solution behind the camera.
    """
    uv = _undistort(np.asarray(body.landmarks_px[:, :2]), intrinsics)
    vis = body.visibility
    seen = vis >= min_visibility
    if np.count_nonzero(seen) < 3:
        return None
    world = body.world_m[seen]
    du, dv = uv[seen, 0] - intrinsics.cx, uv[seen, 1] - intrinsics.cy
    n = world.shape[0]
    a = np.zeros((2 * n, 3))
    b = np.empty(2 * n)
    a[:n, 0], a[:n, 2] = intrinsics.fx, -du
    a[n:, 1], a[n:, 2] = intrinsics.fy, -dv
    b[:n] = du * world[:, 2] - intrinsics.fx * world[:, 0]
    b[n:] = dv * world[:, 2] - intrinsics.fy * world[:, 1]
    w = np.sqrt(np.concatenate([vis[seen], vis[seen]]))
    solution, *_ = np.linalg.lstsq(a * w[:, None], b * w, rcond=None)
    if not np.all(np.isfinite(solution)) or solution[2] + float(world[:, 2].min()) <= 0.05:
        return None
    return np.asarray(solution, dtype=np.float64)


def skeleton_from_body(
    body: BodyDetection,
    intrinsics: Intrinsics,
    extrinsics: Extrinsics,
    anchor_cam_m: FloatArray | None = None,
    *,
    min_visibility: float = 0.5,
) -> Skeleton | None:
    """The body's joints (:data:`regard.types.JOINTS`) in the robot frame, metres.

    Parameters
    ----------
    body
        The detection (MediaPipe's world landmarks give the body's metric shape, origin between
        the hips, axes aligned with the camera's).
    intrinsics, extrinsics
        The camera, and its pose in the robot frame.
    anchor_cam_m
        The centre of the person's head in the camera frame, m, when known (a face model's
        origin from head-pose PnP): the skeleton is placed so the midpoint of its ears lands
        there. Without it (or with the ears hidden) the body is placed by its apparent size
        (:func:`body_translation_cam`).
    min_visibility
        Landmarks below this visibility are not trusted: their joints are NaN, and they do not
        enter the placement.

    Returns
    -------
    Skeleton or None
        None when the body cannot be placed (too few visible landmarks).
    """
    world = body.world_m
    vis = body.visibility
    translation: FloatArray | None = None
    if anchor_cam_m is not None:
        anchor = np.asarray(anchor_cam_m, dtype=np.float64).reshape(3)
        ears = list(_HEAD_CENTRE)
        if np.all(np.isfinite(anchor)) and bool((vis[ears] >= min_visibility).any()):
            seen_ears = [i for i in ears if vis[i] >= min_visibility]
            translation = anchor - world[seen_ears].mean(axis=0)
    if translation is None:
        translation = body_translation_cam(body, intrinsics, min_visibility)
    if translation is None:
        return None
    cam = world + translation
    positions = np.full((len(JOINTS), 3), np.nan)
    seen = vis[_SINGLE_SOURCES] >= min_visibility
    positions[_SINGLE_ROWS[seen]] = cam[_SINGLE_SOURCES[seen]]
    for row, sources in _MEAN_ROWS:
        if all(vis[i] >= min_visibility for i in sources):
            positions[row] = cam[list(sources)].mean(axis=0)
    ok = ~np.isnan(positions[:, 0])
    positions[ok] = extrinsics.to_robot(positions[ok])
    return Skeleton(positions)
