"""The operator console on another machine: a session watched and steered over Zenoh.

``regard ui --zenoh-connect tcp/HOST:7447`` serves the same page as ``regard run --ui`` for a
session running elsewhere with ``--publish zenoh`` (its :class:`~regard.console.relay.
ConsoleRelay` sends what the page needs). :class:`RemoteSession` subscribes to the relay's
streams and plays their messages onto a local :class:`~regard.runtime.bus.Bus` in the JSON
form a recording holds, which :class:`~regard.console.feed.ConsoleFeed` shows as it shows a
recording; the session's live facts, layers and robot positions come from its status stream.
:class:`RemoteControls` sends the page's commands to the session as queries and raises the
session's refusal (or its silence) as a :class:`~regard.console.commands.CommandError`, so the
page's ``ack`` means the session carried the command out.

A session that goes away (its publishers' liveliness tokens vanish, a crash included) is
listed as ``peer-lost session`` among the page's events and the page says ``session lost``;
when it comes back, ``peer-joined``. A session whose status stops arriving for
``stale_after_s`` while its tokens live (a hung process, a cut network) is shown as not
connected too.

The page's own security is the local console's: loopback by default, a token beyond it.
"""

from __future__ import annotations

import json
import logging
import socket
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

from regard.console.commands import CommandError
from regard.console.feed import EVENT_TOPICS, ConsoleFeed
from regard.console.relay import (
    BUS_TOPIC,
    BUS_TYPE,
    STATUS_TOPIC,
    STATUS_TYPE,
    STRING,
    command_key,
    info_key,
)
from regard.errors import ConfigError
from regard.runtime.bus import Bus
from regard.transport.base import COMPLETE, Handle, Sample, Transport
from regard.transport.ros_types import RosTypes, ros_types

__all__ = ["RemoteControls", "RemoteSession", "remote_feed", "serve_remote"]

logger = logging.getLogger(__name__)


class RemoteSession:
    """A session on another machine, mirrored onto a local bus.

    Parameters
    ----------
    transport
        Where the session publishes.
    node
        The session's node name (``regard run --node``; ``regard`` by default).
    stale_after_s
        A session whose status has not arrived for this long is shown as not connected, s.
    clock
        Monotonic seconds (for the staleness; injectable in tests).
    """

    def __init__(
        self,
        transport: Transport,
        node: str = "regard",
        *,
        stale_after_s: float = 2.0,
        clock: Callable[[], float] = time.monotonic,
        types: RosTypes | None = None,
    ) -> None:
        if not stale_after_s > 0:
            raise ConfigError(f"stale_after_s={stale_after_s} must be > 0")
        self.transport = transport
        self.node = node
        self.stale_after_s = float(stale_after_s)
        self.types = types or ros_types()
        self._clock = clock
        self.bus = Bus()
        self._lock = threading.Lock()
        self._status: dict[str, Any] | None = None
        self._status_at = -float("inf")
        self._publishers: set[str] = set()
        self._last: dict[str, tuple[float, str]] = {}
        self.received = 0
        """Bus messages received."""
        self.undecodable = 0
        """Samples dropped because they could not be decoded."""
        self._handles: list[Handle] = [
            transport.subscribe(BUS_TOPIC, BUS_TYPE, self._on_bus, COMPLETE),
            transport.subscribe(STATUS_TOPIC, STATUS_TYPE, self._on_status),
        ]
        self._watching = False

    def watch(self) -> RemoteSession:
        """Follow the session's liveliness from now on (``peer-joined``/``peer-lost`` events on
        the local bus: call it once whatever reads those events has subscribed)."""
        pattern = getattr(self.transport, "publisher_tokens", None)
        if callable(pattern) and not self._watching:
            self._watching = True
            self._handles.append(
                self.transport.watch(pattern(STATUS_TOPIC, STATUS_TYPE), self._on_token)
            )
        return self

    # ---------------------------------------------------------------- receiving

    def _on_bus(self, sample: Sample) -> None:
        try:
            message = self.types.deserialize(sample.data, BUS_TYPE)
            data = json.loads(str(message.data))
        except Exception as exc:  # dropped and counted, never raised into Zenoh
            self.undecodable += 1
            logger.warning("dropped an undecodable console message: %s", exc)
            return
        topic, t, raw = str(message.topic), float(message.t), str(message.data)
        with self._lock:
            if topic not in EVENT_TOPICS:  # every event counts; a repeated value is seen
                if self._last.get(topic) == (t, raw):
                    return
                self._last[topic] = (t, raw)
        self.received += 1
        self.bus.publish(topic, t, data, publish_ns=sample.source_timestamp_ns)

    def _on_status(self, sample: Sample) -> None:
        try:
            message = self.types.deserialize(sample.data, STATUS_TYPE)
            facts = json.loads(str(message.facts))
            status = {
                "t": float(message.t),
                "facts": facts if isinstance(facts, dict) else {},
                "layers": [str(name) for name in message.layers],
                "positions": {
                    str(n): float(p) for n, p in zip(message.names, message.positions, strict=True)
                },
            }
        except Exception as exc:
            self.undecodable += 1
            logger.warning("dropped an undecodable session status: %s", exc)
            return
        with self._lock:
            self._status = status
            self._status_at = self._clock()

    def _on_token(self, name: str, alive: bool) -> None:
        with self._lock:
            known = name in self._publishers
            if alive == known:
                return
            if alive:
                self._publishers.add(name)
            else:
                self._publishers.discard(name)
            t = float(self._status["t"]) if self._status is not None else 0.0
        kind = "peer-joined" if alive else "peer-lost"
        event = {"t": t, "kind": kind, "stage": "session", "message": self.node}
        self.bus.publish("/runtime/health", t, event)

    # ---------------------------------------------------------------- what the feed reads

    @property
    def connected(self) -> bool:
        """Whether the session's status arrives (and, once :meth:`watch` follows its
        liveliness, its publisher is alive)."""
        with self._lock:
            fresh = self._clock() - self._status_at <= self.stale_after_s
            alive = bool(self._publishers) or not self._watching
        return fresh and alive

    def facts(self) -> dict[str, Any]:
        """The session's live facts, with ``remote``: the node, whether it is connected and how
        old its latest status is (s)."""
        with self._lock:
            status = self._status
            age = self._clock() - self._status_at
        facts = dict(status["facts"]) if status is not None else {"t": 0.0}
        facts["remote"] = {
            "node": self.node,
            "connected": self.connected,
            "status_age_s": age if status is not None else None,
        }
        return facts

    def layers(self, t: float) -> list[str]:
        """The animation layers active in the latest status."""
        with self._lock:
            return list(self._status["layers"]) if self._status is not None else []

    def positions(self) -> dict[str, float]:
        """The robot's DOF positions in the latest status."""
        with self._lock:
            return dict(self._status["positions"]) if self._status is not None else {}

    def info(self, timeout_s: float = 10.0) -> dict[str, Any]:
        """The session's fixed facts, asked until it answers or ``timeout_s`` has passed.

        Raises
        ------
        ConfigError
            If no session ``node`` answered in time.
        """
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            answers = self.transport.query(info_key(self.node), b"", min(1.0, max(remaining, 0.1)))
            for answer in answers:
                try:
                    info = json.loads(str(self.types.deserialize(answer, STRING).data))
                except Exception as exc:
                    logger.warning("a bad answer to %s: %s", info_key(self.node), exc)
                    continue
                if isinstance(info, dict):
                    return info
            if time.monotonic() >= deadline:
                raise ConfigError(
                    f"no session {self.node!r} answered on {info_key(self.node)} within "
                    f"{timeout_s:g} s: is it running with --publish zenoh --node {self.node}, "
                    "and do the Zenoh endpoints reach it (--zenoh-connect)?"
                )
            time.sleep(0.2)

    def controls(self, timeout_s: float = 2.0, source: str | None = None) -> RemoteControls:
        """The session's controls, sent on this transport."""
        return RemoteControls(self.transport, self.node, timeout_s=timeout_s, source=source)

    def close(self) -> None:
        """Unsubscribe."""
        for handle in self._handles:
            handle.close()
        self._handles = []


class RemoteControls:
    """The console's commands, carried out by a session on another machine.

    Each command is one query on ``regard/<node>/console/command``; it returns once the session
    has carried it out, and raises :class:`~regard.console.commands.CommandError` with the
    session's reason when it refused, or when no session answered within ``timeout_s``.
    ``source`` (default this machine's name) is recorded with every command.
    """

    def __init__(
        self,
        transport: Transport,
        node: str = "regard",
        *,
        timeout_s: float = 2.0,
        source: str | None = None,
        types: RosTypes | None = None,
    ) -> None:
        self.transport = transport
        self.node = node
        self.timeout_s = float(timeout_s)
        self.source = source if source is not None else socket.gethostname()
        self.types = types or ros_types()

    def _send(self, command: Mapping[str, Any]) -> None:
        text = json.dumps({**command, "source": self.source})
        payload = self.types.serialize(self.types.new(STRING, data=text), STRING)
        answers = self.transport.query(command_key(self.node), payload, self.timeout_s)
        if not answers:
            raise CommandError(
                f"session {self.node!r} did not answer within {self.timeout_s:g} s "
                "(has it ended, or lost the network?)"
            )
        for answer in answers:
            try:
                reply = json.loads(str(self.types.deserialize(answer, STRING).data))
            except Exception as exc:
                raise CommandError(f"session {self.node!r} sent a bad answer: {exc}") from None
            if not isinstance(reply, dict) or not reply.get("ok"):
                error = reply.get("error") if isinstance(reply, dict) else reply
                raise CommandError(f"session {self.node!r}: {error}")

    def set_goal(self, goal: str) -> None:
        self._send({"command": "goal", "goal": goal})

    def pause(self) -> None:
        self._send({"command": "pause"})

    def resume(self) -> None:
        self._send({"command": "resume"})

    def stop(self) -> None:
        self._send({"command": "stop"})

    def robot_stop(self) -> None:
        self._send({"command": "robot_stop"})

    def robot_release(self) -> None:
        self._send({"command": "robot_release"})

    def mark(self, note: str) -> None:
        self._send({"command": "mark", "note": note})


def remote_feed(remote: RemoteSession, info: Mapping[str, Any]) -> ConsoleFeed:
    """The console's feed over a mirrored session."""
    shown = {**info, "remote": remote.node}
    feed = ConsoleFeed(
        remote.bus,
        person_id=str(info.get("person_id", "p0")),
        info=shown,
        facts=remote.facts,
        layers=remote.layers,
        positions=remote.positions,
    )
    remote.watch()  # now that the feed lists health events, the session's arrival among them
    return feed


def serve_remote(
    transport: Transport,
    node: str = "regard",
    *,
    host: str = "127.0.0.1",
    port: int = 8765,
    token: str | None = None,
    rate_hz: float = 10.0,
    wait_s: float = 10.0,
    command_timeout_s: float = 5.0,
) -> tuple[Any, RemoteSession]:
    """Start a console on the session ``node`` reached through ``transport``; returns the
    started :class:`~regard.console.server.ConsoleServer` and the :class:`RemoteSession`.

    Raises
    ------
    ConfigError
        If no such session answers within ``wait_s``, or the server cannot listen.
    """
    from regard.console.server import ConsoleServer

    remote = RemoteSession(transport, node)
    try:
        info = remote.info(wait_s)
        feed = remote_feed(remote, info)
        controls = remote.controls(command_timeout_s)
        server = ConsoleServer(feed, controls, host=host, port=port, token=token, rate_hz=rate_hz)
        server.start()
    except BaseException:
        remote.close()
        raise
    return server, remote
