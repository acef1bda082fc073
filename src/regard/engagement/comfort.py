"""002 §3.3.1's engagement comfort index and its stages, with events for dialogue and behaviour.

Prolonged eye contact grows uncomfortable, so 002 models comfort over the time ``t`` of the
current engagement episode as

    E(t) = -1 / (1 + exp(-c1 (t - c2))),   c1 = 0.6 /s, c2 = 5 s,

which falls from 0 towards -1. Its stages: the **point of engagement** when E reaches -0.231
(about 3.0 s; the person is willing to interact, the robot may start talking; 002 §4.3's demo
uses -0.2), the **period of engagement** after it, **eye-contact anxiety** when E reaches -0.83
(about 7.5 s; the topic should be closed), **disengagement** when the engagement ends, and
**re-engagement** when the person engages again soon after (within
:attr:`ComfortConfig.reengage_within_s`). A re-engagement resumes the conversation: the onset is
skipped and the episode clock restarts at the point of engagement, so E falls again as in 002
Fig. 11 ("as the target redirected their gaze towards Mobi, a decline in the engagement comfort
index was noted").
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError

__all__ = [
    "ComfortConfig",
    "ComfortEvent",
    "ComfortMonitor",
    "ComfortReading",
    "ComfortStage",
    "ComfortTracker",
    "comfort_index",
    "comfort_index_array",
    "comfort_time",
]


def comfort_index(t: float, c1: float = 0.6, c2: float = 5.0) -> float:
    """E(t) = -1 / (1 + e^(-c1 (t - c2))) of 002 §3.3.1 (Fig. 6).

    Parameters
    ----------
    t
        Time since the engagement episode began, s.
    c1
        Steepness, 1/s (0.6 in 002).
    c2
        Midpoint, s (5 in 002: "interactors should hold eye contact for about four to five
        seconds at a time").

    Returns
    -------
    float
        The index in (-1, 0).
    """
    x = -c1 * (t - c2)
    if x > 700.0:  # exp would overflow; E is 0 to double precision
        return -0.0
    return -1.0 / (1.0 + math.exp(x))


def comfort_index_array(
    t: npt.ArrayLike, c1: float = 0.6, c2: float = 5.0
) -> npt.NDArray[np.float64]:
    """:func:`comfort_index` over an array of times."""
    x = np.clip(-c1 * (np.asarray(t, dtype=np.float64) - c2), -700.0, 700.0)
    result: npt.NDArray[np.float64] = -1.0 / (1.0 + np.exp(x))
    return result


def comfort_time(level: float, c1: float = 0.6, c2: float = 5.0) -> float:
    """The episode time at which E(t) reaches ``level`` in (-1, 0): the inverse of E."""
    if not -1.0 < level < 0.0:
        raise ConfigError(f"comfort level {level!r} is outside (-1, 0)")
    return c2 - math.log(-1.0 / level - 1.0) / c1


class ComfortStage(enum.Enum):
    """Where a person's engagement episode stands (002 §3.3.1)."""

    DISENGAGED = "disengaged"
    """Not engaged."""
    ONSET = "onset"
    """Engaged, before the point of engagement: wait before speaking."""
    PERIOD = "period"
    """The period of engagement, between the point of engagement and eye-contact anxiety."""
    ANXIETY = "anxiety"
    """Past the anxiety level: close the topic, look away, release the person."""


class ComfortEvent(enum.Enum):
    """Stage changes that the dialogue and behaviour layers act on."""

    POINT_OF_ENGAGEMENT = "point_of_engagement"
    EYE_CONTACT_ANXIETY = "eye_contact_anxiety"
    DISENGAGEMENT = "disengagement"
    REENGAGEMENT = "reengagement"


@dataclass(frozen=True, slots=True)
class ComfortConfig:
    """Parameters of the engagement comfort index (002 §3.3.1)."""

    c1: float = 0.6
    """Steepness of E(t), 1/s (002); > 0."""
    c2: float = 5.0
    """Midpoint of E(t), s (002); > 0."""
    engagement_point: float = -0.231
    """E at the point of engagement, -0.231 (about 3.0 s) in 002 §3.3.1; 002 §4.3's
    demonstration uses -0.2. In (anxiety, 0)."""
    anxiety: float = -0.83
    """E at which eye-contact anxiety sets in, -0.83 (about 7.6 s) in 002 §3.3.1; in (-1, 0)."""
    reengage_within_s: float = 5.0
    """An engagement that starts within this long after the last one ended is a re-engagement,
    s; >= 0. 002 names the stage but not the gap; 5 s is c2, the comfortable eye-contact span."""

    def __post_init__(self) -> None:
        if not self.c1 > 0.0:
            raise ConfigError(f"ComfortConfig.c1={self.c1!r} /s must be > 0")
        if not self.c2 > 0.0:
            raise ConfigError(f"ComfortConfig.c2={self.c2!r} s must be > 0")
        if not -1.0 < self.anxiety < 0.0:
            raise ConfigError(f"ComfortConfig.anxiety={self.anxiety!r} is outside (-1, 0)")
        if not self.anxiety < self.engagement_point < 0.0:
            raise ConfigError(
                f"ComfortConfig.engagement_point={self.engagement_point!r} is outside "
                f"(anxiety={self.anxiety}, 0)"
            )
        if not self.reengage_within_s >= 0.0:
            raise ConfigError(
                f"ComfortConfig.reengage_within_s={self.reengage_within_s!r} s must be >= 0"
            )

    @property
    def engagement_point_s(self) -> float:
        """Episode time of the point of engagement, s (3.0 s with the defaults)."""
        return comfort_time(self.engagement_point, self.c1, self.c2)

    @property
    def anxiety_s(self) -> float:
        """Episode time of eye-contact anxiety, s (7.6 s with the defaults)."""
        return comfort_time(self.anxiety, self.c1, self.c2)


@dataclass(frozen=True, slots=True)
class ComfortReading:
    """One person's comfort after an update.

    Attributes
    ----------
    t
        Time of the update, s.
    stage
        The current stage.
    index
        E over the current episode's time, in (-1, 0]; 0 when disengaged.
    episode_s
        Time on the episode clock, s (0 when disengaged).
    events
        Stage changes that happened in this update, in order.
    """

    t: float
    stage: ComfortStage
    index: float
    episode_s: float
    events: tuple[ComfortEvent, ...] = ()


class ComfortTracker:
    """The comfort stages of one person, fed with their engagement state each frame.

    Examples
    --------
    >>> tracker = ComfortTracker()
    >>> [tracker.update(True, t).stage.value for t in (0.0, 2.9, 3.1, 7.7)]
    ['onset', 'onset', 'period', 'anxiety']
    """

    def __init__(self, config: ComfortConfig | None = None) -> None:
        self.config = config if config is not None else ComfortConfig()
        self._point_s = self.config.engagement_point_s
        self._anxiety_s = self.config.anxiety_s
        self.reset()

    def reset(self) -> None:
        """Back to disengaged, with no history."""
        self._stage = ComfortStage.DISENGAGED
        self._clock_start = 0.0
        self._ended: float | None = None
        self._had_point = False
        self._last_t = -math.inf
        self.latest = ComfortReading(0.0, ComfortStage.DISENGAGED, 0.0, 0.0)
        self.n_dropped = 0

    @property
    def stage(self) -> ComfortStage:
        """The current stage."""
        return self._stage

    def update(self, engaged: bool, t: float) -> ComfortReading:
        """Advance to time ``t`` (s, non-decreasing) with the person's engagement state.

        A non-finite or decreasing ``t`` is dropped (counted in :attr:`n_dropped`) and the
        previous reading returned.
        """
        if not math.isfinite(t) or t < self._last_t:
            self.n_dropped += 1
            return self.latest
        self._last_t = t
        events: list[ComfortEvent] = []
        if engaged and self._stage is ComfortStage.DISENGAGED:
            gap = None if self._ended is None else t - self._ended
            if self._had_point and gap is not None and gap <= self.config.reengage_within_s:
                events.append(ComfortEvent.REENGAGEMENT)
                self._clock_start = t - self._point_s
                self._stage = ComfortStage.PERIOD
            else:
                self._clock_start = t
                self._had_point = False
                self._stage = ComfortStage.ONSET
        elif not engaged and self._stage is not ComfortStage.DISENGAGED:
            events.append(ComfortEvent.DISENGAGEMENT)
            self._stage = ComfortStage.DISENGAGED
            self._ended = t
        if self._stage is ComfortStage.DISENGAGED:
            reading = ComfortReading(t, self._stage, 0.0, 0.0, tuple(events))
            self.latest = reading
            return reading
        episode = t - self._clock_start
        if self._stage is ComfortStage.ONSET and episode >= self._point_s:
            events.append(ComfortEvent.POINT_OF_ENGAGEMENT)
            self._had_point = True
            self._stage = ComfortStage.PERIOD
        if self._stage is ComfortStage.PERIOD and episode >= self._anxiety_s:
            events.append(ComfortEvent.EYE_CONTACT_ANXIETY)
            self._stage = ComfortStage.ANXIETY
        reading = ComfortReading(
            t,
            self._stage,
            comfort_index(episode, self.config.c1, self.config.c2),
            episode,
            tuple(events),
        )
        self.latest = reading
        return reading


class _Engagement(Protocol):
    """What :class:`ComfortMonitor` reads of a detector's per-person result."""

    @property
    def engaged(self) -> bool: ...


class ComfortMonitor:
    """One :class:`ComfortTracker` per tracked person, fed with a detector's result each frame.

    A person missing from the result (out of view and forgotten by the detector) counts as
    disengaged for this frame and is dropped once their stage is disengaged, so a disengagement
    event is still reported for them.

    Examples
    --------
    >>> from regard.engagement.detection import EngagementDetector
    >>> from regard.types import GazeAngles, HeadPose, PersonObservation
    >>> detector, monitor = EngagementDetector(), ComfortMonitor()
    >>> face = PersonObservation(0.0, "p1", head_pose=HeadPose(0, 0), gaze=GazeAngles(0, 0))
    >>> monitor.update(detector.update([face], 0.0), 0.0)["p1"].stage.value
    'onset'
    """

    def __init__(self, config: ComfortConfig | None = None) -> None:
        self.config = config if config is not None else ComfortConfig()
        self._trackers: dict[str, ComfortTracker] = {}

    def update(self, engagement: Mapping[str, _Engagement], t: float) -> dict[str, ComfortReading]:
        """Advance every person to time ``t`` (s) and return their readings."""
        out: dict[str, ComfortReading] = {}
        for person_id, person in engagement.items():
            tracker = self._trackers.get(person_id)
            if tracker is None:
                tracker = self._trackers[person_id] = ComfortTracker(self.config)
            out[person_id] = tracker.update(person.engaged, t)
        for person_id in [p for p in self._trackers if p not in engagement]:
            out[person_id] = self._trackers.pop(person_id).update(False, t)
        return out
