"""Head pose by PnP, recovered from the canonical face projected at known poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from regard.perception.camera_model import Intrinsics
from regard.perception.face_model import (
    FRONTAL,
    canonical_face_model,
    head_angles,
    head_rotation,
    solve_head_pose,
)
from regard.perception.synthetic import synthetic_landmarks
from regard.types import HeadPose

pytest.importorskip("cv2")

CAMERA = Intrinsics.from_fov(640, 480, math.radians(60.0))


def test_canonical_model_vertex_4_is_the_nose_tip() -> None:
    """MediaPipe's canonical_face_model.obj: vertex line k is landmark k-1, nose tip 4."""
    model = canonical_face_model()
    assert model.shape == (468, 3)
    np.testing.assert_allclose(model[4], [0.0, -0.00463170, 0.07586580])
    assert int(np.argmax(model[:, 2])) == 4
    assert model[263, 0] > 0 > model[33, 0]  # the subject's left eye at +x


def test_frontal_pose_is_r0() -> None:
    np.testing.assert_allclose(head_rotation(HeadPose(0.0, 0.0, 0.0)), FRONTAL)


@pytest.mark.parametrize(
    ("yaw", "pitch", "roll"),
    [
        pytest.param(0.0, 0.0, 0.0, id="frontal"),
        pytest.param(30.0, 0.0, 0.0, id="yaw30"),
        pytest.param(-45.0, 10.0, 0.0, id="yaw-45-pitch10"),
        pytest.param(10.0, -20.0, 15.0, id="mixed"),
        pytest.param(0.0, 0.0, -30.0, id="roll-30"),
    ],
)
def test_angles_round_trip(yaw: float, pitch: float, roll: float) -> None:
    pose = HeadPose(math.radians(yaw), math.radians(pitch), math.radians(roll))
    back = head_angles(head_rotation(pose))
    assert back.yaw == pytest.approx(pose.yaw, abs=1e-9)
    assert back.pitch == pytest.approx(pose.pitch, abs=1e-9)
    assert back.roll == pytest.approx(pose.roll, abs=1e-9)


def test_sign_conventions_in_the_image() -> None:
    """Turning to their right moves the nose tip to image left; looking up moves it up; tilting
    to the right shoulder lifts the subject's left eye (image right) above the right eye."""
    position = np.array([0.0, 0.0, 0.8])
    frontal = synthetic_landmarks(HeadPose(0.0, 0.0), position, CAMERA)
    turned = synthetic_landmarks(HeadPose(math.radians(20), 0.0), position, CAMERA)
    up = synthetic_landmarks(HeadPose(0.0, math.radians(20)), position, CAMERA)
    tilted = synthetic_landmarks(HeadPose(0.0, 0.0, math.radians(20)), position, CAMERA)
    assert turned[4, 0] < frontal[4, 0]
    assert up[4, 1] < frontal[4, 1]
    assert frontal[263, 0] > frontal[33, 0]
    assert tilted[263, 1] < tilted[33, 1]


@pytest.mark.parametrize(
    ("yaw", "pitch", "roll", "distance"),
    [
        pytest.param(0.0, 0.0, 0.0, 0.6, id="frontal-0.6m"),
        pytest.param(35.0, 0.0, 0.0, 1.0, id="yaw35-1m"),
        pytest.param(-50.0, 5.0, 0.0, 1.5, id="yaw-50-1.5m"),
        pytest.param(15.0, 25.0, -10.0, 2.0, id="mixed-2m"),
        pytest.param(-10.0, -30.0, 25.0, 3.0, id="down-3m"),
    ],
)
def test_pnp_recovers_known_head_pose(
    yaw: float, pitch: float, roll: float, distance: float
) -> None:
    pose = HeadPose(math.radians(yaw), math.radians(pitch), math.radians(roll))
    position = np.array([0.1 * distance, -0.05, distance])
    landmarks = synthetic_landmarks(pose, position, CAMERA)
    fit = solve_head_pose(landmarks, CAMERA)
    assert fit is not None
    for name in ("yaw", "pitch", "roll"):
        error = math.degrees(abs(getattr(fit.pose, name) - getattr(pose, name)))
        assert error < 0.5, f"{name} error {error:.3f} deg"
    np.testing.assert_allclose(fit.position_m, position, rtol=1e-3, atol=1e-3)
    assert fit.reprojection_px < 0.1


def test_pnp_with_pixel_noise_stays_within_degrees(rng: np.random.Generator) -> None:
    pose = HeadPose(math.radians(20.0), math.radians(-10.0), math.radians(5.0))
    landmarks = synthetic_landmarks(pose, np.array([0.0, 0.0, 1.0]), CAMERA)
    landmarks[:, :2] += rng.normal(0.0, 0.5, size=(landmarks.shape[0], 2))
    fit = solve_head_pose(landmarks, CAMERA)
    assert fit is not None
    for name in ("yaw", "pitch", "roll"):
        assert math.degrees(abs(getattr(fit.pose, name) - getattr(pose, name))) < 3.0


def test_pnp_rejects_bad_landmarks() -> None:
    assert solve_head_pose(np.zeros((10, 3)), CAMERA) is None
    bad = synthetic_landmarks(HeadPose(0.0, 0.0), np.array([0.0, 0.0, 1.0]), CAMERA)
    bad[5, 0] = np.nan
    assert solve_head_pose(bad, CAMERA) is None


def test_fit_from_the_last_frames_pose_matches_a_fresh_solve() -> None:
    """A head moving as in a video (1 degree and 5 mm a frame): the few steps from the last
    frame's pose land where a fresh solve does, to thousandths of a degree and micrometres."""
    position = np.array([0.05, -0.02, 0.9])
    previous = solve_head_pose(
        synthetic_landmarks(HeadPose(math.radians(10.0), math.radians(-5.0)), position, CAMERA),
        CAMERA,
    )
    assert previous is not None
    for step in range(1, 6):
        pose = HeadPose(math.radians(10.0 + step), math.radians(-5.0 + 0.5 * step))
        moved = position + np.array([0.005 * step, 0.0, 0.005 * step])
        landmarks = synthetic_landmarks(pose, moved, CAMERA)
        tracked = solve_head_pose(landmarks, CAMERA, previous=previous)
        fresh = solve_head_pose(landmarks, CAMERA)
        assert tracked is not None and fresh is not None
        for name in ("yaw", "pitch", "roll"):
            gap = math.degrees(abs(getattr(tracked.pose, name) - getattr(fresh.pose, name)))
            assert gap < 0.01, f"{name} differs by {gap:.4f} deg at step {step}"
        np.testing.assert_allclose(tracked.position_m, fresh.position_m, atol=2e-5)
        previous = tracked
