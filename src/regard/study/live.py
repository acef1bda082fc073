"""000's experiments with real participants: one live session at a time, then all together.

000 §IV ran Experiments 01 and 02 with people, one session each. :func:`run_live_session` runs
the session of one participant: the condition comes from the protocol's assignment for that
participant's number (``P07`` is session 6: Experiment 02 gives it condition ``6 mod 3``, LGM;
Experiment 01 its counterbalancing), a countdown is announced, and the phases run through
:func:`regard.study.evaluation.evaluate` on the participant (a camera participant, so the
person's gaze is scored live). Everything is recorded in ``OUT/P07/session-<UTC time>.mcap``
(:mod:`regard.runtime.live_recording`: gaze, observations, DGEI, goals and phase marks, levels and
robot commands, every step and why it was invalid), and at the end of the session each phase's
score trace and actions on ``/study/phase``. The session's folder also gets its own results,
``session.json`` (a readable summary) and ``gaze.csv`` (every AOI-labelled sample, replayable
with ``regard dgei``). :func:`combine_sessions` reads the recordings of every participant under
``OUT`` (the latest finished one of each) and gives the same
:class:`regard.study.evaluation.Results` as a simulated run, so the table and figures come out of
``Results.write`` and ``write_figures`` unchanged. A session that did not finish (interrupted,
robot lost) has no ``/study/phase`` and is left out, with a warning; its ``session.json`` says
``"finished": false`` and why.
"""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from regard.errors import ConfigError, DataFormatError
from regard.study.evaluation import PhaseTrace, Results, evaluate_policy
from regard.study.protocols import Phase, Protocol

__all__ = [
    "PhaseRecord",
    "SingleSession",
    "combine_sessions",
    "participant_index",
    "run_live_session",
    "session_recordings",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class PhaseRecord:
    """One phase of a live session as recorded on ``/study/phase``.

    Attributes
    ----------
    t
        Session time the record was written (the session's end), s.
    name, condition, goal, controller
        The phase, the session's condition, the phase's goal and who acted.
    times
        Score times relative to the phase's start, s.
    scores
        The DGEI 2.0 scores the policy saw (000 §III-A), 0-100.
    actions
        The action index of each step (0-80).
    """

    t: float
    name: str
    condition: str
    goal: str
    controller: str
    times: tuple[float, ...]
    scores: tuple[float, ...]
    actions: tuple[int, ...]


def participant_index(participant: str) -> int:
    """The session index of a participant code: ``P07`` -> 6 (numbers count from 1).

    Raises
    ------
    ConfigError
        If the code has no number, or the number is 0.
    """
    match = re.fullmatch(r"[A-Za-z_-]*0*(\d+)", participant.strip())
    if not match or int(match.group(1)) < 1:
        raise ConfigError(
            f"participant {participant!r}: expected a code with a number from 1, like P07"
        )
    return int(match.group(1)) - 1


class SingleSession(Protocol):
    """``protocol`` restricted to the session of one participant index (as session 0)."""

    def __init__(self, protocol: Protocol, index: int) -> None:
        self.protocol = protocol
        self.index = index
        self.name = protocol.name
        self.description = protocol.description
        self.conditions = protocol.conditions
        self.phase_names = protocol.phase_names

    def session(self, i: int) -> tuple[str, tuple[Phase, ...]]:
        return self.protocol.session(self.index + i)


def _phase_marks(
    live: Any, phases: tuple[Phase, ...], warmup_s: float, step_s: float
) -> Callable[[float], None]:
    """A ``before_step`` hook that marks each phase's start and its goal in the recording."""
    starts: list[tuple[float, Phase]] = []
    t = warmup_s
    for phase in phases:
        starts.append((t, phase))
        t += max(1, round(phase.duration_s / step_s)) * step_s

    def mark(now: float) -> None:
        while starts and now >= starts[0][0] - 1e-9:
            _, phase = starts.pop(0)
            live.goal(phase.goal.name.lower(), "protocol")
            live.event(f"phase {phase.name}: {phase.controller.value}", "protocol")

    return mark


def run_live_session(
    policy: Any,
    participant: Any,
    protocol: Protocol,
    participant_id: str,
    out_dir: str | Path,
    *,
    settle_s: float = 20.0,
    countdown_s: int = 3,
    say: Callable[[str], None] = lambda text: None,
    wait: Callable[[float], None] = lambda s: None,
    policy_name: str = "default",
    live: Any = None,
) -> tuple[Results, Path]:
    """One participant's session of ``protocol`` (see the module docstring).

    ``live`` is the session's :class:`regard.runtime.live_recording.LiveRecorder` (the CLI
    opens it to record the robot too); without one, the session opens its own in its folder.
    ``participant`` may be a :class:`~regard.runtime.live_recording.LiveParticipant` of that
    recording already (with the robot's reconnection guard). Returns the session's results
    and its folder.
    """
    from regard.runtime.live_recording import LiveParticipant, LiveRecorder

    index = participant_index(participant_id)
    single = SingleSession(protocol, index)
    condition, phases = single.session(0)
    folder = Path(out_dir) / participant_id
    own = live is None
    if live is None:
        live = LiveRecorder.open(
            folder, "session", "experiment",
            {"protocol": protocol.name, "participant": participant_id, "policy": policy_name},
            person=participant_id,
        )  # fmt: skip
    with live if own else _borrowed():
        details = {"protocol": protocol.name, "participant": participant_id, "index": str(index),
                   "condition": condition, "policy": policy_name,
                   "settle_s": repr(float(settle_s))}  # fmt: skip
        live.recorder.add_metadata("experiment", details)
        if not isinstance(participant, LiveParticipant):
            participant = LiveParticipant(participant, live)
        participant.before_step = _phase_marks(live, phases, 3.0, 3.0)

        def announce(text: str) -> None:
            live.event(text, "protocol")
            say(text)

        announce(f"Experiment {protocol.name}, participant {participant_id}: condition {condition}")
        for phase in phases:
            announce(f"  phase {phase.name}: {phase.duration_s:.0f} s, {phase.controller.value}")
        for k in range(countdown_s, 0, -1):
            announce(f"starting in {k}...")
            wait(1.0)
        participant.recorded = []  # the session's gaze, written as gaze.csv
        try:
            results = evaluate_policy(
                policy, lambda i: participant, single, 1, index, settle_s=settle_s,
                policy_name=policy_name,
            )  # fmt: skip
        except BaseException as exc:  # interrupted, robot lost, an error: say so, re-raise
            why = "interrupted (Ctrl-C or SIGTERM)" if isinstance(exc, KeyboardInterrupt) else exc
            unfinished = {"protocol": protocol.name, "participant": participant_id,
                          "index": index, "condition": condition, "finished": False,
                          "reason": str(why), "steps": int(participant.steps),
                          "recording": str(live.path)}  # fmt: skip
            folder.mkdir(parents=True, exist_ok=True)
            text = json.dumps(unfinished, indent=1) + "\n"
            (folder / "session.json").write_text(text, encoding="utf-8")
            raise
        for name, trace in results.traces.items():
            record = PhaseRecord(
                live.now, name, condition, trace.phase.goal.name.lower(),
                trace.phase.controller.value, tuple(float(x) for x in trace.times),
                tuple(float(x) for x in trace.scores[0]), tuple(int(a) for a in trace.actions[0]),
            )  # fmt: skip
            live.write("/study/phase", live.now, record)
        results.write(folder)
        if participant.recorded is not None:
            from regard.perception.recorded import write_gaze_csv

            write_gaze_csv(folder / "gaze.csv", participant.recorded)
        session = {
            "protocol": protocol.name,
            "participant": participant_id,
            "index": index,
            "condition": condition,
            "policy": policy_name,
            "settle_s": settle_s,
            "finished": True,
            "recording": str(live.path),
            "invalid_steps": int(participant.invalid_steps),
            "invalid_reasons": dict(participant.invalid_reasons),
            "steps": int(participant.steps),
            "phases": {
                name: {
                    "times": trace.times.tolist(),
                    "scores": trace.scores[0].tolist(),
                    "actions": trace.actions[0],
                }
                for name, trace in results.traces.items()
            },
        }
        text = json.dumps(session, indent=1) + "\n"
        (folder / "session.json").write_text(text, encoding="utf-8")
        announce(f"session done: {folder}")
    return results, folder


class _borrowed:
    """A no-op context for a recording the caller closes."""

    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


def _recording_order(path: Path) -> tuple[str, int]:
    """``session-<time>.mcap`` before ``session-<time>-2.mcap`` before ``-3`` ..."""
    match = re.fullmatch(r"(.*?)(?:-(\d+))?", path.stem)
    assert match is not None
    return match.group(1), int(match.group(2) or 1)


def session_recordings(
    out_dir: str | Path, protocol: Protocol
) -> list[tuple[Path, dict[str, Any]]]:
    """The latest finished recording of each participant of ``protocol`` under ``out_dir``.

    Returns ``(path, session)`` pairs in participant order, where ``session`` holds the
    ``experiment`` metadata and the ``/study/phase`` records. A recording without them (the
    session did not finish) is skipped with a warning.

    Raises
    ------
    DataFormatError
        If a recording cannot be read (names the file).
    """
    from regard.runtime.recorder import read_recording

    latest: dict[str, tuple[Path, dict[str, Any]]] = {}
    paths = sorted(
        Path(out_dir).glob("*/*.mcap"), key=lambda p: (p.parent.name, *_recording_order(p))
    )
    for path in paths:
        recording = read_recording(path, {"/study/phase", "/live/end"})
        details = recording.metadata.get("experiment")
        if details is None or details.get("protocol") != protocol.name:
            continue
        phases = recording.of("/study/phase")
        if not phases:
            ended = recording.of("/live/end")
            why = ended[-1].data.get("message") or ended[-1].data.get("reason") if ended else ""
            logger.warning(
                "%s: the session did not finish (%s); left out",
                path, why or ("the recording ends early" if not recording.complete else "no end"),
            )  # fmt: skip
            continue
        try:
            session: dict[str, Any] = {
                "protocol": details["protocol"],
                "participant": details["participant"],
                "index": int(details["index"]),
                "condition": details["condition"],
                "policy": details["policy"],
                "settle_s": float(details["settle_s"]),
                "phases": {
                    m.data["name"]: {
                        "times": m.data["times"],
                        "scores": m.data["scores"],
                        "actions": m.data["actions"],
                    }
                    for m in phases
                },
            }
        except (KeyError, TypeError, ValueError) as exc:
            raise DataFormatError(f"not a live experiment recording: {exc!r}", path=path) from exc
        latest[str(session["participant"])] = (path, session)
    return sorted(latest.values(), key=lambda item: int(item[1]["index"]))


def combine_sessions(out_dir: str | Path, protocol: Protocol) -> Results:
    """The results of every recorded session of ``protocol`` under ``out_dir``, from the
    recordings (:func:`session_recordings`).

    Raises
    ------
    DataFormatError
        If no finished session of the protocol is recorded there, or a recording is malformed.
    """
    sessions = [session for _, session in session_recordings(out_dir, protocol)]
    if not sessions:
        raise DataFormatError(
            f"no finished session of Experiment {protocol.name} recorded (*/session-*.mcap)",
            path=Path(out_dir),
        )
    sessions.sort(key=lambda s: int(s["index"]))
    collected: dict[str, list[tuple[Any, Any, list[int]]]] = {}
    phases: dict[str, Phase] = {}
    for data in sessions:
        _, session_phases = protocol.session(int(data["index"]))
        for phase in session_phases:
            run = data["phases"].get(phase.name)
            if run is None:
                continue
            collected.setdefault(phase.name, []).append(
                (np.asarray(run["times"]), np.asarray(run["scores"]), list(run["actions"]))
            )
            phases[phase.name] = phase
    traces = {}
    for name in protocol.phase_names:
        runs = collected.get(name)
        if not runs:
            continue
        length = min(len(r[1]) for r in runs)
        traces[name] = PhaseTrace(
            phases[name],
            np.median(np.stack([r[0][:length] for r in runs]), axis=0),
            np.stack([r[1][:length] for r in runs]),
            [r[2] for r in runs],
        )
    return Results(
        protocol=protocol.name,
        policy=str(sessions[0]["policy"]),
        n=len(sessions),
        seed=0,
        settle_s=float(sessions[0]["settle_s"]),
        traces=traces,
        conditions=[str(s["condition"]) for s in sessions],
    )
