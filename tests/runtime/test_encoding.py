"""JSON encoding of regard's messages and the JSON Schemas of their channels."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from regard.runtime.encoding import json_schema, schema_name, to_json
from regard.types import (
    BehaviorLevels,
    Emotion,
    GazeAngles,
    GazeSample,
    MotorFrame,
    PersonObservation,
    Skeleton,
)


def test_observation_round_trips_through_json() -> None:
    skeleton = Skeleton.from_joints({"nose": (1.0, 0.0, 1.5)})
    obs = PersonObservation(
        t=1.5,
        person_id="p1",
        skeleton=skeleton,
        gaze=GazeAngles(0.1, -0.2),
        actions=frozenset({"wave", "applauding"}),
        emotion=Emotion.HAPPY,
    )
    data = json.loads(json.dumps(to_json(obs), allow_nan=False))
    assert data["actions"] == ["applauding", "wave"]
    assert data["emotion"] == "happy"
    assert data["gaze"] == {"yaw": 0.1, "pitch": -0.2}
    assert data["skeleton"]["positions"][0] == [1.0, 0.0, 1.5]
    assert data["skeleton"]["positions"][1] == [None, None, None]  # NaN joint


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        pytest.param(math.nan, None, id="nan"),
        pytest.param(math.inf, None, id="inf"),
        pytest.param(np.float32(0.5), 0.5, id="numpy-scalar"),
        pytest.param(
            MotorFrame(0.1, {"head_yaw": 0.2}),
            {"t": 0.1, "positions": {"head_yaw": 0.2}},
            id="frame",
        ),
        pytest.param((1, 2), [1, 2], id="tuple"),
    ],
)
def test_to_json_values(value: object, expected: object) -> None:
    assert to_json(value) == expected


def test_unknown_types_are_refused() -> None:
    with pytest.raises(TypeError, match="cannot record a object as JSON"):
        to_json(object())


def test_schema_documents_each_field() -> None:
    schema = json_schema(GazeSample)
    assert schema["title"] == "GazeSample"
    assert schema["type"] == "object"
    props = schema["properties"]
    assert props["t"] == {"type": ["number", "null"]}
    assert props["aoi"] == {"anyOf": [{"type": "string"}, {"type": "null"}]}
    assert props["valid"] == {"type": "boolean"}
    assert set(schema["required"]) == {
        "t",
        "person_id",
        "yaw",
        "pitch",
        "aoi",
        "confidence",
        "valid",
    }
    obs = json_schema(PersonObservation)["properties"]
    assert obs["emotion"]["anyOf"][0]["enum"][0] == "angry"
    assert obs["actions"] == {"type": "array", "items": {"type": "string"}}
    assert json_schema(BehaviorLevels)["properties"]["head"] == {"type": "integer"}


def test_plain_data_has_a_plain_schema() -> None:
    assert schema_name({"a": 1}) == "json"
    assert schema_name(BehaviorLevels()) == "regard.types.BehaviorLevels"
    assert json_schema({"a": 1})["title"] == "json"
