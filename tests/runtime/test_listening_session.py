"""A session that listens: voice activity from a WAV holds the robot's lines, heard words are
answered, and the replay feeds both back and reproduces the conversation exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from regard.dialogue.speech.audio import write_wav
from regard.dialogue.speech.listening import make_recognizer
from regard.dialogue.speech.recognizers import ScriptedRecognizer
from regard.errors import ConfigError
from regard.runtime.config import SessionConfig
from regard.runtime.dialogue_stage import DialogueStage
from regard.runtime.recorder import read_recording
from regard.runtime.replay import replay_recording
from regard.runtime.session import Session
from tests.dialogue.speech.synthetic import RATE, speech_like

# the person stays put: no guided trip (its own tests are in test_guiding_stage.py)
BASE = {
    "source": "sim:shop", "policy": "heuristic", "duration_s": 40.0, "step_s": 1.0,
    "guide": False,
}  # fmt: skip


def _dialogue_stage(session: Session) -> DialogueStage:
    return next(s for s in session.stages if isinstance(s, DialogueStage))


@pytest.mark.slow
def test_a_voice_in_the_room_holds_every_line(tmp_path: Path, rng: np.random.Generator) -> None:
    """Someone speaks from 5 to 25 s (synthetic voiced sound in room noise): the session records
    the voice activity and its dialogue says nothing in that turn (held lines wait or drop),
    then talks again; the replay reproduces it."""
    wav = write_wav(tmp_path / "room.wav", speech_like([(5.0, 25.0)], 40.0, rng), RATE)
    path = tmp_path / "listen.mcap"
    Session(SessionConfig(**BASE, listen=str(wav)), recording=path).run()
    recording = read_recording(path)
    changes = [(m.data["t"], m.data["active"]) for m in recording.of("/speech/activity")]
    assert changes[0][1] is True and 5.0 <= changes[0][0] <= 5.0 + 0.09 + 1 / 15  # onset, frame
    assert changes[1][1] is False and 25.0 <= changes[1][0] <= 25.6
    start, end = changes[0][0], changes[1][0]
    lines = [m.data["t"] for m in recording.of("/dialogue")]  # frame times, as the activity
    assert not [t for t in lines if start + 0.07 <= t < end]
    assert [t for t in lines if t >= end]
    result = replay_recording(path)
    assert result.equal, result.mismatches


@pytest.mark.slow
def test_heard_words_are_answered_and_replayed(tmp_path: Path) -> None:
    path = tmp_path / "heard.mcap"
    session = Session(SessionConfig(**BASE), recording=path)

    class Closing(ScriptedRecognizer):
        closed = False

        def close(self) -> None:
            self.closed = True

    listener = Closing(
        [(9.0, 10.0, "where can I find the coffee"), (20.0, 21.0, "what time is it")]
    )
    _dialogue_stage(session).recognizer = listener
    session.run()
    assert listener.closed  # the session's end releases the microphone
    recording = read_recording(path)
    heard = [m.data for m in recording.of("/speech/heard")]
    assert [h["text"] for h in heard] == ["where can I find the coffee", "what time is it"]
    assert all(h["speaker_guess"] and h["speaker_id"] for h in heard)
    answers = [m.data for m in recording.of("/dialogue") if m.data["intent"] == "time"]
    assert answers and answers[0]["person_id"] == heard[1]["speaker_id"]  # the heard question
    assert replay_recording(path).equal


def test_listen_specs(tmp_path: Path) -> None:
    assert make_recognizer("", clock=lambda: 0.0) is None
    with pytest.raises(ConfigError, match="listen='speaker': use 'mic' or the path of a .wav"):
        make_recognizer("speaker", clock=lambda: 0.0)
    with pytest.raises(ConfigError, match="listen='mic' needs clock='wall'"):
        SessionConfig(listen="mic")
