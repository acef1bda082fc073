"""The console's view of a session: plain JSON-ready dictionaries built from the bus's messages.

Every function here takes messages in their JSON form (:func:`regard.runtime.encoding.to_json`,
the same form the recorder writes), so a live session and a recording are shown by the same
code. They are pure: one set of messages in, one view out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from regard.types import JOINTS

__all__ = ["PLACING_JOINTS", "person_position", "scene_view"]

Json = dict[str, Any]

_HEAD_JOINTS = tuple(JOINTS.index(name) for name in ("nose", "left_eye", "right_eye"))
_BODY_JOINTS = tuple(
    JOINTS.index(name) for name in ("neck", "left_shoulder", "right_shoulder") if name in JOINTS
)
PLACING_JOINTS = _HEAD_JOINTS + _BODY_JOINTS
"""The skeleton rows :func:`person_position` reads."""


def _finite_point(point: object) -> tuple[float, float, float] | None:
    if not isinstance(point, Sequence) or len(point) != 3:
        return None
    if not all(isinstance(c, int | float) and math.isfinite(c) for c in point):
        return None
    x, y, z = point
    return float(x), float(y), float(z)


def person_position(observation: Mapping[str, Any]) -> tuple[float, float, float] | None:
    """Where a person is in the robot frame (x forward, y left, z up; m): the mean of their
    head joints, else of their neck and shoulders; ``None`` without a skeleton.

    Examples
    --------
    >>> from regard.types import JOINTS
    >>> joints = [None] * len(JOINTS)
    >>> joints[JOINTS.index("nose")] = [2.0, 0.5, 1.6]
    >>> person_position({"skeleton": {"positions": joints}})
    (2.0, 0.5, 1.6)
    """
    skeleton = observation.get("skeleton")
    if not isinstance(skeleton, Mapping):
        return None
    positions = skeleton.get("positions")
    if not isinstance(positions, Sequence):
        return None
    for group in (_HEAD_JOINTS, _BODY_JOINTS):
        points = [
            p
            for i in group
            if i < len(positions) and (p := _finite_point(positions[i])) is not None
        ]
        if points:
            n = len(points)
            return (
                sum(p[0] for p in points) / n,
                sum(p[1] for p in points) / n,
                sum(p[2] for p in points) / n,
            )
    return None


def _by_person(snapshot: Mapping[str, Any] | None) -> dict[str, Json]:
    if not isinstance(snapshot, Mapping):
        return {}
    people = snapshot.get("people")
    if not isinstance(people, Sequence):
        return {}
    return {
        str(p["person_id"]): dict(p) for p in people if isinstance(p, Mapping) and "person_id" in p
    }


def _number(value: object) -> float | None:
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None


def scene_view(
    observations: Mapping[str, Any] | None,
    attention: Mapping[str, Any] | None = None,
    engagement: Mapping[str, Any] | None = None,
    intention: Mapping[str, Any] | None = None,
    comfort: Mapping[str, Any] | None = None,
    selection: Mapping[str, Any] | None = None,
    naturalness: Mapping[str, float] | None = None,
) -> list[Json]:
    """Everyone in view, one dictionary per person, ordered by id.

    Each has ``id``, ``x``, ``y`` (m, robot frame; ``None`` without a skeleton), ``distance``
    (m), ``phi`` and ``theta`` (001's curiosity score and habituation), ``engaged`` and
    ``p_engaged`` (002's engagement HMM), ``intention`` (002 Table 3), ``comfort`` and
    ``comfort_index`` (002 §3.3.1's stage and E), ``naturalness`` (N* of their last turn) and
    ``of_interest`` (the selection machine's person of interest). Arguments are the latest
    messages of ``/observations``, ``/attention``, ``/engagement``, ``/intention``,
    ``/comfort`` and ``/selection`` in JSON form; any may be ``None``.

    Examples
    --------
    >>> view = scene_view({"observations": [{"person_id": "t1"}]},
    ...                   attention={"people": [{"person_id": "t1", "phi": 0.4, "theta": 1.0,
    ...                                          "distance_m": 2.0}]})
    >>> view[0]["id"], view[0]["phi"], view[0]["distance"]
    ('t1', 0.4, 2.0)
    """
    frame = observations.get("observations") if isinstance(observations, Mapping) else None
    seen: dict[str, Json] = {}
    for observation in frame if isinstance(frame, Sequence) else ():
        if isinstance(observation, Mapping) and "person_id" in observation:
            seen[str(observation["person_id"])] = dict(observation)
    scores = _by_person(attention)
    engaged = _by_person(engagement)
    intentions = _by_person(intention)
    comforts = _by_person(comfort)
    interest = selection.get("person_of_interest") if isinstance(selection, Mapping) else None
    view: list[Json] = []
    for person_id in sorted(set(seen) | {p for p, s in scores.items() if s.get("present")}):
        position = person_position(seen.get(person_id, {}))
        score = scores.get(person_id, {})
        distance = _number(score.get("distance_m"))
        if distance is None and position is not None:
            distance = math.hypot(position[0], position[1])
        reading = comforts.get(person_id, {}).get("reading")
        reading = reading if isinstance(reading, Mapping) else {}
        view.append(
            {
                "id": person_id,
                "x": None if position is None else position[0],
                "y": None if position is None else position[1],
                "distance": distance,
                "phi": _number(score.get("phi")),
                "theta": _number(score.get("theta")),
                "engaged": engaged.get(person_id, {}).get("state") == "engaged",
                "p_engaged": _number(engaged.get(person_id, {}).get("p_engaged")),
                "intention": intentions.get(person_id, {}).get("state"),
                "comfort": reading.get("stage"),
                "comfort_index": _number(reading.get("index")),
                "naturalness": None if naturalness is None else naturalness.get(person_id),
                "of_interest": person_id == interest,
            }
        )
    return view
