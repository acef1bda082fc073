"""Habituation of the curiosity score (001 §IV-A eq. (2)).

"Persons who have been attended to by the system via mutual gaze actions have their Φ decreased
linearly over time [...] The function also includes a mechanism to restore the Φ of persons if
they are not being attended to" (001 §IV-A).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["habituation_step", "habituation_step_one"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def habituation_step(
    theta: FloatArray | float,
    looked_at: BoolArray | bool,
    m_hab_per_s: float,
    m_rest_per_s: float,
    dt_s: float,
) -> FloatArray:
    """One step of 001 §IV-A eq. (2).

    :math:`\\Theta(t + \\Delta t) = \\mathrm{clip}(\\Theta(t) + (\\Gamma m_{hab} +
    \\bar\\Gamma m_{rest}) \\Delta t,\\ 0,\\ 1)`, the paper's ":math:`\\cup [0, 1]`" read as
    clipping to [0, 1].

    Parameters
    ----------
    theta
        Habituation factors :math:`\\Theta(t)` in [0, 1], any shape.
    looked_at
        :math:`\\Gamma`: whether the robot is looking at each person, broadcastable to
        ``theta``.
    m_hab_per_s
        Habituation rate :math:`m_{hab}` (negative), 1/s.
    m_rest_per_s
        Restoration rate :math:`m_{rest}` (positive), 1/s.
    dt_s
        :math:`\\Delta t`, s.

    Returns
    -------
    numpy.ndarray
        :math:`\\Theta(t + \\Delta t)` in [0, 1] (a new array; the input is not modified).

    Examples
    --------
    >>> float(habituation_step(1.0, True, -0.2, 0.05, 0.5))
    0.9
    >>> float(habituation_step(0.5, False, -0.2, 0.05, 2.0))
    0.6
    """
    rate = np.where(looked_at, m_hab_per_s, m_rest_per_s)
    # minimum/maximum rather than np.clip: the same result at a fraction of the call overhead.
    return np.asarray(np.minimum(np.maximum(np.add(theta, rate * dt_s), 0.0), 1.0))


def habituation_step_one(
    theta: FloatArray,
    looked_row: int | None,
    m_hab_per_s: float,
    m_rest_per_s: float,
    dt_s: float,
) -> FloatArray:
    """:func:`habituation_step` for a crowd of whom at most one person is looked at.

    The selection machine has one person of interest at a time (001 §IV-B-1), so eq. (2) is
    :math:`m_{rest}` for every row but ``looked_row``; that row is done in plain Python. Same
    floating-point operations as :func:`habituation_step`, so the same result.

    Parameters
    ----------
    theta
        :math:`\\Theta(t)` in [0, 1], shape (n,).
    looked_row
        The row with :math:`\\Gamma = 1`, or ``None``.
    m_hab_per_s, m_rest_per_s
        As in :func:`habituation_step`, 1/s.
    dt_s
        :math:`\\Delta t`, s.

    Returns
    -------
    numpy.ndarray
        :math:`\\Theta(t + \\Delta t)`, shape (n,), a new array.

    Examples
    --------
    >>> habituation_step_one(np.array([1.0, 0.5]), 0, -0.2, 0.05, 2.0).tolist()
    [0.6, 0.6]
    """
    rest = m_rest_per_s * dt_s
    out = np.add(theta, rest)
    if rest < 0.0:  # never with eq. (2)'s signs and dt >= 0, but cheap to get right
        np.maximum(out, 0.0, out=out)
    np.minimum(out, 1.0, out=out)
    if looked_row is not None:
        out[looked_row] = min(max(theta[looked_row] + m_hab_per_s * dt_s, 0.0), 1.0)
    return out
