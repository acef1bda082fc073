"""The stages a session runs: sources, engagement, modulation and the robot.

Each stage is a small class with ``name``, ``period_s``, ``step(t)`` and ``reset()`` (the
:class:`regard.runtime.supervisor.Stage` protocol). Stages talk only through the bus: a source
publishes what it perceives, the engagement stage drains the gaze queue and publishes scores,
the modulation stage reads the latest score every ``step_s`` and publishes the levels, and the
robot stage sends the latest levels and motor frames to the robot at the animation rate.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from regard.animation.model import RobotModel
from regard.animation.stack import AnimationInput, AnimationStack, AnimationState
from regard.behavior.modulation.actions import action_to_delta, apply_action
from regard.behavior.modulation.env import build_observation
from regard.behavior.modulation.goals import Goal, GoalBands, parse_goal
from regard.behavior.modulation.history import StepHistory
from regard.behavior.modulation.policy import Policy
from regard.behavior.modulation.reward import gcrl_reward
from regard.engagement.dgei import DGEIBank, DGEIConfig
from regard.runtime.bus import Bus
from regard.runtime.messages import ActionRecord, GoalChange
from regard.runtime.recorder import RecordedMessage
from regard.runtime.voice import LadderMute, VoiceArbiter
from regard.types import (
    BehaviorLevels,
    CommandResult,
    GazeSample,
    MotorFrame,
    Participant,
    Robot,
)

__all__ = [
    "AnimationStage",
    "EngagementStage",
    "GoalStage",
    "GoalTimeline",
    "ModulationStage",
    "ParticipantSource",
    "RecordedSource",
    "RobotStage",
    "gaze_from_json",
]

logger = logging.getLogger(__name__)


class ParticipantSource:
    """Gaze of simulated (or live) participants, polled every ``period_s``.

    Each step asks every participant for the samples of the interval since the previous step
    under the behaviour levels currently on ``/levels`` and publishes them on ``/gaze``.

    Parameters
    ----------
    bus
        Where to publish.
    participants
        The participants (their samples carry their own ``person_id``).
    rng
        Seeds each participant's :meth:`~regard.types.Participant.reset`.
    period_s
        Polling period, s (the camera frame period).
    outages
        ``(start, end)`` session-time windows (s) during which the samples are lost, as when
        the camera stalls; for fault-injection tests and demos.
    on_data
        Called with ``t`` whenever samples were delivered (the stall detector's feed).
    """

    name = "source"

    def __init__(
        self,
        bus: Bus,
        participants: Sequence[Participant],
        rng: np.random.Generator,
        *,
        period_s: float = 1 / 15,
        outages: Sequence[tuple[float, float]] = (),
        on_data: Callable[[float], None] | None = None,
    ) -> None:
        self.bus = bus
        self.participants = list(participants)
        self.period_s = period_s
        self.outages = tuple(outages)
        self._on_data = on_data
        self._t: float | None = None
        self.samples = 0
        for participant in self.participants:
            participant.reset(rng)

    def reset(self) -> None:
        """Resume from the next step (the participants keep their state)."""
        self._t = None

    def step(self, t: float) -> None:
        """Publish the samples of ``[previous step, t)``."""
        if self._t is None:
            self._t = t
            return
        t0, dt = self._t, t - self._t
        self._t = t
        if dt <= 0:
            return
        latest = self.bus.latest("/levels")
        levels = latest.payload if latest is not None else BehaviorLevels()
        lost = any(a <= t < b for a, b in self.outages)
        delivered = False
        for participant in self.participants:
            samples = participant.respond(levels, t0, dt)
            if lost:
                continue
            for sample in samples:
                self.bus.publish("/gaze", t, sample)
                delivered = True
            self.samples += len(samples)
        if delivered and self._on_data is not None:
            self._on_data(t)


def gaze_from_json(data: dict[str, Any]) -> GazeSample:
    """A :class:`GazeSample` from its recorded JSON (``null`` angles become NaN)."""
    nan = float("nan")
    return GazeSample(
        t=float(data["t"]),
        person_id=str(data["person_id"]),
        yaw=nan if data.get("yaw") is None else float(data["yaw"]),
        pitch=nan if data.get("pitch") is None else float(data["pitch"]),
        aoi=data.get("aoi"),
        confidence=float(data.get("confidence", 1.0)),
        valid=bool(data.get("valid", True)),
    )


class RecordedSource:
    """Replays a recording's inputs (``/gaze``, ``/observations``) at their recorded times.

    Parameters
    ----------
    bus
        Where to publish.
    messages
        The recorded messages (others than ``decoders`` names are skipped).
    decoders
        Topic -> function turning the recorded JSON back into the message.
    period_s
        Polling period, s.
    on_data
        Called with ``t`` whenever messages were delivered (the stall detector's feed).
    """

    name = "source"

    def __init__(
        self,
        bus: Bus,
        messages: Sequence[RecordedMessage],
        decoders: Mapping[str, Callable[[dict[str, Any]], Any]],
        *,
        period_s: float = 1 / 15,
        on_data: Callable[[float], None] | None = None,
    ) -> None:
        self.bus = bus
        self.period_s = period_s
        self._decoders = decoders
        self._messages = [m for m in messages if m.topic in decoders]
        self._next = 0
        self._on_data = on_data
        self.invalid = 0
        """Recorded messages skipped because they could not be decoded (a missing field...)."""

    def reset(self) -> None:
        """Recorded data has no state to lose."""

    @property
    def exhausted(self) -> bool:
        """Whether every recorded message has been published."""
        return self._next >= len(self._messages)

    def step(self, t: float) -> None:
        """Publish the recorded messages logged up to ``t``."""
        delivered = False
        while self._next < len(self._messages) and self._messages[self._next].t <= t:
            message = self._messages[self._next]
            self._next += 1
            try:
                payload = self._decoders[message.topic](message.data)
            except (KeyError, ValueError, TypeError, AttributeError) as exc:
                self.invalid += 1  # a bad sample is dropped and counted, never a crash
                if self.invalid == 1:
                    logger.warning(
                        "skipping malformed %s message at %.3f s: %r", message.topic, message.t, exc
                    )
                continue
            self.bus.publish(message.topic, t, payload)
            delivered = True
        if delivered and self._on_data is not None:
            self._on_data(t)


class EngagementStage:
    """DGEI 2.0 of every person seen (000 §III-A): drains ``/gaze``, publishes ``/dgei``."""

    name = "engagement"

    def __init__(
        self, bus: Bus, *, config: DGEIConfig | None = None, period_s: float = 1 / 15
    ) -> None:
        self.bus = bus
        self.period_s = period_s
        self.config = config or DGEIConfig()
        self._gaze = bus.subscribe("/gaze", maxlen=4096)
        self.bank = DGEIBank(self.config)

    def reset(self) -> None:
        """Start every person's window afresh."""
        self.bank = DGEIBank(self.config)

    def step(self, t: float) -> None:
        """Score the samples that arrived since the last step."""
        samples = [e.payload for e in self._gaze.drain()]
        if not samples:
            return
        for score in self.bank.update_many(samples):
            self.bus.publish("/dgei", t, score)


class GoalTimeline:
    """Which goal is in force when: a schedule of ``(start s, goal)`` and API overrides.

    Parameters
    ----------
    schedule
        ``(start time s, goal name)`` pairs in increasing time; the first should start at 0.
    """

    def __init__(self, schedule: Sequence[tuple[float, str]]) -> None:
        self._schedule = sorted((float(t), parse_goal(g)) for t, g in schedule)
        self._override: tuple[float, Goal] | None = None

    def set(self, goal: str | int | Goal, t: float) -> Goal:
        """Change the goal from ``t`` on (until the next scheduled change)."""
        parsed = parse_goal(goal)
        self._override = (t, parsed)
        return parsed

    def at(self, t: float) -> tuple[Goal, str]:
        """The goal in force at ``t`` and who set it."""
        scheduled = [(s, g) for s, g in self._schedule if s <= t]
        start, goal = scheduled[-1] if scheduled else (-math.inf, Goal.MEDIUM)
        if self._override is not None and self._override[0] >= start:
            return self._override[1], "api"
        return goal, "schedule"


class GoalStage:
    """Publishes ``/goal`` whenever the goal in force changes (schedule or API), promptly."""

    name = "goal"

    def __init__(self, bus: Bus, goals: GoalTimeline, *, period_s: float = 0.1) -> None:
        self.bus = bus
        self.goals = goals
        self.period_s = period_s
        self._goal: Goal | None = None

    def reset(self) -> None:
        """Announce the goal again."""
        self._goal = None

    def step(self, t: float) -> None:
        """Publish the goal if it changed."""
        goal, source = self.goals.at(t)
        if goal != self._goal:
            self._goal = goal
            self.bus.publish("/goal", t, GoalChange(t, goal.name.lower(), source))


class ModulationStage:
    """000's goal-conditioned policy, one action every ``step_s`` (000 §III-B).

    Reads the participant's latest smoothed DGEI score, builds the policy's observation with
    :func:`regard.behavior.modulation.env.build_observation`, applies the chosen action to the
    levels, and publishes ``/levels`` and ``/action`` (with eq. (4)'s reward). While the
    source is stalled (``is_stalled()``) it holds and takes no action.
    """

    name = "modulation"

    def __init__(
        self,
        bus: Bus,
        policy: Policy,
        goals: GoalTimeline,
        *,
        person_id: str,
        step_s: float = 3.0,
        bands: GoalBands | None = None,
        is_stalled: Callable[[], bool] = lambda: False,
    ) -> None:
        self.bus = bus
        self.policy = policy
        self.goals = goals
        self.person_id = person_id
        self.period_s = step_s
        self.bands = bands or GoalBands()
        self._is_stalled = is_stalled
        self._mode = str(getattr(policy, "observation_mode", "paper"))
        self._dgei = bus.subscribe("/dgei", maxlen=4096)
        self._latest: float | None = None
        self.levels = BehaviorLevels()
        self._previous: float | None = None
        self._history = StepHistory()

    def reset(self) -> None:
        """Restart from the inactive levels."""
        self.policy.reset()
        self.levels = BehaviorLevels()
        self._previous = None
        self._latest = None
        self._history = StepHistory()

    def _score(self) -> float | None:
        for envelope in self._dgei.drain():
            if envelope.payload.person_id == self.person_id:
                self._latest = float(envelope.payload.score)
        return self._latest

    def step(self, t: float) -> None:
        """One policy step at ``t``."""
        goal, _ = self.goals.at(t)
        score = self._score()
        if score is None or self._is_stalled():
            return
        if self._previous is None:
            previous = score
            self._history.reset(score, self.levels)
        else:
            previous = self._previous
            self._history.record(self.levels, score)  # as GazeLoop.hold: levels held, scored
        observation = build_observation(
            self._mode,
            score=score,
            previous_score=previous,
            levels=self.levels,
            goal=goal,
            bands=self.bands,
            history=self._history,
        )
        action = int(self.policy.act(observation))
        t_min, t_max = self.bands.band(goal)
        reward = float(gcrl_reward(previous, score, t_min, t_max))
        self.levels = apply_action(self.levels, action)
        self._previous = score
        self.bus.publish(
            "/action",
            t,
            ActionRecord(
                t=t,
                person_id=self.person_id,
                goal=goal.name.lower(),
                score=score,
                previous_score=previous,
                category=self.bands.category(score).name.lower(),
                reward=reward,
                action=action,
                delta=action_to_delta(action),
            ),
        )
        self.bus.publish("/levels", t, self.levels)


class AnimationStage:
    """001's L0-L5 animation stack at the animation rate, driven by ``/selection``.

    Each tick adapts the latest selection output (state, the person of interest's eyes and
    nose, intensity) into the stack's input, composes and filters the layers and publishes the
    :class:`~regard.types.MotorFrame` on ``/motor``. While the source is stalled, or before any
    selection output, the stack gets the Read state: only the idle layers L0-L2 (zero, alive,
    read) drive the robot, and it resumes where selection says once data returns.

    Parameters
    ----------
    bus
        Reads ``/selection``, publishes ``/motor``.
    model
        The robot model animated.
    rng
        Blinks, saccades, show variants and nods.
    period_s
        Tick period, s (001 §III-A: 100 Hz).
    is_stalled
        Whether the source is stalled now.
    """

    name = "animation"

    def __init__(
        self,
        bus: Bus,
        model: RobotModel,
        rng: np.random.Generator,
        *,
        period_s: float = 0.01,
        is_stalled: Callable[[], bool] = lambda: False,
    ) -> None:
        self.bus = bus
        self.model = model
        self.period_s = period_s
        self._rng = rng
        self._is_stalled = is_stalled
        self.stack = AnimationStack(model, rng)
        self._fed: object = None

    def reset(self) -> None:
        """A fresh stack (the robot holds its last frame meanwhile)."""
        self.stack = AnimationStack(self.model, self._rng)
        self._fed = None

    def _input(self) -> tuple[object, AnimationInput]:
        latest = self.bus.latest("/selection")
        if latest is None or self._is_stalled():
            return "idle", AnimationInput(AnimationState.READ)
        output = latest.payload
        targets = () if output.targets is None else output.targets.points
        return output, AnimationInput(output.state.value, targets, output.intensity)

    def step(self, t: float) -> None:
        """Feed the stack what changed, tick it and publish the frame."""
        key, value = self._input()
        if key is not self._fed:
            self.stack.set_input(value)
            self._fed = key
        frame = self.stack.tick(t)
        self.bus.publish("/motor", t, frame)


_IDLE = object()
_INITIAL = object()


class RobotStage:
    """Sends each new ``/levels`` message, the dialogue's lines and the latest ``/motor``
    frame to the robot: the only stage that talks to it.

    Every policy step's levels are sent, unchanged ones included, so the robot performs the
    step's behaviour again (a held gesture level keeps gesturing, 000 §III-B: one action per
    step). While the source is stalled the robot gets the inactive levels (its idle behaviour)
    once; when data returns the latest levels are sent again. Failed commands are counted,
    never raised (the adapter retries its connection itself).

    The voice is shared through ``voice`` (:class:`regard.runtime.voice.VoiceArbiter`): the
    dialogue's ``/dialogue/state`` says whether a conversation is held, its ``/dialogue``
    lines (and a guided trip's, ``/guiding/line``) are said when the voice is free, and the
    outcome of each is published on ``/speech``; while the dialogue has the voice the robot's
    volume ladder is muted (robots that implement :class:`regard.runtime.voice.LadderMute`).
    """

    name = "robot"

    def __init__(
        self,
        bus: Bus,
        robot: Robot,
        *,
        period_s: float = 0.01,
        is_stalled: Callable[[], bool] = lambda: False,
        voice: VoiceArbiter | None = None,
    ) -> None:
        self.bus = bus
        self.robot = robot
        self.period_s = period_s
        self._is_stalled = is_stalled
        self.voice = voice if voice is not None else VoiceArbiter()
        self._lines = bus.subscribe("/dialogue", maxlen=64)
        self._guide_lines = bus.subscribe("/guiding/line", maxlen=64)  # a guided trip's lines
        self._states = bus.subscribe("/dialogue/state", maxlen=256)
        self._sent_levels: object = None
        self._sent_frame: MotorFrame | None = None
        self._muted = False
        self._ladder: LadderMute | None = robot if isinstance(robot, LadderMute) else None
        self.failed = 0
        self._halted = False
        self._robot_lock = threading.Lock()  # halt() may come from an operator's thread

    def reset(self) -> None:
        """Send everything again on the next step (waiting lines are kept)."""
        self._sent_levels = None
        self._sent_frame = None

    def _mute(self, muted: bool) -> None:
        if muted == self._muted:
            return
        self._muted = muted
        if self._ladder is not None:
            self._ladder.mute_ladder(muted)
        elif muted:
            logger.info(
                "%s cannot mute its volume ladder: 000's lines may fall between the dialogue's",
                type(self.robot).__name__,
            )

    def _speak(self, t: float) -> None:
        """Arbitrate the voice: take the dialogue's news, say a waiting line if it is free."""
        voice = self.voice
        for envelope in self._states.drain():
            voice.set_conversation(envelope.payload.target.value != "idle")
        for envelope in (*self._lines.drain(), *self._guide_lines.drain()):
            u = envelope.payload
            voice.queue(envelope.t, u.person_id, u.intent, u.text, u.volume)
        for record in voice.expired(t):
            self.bus.publish("/speech", t, record)
        self._mute(voice.ladder_muted(t))
        if not voice.waiting:
            return
        line = voice.next_line(t, self.robot.state().speaking)
        if line is not None:
            result = self.robot.say(line.text, line.volume)
            if not result.ok:
                self.failed += 1
                logger.warning("robot could not say %r: %s", line.text, result.message)
            self.bus.publish("/speech", t, voice.outcome(line, t, result.ok, result.message))

    @property
    def halted(self) -> bool:
        """Whether an operator stopped the robot (:meth:`halt`) and it has not been released."""
        return self._halted

    def halt(self) -> CommandResult:
        """Stop the robot now, from any thread and any state: it rests (every DOF to its
        neutral pose, levels inactive, silent) and gets no command until :meth:`release`."""
        with self._robot_lock:
            self._halted = True
            result = self.robot.rest()
        if not result.ok:
            self.failed += 1
            logger.warning("robot stop: rest failed: %s", result.message)
        return result

    def release(self) -> None:
        """Let the robot move again: the latest levels and frame are sent at the next step."""
        with self._robot_lock:
            self._halted = False
            self.reset()

    def step(self, t: float) -> None:
        """Forward what is new since the last step (nothing while :attr:`halted`)."""
        with self._robot_lock:
            if self._halted:
                return
            self._forward(t)

    def _forward(self, t: float) -> None:
        latest = self.bus.latest("/levels")
        key: object
        if self._is_stalled():
            key, levels = _IDLE, BehaviorLevels()
        elif latest is None:
            key, levels = _INITIAL, BehaviorLevels()
        else:
            key, levels = latest, latest.payload
        self._speak(t)
        if key is not self._sent_levels:
            if not self.robot.apply_behavior(levels).ok:
                self.failed += 1
            self._sent_levels = key
        frame = self.bus.latest("/motor")
        if frame is not None and frame.payload is not self._sent_frame:
            if not self.robot.apply_motor_frame(frame.payload).ok:
                self.failed += 1
            self._sent_frame = frame.payload
