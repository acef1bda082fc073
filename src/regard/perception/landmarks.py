"""MediaPipe landmark lists as numpy arrays, read in one pass.

MediaPipe's solutions return landmarks as protobuf messages (``NormalizedLandmarkList``,
``LandmarkList``). Reading the 478 points of one face mesh through the protobuf API, point by
point and field by field in Python, costs 0.15-0.4 ms on a laptop CPU: a tenth of the face-mesh
model's own run, paid per face per frame. The messages' wire format is simple and fixed: each
landmark is a length-delimited sub-message (field 1, tag byte ``0x0a``, a one-byte length) of
``float`` fields written in field order, ``x`` = 1 (tag ``0x0d``), ``y`` = 2 (``0x15``),
``z`` = 3 (``0x1d``), ``visibility`` = 4 (``0x25``), ``presence`` = 5 (``0x2d``), each a tag
byte and four little-endian bytes. :func:`landmarks_array` serialises the message once (in
C++), checks every tag and length byte of that layout with numpy, and views the floats in
place; a message laid out any other way (a field left unset, another order) is read point by
point, with the same result.

No library does this: protobuf's own ``json_format`` and ``MessageToDict`` are slower than the
point-by-point loop, and MediaPipe's Python API exposes no array view of its landmark packets.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["FIELDS", "landmarks_array"]

FloatArray = npt.NDArray[np.float64]

FIELDS: tuple[str, ...] = ("x", "y", "z", "visibility", "presence")
"""The landmark fields in protobuf field-number order (field ``k`` is ``FIELDS[k - 1]``)."""

_TAGS = np.array([((k + 1) << 3) | 5 for k in range(len(FIELDS))], dtype=np.uint8)
"""The tag byte of each float field (wire type 5, 32-bit)."""


def _slow(points: Any, fields: Sequence[str]) -> FloatArray:
    return np.array([[getattr(p, f) for f in fields] for p in points], dtype=np.float64).reshape(
        -1, len(fields)
    )


def landmarks_array(message: Any, fields: Sequence[str] = ("x", "y", "z")) -> FloatArray:
    """The landmarks of a MediaPipe landmark list as an ``(n, len(fields))`` float64 array.

    Parameters
    ----------
    message
        A ``NormalizedLandmarkList`` or ``LandmarkList`` (anything with a repeated
        ``landmark`` field of such points and ``SerializeToString``).
    fields
        Which fields, in the column order wanted (names of :data:`FIELDS`).

    Returns
    -------
    numpy.ndarray
        One row per landmark, in the message's order (normalised image coordinates for a
        ``NormalizedLandmarkList``, metres for a world ``LandmarkList``).
    """
    columns = [FIELDS.index(f) for f in fields]
    points = message.landmark
    n = len(points)
    if n == 0:
        return np.empty((0, len(columns)), dtype=np.float64)
    raw = message.SerializeToString()
    size, rest = divmod(len(raw), n)
    count, odd = divmod(size - 2, 5)
    if rest or odd or not 1 <= count <= len(FIELDS) or max(columns) >= count:
        return _slow(points, fields)
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(n, size)
    body = rows[:, 2:].reshape(n, count, 5)
    if not (
        (rows[:, 0] == 0x0A).all()
        and (rows[:, 1] == size - 2).all()
        and (body[:, :, 0] == _TAGS[:count]).all()
    ):
        return _slow(points, fields)
    values = np.ascontiguousarray(body[:, :, 1:]).view("<f4").reshape(n, count)
    return values[:, columns].astype(np.float64)
