"""Which tracked people get a body-pose estimate this frame.

Body pose costs more than everything else in a frame (MediaPipe's full pose model, tens of
milliseconds per person on a laptop CPU), so running it on every person every frame caps the
frame rate at about ``1 / (n * pose_cost)``. :class:`RoundRobinPoseSchedule` instead gives each
person a fresh skeleton at a guaranteed minimum rate (:attr:`PoseScheduleConfig.refresh_hz`,
7.5 Hz by default: every fourth frame at 30 fps) and lets the tracker carry the last skeleton in
between:

- a *credit* of ``n * refresh_hz * dt`` pose runs accrues each frame (``dt`` the smoothed frame
  period), so on average exactly enough runs happen for every skeleton to be refreshed at
  ``refresh_hz``; one run is spent on the stalest person per unit of credit;
- a person whose skeleton would be older than ``1 / refresh_hz`` at the next frame is run now
  whatever the credit (the deadline), and people never fitted come first;
- no more than :attr:`PoseScheduleConfig.max_per_frame` runs happen in one frame, which bounds a
  frame's latency when many people arrive at once (the deadlines then spread them out).

With four people at 30 fps this is one pose run per frame and every skeleton exactly 133 ms
old at its refresh (7.5 Hz), against four runs per frame for :class:`EveryFramePoseSchedule`,
the baseline that runs pose on every person every frame. People are found by their faces; once
a second (:attr:`PoseScheduleConfig.discover_every_s`, :meth:`RoundRobinPoseSchedule.discovery_due`)
a static pose pass over the frame with the tracked people hidden finds someone whose face was
not seen (:meth:`regard.perception.bodies.PoseEstimator.discover`), who is then tracked by
their body. When the frame rate is too low for
``max_per_frame`` runs to keep up, skeletons are refreshed as often as the cap allows;
:class:`RefreshMonitor` measures what was achieved.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol

from regard.errors import ConfigError
from regard.perception.bodies import (
    BodyRoiConfig,
    body_roi_from_bbox,
    body_roi_from_face,
)
from regard.perception.tracking import Track

__all__ = [
    "EveryFramePoseSchedule",
    "PoseRequest",
    "PoseSchedule",
    "PoseScheduleConfig",
    "PoseScheduler",
    "RefreshMonitor",
    "RefreshStats",
    "RoundRobinPoseSchedule",
    "make_pose_schedule",
    "roi_for_track",
]

Box = tuple[float, float, float, float]

_DEADLINE_TOLERANCE = 1e-6
"""Relative slack on the refresh deadline, so a period of exactly 1/refresh_hz is on time."""


@dataclass(frozen=True, slots=True)
class PoseScheduleConfig:
    """Settings of :class:`RoundRobinPoseSchedule` and of the pose regions."""

    refresh_hz: float = 7.5
    """Minimum rate at which every person's skeleton is refreshed, Hz (half of 15 fps)."""
    max_per_frame: int = 2
    """Most pose runs in one frame (bounds a frame's latency when several people arrive)."""
    initial_fps: float = 30.0
    """Frame rate assumed until two frames have been seen, Hz."""
    fps_smoothing: float = 0.2
    """Weight of each new frame period in the running estimate, in (0, 1]."""
    max_body_age_s: float = 1.0
    """A person's last body box guides the next pose region while younger than this, s; older
    (or none), the region comes from the head box (:func:`body_roi_from_face`)."""
    roi: BodyRoiConfig = field(default_factory=BodyRoiConfig)
    """Extent of the pose regions."""
    discover_every_s: float | None = 1.0
    """How often to look for bodies outside the tracked people
    (:meth:`regard.perception.bodies.PoseEstimator.discover`), s; None never does."""

    def __post_init__(self) -> None:
        if not 0.0 < self.refresh_hz < math.inf:
            raise ConfigError(f"PoseScheduleConfig.refresh_hz={self.refresh_hz!r} must be > 0")
        if self.max_per_frame < 1:
            raise ConfigError(
                f"PoseScheduleConfig.max_per_frame={self.max_per_frame!r} must be >= 1"
            )
        if not 0.0 < self.initial_fps < math.inf:
            raise ConfigError(f"PoseScheduleConfig.initial_fps={self.initial_fps!r} must be > 0")
        if not 0.0 < self.fps_smoothing <= 1.0:
            raise ConfigError(
                f"PoseScheduleConfig.fps_smoothing={self.fps_smoothing!r} is outside (0, 1]"
            )
        if self.discover_every_s is not None and not 0.0 < self.discover_every_s < math.inf:
            raise ConfigError(
                f"PoseScheduleConfig.discover_every_s={self.discover_every_s!r} must be > 0 or None"
            )
        if not 0.0 <= self.max_body_age_s < math.inf:
            raise ConfigError(
                f"PoseScheduleConfig.max_body_age_s={self.max_body_age_s!r} must be >= 0"
            )


@dataclass(frozen=True, slots=True, eq=False)
class PoseRequest:
    """Run pose for ``track`` on ``roi_px`` of this frame (``key`` = the track id)."""

    track: Track
    roi_px: Box

    @property
    def key(self) -> int:
        """The key to pass to :meth:`regard.perception.bodies.PoseEstimator.estimate`."""
        return self.track.track_id


def roi_for_track(
    track: Track, t: float, image_shape: tuple[int, ...], config: PoseScheduleConfig
) -> Box | None:
    """Where to look for ``track``'s body at time ``t``, px, clipped to the image.

    The region under the head box (:func:`regard.perception.bodies.body_roi_from_face`),
    widened to the last body box moved with the head (:meth:`Track.predicted_body_bbox_px`)
    and padded, while that body is younger than :attr:`PoseScheduleConfig.max_body_age_s`
    (arms held out or raised reach past the head's region). The union, not the body box alone:
    the box spans the visible landmarks only, and for a person seen from the waist up it is
    too tight for MediaPipe's tracking, which places the whole body.
    """
    head = body_roi_from_face(track.bbox_px, image_shape, config.roi)
    if track.last_body_t is not None and t - track.last_body_t <= config.max_body_age_s:
        predicted = track.predicted_body_bbox_px()
        if predicted is not None:
            roi = body_roi_from_bbox(predicted, image_shape, config.roi)
            if roi is not None and head is not None:
                return (
                    min(roi[0], head[0]), min(roi[1], head[1]),
                    max(roi[2], head[2]), max(roi[3], head[3]),
                )  # fmt: skip
            if roi is not None:
                return roi
    return head


def _track_id(item: Track | int) -> int:
    return item if isinstance(item, int) else item.track_id


class PoseSchedule(Protocol):
    """Chooses, each frame, the tracks that get a pose estimate.

    Per frame: :meth:`select` (or :meth:`plan`), run pose on the chosen tracks, then
    :meth:`done` for each; :attr:`monitor` holds the refresh rates achieved.
    """

    monitor: RefreshMonitor

    def select(self, tracks: Sequence[Track | int], t: float) -> list[int]:
        """The track ids (of ``tracks``: Track objects or ids) to run pose on at ``t``, s."""
        ...

    def done(self, track_id: int, t: float, ok: bool) -> None:
        """Report the pose run chosen for ``track_id`` at ``t``: ``ok`` if a body was found."""
        ...

    def discovery_due(self, t: float) -> bool:
        """Whether to look for faceless bodies this frame."""
        ...

    def exclusion_regions(
        self, tracks: Sequence[Track], t: float, image_shape: tuple[int, ...]
    ) -> list[Box]:
        """The tracked people's body regions, to hide from a discovery pass."""
        ...

    def plan(
        self, tracks: Sequence[Track], t: float, image_shape: tuple[int, ...]
    ) -> list[PoseRequest]:
        """:meth:`select` over ``tracks``, with each chosen track's pose region."""
        ...


class _Planner(abc.ABC):
    config: PoseScheduleConfig
    monitor: RefreshMonitor
    _last_discovery: float | None = None

    def discovery_due(self, t: float) -> bool:
        """Whether to run a discovery pass for faceless bodies in the frame at ``t`` (True at
        most once per :attr:`PoseScheduleConfig.discover_every_s`; the call counts as the pass).
        """
        every = self.config.discover_every_s
        if every is None:
            return False
        if self._last_discovery is not None and t - self._last_discovery < every:
            return False
        self._last_discovery = t
        return True

    def exclusion_regions(
        self, tracks: Sequence[Track], t: float, image_shape: tuple[int, ...]
    ) -> list[Box]:
        """The body regions of ``tracks`` to hide from a discovery pass, px."""
        regions = (roi_for_track(track, t, image_shape, self.config) for track in tracks)
        return [roi for roi in regions if roi is not None]

    @abc.abstractmethod
    def select(self, tracks: Sequence[Track | int], t: float) -> list[int]:
        """The ids of the tracks to run pose on at ``t`` (each schedule's own rule)."""

    def done(self, track_id: int, t: float, ok: bool) -> None:
        """Report the pose run chosen for ``track_id`` at ``t``; a found body (``ok``) counts
        as a refresh in :attr:`monitor`."""
        if ok:
            self.monitor.record(track_id, t)

    def plan(
        self, tracks: Sequence[Track], t: float, image_shape: tuple[int, ...]
    ) -> list[PoseRequest]:
        """:meth:`select` over ``tracks``, with each chosen track's pose region.

        A chosen track whose region falls outside the image is skipped (it still counts as
        attempted).
        """
        by_id = {track.track_id: track for track in tracks}
        requests = []
        for tid in self.select(list(tracks), t):
            roi = roi_for_track(by_id[tid], t, image_shape, self.config)
            if roi is not None:
                requests.append(PoseRequest(by_id[tid], roi))
        return requests


class EveryFramePoseSchedule(_Planner):
    """The baseline: pose on every tracked person, every frame."""

    def __init__(self, config: PoseScheduleConfig | None = None) -> None:
        self.config = config if config is not None else PoseScheduleConfig()
        self.monitor = RefreshMonitor()
        """Refreshes reported through :meth:`done`."""

    def select(self, tracks: Sequence[Track | int], t: float) -> list[int]:
        """Every track's id."""
        return list(dict.fromkeys(_track_id(item) for item in tracks))


class RoundRobinPoseSchedule(_Planner):
    """Pose on the stalest people, enough of them for every skeleton to refresh at
    :attr:`PoseScheduleConfig.refresh_hz` (see the module docstring)."""

    def __init__(self, config: PoseScheduleConfig | None = None) -> None:
        self.config = config if config is not None else PoseScheduleConfig()
        self.monitor = RefreshMonitor()
        """Refreshes reported through :meth:`done`."""
        self._last_attempt: dict[int, float] = {}
        self._credit = 0.0
        self._last_t: float | None = None
        self.frame_period_s = 1.0 / self.config.initial_fps
        """The smoothed frame period, s."""

    def select(self, tracks: Sequence[Track | int], t: float) -> list[int]:
        """The ids of ``tracks`` (Track objects or ids) to run pose on in the frame at ``t``;
        each chosen one counts as attempted at ``t``."""
        c = self.config
        ids = list(dict.fromkeys(_track_id(item) for item in tracks))
        alive = set(ids)
        for tid in [k for k in self._last_attempt if k not in alive]:
            del self._last_attempt[tid]
        if self._last_t is not None and t > self._last_t:
            a = c.fps_smoothing
            self.frame_period_s = (1.0 - a) * self.frame_period_s + a * (t - self._last_t)
        self._last_t = t
        if not ids:
            self._credit = 0.0
            return []
        dt = self.frame_period_s
        period = 1.0 / c.refresh_hz
        self._credit = min(self._credit + len(ids) * c.refresh_hz * dt, float(c.max_per_frame))
        order = sorted(ids, key=lambda k: (self._last_attempt.get(k, -math.inf), k))
        due = sum(
            1
            for k in order
            if k not in self._last_attempt
            or t - self._last_attempt[k] + dt > period * (1.0 + _DEADLINE_TOLERANCE)
        )
        n = min(max(due, math.floor(self._credit + 1e-9)), c.max_per_frame, len(ids))
        self._credit = max(self._credit - n, 0.0)
        chosen = order[:n]
        for k in chosen:
            self._last_attempt[k] = t
        return chosen


PoseScheduler = RoundRobinPoseSchedule
"""The default schedule (an alias of :class:`RoundRobinPoseSchedule`)."""


def make_pose_schedule(
    mode: Literal["schedule", "every_frame"] = "schedule",
    config: PoseScheduleConfig | None = None,
) -> RoundRobinPoseSchedule | EveryFramePoseSchedule:
    """``"schedule"`` (:class:`RoundRobinPoseSchedule`, the default) or ``"every_frame"``
    (:class:`EveryFramePoseSchedule`, the baseline the benchmark compares against)."""
    if mode == "schedule":
        return RoundRobinPoseSchedule(config)
    if mode == "every_frame":
        return EveryFramePoseSchedule(config)
    raise ConfigError(f"pose schedule mode {mode!r} is not 'schedule' or 'every_frame'")


@dataclass(frozen=True, slots=True)
class RefreshStats:
    """How often skeletons were refreshed, over the people seen at least twice.

    Attributes
    ----------
    people
        Number of people with two refreshes or more.
    mean_hz
        Per person: refreshes after the first over the time from first to last refresh, Hz.
    worst_gap_s
        Per person: the longest time between two consecutive refreshes, s.
    """

    people: int
    mean_hz: dict[int, float]
    worst_gap_s: dict[int, float]

    @property
    def min_rate_hz(self) -> float:
        """``1 / max(worst gap)``: the rate every skeleton was refreshed at or above, Hz
        (NaN with nobody refreshed twice)."""
        if not self.worst_gap_s:
            return math.nan
        worst = max(self.worst_gap_s.values())
        return math.inf if worst <= 0.0 else 1.0 / worst


class RefreshMonitor:
    """Records when each person's skeleton was refreshed and reports the achieved rates."""

    def __init__(self) -> None:
        self._first: dict[int, float] = {}
        self._last: dict[int, float] = {}
        self._count: dict[int, int] = {}
        self._worst: dict[int, float] = {}

    def record(self, track_id: int, t: float) -> None:
        """A fresh skeleton for ``track_id`` at ``t``, s."""
        if track_id in self._last:
            gap = t - self._last[track_id]
            self._worst[track_id] = max(self._worst.get(track_id, 0.0), gap)
            self._count[track_id] += 1
        else:
            self._first[track_id] = t
            self._count[track_id] = 0
        self._last[track_id] = t

    def stats(self) -> RefreshStats:
        """The rates so far."""
        mean: dict[int, float] = {}
        for tid, n in self._count.items():
            span = self._last[tid] - self._first[tid]
            if n > 0 and span > 0.0:
                mean[tid] = n / span
        worst = {tid: self._worst[tid] for tid in mean}
        return RefreshStats(len(mean), mean, worst)
