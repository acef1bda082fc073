"""The console on another machine, with real processes on loopback.

A session (``regard run --publish zenoh``) and a console (``regard ui --zenoh-connect``) run as
two processes; this test is the operator's browser: it reads the console's HTTP API (and, where
Debian's Chromium is installed, drives the page itself), steers the session through it, and
checks that the session's recording holds every command. The session then ends: the console
must say so. Every process listens on 127.0.0.1 only, on free ports, and is killed at teardown.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")
pytest.importorskip("uvicorn")

from regard.runtime.recorder import read_recording

from .conftest import CHROMIUM, CHROMIUM_ARGS

pytestmark = pytest.mark.slow

LIMIT_S = 90.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def procs() -> Iterator[list[subprocess.Popen[bytes]]]:
    started: list[subprocess.Popen[bytes]] = []
    yield started
    for proc in started:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)


def _spawn(procs: list[subprocess.Popen[bytes]], args: list[str], log: Path) -> None:
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "RUST_LOG": "error"}
    with log.open("wb") as handle:
        procs.append(subprocess.Popen(args, stdout=handle, stderr=subprocess.STDOUT, env=env))


def _until(what: str, condition: Callable[[], Any], timeout_s: float = LIMIT_S) -> Any:
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.1)


def _get(url: str) -> Any:
    with urllib.request.urlopen(url, timeout=10) as response:
        return json.loads(response.read())


def _post(url: str, command: dict[str, Any]) -> tuple[int, dict[str, Any]]:
    request = urllib.request.Request(
        url, data=json.dumps(command).encode(), headers={"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def _browser() -> Any:
    """Playwright's sync API when Debian's Chromium is installed, else ``None``."""
    if not Path(CHROMIUM).exists():
        return None
    try:
        from playwright import sync_api
    except ImportError:
        return None
    return sync_api


def test_a_console_on_another_process_shows_and_steers_the_session(
    tmp_path: Path, procs: list[subprocess.Popen[bytes]]
) -> None:
    zenoh_port = _free_port()
    out = tmp_path / "runs"
    cli = [sys.executable, "-c", "from regard.cli.main import main; main()"]
    _spawn(
        procs,
        [*cli, "run", "--source", "sim:shop", "--clock", "wall", "--duration", str(LIMIT_S),
         "--policy", "heuristic", "--out", str(out), "--publish", "zenoh", "--node", "hall",
         "--zenoh-listen", f"tcp/127.0.0.1:{zenoh_port}"],
        tmp_path / "session.log",
    )  # fmt: skip
    session = procs[0]
    console_log = tmp_path / "console.log"
    _spawn(
        procs,
        [*cli, "ui", "--zenoh-connect", f"tcp/127.0.0.1:{zenoh_port}", "--node", "hall",
         "--port", "0", "--wait", str(LIMIT_S)],
        console_log,
    )  # fmt: skip

    def address() -> str | None:
        found = re.search(r"console: (http://127\.0\.0\.1:\d+/)", console_log.read_text())
        assert procs[1].poll() is None, console_log.read_text()
        return found.group(1) if found else None

    base = _until("the console's address", address)

    def state() -> dict[str, Any]:
        return _get(f"{base}api/state")  # type: ignore[no-any-return]

    # the page's feed is the remote session's: its people, its clock, its facts
    live = _until(
        "the session's people on the console",
        lambda: (
            (s := state()).get("people") and s["facts"].get("remote", {}).get("connected") and s
        ),
    )
    assert live["facts"]["remote"]["node"] == "hall" and live["facts"]["t"] > 0
    first_t = live["t"]
    _until("the session's time to advance", lambda: state()["t"] > first_t + 0.5)
    history = _get(f"{base}api/history")
    assert history["info"]["source"] == "sim:shop" and history["info"]["remote"] == "hall"

    # the goal chosen on the console reaches the session
    assert _post(f"{base}api/command", {"command": "goal", "goal": "high"}) == (
        200, {"type": "ack", "ok": True, "command": "goal"},
    )  # fmt: skip
    _until(
        "the new goal in the session's facts", lambda: state()["facts"]["phase"]["goal"] == "high"
    )
    assert _post(f"{base}api/command", {"command": "goal", "goal": "max"})[0] == 400

    sync_api = _browser()
    if sync_api is not None:
        with sync_api.sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            try:
                page = browser.new_page()
                errors: list[str] = []
                page.on("pageerror", lambda exc: errors.append(str(exc)))
                page.goto(base)
                page.wait_for_function("document.getElementById('status').textContent === 'live'")
                page.wait_for_function("document.querySelectorAll('#people tbody tr').length > 0")
                page.wait_for_function(
                    "+(document.getElementById('plot-dgei').dataset.points || 0) > 2",
                    timeout=30000,
                )
                page.click("#robot-stop")
                page.wait_for_function(
                    "document.getElementById('status').textContent === 'robot stopped'"
                )
                assert errors == []
            finally:
                browser.close()
    else:
        assert _post(f"{base}api/command", {"command": "robot_stop"})[0] == 200
    _until("the robot stopped, as the session reports", lambda: state()["facts"]["robot_stopped"])
    assert _post(f"{base}api/command", {"command": "mark", "note": "from the hall"})[0] == 200

    # the session ends: the console says so, and refuses commands it cannot deliver
    session.send_signal(signal.SIGTERM)
    session.wait(timeout=60)
    assert session.returncode in (0, 1), (tmp_path / "session.log").read_text()
    _until("the session lost", lambda: not state()["facts"]["remote"]["connected"])
    lost = _until(
        "the session's departure among the events",
        lambda: [
            e for e in _get(f"{base}api/history")["events"]
            if e["topic"] == "/runtime/health" and e["data"]["kind"] == "peer-lost"
        ],
    )  # fmt: skip
    assert lost[0]["data"]["stage"] == "session"
    status, reply = _post(f"{base}api/command", {"command": "robot_release"})
    assert status == 400 and "did not answer" in reply["error"]

    # the session's recording holds every command the remote console sent, with its name
    (recording,) = out.glob("session-*.mcap")
    rec = read_recording(recording)
    commands = [(m.data["command"], m.data["source"]) for m in rec.of("/runtime/control")]
    me = f"remote console {socket.gethostname()}"
    assert commands[:2] == [("goal", me), ("robot_stop", me)], commands
    assert [m.data["note"] for m in rec.of("/events/mark")] == ["from the hall"]
    goals = [m.data["goal"] for m in rec.of("/goal")]
    assert goals[-1] == "high"


def test_a_crashed_session_is_shown_lost(
    tmp_path: Path, procs: list[subprocess.Popen[bytes]]
) -> None:
    zenoh_port = _free_port()
    cli = [sys.executable, "-c", "from regard.cli.main import main; main()"]
    _spawn(
        procs,
        [*cli, "run", "--source", "sim:seated", "--clock", "wall", "--duration", str(LIMIT_S),
         "--policy", "heuristic", "--no-record", "--publish", "zenoh",
         "--zenoh-listen", f"tcp/127.0.0.1:{zenoh_port}"],
        tmp_path / "session.log",
    )  # fmt: skip
    console_log = tmp_path / "console.log"
    _spawn(
        procs,
        [*cli, "ui", "--zenoh-connect", f"tcp/127.0.0.1:{zenoh_port}", "--port", "0",
         "--wait", str(LIMIT_S)],
        console_log,
    )  # fmt: skip
    base = _until(
        "the console's address",
        lambda: (
            (m := re.search(r"console: (http://127\.0\.0\.1:\d+/)", console_log.read_text()))
            and m.group(1)
        ),
    )
    _until(
        "the session on the console",
        lambda: _get(f"{base}api/state").get("facts", {}).get("remote", {}).get("connected"),
    )
    procs[0].send_signal(signal.SIGKILL)  # no goodbye: the link drops with the process
    procs[0].wait(timeout=10)
    _until("the session lost", lambda: not _get(f"{base}api/state")["facts"]["remote"]["connected"])
    events = _get(f"{base}api/history")["events"]
    kinds = [e["data"]["kind"] for e in events if e["topic"] == "/runtime/health"]
    assert kinds[:1] == ["peer-joined"] and "peer-lost" in kinds, kinds
    assert procs[1].poll() is None  # the console stays up for the operator
