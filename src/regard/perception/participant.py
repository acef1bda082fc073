"""A participant behind a camera: :class:`regard.types.Participant` over real perception.

000 trained and evaluated its policy with seated people in front of the robot (§III-B-3, §IV);
:class:`CameraParticipant` is that person for :class:`regard.behavior.modulation.env.
GazeModulationEnv`, the study protocols and personalisation, which take any ``Participant``.
``respond(levels, t, dt)``

1. sends the levels to the robot (``Robot.apply_behavior``), unless the person is lost: then the
   robot holds what it was doing, since the policy's state no longer reflects anyone;
2. reads the frame source for ``dt`` seconds of source time (a live camera in real time, a video
   by its own timestamps, as fast as the CPU allows) and runs
   :class:`regard.perception.pipeline.CameraPerception` on every frame;
3. follows the one person chosen for the session: the largest face seen (the nearest person)
   when the session starts, followed by the tracker's person id; a person missing for longer
   than ``lost_after_s`` is lost, and the largest face seen afterwards is taken again;
4. returns one :class:`regard.types.GazeSample` per frame, in the caller's time ``[t, t + dt)``,
   labelled with its AOI by the calibration (an :class:`regard.engagement.aoi.AOIMap`, or any
   ``(yaw, pitch) -> label`` callable: perception does not import engagement); frames where the
   person's gaze is not seen give a dropout (``valid=False``), which DGEI 2.0 counts as such.

Every step leaves a :class:`StepReport` in :attr:`CameraParticipant.last_step`; a step is
invalid when the camera stalled or the source ended, when frames covered less than
``min_coverage`` of ``dt``, or when the person's gaze was seen in less than ``min_valid_share`` of
the frames (they left, were lost, turned away). :attr:`CameraParticipant.step_valid` is what the
environment reads into ``info["valid"]``; online training stores no transition of an invalid
step, and the session commands pause or end on it.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from regard.errors import ConfigError
from regard.perception.frames import Frame
from regard.perception.pipeline import CameraPerception, PerceptionResult, PersonPercept
from regard.perception.sources import FrameSource
from regard.types import BehaviorLevels, GazeSample, Robot

__all__ = ["CameraParticipant", "CameraParticipantConfig", "StepReport"]

logger = logging.getLogger(__name__)

Labeller = Callable[[float, float], "str | None"]


@dataclass(frozen=True, slots=True)
class CameraParticipantConfig:
    """How a camera participant follows its person and judges a step.

    Attributes
    ----------
    lost_after_s
        The chosen person missing from the tracker for this long is lost, s.
    stall_after_s
        A live source that delivers no frame for this long has stalled, wall s.
    min_coverage
        Share of ``dt`` the step's frames must span to be valid, 0-1.
    min_valid_share
        Share of the step's frames with the person's gaze seen for the step to be valid, 0-1
        (a blink is about 0.1 s of a 3 s window; turning away for a whole step is not).
    poll_s
        Wait between two empty reads of a live source, wall s.
    hold_when_lost
        Keep the robot at its last levels while the person is lost (the default) instead of
        forwarding the policy's new ones.
    """

    lost_after_s: float = 1.0
    stall_after_s: float = 1.0
    min_coverage: float = 0.8
    min_valid_share: float = 0.5
    poll_s: float = 0.002
    hold_when_lost: bool = True

    def __post_init__(self) -> None:
        for name in ("lost_after_s", "stall_after_s"):
            value = getattr(self, name)
            if not 0.0 < value <= 60.0:
                raise ConfigError(f"CameraParticipantConfig.{name}={value!r} is outside (0, 60] s")
        for name in ("min_coverage", "min_valid_share"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"CameraParticipantConfig.{name}={value!r} is outside [0, 1]")
        if not 0.0 <= self.poll_s <= 0.1:
            raise ConfigError(f"CameraParticipantConfig.poll_s={self.poll_s!r} is outside [0, 0.1]")


@dataclass(frozen=True, slots=True)
class StepReport:
    """What one :meth:`CameraParticipant.respond` saw.

    Attributes
    ----------
    valid
        Whether the step can be learned from and scored.
    reason
        Why not (``""`` when valid): ``camera stalled``, ``source ended``, ``too few frames``,
        ``no person``, ``person lost``, ``gaze not seen``.
    frames
        Frames processed in the step.
    person_frames
        Frames in which the chosen person was tracked.
    valid_samples
        Frames with the person's gaze seen.
    coverage
        Share of ``dt`` spanned by the step's frames, 0-1.
    person_id
        The person followed at the end of the step (``None``: nobody).
    levels_applied
        Whether the step's levels were sent to the robot.
    """

    valid: bool
    reason: str
    frames: int
    person_frames: int
    valid_samples: int
    coverage: float
    person_id: str | None
    levels_applied: bool


class CameraParticipant:
    """A real person as a :class:`regard.types.Participant` (see the module docstring).

    Parameters
    ----------
    source
        Frames (``camera:0``, ``video:PATH``, ``pepper-camera:IP``, ...).
    perception
        The camera stage.
    aois
        The person's calibration: ``aois(yaw, pitch)`` gives the AOI label.
    robot
        Receives the levels of each step; ``None`` when the caller drives the robot.
    config
        Person following and step validity.
    monotonic, sleep
        Wall time and waiting for a live source (tests inject fakes).
    """

    def __init__(
        self,
        source: FrameSource,
        perception: CameraPerception,
        aois: Labeller,
        robot: Robot | None = None,
        config: CameraParticipantConfig | None = None,
        *,
        monotonic: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.source = source
        self.perception = perception
        self.aois = aois
        self.robot = robot
        self.config = config or CameraParticipantConfig()
        self._monotonic = monotonic
        self._sleep = sleep
        self.person_id: str | None = None
        self.last_step: StepReport | None = None
        self.steps = 0
        self.invalid_steps = 0
        self.last_result: PerceptionResult | None = None
        self._origin: float | None = None
        self._pending: Frame | None = None
        self._last_seen: float | None = None
        self._last_levels: BehaviorLevels | None = None
        self.on_frame: Callable[[Frame, PerceptionResult], Any] | None = None
        """Called with each processed frame (a live view, a latency probe)."""
        self.recorded: list[GazeSample] | None = None
        """When a list, every returned sample is appended to it (the session's gaze log)."""

    # -- Participant ---------------------------------------------------------------------

    def reset(self, rng: np.random.Generator) -> None:
        """Start a session: choose the person anew, restart the session time at the next frame.

        ``rng`` is unused: the person, not a generator, decides what happens.
        """
        self.person_id = None
        self._origin = None
        self._last_seen = None
        self.last_step = None

    def resync(self) -> None:
        """After a pause: the next frame starts the caller's next step (the person followed
        is kept), so the frames missed meanwhile do not make the following steps empty."""
        self._origin = None
        self._pending = None

    @property
    def step_valid(self) -> bool:
        """Whether the last step was valid (``True`` before the first)."""
        return self.last_step is None or self.last_step.valid

    def respond(self, behavior: BehaviorLevels, t: float, dt: float) -> list[GazeSample]:
        """Apply ``behavior``, watch the person for ``dt`` s, return their samples in
        ``[t, t + dt)`` (see the module docstring)."""
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"CameraParticipant.respond dt={dt!r} must be > 0 s")
        applied = self._apply(behavior)
        samples: list[GazeSample] = []
        frames = person_frames = valid = 0
        first_t = last_t = None
        reason = ""
        waited_since = self._monotonic()
        followed = self.person_id is not None
        start = end = None
        while True:
            frame = self._next_frame()
            if frame is None:
                if self.source.finished:
                    reason = "source ended"
                    break
                if self._monotonic() - waited_since > self.config.stall_after_s:
                    reason = "camera stalled"
                    logger.warning(
                        "camera delivered no frame for %.1f s", self.config.stall_after_s
                    )
                    break
                self._sleep(self.config.poll_s)
                continue
            waited_since = self._monotonic()
            if self._origin is None:
                self._origin = frame.t - t
            if start is None:
                start = self._origin + t
                end = start + dt
            assert end is not None
            if frame.t < start:
                continue  # older than the step (a backlog): not this step's
            if frame.t >= end:
                self._pending = frame
                break
            result = self.perception.process(frame)
            self.last_result = result
            if self.on_frame is not None:
                self.on_frame(frame, result)
            frames += 1
            first_t = frame.t if first_t is None else first_t
            last_t = frame.t
            person = self._follow(result, frame.t)
            followed = followed or self.person_id is not None
            st = t + (frame.t - start)
            if person is None:
                samples.append(GazeSample(st, self.person_id or "", confidence=0.0, valid=False))
                continue
            person_frames += 1
            sample = person.gaze_sample
            if sample.valid:
                valid += 1
                samples.append(
                    GazeSample(st, sample.person_id, sample.yaw, sample.pitch,
                               self.aois(sample.yaw, sample.pitch), sample.confidence, True)
                )  # fmt: skip
            else:
                samples.append(
                    GazeSample(st, sample.person_id, sample.yaw, sample.pitch, None,
                               sample.confidence, False)
                )  # fmt: skip
        coverage = 0.0
        if frames and first_t is not None and last_t is not None and start is not None:
            period = 1.0 / max(self.source.fps, 1e-6)
            coverage = min(1.0, (last_t - start + period) / dt)
        if not reason:
            if frames == 0 or coverage < self.config.min_coverage:
                reason = "too few frames"
            elif person_frames == 0 or valid < self.config.min_valid_share * frames:
                if self.person_id is not None:
                    reason = "gaze not seen"  # still tracked, face not seen (turned away)
                else:
                    reason = "person lost" if followed else "no person"
        report = StepReport(not reason, reason, frames, person_frames, valid, coverage,
                            self.person_id, applied)  # fmt: skip
        self.last_step = report
        self.steps += 1
        if self.recorded is not None:
            self.recorded.extend(samples)
        if reason:
            self.invalid_steps += 1
            logger.info("step at t=%.1f s invalid: %s", t, reason)
        return samples

    # -- internals -----------------------------------------------------------------------

    def _apply(self, behavior: BehaviorLevels) -> bool:
        if self.robot is None:
            return False
        lost = self.last_step is not None and self.last_step.reason in (
            "no person", "person lost", "camera stalled", "source ended",
        )  # fmt: skip
        if lost and self.config.hold_when_lost and self._last_levels is not None:
            return False
        result = self.robot.apply_behavior(behavior)
        if not result.ok:
            logger.warning("robot refused levels %s: %s", behavior, result.message)
        self._last_levels = behavior
        return True

    def _next_frame(self) -> Frame | None:
        if self._pending is not None:
            frame, self._pending = self._pending, None
            return frame
        return self.source.read()

    def _follow(self, result: PerceptionResult, t: float) -> PersonPercept | None:
        if self.person_id is not None:
            for person in result.people:
                if person.observation.person_id == self.person_id:
                    self._last_seen = t
                    return person
            if self._last_seen is not None and t - self._last_seen <= self.config.lost_after_s:
                return None
            logger.warning("person %s lost", self.person_id)
            self.person_id = None
        seen = [p for p in result.people if p.face is not None]
        if not seen:
            return None
        chosen = max(
            seen, key=lambda p: (p.bbox_px[2] - p.bbox_px[0]) * (p.bbox_px[3] - p.bbox_px[1])
        )
        self.person_id = chosen.observation.person_id
        self._last_seen = t
        logger.info("following person %s", self.person_id)
        return chosen

    def close(self) -> None:
        """Close the source and the perception models."""
        self.source.close()
        self.perception.close()
