"""The one-voice arbitration between 000's volume ladder and 002's conversation."""

from __future__ import annotations

import doctest
import importlib

import pytest

from regard.dialogue import DialogueState, Transition, Utterance
from regard.errors import ConfigError
from regard.robots.simulated import SimulatedRobot
from regard.runtime.bus import Bus
from regard.runtime.stages import RobotStage
from regard.runtime.voice import VoiceArbiter, VoiceConfig
from regard.types import BehaviorLevels, CommandResult, MotorFrame


def test_the_ladder_is_muted_while_a_conversation_is_held() -> None:
    arbiter = VoiceArbiter()
    assert not arbiter.ladder_muted(0.0)
    arbiter.set_conversation(True)
    assert arbiter.ladder_muted(1.0)
    arbiter.set_conversation(False)
    assert not arbiter.ladder_muted(2.0)


def test_the_ladder_stays_muted_until_the_last_line_has_been_spoken() -> None:
    """Rule 2: the goodbye ends the conversation (IDLE) but is still being spoken."""
    arbiter = VoiceArbiter(VoiceConfig(words_per_s=2.0))
    arbiter.queue(10.0, "p1", "goodbye", "goodbye and have a nice day", 0.7)  # 6 words: 3 s
    assert arbiter.ladder_muted(10.0)  # a line waiting holds the voice too
    line = arbiter.next_line(10.0, robot_speaking=None)
    assert line is not None and line.intent == "goodbye"
    arbiter.set_conversation(False)
    assert arbiter.ladder_muted(12.9)
    assert not arbiter.ladder_muted(13.0)


def test_a_line_waits_while_the_robot_speaks_and_is_dropped_when_too_late() -> None:
    arbiter = VoiceArbiter(VoiceConfig(max_wait_s=2.0))
    arbiter.queue(0.0, "p1", "greeting", "hello, can I help you?", 0.7)
    assert arbiter.next_line(0.5, robot_speaking="look at me!") is None
    assert arbiter.expired(2.0) == []  # waited exactly max_wait_s: still due
    [record] = arbiter.expired(2.01)
    assert (record.status, record.intent, record.waited_s) == ("dropped", "greeting", 2.01)
    assert arbiter.dropped == 1 and arbiter.waiting == 0


def test_lines_follow_one_another_without_overlap() -> None:
    arbiter = VoiceArbiter(VoiceConfig(words_per_s=2.0))
    arbiter.queue(0.0, "p1", "greeting", "hello there", 0.7)  # 2 words: 1 s
    arbiter.queue(0.0, "p1", "product_location", "aisle three", 0.7)
    first = arbiter.next_line(0.0, None)
    assert first is not None and first.text == "hello there"
    assert arbiter.next_line(0.99, None) is None
    second = arbiter.next_line(1.0, None)
    assert second is not None and second.text == "aisle three"


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        pytest.param({"max_wait_s": -1.0}, r"VoiceConfig.max_wait_s=-1.0 is outside 0..60 s",
                     id="negative-wait"),
        pytest.param({"words_per_s": 0.0},
                     r"VoiceConfig.words_per_s=0.0 is outside \(0, 20\] words/s", id="zero-rate"),
    ],
)  # fmt: skip
def test_config_ranges(kw: dict[str, float], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        VoiceConfig(**kw)


class _Robot(SimulatedRobot):
    """Notes whether the voice was free whenever something was said."""

    def __init__(self) -> None:
        super().__init__("pepper")
        self.cut: list[str] = []

    def say(self, text: str, volume: float) -> CommandResult:
        if self.state().speaking is not None:
            self.cut.append(text)
        return super().say(text, volume)


def _stage() -> tuple[Bus, _Robot, RobotStage]:
    bus = Bus()
    robot = _Robot()
    robot.connect()
    return bus, robot, RobotStage(bus, robot, period_s=0.01)


def _tick(bus: Bus, stage: RobotStage, t: float) -> None:
    bus.publish("/motor", t, MotorFrame(t, {}))
    stage.step(t)


def test_robot_stage_says_the_conversation_and_mutes_the_ladder() -> None:
    bus, robot, stage = _stage()
    speech = bus.subscribe("/speech")
    bus.publish("/levels", 0.0, BehaviorLevels(volume=4))
    _tick(bus, stage, 0.0)
    ladder = [text for _, text, _ in robot.utterances]
    assert len(ladder) == 1  # the ladder line of volume 4 is said: no conversation yet
    bus.publish(
        "/dialogue/state",
        0.1,
        Transition(0.1, DialogueState.IDLE, DialogueState.OPENING, "p1", "point"),
    )
    bus.publish("/dialogue", 0.1, Utterance(0.1, "p1", "hello, can I help?", "greeting", 0.7))
    t = 0.1
    while t < 5.0:
        _tick(bus, stage, t)
        if t == 0.1:
            bus.publish("/levels", t, BehaviorLevels(volume=4))  # the policy speaks again
        t = round(t + 0.01, 2)
    said = [text for _, text, _ in robot.utterances]
    assert said == [ladder[0], "hello, can I help?"]  # the greeting waited; no second ladder line
    assert robot.cut == []
    [record] = [e.payload for e in speech.drain()]
    assert record.status == "said" and record.waited_s > 0  # it waited for the ladder line
    assert robot.state().behavior.volume == 4  # the levels themselves went out unchanged
    assert robot.ladder_muted


def test_the_ladder_is_unmuted_once_the_conversation_is_over() -> None:
    bus, robot, stage = _stage()
    for target, t in ((DialogueState.OPENING, 0.0), (DialogueState.IDLE, 1.0)):
        source = DialogueState.IDLE if target is DialogueState.OPENING else DialogueState.OPENING
        bus.publish("/dialogue/state", t, Transition(t, source, target, "p1", "test"))
        _tick(bus, stage, t)
        assert robot.ladder_muted is (target is DialogueState.OPENING)
    bus.publish("/levels", 1.01, BehaviorLevels(volume=2))
    _tick(bus, stage, 1.01)
    assert [text for _, text, _ in robot.utterances] == ["hello there"]  # level 2's line


class _PlainRobot(_Robot):
    """A robot adapter without ``mute_ladder`` (as Pepper's is today)."""

    mute_ladder = None  # type: ignore[assignment]


def test_a_robot_that_cannot_mute_still_never_has_a_line_cut(
    caplog: pytest.LogCaptureFixture,
) -> None:
    bus = Bus()
    robot = _PlainRobot()
    robot.connect()
    stage = RobotStage(bus, robot, period_s=0.01)
    bus.publish(
        "/dialogue/state",
        0.0,
        Transition(0.0, DialogueState.IDLE, DialogueState.OPENING, "p1", "point"),
    )
    bus.publish("/dialogue", 0.0, Utterance(0.0, "p1", "hello, can I help?", "greeting", 0.7))
    bus.publish("/levels", 0.0, BehaviorLevels(volume=4))
    with caplog.at_level("INFO", logger="regard.runtime.stages"):
        for k in range(300):
            _tick(bus, stage, k / 100)
    assert "cannot mute its volume ladder" in caplog.text
    assert robot.utterances[0][1] == "hello, can I help?"
    assert robot.cut == []


@pytest.mark.parametrize(
    "name", [pytest.param(m, id=m) for m in ("voice", "dialogue_stage", "encoding", "export")]
)
def test_docstring_examples(name: str) -> None:
    """The modules' examples run (make test does not collect doctests)."""
    result = doctest.testmod(importlib.import_module(f"regard.runtime.{name}"))
    assert result.failed == 0 and result.attempted > 0
