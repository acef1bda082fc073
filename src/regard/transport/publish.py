"""Putting perception on the transport: one frame of people in, every topic it makes out.

:class:`ObservationPublisher` publishes one camera frame of :class:`~regard.types.
PersonObservation`s as

- ``/regard/observations`` (``regard_msgs/ObservationFrame``): everything, losslessly, for
  another regard process (``regard run --source zenoh``);
- the REP-155 topics a ROS 4 HRI stack reads (:mod:`regard.transport.hri`): the tracked
  faces, bodies and persons, each face's region of interest, each body's 2-D skeleton, and the
  latched ``face_id`` / ``body_id`` of every person.

:func:`publish_observations` drives it from any stream of frames (a camera pipeline, a
simulated scene, a recording), so any perception front end is one call away from the network.
A liveliness token for each publisher (rmw_zenoh's) tells the subscribers when this process
appears and disappears.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Protocol

from regard.transport.base import COMPLETE, DEFAULT_QOS, LATCHED, Publisher, QoS, Transport
from regard.transport.codecs import frame_to_msg, gaze_to_msg
from regard.transport.fastcdr import encode_frame
from regard.transport.hri import CameraModel, frame_messages, hri_topic, ros_id
from regard.transport.ros_types import RosTypes, ros_types
from regard.types import GazeSample, PersonObservation

__all__ = [
    "GAZE_TOPIC",
    "OBSERVATIONS_TOPIC",
    "MessageSink",
    "ObservationPublisher",
    "TopicPublishers",
    "publish_observations",
]

logger = logging.getLogger(__name__)

OBSERVATIONS_TOPIC = "/regard/observations"
GAZE_TOPIC = "/regard/gaze"
FRAME_TYPE = "regard_msgs/msg/ObservationFrame"
GAZE_TYPE = "regard_msgs/msg/GazeSample"
STRING = "std_msgs/msg/String"


class MessageSink(Protocol):
    """Where :class:`ObservationPublisher` puts its messages: a transport's publishers
    (:class:`TopicPublishers`) or a file (the ROS 2 bag export)."""

    def put(
        self, topic: str, type_name: str, message: object, stamp_ns: int, qos: QoS = DEFAULT_QOS
    ) -> None:
        """Write one message."""
        ...

    def retire(self, keep: Callable[[str], bool]) -> None:
        """Forget the topics ``keep`` rejects (per-person topics of people gone)."""
        ...

    def close(self) -> None:
        """Finish."""
        ...


class TopicPublishers:
    """Publishers declared on first use, one per topic, closed when no longer wanted."""

    def __init__(self, transport: Transport, types: RosTypes) -> None:
        self.transport = transport
        self.types = types
        self._publishers: dict[str, Publisher] = {}
        self.sent = 0
        """Messages put."""

    def put(
        self, topic: str, type_name: str, message: object, stamp_ns: int, qos: QoS = DEFAULT_QOS
    ) -> None:
        """Encode ``message`` and put it on ``topic``."""
        self.put_encoded(topic, type_name, self.types.serialize(message, type_name), stamp_ns, qos)

    def put_encoded(
        self, topic: str, type_name: str, data: bytes, stamp_ns: int, qos: QoS = DEFAULT_QOS
    ) -> None:
        """Put ``data``, already CDR (:mod:`regard.transport.fastcdr`'s hot path), on ``topic``."""
        publisher = self._publishers.get(topic)
        if publisher is None:
            publisher = self.transport.publisher(topic, type_name, qos)
            self._publishers[topic] = publisher
        publisher.put(data, timestamp_ns=stamp_ns)
        self.sent += 1

    def retire(self, keep: Callable[[str], bool]) -> None:
        """Close the publishers of the topics ``keep`` rejects."""
        for topic in [t for t in self._publishers if not keep(t)]:
            self._publishers.pop(topic).close()

    def close(self) -> None:
        """Close every publisher."""
        self.retire(lambda _topic: False)


class ObservationPublisher:
    """Publish frames of people on a transport (regard's full frame and REP-155's topics).

    Parameters
    ----------
    transport
        Where to publish: a transport, or any :class:`MessageSink`.
    camera
        Projects 3-D skeletons into the image for ROIs and 2-D skeletons.
    hri
        Also publish the REP-155 topics (on by default).
    types
        Message types (the shared Humble store when ``None``).
    origin_ns
        The wall time (ns since the epoch) of session time 0: header stamps and attachment
        timestamps are ``origin_ns + t`` (default: now).
    """

    def __init__(
        self,
        transport: Transport | MessageSink,
        *,
        camera: CameraModel | None = None,
        hri: bool = True,
        types: RosTypes | None = None,
        origin_ns: int | None = None,
    ) -> None:
        self.types = types or ros_types()
        self.topics: MessageSink = (
            TopicPublishers(transport, self.types)
            if isinstance(transport, Transport)
            else transport
        )
        self.camera = camera or CameraModel()
        self.hri = hri
        self.origin_ns = time.time_ns() if origin_ns is None else int(origin_ns)
        self._announced: set[tuple[str, str]] = set()
        self.frames = 0

    def stamp(self, t: float) -> int:
        """The wall-clock stamp (ns) of session time ``t`` (s)."""
        return self.origin_ns + round(t * 1e9)

    def publish(
        self,
        t: float,
        observations: Sequence[PersonObservation],
        *,
        rois: Mapping[str, tuple[float, float, float, float, float]] | None = None,
    ) -> None:
        """Publish the frame at ``t`` (s); ``rois`` are face regions measured in the image."""
        stamp = self.stamp(t)
        types = self.types
        if isinstance(self.topics, TopicPublishers):  # the hot path: straight to CDR
            data = encode_frame(t, observations, stamp)
            self.topics.put_encoded(OBSERVATIONS_TOPIC, FRAME_TYPE, data, stamp, COMPLETE)
        else:
            message = frame_to_msg(types, t, observations, stamp)
            self.topics.put(OBSERVATIONS_TOPIC, FRAME_TYPE, message, stamp, COMPLETE)
        self.frames += 1
        if not self.hri:
            return
        for topic, type_name, message in frame_messages(
            types, observations, stamp, self.camera, rois
        ):
            self.topics.put(topic, type_name, message, stamp)
        ids = {o.person_id for o in observations}
        # latched ids, each announced once while the person stays
        self._announced = {(pid, leaf) for pid, leaf in self._announced if pid in ids}
        for o in observations:
            for leaf, seen in (
                ("face_id", o.head_pose),
                ("body_id", o.skeleton),
                ("voice_id", o.utterance),
            ):
                if seen is None or (o.person_id, leaf) in self._announced:
                    continue
                self._announced.add((o.person_id, leaf))
                message = types.new(STRING, data=ros_id(o.person_id))
                topic = hri_topic("persons", o.person_id, leaf)
                self.topics.put(topic, STRING, message, stamp, LATCHED)
        alive = {ros_id(p) for p in ids}
        self.topics.retire(lambda topic: not topic.startswith("/humans/") or _id_of(topic) in alive)

    def publish_gaze(self, sample: GazeSample) -> None:
        """Publish one gaze sample on ``/regard/gaze``."""
        stamp = self.stamp(sample.t)
        message = gaze_to_msg(self.types, sample, stamp)
        self.topics.put(GAZE_TOPIC, GAZE_TYPE, message, stamp, COMPLETE)

    def close(self) -> None:
        """Close the publishers (their tokens go: subscribers see this process leave)."""
        self.topics.close()


def _id_of(topic: str) -> str | None:
    parts = topic.split("/")  # '', 'humans', kind, id-or-tracked, ...
    return parts[3] if len(parts) > 4 else None


def publish_observations(
    frames: Iterable[tuple[float, Sequence[PersonObservation]]],
    transport: Transport,
    *,
    camera: CameraModel | None = None,
    hri: bool = True,
    pace: Callable[[float], None] | None = None,
) -> int:
    """Publish every ``(t s, observations)`` frame of a stream; returns the frames published.

    ``pace(t)`` is called before each frame (``WallClock.sleep_until`` to publish in real time);
    without it frames go as fast as they come (a live camera paces itself). The publishers are
    closed at the end, so subscribers see the stream end.
    """
    publisher = ObservationPublisher(transport, camera=camera, hri=hri)
    try:
        for t, observations in frames:
            if pace is not None:
                pace(t)
            publisher.publish(t, observations)
    finally:
        publisher.close()
    return publisher.frames
