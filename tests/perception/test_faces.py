"""The face detector on a real photograph (scikit-image's astronaut), moved, scaled and rotated."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mediapipe")
pytest.importorskip("skimage")

from regard.perception.camera_model import Intrinsics
from regard.perception.face_model import solve_head_pose
from regard.perception.faces import (
    FaceDetector,
    FaceDetectorConfig,
    FaceMeshOnly,
    iou,
)
from regard.perception.synthetic import Placement, astronaut_bgr, photo_frame

CAMERA = Intrinsics.from_fov(640, 480)


@pytest.fixture(scope="module")
def photo() -> np.ndarray:
    return astronaut_bgr()


def _run(detector: FaceDetector, frame: np.ndarray, n: int = 2) -> list:
    faces: list = []
    for _ in range(n):
        faces = detector.detect(frame)
    return faces


def test_finds_the_face_with_478_landmarks_inside_its_box(photo: np.ndarray) -> None:
    with FaceDetector() as detector:
        faces = _run(detector, photo_frame(photo, [Placement(320, 240)]))
    assert len(faces) == 1
    face = faces[0]
    assert face.landmarks_px.shape == (478, 3)
    x0, y0, x1, y1 = face.bbox_px
    assert x0 < 320 < x1 and y0 < 250 < y1
    assert 0.5 < face.score <= 1.0
    assert 50 < face.eye_span_px < 75  # the photograph's face: about 61 px
    # the irises lie between their eye corners
    lm = face.landmarks_px
    assert min(lm[33, 0], lm[133, 0]) < lm[468, 0] < max(lm[33, 0], lm[133, 0])
    assert min(lm[263, 0], lm[362, 0]) < lm[473, 0] < max(lm[263, 0], lm[362, 0])


@pytest.mark.parametrize("angle", [pytest.param(a, id=f"roll{a:+d}") for a in (-30, -15, 15, 30)])
def test_roll_follows_the_image_rotation(photo: np.ndarray, angle: int) -> None:
    """Rotating the image counter-clockwise by A rolls the head by +A (to the right shoulder)."""
    rolls = []
    for a in (0, angle):
        with FaceDetector() as detector:
            faces = _run(detector, photo_frame(photo, [Placement(320, 240, 1.0, a)]))
        assert len(faces) == 1
        fit = solve_head_pose(faces[0].landmarks_px, CAMERA)
        assert fit is not None
        rolls.append(math.degrees(fit.pose.roll))
    assert rolls[1] - rolls[0] == pytest.approx(angle, abs=4.0)


def test_distance_follows_the_scale(photo: np.ndarray) -> None:
    """Half the size in the image reads twice as far (PnP against the canonical face)."""
    distances = {}
    for scale in (1.0, 0.5):
        with FaceDetector() as detector:
            faces = _run(detector, photo_frame(photo, [Placement(320, 240, scale)]))
        assert len(faces) == 1
        fit = solve_head_pose(faces[0].landmarks_px, CAMERA)
        assert fit is not None
        distances[scale] = fit.distance_m
    assert distances[0.5] / distances[1.0] == pytest.approx(2.0, rel=0.12)
    assert 0.5 < distances[1.0] < 1.5  # an adult face 61 px between the eyes, 60-degree camera


def test_small_face_beyond_face_mesh_range(photo: np.ndarray) -> None:
    """At 0.5x (about 30 px between the eye corners) face mesh alone loses the face; the
    full-range detector with a mesh on the upscaled window keeps it."""
    frame = photo_frame(photo, [Placement(320, 240, 0.5)])
    with FaceMeshOnly() as mesh:
        alone = [mesh.detect(frame) for _ in range(3)][-1]
    with FaceDetector() as detector:
        ours = _run(detector, frame, 3)
    assert alone == []
    assert len(ours) == 1
    assert 25 < ours[0].eye_span_px < 36


def test_two_faces_side_by_side_and_an_empty_frame(photo: np.ndarray) -> None:
    frame = photo_frame(photo, [Placement(160, 240, 0.8), Placement(480, 240, 0.8)])
    with FaceDetector(FaceDetectorConfig(max_faces=4)) as detector:
        faces = _run(detector, frame)
        assert len(faces) == 2
        assert iou(faces[0].bbox_px, faces[1].bbox_px) == 0.0
        blank = np.full_like(frame, 90)
        assert _run(detector, blank, 4) == []
        assert detector.detector_runs >= 4  # a lost face triggers detection on every frame


def test_detection_runs_on_a_schedule_while_tracking(photo: np.ndarray) -> None:
    frame = photo_frame(photo, [Placement(320, 240)])
    with FaceDetector(FaceDetectorConfig(detect_every=5)) as detector:
        for _ in range(20):
            assert len(detector.detect(frame)) == 1
        assert detector.detector_runs == 4
        assert detector.mesh_runs == 20


def test_bad_image_is_a_clear_error() -> None:
    with FaceDetector() as detector, pytest.raises(ValueError, match=r"\(H, W, 3\) uint8"):
        detector.detect(np.zeros((10, 10), dtype=np.uint8))


def test_config_checks_ranges() -> None:
    with pytest.raises(ValueError, match="max_faces=0 is outside 1..16"):
        FaceDetectorConfig(max_faces=0)


def test_full_resolution_tiles_reach_farther(photo: np.ndarray) -> None:
    """On a 1280x960 frame a face 35 px between the eye corners is too small for the detector
    on the downscaled whole frame, and found in the full-resolution tiles."""
    frame = photo_frame(photo, [Placement(640, 480, 0.57)], size=(1280, 960), whole=True)
    with FaceDetector(FaceDetectorConfig(tile_min_width=10_000)) as whole_only:
        assert _run(whole_only, frame, 3) == []
    with FaceDetector() as tiled:
        faces = _run(tiled, frame, 3)
    assert len(faces) == 1
    assert 30 < faces[0].eye_span_px < 40


def test_no_scheduled_detection_when_every_slot_is_taken(photo: np.ndarray) -> None:
    frame = photo_frame(photo, [Placement(160, 240, 0.8), Placement(480, 240, 0.8)])
    with FaceDetector(FaceDetectorConfig(max_faces=2, detect_every=5)) as detector:
        for _ in range(20):
            assert len(detector.detect(frame)) == 2
        assert detector.detector_runs == 1


def test_a_window_stays_put_on_a_still_face_and_moves_with_a_far_one(photo: np.ndarray) -> None:
    """A still face keeps its window (the graph sees the same image); a face that leaves the
    window's central part moves it, and the graph is shown one blank image first (its tracked
    region belonged to the old window), without losing the face."""
    still = photo_frame(photo, [Placement(320, 240, 0.9)])
    with FaceDetector() as detector:
        _run(detector, still, 3)
        window = detector._slots[0].window
        for _ in range(8):
            assert len(detector.detect(still)) == 1
        assert detector._slots[0].window == window
        assert detector.blank_runs == 0
        for x in np.linspace(320, 200, 9)[1:]:
            faces = detector.detect(photo_frame(photo, [Placement(float(x), 240, 0.9)]))
            assert len(faces) == 1
            assert abs(faces[0].landmarks_px[1, 0] - x) < 12.0  # the nose tip follows
        assert detector.blank_runs >= 1
        assert detector._slots[0].window != window


def test_recentre_fraction_is_checked() -> None:
    with pytest.raises(ValueError, match=r"recentre_fraction=0.01 is outside 0.05..0.9"):
        FaceDetectorConfig(recentre_fraction=0.01)


def test_mesh_threads_is_checked() -> None:
    with pytest.raises(ValueError, match=r"mesh_threads=0 is outside 1..8 threads"):
        FaceDetectorConfig(mesh_threads=0)


def test_four_faces_on_two_graphs_match_one_mosaic(photo: np.ndarray) -> None:
    """Split into two mosaics of two faces, each on its own graph run on its own thread, the
    four faces get the landmarks one 2x2 mosaic gives them, to a fraction of a pixel."""
    layout = [(165.0, 125.0, 0.7), (475.0, 125.0, 0.7), (165.0, 360.0, 0.7), (475.0, 360.0, 0.7)]
    frame = photo_frame(photo, [Placement(x, y, s) for x, y, s in layout])
    found = {}
    for threads in (1, 2):
        with FaceDetector(FaceDetectorConfig(max_faces=4, mesh_threads=threads)) as detector:
            faces = _run(detector, frame, 5)
            found[threads] = sorted(faces, key=lambda f: f.centre_px)
            assert sorted(detector._graphs) == ([(0, 4)] if threads == 1 else [(0, 2), (1, 2)])
            assert detector.mesh_runs == 5
    assert len(found[1]) == len(found[2]) == 4
    for one, two in zip(found[1], found[2], strict=True):
        gap = np.linalg.norm(one.landmarks_px[:, :2] - two.landmarks_px[:, :2], axis=1)
        assert float(np.median(gap)) < 0.5 and float(gap.max()) < 2.0
