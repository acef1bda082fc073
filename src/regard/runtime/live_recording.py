"""Everything a live session does, recorded: the MCAP recording of ``regard train --online``,
``regard experiment --source`` and ``regard calibrate``.

A live session writes one recording (:class:`regard.runtime.recorder.Recorder`: MCAP with JSON
Schema channels, flushed at least every 0.5 s of wall time, created exclusively so that no
recording is ever overwritten) with the same topics as a ``regard run`` session where they mean
the same thing, so ``regard replay``, ``regard export`` and the HTML report read it:

``/gaze``
    Every AOI-labelled gaze sample of the person (``person_id`` is the session's participant:
    the camera participant follows one person; the tracker's id is in ``/live/step``).
``/observations``
    Everyone the camera saw in each processed frame.
``/dgei``
    DGEI 2.0 of ``/gaze`` over the whole session (000 §III-A), as ``regard run`` computes it
    (``regard replay`` recomputes it from ``/gaze`` and compares).
``/levels``, ``/robot/command``
    The behaviour levels sent to the robot, and every robot command (levels, speech, rest)
    with its outcome.
``/goal``, ``/action``
    The goal in force, and each policy step: score, reward (000 eq. (4)), action.
``/live/step``
    One record per step of the camera participant: levels, whether it was valid and why not
    (the person left, the camera stalled, the robot connection was down), frames, coverage.
``/calibration/prompt``, ``/calibration/result``
    What the person was asked to look at, and the calibration's per-target report.
``/study/phase``
    At the end of a live experiment session, each phase's score trace and actions (what
    ``regard experiment --combine`` reads).
``/runtime/health``, ``/events/mark``, ``/live/end``
    Robot connection lost / reconnected / given up, signals and marks, and how the session
    ended (``minutes``, ``stop``, ``robot``, ``error: ...``).

Session time (the log time of every message) is the participant's time laid end to end: each
``reset`` of the participant (a new training episode) continues where the previous step ended,
so it never goes back; a video source gives the same times on every run.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import platform
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from regard import __version__
from regard.config import to_mapping
from regard.engagement.dgei import DGEIBank, DGEIConfig
from regard.robots.reconnect import ReconnectingRobot, RobotConnectionLost
from regard.robots.wrapper import RobotWrapper
from regard.runtime.messages import HealthEvent, MarkEvent, ObservationFrame
from regard.runtime.participant_wrapper import ParticipantWrapper
from regard.runtime.recorder import Recorder, open_unique
from regard.types import BehaviorLevels, CommandResult, GazeSample, Robot

__all__ = [
    "LIVE_TOPICS",
    "CalibrationOutcome",
    "LiveParticipant",
    "LiveRecorder",
    "LiveStep",
    "RecordingRobot",
    "RobotCommand",
    "SessionEnd",
    "recording_paths",
]

logger = logging.getLogger(__name__)

LIVE_TOPICS: dict[str, str] = {
    "/live/step": "LiveStep: one step of the camera participant, valid or not and why",
    "/robot/command": "RobotCommand: a command sent to the robot and its outcome",
    "/calibration/prompt": "MarkEvent: what the person was asked to look at",
    "/calibration/result": "the calibration's per-target held-out report",
    "/study/phase": "one phase of a live experiment session: score trace and actions",
    "/live/end": "SessionEnd: how the session ended",
}
"""The topics a live session adds to those of :data:`regard.runtime.messages.TOPICS`."""


@dataclass(frozen=True, slots=True)
class LiveStep:
    """One step of a live participant (see :class:`regard.perception.participant.StepReport`).

    Attributes
    ----------
    t, dt
        Session time of the step's start and its length, s.
    levels
        The levels the policy asked for.
    valid
        Whether the step was learned from and scored.
    reason
        Why not (``""`` when valid), e.g. ``person lost`` or ``robot connection lost``.
    frames, person_frames, valid_samples
        Frames processed, with the person tracked, with the gaze seen.
    coverage
        Share of ``dt`` the frames spanned, 0-1.
    tracker_id
        The tracker's id of the person followed (``""``: nobody).
    levels_applied
        Whether the levels were sent to the robot.
    robot_connected
        Whether the robot's connection was up for the whole step.
    """

    t: float
    dt: float
    levels: BehaviorLevels
    valid: bool
    reason: str
    frames: int
    person_frames: int
    valid_samples: int
    coverage: float
    tracker_id: str
    levels_applied: bool
    robot_connected: bool


@dataclass(frozen=True, slots=True)
class RobotCommand:
    """A command sent to the robot at ``t`` (s): ``command`` (``apply_behavior``, ``say``,
    ``rest``, ``connect``), its ``detail`` and whether it succeeded."""

    t: float
    command: str
    detail: str
    ok: bool
    message: str


@dataclass(frozen=True, slots=True)
class SessionEnd:
    """How a live session ended at ``t`` (s): ``reason`` is ``done``, ``minutes``, ``cap``,
    ``stop`` (Ctrl-C, SIGTERM), ``source``, ``robot`` (connection given up), ``refused`` (a
    calibration too poor) or ``error``; ``ok`` whether that is a normal end."""

    t: float
    reason: str
    ok: bool
    message: str = ""


@dataclass(frozen=True, slots=True)
class CalibrationOutcome:
    """The outcome of ``regard calibrate`` (``kind`` ``fit`` or ``check``) at ``t`` (s): whether
    it was accepted, the refusal's message, each target's held-out report
    (:class:`regard.runtime.calibration.TargetReport`) and the map written or checked."""

    t: float
    kind: str
    ok: bool
    message: str
    targets: tuple[Any, ...]
    aois: str


def recording_paths(folder: Path, stem: str) -> Iterator[Path]:
    """``STEM-<UTC time>.mcap``, then ``STEM-<UTC time>-2.mcap``, ... in ``folder``."""
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    yield folder / f"{stem}-{stamp}.mcap"
    for k in range(2, 10_000):
        yield folder / f"{stem}-{stamp}-{k}.mcap"


class LiveRecorder:
    """The recording of one live session (see the module docstring).

    Parameters
    ----------
    recorder
        The open MCAP recorder.
    person
        The participant's label in ``/gaze`` and ``/action`` (``P07``; ``participant``).
    dgei
        DGEI 2.0 configuration of ``/dgei``.
    """

    def __init__(
        self, recorder: Recorder, *, person: str = "participant", dgei: DGEIConfig | None = None
    ) -> None:
        self.recorder = recorder
        self.person = person
        self.now = 0.0
        """The latest session time reached, s."""
        self.bank = DGEIBank(dgei or DGEIConfig())
        self.ended: SessionEnd | None = None
        self._goal: str | None = None
        self._previous_score: float | None = None
        self._writing = False
        self._interrupted = False

    @classmethod
    def open(
        cls,
        folder: str | Path,
        stem: str,
        kind: str,
        settings: dict[str, Any],
        *,
        person: str = "participant",
        flush_interval_s: float = 0.5,
    ) -> LiveRecorder:
        """A new recording ``FOLDER/STEM-<UTC time>.mcap`` (never an existing file).

        ``kind`` (``online``, ``experiment``, ``calibration``) and ``settings`` (the command's
        options) go into the ``session`` metadata.
        """
        dgei = DGEIConfig()
        config = {"kind": kind, "person": person, "seed": 0, "scene_stages": False, **settings}
        metadata = {
            "session": {"config": json.dumps(config, default=str)},
            "engagement": {"dgei": json.dumps(to_mapping(dgei))},
            "versions": {
                "regard": __version__,
                "python": platform.python_version(),
                "numpy": np.__version__,
            },
        }
        recorder = open_unique(
            recording_paths(Path(folder), stem),
            flush_interval_s=flush_interval_s,
            metadata=metadata,
        )
        logger.info("recording to %s", recorder.path)
        return cls(recorder, person=person, dgei=dgei)

    @property
    def path(self) -> Path:
        """The recording's file."""
        return self.recorder.path

    def advance(self, t: float) -> float:
        """Move session time forward to ``t`` (never back); returns the time now."""
        self.now = max(self.now, float(t))
        return self.now

    def write(self, topic: str, t: float, payload: Any) -> None:
        """Record ``payload`` on ``topic`` at session time ``t``, s."""
        self._writing = True
        try:
            self.recorder.write(topic, t, payload)
        finally:
            self._writing = False
        if self._interrupted:
            self._interrupted = False
            raise KeyboardInterrupt

    def interrupt(self) -> None:
        """End the session from a signal handler: raise ``KeyboardInterrupt`` now or, while a
        message is being written, as soon as it is written (no record is cut in half)."""
        if self._writing:
            self._interrupted = True
            return
        raise KeyboardInterrupt

    def event(self, note: str, source: str = "live") -> None:
        """A mark on ``/events/mark`` now."""
        self.write("/events/mark", self.now, MarkEvent(self.now, note, source))

    def health(self, kind: str, message: str, stage: str = "robot") -> None:
        """A health event on ``/runtime/health`` now (``robot-lost``, ``robot-reconnected``...)."""
        self.write("/runtime/health", self.now, HealthEvent(self.now, kind, stage, message))

    def prompt(self, text: str) -> None:
        """A calibration prompt shown (and spoken) now."""
        self.write("/calibration/prompt", self.now, MarkEvent(self.now, text, "calibration"))

    def goal(self, goal: str, source: str = "schedule") -> None:
        """The goal in force from now (written when it changes)."""
        from regard.runtime.messages import GoalChange

        if goal != self._goal:
            self._goal = goal
            self.write("/goal", self.now, GoalChange(self.now, goal, source))

    def online_step(self, row: dict[str, Any], reward_scale: float = 1.0) -> None:
        """One step of online training (a row of ``run_online``'s log, with ``reward`` and
        ``action``): the goal and an ``/action`` record (reward back in eq. (4)'s units)."""
        from regard.behavior.modulation.actions import action_to_delta
        from regard.behavior.modulation.goals import GoalBands
        from regard.runtime.messages import ActionRecord

        goal = str(row["goal"])
        self.goal(goal)
        score = float(row["score"])
        previous = score if self._previous_score is None else self._previous_score
        self._previous_score = score
        if "action" not in row:
            return
        action = int(row["action"])
        record = ActionRecord(
            self.now, self.person, goal, score, previous,
            GoalBands().category(score).name.lower(),
            float(row.get("reward", float("nan"))) / reward_scale, action,
            action_to_delta(action),
        )  # fmt: skip
        self.write("/action", self.now, record)

    def gaze(self, samples: list[GazeSample]) -> None:
        """Record samples (already in session time) and the DGEI 2.0 scores they complete."""
        for sample in samples:
            self.write("/gaze", sample.t, sample)
        for score in self.bank.update_many(samples):
            self.write("/dgei", score.t, score)

    def end(self, reason: str, ok: bool, message: str = "") -> None:
        """Record how the session ended (the first call counts)."""
        if self.ended is None:
            self.ended = SessionEnd(self.now, reason, ok, message)
            self.write("/live/end", self.now, self.ended)

    def close(self) -> None:
        """Write the summary and close the file (safe to call twice)."""
        self.recorder.close()

    def __enter__(self) -> LiveRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """End (``done``, or why it failed) and close, whatever happened."""
        try:
            if exc is None:
                self.end("done", True)
            elif isinstance(exc, KeyboardInterrupt):
                self.end("stop", False, "interrupted (Ctrl-C or SIGTERM)")
            elif isinstance(exc, RobotConnectionLost):
                self.end("robot", False, str(exc))
            else:
                self.end("error", False, f"{type(exc).__name__}: {exc}")
        finally:
            self.close()


class RecordingRobot(RobotWrapper):
    """A :class:`regard.types.Robot` that records every command on ``/robot/command`` and the
    levels it sent on ``/levels`` (motor frames pass unrecorded: ``regard run`` logs those)."""

    def __init__(self, robot: Robot, live: LiveRecorder) -> None:
        super().__init__(robot)
        self.live = live

    def _log(self, command: str, detail: str, result: CommandResult) -> CommandResult:
        t = self.live.now
        self.live.write(
            "/robot/command", t, RobotCommand(t, command, detail, result.ok, result.message)
        )
        return result

    def connect(self) -> CommandResult:
        return self._log("connect", "", self.robot.connect())

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        result = self.robot.apply_behavior(levels)
        if result.ok:
            self.live.write("/levels", self.live.now, levels)
        detail = "h{} n{} g{} v{}".format(*levels.as_tuple())
        return self._log("apply_behavior", detail, result)

    def say(self, text: str, volume: float) -> CommandResult:
        return self._log("say", text, self.robot.say(text, volume))

    def rest(self) -> CommandResult:
        return self._log("rest", "", self.robot.rest())


class LiveParticipant(ParticipantWrapper):
    """A camera participant whose every step is recorded and checked against the robot link.

    It is a :class:`regard.types.Participant` like the one it wraps (``GazeModulationEnv``,
    ``evaluate_policy`` and the calibration take it unchanged) and adds:

    - the recording of the step (``/gaze``, ``/observations``, ``/dgei``, ``/live/step``);
    - with a ``guard`` (:class:`regard.robots.reconnect.ReconnectingRobot`), a step during which
      the robot connection was down is invalid (``robot connection lost``): nothing is learned
      from it; once the guard has given up, the next step raises
      :class:`~regard.robots.reconnect.RobotConnectionLost`.

    Parameters
    ----------
    inner
        The :class:`regard.perception.participant.CameraParticipant`.
    live
        The session's recording.
    guard
        The robot's reconnection guard, if a robot is connected.
    before_step
        Called with the session time of each step's start (an experiment's phase marks).
    """

    def __init__(
        self,
        inner: Any,
        live: LiveRecorder,
        guard: ReconnectingRobot | None = None,
        *,
        before_step: Callable[[float], None] | None = None,
    ) -> None:
        super().__init__(inner)
        self.live = live
        self.guard = guard
        self.before_step = before_step
        self._base = 0.0
        self._valid = True
        self.last_step: Any = None
        self.steps = 0
        self.invalid_steps = 0
        self.invalid_reasons: dict[str, int] = {}
        """Invalid steps per reason."""

    @property
    def step_valid(self) -> bool:
        """Whether the last step was valid (camera and robot alike)."""
        return self._valid

    def reset(self, rng: np.random.Generator) -> None:
        """A new session of the participant; session time goes on from where it was."""
        self.inner.reset(rng)
        self._base = self.live.now
        self._valid = True
        self.last_step = None

    def respond(self, behavior: BehaviorLevels, t: float, dt: float) -> list[GazeSample]:
        """The wrapped participant's step, recorded (see the class docstring).

        Raises
        ------
        RobotConnectionLost
            If the robot's connection was given up before this step.
        """
        guard = self.guard
        if guard is not None and guard.gave_up:
            raise RobotConnectionLost(guard.reason)
        start = self.live.advance(self._base + t)
        if self.before_step is not None:
            self.before_step(start)
        up_before = guard is None or guard.check()
        outages = 0 if guard is None else guard.outages
        seen: list[Any] = []
        hook = getattr(self.inner, "on_frame", None)

        def collect(frame: Any, result: Any) -> None:
            seen.append(result)
            if hook is not None:
                hook(frame, result)

        self.inner.on_frame = collect
        try:
            samples = self.inner.respond(behavior, t, dt)
        finally:
            self.inner.on_frame = hook
        up = up_before and (guard is None or (guard.check() and guard.outages == outages))
        report = self.inner.last_step
        reason = "" if report is None else str(report.reason)
        if not up and not reason:
            reason = "robot connection lost"
        self._valid = not reason
        if report is not None and dataclasses.is_dataclass(report):
            report = dataclasses.replace(report, valid=self._valid, reason=reason)  # type: ignore[type-var]
        self.last_step = report
        self.steps += 1
        if reason:
            self.invalid_steps += 1
            self.invalid_reasons[reason] = self.invalid_reasons.get(reason, 0) + 1
        retimed = [
            dataclasses.replace(s, t=self._base + s.t, person_id=self.live.person) for s in samples
        ]
        if len(seen) == len(retimed):  # one sample per processed frame
            for sample, result in zip(retimed, seen, strict=True):
                observations = tuple(
                    dataclasses.replace(p.observation, t=sample.t) for p in result.people
                )
                self.live.write("/observations", sample.t, ObservationFrame(sample.t, observations))
        self.live.gaze(retimed)
        get = (lambda name, default: getattr(report, name, default)) if report else None
        step = LiveStep(
            start, float(dt), behavior, self._valid, reason,
            int(get("frames", 0)) if get else len(samples),
            int(get("person_frames", 0)) if get else 0,
            int(get("valid_samples", 0)) if get else sum(s.valid for s in samples),
            float(get("coverage", 0.0)) if get else 0.0,
            str(get("person_id", "") or "") if get else "",
            bool(get("levels_applied", False)) if get else False,
            up,
        )  # fmt: skip
        self.live.write("/live/step", start, step)
        self.live.advance(start + dt)
        return list(samples)

    def close(self) -> None:
        """Close the wrapped participant (its source and models)."""
        self.inner.close()
