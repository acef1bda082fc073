"""The camera perception stage: frames in, the simulator's PersonObservations and GazeSamples out.

Per frame, :class:`CameraPerception`

1. finds the faces (:class:`regard.perception.faces.FaceDetector`: full-range detection on a
   schedule, face mesh with iris on an upscaled window of each face);
2. follows the people (:class:`regard.perception.tracking.PersonTracker`, norfair) so each keeps
   its ``person_id`` through blinks of the detector, short occlusions and crossings;
3. fits each face's head pose by PnP and its eye gaze with a confidence
   (:mod:`regard.perception.face_model`, :mod:`regard.perception.gaze`; or an L2CS-Net model,
   :mod:`regard.perception.l2cs`);
4. optionally fits bodies (MediaPipe pose per tracked person's region, on the schedule of
   :mod:`regard.perception.pose_schedule`; the tracker carries each skeleton between refreshes),
   their action cues (:mod:`regard.perception.actions`) and the facial expression
   (:mod:`regard.perception.emotion`);
5. emits one :class:`regard.types.PersonObservation` and one :class:`regard.types.GazeSample` per
   tracked person: a person whose face was not seen this frame gets a dropout sample
   (``valid=False``), a blink or a low-confidence estimate an invalid one, never a silent guess.

Angles are relative to the camera (:mod:`regard.types`); skeletons and the person's position are
in the robot frame through the camera's :class:`regard.perception.camera_model.Extrinsics`, which
the caller passes in (from a robot model or a file). The frame is dropped after processing.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError
from regard.perception.camera_model import Extrinsics, Intrinsics
from regard.perception.face_model import HeadPoseEstimate, solve_head_pose
from regard.perception.faces import FaceDetection, FaceDetectorConfig
from regard.perception.frames import Frame
from regard.perception.gaze import GazeConfig, GazeEstimate, estimate_gaze
from regard.types import Emotion, GazeAngles, GazeSample, HeadPose, PersonObservation, Skeleton

__all__ = [
    "CameraPerception",
    "PerceptionConfig",
    "PerceptionResult",
    "PersonPercept",
]

logger = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]
GazeBackend = Literal["geometric", "l2cs"]


@dataclass(frozen=True, slots=True)
class PerceptionConfig:
    """What the camera stage runs.

    Attributes
    ----------
    faces
        Face detection and mesh settings.
    gaze
        Eye model and confidence thresholds.
    bodies
        Fit a body (MediaPipe pose) per tracked person, on a schedule.
    pose_schedule
        ``schedule`` (every skeleton refreshed at 7.5 Hz or more, the tracker carrying it in
        between) or ``every_frame`` (pose on every person every frame, the baseline).
    actions
        Derive action cues from the skeletons over time (needs ``bodies``).
    emotion
        Classify the facial expression from the face mesh.
    gaze_backend
        ``geometric`` (iris and eyeball model, the default) or ``l2cs`` (an L2CS-Net model;
        needs ``l2cs_weights``).
    l2cs_weights
        Path of the L2CS-Net weights file the user supplies.
    skeleton_max_age_s
        A skeleton older than this is no longer reported for its person, s.
    pose_workers
        Threads that run a frame's pose estimates alongside its face pass (MediaPipe releases
        the GIL while its graph runs, so with a free core they overlap, and two people's poses
        run at once); each starts from the tracks of the frame before. 0 runs them one after
        the other on the caller's thread, after the face pass.
    """

    faces: FaceDetectorConfig = field(default_factory=FaceDetectorConfig)
    gaze: GazeConfig = field(default_factory=GazeConfig)
    bodies: bool = False
    pose_schedule: Literal["schedule", "every_frame"] = "schedule"
    actions: bool = True
    emotion: bool = True
    gaze_backend: GazeBackend = "geometric"
    l2cs_weights: str | None = None
    skeleton_max_age_s: float = 0.5
    pose_workers: int = 2

    def __post_init__(self) -> None:
        if not 0 <= self.pose_workers <= 16:
            raise ConfigError(
                f"PerceptionConfig.pose_workers={self.pose_workers} is outside 0..16 threads"
            )
        if self.gaze_backend not in ("geometric", "l2cs"):
            raise ConfigError(
                f"PerceptionConfig.gaze_backend={self.gaze_backend!r} is not 'geometric' or 'l2cs'"
            )
        if self.gaze_backend == "l2cs" and not self.l2cs_weights:
            raise ConfigError("PerceptionConfig.gaze_backend='l2cs' needs l2cs_weights (a file)")
        if not 0.0 < self.skeleton_max_age_s <= 10.0:
            raise ConfigError(
                f"PerceptionConfig.skeleton_max_age_s={self.skeleton_max_age_s} is outside 0..10 s"
            )


@dataclass(frozen=True, slots=True, eq=False)
class PersonPercept:
    """Everything perceived about one tracked person in one frame (observation plus details).

    Attributes
    ----------
    observation
        What later stages consume.
    gaze_sample
        The gaze sample (a dropout when the face was not seen).
    bbox_px
        The tracked head box (current or predicted), px.
    face
        This frame's face, if seen.
    head
        The fitted head (rotation, position in the camera frame), if any.
    gaze
        The gaze estimate with its per-eye state, if any.
    position_m
        The head's position in the robot frame, m.
    distance_m
        Horizontal distance of the head from the robot's vertical axis (robot-frame x, y), m.
    emotion_probabilities
        Probability per FER class, when classified.
    """

    observation: PersonObservation
    gaze_sample: GazeSample
    bbox_px: tuple[float, float, float, float]
    face: FaceDetection | None = None
    head: HeadPoseEstimate | None = None
    gaze: GazeEstimate | None = None
    position_m: FloatArray | None = None
    distance_m: float | None = None
    emotion_probabilities: dict[Emotion, float] | None = None


@dataclass(frozen=True, slots=True)
class PerceptionResult:
    """One processed frame.

    Attributes
    ----------
    t
        The frame's time, s.
    index
        The frame's index in its source.
    people
        One entry per tracked person, by person id.
    model_s
        Time spent inside the vendor models this frame (MediaPipe's graph calls, torch; an
        emotion estimator counts when it has a true ``uses_model`` attribute), s.
    total_s
        Time the whole frame took, s.
    own_s
        Time regard's own code took on the caller's thread: ``total_s`` less the vendor calls
        made there and the wait for the pose workers, s.
    """

    t: float
    index: int
    people: tuple[PersonPercept, ...]
    model_s: float = 0.0
    total_s: float = 0.0
    own_s: float = 0.0

    @property
    def observations(self) -> list[PersonObservation]:
        """The frame's observations, as the simulator gives them."""
        return [p.observation for p in self.people]

    @property
    def gaze_samples(self) -> list[GazeSample]:
        """The frame's gaze samples, one per tracked person."""
        return [p.gaze_sample for p in self.people]


class _Timed:
    """Wraps a vendor model's call and adds its time to a counter.

    A part that counts its own time inside the vendor's code (a float ``model_s`` attribute,
    as :class:`regard.perception.faces.FaceDetector` and
    :class:`regard.perception.bodies.PoseEstimator` keep) adds what that count grew by: only
    the graph calls, not the part's own cropping and conversion around them. Any other part
    counts whole."""

    def __init__(self, counter: list[float]) -> None:
        self.counter = counter

    def __call__(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        owner: Any = getattr(fn, "__self__", None)
        before = getattr(owner, "model_s", None)
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            if isinstance(before, float):
                self.counter[0] += float(owner.model_s) - before
            else:
                self.counter[0] += time.perf_counter() - start


class CameraPerception:
    """Frames -> PersonObservations and GazeSamples.

    Parameters
    ----------
    intrinsics
        The camera (rescaled to each frame's size when that differs).
    extrinsics
        The camera's pose in the robot frame; the camera at the origin looking along +x when
        ``None``.
    config
        What to run.
    face_detector
        Injected detector (anything with ``detect(image) -> list[FaceDetection]`` and
        ``close()``); a :class:`regard.perception.faces.FaceDetector` by default.
    tracker, pose_estimator, pose_schedule, action_detector, emotion_estimator, gaze_model
        Injected parts; built from ``config`` when ``None``.
    """

    def __init__(
        self,
        intrinsics: Intrinsics,
        extrinsics: Extrinsics | None = None,
        config: PerceptionConfig | None = None,
        *,
        face_detector: Any = None,
        tracker: Any = None,
        pose_estimator: Any = None,
        pose_schedule: Any = None,
        action_detector: Any = None,
        emotion_estimator: Any = None,
        gaze_model: Any = None,
    ) -> None:
        self.config = config or PerceptionConfig()
        self.intrinsics = intrinsics
        self.extrinsics = extrinsics or Extrinsics()
        cfg = self.config
        if face_detector is None:
            from regard.perception.faces import FaceDetector

            face_detector = FaceDetector(cfg.faces)
        self.faces = face_detector
        if tracker is None:
            from regard.perception.tracking import PersonTracker

            tracker = PersonTracker()
        self.tracker = tracker
        self.pose = pose_estimator
        self.schedule = pose_schedule
        if cfg.bodies and self.pose is None:
            from regard.perception.bodies import PoseEstimator

            self.pose = PoseEstimator()
        if cfg.bodies and self.schedule is None:
            from regard.perception.pose_schedule import make_pose_schedule

            self.schedule = make_pose_schedule(cfg.pose_schedule)
        self.actions = action_detector
        if cfg.bodies and cfg.actions and self.actions is None:
            from regard.perception.actions import ActionDetector

            self.actions = ActionDetector()
        self.emotion = emotion_estimator
        if cfg.emotion and self.emotion is None:
            from regard.perception.emotion import GeometricEmotion

            self.emotion = GeometricEmotion()
        self.gaze_model = gaze_model
        if cfg.gaze_backend == "l2cs" and self.gaze_model is None:
            from regard.perception.l2cs import L2CSGaze

            assert cfg.l2cs_weights is not None
            self.gaze_model = L2CSGaze.from_file(cfg.l2cs_weights)
        self._heads: dict[int, HeadPoseEstimate] = {}
        self._person_ids: dict[int, str] = {}
        self._tracks: list[Any] = []
        self._scaled: Intrinsics = intrinsics
        self._model_s = [0.0]
        self._timed = _Timed(self._model_s)
        self._pool: ThreadPoolExecutor | None = None
        if (
            cfg.bodies
            and cfg.pose_workers > 0
            and isinstance(getattr(self.pose, "model_s", None), float)
        ):
            self._pool = ThreadPoolExecutor(cfg.pose_workers, thread_name_prefix="regard-pose")
        self.pose_failures = 0
        """Pose runs on the workers that raised (dropped, logged)."""
        self.frames = 0
        self.dropped = 0
        """Frames that could not be processed (bad image), dropped and counted."""

    def intrinsics_for(self, frame: Frame) -> Intrinsics:
        """The camera's intrinsics at ``frame``'s resolution (for drawing on it)."""
        return self._camera(frame)

    def _camera(self, frame: Frame) -> Intrinsics:
        if (self._scaled.width, self._scaled.height) != (frame.width, frame.height):
            self._scaled = self.intrinsics.scaled(frame.width, frame.height)
        return self._scaled

    def process(self, frame: Frame) -> PerceptionResult:
        """Perceive one frame (a bad frame gives an empty result and is counted)."""
        start = time.perf_counter()
        self._model_s[0] = 0.0
        image = frame.image
        if not (
            isinstance(image, np.ndarray)
            and image.ndim == 3
            and image.shape[2] == 3
            and image.dtype == np.uint8
        ):
            self.dropped += 1
            return PerceptionResult(frame.t, frame.index, ())
        self.frames += 1
        camera = self._camera(frame)
        found = self._discover(image, frame.t) if self.config.bodies else []
        pending = self._submit_poses(image, frame.t)
        faces = self._timed(self.faces.detect, image)
        tracks = self.tracker.update(faces, found, frame.t)
        self._tracks = tracks
        wait = 0.0
        if pending is not None:
            bodies, wait = self._collect_poses(pending, tracks, frame.t)
        elif self.config.bodies:
            bodies = self._bodies(tracks, image, frame.t)
        else:
            bodies = {}
        for ended in getattr(self.tracker, "ended", ()):
            self._heads.pop(ended, None)
            if self.pose is not None and hasattr(self.pose, "forget"):
                self.pose.forget(ended)
            person = self._person_ids.pop(ended, None)
            if person is not None and self.actions is not None and hasattr(self.actions, "forget"):
                self.actions.forget(person)
        for track in tracks:
            self._person_ids[track.track_id] = str(track.person_id)
        people = tuple(
            self._person(track, frame, image, camera, bodies.get(track.track_id, track.body))
            for track in tracks
        )
        total = time.perf_counter() - start
        own = max(0.0, total - self._model_s[0] - wait)
        if pending is not None:  # the pose workers' time inside MediaPipe
            self._model_s[0] += float(self.pose.model_s) - pending[1]
        return PerceptionResult(frame.t, frame.index, people, self._model_s[0], total, own)

    # ------------------------------------------------------------------------------------

    def _discover(self, image: Any, t: float) -> list[Any]:
        """Now and then, a pose pass over the frame with the tracked people hidden: a body whose
        face was not seen (from behind, too far) becomes a track of its own."""
        assert self.pose is not None and self.schedule is not None
        if not hasattr(self.pose, "discover") or not self.schedule.discovery_due(t):
            return []
        hidden = self.schedule.exclusion_regions(self._tracks, t, image.shape)
        body = self._timed(self.pose.discover, image, hidden)
        return [] if body is None else [body]

    def _submit_poses(self, image: Any, t: float) -> tuple[list[Any], float] | None:
        """With pose workers, start this frame's pose runs before the face pass, on the
        regions of the tracks as they stood at the last frame (the schedule's choice, each
        person's own tracking graph); None without workers or bodies."""
        if self._pool is None or not self._tracks:
            return None
        assert self.pose is not None and self.schedule is not None
        before = float(self.pose.model_s)
        jobs = [
            (request, self._pool.submit(self.pose.estimate, image, request.roi_px, request.key))
            for request in self.schedule.plan(self._tracks, t, image.shape)
        ]
        return jobs, before

    def _collect_poses(
        self, pending: tuple[list[Any], float], tracks: Sequence[Any], t: float
    ) -> tuple[dict[int, Any], float]:
        """The bodies the workers fitted, attached to the tracks still alive: (track id ->
        BodyDetection, seconds the caller waited for them)."""
        assert self.schedule is not None
        alive = {track.track_id: track for track in tracks}
        out: dict[int, Any] = {}
        start = time.perf_counter()
        for request, job in pending[0]:
            try:
                body = job.result()
            except Exception:  # a failed pose run is dropped, logged and counted
                logger.exception("pose estimate failed; dropped")
                self.pose_failures += 1
                body = None
            self.schedule.done(request.key, t, body is not None)
            track = alive.get(request.key)
            if body is not None and track is not None:
                out[request.key] = body
                self.tracker.attach_body(request.key, body, t, track.bbox_px)
        return out, time.perf_counter() - start

    def _bodies(self, tracks: Sequence[Any], image: Any, t: float) -> dict[int, Any]:
        """Pose for the tracks the schedule picks this frame: track id -> BodyDetection."""
        assert self.pose is not None and self.schedule is not None
        out: dict[int, Any] = {}
        for request in self.schedule.plan(tracks, t, image.shape):
            body = self._timed(self.pose.estimate, image, request.roi_px, key=request.key)
            self.schedule.done(request.key, t, body is not None)
            if body is not None:
                out[request.key] = body
                self.tracker.attach_body(request.key, body, t, request.track.bbox_px)
        return out

    def _person(
        self, track: Any, frame: Frame, image: Any, camera: Intrinsics, body: Any
    ) -> PersonPercept:
        t = frame.t
        pid = str(track.person_id)
        face: FaceDetection | None = track.face
        head: HeadPoseEstimate | None = None
        gaze: GazeEstimate | None = None
        head_pose: HeadPose | None = None
        angles: GazeAngles | None = None
        sample = GazeSample(t, pid, confidence=0.0, valid=False)
        position = None
        distance = None
        emotion: Emotion | None = None
        probabilities = None
        if face is not None:
            head = solve_head_pose(
                face.landmarks_px, camera, previous=self._heads.get(track.track_id)
            )
            if head is not None:
                self._heads[track.track_id] = head
                head_pose = head.pose
                gaze = estimate_gaze(
                    face.landmarks_px, head, camera, score=face.score, config=self.config.gaze
                )
                if self.gaze_model is not None and gaze.angles is not None:
                    angles_model = self._timed(self.gaze_model.estimate, image, face, head)
                    gaze = GazeEstimate(
                        angles_model, gaze.confidence, gaze.valid, gaze.right, gaze.left,
                        gaze.reason,
                    )  # fmt: skip
                if gaze.angles is not None and gaze.valid:
                    angles = gaze.angles
                    sample = GazeSample(
                        t, pid, angles.yaw, angles.pitch, confidence=gaze.confidence, valid=True
                    )
                elif gaze.angles is not None:
                    sample = GazeSample(
                        t, pid, gaze.angles.yaw, gaze.angles.pitch,
                        confidence=gaze.confidence, valid=False,
                    )  # fmt: skip
                position = self.extrinsics.to_robot(head.position_m)
                distance = float(math.hypot(position[0], position[1]))
            else:
                self._heads.pop(track.track_id, None)
            if self.emotion is not None:
                estimate = (
                    self._timed(self.emotion.estimate, face, image)
                    if getattr(self.emotion, "uses_model", False)
                    else self.emotion.estimate(face, image)
                )
                emotion = estimate.top
                probabilities = dict(estimate.probabilities)
        skeleton = self._skeleton(track, body, head, camera, t)
        actions: frozenset[str] = frozenset()
        if self.actions is not None:
            actions = self.actions.update(pid, skeleton, t)
        observation = PersonObservation(
            t=t,
            person_id=pid,
            skeleton=skeleton,
            head_pose=head_pose,
            gaze=angles,
            actions=actions,
            emotion=emotion,
        )
        return PersonPercept(
            observation, sample, tuple(track.bbox_px), face, head, gaze, position, distance,
            probabilities,
        )  # fmt: skip

    def _skeleton(
        self, track: Any, body: Any, head: HeadPoseEstimate | None, camera: Intrinsics, t: float
    ) -> Skeleton | None:
        if body is not None:
            from regard.perception.bodies import skeleton_from_body

            anchor = head.position_m if head is not None else None
            fitted: Skeleton | None = skeleton_from_body(body, camera, self.extrinsics, anchor)
            self.tracker.attach_skeleton(track.track_id, fitted, t)
            return fitted
        last_t = getattr(track, "last_skeleton_t", None)
        if last_t is not None and t - last_t <= self.config.skeleton_max_age_s:
            carried: Skeleton | None = track.last_skeleton
            return carried
        return None

    def close(self) -> None:
        """Free the models (after the pose workers finish)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        for part in (self.faces, self.pose):
            if part is not None and hasattr(part, "close"):
                part.close()

    def __enter__(self) -> CameraPerception:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
