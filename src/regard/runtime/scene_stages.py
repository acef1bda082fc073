"""The stages that watch a scene: camera source, 002's engagement HMM, 001's attention and
selection.

:class:`SceneSource` steps a simulated scene with what the robot currently shows (its head
direction, voice and motion, as a :class:`regard.sim.robot.RobotView` built from the robot's
state) and publishes each frame on ``/observations``. :class:`DetectionStage` runs
:class:`regard.engagement.detection.EngagementDetector` on every frame and publishes
``/engagement``. :class:`AttentionStage` runs :class:`regard.attention.engine.AttentionEngine`
and :class:`regard.behavior.selection.SelectionMachine` on every frame, feeding the machine's
person of interest back to the engine as 001 eq. (2)'s :math:`\\Gamma`, and publishes
``/attention`` and ``/selection``. Every frame is processed (bounded queues), at the frame's own
time, so a replay of the recorded frames reproduces the outputs exactly.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from regard.attention.engine import AttentionEngine
from regard.behavior.selection import SelectionMachine
from regard.engagement.detection import EngagementDetector
from regard.runtime.bus import Bus
from regard.runtime.messages import AttentionSnapshot, EngagementSnapshot, ObservationFrame
from regard.types import (
    Emotion,
    GazeAngles,
    GroundTruth,
    HeadPose,
    PersonObservation,
    Robot,
    Skeleton,
)

__all__ = [
    "AttentionStage",
    "DetectionStage",
    "SceneSource",
    "frame_from_json",
    "observation_from_json",
]


_TRIP_ENDS = frozenset({"arrived", "gave_up", "failed", "stopped"})
"""The ``/guiding`` states that end a guided trip."""


class SceneSource:
    """A simulated scene seen through the robot's camera, one frame per step.

    Parameters
    ----------
    bus
        Where ``/observations`` go.
    scene
        A :class:`regard.sim.scenes.Scene` (anything with ``step(view)`` and ``t``).
    robot
        Whose state makes the view the people react to.
    period_s
        Frame period, s (``1 / scene.fps``).
    outages
        ``(start, end)`` windows (s) in which frames are lost (the scene still runs).
    on_data
        Called with the session time of every delivered frame.
    """

    name = "scene"

    def __init__(
        self,
        bus: Bus,
        scene: Any,
        robot: Robot,
        *,
        period_s: float,
        outages: Sequence[tuple[float, float]] = (),
        on_data: Callable[[float], None] | None = None,
    ) -> None:
        from regard.sim.robot import RobotView

        self._view_of = RobotView.from_state
        self.bus = bus
        self.scene = scene
        self.robot = robot
        self.period_s = period_s
        self.outages = tuple(outages)
        self._on_data = on_data
        self.frames = 0
        self._guiding = bus.subscribe("/guiding", maxlen=64)

    def reset(self) -> None:
        """The scene keeps running: nothing to reset."""

    def _view(self) -> Any:
        """What the people see of the robot, standing where its base is on the site map while
        it guides (``regard.runtime.guiding_stage``): the guided person follows it."""
        from regard.runtime.guiding_stage import scene_pose

        view = self._view_of(self.robot.state())
        for envelope in self._guiding.drain():
            event = envelope.payload
            if event.state == "started" and hasattr(self.scene, "guide"):
                self.scene.guide(event.person_id)
            elif event.state in _TRIP_ENDS and hasattr(self.scene, "end_guide"):
                self.scene.end_guide()
        pose = scene_pose(self.robot)
        if pose != (0.0, 0.0, 0.0):
            view = dataclasses.replace(view, pose=pose)
        return view

    def step(self, t: float) -> None:
        """Advance the scene one frame and publish what the camera saw."""
        observations = self.scene.step(self._view())
        if any(a <= t < b for a, b in self.outages):
            return
        self.frames += 1
        self.bus.publish("/observations", t, ObservationFrame(self.scene.t, tuple(observations)))
        if self._on_data is not None:
            self._on_data(t)


class DetectionStage:
    """002's engagement HMM for everyone in view, on every frame (``/engagement``)."""

    name = "detection"

    def __init__(self, bus: Bus, *, period_s: float) -> None:
        self.bus = bus
        self.period_s = period_s
        self._frames = bus.subscribe("/observations", maxlen=256)
        self.detector = EngagementDetector()

    def reset(self) -> None:
        """Forget everyone."""
        self.detector.reset()

    def step(self, t: float) -> None:
        """Update on each frame that arrived."""
        for envelope in self._frames.drain():
            frame: ObservationFrame = envelope.payload
            result = self.detector.update(frame.observations, frame.t)
            people = tuple(result[pid] for pid in sorted(result))
            self.bus.publish("/engagement", envelope.t, EngagementSnapshot(frame.t, people))


class AttentionStage:
    """001's attention engine and selection machine on every frame.

    Parameters
    ----------
    bus
        Reads ``/observations``, publishes ``/attention`` and ``/selection``.
    rng
        The guestbase's randomness (familiarity draws); seeded by the session.
    period_s
        Step period, s (the frame period: every frame is processed anyway).
    is_familiar
        Where familiarity comes from (a shared guestbase), asked once per new guest; the
        engine's configuration decides when ``None``.
    """

    name = "attention"

    def __init__(
        self,
        bus: Bus,
        rng: np.random.Generator,
        *,
        period_s: float,
        is_familiar: Callable[[str], bool] | None = None,
    ) -> None:
        self.bus = bus
        self.period_s = period_s
        self._frames = bus.subscribe("/observations", maxlen=256)
        self.engine = AttentionEngine(rng=rng, is_familiar=is_familiar)
        self.machine = SelectionMachine()
        self.states: dict[str, float] = {}
        """Selection state -> session seconds spent in it."""
        self._last: tuple[str, float] | None = None

    def reset(self) -> None:
        """Forget every guest and go back to Read."""
        self.engine.reset()
        self.machine.reset()

    def time_in_states(self, t: float) -> dict[str, float]:
        """Selection state -> seconds spent in it up to ``t``."""
        states = dict(self.states)
        if self._last is not None:
            state, since = self._last
            states[state] = states.get(state, 0.0) + max(0.0, t - since)
        return states

    def step(self, t: float) -> None:
        """Process each frame that arrived."""
        for envelope in self._frames.drain():
            frame: ObservationFrame = envelope.payload
            looking_at = self.machine.person_of_interest
            attention = self.engine.update(frame.observations, frame.t, looking_at)
            output = self.machine.tick(attention, frame.t)
            people = tuple(attention[pid] for pid in attention)
            self.bus.publish("/attention", envelope.t, AttentionSnapshot(frame.t, people))
            self.bus.publish("/selection", envelope.t, output)
            state = output.state.value
            if self._last is not None:
                previous, since = self._last
                self.states[previous] = self.states.get(previous, 0.0) + frame.t - since
            self._last = (state, frame.t)


def _floats(value: Any) -> float:
    return math.nan if value is None else float(value)


def observation_from_json(data: dict[str, Any]) -> PersonObservation:
    """A :class:`PersonObservation` from its recorded JSON (``null`` numbers become NaN)."""
    skeleton = data.get("skeleton")
    head = data.get("head_pose")
    gaze = data.get("gaze")
    truth = data.get("truth")
    emotion = data.get("emotion")
    return PersonObservation(
        t=float(data["t"]),
        person_id=str(data["person_id"]),
        skeleton=None
        if skeleton is None
        else Skeleton(
            np.array([[_floats(v) for v in row] for row in skeleton["positions"]], dtype=np.float64)
        ),
        head_pose=None
        if head is None
        else HeadPose(_floats(head["yaw"]), _floats(head["pitch"]), _floats(head["roll"])),
        gaze=None if gaze is None else GazeAngles(_floats(gaze["yaw"]), _floats(gaze["pitch"])),
        actions=frozenset(data.get("actions", ())),
        emotion=None if emotion is None else Emotion(emotion),
        utterance=data.get("utterance"),
        truth=None
        if truth is None
        else GroundTruth(bool(truth["engaged"]), truth.get("intention")),
    )


def frame_from_json(data: dict[str, Any]) -> ObservationFrame:
    """An :class:`ObservationFrame` from its recorded JSON."""
    return ObservationFrame(
        float(data["t"]), tuple(observation_from_json(o) for o in data["observations"])
    )
