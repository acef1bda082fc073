"""What the console sends to the browser, sampled from a session's bus at a bounded rate.

The runtime pays nothing for a console: :class:`ConsoleFeed` never taps the bus. It reads the
bus's latest value of each topic (the bus keeps it anyway) from the console's own thread, a few
times a second, and drains three small bounded subscriptions for the events that must not be
missed (health, operator commands, marks). JSON encoding, the scene view and the plot history
all happen on that thread, so a slow or stalled browser can slow the console, never the
session's 100 Hz loop; memory stays bounded by the history length.
"""

from __future__ import annotations

import json
import math
import threading
from collections import deque
from collections.abc import Callable, Mapping
from typing import Any, Protocol

from regard.console.view import PLACING_JOINTS as _PLACING_JOINTS
from regard.console.view import scene_view
from regard.runtime.bus import Bus, Envelope
from regard.runtime.encoding import to_json
from regard.types import Emotion

__all__ = ["EVENT_TOPICS", "ConsoleFeed"]

Json = dict[str, Any]

EVENT_TOPICS = ("/runtime/health", "/runtime/control", "/events/mark", "/dialogue", "/goal")
"""Topics whose every message the console lists (the others it samples)."""

_SERIES = ("/dgei", "/levels", "/action", "/engagement")
"""Topics plotted over time: a point is kept whenever a new message has arrived."""


class ConsoleFeed:
    """Builds the console's messages from a bus.

    Parameters
    ----------
    bus
        The session's bus (live), or a bus a recording is played into.
    person_id
        The participant whose DGEI 2.0 score is modulated (plotted with the goal band).
    info
        Fixed facts about the session for the page (source, robot, policy, the robot model's
        DOF roles for the virtual head...).
    facts
        Called at each sample for live facts (elapsed time, stage rates, dropped samples,
        deadline misses, paused, robot stopped, protocol phase); ``None`` for none.
    layers
        Called with the session time for the animation layers active now; ``None`` for none.
    positions
        Called for the robot's DOF positions now (what it does, which differs from the
        animation's ``/motor`` frames while an operator has stopped it); ``None`` shows the
        latest ``/motor`` frame.
    history_s
        Seconds of plot history kept for a browser that connects late.
    """

    def __init__(
        self,
        bus: Bus,
        *,
        person_id: str = "p0",
        info: Mapping[str, Any] | None = None,
        facts: Callable[[], Mapping[str, Any]] | None = None,
        layers: Callable[[float], list[str]] | None = None,
        positions: Callable[[], Mapping[str, float]] | None = None,
        history_s: float = 120.0,
    ) -> None:
        self.bus = bus
        self.person_id = person_id
        self.info: Json = dict(info or {})
        self._facts = facts
        self._layers = layers
        self._positions = positions
        self.history_s = float(history_s)
        self._events = {topic: bus.subscribe(topic, maxlen=256) for topic in EVENT_TOPICS}
        self._event_log: deque[Json] = deque(maxlen=200)
        self._event_seq = 0
        self._sampled: dict[str, Envelope] = {}
        # each plot point kept as (t, its JSON), encoded once when it arrives, so that the
        # history a page is sent first is joined, not encoded again (two minutes of plots
        # take about 10 ms to encode, which would hold the interpreter past a 100-Hz tick)
        self._history: dict[str, deque[tuple[float, str]]] = {topic: deque() for topic in _SERIES}
        self._frame: tuple[float, bytes] | None = None
        self._frame_lock = threading.Lock()
        self._frame_source: FrameSource | None = None
        self._json: dict[str, tuple[Envelope, Json]] = {}  # the JSON of each latest message
        self._said = bus.subscribe("/observations", maxlen=64)  # turns for the naturalness
        self._naturalness: dict[str, float] = {}
        self._analyzer: Any = None
        self.samples = 0
        """Updates built so far."""

    # ---------------------------------------------------------------- camera image

    def set_frame(self, jpeg: bytes, t: float) -> None:
        """The camera's latest image (JPEG, overlay drawn), kept in memory only: one frame, the
        newest, replaced by the next (thread-safe; never stored)."""
        with self._frame_lock:
            self._frame = (float(t), bytes(jpeg))

    def set_frame_source(self, source: FrameSource) -> None:
        """Take the camera image from ``source`` (a :class:`regard.console.camera.
        CameraPreview`), which encodes it when asked, on the console's thread."""
        self._frame_source = source

    def frame(self) -> tuple[float, bytes] | None:
        """The latest camera image ``(t, jpeg)``, or ``None`` when the source has no camera."""
        if self._frame_source is not None:
            return self._frame_source.latest()
        with self._frame_lock:
            return self._frame

    def _has_frame(self) -> bool:
        if self._frame_source is not None:
            return self._frame_source.has_frame
        return self._frame is not None

    # ---------------------------------------------------------------- sampling

    def _latest(self, topic: str) -> Json | None:
        """The latest message of ``topic`` in JSON form, converted once per message (a topic
        slower than the console's rate is not converted again at every sample)."""
        envelope = self.bus.latest(topic)
        return None if envelope is None else self._converted(topic, envelope)

    def _converted(self, topic: str, envelope: Envelope) -> Json:
        cached = self._json.get(topic)
        if cached is not None and cached[0] is envelope:
            return cached[1]
        if topic == "/observations":
            value = _observations_json(envelope.payload)
        else:
            value = to_json(envelope.payload)
        value = value if isinstance(value, dict) else {"value": value}
        self._json[topic] = (envelope, value)
        return value

    def _new(self, topic: str) -> Envelope | None:
        """The latest message of ``topic`` if it arrived since the previous sample."""
        envelope = self.bus.latest(topic)
        if envelope is None or self._sampled.get(topic) is envelope:
            return None
        self._sampled[topic] = envelope
        return envelope

    def _point(self, topic: str, envelope: Envelope) -> Json | None:
        payload = self._converted(topic, envelope)
        t = envelope.t
        if topic == "/dgei":
            if payload.get("person_id") not in (None, self.person_id):
                return None
            components = payload.get("components") or {}
            return {
                "t": t,
                "score": payload.get("score"),
                "ar": components.get("ar"),
                "h_norm": components.get("h_norm"),
                "c": components.get("c"),
                "d": components.get("d"),
            }
        if topic == "/levels":
            return {"t": t, **payload}
        if topic == "/action":
            return {
                "t": t,
                "action": payload.get("action"),
                "reward": payload.get("reward"),
                "delta": payload.get("delta"),
            }
        if topic == "/engagement":
            return {
                "t": t,
                "p": {
                    str(p["person_id"]): p.get("p_engaged")
                    for p in payload.get("people", ())
                    if isinstance(p, Mapping) and "person_id" in p
                },
            }
        return None

    def _trim(self, now: float) -> None:
        for points in self._history.values():
            while points and points[0][0] < now - self.history_s:
                points.popleft()

    def _drain_events(self) -> list[Json]:
        new: list[Json] = []
        for topic, subscription in self._events.items():
            for envelope in subscription.drain():
                self._event_seq += 1
                event = {
                    "seq": self._event_seq,
                    "t": envelope.t,
                    "topic": topic,
                    "data": to_json(envelope.payload),
                }
                self._event_log.append(event)
                new.append(event)
        new.sort(key=lambda e: (e["t"], e["seq"]))
        return new

    def _update_naturalness(self) -> None:
        """N* of each person's latest turn (002 §3.3.2), from what they said and their face."""
        said = [turn for envelope in self._said.drain() for turn in _turns(envelope.payload)]
        if not said:
            return
        from regard.engagement.naturalness import naturalness_index
        from regard.engagement.sentiment import SpeechAnalyzer

        if self._analyzer is None:
            self._analyzer = SpeechAnalyzer()
        for person_id, text, emotion in said:
            score = self._analyzer.analyze(text)
            self._naturalness[person_id] = naturalness_index(score, emotion)

    def _new_points(self) -> tuple[dict[str, Json], float]:
        """The plot points new since the last call (kept in the history) and their latest t."""
        points: dict[str, Json] = {}
        now = 0.0
        for topic in _SERIES:
            envelope = self._new(topic)
            if envelope is None:
                continue
            point = self._point(topic, envelope)
            if point is not None:
                point = _finite(point)
                self._history[topic].append((envelope.t, json.dumps(point)))
                points[topic] = point
            now = max(now, envelope.t)
        return points, now

    def idle(self) -> None:
        """Keep the history while no page is connected (the plot points and the events a page
        that connects later is sent first); nothing else of an update is built."""
        _, now = self._new_points()
        if now:
            self._trim(now)
        self._drain_events()

    def sample(self) -> Json:
        """One ``update`` message: the session now, with the plot points and events that are
        new since the previous sample. Call it from one thread only (the console's)."""
        self.samples += 1
        points, now = self._new_points()
        motor = self.bus.latest("/motor")
        t = max(now, motor.t if motor is not None else 0.0)
        observations = self._latest("/observations")
        self._update_naturalness()
        facts: Json = dict(self._facts()) if self._facts is not None else {}
        t = float(facts.get("t", t))
        self._trim(t)
        selection = self._latest("/selection")
        update: Json = {
            "type": "update",
            "t": t,
            "facts": facts,
            "goal": self._latest("/goal"),
            "levels": self._latest("/levels"),
            "selection": selection,
            "layers": self._layers(t) if self._layers is not None else [],
            "motor": (
                dict(self._positions())
                if self._positions is not None
                else (self._latest("/motor") or {}).get("positions", {})
            ),
            "people": scene_view(
                observations,
                self._latest("/attention"),
                self._latest("/engagement"),
                self._latest("/intention"),
                self._latest("/comfort"),
                selection,
                self._naturalness,
            ),
            "points": points,
            "events": self._drain_events(),
            "camera": self._has_frame(),
        }
        finite: Json = _finite(update)
        return finite

    def history_text(self) -> str:
        """The ``history`` message a newly connected browser gets first, as JSON text: the
        session's facts, the plot points of the last :attr:`history_s` and the recent events.
        The points are joined from the JSON each was given when it arrived."""
        head = json.dumps(_finite({"type": "history", "info": self.info,
                                   "person_id": self.person_id, **self._history_extra(),
                                   "events": list(self._event_log)}))  # fmt: skip
        series = ",".join(
            f"{json.dumps(topic)}:[{','.join(text for _, text in points)}]"
            for topic, points in self._history.items()
        )
        return f'{head[:-1]},"series":{{{series}}}}}'

    def history(self) -> Json:
        """:meth:`history_text` decoded (for scripts and tests)."""
        history: Json = json.loads(self.history_text())
        return history

    def _history_extra(self) -> Json:
        """Fields a subclass adds to the ``history`` message."""
        return {}


def _turns(payload: Any) -> list[tuple[str, str, Emotion | None]]:
    """``(person, what they said, their emotion)`` of each turn in an observation frame, live
    (an :class:`~regard.runtime.messages.ObservationFrame`) or recorded (its JSON form)."""
    if isinstance(payload, Mapping):
        turns = []
        for o in payload.get("observations", ()):
            if isinstance(o, Mapping) and o.get("utterance"):
                try:
                    emotion = Emotion(o["emotion"]) if o.get("emotion") else None
                except ValueError:
                    emotion = None
                turns.append((str(o.get("person_id")), str(o["utterance"]), emotion))
        return turns
    return [
        (o.person_id, o.utterance, o.emotion)
        for o in getattr(payload, "observations", ())
        if o.utterance
    ]


class FrameSource(Protocol):
    """Where a feed takes its camera image from (encoded when asked)."""

    @property
    def has_frame(self) -> bool: ...

    def latest(self) -> tuple[float, bytes] | None: ...


def _observations_json(payload: Any) -> Any:
    """What the scene view needs of an observation frame: each person's id and the joints it
    places them by (:func:`regard.console.view.person_position`), the others ``None``; a
    recorded frame (already JSON) as it is. A crowd's full skeletons, gaze and face features
    would cost the console ten times as much to convert, for nothing it shows."""
    observations = getattr(payload, "observations", None)
    if observations is None:
        return to_json(payload)
    rows = _PLACING_JOINTS
    people = []
    for o in observations:
        skeleton = None
        if o.skeleton is not None:
            positions: list[Any] = [None] * len(o.skeleton.positions)
            for i in rows:
                positions[i] = to_json(o.skeleton.positions[i])
            skeleton = {"positions": positions}
        people.append({"person_id": o.person_id, "skeleton": skeleton})
    return {"t": to_json(payload.t), "observations": people}


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value
