"""Progress events of the guided procedures, the operator's hand on them, and the terminal view."""

from __future__ import annotations

import io
import math
import threading
import time
from typing import Any

import numpy as np
import pytest
from rich.console import Console

from regard.robots.simulated import SimulatedRobot
from regard.runtime.calibration import CalibrationProcedure, CalibrationRefused, run_calibration
from regard.runtime.operator import HaltableRobot, RunControl, RunStopped
from regard.runtime.progress import Countdown, ProgressBoard, ProgressEvent, ProgressHub
from regard.types import BehaviorLevels, GazeSample

# the direction a person looking at each target is seen at, rad
DIRECTIONS = {"robot_head": (0.0, 0.0), "robot_body": (0.0, -0.2), "screen": (0.3, 0.0)}


class ScriptedGaze:
    """A participant who looks at each asked target in turn (10 Hz samples, 0.5° noise); a
    target in ``blind`` is never seen."""

    def __init__(self, targets: list[str], blind: str | None = None) -> None:
        self.targets = targets
        self.blind = blind
        self.visit = 0
        self.rng = np.random.default_rng(3)

    def reset(self, rng: np.random.Generator) -> None:
        self.visit = 0

    def respond(self, behavior: BehaviorLevels, t: float, dt: float) -> list[GazeSample]:
        target = self.targets[self.visit % len(self.targets)]
        self.visit += 1
        yaw, pitch = DIRECTIONS[target]
        n = round(dt * 10)
        if target == self.blind:
            return [GazeSample(t + i / 10, "p", confidence=0.0, valid=False) for i in range(n)]
        noise = self.rng.normal(0.0, math.radians(0.5), (n, 2))
        return [
            GazeSample(t + i / 10, "p", yaw + noise[i, 0], pitch + noise[i, 1]) for i in range(n)
        ]


def _procedure() -> CalibrationProcedure:
    return CalibrationProcedure(targets=tuple(DIRECTIONS), settle_s=0.0, fixation_s=2.0)


def test_a_calibration_tells_its_prompts_collections_and_result() -> None:
    events: list[ProgressEvent] = []
    hub = ProgressHub()
    hub.subscribe(events.append)
    result = run_calibration(ScriptedGaze(list(DIRECTIONS)), _procedure(), progress=hub)
    assert result.ok
    kinds = [e.kind for e in events]
    assert kinds[0] == "calibration.start" and kinds[-1] == "calibration.result"
    prompts = [e.data for e in events if e.kind == "calibration.prompt"]
    assert [p["target"] for p in prompts] == list(DIRECTIONS) * 2
    assert [p["visit"] for p in prompts] == [1, 2, 3, 4, 5, 6]
    assert {p["visits"] for p in prompts} == {6}
    assert [p["round"] for p in prompts] == [1, 1, 1, 2, 2, 2]
    assert prompts[2]["text"] == "Please look at the screen."
    collected = [e.data for e in events if e.kind == "calibration.collected"]
    assert all(c["frames"] == 20 and c["seen"] == 20 for c in collected)
    final = events[-1].data
    assert final["ok"] and final["refusal"] is None
    assert [r["target"] for r in final["targets"]] == list(DIRECTIONS)
    assert all(r["accuracy_deg"] < 1.0 and r["problem"] == "" for r in final["targets"])


def test_a_refusal_is_told_with_its_reason() -> None:
    events: list[ProgressEvent] = []
    with pytest.raises(CalibrationRefused):
        run_calibration(
            ScriptedGaze(list(DIRECTIONS), blind="screen"), _procedure(), progress=events.append
        )
    final = events[-1]
    assert final.kind == "calibration.result" and not final.data["ok"]
    assert "screen: the face/gaze was never seen" in final.data["refusal"]


def test_the_board_folds_a_calibration() -> None:
    board = ProgressBoard()
    hub = ProgressHub()
    hub.subscribe(board)
    run_calibration(ScriptedGaze(list(DIRECTIONS)), _procedure(), progress=hub)
    now = board.snapshot()
    assert now["procedure"] == "calibration" and now["online"] is None
    c = now["calibration"]
    assert c["prompt"] is None and c["result"]["ok"]
    assert [r["target"] for r in c["rows"]] == list(DIRECTIONS)
    assert [k["round"] for k in c["rows"][0]["collected"]] == [1, 2]
    assert [e["seq"] for e in board.events_since(0)] == list(range(1, len(now["log"]) + 1))


def test_a_broken_view_never_stops_the_procedure() -> None:
    hub = ProgressHub()

    def broken(event: ProgressEvent) -> None:
        raise RuntimeError("view down")

    seen: list[str] = []
    hub.subscribe(broken)
    hub.subscribe(lambda e: seen.append(e.kind))
    assert run_calibration(ScriptedGaze(list(DIRECTIONS)), _procedure(), progress=hub).ok
    assert hub.failures == len(seen) > 0
    with pytest.raises(ValueError, match="unknown progress event kind 'nope'"):
        hub.emit("nope")


def test_stop_ends_a_calibration_at_its_next_prompt() -> None:
    control = RunControl(raise_on_stop=True)
    hub = ProgressHub(hold=control.hold)
    prompts: list[str] = []
    hub.subscribe(lambda e: prompts.append(e.data["target"]) if e.kind.endswith("prompt") else None)
    participant = ScriptedGaze(list(DIRECTIONS))
    hub.subscribe(lambda e: control.stop() if e.kind == "calibration.collected" else None)
    with pytest.raises(RunStopped, match="stopped by the operator"):
        run_calibration(participant, _procedure(), progress=hub)
    assert prompts == ["robot_head", "robot_body"] and participant.visit == 1


def test_a_paused_procedure_holds_until_resumed() -> None:
    resumed: list[bool] = []
    control = RunControl(on_resume=lambda: resumed.append(True))
    control.pause()
    done = threading.Event()

    def wait() -> None:
        control.hold(0.01)
        done.set()

    thread = threading.Thread(target=wait, daemon=True)
    thread.start()
    time.sleep(0.1)
    assert not done.is_set() and control.paused
    control.resume()
    assert done.wait(2.0) and resumed == [True] and control.holds == 1
    control.stop()
    control.hold()  # without raise_on_stop the caller polls `stopping`
    assert control.stopping and not control.paused


def test_a_halted_robot_rests_and_refuses_motion_until_released() -> None:
    inner = SimulatedRobot()
    robot = HaltableRobot(inner)
    robot.apply_behavior(BehaviorLevels(head=2, navigation=3, gesture=4, volume=0))
    assert robot.halt().ok and robot.halted
    assert inner.state().behavior == BehaviorLevels()  # the rest levels
    refused = robot.apply_behavior(BehaviorLevels(head=2, navigation=3, gesture=4, volume=0))
    assert not refused.ok and "stopped by the operator" in refused.message
    assert robot.refused == 1
    robot.release()
    assert robot.apply_behavior(BehaviorLevels(head=1)).ok
    assert inner.state().behavior.head == 1


def test_the_countdown_follows_the_frames_of_each_phase() -> None:
    hub = ProgressHub()
    told: list[dict[str, Any]] = []
    hub.subscribe(lambda e: told.append(dict(e.data)) if e.kind.endswith("countdown") else None)
    countdown = Countdown(hub, step_s=0.5)
    countdown(100.0)  # no phase yet: nothing
    hub.emit("calibration.phase", target="screen", phase="fixation", duration_s=2.0)
    for i in range(21):
        countdown(50.0 + i / 10)  # 10 frames a second of source time from t = 50 s
    hub.emit("calibration.collected", target="screen", round=1, frames=20, seen=20)
    countdown(53.0)
    assert [d["remaining_s"] for d in told] == [2.0, 1.5, 1.0, 0.5, 0.0]
    assert {d["target"] for d in told} == {"screen"}


def test_the_terminal_prints_the_same_events() -> None:
    from regard.cli.progress_view import TerminalProgress

    out = io.StringIO()
    hub = ProgressHub()
    hub.subscribe(TerminalProgress(Console(file=out, width=200)))
    run_calibration(ScriptedGaze(list(DIRECTIONS)), _procedure(), progress=hub)
    hub.emit("online.step", step=3, t_s=9.0, limit_s=60.0, goal="high", band=[67.0, 100.0],
             score=71.5, in_band=True, head=2, navigation=1, gesture=4, volume=3,
             levels={}, action=5, reward=12.5, valid=True)  # fmt: skip
    hub.emit("operator", command="pause", detail="holds at the next step")
    text = out.getvalue()
    assert text.count(">> Please look at the screen.") == 2
    assert "screen: gaze seen in 20 of 20 frames (round 2)" in text
    assert "step    3  t     9.0 s  goal high    score  71.5 in band" in text
    assert "reward  +12.5" in text
    assert "operator: pause (holds at the next step)" in text


def test_a_telling_participant_tells_each_step_and_holds_after_it() -> None:
    from regard.runtime.progress import TellingParticipant

    control = RunControl()
    hub = ProgressHub(hold=control.hold)
    board = ProgressBoard()
    hub.subscribe(board)
    inner = ScriptedGaze(["robot_head"])
    inner.recorded = None  # type: ignore[attr-defined]
    told = TellingParticipant(inner, hub)
    told.recorded = []
    assert inner.recorded == []  # type: ignore[attr-defined]
    told.reset(np.random.default_rng(0))
    samples = told.respond(BehaviorLevels(head=2, gesture=3), 0.0, 3.0)
    assert len(samples) == 30 and told.step_valid
    hub.emit("experiment.say", text="starting in 1...")
    now = board.snapshot()
    assert now["procedure"] == "experiment"
    step = now["experiment"]["step"]
    assert step["step"] == 1 and step["t_s"] == 3.0 and step["frames"] == 30
    assert step["levels"] == {"head": 2, "navigation": 2, "gesture": 3, "volume": 0}
    assert now["experiment"]["lines"] == ["starting in 1..."]
    control.stop()
    told.respond(BehaviorLevels(), 3.0, 3.0)  # held and let go: stop is polled by the caller
    assert board.snapshot()["experiment"]["step"]["step"] == 2


def test_marks_are_written_with_the_procedure_time(tmp_path: Any) -> None:
    import csv

    from regard.runtime.progress import MarkLog

    hub = ProgressHub(monotonic=lambda: 12.5)
    log = hub.subscribe(MarkLog(tmp_path / "run" / "marks.csv"))
    hub.emit("operator", command="mark", detail="before any step")
    hub.emit("experiment.step", step=1, t_s=3.0, levels={}, valid=True, reason="", frames=15)
    hub.emit("operator", command="pause", detail="")
    hub.emit("operator", command="mark", detail="participant laughed, twice")
    with (tmp_path / "run" / "marks.csv").open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert rows == [
        {"t_s": "", "wall_s": "12.500", "note": "before any step"},
        {"t_s": "3.000", "wall_s": "12.500", "note": "participant laughed, twice"},
    ]
    assert isinstance(log, MarkLog) and log.marks == 2
