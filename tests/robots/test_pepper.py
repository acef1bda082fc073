"""PepperRobot over the real qi protocol against stand-in NAOqi services on loopback."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from regard.errors import ConfigError
from regard.robots.naoqi_standin import StandInNaoqi
from regard.robots.pepper import PEPPER_HEAD_LIMITS, PepperConfig, PepperRobot
from regard.robots.pepper_gestures import (
    GESTURES,
    UTTERANCES,
    gesture_for_level,
    output_volume_percent,
    utterance_for_level,
)
from regard.types import BehaviorLevels, MotorFrame, Robot

pytest.importorskip("qi")


@pytest.fixture
def naoqi() -> Iterator[StandInNaoqi]:
    with StandInNaoqi() as server:
        yield server


@pytest.fixture
def robot(naoqi: StandInNaoqi) -> Iterator[PepperRobot]:
    pepper = PepperRobot(PepperConfig(url=naoqi.url))
    assert pepper.connect().ok
    yield pepper
    if pepper.connected:
        pepper.rest()


def test_is_a_robot(robot: PepperRobot) -> None:
    assert isinstance(robot, Robot)
    assert robot.state().connected


def test_connect_takes_the_head_from_autonomous_life(
    naoqi: StandInNaoqi, robot: PepperRobot
) -> None:
    assert naoqi.calls_to("ALAutonomousLife", "setState")[0].args == ("disabled",)
    assert naoqi.calls_to("ALBasicAwareness", "setEnabled")[0].args == (False,)
    assert naoqi.calls_to("ALMotion", "wakeUp")
    assert naoqi.calls_to("ALMotion", "setStiffnesses")[0].args == ("Head", 1.0)
    assert {c.args[0] for c in naoqi.calls_to("ALMotion", "getLimits")} == set(PEPPER_HEAD_LIMITS)


def test_rest_restores_life_awareness_and_volume(naoqi: StandInNaoqi, robot: PepperRobot) -> None:
    robot.apply_behavior(BehaviorLevels(head=2, navigation=4, gesture=3, volume=10))
    robot.wait()
    assert naoqi.services["ALAudioDevice"].volume == 90
    assert robot.rest().ok
    assert naoqi.services["ALAutonomousLife"].state == "solitary"
    assert naoqi.services["ALBasicAwareness"].enabled is True
    assert naoqi.services["ALAudioDevice"].volume == 60
    moves = [c.args for c in naoqi.calls_to("ALMotion", "moveTo")]
    assert sum(m[0] for m in moves) == pytest.approx(0.0)
    assert naoqi.calls_to("ALMotion", "rest")
    assert not robot.connected


@pytest.mark.parametrize(
    ("dofs", "expected"),
    [
        pytest.param(
            {"HeadYaw": 0.3, "HeadPitch": 0.1}, {"HeadYaw": 0.3, "HeadPitch": 0.1}, id="within"
        ),
        pytest.param(
            {"HeadYaw": 3.0, "HeadPitch": 2.0},
            {"HeadYaw": 2.08567, "HeadPitch": 0.637045},
            id="clamped",
        ),
        pytest.param(
            {"HeadYaw": -3.0, "HeadPitch": -2.0},
            {"HeadYaw": -2.08567, "HeadPitch": -0.706858},
            id="clamped-other-way",
        ),
    ],
)
def test_motor_frame_goes_to_set_angles_within_limits(
    naoqi: StandInNaoqi, robot: PepperRobot, dofs: dict[str, float], expected: dict[str, float]
) -> None:
    robot.apply_behavior(BehaviorLevels(head=2))  # direct: no pitch offset
    robot.wait()
    assert robot.apply_motor_frame(MotorFrame(0.0, dofs)).ok
    robot.wait()
    names, angles, speed = naoqi.calls_to("ALMotion", "setAngles")[-1].args
    assert dict(zip(names, angles, strict=True)) == pytest.approx(expected)
    assert speed == pytest.approx(0.2)


def test_still_head_sends_nothing(naoqi: StandInNaoqi, robot: PepperRobot) -> None:
    for i in range(10):
        robot.apply_motor_frame(MotorFrame(i * 0.01, {"HeadYaw": 0.2 + 0.0001 * i}))
    robot.apply_motor_frame(MotorFrame(0.1, {"HeadYaw": 0.25}))
    robot.wait()
    sent = [c.args[1][0] for c in naoqi.calls_to("ALMotion", "setAngles")]
    assert sent == pytest.approx([0.2, 0.25])


def test_nan_and_foreign_dofs_are_skipped(naoqi: StandInNaoqi, robot: PepperRobot) -> None:
    before = len(naoqi.calls_to("ALMotion", "setAngles"))
    result = robot.apply_motor_frame(MotorFrame(0.0, {"HeadYaw": math.nan, "jaw": 0.2}))
    robot.wait()
    assert result.ok
    assert len(naoqi.calls_to("ALMotion", "setAngles")) == before


@pytest.mark.parametrize(
    ("level", "pitch"),
    [
        pytest.param(0, 0.436, id="downward"),
        pytest.param(1, 0.218, id="intermediate"),
        pytest.param(2, 0.0, id="direct"),
    ],
)
def test_head_level_is_a_pitch_offset(
    naoqi: StandInNaoqi, robot: PepperRobot, level: int, pitch: float
) -> None:
    """000 §III-B-1: head 0 = downward, 1 = intermediate, 2 = direct."""
    robot.apply_behavior(BehaviorLevels(head=(level + 1) % 3))
    robot.apply_behavior(BehaviorLevels(head=level))
    robot.apply_motor_frame(MotorFrame(0.0, {"HeadYaw": 0.0, "HeadPitch": 0.0}))
    robot.wait()
    names, angles, _ = naoqi.calls_to("ALMotion", "setAngles")[-1].args
    assert dict(zip(names, angles, strict=True))["HeadPitch"] == pytest.approx(pitch)


def test_navigation_moves_by_the_change_in_the_band(
    naoqi: StandInNaoqi, robot: PepperRobot
) -> None:
    """000 §III-B-1: navigation 0-4 spans -0.15..+0.15 m; moveTo gets the difference."""
    for level in (4, 0, 2):
        robot.apply_behavior(BehaviorLevels(navigation=level))
    robot.wait()
    moves = [c.args for c in naoqi.calls_to("ALMotion", "moveTo")]
    assert [m[0] for m in moves] == pytest.approx([0.15, -0.30, 0.15])
    assert all(m[1:] == (0.0, 0.0) for m in moves)


def test_narrower_band_clamps_navigation(naoqi: StandInNaoqi) -> None:
    robot = PepperRobot(PepperConfig(url=naoqi.url, navigation_band_m=0.05))
    robot.connect()
    robot.apply_behavior(BehaviorLevels(navigation=4))
    robot.wait()
    assert naoqi.calls_to("ALMotion", "moveTo")[-1].args == pytest.approx((0.05, 0.0, 0.0))
    robot.rest()


def test_gesture_and_voice_follow_the_ladders(naoqi: StandInNaoqi, robot: PepperRobot) -> None:
    robot.apply_behavior(BehaviorLevels(gesture=8, volume=10))
    robot.wait()
    assert naoqi.calls_to("ALAnimationPlayer", "run")[-1].args == (
        "animations/Stand/Gestures/Hey_1",
    )
    assert naoqi.calls_to("ALTextToSpeech", "say")[-1].args == ("look at me!",)
    assert naoqi.calls_to("ALAudioDevice", "setOutputVolume")[-1].args == (90,)


def test_level_zero_is_still_and_silent(naoqi: StandInNaoqi, robot: PepperRobot) -> None:
    robot.apply_behavior(BehaviorLevels(gesture=0, volume=0))
    robot.wait()
    assert not naoqi.calls_to("ALAnimationPlayer")
    assert not naoqi.calls_to("ALTextToSpeech", "say")


def test_say_sets_the_speech_volume(naoqi: StandInNaoqi, robot: PepperRobot) -> None:
    assert robot.say("hello", 1.7).ok
    robot.wait()
    assert naoqi.calls_to("ALTextToSpeech", "setVolume")[-1].args == (1.0,)
    assert naoqi.calls_to("ALTextToSpeech", "say")[-1].args == ("hello",)


def test_a_line_is_audible_at_volume_level_zero(naoqi: StandInNaoqi, robot: PepperRobot) -> None:
    """Volume level 0 mutes the loudspeaker (000: "0 = no volume"); a line of 002's dialogue
    raises it to the speech floor so the person hears it."""
    robot.apply_behavior(BehaviorLevels(volume=0))
    robot.wait()
    assert naoqi.calls_to("ALAudioDevice", "setOutputVolume")[-1].args == (0,)
    assert robot.say("Hello, can I help you?", 0.7).ok
    robot.wait()
    assert naoqi.calls_to("ALAudioDevice", "setOutputVolume")[-1].args == (45,)
    assert naoqi.calls_to("ALTextToSpeech", "say")[-1].args == ("Hello, can I help you?",)


def test_muted_ladder_says_no_ladder_line_and_keeps_the_voice_audible(
    naoqi: StandInNaoqi, robot: PepperRobot
) -> None:
    """One voice (regard.runtime.voice): while a conversation holds it, the levels still apply
    but the ladder's lines are not said, and the loudspeaker stays at the speech floor."""
    robot.mute_ladder(True)
    robot.apply_behavior(BehaviorLevels(gesture=8, volume=2))
    robot.wait()
    assert not naoqi.calls_to("ALTextToSpeech", "say")
    assert naoqi.calls_to("ALAnimationPlayer", "run")
    assert naoqi.calls_to("ALAudioDevice", "setOutputVolume")[-1].args == (45,)
    robot.mute_ladder(False)
    robot.apply_behavior(BehaviorLevels(gesture=8, volume=10))
    robot.wait()
    assert naoqi.calls_to("ALTextToSpeech", "say")[-1].args == ("look at me!",)
    assert naoqi.calls_to("ALAudioDevice", "setOutputVolume")[-1].args == (90,)


def test_missing_optional_services_are_left_alone() -> None:
    with StandInNaoqi(services=StandInNaoqi.ALL[:4]) as server:
        robot = PepperRobot(PepperConfig(url=server.url))
        assert robot.connect().ok
        assert robot.rest().ok


def test_connection_refused_is_a_failed_result_and_retried() -> None:
    with StandInNaoqi() as server:
        url = server.url
    now = [0.0]
    robot = PepperRobot(PepperConfig(url=url), monotonic=lambda: now[0])
    result = robot.connect()
    assert not result.ok
    assert f"cannot connect to {url}" in result.message
    assert not robot.apply_motor_frame(MotorFrame(0.0, {"HeadYaw": 0.0})).ok
    with StandInNaoqi(listen=url) as late:  # the robot finishes booting
        now[0] = 1.0
        assert robot.apply_motor_frame(MotorFrame(1.0, {"HeadYaw": 0.1})).ok
        assert late.calls_to("ALAutonomousLife", "setState")[0].args == ("disabled",)
        robot.rest()


def test_rest_after_a_dropped_connection_reconnects_to_restore(naoqi: StandInNaoqi) -> None:
    robot = PepperRobot(PepperConfig(url=naoqi.url))
    robot.connect()
    naoqi.close()
    for _ in range(50):
        if not robot.connected:
            break
        robot.wait(0.02)
    with StandInNaoqi(listen=naoqi.url) as again:
        again.services["ALAutonomousLife"].state = "disabled"  # as regard left it
        assert robot.rest().ok
        # the saved state is the one from before regard took over, not the rebooted one
        assert again.services["ALAutonomousLife"].state == "solitary"


def test_lost_connection_retries_with_backoff(naoqi: StandInNaoqi) -> None:
    now = [0.0]
    robot = PepperRobot(
        PepperConfig(url=naoqi.url, retry_initial_s=1.0, retry_max_s=4.0), monotonic=lambda: now[0]
    )
    assert robot.connect().ok
    naoqi.close()
    for _ in range(50):  # the drop reaches the client asynchronously
        if not robot.connected:
            break
        robot.wait(0.02)
    frame = MotorFrame(0.0, {"HeadYaw": 0.1})
    assert not robot.apply_motor_frame(frame).ok
    assert robot.state().message.startswith("connection lost")
    with StandInNaoqi(listen=naoqi.url) as again:  # the robot comes back
        now[0] = 0.5
        assert not robot.apply_motor_frame(frame).ok  # still inside the 1 s backoff
        now[0] = 1.1
        assert robot.apply_motor_frame(frame).ok  # retried and reconnected
        robot.wait()
        assert again.calls_to("ALMotion", "setAngles")
        robot.rest()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        pytest.param({"url": "http://x"}, "url must start with tcp:// or tcps://", id="url"),
        pytest.param(
            {"head_speed_fraction": 0.0}, "head_speed_fraction=0.0 is outside (0, 1]", id="speed"
        ),
        pytest.param(
            {"navigation_band_m": 1.0}, "navigation_band_m=1.0 is outside 0..0.5 m", id="band"
        ),
        pytest.param(
            {"joints": (("x", "LShoulderRoll", 1.0),)}, "names 'LShoulderRoll'", id="joint"
        ),
    ],
)
def test_config_rejects_bad_values(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        PepperConfig(**kwargs)  # type: ignore[arg-type]


def test_ladders_cover_every_level() -> None:
    """000 §III-B-1: gestures and volume 0-10, utterances from "hi" to "look at me"."""
    assert [g.level for g in GESTURES] == list(range(11))
    assert gesture_for_level(0).animation is None
    assert utterance_for_level(0) is None
    assert UTTERANCES[1:3] == ("hi", "hello there")
    assert "look at me" in (utterance_for_level(10) or "")
    assert [output_volume_percent(v) for v in (0, 1, 5, 10)] == [0, 9, 45, 90]
    with pytest.raises(ConfigError, match=r"gesture level must be an integer in 0..10, got 11"):
        gesture_for_level(11)
