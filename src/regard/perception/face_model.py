"""Head pose by PnP: MediaPipe's face-mesh landmarks against its canonical 3-D face model.

The model (``regard/data/face/canonical_face_model.obj``, Apache-2.0, copied from
google-ai-edge/mediapipe ``mediapipe/modules/face_geometry/data/``) has one vertex per face-mesh
landmark 0-467, in centimetres, with x to the subject's left, y up and z out of the face (the
nose tip, landmark 4, has the largest z). :func:`solve_head_pose` fits the model's rigid points
(face oval, nose, eye corners: not the lips or lids, which move with expression) to the
landmarks with OpenCV's ``solvePnP`` and returns the head's rotation and position in the camera
frame (OpenCV's: x right, y down, z forward).

Angles (:class:`regard.types.HeadPose` conventions, 0 = facing the camera squarely):

- ``yaw`` > 0 when the person turns to their right (towards the camera's left);
- ``pitch`` > 0 when they look up;
- ``roll`` > 0 when they tilt the head towards their right shoulder (counter-clockwise in the
  unmirrored image).

With ``R0 = diag(1, -1, -1)`` the model's pose when facing the camera, the head's rotation
relative to that pose is ``R R0 = Ry(yaw) Rx(-pitch) Rz(-roll)`` (rotations about the camera's
axes). Distances follow from the model's size (an average adult face): a face 10 % larger than
the model reads 10 % farther away.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np
import numpy.typing as npt

from regard.errors import DataFormatError
from regard.perception.camera_model import Intrinsics
from regard.types import HeadPose

__all__ = [
    "FRONTAL",
    "IRIS_CENTRES",
    "LEFT_EYE",
    "PNP_LANDMARKS",
    "RIGHT_EYE",
    "HeadPoseEstimate",
    "canonical_face_model",
    "head_angles",
    "head_rotation",
    "solve_head_pose",
]

FloatArray = npt.NDArray[np.float64]

MODEL_UNIT_M = 0.01
"""The canonical model is in centimetres."""

FRONTAL: FloatArray = np.diag([1.0, -1.0, -1.0])
"""The model's rotation into the camera frame when the face looks straight into the camera."""

PNP_LANDMARKS: tuple[int, ...] = (
    # face oval (MediaPipe FACEMESH_FACE_OVAL), forehead to chin and back
    10, 338, 297, 332, 284, 251, 389, 356, 454, 323, 361, 288, 397, 365, 379, 378, 400, 377,
    152, 148, 176, 149, 150, 136, 172, 58, 132, 93, 234, 127, 162, 21, 54, 103, 67, 109,
    # nose bridge and tip
    168, 6, 197, 195, 5, 4, 1,
    # eye corners (on the skull, unlike the lids)
    33, 133, 263, 362,
)  # fmt: skip
"""The landmarks fitted by PnP: rigid parts of the face."""


@dataclass(frozen=True, slots=True)
class EyeLandmarks:
    """Face-mesh indices of one eye (the subject's side)."""

    outer: int
    inner: int
    upper: tuple[int, int]
    lower: tuple[int, int]
    iris_centre: int
    iris_ring: tuple[int, int, int, int]


RIGHT_EYE = EyeLandmarks(33, 133, (160, 158), (144, 153), 468, (469, 470, 471, 472))
"""The subject's right eye (image left in an unmirrored frame); iris from refined landmarks."""
LEFT_EYE = EyeLandmarks(263, 362, (385, 387), (380, 373), 473, (474, 475, 476, 477))
"""The subject's left eye."""
IRIS_CENTRES = (RIGHT_EYE.iris_centre, LEFT_EYE.iris_centre)


@lru_cache(maxsize=1)
def _model_cm() -> FloatArray:
    text = resources.files("regard").joinpath("data/face/canonical_face_model.obj").read_text()
    vertices = [
        [float(v) for v in line.split()[1:4]] for line in text.splitlines() if line.startswith("v ")
    ]
    model = np.asarray(vertices, dtype=np.float64)
    if model.shape != (468, 3):
        raise DataFormatError(f"the canonical face model has {model.shape} vertices, not 468")
    model.setflags(write=False)
    return model


def canonical_face_model() -> FloatArray:
    """The 468 canonical landmarks, metres (model frame: x subject's left, y up, z out)."""
    return _model_cm() * MODEL_UNIT_M


_PNP_INDEX = np.array(PNP_LANDMARKS, dtype=np.intp)

MAX_TRACKED_ERROR_PX = 2.0
"""A fit from the last frame's pose is kept while its RMS reprojection error stays under twice
the last one plus this, px; otherwise the pose is solved afresh (SQPnP, then refined)."""

_TRACKING_CRITERIA = (3, 3, 1e-6)
"""OpenCV term criteria (COUNT | EPS, at most 3 steps, a step under 1e-6) of a fit from the
last frame's pose. From the last frame's pose of a face moving as in a video, 3 steps end
within 1e-4 rad (0.005 degrees) and 5 micrometres of the converged pose (5 steps: 1e-6 rad),
far below the spread of the landmarks themselves, for 60 % of the cost of 5."""


@lru_cache(maxsize=1)
def _pnp_model() -> FloatArray:
    """The rigid landmarks PnP fits, metres, contiguous (computed once)."""
    model = np.ascontiguousarray(canonical_face_model()[list(PNP_LANDMARKS)])
    model.setflags(write=False)
    return model


def head_rotation(pose: HeadPose) -> FloatArray:
    """The model-to-camera rotation of a head pose: ``Ry(yaw) Rx(-pitch) Rz(-roll) R0``."""
    cy, sy = math.cos(pose.yaw), math.sin(pose.yaw)
    cp, sp = math.cos(-pose.pitch), math.sin(-pose.pitch)
    cr, sr = math.cos(-pose.roll), math.sin(-pose.roll)
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    rz = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(ry @ rx @ rz @ FRONTAL, dtype=np.float64)


def head_angles(rotation: FloatArray) -> HeadPose:
    """The yaw, pitch and roll of a model-to-camera rotation (inverse of :func:`head_rotation`)."""
    r = np.asarray(rotation, dtype=np.float64) @ FRONTAL
    yaw = math.atan2(r[0, 2], r[2, 2])
    pitch = -math.asin(max(-1.0, min(1.0, -r[1, 2])))
    roll = -math.atan2(r[1, 0], r[1, 1])
    return HeadPose(yaw=yaw, pitch=pitch, roll=roll)


@dataclass(frozen=True, slots=True, eq=False)
class HeadPoseEstimate:
    """A fitted head.

    Attributes
    ----------
    pose
        Yaw, pitch, roll relative to the camera, radians.
    rotation
        Model-to-camera rotation (3x3).
    position_m
        The model's origin (about the middle of the head, 7.6 cm behind the nose tip) in the
        camera frame, m.
    reprojection_px
        RMS distance between the fitted model's projection and the landmarks, px.
    rotation_vector
        ``rotation`` as OpenCV's Rodrigues vector (3, 1), when known (the next frame's fit
        starts from it).
    """

    pose: HeadPose
    rotation: FloatArray
    position_m: FloatArray
    reprojection_px: float
    rotation_vector: FloatArray | None = None

    @property
    def distance_m(self) -> float:
        """Distance from the camera's optical centre, m."""
        return float(np.linalg.norm(self.position_m))

    def to_camera(self, model_points_m: FloatArray) -> FloatArray:
        """Model-frame points (m) in the camera frame, m."""
        return np.asarray(model_points_m @ self.rotation.T + self.position_m, dtype=np.float64)


def solve_head_pose(
    landmarks_px: FloatArray,
    intrinsics: Intrinsics,
    *,
    previous: HeadPoseEstimate | None = None,
) -> HeadPoseEstimate | None:
    """Fit the canonical model to face-mesh landmarks by PnP.

    Parameters
    ----------
    landmarks_px
        ``(468+, 2|3)`` landmarks in full-image pixels (only x, y are used).
    intrinsics
        The camera.
    previous
        The last estimate of the same face, used as the starting point (faster, steadier).

    Returns
    -------
    HeadPoseEstimate or None
        ``None`` when the fit fails or puts the face behind the camera.
    """
    import cv2

    points = np.asarray(landmarks_px, dtype=np.float64)
    if points.ndim != 2 or points.shape[0] < 468 or not np.isfinite(points[:468, :2]).all():
        return None
    image = np.ascontiguousarray(points[_PNP_INDEX, :2]).reshape(-1, 1, 2)
    if previous is not None:
        # a few Levenberg-Marquardt steps from the last frame's pose (OpenCV's iterative
        # solver runs up to 20 to a float epsilon: 3-5 times the cost, the same pose to
        # micrometres and thousandths of a degree); a fit that went wrong (another face, a
        # jump) starts over
        rvec0: Any = previous.rotation_vector
        if rvec0 is None:
            rvec0, _ = cv2.Rodrigues(previous.rotation)
        rvec, tvec = cv2.solvePnPRefineLM(
            _pnp_model(), image, intrinsics.matrix, intrinsics.dist_coeffs, rvec0.copy(),
            previous.position_m.reshape(3, 1).copy(), criteria=_TRACKING_CRITERIA,
        )  # fmt: skip
        fit = _estimate(rvec, tvec, image, intrinsics)
        limit = 2.0 * previous.reprojection_px + MAX_TRACKED_ERROR_PX
        if fit is not None and fit.reprojection_px <= limit:
            return fit
    model, k, dist = _pnp_model(), intrinsics.matrix, intrinsics.dist_coeffs
    ok, rvec, tvec = cv2.solvePnP(model, image, k, dist, flags=cv2.SOLVEPNP_SQPNP)
    if not ok:
        return None
    rvec, tvec = cv2.solvePnPRefineLM(model, image, k, dist, rvec, tvec)
    return _estimate(rvec, tvec, image, intrinsics)


def _estimate(
    rvec: Any, tvec: Any, image: FloatArray, intrinsics: Intrinsics
) -> HeadPoseEstimate | None:
    """The estimate of a solved pose, with its reprojection error; None behind the camera."""
    import cv2

    if not (np.isfinite(tvec).all() and np.isfinite(rvec).all()) or float(tvec[2, 0]) <= 0:
        return None
    model = _pnp_model()
    rotation, _ = cv2.Rodrigues(rvec)
    matrix: FloatArray = np.asarray(rotation, dtype=np.float64)
    if intrinsics.distortion:
        k, dist = intrinsics.matrix, intrinsics.dist_coeffs
        projected, _ = cv2.projectPoints(model, rvec, tvec, k, dist)
        uv = np.asarray(projected, dtype=np.float64).reshape(-1, 2)
    else:  # Intrinsics.project's pinhole model, inline (this runs per face per frame)
        cam = model @ matrix.T + tvec.reshape(1, 3)
        uv = cam[:, :2] / cam[:, 2:3] * (intrinsics.fx, intrinsics.fy)
        uv += (intrinsics.cx, intrinsics.cy)
    residual = uv - image.reshape(-1, 2)
    error = math.sqrt(float(np.einsum("ij,ij->", residual, residual)) / len(residual))
    return HeadPoseEstimate(
        head_angles(matrix), matrix, np.asarray(tvec, dtype=np.float64).reshape(3), error,
        np.asarray(rvec, dtype=np.float64).reshape(3, 1),
    )  # fmt: skip
