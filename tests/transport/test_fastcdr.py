"""The hot messages' own CDR is rosbags' CDR, byte for byte, both ways."""

from __future__ import annotations

import contextlib
import math
import struct
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rosbags")

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from regard.errors import RegardError
from regard.transport import fastcdr
from regard.transport.base import TransportError
from regard.transport.codecs import frame_from_msg, frame_to_msg, motor_from_msg, motor_to_msg
from regard.transport.ros_types import RosTypes, ros_types
from regard.types import (
    JOINTS,
    Emotion,
    GazeAngles,
    GroundTruth,
    HeadPose,
    MotorFrame,
    PersonObservation,
    Skeleton,
)

FRAME = "regard_msgs/msg/ObservationFrame"
MOTOR = "regard_msgs/msg/MotorFrame"
SETTINGS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def types() -> RosTypes:
    return ros_types()


floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
text = st.text(max_size=12)
stamps = st.integers(min_value=0, max_value=2**31 * 10**9 - 1)


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _key(o: PersonObservation) -> tuple[Any, ...]:
    """Everything of an observation, floats by their bits (NaN equals NaN)."""
    return (
        _bits(o.t),
        o.person_id,
        None if o.skeleton is None else o.skeleton.positions.tobytes(),
        None
        if o.head_pose is None
        else tuple(map(_bits, (o.head_pose.yaw, o.head_pose.pitch, o.head_pose.roll))),
        None if o.gaze is None else tuple(map(_bits, (o.gaze.yaw, o.gaze.pitch))),
        o.actions,
        o.emotion,
        o.utterance,
        o.truth,
    )


@st.composite
def observations(draw: st.DrawFn) -> PersonObservation:
    skeleton = None
    if draw(st.booleans()):
        values = draw(st.lists(floats, min_size=len(JOINTS) * 3, max_size=len(JOINTS) * 3))
        skeleton = Skeleton(np.array(values).reshape(len(JOINTS), 3))
    truth = None
    if draw(st.booleans()):
        truth = GroundTruth(draw(st.booleans()), draw(st.none() | text))
    return PersonObservation(
        t=draw(floats),
        person_id=draw(text),
        skeleton=skeleton,
        head_pose=draw(st.none() | st.builds(HeadPose, floats, floats, floats)),
        gaze=draw(st.none() | st.builds(GazeAngles, floats, floats)),
        actions=frozenset(draw(st.lists(text, max_size=3))),
        emotion=draw(st.none() | st.sampled_from(list(Emotion))),
        utterance=draw(st.none() | text),
        truth=truth,
    )


@st.composite
def raw_observations(draw: st.DrawFn, types: RosTypes) -> Any:
    """A ``PersonObservation`` message as any ROS publisher could write it (flags and
    payloads that disagree, odd skeleton lengths, unknown emotions included)."""
    n = draw(st.sampled_from([0, len(JOINTS) * 3, 3]))
    return types.new(
        "regard_msgs/msg/PersonObservation",
        t=draw(floats),
        person_id=draw(text),
        has_skeleton=draw(st.booleans()),
        skeleton=np.array(draw(st.lists(floats, min_size=n, max_size=n)), dtype=np.float64),
        has_head_pose=draw(st.booleans()),
        head_yaw=draw(floats),
        head_pitch=draw(floats),
        head_roll=draw(floats),
        has_gaze=draw(st.booleans()),
        gaze_yaw=draw(floats),
        gaze_pitch=draw(floats),
        actions=draw(st.lists(text, max_size=3)),
        emotion=draw(st.sampled_from(["", "happy", "neutral", "bored"])),
        has_utterance=draw(st.booleans()),
        utterance=draw(text),
        has_truth=draw(st.booleans()),
        truth_engaged=draw(st.booleans()),
        has_truth_intention=draw(st.booleans()),
        truth_intention=draw(text),
    )


@pytest.mark.slow
@SETTINGS
@given(t=floats, people=st.lists(observations(), max_size=4), stamp=stamps, frame_id=text)
def test_frame_encoding_is_rosbags_byte_for_byte(
    types: RosTypes, t: float, people: list[PersonObservation], stamp: int, frame_id: str
) -> None:
    message = frame_to_msg(types, t, people, stamp)
    message.header.frame_id = frame_id
    assert fastcdr.encode_frame(t, people, stamp, frame_id) == types.serialize(message, FRAME)


@pytest.mark.slow
@SETTINGS
@given(t=floats, people=st.lists(observations(), max_size=4), stamp=stamps)
def test_frame_decoding_gives_what_rosbags_gives(
    types: RosTypes, t: float, people: list[PersonObservation], stamp: int
) -> None:
    data = types.serialize(frame_to_msg(types, t, people, stamp), FRAME)
    fast_t, fast_people = fastcdr.decode_frame(data)
    ref_t, ref_people = frame_from_msg(types.deserialize(data, FRAME))
    assert _bits(fast_t) == _bits(ref_t) == _bits(t)
    assert [_key(o) for o in fast_people] == [_key(o) for o in ref_people]
    assert [_key(o) for o in fast_people] == [_key(o) for o in people]


@pytest.mark.slow
@SETTINGS
@given(data=st.data(), stamp=stamps)
def test_any_publishers_frame_decodes_as_with_rosbags(
    types: RosTypes, data: st.DataObject, stamp: int
) -> None:
    people = data.draw(st.lists(raw_observations(types), max_size=3))
    message = types.new(
        FRAME, header=types.header(stamp, "cam"), t=data.draw(floats), observations=people
    )
    raw = types.serialize(message, FRAME)
    try:
        expected: Any = frame_from_msg(types.deserialize(raw, FRAME))
    except (RegardError, ValueError):
        with pytest.raises(TransportError):
            fastcdr.decode_frame(raw)
        return
    got = fastcdr.decode_frame(raw)
    assert _bits(got[0]) == _bits(expected[0])
    assert [_key(o) for o in got[1]] == [_key(o) for o in expected[1]]


@st.composite
def motor_frames(draw: st.DrawFn) -> MotorFrame:
    names = draw(st.lists(text, max_size=20, unique=True))
    return MotorFrame(draw(floats), {n: draw(floats) for n in names})


@pytest.mark.slow
@SETTINGS
@given(frame=motor_frames(), stamp=stamps)
def test_motor_frames_both_ways(types: RosTypes, frame: MotorFrame, stamp: int) -> None:
    reference = types.serialize(motor_to_msg(types, frame, stamp), MOTOR)
    assert fastcdr.encode_motor(frame, stamp) == reference
    fast = fastcdr.decode_motor(reference)
    ref = motor_from_msg(types.deserialize(reference, MOTOR))
    assert _bits(fast.t) == _bits(ref.t)
    assert list(fast.positions) == list(ref.positions) == list(frame.positions)
    assert [_bits(v) for v in fast.positions.values()] == [_bits(v) for v in ref.positions.values()]


def _frame_bytes(types: RosTypes) -> bytes:
    skeleton = Skeleton(np.arange(len(JOINTS) * 3, dtype=float).reshape(len(JOINTS), 3))
    person = PersonObservation(
        0.5, "p0", skeleton=skeleton, head_pose=HeadPose(0.1, 0.2, 0.3), actions=frozenset({"wave"})
    )
    return types.serialize(frame_to_msg(types, 0.5, [person, person], 7), FRAME)


def test_every_truncation_is_refused(types: RosTypes) -> None:
    data = _frame_bytes(types)
    for end in range(4, len(data)):
        with pytest.raises(TransportError):
            fastcdr.decode_frame(data[:end])
    motor = fastcdr.encode_motor(MotorFrame(1.0, {"HeadYaw": 0.1, "HeadPitch": -0.2}), 7)
    for end in range(4, len(motor)):
        with pytest.raises(TransportError):
            fastcdr.decode_motor(motor[:end])


def test_big_endian_is_left_to_rosbags(types: RosTypes) -> None:
    data = bytearray(_frame_bytes(types))
    data[1] = 0  # 00 00: big-endian CDR
    with pytest.raises(TransportError, match="not little-endian CDR"):
        fastcdr.decode_frame(bytes(data))


def test_a_stamp_beyond_ros_time_is_an_error() -> None:
    with pytest.raises(TransportError, match="does not fit ROS time"):
        fastcdr.encode_frame(0.0, [], 2**31 * 10**9)


def test_a_sequence_longer_than_the_message_is_refused(types: RosTypes) -> None:
    data = bytearray(_frame_bytes(types))
    # the observations' count sits right after the header and t: claim a billion people
    pos = 4 + 8 + 4 + len("camera") + 1
    pos += (4 - pos) & 7
    data[pos + 8 : pos + 12] = struct.pack("<I", 10**9)
    with pytest.raises(TransportError, match="overruns the message"):
        fastcdr.decode_frame(bytes(data))
    assert math.isfinite(fastcdr.decode_frame(_frame_bytes(types))[0])


@pytest.mark.slow
@SETTINGS
@given(
    body=st.binary(max_size=400),
    flips=st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), max_size=6),
)
def test_any_bytes_decode_or_raise_a_transport_error(
    types: RosTypes, body: bytes, flips: list[tuple[int, int]]
) -> None:
    """Whatever arrives (noise, or a real frame with bytes changed), the decoder answers with
    values or a TransportError, never another exception."""
    damaged = bytearray(_frame_bytes(types))
    for where, value in flips:
        damaged[where % len(damaged)] = value
    for data in (b"\x00\x01\x00\x00" + body, bytes(damaged)):
        for decode in (fastcdr.decode_frame, fastcdr.decode_motor):
            with contextlib.suppress(TransportError):
                decode(data)


@pytest.mark.slow
@SETTINGS
@given(data=st.data())
def test_a_stream_decoder_gives_what_rosbags_gives_frame_after_frame(
    types: RosTypes, data: st.DataObject
) -> None:
    """The decoder that remembers each person's last tail bytes decodes a stream of frames (the
    same few ids, tails that change or repeat) exactly as rosbags does, frame by frame."""
    decoder = fastcdr.FrameDecoder()
    for _ in range(data.draw(st.integers(1, 5))):
        people = data.draw(st.lists(raw_observations(types), max_size=3))
        for person in people:
            person.person_id = data.draw(st.sampled_from(["a", "b"]))
            if data.draw(st.booleans()):  # a frequent tail, to be remembered
                person.actions, person.emotion, person.has_utterance = ["wave"], "happy", False
                person.has_truth = False
        message = types.new(FRAME, header=types.header(0, "cam"), t=0.0, observations=people)
        raw = types.serialize(message, FRAME)
        try:
            expected: Any = frame_from_msg(types.deserialize(raw, FRAME))
        except (RegardError, ValueError):
            with pytest.raises(TransportError):
                decoder(raw)
            continue
        got = decoder(raw)
        assert [_key(o) for o in got[1]] == [_key(o) for o in expected[1]]
