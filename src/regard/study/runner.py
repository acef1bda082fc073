"""Running one participant's session of a study through the runtime.

:class:`ParticipantRun` turns the participant's condition into a
:class:`~regard.runtime.session.Session`: the session lasts the condition's phases, its goal
schedule is their goals, and the modulation stage follows each phase's controller
(:class:`PhasedModulation`: the policy, uniformly random actions, or the inactive levels). The
phase in force is published on ``/study/phase`` (so a recording carries it), and a bus tap
(:class:`SessionCollector`) keeps the modulated participant's DGEI scores, the actions, the
health events and the face-lost samples as the CSV tables the analysis reads.

A simulated participant is individual ``index`` of the study's simulated population on the
``sim:seated`` source; a live participant is whoever the ``source`` string names (the camera
sources of ``regard run``), with the robot the ``robot`` string names: both are handed to
:class:`~regard.runtime.config.SessionConfig` as they are, and the runtime checks them.

The attempt is written under the folder's ``.running/<id>/`` and moved into place only when
it ends (:mod:`regard.study.folder`).
"""

from __future__ import annotations

import csv
import json
import logging
import os
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from regard.behavior.modulation.actions import action_label
from regard.behavior.modulation.random_policy import RandomPolicy
from regard.errors import ConfigError
from regard.runtime.bus import Envelope
from regard.runtime.config import SessionConfig
from regard.runtime.session import Session
from regard.runtime.stages import ModulationStage
from regard.runtime.summary import SessionSummary
from regard.study.folder import StudyFolder
from regard.study.protocols import Controller, Phase
from regard.types import BehaviorLevels

__all__ = [
    "PHASE_TOPIC",
    "ParticipantRun",
    "PhaseChange",
    "PhaseSchedule",
    "PhasedModulation",
    "Progress",
    "SessionCollector",
    "session_seed",
]

logger = logging.getLogger(__name__)

PHASE_TOPIC = "/study/phase"
"""The topic on which the phase in force is announced."""


@dataclass(frozen=True, slots=True)
class PhaseChange:
    """The study phase in force from ``t`` (s): its name, index, controller and goal."""

    t: float
    phase: str
    index: int
    mode: str
    goal: str
    controller: str
    duration_s: float


class PhaseSchedule:
    """The phases of one session, back to back from t = 0.

    Raises
    ------
    ConfigError
        If there are no phases.
    """

    def __init__(self, phases: Sequence[Phase]) -> None:
        if not phases:
            raise ConfigError("a session needs at least one phase")
        self.phases = tuple(phases)
        starts = np.cumsum([0.0] + [p.duration_s for p in self.phases])
        self.starts = tuple(float(s) for s in starts[:-1])
        self.duration_s = float(starts[-1])

    def index_at(self, t: float) -> int:
        """The index of the phase in force at ``t`` (the last one at and after the end)."""
        k = int(np.searchsorted(np.asarray(self.starts), t + 1e-9, side="right")) - 1
        return min(max(k, 0), len(self.phases) - 1)

    def goals(self) -> tuple[tuple[float, str], ...]:
        """The session's goal schedule: ``(start s, goal)`` of every phase."""
        return tuple(
            (s, p.goal.name.lower()) for s, p in zip(self.starts, self.phases, strict=True)
        )

    def bounds(self, k: int) -> tuple[float, float]:
        """(start, end) of phase ``k``, s."""
        return self.starts[k], self.starts[k] + self.phases[k].duration_s


class PhasedModulation(ModulationStage):
    """000's modulation stage, with each phase's controller choosing the actions.

    ``policy`` phases run the session's policy, ``random`` phases a :class:`RandomPolicy`
    (000's autonomous-life baseline), and ``inactive`` phases hold the inactive levels
    (``BehaviorLevels()``: "The robot remained inactive during the first minute", 000 §IV-B)
    and take no action. It takes over the session's own modulation stage, its subscription
    and state included, so the bus carries no second ``/dgei`` queue.

    Parameters
    ----------
    inner
        The session's modulation stage.
    schedule
        The session's phases.
    baseline
        Acts in ``random`` phases.
    """

    def __init__(
        self, inner: ModulationStage, schedule: PhaseSchedule, baseline: RandomPolicy
    ) -> None:
        vars(self).update(vars(inner))
        self.schedule = schedule
        self.baseline = baseline
        self.main_policy = inner.policy
        self._phase: int | None = None

    def reset(self) -> None:
        """Restart from the inactive levels, both controllers reset."""
        self.policy = self.main_policy
        super().reset()
        self.baseline.reset()
        self._phase = None

    def step(self, t: float) -> None:
        """Announce a phase change, then act as the phase's controller says."""
        k = self.schedule.index_at(t)
        phase = self.schedule.phases[k]
        if k != self._phase:
            self._phase = k
            start, _ = self.schedule.bounds(k)
            self.bus.publish(
                PHASE_TOPIC,
                t,
                PhaseChange(
                    t=start,
                    phase=phase.name,
                    index=k,
                    mode=phase.mode,
                    goal=phase.goal.name.lower(),
                    controller=phase.controller.value,
                    duration_s=phase.duration_s,
                ),
            )
        if phase.controller is Controller.INACTIVE:
            self._score()  # keep the latest score current for the next active phase
            self.levels = BehaviorLevels()
            self._previous = None
            self.bus.publish("/levels", t, self.levels)
            return
        self.policy = self.main_policy if phase.controller is Controller.POLICY else self.baseline
        try:
            super().step(t)
        finally:
            self.policy = self.main_policy


class SessionCollector:
    """A bus tap that keeps what the analysis of a session needs.

    Attributes
    ----------
    dgei
        ``(t, score, raw)`` of the modulated participant's DGEI 2.0 scores.
    actions
        ``(t, goal, score, reward, action)`` of every policy step.
    events
        ``(t, kind, stage, message)`` health events (stalls, resumes, failures).
    samples, lost
        Gaze samples of the participant, and how many had no face (``valid=False``).
    """

    def __init__(self, person_id: str) -> None:
        self.person_id = person_id
        self.dgei: list[tuple[float, float, float]] = []
        self.actions: list[tuple[float, str, float, float, int]] = []
        self.events: list[tuple[float, str, str, str]] = []
        self.samples = 0
        self.lost = 0

    def __call__(self, envelope: Envelope) -> None:
        topic, payload = envelope.topic, envelope.payload
        if topic == "/dgei" and payload.person_id == self.person_id:
            self.dgei.append((float(payload.t), float(payload.score), float(payload.raw)))
        elif topic == "/action" and payload.person_id == self.person_id:
            self.actions.append(
                (envelope.t, payload.goal, payload.score, payload.reward, int(payload.action))
            )
        elif topic == "/runtime/health":
            self.events.append((envelope.t, payload.kind, payload.stage, payload.message))
        elif topic == "/gaze" and payload.person_id == self.person_id:
            self.samples += 1
            self.lost += not payload.valid

    def stall_s(self, end: float) -> float:
        """Session seconds the source was stalled (silent past the stall timeout)."""
        total, since = 0.0, None
        for t, kind, _, _ in self.events:
            if kind == "stall" and since is None:
                since = t
            elif kind == "resume" and since is not None:
                total += t - since
                since = None
        if since is not None:
            total += end - since
        return total

    def write(self, folder: Path, schedule: PhaseSchedule) -> None:
        """Write ``dgei.csv``, ``actions.csv`` and ``events.csv`` into ``folder``."""
        with (folder / "dgei.csv").open("w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(["t_s", "phase", "phase_t_s", "score", "raw"])
            for t, score, raw in self.dgei:
                k = schedule.index_at(t)
                start, _ = schedule.bounds(k)
                writer.writerow(
                    [
                        f"{t:.4f}",
                        schedule.phases[k].name,
                        f"{t - start:.4f}",
                        f"{score:.4f}",
                        f"{raw:.4f}",
                    ]
                )
        with (folder / "actions.csv").open("w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(["t_s", "phase", "goal", "score", "reward", "action", "delta"])
            for t, goal, score, reward, action in self.actions:
                phase = schedule.phases[schedule.index_at(t)].name
                writer.writerow(
                    [
                        f"{t:.4f}",
                        phase,
                        goal,
                        f"{score:.4f}",
                        f"{reward:.4f}",
                        action,
                        action_label(action),
                    ]
                )
        with (folder / "events.csv").open("w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(["t_s", "kind", "stage", "message"])
            for t, kind, stage, message in self.events:
                writer.writerow([f"{t:.4f}", kind, stage, message])


def session_seed(seed: int, index: int) -> int:
    """The session seed of roster position ``index`` under the study's seed ``seed``."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


@dataclass(frozen=True)
class Progress:
    """Where a running session is: for the experimenter's display."""

    t: float
    phase: Phase
    index: int
    phases: int
    phase_left_s: float
    total_left_s: float


class ParticipantRun:
    """One attempt at one participant's session.

    Parameters
    ----------
    folder
        The study folder.
    participant
        The participant's id (on the roster).
    simulated
        Run individual ``index`` of the study's simulated population on ``sim:seated``;
        otherwise run whoever ``source`` names.
    source, robot, clock, speed
        Passed to the session (``regard run``'s options); ``None`` keeps the study's, except
        that a live participant runs on the wall clock unless told otherwise.
    redo
        Run a participant who already has a finished session: that session is moved to
        ``sessions/<id>.superseded-N`` first.

    Raises
    ------
    ConfigError
        For an id not on the roster, or a finished participant without ``redo``.
    """

    def __init__(
        self,
        folder: StudyFolder,
        participant: str,
        *,
        simulated: bool = True,
        source: str | None = None,
        robot: str | None = None,
        clock: str | None = None,
        speed: float | None = None,
        redo: bool = False,
    ) -> None:
        self.folder = folder
        self.participant = participant
        self.index, self.condition = folder.check_participant(participant)
        if folder.is_complete(participant) and not redo:
            raise ConfigError(
                f"participant {participant} already has a finished session in "
                f"{folder.session_dir(participant)}; pass --redo to run them again (the "
                "finished session is kept aside)"
            )
        self.redo = redo
        self.simulated = simulated
        spec = folder.spec
        self.schedule = PhaseSchedule(spec.protocol.phases_of(self.condition))
        self.seed = session_seed(spec.simulation_seed, self.index)
        base = spec.session
        if simulated:
            base = base.replace(source="sim:seated", participants=1)
        elif clock is None and base.clock == "simulated":
            clock = "wall"  # a live participant lives in real time
        self.config: SessionConfig = base.replace(
            source=None if simulated else source,
            robot=robot,
            clock=clock,
            speed=speed,
        ).replace(
            duration_s=self.schedule.duration_s,
            goals=self.schedule.goals(),
            seed=self.seed,
            record=spec.recording,
        )
        self.session: Session | None = None
        self.status = "prepared"
        step = self.config.step_s
        off = [s for s in self.schedule.starts if abs(s / step - round(s / step)) > 1e-6]
        if off:
            # the modulation stage acts every step_s from t = 0, so such a phase's first
            # action comes up to one step after its start
            logger.warning(
                "phase start(s) %s s are not multiples of step_s = %g s: their first action "
                "comes late",
                ", ".join(f"{s:g}" for s in off),
                step,
            )

    def progress(self) -> Progress | None:
        """The phase in force and the time left, or ``None`` before the session starts."""
        if self.session is None:
            return None
        t = min(self.session.clock.now(), self.schedule.duration_s)
        k = self.schedule.index_at(t)
        _, end = self.schedule.bounds(k)
        return Progress(
            t=t,
            phase=self.schedule.phases[k],
            index=k,
            phases=len(self.schedule.phases),
            phase_left_s=max(0.0, end - t),
            total_left_s=max(0.0, self.schedule.duration_s - t),
        )

    def stop(self) -> None:
        """Ask the running session to end now (it is then kept aside as aborted)."""
        if self.session is not None:
            self.session.stop()

    def _prepare_folder(self) -> Path:
        folder = self.folder
        attempt = folder.running / self.participant
        if attempt.exists():
            kept = folder.move_aside(attempt, self.participant, "aborted")
            logger.warning(
                "an unfinished attempt of %s was kept aside in %s", self.participant, kept
            )
        attempt.mkdir(parents=True)
        return attempt

    def _meta(self, status: str, started: str, summary: SessionSummary | None) -> dict[str, Any]:
        meta: dict[str, Any] = {
            "participant": self.participant,
            "index": self.index,
            "condition": self.condition,
            "kind": "simulated" if self.simulated else "live",
            "status": status,
            "started": started,
            "seed": self.seed,
            "source": self.config.source,
            "robot": self.config.robot,
            "clock": self.config.clock,
            "policy": self.config.policy,
            "population": self.folder.spec.population if self.simulated else None,
            "phases": [
                {
                    "name": p.name,
                    "start_s": s,
                    "duration_s": p.duration_s,
                    "goal": p.goal.name.lower(),
                    "controller": p.controller.value,
                    "mode": p.mode,
                }
                for s, p in zip(self.schedule.starts, self.schedule.phases, strict=True)
            ],
        }
        if summary is not None:
            meta |= {
                "finished": datetime.now(UTC).isoformat(timespec="seconds"),
                "duration_s": summary.duration_s,
                "planned_s": self.schedule.duration_s,
                "wall_s": summary.wall_s,
                "stalls": len(summary.stalls),
                "failures": summary.failures,
                "deadline_misses": summary.deadline_misses,
                "dropped": summary.dropped,
                "interrupted": summary.interrupted,
            }
        return meta

    def _recording_metadata(self) -> dict[str, str]:
        spec = self.folder.spec
        return {
            "study": spec.name,
            "protocol": spec.protocol.name,
            "design": spec.design,
            "participant": self.participant,
            "condition": self.condition,
            "kind": "simulated" if self.simulated else "live",
            "phases": json.dumps(self._meta("running", "", None)["phases"]),
        }

    def run(self) -> Path:
        """Run the session; returns the folder it was kept in.

        A finished session goes to ``sessions/<id>/``; one that was stopped, interrupted or
        crashed goes to ``sessions/<id>.aborted-N/`` (and the exception, if any, is raised
        again). A configuration the runtime refuses (an unknown source or robot) raises before
        anything is recorded and leaves nothing behind. Check :attr:`status` (``complete``,
        ``aborted`` or ``refused``).
        """
        folder = self.folder
        attempt = self._prepare_folder()
        started = datetime.now(UTC).isoformat(timespec="seconds")
        (attempt / "session.json.partial").write_text(
            json.dumps(self._meta("running", started, None), indent=2), encoding="utf-8"
        )
        participants = None
        if self.simulated:
            from regard.sim.population import ParticipantPopulation

            person = ParticipantPopulation(folder.spec.population)(self.index)
            participants = [person]
        summary: SessionSummary | None = None
        collector: SessionCollector | None = None
        wall = time.perf_counter()
        try:
            session = Session(
                self.config,
                participants=participants,
                recording=attempt / "session.mcap" if self.config.record else None,
            )
            inner = session.modulation
            phased = PhasedModulation(
                inner, self.schedule, RandomPolicy(seed=session_seed(self.seed, 1))
            )
            session.stages[session.stages.index(inner)] = phased
            session.modulation = phased
            collector = SessionCollector(session.person_id)
            session.bus.tap(collector)
            if session.recorder is not None:
                # the recording says which study, participant and condition it belongs to
                session.recorder.add_metadata("study", self._recording_metadata())
            self.session = session
        except BaseException:
            # the runtime refused the configuration (an unknown source or robot): nothing
            # was recorded, so nothing is kept
            shutil.rmtree(attempt, ignore_errors=True)
            if folder.running.is_dir() and not any(folder.running.iterdir()):
                folder.running.rmdir()
            self.status = "refused"
            raise
        try:
            summary = session.run()
        except BaseException:
            self.status = "aborted"
            if collector is not None:
                collector.write(attempt, self.schedule)
            (attempt / "session.json.partial").write_text(
                json.dumps(self._meta("crashed", started, None), indent=2), encoding="utf-8"
            )
            kept = folder.move_aside(attempt, self.participant, "aborted")
            logger.error("session of %s failed; kept aside in %s", self.participant, kept)
            raise
        assert collector is not None
        collector.write(attempt, self.schedule)
        finished = summary.duration_s >= self.schedule.duration_s - 1e-6 and not summary.interrupted
        meta = self._meta("complete" if finished else "aborted", started, summary)
        lost = collector.lost / collector.samples if collector.samples else 0.0
        stall_s = collector.stall_s(summary.duration_s)
        meta |= {
            "dgei_scores": len(collector.dgei),
            "actions": len(collector.actions),
            "gaze_samples": collector.samples,
            "face_lost_samples": collector.lost,
            "stall_s": stall_s,
            # no face: the samples without one, and the stalls with no samples at all
            "lost_face_s": stall_s + lost * max(summary.duration_s - stall_s, 0.0),
            "study_wall_s": time.perf_counter() - wall,
        }
        if not finished:
            self.status = "aborted"
            (attempt / "session.json.partial").write_text(
                json.dumps(meta, indent=2), encoding="utf-8"
            )
            return folder.move_aside(attempt, self.participant, "aborted")
        (attempt / "session.json").write_text(json.dumps(meta, indent=2), encoding="utf-8")
        (attempt / "session.json.partial").unlink()
        target = folder.session_dir(self.participant)
        if target.exists():  # a redo: the earlier finished session is kept aside
            folder.move_aside(target, self.participant, "superseded")
        folder.sessions.mkdir(parents=True, exist_ok=True)
        os.replace(attempt, target)
        if not any(folder.running.iterdir()):
            folder.running.rmdir()
        self.status = "complete"
        return target
