"""The recording of a live session: every step, why it was invalid, the robot link, the end."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from regard.perception.participant import StepReport
from regard.robots.reconnect import ReconnectingRobot, ReconnectPolicy, RobotConnectionLost
from regard.robots.simulated import SimulatedRobot
from regard.runtime.live_recording import LiveParticipant, LiveRecorder, RecordingRobot
from regard.runtime.recorder import read_recording
from regard.types import BehaviorLevels, GazeSample

LEVELS = BehaviorLevels(head=2, navigation=2, gesture=1, volume=3)


class Scripted:
    """A camera participant's stand-in: a sample every 0.25 s looking at the robot's head,
    the levels sent to its robot, a valid step report."""

    def __init__(self, robot: object | None = None) -> None:
        self.robot = robot
        self.on_frame = None
        self.last_step: StepReport | None = None
        self.recorded: list[GazeSample] | None = None
        self.closed = False

    def reset(self, rng: np.random.Generator) -> None:
        self.last_step = None

    def respond(self, levels: BehaviorLevels, t: float, dt: float) -> list[GazeSample]:
        applied = self.robot is not None and self.robot.apply_behavior(levels).ok  # type: ignore[attr-defined]
        n = round(dt / 0.25)
        samples = [GazeSample(t + 0.25 * k, "p1", 0.0, 0.05, "robot_head") for k in range(n)]
        for _ in samples:
            if self.on_frame is not None:
                self.on_frame(None, SimpleNamespace(people=()))
        self.last_step = StepReport(True, "", n, n, n, 1.0, "p1", applied)
        return samples

    def close(self) -> None:
        self.closed = True


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_session_time_runs_on_across_resets_and_replay_reproduces_it(tmp_path: Path) -> None:
    from regard.runtime.replay import replay_recording

    with LiveRecorder.open(tmp_path, "online", "online", {"source": "test"}) as live:
        person = LiveParticipant(Scripted(RecordingRobot(SimulatedRobot(), live)), live)
        rng = np.random.default_rng(0)
        person.reset(rng)
        person.respond(LEVELS, 0.0, 3.0)
        person.respond(LEVELS, 3.0, 3.0)
        person.reset(rng)  # a new episode starts its own time at 0
        returned = person.respond(LEVELS, 0.0, 3.0)
        assert returned[0].t == 0.0 and returned[0].person_id == "p1"  # the caller's time
    recording = read_recording(live.path)
    assert recording.complete
    assert [m.t for m in recording.of("/live/step")] == [0.0, 3.0, 6.0]
    gaze = recording.of("/gaze")
    assert len(gaze) == 36 and gaze[-1].t == pytest.approx(8.75)
    assert {m.data["person_id"] for m in gaze} == {"participant"}
    assert len(recording.of("/observations")) == 36
    assert recording.of("/dgei")
    assert recording.of("/levels")[0].data == {"head": 2, "navigation": 2, "gesture": 1,
                                               "volume": 3}  # fmt: skip
    assert [m.data["command"] for m in recording.of("/robot/command")] == ["apply_behavior"] * 3
    assert recording.of("/live/end")[0].data["reason"] == "done"
    replayed = replay_recording(live.path)
    assert replayed.equal and replayed.checked_all
    assert replayed.compared["/dgei"][0] > 0


def test_an_outage_invalidates_its_steps_and_a_given_up_link_ends_the_session(
    tmp_path: Path,
) -> None:
    clock = FakeClock()
    robot = SimulatedRobot()
    live = LiveRecorder.open(tmp_path, "online", "online", {})
    with pytest.raises(RobotConnectionLost, match="not regained within 5 s"), live:
        guard = ReconnectingRobot(
            robot, ReconnectPolicy(window_s=5.0, initial_s=1.0), on_event=live.health,
            monotonic=clock,
        )  # fmt: skip
        assert guard.connect().ok
        person = LiveParticipant(Scripted(RecordingRobot(guard, live)), live, guard)
        person.reset(np.random.default_rng(0))
        for k in range(10):
            if k == 1:
                robot.drop_connection(refuse=-1)
            person.respond(LEVELS, 3.0 * k, 3.0)
            clock.t += 3.0  # the steps take their time on the wall
            assert person.step_valid is (k == 0)
    # lost at 3 s; attempts at 6 s and 9 s fail; at 9 s the 5 s window has passed: step 3 is
    # the last (invalid), step 4 is refused
    assert k == 4
    assert person.invalid_reasons == {"robot connection lost": 3}
    recording = read_recording(live.path)
    assert recording.complete
    steps = [m.data for m in recording.of("/live/step")]
    assert [(s["valid"], s["reason"], s["robot_connected"]) for s in steps] == [
        (True, "", True),
        (False, "robot connection lost", False),
        (False, "robot connection lost", False),
        (False, "robot connection lost", False),
    ]
    assert [m.data["kind"] for m in recording.of("/runtime/health")] == [
        "robot-lost", "robot-gave-up",
    ]  # fmt: skip
    end = recording.of("/live/end")[0].data
    assert end["reason"] == "robot" and "not regained" in end["message"]


def test_steps_are_valid_again_once_reconnected(tmp_path: Path) -> None:
    clock = FakeClock()
    robot = SimulatedRobot()
    with LiveRecorder.open(tmp_path, "exp", "experiment", {}, person="P07") as live:
        guard = ReconnectingRobot(
            robot, ReconnectPolicy(initial_s=1.0), on_event=live.health, monotonic=clock
        )
        guard.connect()
        person = LiveParticipant(Scripted(RecordingRobot(guard, live)), live, guard)
        person.reset(np.random.default_rng(0))
        valid = []
        for k in range(4):
            if k == 1:
                robot.drop_connection(refuse=0)  # the next connect() succeeds
            person.respond(LEVELS, 3.0 * k, 3.0)
            valid.append(person.step_valid)
            clock.t += 3.0
    assert valid == [True, False, True, True]
    recording = read_recording(live.path)
    assert [m.data["kind"] for m in recording.of("/runtime/health")] == [
        "robot-lost", "robot-reconnected",
    ]  # fmt: skip
    assert {m.data["person_id"] for m in recording.of("/gaze")} == {"P07"}


def test_recordings_are_never_overwritten(tmp_path: Path) -> None:
    first = LiveRecorder.open(tmp_path, "online", "online", {})
    second = LiveRecorder.open(tmp_path, "online", "online", {})
    assert first.path != second.path and first.path.parent == second.path.parent
    first.close()
    second.close()
    assert read_recording(first.path).complete and read_recording(second.path).complete


def test_an_exception_closes_the_recording_and_says_why(tmp_path: Path) -> None:
    with pytest.raises(ZeroDivisionError), LiveRecorder.open(tmp_path, "x", "online", {}) as live:
        LiveParticipant(Scripted(), live).respond(LEVELS, 0.0, 1.0)
        live.advance(1.0)
        _ = 1 / 0
    recording = read_recording(live.path)
    assert recording.complete and len(recording.of("/gaze")) == 4
    end = recording.of("/live/end")[0]
    assert end.t == 1.0
    assert end.data == {"t": 1.0, "reason": "error", "ok": False,
                        "message": "ZeroDivisionError: division by zero"}  # fmt: skip


def test_recording_metadata_says_what_ran(tmp_path: Path) -> None:
    import json

    with LiveRecorder.open(tmp_path, "cal", "calibration", {"source": "video:x"}) as live:
        live.prompt("Please look at the screen.")
    recording = read_recording(live.path)
    config = json.loads(recording.metadata["session"]["config"])
    assert config["kind"] == "calibration" and config["source"] == "video:x"
    assert config["scene_stages"] is False
    assert "dgei" in recording.metadata["engagement"]
    assert recording.of("/calibration/prompt")[0].data["note"] == "Please look at the screen."


def test_a_signal_during_a_write_interrupts_once_the_message_is_written(tmp_path: Path) -> None:
    live = LiveRecorder.open(tmp_path, "x", "online", {})
    inner = live.recorder.write

    def write_with_a_signal(topic: str, t: float, payload: object) -> None:
        live.interrupt()  # what the command's SIGTERM handler does
        inner(topic, t, payload)

    live.recorder.write = write_with_a_signal  # type: ignore[method-assign]
    with pytest.raises(KeyboardInterrupt), live:
        live.event("first")
    recording = read_recording(live.path)
    assert recording.complete
    assert [m.data["note"] for m in recording.of("/events/mark")] == ["first"]
    assert recording.of("/live/end")[0].data["reason"] == "stop"
    with pytest.raises(KeyboardInterrupt):
        live.interrupt()  # outside a write: at once
