"""The DGEI 2.0 score series of a whole recording, vectorised with NumPy (000 §III-A, eq. (1)).

:func:`dgei_series` gives the same scores as feeding the samples one by one to the streaming
:class:`regard.engagement.dgei.DGEI` (same emission instants, same windows, same smoothing), but
computes them all at once: the windows' bounds come from ``searchsorted`` on the timestamps,
and each window's counts per AOI and per transition from ``searchsorted`` on a sorted
``(symbol, position)`` key, so the cost is O(n log n) in the samples and O(K N^2 log n) in the
K emitted windows, with no per-sample Python and no (n, N^2) intermediate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from regard.engagement.dgei_formula import (
    DGEIComponents,
    DGEIConfig,
    EngagementCategory,
    robot_mask,
)
from regard.errors import DataFormatError

__all__ = ["DGEISeries", "dgei_series", "encode_aois"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_CATEGORIES = (EngagementCategory.LOW, EngagementCategory.MEDIUM, EngagementCategory.HIGH)


@dataclass(frozen=True, slots=True, eq=False)
class DGEISeries:
    """The emitted DGEI 2.0 windows of one person's recording, one entry per window.

    Every array has shape ``(K,)``; the fields mirror :class:`DGEIComponents` and
    :class:`regard.engagement.dgei.DGEIScore`.

    Attributes
    ----------
    t
        Emission times, seconds; window k covers ``(t[k] - W, t[k]]``.
    score
        EMA-smoothed score of eq. (1), 0-100.
    raw
        Unsmoothed ``100 S_raw``, 0-100.
    category
        Category index of ``score``: 0 low, 1 medium, 2 high (000 §III-B-1).
    n_samples
        T, valid samples per window.
    ar, h_sge, h_gte, h_comb, h_norm, c, d, s_raw
        The intermediates of 000 §III-A (entropies in bits).
    """

    t: FloatArray
    score: FloatArray
    raw: FloatArray
    category: IntArray
    n_samples: IntArray
    ar: FloatArray
    h_sge: FloatArray
    h_gte: FloatArray
    h_comb: FloatArray
    h_norm: FloatArray
    c: FloatArray
    d: FloatArray
    s_raw: FloatArray

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def categories(self) -> list[EngagementCategory]:
        """The category of each window's smoothed score."""
        return [_CATEGORIES[int(i)] for i in self.category]

    def components(self, k: int) -> DGEIComponents:
        """The intermediates of window ``k`` as a :class:`DGEIComponents`."""
        return DGEIComponents(
            int(self.n_samples[k]),
            float(self.ar[k]),
            float(self.h_sge[k]),
            float(self.h_gte[k]),
            float(self.h_comb[k]),
            float(self.h_norm[k]),
            float(self.c[k]),
            float(self.d[k]),
            float(self.s_raw[k]),
            float(self.raw[k]),
        )


def encode_aois(
    labels: Sequence[str | None] | npt.NDArray[np.object_],
    config: DGEIConfig,
    valid: Sequence[bool] | npt.NDArray[np.bool_] | None = None,
) -> IntArray:
    """AOI labels as codes into ``config.aois``; -1 for a dropout, a missing or unknown label.

    Parameters
    ----------
    labels
        One label per sample (``None`` where there is none).
    config
        Gives the AOI set and its order.
    valid
        Optional validity flags; an invalid sample is coded -1 whatever its label.
    """
    lookup = config.codes()
    codes = np.fromiter(
        (lookup.get(label, -1) if label is not None else -1 for label in labels),
        dtype=np.int64,
        count=len(labels),
    )
    if valid is not None:
        flags = np.asarray(valid, dtype=bool)
        if flags.shape != codes.shape:
            raise DataFormatError(
                f"valid has {flags.shape[0]} entries but there are {codes.shape[0]} labels"
            )
        codes[~flags] = -1
    return codes


def dgei_series(
    t: npt.ArrayLike, codes: npt.ArrayLike, config: DGEIConfig | None = None
) -> DGEISeries:
    """Every DGEI 2.0 score of one person's recording, vectorised (000 §III-A, eq. (1)).

    Scores are emitted at the first sample of each ``1 / emit_hz`` slot of time, over the
    samples of ``(t_k - W, t_k]``, and smoothed by eq. (1), exactly as the streaming
    :class:`regard.engagement.dgei.DGEI` emits them for the same samples.

    Parameters
    ----------
    t
        Sample times, seconds, shape ``(n,)``, finite and non-decreasing.
    codes
        Each sample's AOI as an index into ``config.aois``, or -1 for a dropout (see
        :func:`encode_aois`), shape ``(n,)``.
    config
        DGEI parameters; the defaults when ``None``.

    Raises
    ------
    DataFormatError
        If the shapes differ, a time is not finite or goes backwards, or a code is out of range.
    """
    config = DGEIConfig() if config is None else config
    times = np.asarray(t, dtype=np.float64)
    symbols = np.asarray(codes, dtype=np.int64)
    n_aois = config.n_aois
    _check_inputs(times, symbols, n_aois)
    if times.shape[0] == 0:
        empty_f = np.zeros(0)
        empty_i = np.zeros(0, dtype=np.int64)
        return DGEISeries(empty_f, empty_f, empty_f, empty_i, empty_i, *([empty_f] * 8))

    slot = np.floor(times * config.emit_hz)
    emit = np.flatnonzero(np.concatenate(([True], slot[1:] != slot[:-1])))
    t_emit = times[emit]
    start = np.searchsorted(times, t_emit - config.window_s, side="right")
    stop = emit + 1

    positions = np.flatnonzero(symbols >= 0)
    valid_symbols = symbols[positions]
    first = np.searchsorted(positions, start, side="left")
    last = np.searchsorted(positions, stop, side="left")
    n_valid = last - first

    counts = _range_counts(valid_symbols, n_aois, first, last)
    pair_symbols = valid_symbols[:-1] * n_aois + valid_symbols[1:]
    pair_last = np.maximum(first, last - 1)
    pairs = _range_counts(pair_symbols, n_aois * n_aois, first, pair_last)
    pairs = pairs.reshape(-1, n_aois, n_aois)
    n_changes = pairs.sum(axis=(1, 2)) - np.trace(pairs, axis1=1, axis2=2)
    n_robot = counts[:, np.asarray(robot_mask(config), dtype=bool)].sum(axis=1)

    has = n_valid > 0
    total = np.where(has, n_valid, 1).astype(np.float64)
    p = counts / total[:, None]
    h_sge = 0.0 - _plogp(p).sum(axis=1)  # 0.0 - x: no -0.0 for an empty sum
    out = pairs.sum(axis=2)
    q = pairs / np.where(out > 0, out, 1)[:, :, None]
    h_rows = 0.0 - _plogp(q).sum(axis=2)
    h_gte = (p * h_rows).sum(axis=1)
    h_comb = config.alpha * h_sge + (1.0 - config.alpha) * h_gte
    h_norm = np.clip(h_comb / np.log2(n_aois), 0.0, 1.0) if n_aois > 1 else 0.0 * h_comb
    ar = n_robot / total
    c = np.where(n_valid > 1, 1.0 - n_changes / np.maximum(total - 1.0, 1.0), 0.0)
    d = np.minimum(1.0, n_valid / config.t_min)
    w = config.weights
    if config.fusion == "gated":
        quality = (w.attention + w.entropy * (1.0 - h_norm) + w.consistency * c) / (
            w.attention + w.entropy + w.consistency
        )
        s_raw = d * ar * quality
    else:
        s_raw = (
            w.entropy * (1.0 - h_norm) + w.attention * ar + w.consistency * c + w.sufficiency * d
        )
    s_raw = np.where(has, np.clip(s_raw, 0.0, 1.0), 0.0)
    none = ~has
    for array in (ar, h_sge, h_gte, h_comb, h_norm, c, d):
        array[none] = 0.0
    raw = 100.0 * s_raw
    score = _ema(raw, config.gamma)
    category = np.searchsorted(np.asarray(config.category_bounds), score, side="right")
    return DGEISeries(
        t=t_emit,
        score=score,
        raw=raw,
        category=category.astype(np.int64),
        n_samples=n_valid.astype(np.int64),
        ar=ar,
        h_sge=h_sge,
        h_gte=h_gte,
        h_comb=h_comb,
        h_norm=h_norm,
        c=c,
        d=d,
        s_raw=s_raw,
    )


def _check_inputs(times: FloatArray, symbols: IntArray, n_aois: int) -> None:
    if times.ndim != 1 or symbols.shape != times.shape:
        raise DataFormatError(
            f"t and codes must be 1-D and of one length, got shapes {times.shape} and "
            f"{symbols.shape}"
        )
    finite = np.isfinite(times)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        raise DataFormatError(f"sample {i}: time {times[i]!r} is not finite")
    if times.shape[0] > 1:
        back = np.flatnonzero(np.diff(times) < 0)
        if back.size:
            i = int(back[0]) + 1
            raise DataFormatError(
                f"sample {i}: time goes backwards ({times[i]!r} after {times[i - 1]!r})"
            )
    bad = (symbols < -1) | (symbols >= n_aois)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise DataFormatError(f"sample {i}: AOI code {int(symbols[i])} is outside -1..{n_aois - 1}")


def _range_counts(symbols: IntArray, n_symbols: int, first: IntArray, last: IntArray) -> IntArray:
    """``out[k, s] = #{m in [first[k], last[k]) : symbols[m] == s}``, by binary search.

    The keys ``symbol * L + position`` are sorted, so the count of symbol s in a range is
    the difference of two ``searchsorted``. The queries go symbol by symbol with ``first``
    non-decreasing, i.e. in sorted order, which NumPy's binary search exploits.
    """
    length = symbols.shape[0] + 1
    # a stable sort of small integers is a radix sort in NumPy: O(n)
    small = symbols.astype(np.int16) if n_symbols <= np.iinfo(np.int16).max else symbols
    order = np.argsort(small, kind="stable")
    keys = symbols[order] * length + order
    offsets = np.arange(n_symbols, dtype=np.int64)[:, None] * length
    low = np.searchsorted(keys, offsets + first[None, :], side="left")
    high = np.searchsorted(keys, offsets + last[None, :], side="left")
    return (high - low).T.astype(np.int64)


def _plogp(p: FloatArray) -> FloatArray:
    """``p log2 p`` elementwise with ``0 log 0 = 0``, without a floating-point warning."""
    logs = np.zeros_like(p)
    np.log2(p, out=logs, where=p > 0)
    return p * logs


def _ema(raw: FloatArray, gamma: float) -> FloatArray:
    """Eq. (1) over the series: ``y_k = gamma x_k + (1 - gamma) y_(k-1)``, ``y_0 = x_0``."""
    if raw.shape[0] == 0 or gamma == 1.0:
        return raw.copy()
    from scipy.signal import lfilter

    keep = 1.0 - gamma
    smoothed = lfilter([gamma], [1.0, -keep], raw, zi=[keep * raw[0]])[0]
    return np.asarray(smoothed, dtype=np.float64)
