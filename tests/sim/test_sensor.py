"""The camera model: field of view and range of 001 §III-A, noise, misses, id switches."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from regard.errors import ConfigError
from regard.sim.people import PersonTruth, skeleton_points
from regard.sim.sensor import Sensor, SensorConfig, camera_angles
from regard.types import Emotion, GroundTruth

EXACT = SensorConfig(
    joint_noise_m=0.0,
    joint_noise_per_m2=0.0,
    head_noise_deg=0.0,
    gaze_noise_deg=0.0,
    miss_prob=0.0,
    id_switch_per_min=0.0,
    action_detect_prob=1.0,
    emotion_accuracy=1.0,
)


def person(
    x: float,
    y: float,
    heading: float | None = None,
    *,
    key: str = "a",
    gaze: tuple[float, float] | None = None,
    t: float = 0.0,
) -> PersonTruth:
    facing = math.atan2(-y, -x) if heading is None else heading
    pts = skeleton_points((x, y), facing, 1.70, 0.0, 0.0, None, None, 0.0)
    return PersonTruth(
        key=key,
        t=t,
        position=(x, y),
        heading=facing,
        head_direction=(facing, 0.0),
        gaze_direction=gaze if gaze is not None else (facing, 0.0),
        looking_at_robot=False,
        skeleton=pts,
        actions=frozenset({"wave"}),
        emotion=Emotion.HAPPY,
        utterance="hello",
        truth=GroundTruth(engaged=True, intention="openness"),
        familiar=False,
        walking=False,
    )


def test_camera_angles_facing_the_camera_are_zero() -> None:
    yaw, pitch = camera_angles((math.pi, 0.0), (2.0, 0.0, 1.1), (0.0, 0.0, 1.1))
    assert (yaw, pitch) == pytest.approx((0.0, 0.0))


def test_camera_angles_sign_conventions() -> None:
    """regard.types: yaw positive to the camera's left (the person turns right), pitch up."""
    origin, cam = (2.0, 0.0, 1.1), (0.0, 0.0, 1.1)
    # Facing the camera (-x) and turning 0.3 rad towards +y, the camera's left.
    yaw, _ = camera_angles((math.pi - 0.3, 0.0), origin, cam)
    assert yaw == pytest.approx(0.3)
    _, pitch = camera_angles((math.pi, 0.2), origin, cam)
    assert pitch == pytest.approx(0.2)
    # Level gaze from a head above the camera points above it.
    _, above = camera_angles((math.pi, 0.0), (2.0, 0.0, 1.6), cam)
    assert above == pytest.approx(math.atan2(0.5, 2.0))


@pytest.mark.parametrize(
    ("x", "y", "seen"),
    [
        pytest.param(2.0, 0.0, True, id="ahead"),
        pytest.param(3.0, 3.5, True, id="49-deg-left-inside-52.5"),
        pytest.param(3.0, 4.5, False, id="56-deg-left-outside"),
        pytest.param(-2.0, 0.0, False, id="behind"),
        pytest.param(10.5, 0.0, False, id="beyond-10-m"),
        pytest.param(9.5, 0.0, True, id="within-10-m"),
    ],
)
def test_field_of_view_105_by_58_deg_and_range_to_10_m(x: float, y: float, seen: bool) -> None:
    sensor = Sensor(EXACT, np.random.default_rng(0))
    assert bool(sensor.observe([person(x, y)], 0.0)) is seen


def test_joints_outside_the_vertical_field_are_nan() -> None:
    # At 0.8 m the 29-degree half-angle spans 1.1 +- 0.44 m: feet and head are out of view.
    sensor = Sensor(EXACT, np.random.default_rng(0))
    (obs,) = sensor.observe([person(0.8, 0.0)], 0.0)
    assert obs.skeleton is not None
    assert np.isnan(obs.skeleton.joint("left_ankle")).all()
    assert np.isnan(obs.skeleton.joint("nose")).all() and obs.head_pose is None
    assert np.isfinite(obs.skeleton.joint("left_hip")).all()


def test_an_exact_sensor_reports_the_truth() -> None:
    sensor = Sensor(EXACT, np.random.default_rng(0))
    truth = person(2.5, 0.5)
    (obs,) = sensor.observe([truth], 1.5)
    assert obs.t == 1.5 and obs.person_id == "t1"
    assert obs.skeleton is not None
    np.testing.assert_allclose(obs.skeleton.positions, truth.skeleton)
    # Facing the robot's base, which the torso camera sits 5 cm in front of: nearly 0.
    assert obs.head_pose is not None and obs.head_pose.yaw == pytest.approx(0.0, abs=0.02)
    assert obs.gaze is not None
    assert obs.actions == {"wave"} and obs.emotion is Emotion.HAPPY
    assert obs.utterance == "hello" and obs.truth == truth.truth
    assert sensor.id_of == {"t1": "a"}


def test_face_turned_away_hides_head_pose_and_gaze() -> None:
    sensor = Sensor(EXACT, np.random.default_rng(0))
    (side,) = sensor.observe([person(2.0, 0.0, heading=math.pi - math.radians(60))], 0.0)
    assert side.head_pose is not None and side.gaze is None  # 60 deg: face yes, eyes no
    (back,) = sensor.observe([person(2.0, 0.0, heading=0.0)], 0.1)
    assert back.head_pose is None and back.emotion is None


def test_gaze_needs_the_person_within_4_m() -> None:
    sensor = Sensor(EXACT, np.random.default_rng(0))
    (far,) = sensor.observe([person(5.0, 0.0)], 0.0)
    assert far.head_pose is not None and far.gaze is None and far.utterance is None


def test_misses_and_noise(seed: int) -> None:
    config = dataclasses.replace(EXACT, miss_prob=0.2, joint_noise_m=0.02, joint_noise_per_m2=0.01)
    sensor = Sensor(config, np.random.default_rng(seed))
    truth = person(2.0, 0.0)
    seen = [sensor.observe([truth], 0.1 * k) for k in range(500)]
    rate = 1 - sum(map(len, seen)) / 500
    assert rate == pytest.approx(0.2, abs=0.06) and sensor.misses == 500 - sum(map(len, seen))
    errors = np.concatenate([o[0].skeleton.positions - truth.skeleton for o in seen if o])
    # sd = 0.02 m + 0.01 m/m^2 * d^2 at the head's distance d (about 2.06 m).
    d = math.dist(truth.head_point, config.camera_position)
    assert np.nanstd(errors) == pytest.approx(0.02 + 0.01 * d * d, rel=0.1)


def test_a_person_lost_for_longer_than_the_timeout_gets_a_new_id() -> None:
    sensor = Sensor(EXACT, np.random.default_rng(0))
    assert sensor.observe([person(2.0, 0.0)], 0.0)[0].person_id == "t1"
    assert sensor.observe([person(2.0, 0.0)], 0.5)[0].person_id == "t1"
    assert sensor.observe([person(2.0, 0.0)], 2.0)[0].person_id == "t2"
    assert sensor.switches == 1 and sensor.id_of == {"t2": "a"}


def test_spontaneous_id_switches_happen_at_their_rate(seed: int) -> None:
    config = dataclasses.replace(EXACT, id_switch_per_min=6.0)
    sensor = Sensor(config, np.random.default_rng(seed))
    for k in range(600):  # 60 s at 10 Hz
        sensor.observe([person(2.0, 0.0)], 0.1 * k)
    assert 1 <= sensor.switches <= 15


def test_emotion_classifier_errors(seed: int) -> None:
    config = dataclasses.replace(EXACT, emotion_accuracy=0.0)
    sensor = Sensor(config, np.random.default_rng(seed))
    labels = {sensor.observe([person(2.0, 0.0)], 0.1 * k)[0].emotion for k in range(50)}
    assert Emotion.HAPPY not in labels and len(labels) > 2


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        pytest.param({"h_fov_deg": 0.0}, r"SensorConfig.h_fov_deg=0.0 is outside", id="fov"),
        pytest.param({"max_range_m": 0.1}, r"max_range_m=0.1 is outside", id="range-order"),
        pytest.param({"miss_prob": 2.0}, r"miss_prob=2.0 is outside", id="probability"),
        pytest.param(
            {"camera_position": (0.0, 1.0)}, "camera_position needs 3 values", id="camera"
        ),
    ],
)
def test_bad_sensor_config(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        SensorConfig(**kwargs)  # type: ignore[arg-type]
