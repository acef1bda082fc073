"""Smoke test of bench/remote_console.py: a short run completes and prints its figures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_bench_remote_console_smoke() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "bench.remote_console", "--commands", "5"],
        cwd=ROOT, capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.count("added by the hop") == 2
    assert "local console (baseline)" in done.stdout
