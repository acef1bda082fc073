"""A console fed over a transport: the relay beside a session, the mirror, the remote controls.

In one process on :class:`~regard.transport.inproc.InProcessTransport` (the multi-process test
on Zenoh is ``tests/transport/test_remote_console.py``).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("rosbags")

from regard.console.commands import CommandError
from regard.console.feed import ConsoleFeed
from regard.console.relay import (
    BUS_TOPIC,
    BUS_TYPE,
    STRING,
    ConsoleRelay,
    command_key,
    info_key,
)
from regard.console.remote_feed import RemoteControls, RemoteSession, remote_feed
from regard.errors import ConfigError
from regard.runtime.config import SessionConfig
from regard.runtime.recorder import read_recording
from regard.runtime.session import Session
from regard.transport.inproc import InProcessTransport
from regard.transport.ros_types import ros_types
from tests.console.operator import Operator


def _session(tmp_path: Path, **overrides: object) -> Session:
    config = SessionConfig(
        source="sim:seated",
        duration_s=6.0,
        seed=3,
        policy="heuristic",
        out_dir=str(tmp_path),
        goals=((0.0, "low"),),
    ).replace(**overrides)
    return Session(config)


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


@pytest.mark.slow
def test_the_remote_page_shows_the_session_and_its_commands_reach_it(tmp_path: Path) -> None:
    session = _session(tmp_path, source="sim:shop")
    transport = InProcessTransport()
    relay = ConsoleRelay(session, transport, node="hall")
    remote = RemoteSession(transport, "hall")
    info = remote.info(timeout_s=1.0)
    feed = remote_feed(remote, info)
    local = ConsoleFeed(session.bus, positions=lambda: session.robot.state().positions)
    controls = remote.controls(source="laptop")
    seen: dict[str, Any] = {}

    def look(key: str) -> Callable[[float], None]:
        def act(t: float) -> None:
            relay.tick()
            seen[key] = feed.sample()
            seen[f"{key} here"] = local.sample()

        return act

    session.stages.append(
        Operator(
            {
                2.0: look("early"),
                2.5: lambda t: controls.set_goal("high"),
                3.0: lambda t: controls.robot_stop(),
                3.5: lambda t: controls.mark("from the hall"),
                4.0: look("stopped"),
                4.5: lambda t: controls.robot_release(),
                5.0: look("released"),
            }
        )
    )
    summary = session.run()
    relay.close()
    assert info["model"] == session.animation.model.name and info["source"] == "sim:shop"
    assert feed.history()["info"]["remote"] == "hall"

    early = seen["early"]
    assert early["facts"]["t"] == pytest.approx(2.0)
    assert early["facts"]["remote"]["connected"] is True
    assert early["people"], "the scene should hold the shop's visitors"
    # the same page as a console in the session's own process
    for key in ("early", "stopped", "released"):
        here = seen[f"{key} here"]
        for part in ("people", "levels", "selection", "motor", "points"):
            assert seen[key][part] == here[part], (key, part)
    assert set(early["points"]) >= {"/dgei", "/engagement"}

    stopped = seen["stopped"]
    assert stopped["facts"]["robot_stopped"] is True  # the session's own facts say so
    assert stopped["facts"]["phase"]["goal"] == "high"
    assert stopped["motor"] == session.animation.model.neutral_pose()  # at rest, at once
    events = [
        (e["topic"], e["data"].get("command") or e["data"].get("note")) for e in stopped["events"]
    ]
    assert ("/runtime/control", "goal") in events
    assert ("/runtime/control", "robot_stop") in events
    assert ("/events/mark", "from the hall") in events
    assert seen["released"]["facts"]["robot_stopped"] is False

    # the session's recording holds every command, with the remote console's name
    assert summary.recording is not None
    recording = read_recording(summary.recording)
    commands = [(m.data["command"], m.data["source"]) for m in recording.of("/runtime/control")]
    assert commands == [
        ("goal", "remote console laptop"),
        ("robot_stop", "remote console laptop"),
        ("robot_release", "remote console laptop"),
    ]
    goals = [(m.data["goal"], m.data["source"]) for m in recording.of("/goal")]
    assert goals[-1] == ("high", "api")
    assert [m.data["note"] for m in recording.of("/events/mark")] == ["from the hall"]
    assert relay.commands == 4


def test_a_bad_command_is_refused_with_the_sessions_reason(tmp_path: Path) -> None:
    session = _session(tmp_path, record=False)
    transport = InProcessTransport()
    relay = ConsoleRelay(session, transport, node="hall")
    controls = RemoteControls(transport, "hall")
    with pytest.raises(CommandError, match="unknown goal 'max'"):
        controls.set_goal("max")
    types = ros_types()
    garbage = transport.query(command_key("hall"), b"\x00\x01\x00\x00\xff")
    assert json.loads(types.deserialize(garbage[0], STRING).data)["ok"] is False
    with pytest.raises(CommandError, match="session 'elsewhere' did not answer"):
        RemoteControls(transport, "elsewhere", timeout_s=0.05).robot_stop()
    relay.close()
    session.close()


def test_no_session_to_watch_is_a_clear_error() -> None:
    remote = RemoteSession(InProcessTransport(), "nobody")
    with pytest.raises(
        ConfigError, match="no session 'nobody' answered on regard/nobody/console/info"
    ):
        remote.info(timeout_s=0.05)


def test_a_silent_session_is_shown_lost_and_repeats_are_not_new(tmp_path: Path) -> None:
    session = _session(tmp_path, record=False)
    transport = InProcessTransport()
    relay = ConsoleRelay(session, transport, node="hall")
    clock = Clock()
    remote = RemoteSession(transport, "hall", stale_after_s=2.0, clock=clock)
    session.bus.publish("/levels", 0.5, {"head": 2, "navigation": 2, "gesture": 1, "volume": 3})
    relay.tick()
    assert remote.connected and remote.received == 1
    relay._refreshed_at = -float("inf")  # the next round repeats every value
    relay.tick()
    assert remote.received == 1  # a repeat is not a new message for the plots
    clock.now = 2.5
    assert not remote.connected and remote.facts()["remote"]["connected"] is False
    relay.tick()
    assert remote.connected
    relay.close()
    session.close()


def test_undecodable_messages_are_dropped_and_counted() -> None:
    transport = InProcessTransport()
    remote = RemoteSession(transport, "hall")
    transport.publisher(BUS_TOPIC, BUS_TYPE).put(b"\x00\x01\x00\x00garbage")
    types = ros_types()
    message = types.new(
        BUS_TYPE, header=types.header(0, ""), topic="/levels", t=0.0, data="{not json"
    )
    transport.publisher(BUS_TOPIC, BUS_TYPE).put(types.serialize(message, BUS_TYPE))
    assert remote.undecodable == 2 and remote.bus.latest("/levels") is None
    assert transport.query(info_key("hall")) == []


@pytest.mark.slow
def test_on_zenoh_the_relay_sends_only_while_a_console_listens(tmp_path: Path) -> None:
    pytest.importorskip("zenoh")
    import socket
    import time

    from regard.transport.zenoh_transport import ZenohConfig, ZenohTransport

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    session = _session(tmp_path, record=False)
    session.bus.publish("/levels", 0.5, {"head": 2, "navigation": 2, "gesture": 1, "volume": 3})
    here = ZenohTransport(ZenohConfig(listen=(f"tcp/127.0.0.1:{port}",), node_name="session"))
    there = ZenohTransport(ZenohConfig(connect=(f"tcp/127.0.0.1:{port}",), node_name="console"))
    try:
        relay = ConsoleRelay(session, here, node="hall")
        relay.tick()
        assert not relay.watched and relay.messages == 0
        remote = RemoteSession(there, "hall")
        deadline = time.monotonic() + 20
        while not relay.watched and time.monotonic() < deadline:
            time.sleep(0.05)
        assert relay.watched
        relay.tick()
        assert relay.messages == 1
        while remote.bus.latest("/levels") is None and time.monotonic() < deadline:
            time.sleep(0.05)
        levels = remote.bus.latest("/levels")
        assert levels is not None and levels.payload["volume"] == 3 and levels.t == 0.5
        assert levels.publish_ns is not None  # the session's timestamp travels with it
        remote.close()
        while relay.watched and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not relay.watched  # the console left: the relay goes quiet again
        relay.close()
    finally:
        there.close()
        here.close()
        session.close()
