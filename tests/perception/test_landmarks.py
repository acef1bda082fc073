"""Landmark lists read from their wire format, and MediaPipe calls without the wrapper's class."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mediapipe")
pytest.importorskip("skimage")

from mediapipe.framework.formats import landmark_pb2

from regard.perception.landmarks import FIELDS, landmarks_array
from regard.perception.mediapipe_call import run_solution
from regard.perception.synthetic import Placement, astronaut_bgr, photo_frame


def _points(message: landmark_pb2.NormalizedLandmarkList, fields: tuple[str, ...]) -> np.ndarray:
    return np.array([[getattr(p, f) for f in fields] for p in message.landmark])


def test_every_field_set_reads_in_one_pass_as_point_by_point() -> None:
    rng = np.random.default_rng(3)
    message = landmark_pb2.NormalizedLandmarkList()
    values = rng.normal(size=(33, 5)).astype(np.float32)
    for row in values:
        point = message.landmark.add()
        point.x, point.y, point.z, point.visibility, point.presence = (float(v) for v in row)
    assert len(message.SerializeToString()) == 33 * 27  # the layout the fast path reads
    for fields in (("x", "y", "z"), ("x", "y", "visibility"), FIELDS, ("presence", "x")):
        out = landmarks_array(message, fields)
        assert out.dtype == np.float64 and out.shape == (33, len(fields))
        np.testing.assert_array_equal(out, _points(message, fields))


def test_a_field_left_unset_falls_back_to_the_same_values() -> None:
    """An unset z shortens one point's record: the layout check sends it point by point."""
    message = landmark_pb2.NormalizedLandmarkList()
    for i in range(4):
        point = message.landmark.add()
        point.x, point.y = i + 0.5, -1.0
        if i != 2:
            point.z = 7.0
    out = landmarks_array(message)
    np.testing.assert_array_equal(out, [[0.5, -1, 7], [1.5, -1, 7], [2.5, -1, 0], [3.5, -1, 7]])
    assert landmarks_array(landmark_pb2.NormalizedLandmarkList()).shape == (0, 3)


@pytest.mark.slow
def test_run_solution_gives_what_process_gives() -> None:
    import cv2
    from mediapipe.python.solutions import face_mesh

    frame = photo_frame(astronaut_bgr(), [Placement(320, 240)])
    rgb = cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)
    kwargs = {"static_image_mode": True, "max_num_faces": 1, "refine_landmarks": True}
    with face_mesh.FaceMesh(**kwargs) as a, face_mesh.FaceMesh(**kwargs) as b:
        ours = run_solution(a, rgb)
        theirs = b.process(rgb)
    (face,) = ours.multi_face_landmarks
    np.testing.assert_allclose(
        landmarks_array(face), _points(theirs.multi_face_landmarks[0], ("x", "y", "z")),
        atol=1e-6,
    )  # fmt: skip
    with face_mesh.FaceMesh(**kwargs) as c:
        assert run_solution(c, np.zeros((64, 64, 3), np.uint8)).multi_face_landmarks is None
        with pytest.raises(ValueError, match="three channel"):
            run_solution(c, np.zeros((64, 64, 4), np.uint8))
