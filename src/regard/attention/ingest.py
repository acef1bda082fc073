"""From one frame's observations to guestbase rows and an array of measured joints (001 §IV-A).

Each camera frame, :class:`Ingest` registers the people seen in the
:class:`~regard.attention.guestbase.Guestbase` (adding newcomers), records their latest
observation and skeleton, drops impossible joints (NaN, infinite, beyond ``max_range_m``),
applies the camera -> robot transform and writes the tracked joints of everyone into one
array whose row ``i`` is guest ``i``: the input of the One Euro filter.

Which observation goes to which row only changes when somebody comes or goes, while a tracker
reports the same people frame after frame. So the mapping is remembered: while the ids come in
the same order and the guestbase has not changed (:attr:`Guestbase.version`), the frame skips
every per-person dictionary look-up and writes all skeletons in a few whole-array operations.
A tracker also misses somebody for a frame now and then: a frame of some of the guests in
memory, each once and with a skeleton, takes a lean path without the general path's
per-person branches, and leaves the remembered layout in place for the frame where everybody
is back. Any other frame takes the general path, which handles newcomers, duplicates (the last
one wins), people missing a skeleton and people in memory but not in view.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import numpy.typing as npt

from regard.attention.config import AttentionConfig
from regard.attention.features import TRACKED_INDEX, TRACKED_JOINTS
from regard.attention.guestbase import Guestbase
from regard.attention.result import AttentionStats
from regard.types import JOINTS, PersonObservation

__all__ = ["Ingest", "Ingested"]

logger = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Ingested:
    """One frame, laid out by guestbase row.

    Attributes
    ----------
    measured
        Shape (n, len(TRACKED_JOINTS), 3), robot frame, m: this frame's tracked joints of each
        guest, NaN where not measured (a guest not in view, a joint dropped). A scratch buffer,
        valid until the next frame.
    fresh_rows
        Rows that received a skeleton this frame; ``None`` when every row did.
    all_seen
        Every guest in memory was observed this frame.
    """

    measured: FloatArray
    fresh_rows: list[int] | None
    all_seen: bool


@dataclass(frozen=True, slots=True)
class _Layout:
    """How last frame's observations mapped to rows, reusable while nothing changes."""

    ids: list[str]
    """The observations' ids, in order."""
    version: int
    """:attr:`Guestbase.version` when the layout was made."""
    order: list[int] | None
    """``order[row]`` = index of that row's observation; ``None`` when that is the row itself."""


class Ingest:
    """Registers each frame's people and lays their joints out by guestbase row.

    Parameters
    ----------
    guestbase
        Where people are registered; the measured array follows its rows and capacity.
    config
        ``max_range_m`` and ``camera`` are read.
    """

    def __init__(self, guestbase: Guestbase, config: AttentionConfig) -> None:
        self.guestbase = guestbase
        self._limit = config.max_range_m
        cam = config.camera
        self._cam_r = cam.matrix.T if cam.enabled else None
        self._cam_t = np.asarray(cam.translation_m, dtype=np.float64)
        self._measured = np.full((0, len(TRACKED_JOINTS), 3), np.nan)
        self._stand_in = np.zeros((len(JOINTS), 3))
        self._layout: _Layout | None = None

    def reset(self) -> None:
        """Forget the remembered layout."""
        self._layout = None

    def __call__(
        self, observations: Sequence[PersonObservation], t: float, stats: AttentionStats
    ) -> Ingested:
        """Register the people of the frame at ``t`` and lay out their joints.

        Parameters
        ----------
        observations
            The people seen in this frame (possibly none).
        t
            Time of the frame, s.
        stats
            Where the observations and the dropped samples are counted.

        Returns
        -------
        Ingested
            The measured joints by row.
        """
        gb = self.guestbase
        layout = self._layout
        ids = [obs.person_id for obs in observations]
        if layout is not None and layout.version == gb.version and ids == layout.ids:
            ingested = self._known(observations, layout, t, stats)
            if ingested is not None:
                return ingested
        elif 0 < len(ids) < len(gb):
            ingested = self._subset(observations, ids, t, stats)
            if ingested is not None:
                return ingested
        return self._general(observations, t, stats)

    # -- the frame of the same people as the last one --------------------------------------

    def _known(
        self,
        observations: Sequence[PersonObservation],
        layout: _Layout,
        t: float,
        stats: AttentionStats,
    ) -> Ingested | None:
        """The same people in the same order as the frame that made ``layout``; ``None`` if
        somebody has no skeleton (the general path handles that)."""
        gb = self.guestbase
        by_row = observations if layout.order is None else [observations[i] for i in layout.order]
        skeletons = [obs.skeleton for obs in by_row]
        if None in skeletons:
            return None
        n = len(skeletons)
        gb.observation[:] = by_row
        gb.skeleton[:] = skeletons
        gb.last_seen[:n] = t
        stats.observations += n
        measured = self._measured[:n]
        stacked = np.concatenate([s.positions for s in skeletons if s is not None])
        stacked.reshape(n, len(JOINTS), 3).take(TRACKED_INDEX, axis=1, out=measured)
        self._clean(measured, stats)
        return Ingested(measured, None, True)

    # -- a frame of some of the people in memory --------------------------------------------

    def _subset(
        self,
        observations: Sequence[PersonObservation],
        ids: list[str],
        t: float,
        stats: AttentionStats,
    ) -> Ingested | None:
        """Some of the guests in memory, each once and with a skeleton, the others not in view
        (a tracker missing somebody for a frame); ``None`` otherwise (the general path handles
        it). What :meth:`_general` does for such a frame, without its per-person branches; the
        remembered layout is kept for when everybody is back."""
        gb = self.guestbase
        found = gb.rows_of(ids)
        distinct = set(found)
        if None in distinct or len(distinct) != len(found):
            return None
        rows = cast("list[int]", found)
        skeletons = [obs.skeleton for obs in observations]
        if None in skeletons:
            return None
        n = len(gb)
        # Everybody's row in one array as on the remembered layout's frames, a finite stand-in
        # for the rows not in view (set to NaN after the cleaning, which treats each row alone).
        positions = [self._stand_in] * n
        by_row_observation, by_row_skeleton, last_seen = gb.observation, gb.skeleton, gb.last_seen
        for row, obs, skeleton in zip(rows, observations, skeletons, strict=True):
            by_row_observation[row] = obs
            by_row_skeleton[row] = skeleton
            positions[row] = skeleton.positions  # type: ignore[union-attr]
            last_seen[row] = t  # cheaper than an index array for a few dozen rows
        stats.observations += len(rows)
        measured = self._measured[:n]
        stacked = np.concatenate(positions)
        stacked.reshape(n, len(JOINTS), 3).take(TRACKED_INDEX, axis=1, out=measured)
        self._clean(measured, stats)
        for row in set(range(n)).difference(distinct):
            measured[row] = np.nan
        return Ingested(measured, rows, False)

    # -- any frame ---------------------------------------------------------------------------

    def _general(
        self, observations: Sequence[PersonObservation], t: float, stats: AttentionStats
    ) -> Ingested:
        """Any frame: newcomers, duplicates, missing skeletons, guests out of view."""
        gb = self.guestbase
        get_row = gb.get_row
        observed: list[int] = []
        rows: list[int] = []
        positions = []
        for obs in observations:
            row = get_row(obs.person_id)
            if row is None:
                row = gb.add(obs.person_id, t)
                logger.debug("guest %s appeared at t=%.3f", obs.person_id, t)
            observed.append(row)
            gb.observation[row] = obs
            skeleton = obs.skeleton
            if skeleton is not None:
                gb.skeleton[row] = skeleton
                rows.append(row)
                positions.append(skeleton.positions)
        stats.observations += len(observed)
        stats.without_skeleton += len(observed) - len(rows)
        stats.duplicate_ids += len(observed) - len(set(observed))
        if observed:
            gb.last_seen[observed] = t
        n = len(gb)
        if self._measured.shape[0] < gb.capacity:  # a newcomer grew the guestbase
            self._measured = np.full((gb.capacity, len(TRACKED_JOINTS), 3), np.nan)
        measured = self._measured[:n]
        measured[...] = np.nan
        if rows:
            stacked = np.concatenate(positions).reshape(len(rows), len(JOINTS), 3)
            tracked = stacked.take(TRACKED_INDEX, axis=1)
            self._clean(tracked, stats)
            # A later duplicate of an id overwrites the earlier one: the last one wins.
            measured[rows] = tracked
        self._remember(observations, observed, n)
        return Ingested(measured, rows, len(set(observed)) == n)

    def _remember(
        self, observations: Sequence[PersonObservation], observed: list[int], n: int
    ) -> None:
        """Keep this frame's layout if it covers every row exactly once.

        A frame that does not (somebody out of view, a duplicate, a missing skeleton) leaves
        the last layout: it stays valid while :attr:`Guestbase.version` does, for the frame
        where everybody is back.
        """
        if n == 0 or len(observed) != n or len(set(observed)) != n:
            return
        order = [0] * n
        for index, row in enumerate(observed):
            order[row] = index
        identity = all(row == index for index, row in enumerate(observed))
        self._layout = _Layout(
            ids=[obs.person_id for obs in observations],
            version=self.guestbase.version,
            order=None if identity else order,
        )

    def _clean(self, tracked: FloatArray, stats: AttentionStats) -> None:
        """In place: drop joints beyond ``max_range_m`` (counted), then camera -> robot."""
        limit = self._limit
        if not np.abs(tracked).max() <= limit:  # also true when NaN is present
            with np.errstate(invalid="ignore"):
                far = ~(np.abs(tracked) <= limit)
            outliers = far & ~np.isnan(tracked)
            stats.outlier_joints += int(np.count_nonzero(outliers.any(axis=-1)))
            tracked[far.any(axis=-1)] = np.nan
        if self._cam_r is not None:
            tracked[...] = tracked @ self._cam_r + self._cam_t
