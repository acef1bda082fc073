"""CDR for the hot messages, straight from regard's types to bytes and back.

Camera frames of people (``regard_msgs/msg/ObservationFrame``, 30 fps with 10 people and more)
and motor frames (``regard_msgs/msg/MotorFrame``, 100 Hz) cross a process on every tick. The
general path builds rosbags message objects (:mod:`regard.transport.codecs`) and lets rosbags'
typestore serialise them; that costs a large part of the latency a Zenoh hop adds. This module
writes and reads the same bytes directly with precompiled :mod:`struct` layouts and NumPy for
the skeletons, without intermediate message objects, and caches the parts of a person's
encoding that do not change from frame to frame (id, actions, emotion: bytes that, by the
layout's alignment, never depend on where the person sits in the frame).

The output is byte-identical to ``RosTypes.serialize(frame_to_msg(...))`` (little-endian CDR,
XCDR1 as ROS 2 writes it: the 4-byte encapsulation header ``00 01 00 00``, then each primitive
aligned to its size relative to the end of that header, strings as a ``uint32`` length
including the terminating NUL, sequences as a ``uint32`` count with their elements aligned
only when there are any, as rosbags does), and decoding gives the values
``frame_from_msg(RosTypes.deserialize(...))`` gives; a property test checks both against
rosbags on random messages. rosbags stays the reference and the general path: every other
type, and big-endian data, which :func:`decode_frame` and :func:`decode_motor` refuse and the
session's remote source hands to rosbags.

Written here because the CDR libraries on PyPI (rosbags, pycdr2, cyclonedds' ``IdlStruct``)
all go through message objects of their own, which is the cost to avoid. Not a general CDR
library: each function knows one ``.msg`` layout of ``regard/data``; change the definition and
the tests against rosbags fail until this module follows.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np

from regard.errors import RegardError
from regard.transport.base import TransportError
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

__all__ = [
    "FRAME_ID_BASE",
    "FRAME_ID_CAMERA",
    "FrameDecoder",
    "decode_frame",
    "decode_motor",
    "encode_frame",
    "encode_motor",
    "is_little_endian",
]

FRAME_ID_CAMERA = "camera"
"""The header ``frame_id`` of observation frames (as :func:`regard.transport.codecs.
frame_to_msg` writes it)."""

FRAME_ID_BASE = "base_link"
"""The header ``frame_id`` of motor frames."""

_LE_HEADER = b"\x00\x01\x00\x00"
_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_F64 = struct.Struct("<d")
_F64x2 = struct.Struct("<2d")
_F64x3 = struct.Struct("<3d")
_BOOL = struct.Struct("<?")
_BOOLx3 = struct.Struct("<3?")
_ZEROS = b"\x00" * 8
_N_SKELETON = len(JOINTS) * 3
_NAN = math.nan


def is_little_endian(data: bytes | bytearray | memoryview) -> bool:
    """Whether ``data`` starts with the little-endian CDR encapsulation header."""
    return bytes(data[:4]) == _LE_HEADER


# ------------------------------------------------------------------------------ encoding
#
# ``buf`` holds the encapsulation header, so the CDR position is ``len(buf) - 4`` and the
# padding before an ``a``-aligned field is ``(4 - len(buf)) & (a - 1)``.


def _string(buf: bytearray, text: str) -> None:
    buf += _ZEROS[: (4 - len(buf)) & 3]
    raw = text.encode()
    buf += _U32.pack(len(raw) + 1)
    buf += raw
    buf += b"\x00"


def _header(buf: bytearray, stamp_ns: int, frame_id: str) -> None:
    try:
        buf += _STAMP.pack(int(stamp_ns // 1_000_000_000), int(stamp_ns % 1_000_000_000))
    except struct.error as exc:
        raise TransportError(f"header stamp {stamp_ns} ns does not fit ROS time: {exc}") from None
    _string(buf, frame_id)


def _segment(build: Callable[[bytearray], None]) -> bytes:
    """The bytes ``build`` writes from an 8-aligned position (the alignment they were cached
    at)."""
    buf = bytearray(_LE_HEADER)
    build(buf)
    return bytes(buf[4:])


# An observation starts 8-aligned (its first field is a float64), its skeleton's values are
# 8-aligned and 576 bytes long, and its gaze ends 8-aligned; so the bytes from ``person_id`` to
# the skeleton's values, and from ``actions`` to the end, depend on their values only, never on
# where the observation sits, and are cached (people keep their ids, actions and emotions from
# frame to frame). Between the two, the head pose and gaze take one packed layout per possible
# alignment.
_MIDDLE = {
    0: struct.Struct("<?7x3d?7x2d"),  # has_head_pose at an 8-aligned position
    4: struct.Struct("<?3x3d?7x2d"),  # ... at 4 mod 8 (no skeleton values before it)
}


@lru_cache(maxsize=4096)
def _prefix(person_id: str, has_skeleton: bool) -> tuple[bytes, struct.Struct]:
    """``person_id`` to the skeleton's values, and the layout of the head pose and gaze."""

    def build(buf: bytearray) -> None:
        _string(buf, person_id)
        buf += _BOOL.pack(has_skeleton)
        buf += _ZEROS[: (4 - len(buf)) & 3]
        buf += _U32.pack(_N_SKELETON if has_skeleton else 0)
        if has_skeleton:
            buf += _ZEROS[: (4 - len(buf)) & 7]

    segment = _segment(build)
    return segment, _MIDDLE[len(segment) % 8]


@lru_cache(maxsize=4096)
def _tail(
    actions: frozenset[str],
    emotion: Emotion | None,
    utterance: str | None,
    truth: GroundTruth | None,
) -> bytes:
    """``actions`` to the end of an observation."""

    def build(buf: bytearray) -> None:
        ordered = sorted(actions)
        buf += _U32.pack(len(ordered))
        for action in ordered:
            _string(buf, action)
        _string(buf, "" if emotion is None else emotion.value)
        buf += _BOOL.pack(utterance is not None)
        _string(buf, utterance or "")
        buf += _BOOLx3.pack(
            truth is not None,
            bool(truth and truth.engaged),
            truth is not None and truth.intention is not None,
        )
        _string(buf, (truth.intention or "") if truth is not None else "")

    return _segment(build)


def _observation(buf: bytearray, o: PersonObservation) -> None:
    buf += _ZEROS[: (4 - len(buf)) & 7]
    buf += _F64.pack(float(o.t))
    skeleton = o.skeleton
    prefix, middle = _prefix(o.person_id, skeleton is not None)
    buf += prefix
    if skeleton is not None:
        buf += np.ascontiguousarray(skeleton.positions, dtype="<f8").tobytes()
    head, gaze = o.head_pose, o.gaze
    buf += middle.pack(
        head is not None,
        *((_NAN, _NAN, _NAN) if head is None else (head.yaw, head.pitch, head.roll)),
        gaze is not None,
        *((_NAN, _NAN) if gaze is None else (gaze.yaw, gaze.pitch)),
    )
    buf += _tail(frozenset(o.actions), o.emotion, o.utterance, o.truth)


def encode_frame(
    t: float,
    observations: Sequence[PersonObservation],
    stamp_ns: int,
    frame_id: str = FRAME_ID_CAMERA,
) -> bytes:
    """The CDR bytes of the ``regard_msgs/msg/ObservationFrame`` of everyone seen at ``t``.

    Parameters
    ----------
    t
        The frame's time, s (publisher's session clock).
    observations
        Everyone in the frame.
    stamp_ns
        Header stamp, ns since the Unix epoch.
    frame_id
        Header frame.

    Raises
    ------
    TransportError
        If the stamp does not fit ROS time.
    """
    buf = bytearray(_LE_HEADER)
    _header(buf, stamp_ns, frame_id)
    buf += _ZEROS[: (4 - len(buf)) & 7]
    buf += _F64.pack(float(t))
    buf += _U32.pack(len(observations))
    for o in observations:
        _observation(buf, o)
    return bytes(buf)


def encode_motor(frame: MotorFrame, stamp_ns: int, frame_id: str = FRAME_ID_BASE) -> bytes:
    """The CDR bytes of the ``regard_msgs/msg/MotorFrame`` of ``frame`` (DOFs in its order)."""
    buf = bytearray(_LE_HEADER)
    _header(buf, stamp_ns, frame_id)
    buf += _ZEROS[: (4 - len(buf)) & 7]
    buf += _F64.pack(float(frame.t))
    names = list(frame.positions)
    buf += _U32.pack(len(names))
    for name in names:
        _string(buf, name)
    buf += _ZEROS[: (4 - len(buf)) & 3]
    buf += _U32.pack(len(names))
    if names:
        buf += _ZEROS[: (4 - len(buf)) & 7]
        buf += struct.pack(f"<{len(names)}d", *(float(frame.positions[n]) for n in names))
    return bytes(buf)


# ------------------------------------------------------------------------------ decoding


_U32_AT = _U32.unpack_from
_F64_AT = _F64.unpack_from
_F64x2_AT = _F64x2.unpack_from
_F64x3_AT = _F64x3.unpack_from
_BOOLx3_AT = _BOOLx3.unpack_from


def _truncated(pos: int) -> TransportError:
    return TransportError(f"truncated CDR at byte {pos - 4} (after the header)")


def _read_string(data: bytes, pos: int, end: int) -> tuple[str, int]:
    """The string at ``pos`` (aligned here) and the position after it."""
    pos += (4 - pos) & 3
    if pos + 4 > end:
        raise _truncated(pos)
    (n,) = _U32_AT(data, pos)
    pos += 4
    if n == 0 or pos + n > end:
        raise TransportError(f"CDR string of length {n} at byte {pos - 8} is not valid")
    try:
        return data[pos : pos + n - 1].decode(), pos + n
    except UnicodeDecodeError as exc:
        raise TransportError(f"CDR string is not UTF-8: {exc}") from None


def _read_count(data: bytes, pos: int, end: int, item_bytes: int) -> tuple[int, int]:
    pos += (4 - pos) & 3
    if pos + 4 > end:
        raise _truncated(pos)
    (n,) = _U32_AT(data, pos)
    pos += 4
    if n * item_bytes > end - pos:
        raise TransportError(f"CDR sequence of {n} items at byte {pos - 8} overruns the message")
    return n, pos


def _read_header(data: bytes, end: int) -> int:
    if end < 12:
        raise _truncated(end)
    _, pos = _read_string(data, 12, end)
    return pos


_MEMO_SIZE = 1024
"""People whose last tail a :class:`FrameDecoder` remembers (all forgotten beyond)."""

_Tail = tuple[frozenset[str], Emotion | None, str | None, GroundTruth | None]


def _read_tail(
    data: bytes, pos: int, end: int, person_id: str
) -> tuple[frozenset[str], Emotion | None, str | None, GroundTruth | None, int]:
    """``actions`` to the end of an observation, and the position after it."""
    n, pos = _read_count(data, pos, end, 5)
    actions = []
    for _ in range(n):
        action, pos = _read_string(data, pos, end)
        actions.append(action)
    emotion, pos = _read_string(data, pos, end)
    if pos + 1 > end:
        raise _truncated(pos)
    has_utterance = data[pos] != 0
    utterance, pos = _read_string(data, pos + 1, end)
    if pos + 3 > end:
        raise _truncated(pos)
    has_truth, engaged, has_intention = _BOOLx3_AT(data, pos)
    intention, pos = _read_string(data, pos + 3, end)
    try:
        feeling = Emotion(emotion) if emotion else None
    except ValueError:
        raise TransportError(f"unknown emotion {emotion!r} of {person_id!r}") from None
    truth = GroundTruth(bool(engaged), intention if has_intention else None) if has_truth else None
    return frozenset(actions), feeling, utterance if has_utterance else None, truth, pos


def _read_observation(
    data: bytes, pos: int, end: int, tails: dict[str, tuple[bytes, _Tail]] | None
) -> tuple[PersonObservation, int]:
    # every fixed-size run is bounds-checked once; strings and sequences check themselves
    pos += (4 - pos) & 7
    if pos + 8 > end:
        raise _truncated(pos)
    (t,) = _F64_AT(data, pos)
    person_id, pos = _read_string(data, pos + 8, end)
    if pos + 1 > end:
        raise _truncated(pos)
    has_skeleton = data[pos] != 0
    n, pos = _read_count(data, pos + 1, end, 8)
    skeleton = None
    if n:
        pos += (4 - pos) & 7
        if pos + 8 * n > end:
            raise _truncated(pos)
        if has_skeleton:
            if n != _N_SKELETON:
                raise TransportError(f"a skeleton has {n} values, expected {_N_SKELETON}")
            values = np.frombuffer(data, dtype="<f8", count=n, offset=pos)
            skeleton = Skeleton(values.reshape(len(JOINTS), 3))
        pos += 8 * n
    elif has_skeleton:
        raise TransportError(f"a skeleton has 0 values, expected {_N_SKELETON}")
    if pos + 1 > end:
        raise _truncated(pos)
    has_head = data[pos] != 0
    pos += 1
    pos += (4 - pos) & 7
    if pos + 24 > end:
        raise _truncated(pos)
    head = _F64x3_AT(data, pos)
    pos += 24
    has_gaze = data[pos] != 0 if pos < end else False
    pos += 1
    pos += (4 - pos) & 7
    if pos + 16 > end:
        raise _truncated(pos)
    gaze = _F64x2_AT(data, pos)
    pos += 16
    # the tail (actions .. truth) starts 8-aligned: bytes seen before decode as they did
    known = tails.get(person_id) if tails is not None else None
    if known is not None and data.startswith(known[0], pos):
        actions, feeling, utterance, truth = known[1]
        pos += len(known[0])
    else:
        start = pos
        actions, feeling, utterance, truth, pos = _read_tail(data, pos, end, person_id)
        if tails is not None:
            if len(tails) >= _MEMO_SIZE:
                tails.clear()
            tails[person_id] = (data[start:pos], (actions, feeling, utterance, truth))
    observation = PersonObservation(
        t=t,
        person_id=person_id,
        skeleton=skeleton,
        head_pose=HeadPose(*head) if has_head else None,
        gaze=GazeAngles(*gaze) if has_gaze else None,
        actions=actions,
        emotion=feeling,
        utterance=utterance,
        truth=truth,
    )
    return observation, pos


def _decode_frame(
    data: bytes, tails: dict[str, tuple[bytes, _Tail]] | None
) -> tuple[float, tuple[PersonObservation, ...]]:
    if not is_little_endian(data):
        raise TransportError("not little-endian CDR (header 00 01 00 00)")
    data = bytes(data)
    end = len(data)
    try:
        pos = _read_header(data, end)
        pos += (4 - pos) & 7
        if pos + 8 > end:
            raise _truncated(pos)
        (t,) = _F64_AT(data, pos)
        n, pos = _read_count(data, pos + 8, end, 8)
        people = []
        for _ in range(n):
            person, pos = _read_observation(data, pos, end, tails)
            people.append(person)
    except TransportError:
        raise
    except (ValueError, TypeError, RegardError) as exc:  # a value regard's types refuse
        raise TransportError(f"bad ObservationFrame: {exc}") from exc
    return float(t), tuple(people)


def decode_frame(data: bytes) -> tuple[float, tuple[PersonObservation, ...]]:
    """The time (s) and observations of an ``ObservationFrame`` in little-endian CDR.

    Raises
    ------
    TransportError
        If ``data`` is not one (big-endian data included: decode that with rosbags).
    """
    return _decode_frame(data, None)


class FrameDecoder:
    """:func:`decode_frame` for a stream of frames: each person's actions, emotion, utterance
    and ground truth are decoded once while their bytes stay the same from frame to frame
    (they usually do), and taken from memory after that. Give each stream its own decoder;
    not thread-safe."""

    def __init__(self) -> None:
        self._tails: dict[str, tuple[bytes, _Tail]] = {}

    def __call__(self, data: bytes) -> tuple[float, tuple[PersonObservation, ...]]:
        """The time (s) and observations of a frame (see :func:`decode_frame`)."""
        return _decode_frame(data, self._tails)


def decode_motor(data: bytes) -> MotorFrame:
    """The :class:`~regard.types.MotorFrame` of a ``MotorFrame`` in little-endian CDR.

    Raises
    ------
    TransportError
        If ``data`` is not one, or its names and positions differ in number.
    """
    if not is_little_endian(data):
        raise TransportError("not little-endian CDR (header 00 01 00 00)")
    data = bytes(data)
    end = len(data)
    pos = _read_header(data, end)
    pos += (4 - pos) & 7
    if pos + 8 > end:
        raise _truncated(pos)
    (t,) = _F64_AT(data, pos)
    n, pos = _read_count(data, pos + 8, end, 5)
    names = []
    for _ in range(n):
        name, pos = _read_string(data, pos, end)
        names.append(name)
    count, pos = _read_count(data, pos, end, 8)
    if count != n:
        raise TransportError(f"a MotorFrame has {n} names and {count} positions")
    if n:
        pos += (4 - pos) & 7
    if pos + 8 * n > end:
        raise _truncated(pos)
    values = struct.unpack_from(f"<{n}d", data, pos)
    return MotorFrame(float(t), dict(zip(names, values, strict=True)))
