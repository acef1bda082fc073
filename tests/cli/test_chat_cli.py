"""``regard chat`` and ``regard run --voice`` through the console script and typer's runner."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from regard.cli.main import build_app
from regard.runtime.recorder import read_recording

runner = CliRunner()
REGARD = Path(sys.executable).with_name("regard")


def _chat(text: str, *args: str) -> tuple[int, str]:
    result = runner.invoke(build_app(), ["chat", *args], input=text)
    return result.exit_code, result.output


def test_typed_chat_prints_intents_slots_and_replies() -> None:
    code, out = _chat("where can I find the milk?\nwhat time is it\n\n")
    assert code == 0, out
    lines = out.splitlines()
    assert lines[0].startswith("regard chat (shop: ")
    assert lines[1].startswith("robot> ")  # the greeting
    assert "you> where can I find the milk?" in lines
    info = next(line for line in lines if "intent product_location" in line)
    assert "slots product=milk" in info and "sentiment neutral" in info
    assert any("aisle 3" in line for line in lines if line.startswith("robot> "))
    assert "robot> Follow me, I will show you the milk." in lines
    route = next(line for line in lines if "guiding to milk:" in line)
    assert route.strip().startswith("guiding to milk: (1.5, 1.2) -> ")
    assert "robot> Here we are: the milk." in lines
    assert any("intent time" in line for line in lines)


def test_negative_feedback_is_apologised_for() -> None:
    code, out = _chat("this is useless, I hate it\n", "--no-guide")
    assert code == 0, out
    assert "sentiment negative" in out
    reply = next(line for line in out.splitlines()[2:] if line.startswith("robot> "))
    assert reply.startswith("robot> Sorry")


def test_listen_without_a_model_says_what_to_download(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("VOSK_MODEL_PATH", raising=False)
    code, out = _chat("", "--listen")
    assert code == 2
    assert "speech recognition needs a Vosk model: download a Vosk model from" in out
    code, out = _chat("", "--wav", "x.wav", "--vosk-model", "/nonexistent/model")
    assert code == 2 and "Vosk model folder /nonexistent/model does not exist" in out


def test_unknown_domain() -> None:
    code, out = _chat("", "--domain", "zoo")
    assert code == 2 and "no bundled dialogue domain 'zoo'" in out


@pytest.mark.slow
def test_chat_console_script_smoke() -> None:
    result = subprocess.run(
        [str(REGARD), "chat", "--no-guide"],
        input="tell me about the solar car\n",
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "intent exhibit_introduction" in result.stdout
    assert "exhibit=solar car" in result.stdout


def test_chat_speaks_with_espeak_when_asked() -> None:
    """--voice synthesises every reply with espeak-ng; on a machine without an output device
    the line is reported as not spoken (the test machines have none), never a crash."""
    pytest.importorskip("pyttsx3")
    code, out = _chat("hello\n", "--voice", "--no-guide")
    assert code == 0, out
    assert out.count("robot> ") == 2


@pytest.mark.slow
def test_run_with_a_silent_voice_records_the_lines(tmp_path: Path) -> None:
    result = runner.invoke(
        build_app(),
        [
            "run",
            "--source",
            "sim:shop",
            "--policy",
            "heuristic",
            "--duration",
            "20",
            "--voice",
            "silent",
            "--out",
            str(tmp_path),
        ],
    )
    assert result.exit_code == 0, result.output
    [recording] = tmp_path.glob("*.mcap")
    lines = read_recording(recording).of("/speech/voice")
    assert lines and all(m.data["duration_s"] > 0 for m in lines)
    replay = runner.invoke(build_app(), ["replay", str(recording)])
    assert replay.exit_code == 0, replay.output


def test_run_rejects_an_unknown_voice() -> None:
    result = runner.invoke(build_app(), ["run", "--voice", "shout", "--no-record"])
    assert result.exit_code == 2 and "SessionConfig.voice='shout'" in result.output
