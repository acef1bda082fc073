"""A session: every stage wired through the bus, run at its own rate on one clock, recorded.

:class:`Session` builds the pipeline from a :class:`SessionConfig` (or takes the pieces
injected), then :meth:`Session.run` schedules the stages: each stage ``i`` is due at
``k * period_i`` (integer tick counts, so rates never drift) and the due stages run in
pipeline order — source, engagement, (on a scene) 002's HMM, 001's attention, 002's
dialogue and its guiding (:mod:`regard.runtime.guiding_stage`), modulation, animation, robot.
On a simulated clock the loop jumps from one due time to the next (as fast as the CPU allows,
deterministic); on a wall clock it sleeps, and a robot tick that starts more than one period
late is a deadline miss (the missed ticks are skipped, not replayed, so the loop never falls
further behind).

Robustness (docs): stage exceptions are caught by the :class:`Supervisor` (logged, stage
reset and restarted; the robot keeps its last safe command); a source silent for
``stall_timeout_s`` makes the robot fall back to the inactive levels until data returns; the
goal can be changed while running with :meth:`Session.set_goal`; one voice is shared by 000's
volume ladder and 002's conversation through :class:`regard.runtime.voice.VoiceArbiter` in the
robot stage (the conversation has priority while it is held); SIGINT and SIGTERM end the
loop cleanly, after which the robot is sent to rest and the recording closed.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import platform
import signal
import threading
import time
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

import numpy as np

from regard import __version__
from regard.animation.model import RobotModel, load_robot_model
from regard.behavior.modulation.goals import Goal, GoalBands
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.policy import Policy
from regard.config import to_mapping
from regard.dialogue.config import DialogueConfig
from regard.errors import ConfigError, RobotError
from regard.robots.base import make_robot
from regard.runtime.bus import Bus
from regard.runtime.camera_stage import CameraSettings, CameraSourceStage, build_camera_stage
from regard.runtime.clock import SimulatedClock, WallClock
from regard.runtime.config import SessionConfig
from regard.runtime.dialogue_stage import DIALOGUE_STREAM, DialogueStage
from regard.runtime.messages import ControlEvent, HealthEvent, MarkEvent
from regard.runtime.recorder import Recorder, open_unique, read_recording
from regard.runtime.scene_stages import (
    AttentionStage,
    DetectionStage,
    SceneSource,
    frame_from_json,
)
from regard.runtime.slack import TickSlack
from regard.runtime.stages import (
    AnimationStage,
    EngagementStage,
    GoalStage,
    GoalTimeline,
    ModulationStage,
    ParticipantSource,
    RecordedSource,
    RobotStage,
    gaze_from_json,
)
from regard.runtime.summary import SessionSummary, SummaryMonitor
from regard.runtime.supervisor import Stage, StallDetector, Supervisor, SupervisorConfig
from regard.runtime.voice import VoiceArbiter, VoiceConfig, with_voice
from regard.transport.base import Transport
from regard.types import Clock, CommandResult, Participant, Robot

if TYPE_CHECKING:
    from regard.runtime.guiding_stage import GuidingStage
    from regard.runtime.remote import Bridge, GoalService, RemoteSource
    from regard.transport.guestbase import SharedGuestbase

__all__ = ["Session"]

_REMOTE = ("/observations", "/gaze")
"""The bus topics a ``zenoh`` source receives from the network."""

logger = logging.getLogger(__name__)


def _with_time_of_day(config: SessionConfig, *, wall: Clock | None) -> SessionConfig:
    """On a wall clock, the dialogue's ``day_start_s`` left at its default becomes the local time
    of day now (its ``{time}`` answers then tell the real time); the recorded configuration
    carries it, so a replay gives the same answers."""
    on_wall = isinstance(wall, WallClock) if wall is not None else config.clock == "wall"
    dialogue = config.dialogue_config
    if not on_wall or dialogue.day_start_s != DialogueConfig().day_start_s:
        return config
    now = datetime.now().astimezone()
    seconds = now.hour * 3600.0 + now.minute * 60.0 + now.second
    return config.replace(dialogue_config=dataclasses.replace(dialogue, day_start_s=seconds))


class Session:
    """One running system, recorded: sources -> engagement (DGEI, HMM) -> attention and
    selection -> modulation -> animation -> robot.

    Parameters
    ----------
    config
        What to run; defaults when ``None``.
    clock
        Overrides the clock the config asks for.
    robot
        Overrides the robot the config names.
    participants
        Overrides the simulated participants of ``sim:seated``.
    policy
        Overrides the policy the config names.
    supervisor
        Restart policy; its stall timeout is the config's.
    recording
        The recording file; default ``out_dir/session-<UTC time>-seed<seed>.mcap``.
    camera
        The camera model and perception settings of a ``camera:``, ``video:`` or ``images:``
        source (:class:`regard.runtime.camera_stage.CameraSettings`).
    """

    def __init__(
        self,
        config: SessionConfig | None = None,
        *,
        clock: Clock | None = None,
        robot: Robot | None = None,
        participants: Sequence[Participant] | None = None,
        policy: Policy | None = None,
        supervisor: Supervisor | None = None,
        recording: str | Path | None = None,
        camera: CameraSettings | None = None,
    ) -> None:
        self.config = _with_time_of_day(config or SessionConfig(), wall=clock)
        self.camera_settings = camera or CameraSettings()
        self._camera_stage: CameraSourceStage | None = None
        self._camera_person: str | None = None
        cfg = self.config
        self.clock: Clock = clock or (
            WallClock(speed=cfg.speed) if cfg.clock == "wall" else SimulatedClock()
        )
        self.bus = Bus()
        self.supervisor = supervisor or Supervisor(
            SupervisorConfig(stall_timeout_s=cfg.stall_timeout_s)
        )
        self.stall = StallDetector(cfg.stall_timeout_s)
        self.robot = with_voice(
            robot or make_robot(cfg.robot), cfg.voice, clock=self.clock, publish=self.bus.publish
        )
        self.policy = policy or load_policy(cfg.policy, seed=cfg.seed)
        self.goals = GoalTimeline(cfg.goals)
        self.bands = GoalBands()
        self._stop = threading.Event()
        self._running = threading.Event()  # cleared while an operator has paused the session
        self._running.set()
        self._stalled = False
        self.deadline_misses = 0
        self.slack = TickSlack()
        """When the wall-clock animation and robot tick has just ended (for a console's work)."""
        period = 1.0 / cfg.camera_hz
        self.transport, self.guestbase = self._open_transport()
        self._remote: list[RemoteSource] = []
        self.guiding: GuidingStage | None = None
        self.bridge: Bridge | None = None
        self.goal_service: GoalService | None = None
        sources, watchers, person_id = self._sources(participants, period)
        self.person_id = person_id
        self.modulation = ModulationStage(
            self.bus,
            self.policy,
            self.goals,
            person_id=person_id,
            step_s=cfg.step_s,
            bands=self.bands,
            is_stalled=lambda: self.stall.stalled,
        )
        self.robot_stage = RobotStage(
            self.bus,
            self.robot,
            period_s=1.0 / cfg.animation_hz,
            is_stalled=lambda: self.stall.stalled,
            voice=VoiceArbiter(
                VoiceConfig(
                    max_wait_s=cfg.voice_wait_s, words_per_s=cfg.dialogue_config.words_per_s
                )
            ),
        )
        self.animation = AnimationStage(
            self.bus,
            self._robot_model(),
            np.random.default_rng([cfg.seed, 2]),
            period_s=1.0 / cfg.animation_hz,
            is_stalled=lambda: self.stall.stalled,
        )
        self.engagement = EngagementStage(self.bus, period_s=period)
        self._n_sources = len(sources)
        self.stages: list[Stage] = [
            *sources,
            self.engagement,
            *watchers,
            GoalStage(self.bus, self.goals),
            self.modulation,
            self.animation,
            self.robot_stage,
        ]
        self._monitor = SummaryMonitor(person_id, self.bands)
        self.bus.tap(self._monitor)
        self.recorder: Recorder | None = None
        if cfg.record:
            candidates: Iterable[Path] = (
                [Path(recording)] if recording is not None else self._default_paths()
            )
            self.recorder = open_unique(
                candidates, flush_interval_s=cfg.flush_interval_s, metadata=self._metadata()
            )
            self.bus.tap(self.recorder.record)
        self.bridge = self._bridge()
        self.goal_service = self._goal_service()

    def _open_transport(self) -> tuple[Transport | None, SharedGuestbase | None]:
        """The Zenoh transport when the source, ``publish`` or the shared guestbase needs it."""
        cfg = self.config
        if cfg.source != "zenoh" and cfg.publish != "zenoh" and not cfg.share_guestbase:
            return None, None
        from regard.transport.guestbase import SharedGuestbase
        from regard.transport.zenoh_transport import ZenohTransport

        transport = ZenohTransport(cfg.zenoh)
        guestbase = None
        if cfg.share_guestbase:
            guestbase = SharedGuestbase(transport, cfg.zenoh.node_name)
            guestbase.sync()
        return transport, guestbase

    def _bridge(self) -> Bridge | None:
        if self.config.publish != "zenoh" or self.transport is None:
            return None
        from regard.runtime.remote import PUBLISHED, Bridge

        # what came from the network is not sent back onto it
        topics = [t for t in PUBLISHED if not (self.config.source == "zenoh" and t in _REMOTE)]
        return Bridge(self.bus, self.transport, topics=topics)

    def _goal_service(self) -> GoalService | None:
        """The goal as a query on Zenoh (``regard/<node>/goal``) when a transport is open."""
        if self.transport is None:
            return None
        from regard.runtime.remote import GoalService

        def current() -> str:
            return self.goals.at(self.clock.now())[0].name.lower()

        def change(goal: str) -> str:
            return self.set_goal(goal).name.lower()

        return GoalService(self.transport, self.config.zenoh.node_name, current, change)

    def _close_transport(self) -> None:
        things = (self.goal_service, self.bridge, *self._remote, self.guestbase, self.transport)
        for thing in things:
            if thing is not None:
                thing.close()
        self.bridge, self.guestbase, self.transport, self.goal_service = None, None, None, None
        self._remote = []

    def _sources(
        self, participants: Sequence[Participant] | None, period: float
    ) -> tuple[list[Stage], list[Stage], str]:
        """The source stages, the stages that watch a scene, and the modulated person."""
        cfg = self.config
        rng = np.random.default_rng(cfg.seed)
        sources: list[Stage] = []
        watchers: list[Stage] = []
        person_id = "p0"
        self._remote = []
        kind, _, scene_name = cfg.source.partition(":")
        if kind == "sim":
            if cfg.participants:
                people = list(participants) if participants is not None else self._population()
                person_id = str(getattr(people[0], "person_id", "p0"))
                sources.append(
                    ParticipantSource(
                        self.bus,
                        people,
                        rng,
                        period_s=period,
                        outages=cfg.outages,
                        on_data=self.stall.feed,
                    )
                )
            if scene_name != "seated":
                from regard.sim.scenes import build_scene

                scene = build_scene(scene_name, cfg.seed, fps=cfg.camera_hz)
                sources.append(
                    SceneSource(
                        self.bus,
                        scene,
                        self.robot,
                        period_s=period,
                        outages=cfg.outages,
                        on_data=self.stall.feed,
                    )
                )
                watchers = self._watchers(period)
        elif kind in ("camera", "video", "images", "pepper-camera"):
            self._camera_stage = build_camera_stage(
                self.bus,
                cfg.source,
                self.camera_settings,
                eye_position_m=self._eye_position(),
                clock=self.clock.now,
                period_s=period,
                on_data=self.stall.feed,
                on_person=self._camera_person_seen,
                on_finished=self.stop,
            )
            sources.append(self._camera_stage)
            watchers = self._watchers(period)
        elif cfg.source.endswith(".mcap"):
            recorded = read_recording(cfg.source, {"/gaze", "/observations"})
            gaze = recorded.of("/gaze")
            first = gaze[0].data if gaze else None
            person_id = str(first.get("person_id", "p0")) if isinstance(first, dict) else "p0"
            decoders = {"/gaze": gaze_from_json, "/observations": frame_from_json}
            sources.append(
                RecordedSource(
                    self.bus, recorded.messages, decoders, period_s=period, on_data=self.stall.feed
                )
            )
            if recorded.of("/observations"):
                watchers = self._watchers(period)
        elif cfg.source == "zenoh" and self.transport is not None:
            from regard.runtime.remote import RemoteSource

            remote = RemoteSource(
                self.bus, self.transport, period_s=period, on_data=self.stall.feed
            )
            self._remote.append(remote)
            sources.append(remote)
            watchers = self._watchers(period)
        if not sources:
            raise ConfigError(
                f"unknown source {cfg.source!r}; use 'sim:seated', 'sim:SCENE' "
                "(with participants >= 0), camera:INDEX, video:PATH, images:DIR, 'zenoh' or "
                "the path of a .mcap recording"
            )
        return sources, watchers, person_id

    def _eye_position(self) -> tuple[float, float, float]:
        """Where the robot model puts its camera (its eyes), robot frame, m."""
        gaze = self._robot_model().gaze
        if gaze is None:
            return (0.0, 0.0, 0.0)
        x, y, z = gaze.eye_position_m
        return (float(x), float(y), float(z))

    def _camera_person_seen(self, person_id: str) -> None:
        """The first person the camera sees is the one the policy modulates."""
        if self._camera_person is None:
            self._camera_person = person_id
            self.person_id = person_id
            self.modulation.person_id = person_id
            self._monitor.person_id = person_id

    def _watchers(self, period: float) -> list[Stage]:
        cfg = self.config
        rng = np.random.default_rng([cfg.seed, 1])
        watchers: list[Stage] = [
            DetectionStage(self.bus, period_s=period),
            AttentionStage(
                self.bus,
                rng,
                period_s=period,
                is_familiar=None if self.guestbase is None else self.guestbase.familiarity,
            ),
        ]
        if cfg.dialogue:
            dialogue_rng = np.random.default_rng([cfg.seed, DIALOGUE_STREAM])
            from regard.dialogue.speech.listening import make_recognizer

            listener = make_recognizer(cfg.listen, clock=self.clock.now, model=cfg.vosk_model)
            stage = DialogueStage(
                self.bus, cfg.dialogue_config, dialogue_rng, period_s=period, recognizer=listener
            )
            watchers.append(stage)
            if cfg.guide and callable(getattr(self.robot, "navigate_to", None)):
                from regard.runtime.guiding_stage import GuidingStage

                self.guiding = GuidingStage(
                    self.bus, self.robot, stage.manager.domain, period_s=period,
                    is_halted=lambda: self.robot_stage.halted,
                    words_per_s=cfg.dialogue_config.words_per_s,
                )  # fmt: skip
                watchers.append(self.guiding)
        return watchers

    def _robot_model(self) -> RobotModel:
        model = getattr(self.robot, "model", None)
        return model if isinstance(model, RobotModel) else load_robot_model("pepper")

    def _population(self) -> list[Participant]:
        from regard.sim.population import ParticipantPopulation

        population = ParticipantPopulation(self.config.seed)
        return [population(i) for i in range(self.config.participants)]

    def _default_paths(self) -> Iterator[Path]:
        """``session-<UTC time>-seed<seed>.mcap``, then ``session-<UTC time>-<k>-seed<seed>``
        for k = 2, 3, ... (two sessions started in the same second each get their own)."""
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        folder, seed = Path(self.config.out_dir), self.config.seed
        yield folder / f"session-{stamp}-seed{seed}.mcap"
        for k in range(2, 10_000):
            yield folder / f"session-{stamp}-{k}-seed{seed}.mcap"

    def _metadata(self) -> dict[str, dict[str, str]]:
        return {
            "session": {"config": json.dumps(to_mapping(self.config))},
            "engagement": {"dgei": json.dumps(to_mapping(self.engagement.config))},
            "versions": {
                "regard": __version__,
                "python": platform.python_version(),
                "numpy": np.__version__,
                "policy": str(getattr(self.policy, "kind", type(self.policy).__name__)),
            },
        }

    # -------------------------------------------------------------------------------------

    def set_goal(self, goal: str | int | Goal) -> Goal:
        """Change the engagement goal now (until the next scheduled change)."""
        return self.goals.set(goal, self.clock.now())

    def stop(self) -> None:
        """Ask the loop to end after the current tick (thread- and signal-safe)."""
        self._stop.set()
        self._running.set()  # a paused loop must wake up to end

    @property
    def paused(self) -> bool:
        """Whether the session is paused (:meth:`pause`)."""
        return not self._running.is_set()

    def pause(self) -> None:
        """Freeze the session (thread-safe): no stage runs and, on a wall clock, session time
        stands still until :meth:`resume`; the robot holds its last command."""
        if self._running.is_set():
            pausable = getattr(self.clock, "pause", None)
            if callable(pausable):
                pausable()
            self._running.clear()

    def resume(self) -> None:
        """Run on after :meth:`pause` from the session time it was paused at."""
        if not self._running.is_set():
            resumable = getattr(self.clock, "resume", None)
            if callable(resumable):
                resumable()
            self._running.set()

    def halt_robot(self) -> CommandResult:
        """Robot stop (thread-safe, from any state, paused included): every motion to rest at
        once and no command to the robot until :meth:`release_robot`; the session runs on."""
        return self.robot_stage.halt()

    def release_robot(self) -> None:
        """Let the robot follow the session again after :meth:`halt_robot`."""
        self.robot_stage.release()

    def mark(self, note: str, source: str = "api") -> MarkEvent:
        """Record an event with a note at the current session time (``/events/mark``)."""
        event = MarkEvent(self.clock.now(), note, source)
        self.bus.publish("/events/mark", event.t, event)
        return event

    def control_event(self, command: str, detail: str = "", source: str = "api") -> None:
        """Record an operator's command on ``/runtime/control`` (what was done, when, by whom)."""
        t = self.clock.now()
        self.bus.publish("/runtime/control", t, ControlEvent(t, command, detail, source))

    def close(self) -> None:
        """Close the recording (and the transport) of a session that will not be run (``run``
        closes them itself)."""
        self._close_transport()
        if self.recorder is not None:
            self.recorder.close()

    @contextmanager
    def _signals(self) -> Iterator[None]:
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def handler(signum: int, frame: FrameType | None) -> None:
            logger.info("signal %d: stopping the session", signum)
            self._stop.set()

        previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield
        finally:
            for s, h in previous.items():
                signal.signal(s, h)

    def run(self, duration_s: float | None = None) -> SessionSummary:
        """Run until ``duration_s`` (default the config's) or a stop; rest the robot, close."""
        duration = self.config.duration_s if duration_s is None else duration_s
        wall_start = time.perf_counter()
        result = self.robot.connect()
        if not result.ok:  # a robot that cannot be reached fails the start, not silently
            if self.recorder is not None:
                self.recorder.close()
                if self.recorder.messages == 0:  # created by this session, holds nothing
                    self.recorder.path.unlink(missing_ok=True)
            raise RobotError(f"robot {self.config.robot!r} did not connect: {result.message}")
        t = 0.0
        try:
            with self._signals():
                t = self._loop(duration)
        finally:
            self._monitor.close(t)
            rested = self.robot.rest()
            if not rested.ok:
                logger.warning("robot rest failed: %s", rested.message)
            for stage in self.stages:
                if isinstance(stage, DialogueStage):
                    stage.close()  # the microphone
            if self.guiding is not None:
                self.guiding.close(t)  # a trip under way is recorded as unfinished
            self._close_transport()
            if self.recorder is not None:
                self.recorder.close()
            if self._camera_stage is not None:
                self._camera_stage.close()
        return self._summary(t, time.perf_counter() - wall_start)

    def _loop(self, duration: float) -> float:
        if not isinstance(self.clock, WallClock):
            return self._schedule(self.stages, duration, wall=False)
        # On the wall, the animation and robot loop runs on its own thread, so a slow stage
        # (a heavy camera frame) cannot delay a motor tick; they meet only on the bus.
        realtime: list[Stage] = [self.animation, self.robot_stage]
        others = [stage for stage in self.stages if stage not in realtime]
        thread = threading.Thread(
            target=self._schedule,
            args=(realtime, duration),
            kwargs={"wall": True, "count_misses": True},
            name="regard-animation",
            daemon=True,
        )
        thread.start()
        try:
            return self._schedule(others, duration, wall=True)
        finally:
            self._stop.set()
            thread.join()

    def _schedule(
        self, stages: Sequence[Stage], duration: float, *, wall: bool, count_misses: bool = False
    ) -> float:
        """Run ``stages`` at their periods until ``duration`` or a stop; the last time run."""
        periods = [stage.period_s for stage in stages]
        ticks = [0] * len(stages)
        # the sources lead every pipeline; the stall check follows the last of them
        last_source = -1 if count_misses else self._n_sources - 1
        t = 0.0
        while not self._stop.is_set():
            if not self._running.is_set():
                self._running.wait(0.05)
                continue
            due = [k * p for k, p in zip(ticks, periods, strict=True)]
            t = min(due)
            if t > duration + 1e-9:  # k * period may overshoot by an ulp
                break
            self.clock.sleep_until(t)
            for i, stage in enumerate(stages):
                if due[i] > t + 1e-9:
                    continue
                if wall:
                    late = self.clock.now() - t
                    if late > periods[i]:  # skip the missed ticks rather than replay them
                        skipped = int(late / periods[i])
                        ticks[i] += skipped
                        if count_misses:
                            self.deadline_misses += 1
                self._run(stage, t)
                ticks[i] += 1
                if i == last_source:
                    self._check_stall(t)
            if count_misses:
                self.slack.tick_done()
            if self.recorder is not None and not count_misses:
                self.recorder.drain()
        return min(t, duration)

    def _run(self, stage: Stage, t: float) -> None:
        health = self.supervisor.health.get(stage.name)
        before = (0, 0) if health is None else (health.failures, health.restarts)
        self.supervisor.run(stage, t)
        health = self.supervisor.health[stage.name]
        if health.restarts > before[1]:
            self.bus.publish("/runtime/health", t, HealthEvent(t, "restart", stage.name))
        if health.failures > before[0]:
            kind = "disabled" if health.disabled else "failure"
            self.bus.publish(
                "/runtime/health", t, HealthEvent(t, kind, stage.name, health.last_error)
            )

    def _check_stall(self, t: float) -> None:
        stalled = self.stall.check(t)
        if stalled != self._stalled:
            kind = "stall" if stalled else "resume"
            self.bus.publish("/runtime/health", t, HealthEvent(t, kind, "source"))
            self._stalled = stalled

    def _summary(self, t: float, wall_s: float) -> SessionSummary:
        monitor = self._monitor
        return SessionSummary(
            duration_s=t,
            wall_s=wall_s,
            recording=None if self.recorder is None else self.recorder.path,
            time_in_band={g: n / max(total, 1) for g, (n, total) in monitor.in_band.items()},
            goal_time_s=dict(monitor.goal_time),
            people=list(monitor.people),
            states=self._states(t),
            engaged=list(monitor.engaged),
            utterances=len(getattr(self.robot, "utterances", ())),
            conversations=monitor.conversations,
            dialogue=dict(monitor.dialogue),
            speech=dict(monitor.speech),
            messages=dict(self.bus.counts),
            ticks={name: h.steps for name, h in self.supervisor.health.items()},
            deadline_misses=self.deadline_misses,
            stalls=list(self.stall.stalls),
            failures={n: h.failures for n, h in self.supervisor.health.items() if h.failures},
            dropped=self.bus.dropped,
            interrupted=self._stop.is_set(),
            disabled=[n for n, h in self.supervisor.health.items() if h.disabled],
            invalid_inputs=sum(s.invalid for s in self.stages if isinstance(s, RecordedSource)),
            routes=[] if self.guiding is None else list(self.guiding.routes),
        )

    def _states(self, t: float) -> dict[str, float]:
        for stage in self.stages:
            if isinstance(stage, AttentionStage):
                return stage.time_in_states(t)
        return {}

    def __repr__(self) -> str:
        return f"Session(source={self.config.source!r}, robot={self.config.robot!r})"
