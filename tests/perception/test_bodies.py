"""Body pose: the joint mapping and frame transform by hand, and MediaPipe on a real photograph.

The photograph is scikit-image's ``astronaut`` (Eileen Collins, NASA; 512 x 512 RGB, public
domain), which shows her from the waist up, facing the camera.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from regard.errors import ConfigError
from regard.perception.bodies import (
    MEDIAPIPE_POSE_LANDMARKS,
    N_POSE_LANDMARKS,
    POSE_TO_JOINTS,
    BodyDetection,
    BodyRoiConfig,
    PoseConfig,
    PoseEstimator,
    body_roi_from_bbox,
    body_roi_from_face,
    body_translation_cam,
    skeleton_from_body,
)
from regard.perception.camera_model import Extrinsics, Intrinsics
from regard.types import JOINTS, Skeleton

LM = {name: i for i, name in enumerate(MEDIAPIPE_POSE_LANDMARKS)}


def synthetic_world() -> np.ndarray:
    """33 world landmarks of a standing person, m, camera-aligned axes (x right, y down),
    origin between the hips: the person faces the camera, so their left is at +x."""
    w = np.zeros((N_POSE_LANDMARKS, 3))
    for side, sx in (("left", 1.0), ("right", -1.0)):
        w[LM[f"{side}_shoulder"]] = (0.18 * sx, -0.50, 0.00)
        w[LM[f"{side}_elbow"]] = (0.22 * sx, -0.22, 0.02)
        w[LM[f"{side}_wrist"]] = (0.24 * sx, 0.02, -0.05)
        w[LM[f"{side}_hip"]] = (0.10 * sx, 0.00, 0.00)
        w[LM[f"{side}_knee"]] = (0.11 * sx, 0.45, 0.01)
        w[LM[f"{side}_ankle"]] = (0.11 * sx, 0.88, 0.03)
        w[LM[f"{side}_heel"]] = (0.11 * sx, 0.92, 0.06)
        w[LM[f"{side}_foot_index"]] = (0.12 * sx, 0.93, -0.10)
        w[LM[f"{side}_eye"]] = (0.03 * sx, -0.70, -0.08)
        w[LM[f"{side}_eye_inner"]] = (0.015 * sx, -0.70, -0.085)
        w[LM[f"{side}_eye_outer"]] = (0.045 * sx, -0.70, -0.075)
        w[LM[f"{side}_ear"]] = (0.075 * sx, -0.68, 0.00)
        w[LM[f"mouth_{side}"]] = (0.025 * sx, -0.62, -0.07)
        for part in ("pinky", "index", "thumb"):
            w[LM[f"{side}_{part}"]] = w[LM[f"{side}_wrist"]] + (0.0, 0.06, 0.0)
    w[LM["nose"]] = (0.0, -0.66, -0.11)
    return w


def project_body(
    world: np.ndarray,
    translation: np.ndarray,
    camera: Intrinsics,
    visibility: np.ndarray | None = None,
) -> BodyDetection:
    pixels = camera.project(world + translation)
    vis = np.full(N_POSE_LANDMARKS, 0.95) if visibility is None else visibility
    points = np.column_stack([pixels, vis])
    box = (pixels[:, 0].min(), pixels[:, 1].min(), pixels[:, 0].max(), pixels[:, 1].max())
    return BodyDetection(tuple(float(v) for v in box), points, world, 0.95)  # type: ignore[arg-type]


CAMERA = Intrinsics.from_fov(640, 480, math.radians(60.0))


def test_joint_table_covers_every_joint() -> None:
    assert len(POSE_TO_JOINTS) == len(JOINTS)
    named = {
        JOINTS[row]: [MEDIAPIPE_POSE_LANDMARKS[i] for i in src]
        for row, src in enumerate(POSE_TO_JOINTS)
    }
    assert named["neck"] == ["left_shoulder", "right_shoulder"]
    assert named["left_big_toe"] == ["left_foot_index"]
    assert named["left_small_toe"] == [] and named["right_small_toe"] == []
    for joint, sources in named.items():
        if joint not in ("neck",) and "toe" not in joint:
            assert sources == [joint], joint


def test_translation_from_apparent_size_is_recovered() -> None:
    """Project the body at a known hip position and solve the linear least squares back."""
    world = synthetic_world()
    truth = np.array([0.3, -0.1, 3.2])
    body = project_body(world, truth, CAMERA)
    assert body_translation_cam(body, CAMERA) == pytest.approx(truth, abs=1e-9)


def test_translation_with_lens_distortion() -> None:
    pytest.importorskip("cv2")
    camera = Intrinsics(500.0, 500.0, 320.0, 240.0, (-0.2, 0.05, 0.0, 0.0), 640, 480)
    world = synthetic_world()
    truth = np.array([-0.4, 0.2, 2.5])
    body = project_body(world, truth, camera)
    assert body_translation_cam(body, camera) == pytest.approx(truth, abs=1e-4)


def test_skeleton_in_the_robot_frame_by_hand() -> None:
    """Camera 1.2 m up at the robot's origin, looking along +x, level: a camera point
    (x, y, z) is the robot point (z, -x, 1.2 - y). The person's hips are 2 m ahead."""
    world = synthetic_world()
    translation = np.array([0.0, 0.9, 2.0])  # hips 0.9 m below the camera, 2 m away
    vis = np.full(N_POSE_LANDMARKS, 0.9)
    vis[LM["right_wrist"]] = 0.2  # hidden: NaN, and not used for placing
    body = project_body(world, translation, CAMERA, vis)
    extrinsics = Extrinsics.from_pose((0.0, 0.0, 1.2))
    skeleton = skeleton_from_body(body, CAMERA, extrinsics)
    assert skeleton is not None

    def robot(cam: np.ndarray) -> np.ndarray:
        return np.array([cam[2], -cam[0], 1.2 - cam[1]])

    for joint, landmark in (
        ("nose", "nose"),
        ("left_shoulder", "left_shoulder"),
        ("left_heel", "left_heel"),
        ("right_big_toe", "right_foot_index"),
    ):
        expected = robot(world[LM[landmark]] + translation)
        assert skeleton.joint(joint) == pytest.approx(expected, abs=1e-6), joint
    neck = 0.5 * (world[LM["left_shoulder"]] + world[LM["right_shoulder"]]) + translation
    assert skeleton.joint("neck") == pytest.approx(robot(neck), abs=1e-6)
    assert np.isnan(skeleton.joint("right_wrist")).all()
    assert np.isnan(skeleton.joint("left_small_toe")).all()
    # facing the robot, the person's left shoulder is on the robot's right (y < 0)
    assert skeleton.joint("left_shoulder")[1] < skeleton.joint("right_shoulder")[1]
    assert skeleton.joint("left_ankle")[2] == pytest.approx(1.2 - 0.9 - 0.88, abs=1e-6)


def test_an_anchor_places_the_head_centre() -> None:
    world = synthetic_world()
    body = project_body(world, np.array([0.0, 0.9, 2.0]), CAMERA)
    anchor = np.array([0.1, -0.2, 3.0])  # e.g. the face model's origin from PnP
    skeleton = skeleton_from_body(body, CAMERA, Extrinsics(), anchor)
    assert skeleton is not None
    ears = 0.5 * (skeleton.joint("left_ear") + skeleton.joint("right_ear"))
    assert ears == pytest.approx(Extrinsics().to_robot(anchor), abs=1e-9)


def test_too_few_visible_landmarks_give_no_skeleton() -> None:
    body = project_body(
        synthetic_world(), np.array([0.0, 0.9, 2.0]), CAMERA, np.full(N_POSE_LANDMARKS, 0.1)
    )
    assert skeleton_from_body(body, CAMERA, Extrinsics()) is None


def test_regions_by_hand() -> None:
    shape = (480, 640, 3)
    # a 40 px face at (300, 100): 3 sizes each side, 2 above, 7 below
    assert body_roi_from_face((280, 80, 320, 120), shape) == pytest.approx((180, 0, 420, 400))
    small = BodyRoiConfig(half_width_faces=1.0, above_faces=0.5, below_faces=1.0)
    assert body_roi_from_face((280, 80, 320, 120), shape, small) == pytest.approx(
        (260, 60, 340, 160)
    )
    assert body_roi_from_face((700, 80, 740, 120), shape, small) is None  # off the image
    assert body_roi_from_bbox((100, 100, 200, 300), shape) == pytest.approx((50, 50, 250, 350))


def test_body_detection_checks_its_shape() -> None:
    with pytest.raises(ConfigError, match=r"landmarks_px must have shape \(33, 3\), got \(17, 3\)"):
        BodyDetection((0, 0, 1, 1), np.zeros((17, 3)), np.zeros((33, 3)), 1.0)
    with pytest.raises(ConfigError, match="only 1 ships"):
        PoseConfig(model_complexity=2)


# --------------------------------------------------------------------------------------------
# MediaPipe on the astronaut photograph
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def astronaut_bgr() -> np.ndarray:
    data = pytest.importorskip("skimage.data")
    return np.ascontiguousarray(data.astronaut()[:, :, ::-1])


@pytest.fixture(scope="module")
def estimator() -> Iterator[PoseEstimator]:
    pytest.importorskip("mediapipe")

    with PoseEstimator() as pose:
        yield pose


@pytest.mark.slow
def test_pose_on_the_astronaut(estimator: PoseEstimator, astronaut_bgr: np.ndarray) -> None:
    body = estimator.estimate(astronaut_bgr)
    assert body is not None and body.score > 0.8
    lm = body.landmarks_px
    # her face is at about x 180-270, y 70-190 in the photograph; shoulders below it
    assert 180 < lm[LM["nose"], 0] < 270 and 70 < lm[LM["nose"], 1] < 190
    for side in ("left", "right"):
        assert lm[LM[f"{side}_shoulder"], 2] > 0.9
        assert lm[LM[f"{side}_shoulder"], 1] > lm[LM["nose"], 1] + 50
    # she faces the camera: her left shoulder is on the image's right
    assert lm[LM["left_shoulder"], 0] > lm[LM["nose"], 0] > lm[LM["right_shoulder"], 0]
    head = body.head_box_px()
    assert head is not None and head[0] < lm[LM["nose"], 0] < head[2]

    camera = Intrinsics.from_fov(512, 512, math.radians(60.0))
    skeleton = skeleton_from_body(body, camera, Extrinsics.from_pose((0.0, 0.0, 1.2)))
    assert isinstance(skeleton, Skeleton)
    nose, ls, rs = (skeleton.joint(j) for j in ("nose", "left_shoulder", "right_shoulder"))
    assert 0.2 < nose[0] < 3.0  # in front of the robot
    assert nose[2] > ls[2] and nose[2] > rs[2]  # the head above the shoulders
    assert 0.2 < np.linalg.norm(ls - rs) < 0.6  # an adult's shoulder width, m
    assert ls[1] < rs[1]  # facing the robot


@pytest.mark.slow
def test_pose_on_regions_of_a_larger_frame(
    estimator: PoseEstimator, astronaut_bgr: np.ndarray
) -> None:
    """The photograph at half size inside a 640 x 480 frame with a blank area beside it:
    landmarks come back in full-frame pixels, following the known transform."""
    reference = estimator.estimate(astronaut_bgr)
    assert reference is not None
    import cv2

    half = cv2.resize(astronaut_bgr, (256, 256), interpolation=cv2.INTER_AREA)
    frame = np.full((480, 640, 3), 40, dtype=np.uint8)
    ox, oy = 340, 150
    frame[oy : oy + 256, ox : ox + 256] = half
    nose = reference.landmarks_px[LM["nose"], :2] * 0.5 + (ox, oy)
    face = (nose[0] - 25, nose[1] - 30, nose[0] + 25, nose[1] + 30)
    roi = body_roi_from_face(face, frame.shape)
    assert roi is not None
    body = estimator.estimate(frame, roi)
    assert body is not None
    expected = reference.landmarks_px[:, :2] * 0.5 + (ox, oy)
    face_points = [LM[n] for n in ("nose", "left_eye", "right_eye", "mouth_left", "mouth_right")]
    assert np.abs(body.landmarks_px[face_points, :2] - expected[face_points]).max() < 6.0
    # the shoulders of the bulky suit, cut off by the frame's edge, are less certain (the
    # half-size copy puts them 20-35 px from the full-size fit): within half their span
    shoulders = [LM["left_shoulder"], LM["right_shoulder"]]
    span = float(np.linalg.norm(expected[shoulders[0]] - expected[shoulders[1]]))
    error = np.linalg.norm(body.landmarks_px[shoulders, :2] - expected[shoulders], axis=1)
    assert error.max() < span / 2.0
    assert body.roi_px[0] >= roi[0] - 1 and body.roi_px[2] <= roi[2] + 1
    # an empty region of the frame holds nobody
    assert estimator.estimate(frame, (0, 0, 300, 480)) is None
    with pytest.raises(ConfigError, match="uint8 BGR image"):
        estimator.estimate(frame[:, :, 0])


@pytest.mark.slow
def test_tracking_graph_per_person_skips_the_detector(astronaut_bgr: np.ndarray) -> None:
    """With a key, the person's graph tracks: one detector run, then landmarks only, while the
    region stays (85 %) inside the kept window and when it moves to a new window (the graph is
    never reset); a forgotten person's new graph detects again."""
    pytest.importorskip("mediapipe")
    with PoseEstimator() as pose:
        roi = (40.0, 20.0, 470.0, 512.0)
        bodies = [pose.estimate(astronaut_bgr, roi, key=7) for _ in range(4)]
        assert all(b is not None for b in bodies)
        assert (pose.calls, pose.detections) == (4, 1)
        inside = (60.0, 30.0, 460.0, 500.0)  # fits in the kept window: still tracking
        assert pose.estimate(astronaut_bgr, inside, key=7) is not None
        jitter = (44.0, 16.0, 474.0, 510.0)  # a few px off, 99 % inside: still tracking
        assert pose.estimate(astronaut_bgr, jitter, key=7) is not None
        assert pose.detections == 1
        moved = (0.0, 0.0, 512.0, 512.0)  # 81 % inside: a new window, still tracking
        assert pose.estimate(astronaut_bgr, moved, key=7) is not None
        assert (pose.calls, pose.detections) == (7, 1)
        assert pose.model_s > 0.0
        pose.forget(7)
        assert pose.estimate(astronaut_bgr, roi, key=7) is not None
        assert pose.detections == 2


@pytest.mark.slow
def test_discovering_a_body_outside_the_tracked_people(
    estimator: PoseEstimator, astronaut_bgr: np.ndarray
) -> None:
    """Two half-size astronauts side by side: hiding the left one's region, the pass finds the
    right one; hiding both, nobody."""
    import cv2

    person = cv2.resize(astronaut_bgr, (256, 256), interpolation=cv2.INTER_AREA)
    frame = np.full((480, 640, 3), 50, dtype=np.uint8)
    frame[120:376, 40:296] = person
    frame[120:376, 340:596] = person
    before = frame.copy()
    left, right = (20.0, 80.0, 316.0, 400.0), (320.0, 80.0, 616.0, 400.0)
    found = estimator.discover(frame, [left])
    assert found is not None and found.landmarks_px[LM["nose"], 0] > 340
    assert estimator.discover(frame, [left, right]) is None
    assert np.array_equal(frame, before)  # the caller's frame is untouched


def test_head_box_of_a_body_seen_from_behind() -> None:
    """No face landmark visible, shoulders 100 px apart at y = 300: a 45 px head box centred
    60 px above their midpoint; with the shoulders hidden too, none."""
    points = np.zeros((N_POSE_LANDMARKS, 3))
    points[LM["left_shoulder"]] = (250.0, 300.0, 0.9)
    points[LM["right_shoulder"]] = (350.0, 300.0, 0.9)
    body = BodyDetection((0, 0, 1, 1), points, np.zeros((33, 3)), 0.3)
    assert body.head_box_px() == pytest.approx((277.5, 217.5, 322.5, 262.5))
    points[LM["left_shoulder"], 2] = 0.1
    hidden = BodyDetection((0, 0, 1, 1), points, np.zeros((33, 3)), 0.3)
    assert hidden.head_box_px() is None
