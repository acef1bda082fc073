"""The console in a real browser: it loads, plots a running session, and steers it."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("uvicorn")

from regard.behavior.modulation.goals import Goal
from regard.console.launch import serve_session
from regard.runtime.config import SessionConfig
from regard.runtime.session import Session
from regard.runtime.summary import SessionSummary

pytestmark = pytest.mark.slow


def _until(condition: Callable[[], bool], timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("condition not met in time")
        time.sleep(0.05)


@pytest.fixture
def live(tmp_path: Path) -> Iterator[tuple[Session, Any, dict[str, SessionSummary]]]:
    """A wall-clock session of the reading scene on the virtual head, with its console."""
    config = SessionConfig(
        source="sim:reading",
        clock="wall",
        speed=2.0,
        duration_s=120.0,
        seed=4,
        policy="heuristic",
        robot="browser",
        out_dir=str(tmp_path),
        goals=((0.0, "low"),),
    )
    session = Session(config)
    server = serve_session(session, port=0, rate_hz=10.0)
    result: dict[str, SessionSummary] = {}
    thread = threading.Thread(target=lambda: result.update(summary=session.run()), daemon=True)
    thread.start()
    try:
        yield session, server, result
    finally:
        session.stop()
        thread.join(20.0)
        server.stop()


def test_the_page_shows_the_session_and_steers_it(
    browser: Any, live: tuple[Session, Any, dict[str, SessionSummary]], screenshot_dir: Path
) -> None:
    session, server, result = live
    page = browser.new_page(viewport={"width": 1400, "height": 1100})
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(server.url)
    page.wait_for_function("document.getElementById('status').textContent === 'live'")
    # the plots grow as the session runs
    page.wait_for_function("+(document.getElementById('plot-levels').dataset.points || 0) > 0")
    page.wait_for_function(
        "+(document.getElementById('plot-dgei').dataset.points || 0) > 3", timeout=30000
    )
    first = int(page.get_attribute("#plot-dgei", "data-points") or 0)
    page.wait_for_function(f"+(document.getElementById('plot-dgei').dataset.points || 0) > {first}")
    assert page.locator("#people tbody tr").count() >= 1
    # the goal chosen on the page reaches the runtime
    page.click("button[data-goal=high]")
    _until(lambda: session.goals.at(session.clock.now())[0] is Goal.HIGH)
    page.wait_for_function("document.getElementById('goal').textContent === 'high'")
    # a mark with a note
    page.fill("#mark-note", "participant laughed")
    page.click("#mark-form button")
    page.wait_for_function("document.getElementById('events').textContent.includes('laughed')")
    page.screenshot(path=str(screenshot_dir / "console-live.png"), full_page=True)
    # robot stop: every motor at rest, at once, and the page says so
    neutral = session.animation.model.neutral_pose()
    page.click("#robot-stop")
    _until(lambda: session.robot_stage.halted, 5.0)
    assert session.robot.state().positions == neutral
    time.sleep(0.3)
    assert session.robot.state().positions == neutral  # and it stays there
    page.wait_for_function("document.getElementById('status').textContent === 'robot stopped'")
    shown = page.evaluate("window.regardConsole.last.motor")
    assert shown == pytest.approx(neutral)  # the virtual head shows the robot at rest
    page.screenshot(path=str(screenshot_dir / "console-robot-stopped.png"), full_page=True)
    # ending the session from the page
    page.on("dialog", lambda dialog: dialog.accept())
    page.click("#stop")
    _until(lambda: "summary" in result, 20.0)
    assert result["summary"].interrupted
    assert errors == []
    page.close()


def test_a_console_with_a_token_refuses_a_page_without_it(browser: Any, tmp_path: Path) -> None:
    session = Session(
        SessionConfig(source="sim:seated", duration_s=1.0, record=False, policy="heuristic")
    )
    token = "a-long-enough-test-token-0123"
    server = serve_session(session, port=0, token=token)
    try:
        page = browser.new_page()
        refused = page.goto(server.url.split("?")[0])
        assert refused is not None and refused.status == 401
        page.goto(server.url)
        page.wait_for_function("document.getElementById('status').textContent === 'live'")
        reply = page.request.post(
            f"http://127.0.0.1:{server.port}/api/command",
            data='{"command": "goal", "goal": "high"}',
            headers={"Authorization": "Bearer wrong-token-wrong-token"},
        )
        assert reply.status == 401
        page.close()
    finally:
        server.stop()
        session.close()
