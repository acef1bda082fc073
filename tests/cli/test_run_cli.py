"""``regard run / demo / replay / export`` through the console script and typer's runner."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from regard.cli.main import build_app

runner = CliRunner()
REGARD = Path(sys.executable).with_name("regard")


def _run(*args: str) -> tuple[int, str]:
    result = runner.invoke(build_app(), list(args))
    return result.exit_code, result.output


def test_run_help_documents_the_flags() -> None:
    """Help wraps at the terminal's width by design: the test pins the width it reads."""
    result = runner.invoke(build_app(), ["run", "--help"], env={"COLUMNS": "200"})
    code, out = result.exit_code, result.output
    assert code == 0
    for flag in ("--config", "--source", "--robot", "--clock", "--goal", "--outage", "--out"):
        assert flag in out
    assert "--dialogue" in out and "--no-dialogue" in out and "[dialogue]" in out


@pytest.mark.slow
def test_a_shop_session_converses_and_replay_and_export_cover_it(tmp_path: Path) -> None:
    """002's dialogue in ``regard run``: the table counts it, replay and export include it."""
    args = ["run", "--source", "sim:shop", "--policy", "heuristic", "--duration", "30"]
    code, out = _run(*args, "--out", str(tmp_path), "--seed", "0")
    assert code == 0, out
    row = next(line for line in out.splitlines() if line.lstrip().startswith("conversations"))
    assert "greeted 1" in row and "answered" in row
    [recording] = tmp_path.glob("*.mcap")
    code, out = _run("replay", str(recording))
    assert code == 0, out
    assert "/dialogue/state" in out and "/comfort" in out
    code, out = _run("export", str(recording), "--out", str(tmp_path / "csv"))
    assert code == 0, out
    header = (tmp_path / "csv" / "dialogue.csv").read_text().splitlines()[0]
    assert header.startswith("log_time_s,t,person_id,text,intent,volume,slots")
    code, out = _run(*args[:-1], "5", "--no-dialogue", "--no-record")
    assert code == 0, out
    row = next(line for line in out.splitlines() if line.lstrip().startswith("conversations"))
    assert row.split() == ["conversations", "-"]


@pytest.mark.slow
def test_run_records_and_replay_and_export_read_it(tmp_path: Path) -> None:
    code, out = _run(
        "run",
        "--policy",
        "heuristic",
        "--duration",
        "12",
        "--goal",
        "0:high",
        "--out",
        str(tmp_path),
        "--seed",
        "5",
    )
    assert code == 0, out
    assert "DGEI in band" in out
    recordings = list(tmp_path.glob("session-*-seed5.mcap"))
    assert len(recordings) == 1
    code, out = _run("replay", str(recordings[0]))
    assert code == 0, out
    assert "reproduces the recorded outputs exactly" in out
    code, out = _run("export", str(recordings[0]), "--to", "csv", "--out", str(tmp_path / "csv"))
    assert code == 0, out
    assert (tmp_path / "csv" / "dgei.csv").read_text().startswith("log_time_s,")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        pytest.param(["run", "--goal", "soon:high"], "is not START:GOAL", id="goal"),
        pytest.param(["run", "--robot", "nao", "--no-record"], "unknown robot 'nao'", id="robot"),
        pytest.param(["run", "--duration", "-3", "--no-record"], "duration_s=-3.0", id="range"),
        pytest.param(["replay", "missing.mcap"], "cannot open recording", id="replay"),
        pytest.param(["export", "missing.mcap"], "cannot open recording", id="export"),
    ],
)
def test_bad_input_is_a_clear_error(args: list[str], message: str) -> None:
    code, out = _run(*args)
    assert code == 2
    assert message in " ".join(out.split())


@pytest.mark.slow
def test_demo_through_the_console_script(tmp_path: Path) -> None:
    """What ``make demo`` runs, shortened: table, recording and report."""
    result = subprocess.run(
        [str(REGARD), "demo", "--duration", "9", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "DGEI in band" in result.stdout
    assert "states visited" in result.stdout
    assert "conversations" in result.stdout
    assert len(list(tmp_path.glob("*.mcap"))) == 1
    assert len(list(tmp_path.glob("*.html"))) == 1


@pytest.mark.slow
def test_sigkill_of_regard_run_loses_at_most_the_last_second(tmp_path: Path) -> None:
    """docs: conventions; a session killed with SIGKILL keeps all but (at most) its last second."""
    import os
    import signal
    import time

    from regard.runtime.recorder import read_recording

    child = subprocess.Popen(
        [
            str(REGARD),
            "run",
            "--clock",
            "wall",
            "--duration",
            "60",
            "--policy",
            "heuristic",
            "--source",
            "sim:reading",
            "--out",
            str(tmp_path),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        while not list(tmp_path.glob("*.mcap")) and time.monotonic() < deadline:
            time.sleep(0.05)
        opened = time.monotonic()  # the session clock started before the file was created
        time.sleep(3.0)
        ran_s = time.monotonic() - opened
        os.kill(child.pid, signal.SIGKILL)
        child.wait(10)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(10)
    rec = read_recording(next(tmp_path.glob("*.mcap")))
    assert not rec.complete
    assert {"/gaze", "/observations", "/motor", "/selection"} <= set(rec.topics())
    assert max(m.t for m in rec.messages) >= ran_s - 1.0


def test_run_reads_a_toml_config_and_flags_override_it(tmp_path: Path) -> None:
    config = tmp_path / "session.toml"
    config.write_text(
        '[session]\npolicy = "heuristic"\nduration_s = 30.0\ngoals = [[0.0, "medium"]]\n'
        f'out_dir = "{tmp_path / "runs"}"\n'
    )
    code, out = _run("run", "--config", str(config), "--duration", "6")
    assert code == 0, out
    assert "6 s in" in out  # the flag won over the file's 30 s
    assert "medium" in out
    assert len(list((tmp_path / "runs").glob("*.mcap"))) == 1
    config.write_text("[session]\nduraton_s = 3.0\n")
    code, out = _run("run", "--config", str(config))
    assert code == 2
    assert "unknown field(s) duraton_s" in out
