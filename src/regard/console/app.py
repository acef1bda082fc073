"""The console's web app (Starlette, ASGI): the page, its WebSocket and a small HTTP API.

Routes
------
``GET /``
    The page (static HTML, CSS and JavaScript shipped in ``regard/data/console``; nothing is
    fetched from the internet).
``GET /api/state``
    The latest ``update`` message (JSON), for scripts.
``GET /api/history``
    The ``history`` message: session facts, plot history, recent events.
``GET /api/frame.jpg``
    The camera's latest image with its overlay (404 when the source has no camera).
``POST /api/command``
    One command (:mod:`regard.console.commands`); ``{"ok": true}`` or ``{"ok": false,
    "error": ...}`` with status 400.
``WS /ws``
    ``history`` once, then an ``update`` at the console's rate; accepts the same commands and
    answers each with ``ack`` or ``error``.

Updates are built once per console period and offered to every client; a client still busy
receiving the previous one misses this one (counted in :attr:`ConsoleApp.dropped`), so a slow
or stalled browser holds at most one pending update and never slows the others or the
session. With no page connected only the history a page is sent first is kept up
(:meth:`ConsoleFeed.idle`).
On a live session the console does its work in the slack of the 100-Hz animation and robot
loop (:class:`regard.runtime.slack.TickSlack`): each update, and each camera image a page asks
for, is built right after a tick has ended, so the console never holds the interpreter when
a tick falls due.

Security: with a token, every request and WebSocket must carry it (``?token=``, an
``Authorization: Bearer`` header, or the cookie the page sets), or it is refused (401 or a
close with code 4401). A WebSocket or POST whose ``Origin`` is another site is refused, so a
page elsewhere in the operator's browser cannot steer the robot.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import json
import logging
from collections import deque
from collections.abc import AsyncIterator, Callable
from importlib.resources import files
from typing import Any, TypeVar
from urllib.parse import urlsplit

from starlette.applications import Starlette
from starlette.requests import HTTPConnection, Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from regard.console.commands import CommandError, Controls, execute, parse_command
from regard.console.feed import ConsoleFeed
from regard.runtime.slack import WAIT_S, TickSlack

__all__ = ["TOKEN_COOKIE", "ConsoleApp"]

logger = logging.getLogger(__name__)

_T = TypeVar("_T")

TOKEN_COOKIE = "regard_console_token"
"""The cookie the page is given once it has been opened with the right ``?token=``."""

UNAUTHORISED_CLOSE = 4401
"""WebSocket close code for a missing or wrong token."""


class _Client:
    """One connected page: the newest update waiting for it and its command replies."""

    def __init__(self) -> None:
        self.update: str | None = None
        self.replies: deque[str] = deque(maxlen=16)
        self.ready = asyncio.Event()
        self.dropped = 0


class ConsoleApp:
    """The ASGI app over a feed and a session's controls.

    Parameters
    ----------
    feed
        What is shown.
    controls
        What the commands act on.
    token
        Required on every request when not ``None``.
    rate_hz
        Updates per second pushed to each page (the console's bounded rate).
    slack
        The live session's real-time loop, whose slack the console works in; ``None`` (a
        recording) works whenever its period is up.
    """

    SLACK_WAIT_S = WAIT_S
    """The longest the console waits for a tick to end before working anyway (s): a paused
    or ended session has no ticks."""

    def __init__(
        self,
        feed: ConsoleFeed,
        controls: Controls,
        *,
        token: str | None = None,
        rate_hz: float = 10.0,
        slack: TickSlack | None = None,
    ) -> None:
        self.feed = feed
        self.slack = slack
        self.controls = controls
        self.token = token
        self.rate_hz = float(rate_hz)
        self.latest: dict[str, Any] | None = None
        self._clients: set[_Client] = set()
        self.dropped = 0
        """Updates a slow page missed, all pages together."""
        self.commands = 0
        """Commands carried out."""
        static = files("regard") / "data" / "console"
        self._static = str(static)
        self.app = Starlette(
            routes=[
                Route("/", self._index),
                Route("/api/state", self._state),
                Route("/api/history", self._history),
                Route("/api/frame.jpg", self._frame),
                Route("/api/command", self._command, methods=["POST"]),
                WebSocketRoute("/ws", self._socket),
                Mount("/static", app=StaticFiles(directory=self._static), name="static"),
            ],
            lifespan=self._lifespan,
        )

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] in ("http", "websocket") and not self._authorised(HTTPConnection(scope)):
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": UNAUTHORISED_CLOSE})
                return
            response = JSONResponse({"ok": False, "error": "missing or wrong token"}, 401)
            await response(scope, receive, send)
            return
        await self.app(scope, receive, send)

    # ---------------------------------------------------------------- security

    def _authorised(self, connection: HTTPConnection) -> bool:
        if self.token is None:
            return True
        offered = connection.query_params.get("token") or connection.cookies.get(TOKEN_COOKIE)
        header = connection.headers.get("authorization", "")
        if header.lower().startswith("bearer "):
            offered = header[7:].strip()
        return offered is not None and hmac.compare_digest(offered.encode(), self.token.encode())

    @staticmethod
    def _same_origin(connection: HTTPConnection) -> bool:
        origin = connection.headers.get("origin")
        if origin is None:  # not a browser page (a script, curl): the token guards it
            return True
        return urlsplit(origin).netloc == connection.headers.get("host", "")

    # ---------------------------------------------------------------- HTTP

    async def _index(self, request: Request) -> Response:
        response: Response = FileResponse(f"{self._static}/index.html")
        if self.token is not None:
            response.set_cookie(TOKEN_COOKIE, self.token, httponly=True, samesite="strict")
        return response

    async def _state(self, request: Request) -> Response:
        if not self._clients:  # no page keeps it fresh: sample now (on the console's loop)
            self.latest = self.feed.sample()
        return JSONResponse(self.latest)

    async def _history(self, request: Request) -> Response:
        await self._after_tick()
        return Response(self.feed.history_text(), media_type="application/json")

    async def _frame(self, request: Request) -> Response:
        frame = await asyncio.to_thread(self._in_slack, self.feed.frame)  # off the loop
        if frame is None:
            return JSONResponse({"ok": False, "error": "no camera image"}, 404)
        return Response(frame[1], media_type="image/jpeg", headers={"Cache-Control": "no-store"})

    async def _command(self, request: Request) -> Response:
        if not self._same_origin(request):
            return JSONResponse({"ok": False, "error": "cross-site request refused"}, 403)
        body = await request.body()
        reply = await self._run(body)
        return JSONResponse(reply, 200 if reply["ok"] else 400)

    async def _run(self, message: str | bytes) -> dict[str, Any]:
        try:
            command = parse_command(message)
            await asyncio.to_thread(execute, command, self.controls)
        except CommandError as exc:
            return {"type": "error", "ok": False, "error": str(exc)}
        except Exception as exc:  # a failing control must not take the console down
            logger.exception("console command failed")
            return {"type": "error", "ok": False, "error": f"command failed: {exc}"}
        self.commands += 1
        return {"type": "ack", "ok": True, "command": command.name}

    # ---------------------------------------------------------------- WebSocket

    async def _socket(self, websocket: WebSocket) -> None:
        if not self._same_origin(websocket):
            await websocket.close(code=1008)
            return
        await websocket.accept()
        client = _Client()
        self._clients.add(client)
        sender = asyncio.create_task(self._send_to(websocket, client))
        try:
            await self._after_tick()
            await websocket.send_text(self.feed.history_text())
            while True:
                message = await websocket.receive_text()
                client.replies.append(json.dumps(await self._run(message)))
                client.ready.set()
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            self._clients.discard(client)
            sender.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await sender

    async def _send_to(self, websocket: WebSocket, client: _Client) -> None:
        with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):
            while True:
                await client.ready.wait()
                client.ready.clear()
                while client.replies:
                    await websocket.send_text(client.replies.popleft())
                update, client.update = client.update, None
                if update is not None:
                    await websocket.send_text(update)

    def _broadcast(self) -> None:
        if not self._clients:  # nobody to show it to: keep the history only
            self.feed.idle()
            return
        update = self.feed.sample()
        self.latest = update
        text = json.dumps(update)
        for client in self._clients:
            if client.update is not None:  # still busy with the last one: it misses it
                client.dropped += 1
                self.dropped += 1
            client.update = text
            client.ready.set()

    def _in_slack(self, work: Callable[[], _T]) -> _T:
        """``work()`` right after the real-time loop's next tick (at once without one)."""
        if self.slack is not None:
            self.slack.wait(self.SLACK_WAIT_S)
        return work()

    async def _after_tick(self) -> None:
        """Return right after the real-time loop's next tick (waited for off the loop), so that
        what the caller does next on the loop falls in the tick's slack."""
        if self.slack is not None:
            await asyncio.to_thread(self.slack.wait, self.SLACK_WAIT_S)

    async def _tick(self) -> None:
        period = 1.0 / self.rate_hz
        loop = asyncio.get_running_loop()
        while True:
            due = loop.time() + period
            await self._after_tick()
            try:
                self._broadcast()
            except Exception:  # never let one bad sample end the console
                logger.exception("console update failed")
            await asyncio.sleep(max(0.0, due - loop.time()))

    @contextlib.asynccontextmanager
    async def _lifespan(self, app: Starlette) -> AsyncIterator[None]:
        task = asyncio.create_task(self._tick())
        try:
            yield
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
