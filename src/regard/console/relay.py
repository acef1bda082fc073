"""The session's half of a console on another machine: what the page needs, sent on a transport.

:class:`ConsoleRelay` runs beside a session that publishes on Zenoh (``regard run --publish
zenoh``) and lets ``regard ui --zenoh-connect ...`` on any machine show the same page as
``regard run --ui`` and steer the session from it. A few times a second, on its own thread
(:meth:`ConsoleRelay.start`), it sends

- ``/regard/console/bus`` (``regard_msgs/BusMessage``): the newest message of every bus topic
  that changed since the last round (all of them once a second, for a console that has just
  joined), and *every* message of the topics the console lists as
  events (health, operator commands, marks, dialogue, goal changes), each in the JSON form the
  session's recording holds. The console builds its page from that form (live and recorded
  sessions are shown by the same code), so a remote page shows every field a local one does,
  topics added to the session later included;
- ``/regard/console/status`` (``regard_msgs/SessionStatus``): the live facts (elapsed time,
  paused, robot stopped, stalled, goal phase, stage rates, drops), the active animation layers
  and the robot's DOF positions.

It answers two queries:

- ``regard/<node>/console/info``: the session's fixed facts (source, robot, policy, robot model
  and its DOF roles) as a JSON ``std_msgs/String``;
- ``regard/<node>/console/command``: one console command (:mod:`regard.console.commands`, the
  same JSON a page sends; a ``source`` field names the console), carried out at once on the
  transport's thread exactly as a local console's command (a robot stop goes straight to the
  robot stage) and recorded on ``/runtime/control`` with the console's name; the answer is the
  page's ``ack`` or ``error`` object as JSON.

Like the local console, the relay reads the bus's latest values and bounded event queues and
never taps the bus, so the session's loop pays nothing for it; a slow network slows the relay's
thread, never the session. Each round starts right after a tick of the session's 100-Hz loop
(:class:`regard.runtime.slack.TickSlack`), so it never holds the interpreter when one is due.
While no console listens (the subscriptions' liveliness tokens say so), a round only empties
the event queues.

Anyone who reaches the session's Zenoh endpoints can send commands: they are loopback-only by
default; open them to a lab's network with Zenoh's own TLS and access control (see the
transport's documentation), as for any other stream.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from typing import TYPE_CHECKING, Any

from regard.console.commands import CommandError, execute, parse_command
from regard.console.feed import EVENT_TOPICS
from regard.errors import ConfigError
from regard.runtime.control import SessionControls
from regard.runtime.encoding import to_json
from regard.runtime.slack import WAIT_S, TickSlack
from regard.transport.base import COMPLETE, DEFAULT_QOS, Handle, Publisher, Transport
from regard.transport.ros_types import RosTypes, ros_types

if TYPE_CHECKING:
    from regard.runtime.session import Session

__all__ = [
    "BUS_TOPIC",
    "BUS_TYPE",
    "STATUS_TOPIC",
    "STATUS_TYPE",
    "ConsoleRelay",
    "command_key",
    "info_key",
]

logger = logging.getLogger(__name__)

BUS_TOPIC = "/regard/console/bus"
BUS_TYPE = "regard_msgs/msg/BusMessage"
STATUS_TOPIC = "/regard/console/status"
STATUS_TYPE = "regard_msgs/msg/SessionStatus"
STRING = "std_msgs/msg/String"

MAX_SOURCE_CHARS = 64
"""The longest console name recorded with a command."""


def command_key(node: str) -> str:
    """The query key of ``node``'s console commands."""
    return f"regard/{node}/console/command"


def info_key(node: str) -> str:
    """The query key of ``node``'s fixed facts."""
    return f"regard/{node}/console/info"


def session_info(session: Session) -> dict[str, Any]:
    """What a page shows of a session that does not change while it runs (the same facts
    :func:`regard.console.launch.serve_session` gives a local page; that module needs the
    web server, which a session publishing on Zenoh may not have installed)."""
    cfg = session.config
    model = session.animation.model
    return {
        "source": cfg.source,
        "robot": cfg.robot,
        "policy": cfg.policy,
        "model": model.name,
        # DOF -> [role, sign]: what the page's virtual head moves (001 §IV-D)
        "roles": {d.name: [d.role, d.role_sign] for d in model.dofs if d.role is not None},
        "recorded": False,
        "person_id": session.person_id,
    }


class ConsoleRelay:
    """Sends a session's console feed on a transport and carries out remote commands.

    Parameters
    ----------
    session
        The session shown and steered.
    transport
        Where to send (the session's own Zenoh transport).
    node
        The session's node name: the queries' keys are ``regard/<node>/console/...``.
    rate_hz
        Rounds per second (0.5-60; 10: the console's own rate).
    types
        Message types (the shared Humble store when ``None``).
    """

    def __init__(
        self,
        session: Session,
        transport: Transport,
        *,
        node: str = "regard",
        rate_hz: float = 10.0,
        types: RosTypes | None = None,
    ) -> None:
        if not 0.5 <= rate_hz <= 60.0:
            raise ConfigError(f"console relay rate {rate_hz} Hz is not in 0.5-60 Hz")
        self.session = session
        self.transport = transport
        self.node = node
        self.rate_hz = float(rate_hz)
        self.types = types or ros_types()
        self.info = session_info(session)
        bridge = getattr(session, "bridge", None)
        self.origin_ns = getattr(bridge, "origin_ns", None) or time.time_ns()
        self._controls = SessionControls(session, source="remote console")
        self._events = {topic: session.bus.subscribe(topic, maxlen=256) for topic in EVENT_TOPICS}
        self._sent: dict[str, object] = {}
        self.refresh_s = 1.0
        """Every value is sent again this often, s, for consoles that joined since."""
        self._refreshed_at = -float("inf")
        self._lock = threading.Lock()
        self._bus: Publisher = transport.publisher(BUS_TOPIC, BUS_TYPE, COMPLETE)
        self._status: Publisher = transport.publisher(STATUS_TOPIC, STATUS_TYPE, DEFAULT_QOS)
        self._handles: list[Handle] = [
            transport.queryable(command_key(node), self._answer_command),
            transport.queryable(info_key(node), self._answer_info),
        ]
        self._watchers: set[str] | None = None
        self._watch_lock = threading.Lock()
        pattern = getattr(transport, "publisher_tokens", None)
        if callable(pattern):  # who listens: rounds are skipped while nobody does
            self._watchers = set()
            self._handles.append(
                transport.watch(pattern(STATUS_TOPIC, STATUS_TYPE, "MS"), self._on_watcher)
            )
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.rounds = 0
        """Rounds sent."""
        self.messages = 0
        """Bus messages sent."""
        self.commands = 0
        """Remote commands carried out."""
        self.failed = 0
        """Rounds that could not be sent (logged)."""

    # ---------------------------------------------------------------- sending

    def _stamp(self, t: float) -> int:
        return self.origin_ns + round(t * 1e9)

    def _put_bus(self, topic: str, t: float, payload: object) -> None:
        stamp = self._stamp(t)
        message = self.types.new(
            BUS_TYPE,
            header=self.types.header(stamp, "base_link"),
            topic=topic,
            t=float(t),
            data=json.dumps(to_json(payload), allow_nan=False),
        )
        self._bus.put(self.types.serialize(message, BUS_TYPE), timestamp_ns=stamp)
        self.messages += 1

    def _on_watcher(self, name: str, alive: bool) -> None:
        # its own lock: a round holds the relay's while it sends, and Zenoh's threads must
        # never wait on a send
        with self._watch_lock:
            assert self._watchers is not None
            if alive:
                self._watchers.add(name)
                self._refreshed_at = -float("inf")  # a new console: send everything
            else:
                self._watchers.discard(name)

    @property
    def watched(self) -> bool:
        """Whether a console (or any subscriber of the status) listens; always ``True`` on a
        transport without liveliness."""
        with self._watch_lock:
            return self._watchers is None or bool(self._watchers)

    def tick(self) -> None:
        """One round: what changed on the bus (every value, once per :attr:`refresh_s` and
        when a console joins), every new event, then the status; nothing while nobody
        listens."""
        with self._lock:
            bus = self.session.bus
            now = time.monotonic()
            refresh = now - self._refreshed_at >= self.refresh_s
            if refresh:  # a console that joined late gets the values that seldom change
                self._refreshed_at = now
            events: list[tuple[str, float, object]] = []
            for topic, subscription in self._events.items():
                events += [(topic, e.t, e.payload) for e in subscription.drain()]
            if not self.watched:  # nobody to send to: the queues are drained, nothing encoded
                return
            for topic in list(bus.counts):
                if topic in self._events:
                    continue
                envelope = bus.latest(topic)
                if envelope is None or (not refresh and self._sent.get(topic) is envelope):
                    continue
                self._sent[topic] = envelope
                self._put_bus(topic, envelope.t, envelope.payload)
            for topic, t, payload in sorted(events, key=lambda e: e[1]):
                self._put_bus(topic, t, payload)
            self._put_status()
            self.rounds += 1

    def _put_status(self) -> None:
        controls = self._controls
        facts = controls.facts()
        t = float(facts["t"])
        positions = dict(self.session.robot.state().positions)
        stamp = self._stamp(t)
        message = self.types.new(
            STATUS_TYPE,
            header=self.types.header(stamp, "base_link"),
            t=t,
            facts=json.dumps(to_json(facts), allow_nan=False),
            layers=controls.active_layers(t),
            names=list(positions),
            positions=_floats(positions.values()),
        )
        self._status.put(self.types.serialize(message, STATUS_TYPE), timestamp_ns=stamp)

    def _run(self) -> None:
        period = 1.0 / self.rate_hz
        slack: TickSlack | None = getattr(self.session, "slack", None)
        while not self._stop.wait(period):
            if slack is not None:  # right after a tick of the 100-Hz loop, as a local console
                slack.wait(WAIT_S)
            try:
                self.tick()
            except Exception as exc:  # the transport closed with the session, or a bad value
                self.failed += 1
                if getattr(self.transport, "closed", False):
                    return
                logger.warning("console relay round failed: %s", exc)

    def start(self) -> ConsoleRelay:
        """Send on a background thread until :meth:`close`."""
        if self._thread is None:
            self._thread = threading.Thread(
                target=self._run, name="regard-console-relay", daemon=True
            )
            self._thread.start()
        return self

    # ---------------------------------------------------------------- answering

    def _string(self, text: str) -> bytes:
        return self.types.serialize(self.types.new(STRING, data=text), STRING)

    def _answer_info(self, request: bytes) -> bytes:
        return self._string(json.dumps(to_json(self.info)))

    def _answer_command(self, request: bytes) -> bytes:
        reply: dict[str, Any]
        try:
            text = str(self.types.deserialize(request, STRING).data) if request else ""
            command = parse_command(text)
            source = json.loads(text).get("source")
            controls = self._controls
            if isinstance(source, str) and source.strip():
                name = "".join(c for c in source if c.isprintable())[:MAX_SOURCE_CHARS]
                controls = SessionControls(self.session, source=f"remote console {name}")
            execute(command, controls)
        except CommandError as exc:
            reply = {"type": "error", "ok": False, "error": str(exc)}
        except Exception as exc:  # a bad request or a failing control is answered, not raised
            logger.exception("remote console command failed")
            reply = {"type": "error", "ok": False, "error": f"command failed: {exc}"}
        else:
            self.commands += 1
            reply = {"type": "ack", "ok": True, "command": command.name}
        return self._string(json.dumps(reply))

    def close(self) -> None:
        """Stop sending and answering; safe to call twice."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)
            self._thread = None
        for handle in self._handles:
            handle.close()
        self._handles = []
        with self._lock:
            for publisher in (self._bus, self._status):
                try:
                    publisher.close()
                except Exception as exc:  # gone with the transport
                    logger.debug("closing a relay publisher: %r", exc)


def _floats(values: Any) -> Any:
    import numpy as np

    return np.fromiter((float(v) for v in values), dtype=np.float64)
