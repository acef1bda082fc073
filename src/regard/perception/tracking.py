"""Tracking people across frames with norfair, over face and body detections.

Each frame, faces and bodies are first paired into person detections (a body belongs to the
face its head lies in); each person detection is then a head box: the face's box, or a
face-sized box around the body's head landmarks when no face was seen
(:meth:`regard.perception.bodies.BodyDetection.head_box_px`). norfair (Kalman filter per box
corner, greedy matching) follows those boxes; the distance between a detection and a track is
scale-free, in head sizes, so that a face 30 px wide at 4 m and one 200 px wide at 0.6 m are
held to the same standard:

``d = |c_det - c_track| / max(s_det, s_track) + |ln(s_det / s_track)|``

with ``c`` the box centre and ``s`` the mean of its width and height.

:meth:`PersonTracker.update` is called every frame, with empty sequences when nothing was
detected, so that unmatched tracks coast on their Kalman prediction and decay: a track survives
:attr:`TrackerConfig.hit_counter_max` unmatched frames (0.5 s at 30 fps with the default),
which carries ids through blinks of the detector, short occlusions and people crossing.

norfair is imported lazily inside :class:`PersonTracker`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError, DependencyNotInstalled
from regard.perception.bodies import BodyDetection
from regard.types import Skeleton

__all__ = [
    "FaceLike",
    "PersonTracker",
    "Track",
    "TrackerConfig",
    "head_box_distances",
    "pair_faces_and_bodies",
]

FloatArray = npt.NDArray[np.float64]
Box = tuple[float, float, float, float]


class FaceLike(Protocol):
    """What the tracker needs of a face detection (:class:`regard.perception.faces.FaceDetection`
    has it): its box ``(x0, y0, x1, y1)`` in full-image pixels and a score."""

    @property
    def bbox_px(self) -> tuple[float, float, float, float]: ...

    @property
    def score(self) -> float: ...


@dataclass(frozen=True, slots=True)
class TrackerConfig:
    """Settings of :class:`PersonTracker`. Counts are in frames (calls of ``update``)."""

    distance_threshold: float = 1.0
    """Largest detection-to-track distance that still matches, in head sizes (see the module
    docstring); a face moves less than one face width between frames at 30 fps unless the
    person runs across a near camera."""
    hit_counter_max: int = 15
    """norfair's hit counter cap: a track survives this many unmatched frames after a run of
    matches (0.5 s at 30 fps) before its id is dropped."""
    initialization_delay: int = 2
    """Matches a new track needs before it gets an id (rejects one-frame false detections);
    in [0, hit_counter_max)."""
    face_body_margin: float = 0.5
    """A body belongs to a face when its head centre lies inside the face box widened by this
    fraction of its size on each side."""
    min_body_visibility: float = 0.5
    """Visibility from which a body's head landmarks count (MediaPipe's 0-1 scale)."""

    def __post_init__(self) -> None:
        if not 0.0 < self.distance_threshold < math.inf:
            raise ConfigError(
                f"TrackerConfig.distance_threshold={self.distance_threshold!r} must be > 0"
            )
        if self.hit_counter_max < 1:
            raise ConfigError(
                f"TrackerConfig.hit_counter_max={self.hit_counter_max!r} must be >= 1"
            )
        if not 0 <= self.initialization_delay < self.hit_counter_max:
            raise ConfigError(
                f"TrackerConfig.initialization_delay={self.initialization_delay!r} must be in "
                f"[0, hit_counter_max={self.hit_counter_max})"
            )
        if not 0.0 <= self.face_body_margin < math.inf:
            raise ConfigError(
                f"TrackerConfig.face_body_margin={self.face_body_margin!r} must be >= 0"
            )
        if not 0.0 <= self.min_body_visibility <= 1.0:
            raise ConfigError(
                f"TrackerConfig.min_body_visibility={self.min_body_visibility!r} is outside [0, 1]"
            )


@dataclass(frozen=True, slots=True, eq=False)
class Track:
    """One tracked person in one frame (a snapshot; the tracker keeps the state).

    Attributes
    ----------
    track_id
        norfair's id, stable while the person is tracked.
    person_id
        ``"p<track_id>"``, the id the rest of regard sees in ``PersonObservation``.
    bbox_px
        The head box, ``(x0, y0, x1, y1)`` px: this frame's detection, or the Kalman
        prediction when the person was not detected.
    face, body
        This frame's matched detections (None when not detected this frame).
    missed_frames
        Frames since the track was last matched (0 when matched this frame).
    last_body, last_body_t
        The most recent body matched to this track and its time, s (kept between pose runs).
    last_head_box_px
        The head box at :attr:`last_body_t`, to move the last body box with the head.
    last_skeleton, last_skeleton_t
        The most recent skeleton attached with :meth:`PersonTracker.attach_skeleton`.
    first_t
        Time the track was first returned, s.
    """

    track_id: int
    person_id: str
    bbox_px: Box
    face: Any = None
    body: BodyDetection | None = None
    missed_frames: int = 0
    last_body: BodyDetection | None = None
    last_body_t: float | None = None
    last_head_box_px: Box | None = None
    last_skeleton: Skeleton | None = None
    last_skeleton_t: float | None = None
    first_t: float = 0.0

    def predicted_body_bbox_px(self) -> Box | None:
        """The last body box moved and scaled with the head since then, px (None if no body)."""
        if self.last_body is None or self.last_head_box_px is None:
            return None
        (hx0, hy0, hx1, hy1), (px0, py0, px1, py1) = self.bbox_px, self.last_head_box_px
        scale = ((hx1 - hx0) + (hy1 - hy0)) / max((px1 - px0) + (py1 - py0), 1e-6)
        cx, cy = 0.5 * (hx0 + hx1), 0.5 * (hy0 + hy1)
        pcx, pcy = 0.5 * (px0 + px1), 0.5 * (py0 + py1)
        bx0, by0, bx1, by1 = self.last_body.bbox_px
        return (
            cx + (bx0 - pcx) * scale, cy + (by0 - pcy) * scale,
            cx + (bx1 - pcx) * scale, cy + (by1 - pcy) * scale,
        )  # fmt: skip


def _centres_sizes(boxes: FloatArray) -> tuple[FloatArray, FloatArray]:
    b = boxes.reshape(-1, 4)
    centres = 0.5 * (b[:, :2] + b[:, 2:])
    sizes = np.maximum(0.5 * ((b[:, 2] - b[:, 0]) + (b[:, 3] - b[:, 1])), 1e-6)
    return centres, sizes


def head_box_distances(candidates: FloatArray, objects: FloatArray) -> FloatArray:
    """Scale-free distances between head boxes, shape (n_candidates, n_objects).

    Parameters
    ----------
    candidates, objects
        Boxes as rows ``(x0, y0, x1, y1)`` px (norfair passes its two corner points
        flattened), shapes (n, 4) and (m, 4).

    Returns
    -------
    ``|c_a - c_b| / max(s_a, s_b) + |ln(s_a / s_b)|`` for every pair, in head sizes.
    """
    ca, sa = _centres_sizes(np.asarray(candidates, dtype=np.float64))
    cb, sb = _centres_sizes(np.asarray(objects, dtype=np.float64))
    gap = np.linalg.norm(ca[:, None, :] - cb[None, :, :], axis=2)
    scale = np.maximum(sa[:, None], sb[None, :])
    return np.asarray(gap / scale + np.abs(np.log(sa[:, None] / sb[None, :])))


def _head_box_distance(base: type) -> Any:
    """norfair's ``VectorizedDistance`` over :func:`head_box_distances`, without its label
    grouping: the tracker gives no labels, and grouping them (``np.unique`` and masks per
    frame) costs as much as the distances themselves."""

    class HeadBoxDistance(base):  # type: ignore[misc]
        def get_distances(self, objects: Sequence[Any], candidates: Sequence[Any] | None) -> Any:
            rows = len(candidates) if candidates else 0
            if not objects or not rows:
                return np.full((rows, len(objects)), np.inf, dtype=np.float32)
            assert candidates is not None
            known = np.array([o.estimate.ravel() for o in objects])
            new = np.array(
                [(c.points if hasattr(c, "points") else c.estimate).ravel() for c in candidates]
            )
            return head_box_distances(new, known).astype(np.float32)

    return HeadBoxDistance(head_box_distances)


@dataclass(frozen=True, slots=True, eq=False)
class _PersonDetection:
    head_box: Box
    score: float
    face: Any = None
    body: BodyDetection | None = None


def pair_faces_and_bodies(
    faces: Sequence[FaceLike],
    bodies: Sequence[BodyDetection],
    margin: float = 0.5,
    min_visibility: float = 0.5,
) -> list[tuple[FaceLike | None, BodyDetection | None]]:
    """Pair each body with the face its head lies in; the rest stand alone.

    A body's head centre (the mean of its visible face landmarks) must lie inside a face box
    widened by ``margin`` of the box's size on each side; among several such faces the
    nearest (centre distance over face size) wins, greedily, nearest pairs first. Bodies with
    no visible head landmarks are paired with nothing.

    Returns
    -------
    list of (face, body)
        Every face and every body exactly once, faces first in their order.
    """
    candidates: list[tuple[float, int, int]] = []
    for j, body in enumerate(bodies):
        head = body.head_box_px(min_visibility)
        if head is None:
            continue
        hx, hy = 0.5 * (head[0] + head[2]), 0.5 * (head[1] + head[3])
        for i, face in enumerate(faces):
            x0, y0, x1, y1 = face.bbox_px
            size = max(x1 - x0, y1 - y0, 1e-6)
            pad = margin * size
            if x0 - pad <= hx <= x1 + pad and y0 - pad <= hy <= y1 + pad:
                gap = math.hypot(hx - 0.5 * (x0 + x1), hy - 0.5 * (y0 + y1)) / size
                candidates.append((gap, i, j))
    face_of_body: dict[int, int] = {}
    used_faces: set[int] = set()
    for _, i, j in sorted(candidates):
        if i not in used_faces and j not in face_of_body:
            used_faces.add(i)
            face_of_body[j] = i
    body_of_face = {i: j for j, i in face_of_body.items()}
    pairs: list[tuple[FaceLike | None, BodyDetection | None]] = [
        (face, bodies[body_of_face[i]] if i in body_of_face else None)
        for i, face in enumerate(faces)
    ]
    pairs.extend((None, body) for j, body in enumerate(bodies) if j not in face_of_body)
    return pairs


@dataclass(slots=True)
class _State:
    first_t: float
    last_matched_frame: int
    last_body: BodyDetection | None = None
    last_body_t: float | None = None
    last_head_box: Box | None = None
    last_skeleton: Skeleton | None = None
    last_skeleton_t: float | None = None


@dataclass(slots=True)
class _Counters:
    frames: int = 0
    detections: int = 0
    dropped_bodies: int = 0
    """Bodies with no visible head landmarks and no face (nothing to follow)."""
    dropped_boxes: int = 0
    """Detections with an empty or non-finite box."""
    ended: list[int] = field(default_factory=list)


class PersonTracker:
    """People followed across frames by norfair, with ids stable through short occlusions.

    Parameters
    ----------
    config
        Matching and decay settings (:class:`TrackerConfig`).

    Examples
    --------
    Call :meth:`update` once per frame, with whatever was detected (possibly nothing); attach
    each new skeleton with :meth:`attach_skeleton` so it is carried between pose runs.
    """

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config if config is not None else TrackerConfig()
        try:
            from norfair.distances import VectorizedDistance
            from norfair.tracker import Detection, Tracker
        except ImportError as exc:  # pragma: no cover - depends on the installation
            raise DependencyNotInstalled("norfair", "camera", "person tracking") from exc
        self._detection_cls = Detection
        c = self.config
        self._tracker = Tracker(
            distance_function="euclidean",  # replaced below; a string avoids norfair's warning
            distance_threshold=c.distance_threshold,
            hit_counter_max=c.hit_counter_max,
            initialization_delay=c.initialization_delay,
            past_detections_length=0,  # unused here: keeping them costs time and memory
        )
        # norfair 2.3.0 takes only a name or a scalar callable (slow, and it logs a warning
        # each time); its own VectorizedDistance class runs our scale-free distance in one go.
        self._tracker.distance_function = _head_box_distance(VectorizedDistance)
        self._states: dict[int, _State] = {}
        self._counters = _Counters()

    @property
    def frames(self) -> int:
        """Number of :meth:`update` calls so far."""
        return self._counters.frames

    @property
    def dropped_bodies(self) -> int:
        """Bodies dropped because neither a face nor head landmarks located them."""
        return self._counters.dropped_bodies

    @property
    def dropped_boxes(self) -> int:
        """Detections dropped for an empty or non-finite box."""
        return self._counters.dropped_boxes

    @property
    def ended(self) -> list[int]:
        """Track ids that ended in the last :meth:`update` (free their per-person state)."""
        return list(self._counters.ended)

    def update(
        self, faces: Sequence[FaceLike], bodies: Sequence[BodyDetection], t: float
    ) -> list[Track]:
        """Advance one frame.

        Parameters
        ----------
        faces, bodies
            This frame's detections, full-image px (either may be empty).
        t
            The frame's time, s.

        Returns
        -------
        list of Track
            Every live track, ordered by id, with this frame's matched detections.
        """
        c = self.config
        counters = self._counters
        counters.frames += 1
        frame = counters.frames
        people: list[_PersonDetection] = []
        for face, body in pair_faces_and_bodies(
            faces, bodies, c.face_body_margin, c.min_body_visibility
        ):
            if face is not None:
                box = tuple(float(v) for v in face.bbox_px)
                score = float(face.score)
            else:
                assert body is not None
                head = body.head_box_px(c.min_body_visibility)
                if head is None:
                    counters.dropped_bodies += 1
                    continue
                box, score = head, body.score
            if not (box[2] > box[0] and box[3] > box[1]) or not all(map(math.isfinite, box)):
                counters.dropped_boxes += 1
                continue
            people.append(_PersonDetection(box, score, face, body))  # type: ignore[arg-type]
        counters.detections += len(people)
        detections = [
            self._detection_cls(
                points=np.array([[p.head_box[0], p.head_box[1]], [p.head_box[2], p.head_box[3]]]),
                data=p,
            )
            for p in people
        ]
        tracked = self._tracker.update(detections=detections or None)
        this_frame = {id(d) for d in detections}
        alive: set[int] = set()
        tracks: list[Track] = []
        for obj in tracked:
            if obj.id is None:
                continue
            tid = int(obj.id)
            alive.add(tid)
            state = self._states.get(tid)
            if state is None:
                state = self._states[tid] = _State(first_t=t, last_matched_frame=frame)
            matched = obj.last_detection is not None and id(obj.last_detection) in this_frame
            person: _PersonDetection | None = obj.last_detection.data if matched else None
            estimate = np.asarray(obj.estimate, dtype=np.float64).reshape(-1)
            bbox: Box = (
                (float(estimate[0]), float(estimate[1]), float(estimate[2]), float(estimate[3]))
                if person is None
                else person.head_box
            )
            if person is not None:
                state.last_matched_frame = frame
                if person.body is not None:
                    state.last_body, state.last_body_t = person.body, t
                    state.last_head_box = bbox
            tracks.append(
                Track(
                    track_id=tid,
                    person_id=f"p{tid}",
                    bbox_px=bbox,
                    face=None if person is None else person.face,
                    body=None if person is None else person.body,
                    missed_frames=frame - state.last_matched_frame,
                    last_body=state.last_body,
                    last_body_t=state.last_body_t,
                    last_head_box_px=state.last_head_box,
                    last_skeleton=state.last_skeleton,
                    last_skeleton_t=state.last_skeleton_t,
                    first_t=state.first_t,
                )
            )
        counters.ended = sorted(set(self._states) - alive)
        for tid in counters.ended:
            del self._states[tid]
        tracks.sort(key=lambda tr: tr.track_id)
        return tracks

    def attach_skeleton(self, track_id: int, skeleton: Skeleton | None, t: float) -> None:
        """Keep ``skeleton`` (fitted at time ``t``) as the track's latest, for later frames.

        Unknown ids (ended tracks) are ignored.
        """
        state = self._states.get(track_id)
        if state is not None and skeleton is not None:
            state.last_skeleton, state.last_skeleton_t = skeleton, t

    def attach_body(
        self, track_id: int, body: BodyDetection, t: float, head_box_px: Box | None = None
    ) -> None:
        """Record a body fitted for a known track outside :meth:`update` (after it ran).

        ``head_box_px`` is the track's head box at ``t`` (defaults to the body's own head box).
        """
        state = self._states.get(track_id)
        if state is None:
            return
        state.last_body, state.last_body_t = body, t
        state.last_head_box = head_box_px if head_box_px is not None else body.head_box_px()
