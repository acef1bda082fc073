"""The camera stage end to end: synthetic faces (no detector) and videos of a real photograph."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cv2")
pytest.importorskip("norfair")

from regard.perception.camera_model import Extrinsics, Intrinsics
from regard.perception.faces import FaceDetection
from regard.perception.frames import Frame
from regard.perception.pipeline import CameraPerception, PerceptionConfig
from regard.perception.synthetic import synthetic_landmarks
from regard.types import GazeAngles, HeadPose


def _has(module: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(module) is not None


CAMERA = Intrinsics.from_fov(640, 480, math.radians(60.0))
BLANK = np.zeros((480, 640, 3), dtype=np.uint8)


class ScriptedFaces:
    """A face detector that returns synthetic faces, one list per frame."""

    def __init__(self, script: list[list[FaceDetection]]) -> None:
        self.script = script

    def detect(self, image: np.ndarray) -> list[FaceDetection]:
        return self.script.pop(0)

    def close(self) -> None:
        pass


def _face(
    pose: HeadPose,
    position: tuple[float, float, float],
    gaze: GazeAngles | None = None,
    *,
    closed: bool = False,
) -> FaceDetection:
    lm = synthetic_landmarks(pose, np.array(position), CAMERA, gaze=gaze, eyes_closed=closed)
    box = (lm[:468, 0].min(), lm[:468, 1].min(), lm[:468, 0].max(), lm[:468, 1].max())
    return FaceDetection(tuple(float(v) for v in box), lm, 0.9)  # type: ignore[arg-type]


def _stage(
    script: list[list[FaceDetection]], extrinsics: Extrinsics | None = None
) -> CameraPerception:
    return CameraPerception(
        CAMERA, extrinsics, PerceptionConfig(emotion=False),
        face_detector=ScriptedFaces(script),
    )  # fmt: skip


def test_observations_and_gaze_samples_of_a_known_face() -> None:
    pose = HeadPose(math.radians(20.0), math.radians(-10.0), math.radians(5.0))
    gaze = GazeAngles(math.radians(5.0), math.radians(-5.0))
    face = _face(pose, (0.1, 0.0, 1.5), gaze)
    camera_at = Extrinsics.from_pose((0.05, 0.0, 1.2))
    stage = _stage([[face]] * 6, camera_at)
    results = [stage.process(Frame(BLANK, i / 30.0, i)) for i in range(6)]
    people = results[-1].people
    assert len(people) == 1  # the tracker shows a person after a few matched frames
    person = people[0]
    obs, sample = person.observation, person.gaze_sample
    assert obs.head_pose is not None and obs.gaze is not None
    assert math.degrees(abs(obs.head_pose.yaw - pose.yaw)) < 0.5
    assert math.degrees(abs(obs.head_pose.pitch - pose.pitch)) < 0.5
    assert math.degrees(abs(obs.gaze.yaw - gaze.yaw)) < 1.0
    assert sample.valid and sample.person_id == obs.person_id
    assert sample.yaw == obs.gaze.yaw and sample.t == pytest.approx(5 / 30.0)
    # camera 1.2 m up, 5 cm forward: the head 1.5 m ahead, 10 cm to the camera's right
    assert person.position_m is not None
    np.testing.assert_allclose(person.position_m, [1.55, -0.1, 1.2], atol=0.01)
    assert person.distance_m == pytest.approx(math.hypot(1.55, 0.1), abs=0.01)


def test_blink_and_lost_face_give_invalid_samples_with_the_same_id() -> None:
    open_face = _face(HeadPose(0.0, 0.0), (0.0, 0.0, 1.0))
    blink = _face(HeadPose(0.0, 0.0), (0.0, 0.0, 1.0), closed=True)
    script = [[open_face]] * 5 + [[blink]] + [[]] * 3 + [[open_face]] * 2
    stage = _stage(script)
    results = [stage.process(Frame(BLANK, i / 30.0, i)) for i in range(len(script))]
    ids = {p.observation.person_id for r in results for p in r.people}
    assert len(ids) == 1
    blinked = results[5].people[0]
    assert not blinked.gaze_sample.valid and blinked.observation.gaze is None
    assert blinked.observation.head_pose is not None  # the head is still seen
    for r in results[6:9]:
        (lost,) = r.people
        assert not lost.gaze_sample.valid and lost.gaze_sample.confidence == 0.0
        assert lost.observation.head_pose is None and lost.face is None
    assert results[-1].people[0].gaze_sample.valid


def test_a_bad_frame_is_dropped_and_counted() -> None:
    stage = _stage([])
    result = stage.process(Frame(np.zeros((4, 4), dtype=np.uint8), 0.0, 0))
    assert result.people == () and stage.dropped == 1


# --------------------------------------------------------------------------------------------
# Videos made from the astronaut photograph
# --------------------------------------------------------------------------------------------

from regard.perception.sources import VideoSource, iter_frames  # noqa: E402
from regard.perception.synthetic import Placement, astronaut_bgr, photo_frame  # noqa: E402

needs_detector = pytest.mark.skipif(
    not all(_has(m) for m in ("mediapipe", "skimage")), reason="needs mediapipe and scikit-image"
)


def _video(path: Path, frames: list[np.ndarray], fps: float = 15.0) -> Path:
    import cv2

    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (640, 480))
    for frame in frames:
        writer.write(frame)
    writer.release()
    return path


def moving_face_frames() -> tuple[list[np.ndarray], list[Placement | None]]:
    """30 frames: the face moves right, shrinks, rolls, and is blanked for frames 14-18."""
    photo = astronaut_bgr()
    placements: list[Placement | None] = []
    for i in range(30):
        if 14 <= i <= 18:
            placements.append(None)
            continue
        s = i / 29.0
        placements.append(Placement(250 + 140 * s, 240, 1.0 - 0.4 * s, 25.0 * s))
    frames = [
        np.full((480, 640, 3), 90, np.uint8) if p is None else photo_frame(photo, [p])
        for p in placements
    ]
    return frames, placements


@pytest.fixture(scope="module")
def moving_video(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Placement | None]]:
    frames, placements = moving_face_frames()
    return _video(tmp_path_factory.mktemp("video") / "moving.avi", frames), placements


@pytest.mark.slow
@needs_detector
def test_video_of_a_moving_face(moving_video: tuple[Path, list[Placement | None]]) -> None:
    """One id through the blank frames; roll and relative distance follow the transform."""
    path, placements = moving_video
    source = VideoSource(path)
    with CameraPerception(CAMERA) as stage:
        results = [stage.process(frame) for frame in iter_frames(source)]
    source.close()
    assert len(results) == 30
    ids = {p.observation.person_id for r in results for p in r.people}
    assert len(ids) == 1, ids
    seen = {r.index: r.people[0] for r in results if r.people and r.people[0].head is not None}
    assert set(range(3, 14)) <= set(seen) and set(range(21, 30)) <= set(seen)
    assert not any(seen.get(i) for i in range(14, 19))
    for r in results[14:19]:
        assert all(not p.gaze_sample.valid for p in r.people)
    first, last = seen[3], seen[29]
    p3, p29 = placements[3], placements[29]
    assert p3 is not None and p29 is not None and first.head and last.head
    roll_change = math.degrees(last.head.pose.roll - first.head.pose.roll)
    assert roll_change == pytest.approx(p29.angle_deg - p3.angle_deg, abs=4.0)
    ratio = last.head.distance_m / first.head.distance_m
    assert ratio == pytest.approx(p3.scale / p29.scale, rel=0.1)
    assert results[-1].t == pytest.approx(29 / 15.0, abs=1e-3)
    assert first.observation.emotion is not None and first.emotion_probabilities is not None
    assert sum(first.emotion_probabilities.values()) == pytest.approx(1.0)


@needs_detector
def test_two_copies_get_two_ids() -> None:
    photo = astronaut_bgr()
    frame = photo_frame(photo, [Placement(160, 240, 0.8), Placement(480, 240, 0.8)])
    with CameraPerception(CAMERA, config=PerceptionConfig(emotion=False)) as stage:
        results = [stage.process(Frame(frame, i / 15.0, i)) for i in range(8)]
    people = results[-1].people
    assert len({p.observation.person_id for p in people}) == 2
    xs = sorted(p.bbox_px[0] for p in people)
    assert xs[0] < 320 < xs[1]
    assert all(p.gaze_sample.valid for p in people)


@pytest.mark.slow
@needs_detector
@pytest.mark.parametrize("workers", [0, 2], ids=["pose-after-faces", "pose-workers"])
def test_bodies_give_skeletons_in_the_robot_frame(workers: int) -> None:
    """Head and shoulders of the photograph: a skeleton in front of the robot, refreshed on the
    schedule and carried by the tracker in between, whether pose runs after the face pass or
    on worker threads alongside it."""
    photo = astronaut_bgr()
    frame = photo_frame(photo, [Placement(320, 200, 0.7)], whole=True)
    camera_at = Extrinsics.from_pose((0.05, 0.0, 1.2))
    config = PerceptionConfig(bodies=True, pose_workers=workers)
    with CameraPerception(CAMERA, camera_at, config) as stage:
        results = [stage.process(Frame(frame, i / 30.0, i)) for i in range(12)]
        assert stage.pose is not None and stage.pose.calls >= 1
        assert (stage._pool is not None) == (workers > 0)
        assert stage.pose_failures == 0
    last = results[-1]
    assert 0.0 <= last.own_s <= last.total_s and last.model_s > 0.0
    people = results[-1].people
    assert len(people) == 1
    skeleton = people[0].observation.skeleton
    assert skeleton is not None
    shoulders = skeleton.joint("left_shoulder"), skeleton.joint("right_shoulder")
    assert all(np.isfinite(s).all() for s in shoulders)
    # in front of the robot, about where the head is, the person's left on the robot's right
    head = people[0].position_m
    assert head is not None and 0.3 < head[0] < 3.0
    assert shoulders[0][0] > 0.2 and shoulders[0][1] < shoulders[1][1]
    assert abs(shoulders[0][2] - head[2]) < 0.5


def test_pose_workers_are_checked() -> None:
    from regard.errors import ConfigError

    with pytest.raises(ConfigError, match=r"pose_workers=-1 is outside 0\.\.16"):
        PerceptionConfig(pose_workers=-1)
    assert PerceptionConfig().pose_workers == 2
