"""The console's web app in-process (Starlette's test client): routes, token, origin, commands."""

from __future__ import annotations

import pytest

pytest.importorskip("starlette")
pytest.importorskip("httpx2")

from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from regard.console.app import TOKEN_COOKIE, ConsoleApp
from regard.console.commands import ReadOnlyControls
from regard.console.feed import ConsoleFeed
from regard.runtime.bus import Bus
from regard.types import BehaviorLevels

from .test_commands import RecordingControls

TOKEN = "a-long-enough-test-token-0123"


def _app(token: str | None = None, controls: object | None = None) -> tuple[ConsoleApp, Bus]:
    bus = Bus()
    feed = ConsoleFeed(bus, info={"source": "test"})
    app = ConsoleApp(feed, controls or RecordingControls(), token=token, rate_hz=50.0)  # type: ignore[arg-type]
    return app, bus


def test_page_and_static_files_are_served() -> None:
    app, _ = _app()
    with TestClient(app) as client:
        page = client.get("/")
        assert page.status_code == 200 and "regard console" in page.text
        assert "http://" not in page.text.replace("http://www.w3.org", "")  # nothing external
        for asset in ("/static/console.js", "/static/console.css"):
            assert client.get(asset).status_code == 200
        assert client.get("/api/frame.jpg").status_code == 404


def test_commands_over_http_are_checked_and_carried_out() -> None:
    controls = RecordingControls()
    app, _ = _app(controls=controls)
    with TestClient(app) as client:
        ok = client.post("/api/command", content='{"command": "goal", "goal": "high"}')
        assert ok.status_code == 200 and ok.json() == {"type": "ack", "ok": True, "command": "goal"}
        bad = client.post("/api/command", content='{"command": "goal", "goal": "max"}')
        assert bad.status_code == 400 and "unknown goal 'max'" in bad.json()["error"]
        junk = client.post("/api/command", content=b"\xff\xfe")
        assert junk.status_code == 400
    assert controls.calls == [("set_goal", "high")]


def test_the_websocket_sends_history_then_updates_and_answers_commands() -> None:
    controls = RecordingControls()
    app, bus = _app(controls=controls)
    bus.publish("/levels", 1.0, BehaviorLevels(head=2))
    with TestClient(app) as client, client.websocket_connect("/ws") as socket:
        history = socket.receive_json()
        assert history["type"] == "history" and history["info"] == {"source": "test"}
        socket.send_text('{"command": "robot_stop"}')
        socket.send_text('{"command": "nonsense"}')
        replies: list[dict[str, object]] = []
        update = None
        while len(replies) < 2 or update is None:
            message = socket.receive_json()
            if message["type"] == "update":
                update = message
            else:
                replies.append(message)
        assert replies[0] == {"type": "ack", "ok": True, "command": "robot_stop"}
        assert replies[1]["type"] == "error" and "unknown command 'nonsense'" in str(replies[1])
        assert update["levels"]["head"] == 2
    assert controls.calls == [("robot_stop", None)]


def test_a_recording_cannot_be_steered() -> None:
    app, _ = _app(controls=ReadOnlyControls())
    with TestClient(app) as client:
        reply = client.post("/api/command", content='{"command": "robot_stop"}')
        assert reply.status_code == 400 and "recorded session" in reply.json()["error"]


def test_without_the_token_everything_is_refused() -> None:
    controls = RecordingControls()
    app, _ = _app(token=TOKEN, controls=controls)
    with TestClient(app) as client:
        for path in ("/", "/api/state", "/static/console.js"):
            assert client.get(path).status_code == 401
        assert client.get("/api/state", params={"token": "wrong" * 5}).status_code == 401
        refused = client.post("/api/command", content='{"command": "robot_stop"}')
        assert refused.status_code == 401
        with pytest.raises(WebSocketDisconnect) as closed, client.websocket_connect("/ws") as ws:
            ws.receive_json()
        assert closed.value.code == 4401
    assert controls.calls == []


def test_with_the_token_in_the_query_a_header_or_the_cookie() -> None:
    app, _ = _app(token=TOKEN)
    with TestClient(app) as client:
        page = client.get("/", params={"token": TOKEN})
        assert page.status_code == 200 and TOKEN_COOKIE in page.headers["set-cookie"]
        assert client.get("/api/state").status_code == 200  # the cookie now
    with TestClient(app) as client:
        headers = {"Authorization": f"Bearer {TOKEN}"}
        assert client.get("/api/state", headers=headers).status_code == 200
        with client.websocket_connect(f"/ws?token={TOKEN}") as socket:
            assert socket.receive_json()["type"] == "history"


def test_a_page_from_another_site_cannot_send_commands() -> None:
    controls = RecordingControls()
    app, _ = _app(controls=controls)
    with TestClient(app) as client:
        evil = {"Origin": "http://evil.example"}
        reply = client.post("/api/command", content='{"command": "stop"}', headers=evil)
        assert reply.status_code == 403
        with (
            pytest.raises(WebSocketDisconnect),
            client.websocket_connect("/ws", headers=evil) as ws,
        ):
            ws.receive_json()
    assert controls.calls == []


def test_updates_wait_for_the_real_time_loop_to_finish_a_tick() -> None:
    """On a live session an update is built right after a tick ends, never in between."""
    import time

    from regard.runtime.slack import TickSlack

    slack = TickSlack()
    bus = Bus()
    feed = ConsoleFeed(bus, info={"source": "test"})
    app = ConsoleApp(feed, RecordingControls(), rate_hz=50.0, slack=slack)  # type: ignore[arg-type]
    app.SLACK_WAIT_S = 30.0  # no tick, no update (for as long as the test looks)
    built: list[float] = []
    broadcast = app._broadcast

    def timed() -> None:
        built.append(time.monotonic())
        broadcast()

    app._broadcast = timed  # type: ignore[method-assign]
    with TestClient(app):
        deadline = time.monotonic() + 30.0  # generous: a loaded machine starts threads late
        while slack.waiting == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.2)
        assert built == []  # waiting for a tick
        ended = time.monotonic()
        while not built and time.monotonic() < deadline:  # a tick ends while it waits
            if slack.waiting:
                slack.tick_done()
            time.sleep(0.01)
        assert built and built[0] >= ended
        time.sleep(0.2)
        assert len(built) == 1  # and it waits for the next tick again
        app.SLACK_WAIT_S = 0.05
        while slack.waiting:  # let the wait under way end, so that the app can stop
            slack.tick_done()
            time.sleep(0.01)
