"""``regard ui --zenoh-connect``: the console of a live session elsewhere, its usage errors."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest
from typer.testing import CliRunner

from regard.cli.main import build_app

runner = CliRunner()


def _said(output: str) -> str:
    return " ".join(output.split())


def test_ui_needs_a_recording_or_a_live_session() -> None:
    result = runner.invoke(build_app(), ["ui", "--port", "0"])
    assert result.exit_code == 2
    assert "give a recording to play, or --zenoh-connect ENDPOINT" in _said(result.output)


def test_ui_takes_a_recording_or_a_live_session_not_both(tmp_path: Path) -> None:
    args = ["ui", str(tmp_path / "a.mcap"), "--zenoh-connect", "tcp/127.0.0.1:7447"]
    result = runner.invoke(build_app(), args)
    assert result.exit_code == 2
    assert "give a recording or --zenoh-connect, not both" in _said(result.output)


def test_a_bad_endpoint_is_a_usage_error() -> None:
    pytest.importorskip("zenoh")
    result = runner.invoke(build_app(), ["ui", "--zenoh-connect", "127.0.0.1:7447"])
    assert result.exit_code == 2
    assert "is not PROTOCOL/ADDRESS" in _said(result.output)


@pytest.mark.slow
def test_no_session_answering_is_a_clear_error() -> None:
    pytest.importorskip("zenoh")
    pytest.importorskip("rosbags")
    pytest.importorskip("uvicorn")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    args = ["ui", "--zenoh-connect", f"tcp/127.0.0.1:{port}", "--node", "hall", "--wait", "0.3"]
    result = runner.invoke(build_app(), [*args, "--port", "0"])
    assert result.exit_code == 2, result.output
    assert "no session 'hall' answered on regard/hall/console/info" in _said(result.output)


def test_a_bad_namespace_is_a_usage_error() -> None:
    pytest.importorskip("zenoh")
    args = ["ui", "--zenoh-connect", "tcp/127.0.0.1:7447", "--zenoh-namespace", "bad ns"]
    result = runner.invoke(build_app(), args)
    assert result.exit_code == 2
    assert "'bad ns' is not a valid ROS topic name" in _said(result.output)
