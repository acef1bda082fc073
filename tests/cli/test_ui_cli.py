"""``regard run --ui`` and ``regard ui``: the console from the command line."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from typer.testing import CliRunner

from regard.cli.main import build_app

runner = CliRunner()
REGARD = Path(sys.executable).with_name("regard")
INTERRUPTIBLE_REGARD = [
    sys.executable,
    "-c",
    "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "from regard.cli.main import main; sys.argv[0] = 'regard'; main()",
]
"""``regard`` that Ctrl-C interrupts even when the tests run with SIGINT ignored (a background
job of a shell without job control: its children inherit the ignored signal, and Python then
installs no handler)."""


def test_run_ui_serves_the_console_while_the_session_runs(tmp_path: Path) -> None:
    args = [
        "run",
        "--ui",
        "--ui-port",
        "0",
        "--clock",
        "simulated",
        "--duration",
        "3",
        "--policy",
        "heuristic",
        "--no-record",
    ]
    result = runner.invoke(build_app(), args)
    assert result.exit_code == 0, result.output
    assert "console: http://127.0.0.1:" in result.output


def test_a_short_console_token_is_a_usage_error() -> None:
    args = [
        "run",
        "--ui",
        "--ui-port",
        "0",
        "--ui-token",
        "short",
        "--duration",
        "1",
        "--no-record",
    ]
    result = runner.invoke(build_app(), args)
    assert result.exit_code == 2
    assert "at least 16 characters" in " ".join(result.output.split())


def test_ui_of_a_missing_recording_is_an_error(tmp_path: Path) -> None:
    result = runner.invoke(build_app(), ["ui", str(tmp_path / "missing.mcap"), "--port", "0"])
    assert result.exit_code == 2
    assert "missing.mcap" in "".join(result.output.split())


@pytest.mark.slow
def test_ui_plays_a_recording_until_interrupted(tmp_path: Path) -> None:
    args = ["run", "--duration", "4", "--policy", "heuristic", "--out", str(tmp_path)]
    assert runner.invoke(build_app(), args).exit_code == 0
    [recording] = tmp_path.glob("*.mcap")
    process = subprocess.Popen(
        [*INTERRUPTIBLE_REGARD, "ui", str(recording), "--port", "0", "--speed", "20"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout is not None
        line = process.stdout.readline()
        assert line.startswith("console: http://127.0.0.1:"), line
        url = line.split()[1]
        deadline = time.monotonic() + 20
        while True:
            with urllib.request.urlopen(url.rstrip("/") + "/api/state") as reply:
                facts = json.load(reply).get("facts", {})
            if facts.get("finished") or time.monotonic() > deadline:
                break
            time.sleep(0.2)
        assert facts["recorded"] and facts["finished"] and facts["t"] == 4.0
        process.send_signal(signal.SIGINT)
        assert process.wait(10) == 0
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
        process.communicate()
