"""Serving the console: uvicorn on a thread of its own, loopback unless asked otherwise.

:class:`ConsoleServer` starts the web app (:class:`regard.console.app.ConsoleApp`) on its own
thread with its own event loop, so the session's loop and the console never wait for each
other; :meth:`ConsoleServer.stop` ends it. It listens on 127.0.0.1 by default. Any other
address (``--host 0.0.0.0`` to let a laptop on the lab's network watch) requires a token:
:func:`check_host` makes one when none is given, the command prints the address with it, and
every request and WebSocket without it is refused.
"""

from __future__ import annotations

import ipaddress
import logging
import secrets
import socket
import threading
import time
from typing import Any

from regard.console.app import ConsoleApp
from regard.console.commands import Controls
from regard.console.feed import ConsoleFeed
from regard.errors import ConfigError, DependencyNotInstalled
from regard.runtime.slack import TickSlack

__all__ = ["ConsoleServer", "check_host", "is_loopback"]

logger = logging.getLogger(__name__)


def is_loopback(host: str) -> bool:
    """Whether ``host`` is this machine only (127.0.0.0/8, ::1 or ``localhost``).

    Examples
    --------
    >>> is_loopback("127.0.0.1"), is_loopback("localhost"), is_loopback("0.0.0.0")
    (True, True, False)
    """
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_host(host: str, token: str | None) -> str | None:
    """The token the console requires on ``host``: ``token`` as given, a fresh one when
    ``host`` is beyond loopback and none was given, ``None`` on loopback without one.

    Raises
    ------
    ConfigError
        If a given token is too short to be safe (under 16 characters).
    """
    if token is not None and len(token) < 16:
        raise ConfigError("the console token must be at least 16 characters long")
    if token is None and not is_loopback(host):
        return secrets.token_urlsafe(24)
    return token


class ConsoleServer:
    """The console, served on a background thread.

    Parameters
    ----------
    feed, controls
        What it shows and what its commands act on.
    host, port
        Where it listens; port 0 picks a free one (:attr:`port` tells which).
    token
        Required on every request; see :func:`check_host`.
    rate_hz
        Updates pushed per second.
    slack
        A live session's real-time loop, whose slack the console works in (see
        :class:`regard.console.app.ConsoleApp`).
    """

    def __init__(
        self,
        feed: ConsoleFeed,
        controls: Controls,
        *,
        host: str = "127.0.0.1",
        port: int = 8765,
        token: str | None = None,
        rate_hz: float = 10.0,
        slack: TickSlack | None = None,
    ) -> None:
        if not 0 <= port <= 65535:
            raise ConfigError(f"console port {port} is not in 0-65535")
        if not 0.5 <= rate_hz <= 60.0:
            raise ConfigError(f"console rate {rate_hz} Hz is not in 0.5-60 Hz")
        self.host = host
        self.token = check_host(host, token)
        self.app = ConsoleApp(feed, controls, token=self.token, rate_hz=rate_hz, slack=slack)
        self._port = port
        self._server: Any = None
        self._socket: socket.socket | None = None
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        """The port listened on (the real one once started, when 0 was asked)."""
        if self._socket is not None:
            return int(self._socket.getsockname()[1])
        return self._port

    @property
    def url(self) -> str:
        """The page's address, with the token when one is required."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        query = f"/?token={self.token}" if self.token else "/"
        return f"http://{host}:{self.port}{query}"

    def start(self, timeout_s: float = 10.0) -> ConsoleServer:
        """Start listening; returns once the socket is open.

        Raises
        ------
        DependencyNotInstalled
            Without uvicorn and starlette (the ``console`` extra).
        ConfigError
            If the server did not start (the port is taken, say).
        """
        try:
            import uvicorn
        except ImportError as exc:  # pragma: no cover - the extra is installed in the tests
            raise DependencyNotInstalled("uvicorn", "console", "the operator console") from exc
        family = socket.AF_INET6 if ":" in self.host else socket.AF_INET
        listener = socket.socket(family, socket.SOCK_STREAM)
        try:
            listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            listener.bind((self.host, self._port))
        except OSError as exc:
            listener.close()
            raise ConfigError(
                f"the console could not listen on {self.host}:{self._port}: {exc.strerror} "
                "(is the port in use? try --ui-port 0)"
            ) from None
        self._socket = listener
        # no per-message deflate: a few kB of JSON ten times a second need no compression,
        # and each connection's zlib state would cost the console's thread and its memory
        config = uvicorn.Config(
            self.app, log_level="warning", access_log=False, lifespan="on",
            ws_max_size=64 * 1024, ws_per_message_deflate=False,
        )  # fmt: skip
        self._server = server = uvicorn.Server(config)
        # on its own thread uvicorn leaves SIGINT and SIGTERM to the session's handlers
        self._thread = threading.Thread(
            target=self._serve, args=(server, listener), name="regard-console", daemon=True
        )
        self._thread.start()
        deadline = time.monotonic() + timeout_s
        while not server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                self.stop()
                raise ConfigError(f"the console did not start on {self.host}:{self.port}")
            time.sleep(0.01)
        logger.info("console at %s", self.url)
        return self

    @staticmethod
    def _serve(server: Any, listener: socket.socket) -> None:
        try:
            server.run(sockets=[listener])
        except SystemExit:  # uvicorn exits on a fatal start-up error; start() reports it
            logger.debug("console server exited at start")

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop listening and end the thread."""
        if self._server is not None:
            self._server.should_exit = True
        if self._thread is not None:
            self._thread.join(timeout_s)
            self._thread = None
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def __enter__(self) -> ConsoleServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
