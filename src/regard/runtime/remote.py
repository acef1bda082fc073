"""A session's streams on a transport: a source that receives them, a bridge that sends them.

:class:`RemoteSource` is the source stage of ``regard run --source zenoh``: it subscribes to
``/regard/observations`` and ``/regard/gaze`` (what :func:`regard.transport.publish.
publish_observations` sends from a perception process), queues what arrives on the transport's
threads and publishes it on the bus at its next step, every message, with the publisher's
timestamp (the recorder writes it as the MCAP publish time). A publisher that goes away (its
liveliness token disappears, a killed process included) is reported on ``/runtime/health``; its
silence then stalls the source as any other source's would.

:class:`Bridge` is ``--publish zenoh``: it taps the bus and sends the session's streams under
``/regard/`` (DGEI 2.0, behaviour levels, selection state, motor frames, the goal, everyone's
engagement and attention) in ``regard_msgs``, and the people of every frame and their
engagement as REP-155 (``/humans/...``, ``hri_msgs/EngagementLevel`` from 002's HMM), so a
ROS 4 HRI stack or another regard process sees the session.

:class:`GoalService` answers queries for the current goal and sets it on request.

:func:`bus_messages` turns one bus message into its ROS messages; the ROS 2 bag export uses it
too, on recorded messages.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

from regard.runtime.bus import Bus, Envelope
from regard.runtime.messages import HealthEvent, ObservationFrame
from regard.transport.base import COMPLETE, DEFAULT_QOS, Handle, Sample, Transport
from regard.transport.codecs import (
    frame_from_msg,
    gaze_from_msg,
    levels_to_msg,
    motor_to_msg,
)
from regard.transport.fastcdr import FrameDecoder, encode_motor, is_little_endian
from regard.transport.hri import (
    CameraModel,
    EngagementLevels,
    engagement_level,
    hri_topic,
)
from regard.transport.publish import (
    FRAME_TYPE,
    GAZE_TOPIC,
    GAZE_TYPE,
    OBSERVATIONS_TOPIC,
    ObservationPublisher,
    TopicPublishers,
)
from regard.transport.ros_types import RosTypes, ros_types
from regard.types import BehaviorLevels, MotorFrame, PersonObservation

__all__ = ["CONVERTED", "PUBLISHED", "Bridge", "GoalService", "RemoteSource", "bus_messages"]

logger = logging.getLogger(__name__)

PUBLISHED = (
    "/observations",
    "/gaze",
    "/engagement",
    "/attention",
    "/dgei",
    "/levels",
    "/selection",
    "/motor",
    "/goal",
)
"""The bus topics a :class:`Bridge` sends by default."""

CONVERTED = frozenset(
    {"/engagement", "/attention", "/dgei", "/levels", "/motor", "/selection", "/goal"}
)
"""The bus topics :func:`bus_messages` converts."""

ENGAGEMENT_TYPE = "hri_msgs/msg/EngagementLevel"
MOTOR_TYPE = "regard_msgs/msg/MotorFrame"
STRING = "std_msgs/msg/String"


def _get(value: Any, name: str, default: Any = None) -> Any:
    """A field of a message object or of its recorded JSON."""
    if isinstance(value, dict):
        return value.get(name, default)
    return getattr(value, name, default)


def _number(value: Any) -> float:
    """A float field (NaN where the recorded JSON has ``null`` or nothing)."""
    return math.nan if value is None else float(value)


def _text(value: Any) -> str:
    inner = getattr(value, "value", value)
    return "" if inner is None else str(inner)


def bus_messages(
    types: RosTypes,
    topic: str,
    payload: Any,
    stamp_ns: int,
    *,
    levels: EngagementLevels | None = None,
) -> list[tuple[str, str, Any]]:
    """The ``(ROS topic, type, message)``s of one bus message other than ``/observations``
    and ``/gaze`` (which :class:`~regard.transport.publish.ObservationPublisher` makes).

    ``payload`` is the message object or its recorded JSON.
    """
    header = types.header(stamp_ns, "base_link")
    if topic == "/engagement":
        out = []
        people = []
        for person in _get(payload, "people", ()):
            visible = bool(_get(person, "visible", True))
            state = _text(_get(person, "state"))
            engaged = None if not visible else state == "engaged"
            p_engaged = float(_get(person, "p_engaged", 0.0))
            level = engagement_level(engaged, p_engaged, levels)
            message = types.new(ENGAGEMENT_TYPE, header=header, level=level)
            person_id = str(_get(person, "person_id"))
            out.append(
                (hri_topic("persons", person_id, "engagement_status"), ENGAGEMENT_TYPE, message)
            )
            people.append(
                types.new(
                    "regard_msgs/msg/PersonEngagement",
                    person_id=person_id,
                    state=state,
                    p_engaged=p_engaged,
                    since=_number(_get(person, "since")),
                    visible=visible,
                )
            )
        state_message = types.new(
            "regard_msgs/msg/EngagementState",
            header=header,
            t=_number(_get(payload, "t")),
            people=people,
        )
        out.append(("/regard/engagement", "regard_msgs/msg/EngagementState", state_message))
        return out
    if topic == "/attention":
        guests = [
            types.new(
                "regard_msgs/msg/PersonAttention",
                person_id=str(_get(person, "person_id")),
                phi=_number(_get(person, "phi")),
                theta=_number(_get(person, "theta")),
                present=bool(_get(person, "present", False)),
                familiar=bool(_get(person, "familiar", False)),
                been_person_of_interest=bool(_get(person, "been_person_of_interest", False)),
                distance_m=_number(_get(person, "distance_m")),
            )
            for person in _get(payload, "people", ())
        ]
        message = types.new(
            "regard_msgs/msg/AttentionState",
            header=header,
            t=_number(_get(payload, "t")),
            people=guests,
        )
        return [("/regard/attention", "regard_msgs/msg/AttentionState", message)]
    if topic == "/dgei":
        message = types.new(
            "regard_msgs/msg/DGEIScore",
            header=header,
            t=float(_get(payload, "t")),
            person_id=_text(_get(payload, "person_id")),
            score=float(_get(payload, "score")),
            raw=float(_get(payload, "raw")),
            category=_text(_get(payload, "category")),
        )
        return [("/regard/dgei", "regard_msgs/msg/DGEIScore", message)]
    if topic == "/levels":
        levels_value = (
            payload if isinstance(payload, BehaviorLevels) else BehaviorLevels(**dict(payload))
        )
        message = levels_to_msg(types, levels_value, stamp_ns)
        return [("/regard/levels", "regard_msgs/msg/BehaviorLevels", message)]
    if topic == "/motor":
        frame = (
            payload
            if isinstance(payload, MotorFrame)
            else MotorFrame(float(payload["t"]), dict(payload["positions"]))
        )
        return [
            ("/regard/motor", "regard_msgs/msg/MotorFrame", motor_to_msg(types, frame, stamp_ns))
        ]
    if topic == "/selection":
        poi = _get(payload, "person_of_interest")
        message = types.new(
            "regard_msgs/msg/SelectionState",
            header=header,
            t=float(_get(payload, "t")),
            state=_text(_get(payload, "state")),
            person_of_interest="" if poi is None else str(poi),
            phi=float(_get(payload, "phi", 0.0) or 0.0),
            intensity=float(_get(payload, "intensity", 0.0) or 0.0),
        )
        return [("/regard/selection", "regard_msgs/msg/SelectionState", message)]
    if topic == "/goal":
        return [("/regard/goal", STRING, types.new(STRING, data=_text(_get(payload, "goal"))))]
    return []


class Bridge:
    """Sends a session's bus topics onto a transport (``--publish zenoh``).

    Parameters
    ----------
    bus
        The session's bus (tapped).
    transport
        Where to send.
    topics
        The bus topics to send (default :data:`PUBLISHED`).
    origin_ns
        Wall time (ns since the epoch) of session time 0, for header stamps (default now).
    camera
        For the REP-155 regions and 2-D skeletons of 3-D sources.

    A message that cannot be encoded or sent is dropped and counted (:attr:`failed`), never
    raised into the loop. regard's own ``/regard/`` streams are keep-all (a full queue makes
    the put wait, up to Zenoh's ``wait_before_close``, rather than lose a message a remote
    recorder needs); REP-155 topics use ROS's default profile and drop under congestion.
    """

    def __init__(
        self,
        bus: Bus,
        transport: Transport,
        *,
        topics: Iterable[str] = PUBLISHED,
        origin_ns: int | None = None,
        camera: CameraModel | None = None,
        types: RosTypes | None = None,
    ) -> None:
        self.types = types or ros_types()
        self.origin_ns = time.time_ns() if origin_ns is None else int(origin_ns)
        self.topics = frozenset(topics)
        self._observations = ObservationPublisher(
            transport, camera=camera, types=self.types, origin_ns=self.origin_ns
        )
        self._others = TopicPublishers(transport, self.types)
        self._lock = threading.Lock()
        self.sent = 0
        self.failed = 0
        self._bus = bus
        bus.tap(self._on_envelope)

    def _on_envelope(self, envelope: Envelope) -> None:
        if envelope.topic not in self.topics:
            return
        try:
            with self._lock:
                self._send(envelope)
            self.sent += 1
        except Exception as exc:
            self.failed += 1
            logger.warning("could not send %s: %s", envelope.topic, exc)

    def _send(self, envelope: Envelope) -> None:
        stamp = self.origin_ns + round(envelope.t * 1e9)
        payload = envelope.payload
        if envelope.topic == "/observations":
            frame: ObservationFrame = payload
            self._observations.publish(frame.t, frame.observations)
            return
        if envelope.topic == "/gaze":
            self._observations.publish_gaze(payload)
            return
        if envelope.topic == "/motor" and isinstance(payload, MotorFrame):  # 100 Hz: hot path
            self._others.put_encoded(
                "/regard/motor", MOTOR_TYPE, encode_motor(payload, stamp), stamp, COMPLETE
            )
            return
        for topic, type_name, message in bus_messages(self.types, envelope.topic, payload, stamp):
            # regard's own streams complete (a remote recorder holds every message); REP-155's
            # with ROS's default profile
            qos = COMPLETE if topic.startswith("/regard/") else DEFAULT_QOS
            self._others.put(topic, type_name, message, stamp, qos)

    def close(self) -> None:
        """Stop sending and undeclare the publishers."""
        self._bus.untap(self._on_envelope)
        with self._lock:
            self._observations.close()
            self._others.close()


class RemoteSource:
    """The people (and gaze) a perception process publishes, as a session source.

    Parameters
    ----------
    bus
        Where ``/observations`` and ``/gaze`` go.
    transport
        Where they come from.
    period_s
        Step period, s (the camera frame period).
    on_data
        Called with ``t`` whenever messages were delivered (the stall detector's feed).
    maxlen
        Messages kept between two steps; beyond, the oldest are dropped and counted.
    """

    name = "source"

    def __init__(
        self,
        bus: Bus,
        transport: Transport,
        *,
        period_s: float = 1 / 15,
        on_data: Callable[[float], None] | None = None,
        maxlen: int = 4096,
        types: RosTypes | None = None,
    ) -> None:
        self.bus = bus
        self.period_s = period_s
        self.types = types or ros_types()
        self._on_data = on_data
        self._inbox: deque[Sample] = deque(maxlen=maxlen)
        self._decode = FrameDecoder()  # decoded on the session's thread only (step)
        self._events: deque[tuple[str, bool]] = deque(maxlen=256)
        self._lock = threading.Lock()
        self.received = 0
        self.dropped = 0
        self.undecodable = 0
        self.publishers: set[str] = set()
        """Liveliness tokens of the publishers alive now."""
        self._handles: list[Handle] = [
            transport.subscribe(OBSERVATIONS_TOPIC, FRAME_TYPE, self._receive),
            transport.subscribe(GAZE_TOPIC, GAZE_TYPE, self._receive),
        ]
        pattern = getattr(transport, "publisher_tokens", None)
        if callable(pattern):
            for topic, type_name in ((OBSERVATIONS_TOPIC, FRAME_TYPE), (GAZE_TOPIC, GAZE_TYPE)):
                self._handles.append(transport.watch(pattern(topic, type_name), self._liveliness))

    def _receive(self, sample: Sample) -> None:
        with self._lock:
            if len(self._inbox) == self._inbox.maxlen:
                self.dropped += 1
            self._inbox.append(sample)
            self.received += 1

    def _liveliness(self, name: str, alive: bool) -> None:
        with self._lock:
            self._events.append((name, alive))

    def reset(self) -> None:
        """Nothing to reset: what arrived meanwhile is still queued."""

    def step(self, t: float) -> None:
        """Publish everything received since the last step, in arrival order."""
        with self._lock:
            samples = list(self._inbox)
            self._inbox.clear()
            events = list(self._events)
            self._events.clear()
        for name, alive in events:
            known = name in self.publishers
            if alive and not known:
                self.publishers.add(name)
                self.bus.publish(
                    "/runtime/health", t, HealthEvent(t, "peer-joined", "source", name)
                )
            elif not alive and known:
                self.publishers.discard(name)
                self.bus.publish("/runtime/health", t, HealthEvent(t, "peer-lost", "source", name))
        delivered = False
        for sample in samples:
            payload: object
            try:
                if sample.type_name == FRAME_TYPE:
                    frame_t, observations = self._frame(sample.data)
                    topic, payload = "/observations", ObservationFrame(frame_t, observations)
                else:
                    message = self.types.deserialize(sample.data, sample.type_name)
                    topic, payload = "/gaze", gaze_from_msg(message)
            except Exception as exc:  # a bad sample is dropped and counted, never a crash
                self.undecodable += 1
                logger.warning("dropped an undecodable %s: %s", sample.type_name, exc)
                continue
            self.bus.publish(topic, t, payload, publish_ns=sample.source_timestamp_ns)
            delivered = True
        if delivered and self._on_data is not None:
            self._on_data(t)

    def _frame(self, data: bytes) -> tuple[float, tuple[PersonObservation, ...]]:
        """A frame's people: the hot path for little-endian CDR, rosbags for anything else."""
        if is_little_endian(data):
            return self._decode(data)
        return frame_from_msg(self.types.deserialize(data, FRAME_TYPE))

    def close(self) -> None:
        """Unsubscribe."""
        for handle in self._handles:
            handle.close()
        self._handles = []


class GoalService:
    """The session's engagement goal as a query on the transport: read it, or set it.

    A query on ``regard/<node>/goal`` with no payload answers the goal in force; with a
    ``std_msgs/String`` payload (``low``, ``medium`` or ``high``, CDR) it sets the goal first,
    as :meth:`regard.runtime.session.Session.set_goal` does, so an operator's console on
    another machine can steer the session. The answer is a ``std_msgs/String``: the goal, or
    ``error: ...`` for a bad request.
    """

    def __init__(
        self,
        transport: Transport,
        node: str,
        current: Callable[[], str],
        change: Callable[[str], str],
        types: RosTypes | None = None,
    ) -> None:
        self.types = types or ros_types()
        self.key = self.key_of(node)
        self._current = current
        self._change = change
        self._handles: list[Handle] = [transport.queryable(self.key, self._answer)]

    @staticmethod
    def key_of(node: str) -> str:
        """The query key of ``node``'s goal."""
        return f"regard/{node}/goal"

    def _answer(self, request: bytes) -> bytes:
        try:
            if request:
                wanted = self.types.deserialize(request, STRING).data
                answer = self._change(str(wanted))
            else:
                answer = self._current()
        except Exception as exc:  # a bad request is answered, never raised into Zenoh
            answer = f"error: {exc}"
        return self.types.serialize(self.types.new(STRING, data=answer), STRING)

    def close(self) -> None:
        """Stop answering."""
        for handle in self._handles:
            handle.close()
        self._handles = []
