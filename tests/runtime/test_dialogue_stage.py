"""002's conversation in a running session: streams, one voice, determinism, replay, config."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from itertools import pairwise
from pathlib import Path
from typing import Any

import pytest

from regard.dialogue import TRANSITIONS, DialogueConfig, DialogueState
from regard.dialogue.domain import PROMPTS
from regard.errors import ConfigError
from regard.robots.pepper_gestures import UTTERANCES
from regard.robots.simulated import SimulatedRobot
from regard.runtime.config import SessionConfig, load_session_config
from regard.runtime.dialogue_stage import LINE_KINDS, line_kind
from regard.runtime.export import export_recording
from regard.runtime.recorder import Recording, read_recording
from regard.runtime.replay import replay_recording
from regard.runtime.session import Session
from regard.runtime.summary import SessionSummary
from regard.runtime.voice import VoiceArbiter
from regard.types import CommandResult

LADDER = {text for text in UTTERANCES if text}
"""000's volume-ladder lines."""


class VoiceRobot(SimulatedRobot):
    """A simulated robot that notes any line started while another was still being spoken."""

    def __init__(self) -> None:
        super().__init__("pepper")
        self.cut: list[tuple[str, str]] = []

    def say(self, text: str, volume: float) -> CommandResult:
        speaking = self.state().speaking
        if speaking is not None:
            self.cut.append((speaking, text))
        return super().say(text, volume)


@dataclass
class Run:
    summary: SessionSummary
    recording: Recording
    robot: VoiceRobot


def _run(path: Path, **kw: Any) -> Run:
    base: dict[str, Any] = {
        "source": "sim:shop",
        "policy": "heuristic",
        "duration_s": 30.0,
        "step_s": 1.0,
        "goals": ((0.0, "high"),),  # the heuristic raises the volume: the ladder speaks often
    }
    robot = VoiceRobot()
    summary = Session(SessionConfig(**(base | kw)), robot=robot, recording=path).run()
    return Run(summary, read_recording(path), robot)


@pytest.fixture(scope="module")
def shop(tmp_path_factory: pytest.TempPathFactory) -> Run:
    return _run(tmp_path_factory.mktemp("shop") / "shop.mcap")


@pytest.mark.slow
def test_the_new_streams_are_recorded_and_sane(shop: Run) -> None:
    rec, summary = shop.recording, shop.summary
    n_frames = len(rec.of("/observations"))
    assert len(rec.of("/comfort")) == len(rec.of("/intention")) == n_frames > 0
    stages = {"disengaged", "onset", "period", "anxiety"}
    for message in rec.of("/comfort"):
        ids = [p["person_id"] for p in message.data["people"]]
        assert ids == sorted(ids)
        for person in message.data["people"]:
            reading = person["reading"]
            assert reading["stage"] in stages and -1.0 < reading["index"] <= 0.0
    for message in rec.of("/intention"):
        for person in message.data["people"]:
            assert sum(person["posterior"]) == pytest.approx(1.0)
    lines = rec.of("/dialogue")
    assert lines and summary.conversations >= 1
    seen = {o["person_id"] for m in rec.of("/observations") for o in m.data["observations"]}
    assert all(m.data["person_id"] in seen and 0.0 <= m.data["volume"] <= 1.0 for m in lines)
    assert lines[0].data["intent"].startswith("greeting")
    dialogue = {k: n for k, n in summary.dialogue.items() if k != "guiding"}  # the guide's
    assert dialogue == {
        i: sum(m.data["intent"] == i for m in lines) for i in {m.data["intent"] for m in lines}
    }


@pytest.mark.slow
def test_dialogue_states_follow_the_transition_table(shop: Run) -> None:
    transitions = [m.data for m in shop.recording.of("/dialogue/state")]
    assert transitions[0]["source"] == "idle" and transitions[0]["target"] == "opening"
    for before, after in pairwise(transitions):
        assert after["source"] == before["target"]
    for transition in transitions:
        source, target = DialogueState(transition["source"]), DialogueState(transition["target"])
        assert target in TRANSITIONS[source]
    opened = sum(t["target"] == "opening" for t in transitions)
    assert shop.summary.conversations == opened


def test_one_voice_every_dialogue_line_is_said_and_no_ladder_line_interrupts(shop: Run) -> None:
    robot, rec = shop.robot, shop.recording
    assert robot.cut == []  # no line ever started over another
    every = [m.data for m in rec.of("/speech")]
    said = [s for s in every if s["intent"] != "guiding"]
    assert [s["text"] for s in said] == [m.data["text"] for m in rec.of("/dialogue")]
    assert all(s["status"] == "said" for s in said)
    # a guided trip's lines share the one voice: queued, said, never over another line
    guided = [s["text"] for s in every if s["intent"] == "guiding"]
    assert guided == [m.data["text"] for m in rec.of("/guiding/line")]
    dialogue_texts = {s["text"] for s in said}
    spoken = [(t, text) for t, text, _ in robot.utterances]
    assert [text for _, text in spoken if text in dialogue_texts]  # the robot said them
    ladder = [(t, text) for t, text in spoken if text in LADDER]
    assert ladder, "the scenario must make the ladder speak, or the check below is empty"
    # while a conversation is held (OPENING until back in IDLE) the ladder is silent
    held: list[tuple[float, float]] = []
    start: float | None = None
    for message in rec.of("/dialogue/state"):
        if message.data["target"] == "opening":
            start = message.t
        elif message.data["target"] == "idle" and start is not None:
            held.append((start, message.t))
            start = None
    if start is not None:
        held.append((start, shop.summary.duration_s))
    assert held
    inside = [(t, text) for t, text in ladder if any(a <= t < b for a, b in held)]
    assert inside == []


@pytest.mark.slow
def test_without_the_arbiter_the_ladder_would_speak_in_a_conversation(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The check above can fail: an arbiter that never mutes lets the ladder in."""

    def never(self: VoiceArbiter, t: float) -> bool:
        return False

    monkeypatch.setattr(VoiceArbiter, "ladder_muted", never)
    run = _run(tmp_path / "loud.mcap")
    states = run.recording.of("/dialogue/state")
    opened = [m.t for m in states if m.data["target"] == "opening"]
    closed = [m.t for m in states if m.data["target"] == "idle"] + [run.summary.duration_s]
    ladder = [t for t, text, _ in run.robot.utterances if text in LADDER]
    assert any(opened[0] <= t < closed[0] for t in ladder)


@pytest.mark.slow
def test_same_seed_same_conversation(shop: Run, tmp_path: Path) -> None:
    again = _run(tmp_path / "again.mcap")
    for topic in ("/comfort", "/intention", "/dialogue", "/dialogue/state", "/speech"):
        assert [(m.t, m.data) for m in again.recording.of(topic)] == [
            (m.t, m.data) for m in shop.recording.of(topic)
        ], topic


@pytest.mark.slow
def test_replay_reproduces_the_conversation(shop: Run) -> None:
    result = replay_recording(shop.recording.path)
    assert result.equal, result.mismatches
    for topic in ("/comfort", "/intention", "/dialogue", "/dialogue/state"):
        recorded, replayed = result.compared[topic]
        assert recorded == replayed == len(shop.recording.of(topic)) > 0


@pytest.mark.slow
def test_export_writes_the_dialogue_tables(shop: Run, tmp_path: Path) -> None:
    written = export_recording(shop.recording.path, tmp_path / "csv")
    for topic in ("/comfort", "/intention", "/dialogue", "/dialogue/state", "/speech"):
        assert written[topic].exists()
    header = written["/dialogue"].read_text(encoding="utf-8").splitlines()[0]
    assert header.startswith("log_time_s,t,person_id,text,intent,volume,slots")


@pytest.mark.parametrize(
    "kw",
    [
        pytest.param({"dialogue": False}, id="switched-off"),
        pytest.param({"source": "sim:seated"}, id="no-camera"),
    ],
)
@pytest.mark.slow
def test_no_dialogue_streams_without_the_dialogue(tmp_path: Path, kw: dict[str, Any]) -> None:
    run = _run(tmp_path / "quiet.mcap", duration_s=10.0, **kw)
    topics = set(run.recording.topics())
    assert not topics & {"/comfort", "/intention", "/dialogue", "/dialogue/state", "/speech"}
    assert run.summary.conversations == 0 and run.summary.dialogue == {}


def test_dialogue_config_from_the_session_file(tmp_path: Path) -> None:
    path = tmp_path / "session.toml"
    path.write_text(
        '[session]\nsource = "sim:shop"\ndialogue = true\n\n'
        '[dialogue]\ndomain = "my-domain.toml"\nmin_gap_s = 2.0\n',
        encoding="utf-8",
    )
    cfg = load_session_config(path)
    assert cfg.dialogue and cfg.dialogue_config.min_gap_s == 2.0
    assert cfg.dialogue_config.domain == "my-domain.toml"
    assert load_session_config(None).dialogue_config.min_gap_s == 1.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        pytest.param("[dialogue]\nmin_gap_s = -1.0\n",
                     r"DialogueConfig.min_gap_s=-1.0 is outside \[0, inf\) s", id="range"),
        pytest.param("[dialogue]\nloudness = 3\n", r"\[dialogue\].*loudness", id="unknown"),
        pytest.param("dialogue = 3\n", r"\[dialogue\] must be a table", id="not-a-table"),
    ],
)  # fmt: skip
def test_dialogue_config_errors(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=message):
        load_session_config(path)


def test_every_prompt_has_a_kind_and_domain_intents_are_answers() -> None:
    assert set(LINE_KINDS) == set(PROMPTS)
    assert line_kind("product_location") == line_kind("fallback") == "answered"
    assert line_kind("greeting_gentle") == "greeted" and line_kind("goodbye") == "farewelled"


def test_a_live_session_tells_the_real_time_of_day() -> None:
    """On a wall clock the dialogue's day_start_s default becomes the time of day at the start;
    a configured one and a simulated session keep theirs."""
    now = datetime.now().astimezone()
    expected = now.hour * 3600 + now.minute * 60 + now.second
    live = Session(SessionConfig(source="sim:shop", clock="wall", record=False))
    gap = (live.config.dialogue_config.day_start_s - expected) % 86400.0
    assert min(gap, 86400.0 - gap) <= 5.0
    chosen = SessionConfig(
        source="sim:shop", clock="wall", record=False,
        dialogue_config=DialogueConfig(day_start_s=3600.0),
    )  # fmt: skip
    assert Session(chosen).config.dialogue_config.day_start_s == 3600.0
    simulated = Session(SessionConfig(source="sim:shop", record=False))
    assert simulated.config.dialogue_config.day_start_s == DialogueConfig().day_start_s


def test_voice_wait_is_range_checked() -> None:
    with pytest.raises(
        ConfigError, match=r"SessionConfig.voice_wait_s=-1.0 is outside 0.0..60.0 s"
    ):
        SessionConfig(voice_wait_s=-1.0)


@pytest.mark.slow
def test_on_the_wall_the_animation_thread_says_the_lines() -> None:
    """Wall clock: the dialogue runs on the main loop, the robot stage on the animation thread;
    the lines cross over on the bus and none is cut."""
    robot = VoiceRobot()
    cfg = SessionConfig(
        source="sim:shop", policy="heuristic", duration_s=20.0, clock="wall", speed=4.0,
        record=False,
    )  # fmt: skip
    summary = Session(cfg, robot=robot).run()
    lines = summary.messages.get("/dialogue", 0)
    assert lines >= 1
    assert sum(summary.speech.values()) in (lines, lines - 1)  # the last may still wait
    assert robot.cut == []
