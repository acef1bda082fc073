"""``regard run`` guiding a customer, its table, ``regard report`` and ``regard replay`` of it."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from regard.cli.main import build_app

runner = CliRunner()
SHOP = ["run", "--source", "sim:shop", "--policy", "heuristic", "--seed", "0"]


def _run(*args: str) -> tuple[int, str]:
    result = runner.invoke(build_app(), list(args), env={"COLUMNS": "200"})
    return result.exit_code, result.output


@pytest.mark.slow
def test_run_prints_the_guided_trip_and_report_and_replay_show_it(tmp_path: Path) -> None:
    code, out = _run(*SHOP, "--duration", "60", "--out", str(tmp_path))
    assert code == 0, out
    assert "guided trips" in out
    row = next(line for line in out.splitlines() if "batteries" in line and "home" in line)
    assert "(1.5, 1.2) -> (10.6, 1.9)" in row and "9.1" in row and "yes" in row
    [recording] = tmp_path.glob("*.mcap")
    code, out = _run("report", str(recording), "--out", str(tmp_path / "page.html"))
    assert code == 0, out
    assert "batteries" in out and "report:" in out
    assert "Guiding (002)" in (tmp_path / "page.html").read_text()
    code, out = _run("replay", str(recording))
    assert code == 0, out
    assert "guided trips" in out and "reproduces the recorded outputs exactly" in out


@pytest.mark.slow
def test_no_guide_answers_in_words_only(tmp_path: Path) -> None:
    code, out = _run(*SHOP, "--duration", "40", "--no-guide", "--no-record")
    assert code == 0, out
    assert "guided trips" not in out
    row = next(line for line in out.splitlines() if line.lstrip().startswith("conversations"))
    assert "answered" in row and "guided" not in row


def test_report_of_a_missing_recording_fails_clearly(tmp_path: Path) -> None:
    result = runner.invoke(build_app(), ["report", str(tmp_path / "nope.mcap")])
    assert result.exit_code == 2
    assert "nope.mcap" in result.output
