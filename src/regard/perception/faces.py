"""Faces: MediaPipe's full-range face detector on a schedule, face mesh on an upscaled crop of each.

Face mesh's own detector is short-range: on 640x480 frames it loses a face below about 35 px
between the eye corners (about 1 m from a 60-degree camera). :class:`FaceDetector` instead

1. runs MediaPipe's **full-range** face detector (``model_selection=1``) on the whole frame every
   ``detect_every`` frames while there is room for another face, and at once whenever a face
   was lost or none is followed;
2. keeps one **face slot** per face found: a square window around it, taken from the
   full-resolution frame and resized to ``crop_px`` (so a distant face fills the window the way
   face mesh expects; a single face's window at least that wide is used as it is);
3. tiles the windows into one mosaic and runs face mesh with iris refinement
   (``refine_landmarks=True``, 478 landmarks, ``max_num_faces`` = the number of tiles, tracking
   mode) once on it, then maps each tile's landmarks back to full-image pixels; with several
   faces, the windows are split into ``mesh_threads`` mosaics (2 of 2 tiles for 4 faces), each
   on its own graph, the graphs run at once on threads (MediaPipe releases the GIL inside
   them). A window stays put while its face stays inside its central part and keeps its size
   (``recentre_fraction``): a still face then gives the graph the same image, so its landmarks
   (and the gaze read from the eyes) keep to MediaPipe's own frame-to-frame spread; a window
   that re-centred on every frame's landmarks fed their noise back into the next frame's crop,
   which made the gaze jitter by several degrees. When a window must move, the graph is shown
   one blank image of the same size first: its tracked faces are lost, so the moved window
   starts from MediaPipe's own detection, as after a reset, for about 10 ms instead of the
   30 ms of a reset (which restarts the graph and reloads its models).

Between detections the slots follow their faces from their own landmarks, so detection is paid
for every few frames only: with room for 4 faces and 1 present, the cost stays close to one face.

:class:`FaceMeshOnly` is the baseline: MediaPipe face mesh alone on the full frame (the way most
HRI code uses it), for the range and speed comparisons of ``bench/perception.py``.

MediaPipe is imported lazily; :class:`FaceDetection` needs numpy only. Landmarks are in
full-image pixels: x, y, and MediaPipe's relative depth z scaled like x (px).
"""

from __future__ import annotations

import logging
import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError, DependencyNotInstalled
from regard.perception.landmarks import landmarks_array
from regard.perception.mediapipe_call import run_solution

__all__ = [
    "FaceDetection",
    "FaceDetector",
    "FaceDetectorConfig",
    "FaceMeshOnly",
    "iou",
]

logger = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]
Box = tuple[float, float, float, float]


@dataclass(frozen=True, slots=True, eq=False)
class FaceDetection:
    """One face in one frame.

    Attributes
    ----------
    bbox_px
        ``(x0, y0, x1, y1)`` in full-image pixels (the landmarks' extent).
    landmarks_px
        ``(478, 3)``: x px, y px, z (MediaPipe's relative depth, scaled like x, px); the iris
        landmarks are 468-477.
    score
        Detection score in [0, 1] (the full-range detector's, carried while the face is tracked).
    """

    bbox_px: Box
    landmarks_px: FloatArray
    score: float

    @property
    def eye_span_px(self) -> float:
        """Distance between the outer eye corners (landmarks 33 and 263), px."""
        return float(np.linalg.norm(self.landmarks_px[33, :2] - self.landmarks_px[263, :2]))

    @property
    def centre_px(self) -> tuple[float, float]:
        """The box centre, px."""
        x0, y0, x1, y1 = self.bbox_px
        return (x0 + x1) / 2.0, (y0 + y1) / 2.0


def iou(a: Box, b: Box) -> float:
    """Intersection over union of two ``(x0, y0, x1, y1)`` boxes."""
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


@dataclass(frozen=True, slots=True)
class FaceDetectorConfig:
    """Settings of :class:`FaceDetector`.

    Attributes
    ----------
    max_faces
        Most faces followed at once.
    detect_every
        Frames between two runs of the full-range detector while every face is followed.
    min_detection_confidence
        The full-range detector's score threshold.
    min_tracking_confidence
        Face mesh's landmark-presence threshold while tracking.
    crop_scale
        Side of a slot's window over the face's size (the larger box side).
    crop_px
        Side of each tile of the mosaic the windows are resized to, px; a single face's window
        at least this wide is meshed as it is, a smaller one is upscaled to it.
    recentre_fraction
        A window moves when its face's centre leaves this central fraction of it, or the face's
        size changes by more than this fraction of the window's.
    max_missed
        Frames a slot may go without landmarks before it is dropped.
    merge_iou
        Two slots on faces overlapping more than this are one face.
    tile_min_width
        Frames at least this wide are also searched in 2x2 overlapping tiles, px (the camera's
        full resolution then reaches farther).
    mesh_threads
        With several faces, their windows are split into this many mosaics (at most one per
        face), each meshed by its own graph, the graphs run at once on as many threads:
        MediaPipe releases the GIL while a graph runs, so with a free core 4 faces cost about
        two faces' time. 1 meshes every window in one mosaic on the caller's thread.
    """

    max_faces: int = 4
    detect_every: int = 15
    min_detection_confidence: float = 0.5
    min_tracking_confidence: float = 0.5
    crop_scale: float = 2.0
    crop_px: int = 256
    recentre_fraction: float = 0.25
    max_missed: int = 2
    merge_iou: float = 0.4
    tile_min_width: int = 1280
    mesh_threads: int = 2

    def __post_init__(self) -> None:
        if not 1 <= self.max_faces <= 16:
            raise ConfigError(f"FaceDetectorConfig.max_faces={self.max_faces} is outside 1..16")
        if not 1 <= self.detect_every <= 300:
            raise ConfigError(
                f"FaceDetectorConfig.detect_every={self.detect_every} is outside 1..300 frames"
            )
        for name in ("min_detection_confidence", "min_tracking_confidence", "merge_iou"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(
                    f"FaceDetectorConfig.{name}={getattr(self, name)} is outside 0..1"
                )
        if not 1.2 <= self.crop_scale <= 6.0:
            raise ConfigError(f"FaceDetectorConfig.crop_scale={self.crop_scale} is outside 1.2..6")
        if not 96 <= self.crop_px <= 1024:
            raise ConfigError(f"FaceDetectorConfig.crop_px={self.crop_px} is outside 96..1024 px")
        if not 0.05 <= self.recentre_fraction <= 0.9:
            raise ConfigError(
                f"FaceDetectorConfig.recentre_fraction={self.recentre_fraction} is outside "
                "0.05..0.9"
            )
        if not 0 <= self.max_missed <= 100:
            raise ConfigError(f"FaceDetectorConfig.max_missed={self.max_missed} is outside 0..100")
        if not 1 <= self.mesh_threads <= 8:
            raise ConfigError(
                f"FaceDetectorConfig.mesh_threads={self.mesh_threads} is outside 1..8 threads"
            )


def _import_mediapipe() -> tuple[Any, Any]:
    try:
        import cv2
        from mediapipe.python.solutions import face_detection, face_mesh
    except ImportError as exc:
        raise DependencyNotInstalled("mediapipe", "camera", "face detection") from exc
    return cv2, (face_detection, face_mesh)


def _landmarks_array(landmarks: Any, x0: float, y0: float, sx: float, sy: float) -> FloatArray:
    """Normalised face-mesh landmarks of a ``(w, h)`` window at ``(x0, y0)`` -> full-image px."""
    out = landmarks_array(landmarks)
    out[:, 0] = out[:, 0] * sx + x0
    out[:, 1] = out[:, 1] * sy + y0
    out[:, 2] *= sx
    return out


def _extent(points: FloatArray) -> Box:
    return (
        float(points[:, 0].min()),
        float(points[:, 1].min()),
        float(points[:, 0].max()),
        float(points[:, 1].max()),
    )


@dataclass
class _Slot:
    """One followed face: its window in the frame, its tile and what it last saw."""

    box: Box
    score: float
    window: Box | None = None
    moved: bool = False
    missed: int = 0
    landmarks: FloatArray | None = field(default=None, repr=False)


@dataclass(frozen=True, slots=True, eq=False)
class _Job:
    """One mosaic ready for its graph: the call's arguments (graph, RGB image, blank first),
    each tile's window span in the frame and the mosaic's grid."""

    call: tuple[Any, npt.NDArray[np.uint8], bool]
    spans: list[Box]
    columns: int
    rows: int


def _grid(n: int) -> tuple[int, int]:
    """(columns, rows) of the mosaic of ``n`` tiles."""
    columns = math.ceil(math.sqrt(n))
    return columns, math.ceil(n / columns)


class FaceDetector:
    """Faces of a frame: full-range detection on a schedule, face mesh per face window.

    The windows of the followed faces are tiled into mosaics (two of 2x1 for 4 faces with the
    default ``mesh_threads=2``, one of 2x2 with 1) and face mesh runs once on each, with
    ``max_num_faces`` equal to its number of tiles: MediaPipe then tracks every tile's face
    from its previous landmarks and runs its own detector only when it lost one, so 4 faces
    cost two graph calls run at once on two threads (one call with ``mesh_threads=1``, as in
    face mesh alone, on a smaller image). A graph is kept per mosaic (group and tile count);
    a window that moves first shows its graph a blank image (:meth:`_forget_if_moved`). When
    the tiles change (a face arrives or leaves) the graph's tracking state may point at the
    wrong tile for a frame: each face's landmarks are assigned to the tile they lie in, and
    MediaPipe re-detects in a tile whose face it lost.

    Parameters
    ----------
    config
        Settings (:class:`FaceDetectorConfig`).

    Notes
    -----
    :meth:`detect` is called once per frame, in order. Call :meth:`close` to free MediaPipe's
    graphs (or use the detector as a context manager).
    """

    def __init__(self, config: FaceDetectorConfig | None = None) -> None:
        self.config = config or FaceDetectorConfig()
        self._cv2, (self._mp_detection, self._mp_mesh) = _import_mediapipe()
        self._detector = self._mp_detection.FaceDetection(
            model_selection=1, min_detection_confidence=self.config.min_detection_confidence
        )
        self._slots: list[_Slot] = []
        self._graphs: dict[tuple[int, int], Any] = {}
        self._mosaics: dict[tuple[int, int], npt.NDArray[np.uint8]] = {}
        self._workers: ThreadPoolExecutor | None = None
        self._frame = 0
        self._lost = False
        self.detector_runs = 0
        """Frames on which the full-range detector ran."""
        self.mesh_runs = 0
        """Face-mesh passes (one per frame with a face followed, its graphs run at once)."""
        self.blank_runs = 0
        """Blank images shown to a face-mesh graph after a window moved."""
        self.model_s = 0.0
        """Seconds spent inside MediaPipe's graphs (detector and face mesh), cumulative."""

    def _graph(self, key: tuple[int, int], n: int) -> Any:
        """The face-mesh graph of mosaic ``key`` (group, tiles), for ``n`` faces."""
        graph = self._graphs.get(key)
        if graph is None:
            graph = self._mp_mesh.FaceMesh(
                static_image_mode=False,
                max_num_faces=n,
                refine_landmarks=True,
                min_detection_confidence=self.config.min_detection_confidence,
                min_tracking_confidence=self.config.min_tracking_confidence,
            )
            self._graphs[key] = graph
        return graph

    def _detect_in(self, rgb: npt.NDArray[np.uint8], x0: int, y0: int) -> list[tuple[Box, float]]:
        start = time.perf_counter()
        result = run_solution(self._detector, rgb)
        self.model_s += time.perf_counter() - start
        height, width = rgb.shape[:2]
        found = []
        for detection in result.detections or ():
            box = detection.location_data.relative_bounding_box
            bx, by = box.xmin * width + x0, box.ymin * height + y0
            found.append(
                ((bx, by, bx + box.width * width, by + box.height * height),
                 float(detection.score[0]))
            )  # fmt: skip
        return found

    def _detect(self, image_bgr: npt.NDArray[np.uint8]) -> list[tuple[Box, float]]:
        """Full-range detection on the whole frame and, on frames of ``tile_min_width`` px or
        wider, on 2x2 overlapping tiles too (the detector sees a downscaled frame, so a large
        frame's distant faces are found in its tiles); overlapping boxes are merged."""
        self.detector_runs += 1
        rgb = self._cv2.cvtColor(image_bgr, self._cv2.COLOR_BGR2RGB)
        found = self._detect_in(rgb, 0, 0)
        height, width = rgb.shape[:2]
        if width >= self.config.tile_min_width:
            tw, th = int(width * 0.6), int(height * 0.6)
            for y0 in (0, height - th):
                for x0 in (0, width - tw):
                    tile = np.ascontiguousarray(rgb[y0 : y0 + th, x0 : x0 + tw])
                    found += self._detect_in(tile, x0, y0)
        kept: list[tuple[Box, float]] = []
        for box, score in sorted(found, key=lambda f: -f[1]):
            if all(iou(box, k) < 0.3 for k, _ in kept):
                kept.append((box, score))
        return kept

    def _window(self, slot: _Slot) -> Box:
        """The slot's window: a square ``crop_scale`` times the face's size around it, kept
        while the face's centre stays in its central ``recentre_fraction`` and the face keeps
        its size, else re-centred on the face.

        A still face thus meets the graph in the same image each frame; re-centring on every
        frame's landmarks would feed their noise back into the next crop (the gaze jittered
        by several degrees on a still face)."""
        x0, y0, x1, y1 = slot.box
        cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
        side = self.config.crop_scale * max(x1 - x0, y1 - y0, 8.0)
        if slot.window is not None:
            wx0, wy0, wx1, wy1 = slot.window
            wside = wx1 - wx0
            f = self.config.recentre_fraction
            wcx, wcy = (wx0 + wx1) / 2.0, (wy0 + wy1) / 2.0
            if (
                abs(cx - wcx) <= f * wside / 2.0
                and abs(cy - wcy) <= f * wside / 2.0
                and abs(side - wside) <= f * wside
            ):
                return slot.window
        slot.moved = slot.window is not None
        slot.window = (cx - side / 2.0, cy - side / 2.0, cx + side / 2.0, cy + side / 2.0)
        return slot.window

    def _tile(self, image: npt.NDArray[np.uint8], window: Box, out: Any) -> Box:
        """The window cut from the BGR frame (padded where it leaves it), in RGB, resized into
        ``out`` (a ``crop_px`` square view of the mosaic); the window's integer span.

        The colours are swapped on the cut window, before it is resized: the same pixels as
        swapping them in the resized tile (both act on each channel alone), on fewer of them
        when the window is smaller than the tile."""
        cv2 = self._cv2
        height, width = image.shape[:2]
        ix0, iy0 = math.floor(window[0]), math.floor(window[1])
        ix1, iy1 = math.ceil(window[2]), math.ceil(window[3])
        crop = image[max(iy0, 0) : min(iy1, height), max(ix0, 0) : min(ix1, width)]
        size = self.config.crop_px
        if crop.size == 0:
            out[...] = 0
            return (ix0, iy0, ix1, iy1)
        pads = (max(0, -iy0), max(0, iy1 - height), max(0, -ix0), max(0, ix1 - width))
        if any(pads):
            crop = cv2.copyMakeBorder(crop, *pads, cv2.BORDER_CONSTANT, value=(0, 0, 0))
        # bilinear both ways: area averaging costs five times more, and a window wider than
        # twice the tile is first taken every other pixel (free, a view)
        while crop.shape[0] >= 2 * size:
            crop = crop[::2, ::2]
        crop = cv2.cvtColor(crop, cv2.COLOR_BGR2RGB)
        cv2.resize(crop, (size, size), dst=out, interpolation=cv2.INTER_LINEAR)
        return (ix0, iy0, ix1, iy1)

    def _forget_if_moved(self, slots: list[_Slot]) -> bool:
        """Whether a window of ``slots`` moved: their graph is then shown one blank image of
        the same size first (:meth:`_run_graph`).

        MediaPipe's tracking would place the moved window's landmark region from the last
        frame's landmarks, which no longer lie where the face is; left to itself it settles on a
        different landmark region than a fresh detection does, a bias that outlasted a
        fixation (the AOI calibration then failed). On a blank image its tracked faces are
        lost, so the real frame starts from MediaPipe's own detection, as after a reset, for
        one landmark pass instead of a graph restart (a reset reloads the models: tens of
        milliseconds)."""
        moved = False
        for slot in slots:
            moved |= slot.moved
            slot.moved = False
        if moved:
            self.blank_runs += 1
        return moved

    @staticmethod
    def _run_graph(graph: Any, rgb: npt.NDArray[np.uint8], blank_first: bool) -> Any:
        """One face-mesh graph call (after a blank image when its window moved); safe on a
        worker thread (each graph is called by one thread at a time)."""
        if blank_first:
            run_solution(graph, np.zeros_like(rgb))
        return run_solution(graph, rgb)

    def _pool(self) -> ThreadPoolExecutor:
        if self._workers is None:
            self._workers = ThreadPoolExecutor(
                self.config.mesh_threads - 1, thread_name_prefix="regard-mesh"
            )
        return self._workers

    def _mesh(self, image: npt.NDArray[np.uint8]) -> list[FloatArray | None]:
        """Face mesh on the mosaics of every slot's window: landmarks per slot.

        With several slots and ``mesh_threads`` > 1 the slots are split, in order, into up to
        ``mesh_threads`` groups of nearly equal size, each tiled into its own mosaic and meshed
        by its own graph; the caller's thread runs the first graph while the workers run the
        others (MediaPipe releases the GIL inside its graph calls)."""
        n = len(self._slots)
        if n == 1:
            return [self._mesh_one(image)]
        groups = min(self.config.mesh_threads, n)
        bounds = [g * n // groups for g in range(groups + 1)]
        members = [self._slots[bounds[g] : bounds[g + 1]] for g in range(groups)]
        self.mesh_runs += 1
        # the workers' mosaics first, each sent off once tiled; the caller's own tiling then
        # overlaps their graph calls
        jobs: list[_Job] = []
        futures = []
        for g in range(1, groups):
            jobs.append(self._mosaic_job(image, g, members[g]))
            futures.append(self._pool().submit(self._run_graph, *jobs[-1].call))
        jobs.insert(0, self._mosaic_job(image, 0, members[0]))
        start = time.perf_counter()
        results = [self._run_graph(*jobs[0].call)]
        results += [future.result() for future in futures]
        self.model_s += time.perf_counter() - start
        out: list[FloatArray | None] = []
        for job, result in zip(jobs, results, strict=True):
            out += self._assign(job, result)
        return out

    def _mosaic_job(self, image: npt.NDArray[np.uint8], group: int, slots: list[_Slot]) -> _Job:
        """The mosaic of ``slots``' windows (RGB) and its graph, ready to run."""
        n = len(slots)
        size = self.config.crop_px
        columns, rows = _grid(n)
        shape = (rows * size, columns * size, 3)
        key = (group, n)
        mosaic = self._mosaics.get(key)
        if mosaic is None:  # RGB: each tile is converted as it is cut
            mosaic = self._mosaics[key] = np.zeros(shape, np.uint8)
        spans: list[Box] = []
        for k, slot in enumerate(slots):
            r, c = divmod(k, columns)
            cell = mosaic[r * size : (r + 1) * size, c * size : (c + 1) * size]
            spans.append(self._tile(image, self._window(slot), cell))
        for k in range(n, rows * columns):  # the unused cells of the last row stay blank
            r, c = divmod(k, columns)
            mosaic[r * size : (r + 1) * size, c * size : (c + 1) * size] = 0
        graph = self._graph(key, n)
        return _Job((graph, mosaic, self._forget_if_moved(slots)), spans, columns, rows)

    def _assign(self, job: _Job, result: Any) -> list[FloatArray | None]:
        """Each face of a mosaic's result to the tile it lies in, in full-image px."""
        n = len(job.spans)
        size = self.config.crop_px
        columns, rows = job.columns, job.rows
        out: list[FloatArray | None] = [None] * n
        best = [math.inf] * n
        mosaic_w, mosaic_h = columns * size, rows * size
        for landmarks in result.multi_face_landmarks or ():
            raw = landmarks_array(landmarks)
            u, v = raw[:468, 0].mean() * mosaic_w, raw[:468, 1].mean() * mosaic_h
            c, r = int(u // size), int(v // size)
            k = r * columns + c
            if not (0 <= c < columns and 0 <= k < n):
                continue
            off = math.hypot(u - (c + 0.5) * size, v - (r + 0.5) * size)
            if off >= best[k]:
                continue  # two faces in one tile: keep the central one
            best[k] = off
            x0, y0, x1, y1 = job.spans[k]
            scale_x, scale_y = (x1 - x0) / size, (y1 - y0) / size
            raw[:, 0] = (raw[:, 0] * mosaic_w - c * size) * scale_x + x0
            raw[:, 1] = (raw[:, 1] * mosaic_h - r * size) * scale_y + y0
            raw[:, 2] *= mosaic_w * scale_x
            out[k] = raw
        return out

    def _mesh_one(self, image: npt.NDArray[np.uint8]) -> FloatArray | None:
        """Face mesh on one face's window: cut from the frame as it is when it is at least
        ``crop_px`` wide (MediaPipe warps the face's region to its model's input itself), else
        upscaled to ``crop_px``."""
        cv2 = self._cv2
        window = self._window(self._slots[0])
        height, width = image.shape[:2]
        x0, y0 = math.floor(window[0]), math.floor(window[1])
        x1, y1 = math.ceil(window[2]), math.ceil(window[3])
        size = self.config.crop_px
        if x1 - x0 < size or x0 < 0 or y0 < 0 or x1 > width or y1 > height:
            rgb = np.empty((size, size, 3), np.uint8)
            self._tile(image, window, rgb)
        else:
            rgb = cv2.cvtColor(image[y0:y1, x0:x1], cv2.COLOR_BGR2RGB)
        tile_w, tile_h = rgb.shape[1], rgb.shape[0]
        self.mesh_runs += 1
        graph = self._graph((0, 1), 1)
        start = time.perf_counter()
        result = self._run_graph(graph, rgb, self._forget_if_moved(self._slots))
        self.model_s += time.perf_counter() - start
        faces = result.multi_face_landmarks
        if not faces:
            return None
        points = landmarks_array(faces[0])
        scale_x, scale_y = (x1 - x0) / tile_w, (y1 - y0) / tile_h
        points[:, 0] = points[:, 0] * tile_w * scale_x + x0
        points[:, 1] = points[:, 1] * tile_h * scale_y + y0
        points[:, 2] *= tile_w * scale_x
        return points

    def detect(self, image_bgr: npt.NDArray[np.uint8]) -> list[FaceDetection]:
        """The faces of the next frame (``(H, W, 3)`` uint8 BGR), in full-image pixels."""
        image = np.asarray(image_bgr)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ConfigError(
                f"FaceDetector.detect needs an (H, W, 3) uint8 BGR image, got shape "
                f"{image.shape} dtype {image.dtype}"
            )
        config = self.config
        # with every slot taken there is no room for a new face: detect only to re-find one
        room = len(self._slots) < config.max_faces
        due = self._lost or not self._slots or (room and self._frame % config.detect_every == 0)
        self._frame += 1
        self._lost = False
        if due:
            for box, score in self._detect(image):
                matches = [s for s in self._slots if iou(s.box, box) > 0.2]
                if matches:
                    best = max(matches, key=lambda s: iou(s.box, box))
                    best.score = score
                    if best.missed:  # re-found a face its mesh lost: start from the detection
                        best.box = box
                        best.window = None
                elif len(self._slots) < config.max_faces:
                    self._slots.append(_Slot(box, score))
        if not self._slots:
            return []
        for slot, landmarks in zip(list(self._slots), self._mesh(image), strict=True):
            if landmarks is None or not np.isfinite(landmarks).all():
                slot.missed += 1
                self._lost = True
                if slot.missed > config.max_missed:
                    self._slots.remove(slot)
                continue
            slot.missed = 0
            slot.landmarks = landmarks
            slot.box = _extent(landmarks[:468])
        # two slots that converged on one face: keep the older
        for i, a in enumerate(list(self._slots)):
            for b in self._slots[i + 1 :]:
                if a in self._slots and b in self._slots and iou(a.box, b.box) > config.merge_iou:
                    self._slots.remove(b)
        return [
            FaceDetection(slot.box, slot.landmarks, slot.score)
            for slot in self._slots
            if slot.missed == 0 and slot.landmarks is not None
        ]

    def reset(self) -> None:
        """Forget every face (the next frame runs the detector)."""
        self._slots = []
        self._frame = 0
        for graph in self._graphs.values():
            graph.reset()

    def close(self) -> None:
        """Free MediaPipe's graphs (after the mesh workers stop)."""
        if self._workers is not None:
            self._workers.shutdown(wait=True)
            self._workers = None
        for graph in self._graphs.values():
            graph.close()
        self._graphs = {}
        self._slots = []
        self._detector.close()

    def __enter__(self) -> FaceDetector:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class FaceMeshOnly:
    """The baseline: MediaPipe face mesh with iris on the full frame, its own detector inside.

    Parameters
    ----------
    max_faces
        ``max_num_faces``: with more room than faces present, MediaPipe runs its detector on
        every frame.
    static
        ``static_image_mode`` (detect on every frame).
    direct
        Call MediaPipe's graph as :class:`FaceDetector` does
        (:func:`regard.perception.mediapipe_call.run_solution`) instead of through the
        solution's ``process``, which builds a namedtuple class per call: the stricter
        baseline, MediaPipe's graph and model alone.
    """

    def __init__(self, max_faces: int = 1, *, static: bool = False, direct: bool = False) -> None:
        self._direct = direct
        self._cv2, (_, mp_mesh) = _import_mediapipe()
        self._mesh = mp_mesh.FaceMesh(
            static_image_mode=static,
            max_num_faces=max_faces,
            refine_landmarks=True,
            min_detection_confidence=0.5,
            min_tracking_confidence=0.5,
        )

    def detect(self, image_bgr: npt.NDArray[np.uint8]) -> list[FaceDetection]:
        """The faces face mesh finds in the frame."""
        rgb = self._cv2.cvtColor(image_bgr, self._cv2.COLOR_BGR2RGB)
        result = run_solution(self._mesh, rgb) if self._direct else self._mesh.process(rgb)
        height, width = rgb.shape[:2]
        faces = []
        for landmarks in result.multi_face_landmarks or ():
            points = _landmarks_array(landmarks, 0.0, 0.0, width, height)
            faces.append(FaceDetection(_extent(points[:468]), points, 1.0))
        return faces

    def close(self) -> None:
        """Free the graph."""
        self._mesh.close()

    def __enter__(self) -> FaceMeshOnly:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
