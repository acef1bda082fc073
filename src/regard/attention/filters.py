"""The One Euro filter over many points at once: smoothing of the skeleton joints (001 §IV-A).

001 §IV-A says the attention engine "smooths the incoming data over time" without naming the
filter. regard uses the One Euro filter (Casiez, Roussel & Vogel, CHI 2012) because it fits the
job better than the alternatives:

- a fixed low-pass (moving average, EMA) must choose between jitter at rest and lag in motion,
  and a waving hand is exactly the fast motion that must not lag;
- a Kalman filter needs a motion model and noise covariances per joint that a skeleton fitter
  does not provide, and its cost per joint is a small matrix product;
- the One Euro filter adapts its cut-off to the speed (low cut-off at rest, high in motion), has
  two intuitive parameters, costs a few multiply-adds per coordinate and, as a by-product,
  yields the smoothed velocity that the curiosity score needs (001 eq. (1), :math:`\\hat v`).

The cut-off adapts to the *speed* of each joint (the norm of its 3-D velocity), so the filter
is rotation invariant: the three coordinates of one joint share one cut-off.

This is written here rather than taken from a library because the published implementations
(``OneEuroFilter`` on PyPI and friends) filter one scalar stream per object, and the engine
needs every joint of every person in one vectorised step, with per-joint timestamps and
missing samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError

__all__ = ["OneEuroConfig", "OneEuroFilter", "smoothing_factor"]

_MIN_DT_S = 1e-4
"""Two samples of one joint closer than this in time are treated as this far apart, s."""

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class OneEuroConfig:
    """Parameters of the One Euro filter (Casiez et al. 2012), tuned for joints in metres."""

    min_cutoff_hz: float = 1.0
    """Cut-off frequency at rest, Hz: lower removes more jitter from a still person (Casiez
    et al. suggest starting at 1 Hz)."""

    beta_s_per_m: float = 2.0
    """Speed coefficient, s/m: the cut-off grows by ``beta`` Hz per m/s of joint speed, so a
    waving hand (about 2 m/s) is filtered at about 5 Hz and does not lag."""

    derivative_cutoff_hz: float = 2.0
    """Cut-off of the velocity estimate, Hz. Casiez et al. use 1 Hz; 2 Hz keeps enough of the
    2-3 Hz lateral oscillation of a wave for the wave detector."""

    reinit_after_s: float = 0.5
    """A joint unseen for longer than this restarts from its next sample instead of producing
    a spurious velocity from the jump, s."""

    def __post_init__(self) -> None:
        for name in ("min_cutoff_hz", "derivative_cutoff_hz", "reinit_after_s"):
            value = getattr(self, name)
            if not value > 0.0 or not math.isfinite(value):
                raise ConfigError(f"OneEuroConfig.{name}={value!r} must be a finite number > 0")
        if not 0.0 <= self.beta_s_per_m < math.inf:
            raise ConfigError(
                f"OneEuroConfig.beta_s_per_m={self.beta_s_per_m!r} must be finite and >= 0"
            )


def smoothing_factor(cutoff_hz: FloatArray | float, dt_s: FloatArray | float) -> FloatArray:
    """The exponential-smoothing factor of a first-order low-pass (Casiez et al. 2012, eq. 4).

    :math:`\\alpha = 1 / (1 + \\tau / T_e)` with :math:`\\tau = 1 / (2\\pi f_c)`.

    Parameters
    ----------
    cutoff_hz
        Cut-off frequency, Hz (> 0).
    dt_s
        Sampling period, s (> 0).

    Returns
    -------
    numpy.ndarray
        :math:`\\alpha` in (0, 1), broadcast over the inputs.
    """
    tau = 1.0 / (2.0 * math.pi * np.asarray(cutoff_hz, dtype=np.float64))
    return np.asarray(1.0 / (1.0 + tau / np.asarray(dt_s, dtype=np.float64)))


class OneEuroFilter:
    """One Euro filters for ``rows x points`` 3-D points, updated in one vectorised step.

    A row is one person, a point one joint. Rows can be added (:meth:`resize`), reset and moved
    (:meth:`move_row`) as people come and go. A NaN measurement leaves that point's state as it
    was (the last estimate is held), so a dropped joint never poisons the estimate.

    Parameters
    ----------
    n_points
        Points per row (tracked joints per person).
    config
        Filter parameters; defaults if ``None``.
    capacity
        Initial number of rows.
    """

    def __init__(
        self, n_points: int, config: OneEuroConfig | None = None, capacity: int = 8
    ) -> None:
        if n_points < 1:
            raise ConfigError(f"OneEuroFilter needs n_points >= 1, got {n_points}")
        self.config = config if config is not None else OneEuroConfig()
        self.n_points = n_points
        cfg = self.config
        self._two_pi_d_cutoff = 2.0 * math.pi * cfg.derivative_cutoff_hz
        self._two_pi_min_cutoff = 2.0 * math.pi * cfg.min_cutoff_hz
        self._two_pi_beta = 2.0 * math.pi * cfg.beta_s_per_m
        self.position = np.full((0, n_points, 3), np.nan)
        """Filtered positions, shape (rows, points, 3), NaN where never seen."""
        self.velocity = np.zeros((0, n_points, 3))
        """Filtered velocities, m/s, shape (rows, points, 3)."""
        self.last_t = np.full((0, n_points), -np.inf)
        """Time of each point's last valid sample, s."""
        self.speed = np.zeros((0, n_points))
        """Norm of :attr:`velocity` after the last update, m/s, shape (rows, points)."""
        self.raw = np.zeros((0, n_points, 3))
        """Each point's last valid sample: Casiez et al.'s reference implementation takes the
        velocity from consecutive raw samples (a difference to the lagging estimate would
        overstate the speed of a steady motion)."""
        self.resize(max(capacity, 1))

    @property
    def capacity(self) -> int:
        """Number of rows allocated."""
        return int(self.position.shape[0])

    def resize(self, capacity: int) -> None:
        """Grow (or shrink) to ``capacity`` rows; new rows start empty."""
        old = self.capacity
        keep = min(old, capacity)
        position = np.full((capacity, self.n_points, 3), np.nan)
        velocity = np.zeros((capacity, self.n_points, 3))
        last_t = np.full((capacity, self.n_points), -np.inf)
        raw = np.zeros((capacity, self.n_points, 3))
        speed = np.zeros((capacity, self.n_points))
        speed[:keep] = self.speed[:keep]
        self.speed = speed
        position[:keep] = self.position[:keep]
        velocity[:keep] = self.velocity[:keep]
        last_t[:keep] = self.last_t[:keep]
        raw[:keep] = self.raw[:keep]
        self.position, self.velocity, self.last_t, self.raw = position, velocity, last_t, raw

    def reset_row(self, row: int) -> None:
        """Forget everything about ``row`` (a new person takes it)."""
        self.position[row] = np.nan
        self.velocity[row] = 0.0
        self.last_t[row] = -np.inf
        self.raw[row] = 0.0
        self.speed[row] = 0.0

    def move_row(self, src: int, dst: int) -> None:
        """Copy row ``src`` into row ``dst`` (compaction after a person leaves)."""
        self.position[dst] = self.position[src]
        self.velocity[dst] = self.velocity[src]
        self.last_t[dst] = self.last_t[src]
        self.raw[dst] = self.raw[src]
        self.speed[dst] = self.speed[src]

    def update(self, measured: FloatArray, t: float, rows: int | None = None) -> BoolArray:
        """Filter one frame of measurements taken at time ``t``.

        Parameters
        ----------
        measured
            Shape (rows, points, 3), metres; NaN (in any coordinate) = not measured this frame.
        t
            Time of the frame, s.
        rows
            Only the first ``rows`` rows are updated (default: ``measured.shape[0]``).

        Returns
        -------
        numpy.ndarray
            Boolean (rows, points): which points took a valid sample this frame.
        """
        n = measured.shape[0] if rows is None else rows
        cfg = self.config
        meas = measured[:n]
        x, dx, last, raw = self.position[:n], self.velocity[:n], self.last_t[:n], self.raw[:n]
        valid = np.isfinite(meas).all(axis=-1)
        dt = t - last
        recent = dt <= cfg.reinit_after_s
        fresh = valid & ~recent
        if fresh.any():
            fresh3 = fresh[..., None]
            np.copyto(x, meas, where=fresh3)
            np.copyto(raw, meas, where=fresh3)
            np.copyto(dx, 0.0, where=fresh3)
        step = valid & recent & (dt > 0.0)
        # Masked arithmetic instead of gathers: points that do not step get a zero gain, and
        # their inputs are replaced so that no NaN or infinity enters (alpha = k / (1 + k)
        # with k = 2 pi fc dt is eq. 4 of Casiez et al. rearranged).
        step3 = step[..., None]
        dt_c = np.minimum(np.maximum(dt, _MIN_DT_S), cfg.reinit_after_s)
        k_d = self._two_pi_d_cutoff * dt_c
        gain_d = (k_d / (1.0 + k_d) * step)[..., None]
        raw_velocity = (np.where(step3, meas, raw) - raw) / dt_c[..., None]
        dx += gain_d * (raw_velocity - dx)
        speed = np.sqrt(np.einsum("ijk,ijk->ij", dx, dx))
        self.speed[:n] = speed
        k = (self._two_pi_min_cutoff + self._two_pi_beta * speed) * dt_c
        gain = (k / (1.0 + k) * step)[..., None]
        x += gain * (np.where(step3, meas, x) - x)
        np.copyto(raw, meas, where=valid[..., None])
        np.copyto(last, t, where=valid)
        return valid
