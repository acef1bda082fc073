"""A session's streams on a transport: the remote source and the bridge (in-process)."""

from __future__ import annotations

import pytest

pytest.importorskip("rosbags")

from regard.engagement.detection import EngagementState, PersonEngagement
from regard.runtime.bus import Bus
from regard.runtime.messages import EngagementSnapshot, HealthEvent, ObservationFrame
from regard.runtime.remote import Bridge, RemoteSource
from regard.transport.base import Sample
from regard.transport.inproc import InProcessTransport
from regard.transport.publish import ObservationPublisher, publish_observations
from regard.transport.ros_types import ros_types
from regard.types import (
    BehaviorLevels,
    GazeSample,
    HeadPose,
    MotorFrame,
    PersonObservation,
    Skeleton,
)


def _person(pid: str, t: float) -> PersonObservation:
    face = Skeleton.from_joints({"left_eye": (2.0, 0.1, 1.2), "right_eye": (2.0, -0.1, 1.2)})
    return PersonObservation(t, pid, skeleton=face, head_pose=HeadPose(0.1, 0.0))


def test_the_remote_source_delivers_every_frame_with_the_publishers_stamp() -> None:
    transport = InProcessTransport()
    bus = Bus()
    fed: list[float] = []
    source = RemoteSource(bus, transport, on_data=fed.append)
    frames = bus.subscribe("/observations", maxlen=100)
    gaze = bus.subscribe("/gaze", maxlen=100)
    publisher = ObservationPublisher(transport, origin_ns=10**18)
    for i in range(5):
        publisher.publish(i / 15, [_person("p1", i / 15), _person("p-2", i / 15)])
    publisher.publish_gaze(GazeSample(0.2, "p0", aoi="robot_head"))
    source.step(1.0)
    got = frames.drain()
    assert [e.payload.t for e in got] == [i / 15 for i in range(5)]
    assert [e.publish_ns for e in got] == [10**18 + round(i / 15 * 1e9) for i in range(5)]
    assert all(isinstance(e.payload, ObservationFrame) and e.t == 1.0 for e in got)
    assert [o.person_id for o in got[0].payload.observations] == ["p1", "p-2"]
    assert gaze.drain()[0].payload.aoi == "robot_head"
    assert fed == [1.0]
    source.step(1.1)  # nothing new: no data
    assert fed == [1.0]


def test_a_bad_sample_is_dropped_and_counted() -> None:
    transport = InProcessTransport()
    bus = Bus()
    source = RemoteSource(bus, transport)
    transport.publisher("/regard/observations", "regard_msgs/msg/ObservationFrame").put(b"junk")
    source.step(0.5)
    assert source.undecodable == 1
    assert bus.latest("/observations") is None


def test_the_bridge_sends_rep155_and_regard_topics() -> None:
    transport = InProcessTransport()
    types = ros_types()
    got: dict[str, list[Sample]] = {}
    transport.subscribe("/**", "*", lambda s: got.setdefault(s.topic, []).append(s))
    bus = Bus()
    bridge = Bridge(bus, transport, origin_ns=0)
    bus.publish("/observations", 0.0, ObservationFrame(0.0, (_person("p1", 0.0),)))
    engaged = PersonEngagement("p1", 0.0, EngagementState.ENGAGED, 0.9, 0.0, True, None)
    bus.publish("/engagement", 0.0, EngagementSnapshot(0.0, (engaged,)))
    bus.publish("/levels", 0.0, BehaviorLevels(2, 2, 5, 1))
    bus.publish("/motor", 0.01, MotorFrame(0.01, {"HeadYaw": 0.1}))
    bus.publish("/runtime/health", 0.0, HealthEvent(0.0, "stall", "source"))  # not sent
    assert bridge.failed == 0
    assert set(got) == {
        "/regard/observations",
        "/humans/faces/tracked",
        "/humans/bodies/tracked",
        "/humans/persons/tracked",
        "/humans/voices/tracked",
        "/humans/faces/p1/roi",
        "/humans/bodies/p1/skeleton2d",
        "/humans/persons/p1/face_id",
        "/humans/persons/p1/body_id",
        "/humans/persons/p1/engagement_status",
        "/regard/engagement",
        "/regard/levels",
        "/regard/motor",
    }
    level = types.deserialize(
        got["/humans/persons/p1/engagement_status"][0].data, "hri_msgs/msg/EngagementLevel"
    )
    assert level.level == 3
    state = types.deserialize(got["/regard/engagement"][0].data, "regard_msgs/msg/EngagementState")
    (person,) = state.people
    assert (person.person_id, person.state, person.p_engaged, person.visible) == (
        "p1", "engaged", 0.9, True,
    )  # fmt: skip
    motor = types.deserialize(got["/regard/motor"][0].data, "regard_msgs/msg/MotorFrame")
    assert list(motor.names) == ["HeadYaw"] and motor.header.stamp.nanosec == 10_000_000
    bridge.close()
    bus.publish("/levels", 1.0, BehaviorLevels())
    assert len(got["/regard/levels"]) == 1


def test_latched_ids_are_announced_once_per_person_and_kind() -> None:
    transport = InProcessTransport()
    got: list[str] = []
    transport.subscribe("/humans/persons/*/*", "std_msgs/msg/String", lambda s: got.append(s.topic))
    publisher = ObservationPublisher(transport)
    publisher.publish(0.0, [_person("p1", 0.0)])
    publisher.publish(0.1, [_person("p1", 0.1)])
    speaking = PersonObservation(0.2, "p1", head_pose=HeadPose(0.0, 0.0), utterance="hi")
    publisher.publish(0.2, [speaking])
    assert got == [
        "/humans/persons/p1/face_id",
        "/humans/persons/p1/body_id",
        "/humans/persons/p1/voice_id",
    ]


def test_per_person_publishers_are_retired_when_the_person_leaves() -> None:
    transport = InProcessTransport()
    publisher = ObservationPublisher(transport)
    publisher.publish(0.0, [_person("p1", 0.0)])
    assert any("/p1/" in p.topic for p in transport._publishers)
    publisher.publish(0.1, [])
    assert not any("/p1/" in p.topic for p in transport._publishers)
    assert publish_observations([(0.0, [_person("p2", 0.0)])], transport) == 1


def test_the_session_file_names_the_zenoh_endpoints(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from regard.errors import ConfigError
    from regard.runtime.config import SessionConfig, load_session_config

    path = tmp_path / "session.toml"
    path.write_text(
        '[session]\nsource = "zenoh"\npublish = "zenoh"\n'
        "[session.zenoh]\n"
        'connect = ["tcp/192.168.1.20:7447"]\nnamespace = "/robot1"\n'
        'overrides = [["transport/link/tx/lease", "5000"]]\n'
    )
    cfg = load_session_config(path)
    assert cfg.zenoh.connect == ("tcp/192.168.1.20:7447",)
    assert cfg.zenoh.listen == ("tcp/127.0.0.1:0",)  # loopback unless told
    assert cfg.zenoh.namespace == "/robot1"
    assert cfg.zenoh.overrides == (("transport/link/tx/lease", "5000"),)
    with pytest.raises(ConfigError, match="publish='ros' is not 'none' or 'zenoh'"):
        SessionConfig(publish="ros")


def test_a_zenoh_session_without_a_publisher_stalls_and_ends_cleanly(tmp_path) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("zenoh")
    from regard.runtime.config import SessionConfig
    from regard.runtime.session import Session

    cfg = SessionConfig(source="zenoh", duration_s=2.0, policy="heuristic", out_dir=str(tmp_path))
    session = Session(cfg)
    assert session.transport is not None
    summary = session.run()
    assert summary.stalls and summary.stalls[0][1] is None  # no data ever came
    assert session.transport is None  # closed with the run
    assert summary.messages["/motor"] > 0  # the robot idled on


def test_the_goal_can_be_read_and_set_by_query() -> None:
    from regard.behavior.modulation.goals import parse_goal
    from regard.runtime.remote import GoalService

    transport = InProcessTransport()
    types = ros_types()
    state = {"goal": "low"}

    def change(goal: str) -> str:
        state["goal"] = parse_goal(goal).name.lower()
        return state["goal"]

    GoalService(transport, "robot_a", lambda: state["goal"], change)

    def ask(payload: bytes = b"") -> str:
        (answer,) = transport.query("regard/robot_a/goal", payload)
        return str(types.deserialize(answer, "std_msgs/msg/String").data)

    assert ask() == "low"
    request = types.serialize(types.new("std_msgs/msg/String", data="high"), "std_msgs/msg/String")
    assert ask(request) == "high" and state["goal"] == "high"
    bad = types.serialize(types.new("std_msgs/msg/String", data="loud"), "std_msgs/msg/String")
    assert ask(bad).startswith("error: ") and state["goal"] == "high"


def test_the_recorder_keeps_the_publishers_timestamp(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from regard.runtime.recorder import Recorder, read_recording

    bus = Bus()
    with Recorder(tmp_path / "r.mcap") as recorder:
        bus.tap(recorder.record)
        bus.publish("/gaze", 1.5, GazeSample(0.2, "p0"), publish_ns=1_700_000_000_000_000_123)
        bus.publish("/gaze", 1.6, GazeSample(0.3, "p0"))
    first, second = read_recording(tmp_path / "r.mcap").of("/gaze")
    assert (first.t, first.publish_ns) == (1.5, 1_700_000_000_000_000_123)
    assert first.data["t"] == 0.2  # the publisher's session time stays in the message
    assert second.publish_ns == 1_600_000_000  # a local message: its log time


@pytest.mark.slow
def test_attention_and_engagement_of_a_session_in_regard_msgs() -> None:
    from regard.runtime.config import SessionConfig
    from regard.runtime.remote import bus_messages
    from regard.runtime.session import Session

    session = Session(
        SessionConfig(source="sim:shop", duration_s=6.0, seed=1, policy="heuristic", record=False)
    )
    attentions = session.bus.subscribe("/attention", maxlen=1000)
    engagements = session.bus.subscribe("/engagement", maxlen=1000)
    session.run()
    types = ros_types()
    attention = [e for e in attentions.drain() if e.payload.people][-1]
    ((topic, type_name, message),) = bus_messages(types, "/attention", attention.payload, 5)
    assert (topic, type_name) == ("/regard/attention", "regard_msgs/msg/AttentionState")
    back = types.deserialize(types.serialize(message, type_name), type_name)
    assert back.t == attention.payload.t
    assert [(p.person_id, p.phi, p.theta, p.present) for p in back.people] == [
        (p.person_id, p.phi, p.theta, p.present) for p in attention.payload.people
    ]
    engagement = [e for e in engagements.drain() if e.payload.people][-1]
    *_, (topic, type_name, message) = bus_messages(types, "/engagement", engagement.payload, 5)
    assert topic == "/regard/engagement"
    assert [(p.person_id, p.state, p.p_engaged, p.since) for p in message.people] == [
        (p.person_id, p.state.value, p.p_engaged, p.since) for p in engagement.payload.people
    ]
