"""The guided AOI calibration of a person in front of a camera, and its check.

DGEI 2.0 counts gaze over "the calibrated set of Areas Of Interest" (000 §III-A). The procedure
follows the usual eye-tracking protocol: for each target in turn the person is asked (on screen,
and by the robot when one is connected) to look at it; the first ``settle_s`` after the prompt
are discarded (the saccade and the head turn), then ``fixation_s`` of the person's gaze is
collected through a :class:`regard.perception.participant.CameraParticipant`. The targets are
visited ``rounds`` times (default 2): the first round is fitted
(:func:`regard.engagement.aoi.fit_aois`: median centre, robust extent) and the later rounds are
held out, so the reported accuracy is on fixations the fit never saw.

Per target the report gives the accuracy, the angle between the held-out fixation's median
direction and the fitted centre (degrees, the eye-tracking sense of accuracy); the precision,
the held-out samples' robust angular spread (degrees); and the share of held-out samples the map
assigns to that target. A calibration is refused (:class:`CalibrationRefused`, naming the target
and why) when a target's gaze was seen in too few frames, its accuracy is worse than
``max_accuracy_deg`` or its share is below ``min_share``. :func:`check_calibration` runs the
same collection against a saved map (every round held out).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from regard.engagement.aoi import AOIMap, CalibrationConfig, fit_aois
from regard.errors import ConfigError, RegardError
from regard.runtime.progress import ProgressEvent, ProgressSink
from regard.types import BehaviorLevels, GazeSample, Robot

__all__ = [
    "CalibrationProcedure",
    "CalibrationRefused",
    "CalibrationResult",
    "TargetReport",
    "check_calibration",
    "prompt_for",
    "run_calibration",
]

logger = logging.getLogger(__name__)

_MAD_TO_STD = 1.4826

_PROMPTS = {
    "robot_head": "Please look at the robot's face.",
    "robot_body": "Please look at the robot's body.",
    "screen": "Please look at the screen.",
}


def prompt_for(target: str) -> str:
    """What the person is asked for ``target`` (``"Please look at the screen."``)."""
    return _PROMPTS.get(target, f"Please look at the {target.replace('_', ' ')}.")


class CalibrationRefused(RegardError):
    """The calibration is too poor to use; the message names the target and why."""

    def __init__(self, message: str, result: CalibrationResult) -> None:
        super().__init__(message)
        self.result = result


@dataclass(frozen=True, slots=True)
class CalibrationProcedure:
    """The guided procedure and its acceptance thresholds.

    Attributes
    ----------
    targets
        The AOIs to calibrate, in the order they are visited.
    settle_s
        Time after each prompt that is discarded, s.
    fixation_s
        Time of gaze collected per target and round, s.
    rounds
        Visits of every target; the first is fitted, the others held out (>= 2 to report
        held-out accuracy).
    min_valid_share
        Least share of a fixation's frames with the person's gaze seen, 0-1.
    max_accuracy_deg
        Worst accepted held-out accuracy, degrees (twice the 3.9° error L2CS-Net reports on
        MPIIFaceGaze, the estimator of 000 §III-A, is about the spread of one fixation).
    min_share
        Least share of a target's held-out samples assigned to it, 0-1.
    fit
        How the AOIs are fitted.
    """

    targets: tuple[str, ...] = ("robot_head", "robot_body", "screen")
    settle_s: float = 1.0
    fixation_s: float = 3.0
    rounds: int = 2
    min_valid_share: float = 0.5
    max_accuracy_deg: float = 8.0
    min_share: float = 0.7
    fit: CalibrationConfig = field(default_factory=CalibrationConfig)

    def __post_init__(self) -> None:
        if not self.targets or len(set(self.targets)) != len(self.targets):
            raise ConfigError(f"calibration targets must be distinct and non-empty: {self.targets}")
        if not 0.0 <= self.settle_s <= 10.0:
            raise ConfigError(f"settle_s={self.settle_s} is outside 0..10 s")
        if not 0.5 <= self.fixation_s <= 30.0:
            raise ConfigError(f"fixation_s={self.fixation_s} is outside 0.5..30 s")
        if not 1 <= self.rounds <= 5:
            raise ConfigError(f"rounds={self.rounds} is outside 1..5")
        for name in ("min_valid_share", "min_share"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"{name}={getattr(self, name)} is outside [0, 1]")
        if not self.max_accuracy_deg > 0:
            raise ConfigError(f"max_accuracy_deg={self.max_accuracy_deg} must be > 0")


@dataclass(frozen=True, slots=True)
class TargetReport:
    """Held-out quality of one target.

    Attributes
    ----------
    target
        The AOI.
    samples
        Held-out samples with the gaze seen.
    valid_share
        Share of the held-out frames with the gaze seen, 0-1.
    accuracy_deg
        Angle between the held-out median direction and the AOI's centre, degrees (NaN: none).
    precision_deg
        Robust angular spread of the held-out samples around their median, degrees.
    share_correct
        Share of held-out samples the map assigns to this target, 0-1.
    problem
        Why the target fails (``""``: it passes).
    """

    target: str
    samples: int
    valid_share: float
    accuracy_deg: float
    precision_deg: float
    share_correct: float
    problem: str = ""


@dataclass(frozen=True, slots=True)
class CalibrationResult:
    """A fitted (or checked) map and its per-target report."""

    aoi_map: AOIMap
    targets: tuple[TargetReport, ...]

    @property
    def ok(self) -> bool:
        """Whether every target passes."""
        return all(not t.problem for t in self.targets)

    @property
    def failures(self) -> list[TargetReport]:
        """The targets that fail."""
        return [t for t in self.targets if t.problem]


def _collect(
    participant: Any,
    target: str,
    procedure: CalibrationProcedure,
    t: float,
    say: Callable[[str], None],
    tell: Callable[..., None] = lambda kind, **data: None,
    visit: tuple[int, int] = (0, 1),
) -> tuple[list[GazeSample], float]:
    k, rounds = visit
    n = len(procedure.targets)
    tell("calibration.prompt", target=target, text=prompt_for(target), visit=k + 1,
         visits=n * rounds, round=k // n + 1, rounds=rounds)  # fmt: skip
    say(prompt_for(target))
    levels = BehaviorLevels()
    if procedure.settle_s > 0:
        tell("calibration.phase", target=target, phase="settle", duration_s=procedure.settle_s)
        participant.respond(levels, t, procedure.settle_s)
        t += procedure.settle_s
    tell("calibration.phase", target=target, phase="fixation", duration_s=procedure.fixation_s)
    samples = participant.respond(levels, t, procedure.fixation_s)
    tell("calibration.collected", target=target, round=k // n + 1, frames=len(samples),
         seen=sum(1 for s in samples if s.valid))  # fmt: skip
    return samples, t + procedure.fixation_s


def _teller(progress: ProgressSink | None) -> Callable[..., None]:
    def tell(kind: str, **data: Any) -> None:
        if progress is not None:
            progress(ProgressEvent(kind, data, time.monotonic()))

    return tell


def _told(result: CalibrationResult, refusal: str | None) -> dict[str, Any]:
    rows = [
        {"target": t.target, "samples": t.samples, "valid_share": t.valid_share,
         "accuracy_deg": t.accuracy_deg if math.isfinite(t.accuracy_deg) else None,
         "precision_deg": t.precision_deg if math.isfinite(t.precision_deg) else None,
         "share_correct": t.share_correct, "problem": t.problem}
        for t in result.targets
    ]  # fmt: skip
    return {"ok": refusal is None, "targets": rows, "refusal": refusal}


def _report(
    aoi_map: AOIMap, target: str, samples: Sequence[GazeSample], procedure: CalibrationProcedure
) -> TargetReport:
    seen = [s for s in samples if s.valid and math.isfinite(s.yaw) and math.isfinite(s.pitch)]
    share_seen = len(seen) / len(samples) if samples else 0.0
    if not seen or share_seen < procedure.min_valid_share:
        return TargetReport(target, len(seen), share_seen, math.nan, math.nan, 0.0,
                            f"the face/gaze was seen in {share_seen:.0%} of the frames "
                            f"(needs {procedure.min_valid_share:.0%}): is the person in view "
                            "and facing the camera?")  # fmt: skip
    yaw = np.array([s.yaw for s in seen])
    pitch = np.array([s.pitch for s in seen])
    my, mp = float(np.median(yaw)), float(np.median(pitch))
    aoi = aoi_map[target]
    accuracy = math.degrees(math.hypot(my - aoi.yaw, mp - aoi.pitch))
    spread = _MAD_TO_STD * float(np.median(np.hypot(yaw - my, pitch - mp)))
    labels = aoi_map.label_many(yaw, pitch)
    share = sum(1 for label in labels if label == target) / len(labels)
    problem = ""
    if accuracy > procedure.max_accuracy_deg:
        problem = (
            f"held-out gaze is {accuracy:.1f}° from the fitted centre "
            f"(at most {procedure.max_accuracy_deg:.1f}°): the person looked elsewhere or moved"
        )
    elif share < procedure.min_share:
        others = sorted({label for label in labels if label != target and label is not None})
        problem = (
            f"only {share:.0%} of its held-out samples fall on it (needs "
            f"{procedure.min_share:.0%}; the rest on {', '.join(others) or 'nothing'}): "
            "the targets are too close together for this camera, or the fixation was unsteady"
        )
    return TargetReport(target, len(seen), share_seen, accuracy, math.degrees(spread), share,
                        problem)  # fmt: skip


def run_calibration(
    participant: Any,
    procedure: CalibrationProcedure | None = None,
    *,
    say: Callable[[str], None] = lambda text: None,
    robot: Robot | None = None,
    fallback: str = "elsewhere",
    progress: ProgressSink | None = None,
) -> CalibrationResult:
    """The guided procedure on ``participant`` (a camera participant); fits and reports.

    ``say`` shows each prompt; with a ``robot`` the robot also speaks it. ``progress`` is told
    every prompt, phase, collection and the result or refusal
    (:mod:`regard.runtime.progress`: what the terminal and the console show).

    Raises
    ------
    CalibrationRefused
        If a target fails (too few samples, poor accuracy, or too few samples assigned right).
    """
    procedure = procedure or CalibrationProcedure()

    def announce(text: str) -> None:
        say(text)
        if robot is not None:
            result = robot.say(text, 0.6)
            if not result.ok:
                logger.warning("the robot could not say the prompt: %s", result.message)

    tell = _teller(progress)
    tell("calibration.start", mode="fit", targets=list(procedure.targets),
         rounds=procedure.rounds, settle_s=procedure.settle_s,
         fixation_s=procedure.fixation_s)  # fmt: skip
    try:
        result = _fit(participant, procedure, announce, tell, fallback)
    except CalibrationRefused as refused:
        tell("calibration.result", **_told(refused.result, str(refused)))
        raise
    tell("calibration.result", **_told(result, None))
    return result


def _fit(
    participant: Any,
    procedure: CalibrationProcedure,
    announce: Callable[[str], None],
    tell: Callable[..., None],
    fallback: str,
) -> CalibrationResult:
    participant.reset(np.random.default_rng(0))
    t = 0.0
    rounds: list[dict[str, list[GazeSample]]] = []
    visit = 0
    for _ in range(procedure.rounds):
        collected: dict[str, list[GazeSample]] = {}
        for target in procedure.targets:
            collected[target], t = _collect(participant, target, procedure, t, announce, tell,
                                            (visit, procedure.rounds))  # fmt: skip
            visit += 1
        rounds.append(collected)
    if procedure.rounds > 1:
        fitted, held_out = rounds[0], rounds[1:]
    else:  # one round: fit the first half of each fixation, hold out the second
        fitted = {k: v[: len(v) // 2] for k, v in rounds[0].items()}
        held_out = [{k: v[len(v) // 2 :] for k, v in rounds[0].items()}]
    yaw, pitch, labels = [], [], []
    for target, samples in fitted.items():
        for s in samples:
            if s.valid:
                yaw.append(s.yaw)
                pitch.append(s.pitch)
                labels.append(target)
    empty = [name for name in procedure.targets if name not in labels]
    if empty:
        reports = tuple(
            TargetReport(name, 0, 0.0, math.nan, math.nan, 0.0,
                         "the face/gaze was never seen while it was asked for")
            for name in empty
        )  # fmt: skip
        raise CalibrationRefused(_refusal(reports), CalibrationResult(_placeholder(), reports))
    try:
        aoi_map = fit_aois(yaw, pitch, labels, fallback=fallback, config=procedure.fit)
    except RegardError as exc:
        raise CalibrationRefused(
            f"calibration refused: {exc}", CalibrationResult(_placeholder(), ())
        ) from exc
    reports = tuple(
        _report(aoi_map, target, [s for r in held_out for s in r[target]], procedure)
        for target in procedure.targets
    )
    result = CalibrationResult(aoi_map, reports)
    if not result.ok:
        raise CalibrationRefused(_refusal(result.failures), result)
    return result


def check_calibration(
    participant: Any,
    aoi_map: AOIMap,
    procedure: CalibrationProcedure | None = None,
    *,
    say: Callable[[str], None] = lambda text: None,
    robot: Robot | None = None,
    progress: ProgressSink | None = None,
) -> CalibrationResult:
    """Collect one round of fixations and report ``aoi_map``'s accuracy on them.

    Targets default to the map's regions. Raises :class:`CalibrationRefused` when one fails.
    ``progress`` is told as by :func:`run_calibration`.
    """
    procedure = procedure or CalibrationProcedure(targets=tuple(a.name for a in aoi_map.aois))
    unknown = [t for t in procedure.targets if t not in {a.name for a in aoi_map.aois}]
    if unknown:
        raise ConfigError(f"the AOI map has no target(s) {', '.join(unknown)}")
    tell = _teller(progress)
    tell("calibration.start", mode="check", targets=list(procedure.targets), rounds=1,
         settle_s=procedure.settle_s, fixation_s=procedure.fixation_s)  # fmt: skip
    participant.reset(np.random.default_rng(0))
    t = 0.0
    reports = []
    for visit, target in enumerate(procedure.targets):

        def announce(text: str) -> None:
            say(text)
            if robot is not None:
                robot.say(text, 0.6)

        samples, t = _collect(participant, target, procedure, t, announce, tell, (visit, 1))
        reports.append(_report(aoi_map, target, samples, procedure))
    result = CalibrationResult(aoi_map, tuple(reports))
    if not result.ok:
        refusal = _refusal(result.failures)
        tell("calibration.result", **_told(result, refusal))
        raise CalibrationRefused(refusal, result)
    tell("calibration.result", **_told(result, None))
    return result


def _refusal(failures: Sequence[TargetReport]) -> str:
    parts = [f"{t.target}: {t.problem}" for t in failures]
    return "calibration refused; " + "; ".join(parts)


def _placeholder() -> AOIMap:
    from regard.engagement.aoi import default_aoi_map

    return default_aoi_map()
