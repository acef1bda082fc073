"""Every command: errors on stderr, unwrapped and escaped, status 2; outputs checked before the
work; unreadable input files reported, never a traceback. Independent of the terminal width."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner, Result

from regard.cli.console import check_output_dir, check_output_file, escape
from regard.cli.main import build_app
from regard.errors import RegardError


def invoke(*args: str, columns: str | None = None) -> Result:
    env = None if columns is None else {"COLUMNS": columns}
    return CliRunner().invoke(build_app(), list(args), env=env)


def clean_error(result: Result, code: int = 2) -> str:
    """stderr, after checking the status and that no exception escaped the command."""
    assert result.exit_code == code, (result.stdout, result.stderr, result.exception)
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "Traceback" not in result.output
    return result.stderr


@pytest.mark.parametrize("columns", ["20", "40", "300"])
def test_an_error_is_one_unwrapped_line_on_stderr(tmp_path: Path, columns: str) -> None:
    """A long path is never broken over lines (it could not be copied), at any width."""
    deep = tmp_path / ("a-rather-long-folder-name-" * 4) / "answers.csv"
    err = clean_error(invoke("questionnaire", str(deep), "--subscale", "a=q1", columns=columns))
    assert f"error: {deep}: no such questionnaire file\n" in err


@pytest.mark.parametrize(
    "args",
    [
        pytest.param(["run", "--config", "missing.toml"], id="run"),
        pytest.param(["animate", "read", "--model", "no-such-model"], id="animate"),
        pytest.param(["questionnaire", "missing.csv", "--subscale", "a=q1"], id="questionnaire"),
        pytest.param(["dgei", "missing.csv"], id="dgei"),
        pytest.param(["attention", "--config", "missing.toml"], id="attention"),
        pytest.param(["train", "--config", "missing.toml"], id="train"),
        pytest.param(["replay", "missing.mcap"], id="replay"),
        pytest.param(["export", "missing.mcap"], id="export"),
        pytest.param(["sim", "scene", "park"], id="sim"),
        pytest.param(["evaluate", "detection", "--frames", "all"], id="evaluate"),
        pytest.param(["experiment", "03"], id="experiment"),
    ],
)
def test_input_errors_go_to_stderr_with_status_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, args: list[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    result = invoke(*args)
    err = clean_error(result)
    assert err.startswith("error: ") or "\nerror: " in err
    assert "error:" not in result.stdout


def test_usage_errors_are_unwrapped_too() -> None:
    err = clean_error(invoke("run", "--goal", "soon:high", columns="30"))
    assert "error: Invalid value for --goal: 'soon:high' is not START:GOAL" in err
    assert "╭" not in err  # no panel that wraps at the terminal's width


def test_markup_in_paths_and_messages_prints_as_itself(tmp_path: Path) -> None:
    """``r[/x]y`` as a folder must not raise MarkupError; ``[session]`` must not vanish."""
    out = tmp_path / "r[/x]y"
    result = invoke("run", "--duration", "2", "--policy", "heuristic", "--out", str(out))
    assert result.exit_code == 0, result.output
    assert len(list(out.glob("*.mcap"))) == 1
    assert str(out) in " ".join(result.stdout.split())
    config = tmp_path / "br[ack]ets.toml"
    config.write_text("[session]\nduratio_s = 3\n")
    err = clean_error(invoke("run", "--config", str(config)))
    assert f"{config} [session]: unknown field(s) duratio_s" in err


@pytest.mark.parametrize(
    ("args", "what"),
    [
        pytest.param(["dgei", "--example", "--out", "{file}"], "--out folder", id="dgei"),
        pytest.param(["calibrate-aois", "{csv}", "--out", "{dir}"], "AOI file", id="calibrate"),
        pytest.param(
            ["sim", "participant", "--out", "{file}/x.csv"], "--out file", id="sim-participant"
        ),
        pytest.param(["sim", "scene", "shop", "--out", "{dir}"], "--out file", id="sim-scene"),
        pytest.param(["animate", "read", "--out", "{file}"], "--out folder", id="animate"),
        pytest.param(["attention", "--plot", "{file}/p.png"], "--plot file", id="attention"),
        pytest.param(["attention", "--csv", "{dir}"], "--csv file", id="attention-csv"),
        pytest.param(["run", "--out", "{file}"], "recording folder", id="run"),
        pytest.param(["demo", "--out", "{file}/deeper"], "demo folder", id="demo"),
        pytest.param(["evaluate", "detection", "--json", "{dir}"], "--json file", id="evaluate"),
        pytest.param(["train", "--out", "{file}"], "--out folder", id="train"),
        pytest.param(["experiment", "02", "--out", "{file}"], "--out folder", id="experiment"),
        pytest.param(["export", "{mcap}", "--out", "{file}"], "export folder", id="export"),
    ],
)
@pytest.mark.slow
def test_an_unwritable_output_is_reported_before_the_work(
    tmp_path: Path, args: list[str], what: str
) -> None:
    file = tmp_path / "a-file"
    file.write_text("x")
    folder = tmp_path / "a-folder"
    folder.mkdir()
    csv = tmp_path / "cal.csv"
    csv.write_text("t,yaw_deg,pitch_deg,aoi\n0,0,0,robot_head\n")
    mcap = tmp_path / "s.mcap"
    mcap.write_bytes(b"")
    filled = [a.format(file=file, dir=folder, csv=csv, mcap=mcap) if "{" in a else a for a in args]
    err = clean_error(invoke(*filled))
    assert f"error: {what}" in err and str(tmp_path) in err
    assert "is a file" in err or "is a directory" in err


def test_output_checks() -> None:
    with pytest.raises(RegardError, match="is a file, not a directory"):
        check_output_dir(Path(__file__) / "sub")
    with pytest.raises(RegardError, match="is a directory, not a file"):
        check_output_file(Path(__file__).parent)
    assert escape("br[ack]ets") == "br\\[ack]ets"


NOT_UTF8 = "duration_s = 3 # caf\xe9\n".encode("latin-1")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        pytest.param(["run", "--config", "{bad}"], "not UTF-8 text", id="run-latin1"),
        pytest.param(["run", "--config", "{dir}"], "is a directory", id="run-dir"),
        pytest.param(["attention", "--profile", "{bad}"], "not UTF-8 text", id="profile"),
        pytest.param(["attention", "--config", "{dir}"], "is a directory", id="attention-dir"),
        pytest.param(["animate", "read", "--model", "{bad}"], "not UTF-8 text", id="model"),
        pytest.param(["dgei", "--example", "--aois", "{bad}"], "not UTF-8 text", id="aois"),
        pytest.param(["dgei", "--example", "--aois", "{dir}"], "is a directory", id="aois-dir"),
        pytest.param(["dgei", "{bad}"], "not UTF-8 text", id="gaze-csv"),
        pytest.param(
            ["questionnaire", "{bad}", "--subscale", "a=q1"], "not UTF-8 text", id="questionnaire"
        ),
        pytest.param(
            ["questionnaire", "{dir}", "--subscale", "a=q1"],
            "cannot be read",
            id="questionnaire-dir",
        ),
        pytest.param(
            ["evaluate", "detection", "--casting", "{bad}"], "not UTF-8 text", id="casting"
        ),
        pytest.param(["train", "--config", "{bad}"], "not UTF-8 text", id="train"),
    ],
)
def test_unreadable_input_files_are_clean_errors(
    tmp_path: Path, args: list[str], message: str
) -> None:
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(NOT_UTF8)
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    filled = [a.format(bad=bad, dir=folder) if "{" in a else a for a in args]
    err = clean_error(
        invoke(*filled, "--out", str(tmp_path / "o")) if args[0] == "dgei" else invoke(*filled)
    )
    assert message in err


@pytest.mark.slow
def test_a_csv_with_a_byte_order_mark_is_read(tmp_path: Path) -> None:
    gaze = tmp_path / "bom.csv"
    rows = "".join(f"{i / 30},robot_head\n" for i in range(90))
    gaze.write_text("t,aoi\n" + rows, encoding="utf-8-sig")
    result = invoke("dgei", str(gaze), "--summary", "--out", str(tmp_path / "o"))
    assert result.exit_code == 0, result.output
    answers = tmp_path / "answers.csv"
    answers.write_text("condition,q1\nA,1\nA,2\nA,3\nB,4\nB,5\nB,7\n", encoding="utf-8-sig")
    result = invoke("questionnaire", str(answers), "--subscale", "s=q1")
    assert result.exit_code == 0, result.output


WAIT_WITH_SIGINT_ON_ANOTHER_THREAD = """
import signal, sys, threading
from regard.cli.console import wait_until_interrupted
signal.signal(signal.SIGINT, signal.default_int_handler)
other = threading.Thread(target=threading.Event().wait, daemon=True)
other.start()  # before the mask below: it can take SIGINT, and the kernel must hand it there
signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
try:
    print("waiting", flush=True)  # in the try: SIGINT may come as soon as it is read
    wait_until_interrupted(0.05)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""


def test_ctrl_c_ends_the_wait_when_another_thread_takes_the_signal() -> None:
    """The main thread blocks SIGINT, so the kernel hands it to the other thread; the wait
    still ends (a wait without a timeout would block for ever)."""
    process = subprocess.Popen(
        [sys.executable, "-c", WAIT_WITH_SIGINT_ON_ANOTHER_THREAD],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout is not None
        assert process.stdout.readline().strip() == "waiting"
        process.send_signal(signal.SIGINT)
        output, _ = process.communicate(timeout=20)
    finally:
        if process.poll() is None:
            process.kill()
    assert output.strip() == "interrupted"
    assert process.returncode == 0
