"""Online HMM decoding: one frame at a time, O(S^2) per frame, for one person or many.

002 §3.1.4 Algorithm 1 re-runs Viterbi over a person's whole history at every frame, which
costs O(T) per frame and O(T^2) per session. The state that re-run reports is the last state of
the best path, ``argmax_j delta_T(j)``, and the max-product vector ``delta`` obeys the
recursion

    delta_1(j) = log pi_j + log B_j(o_1)
    delta_t(j) = max_i (delta_{t-1}(i) + log A_ij) + log B_j(o_t)

so carrying ``delta`` forward gives exactly the same current state in O(S^2) per frame. The
filtered posterior ``P(state_t | o_1..t)`` follows the normalised forward recursion alongside.

A frame without an observation (``None``: the person was not detected) applies the transition
only, so the belief decays towards the chain's stationary behaviour instead of freezing; an
observation that is impossible in every state is handled the same way and counted
(:attr:`OnlineDecoder.n_dropped`), since a real-time loop must not crash on one bad frame.

hmmlearn has no streaming decoder, hence this module. Two-state models (002's engagement HMM)
take a scalar fast path; any other size uses numpy. :class:`BatchDecoder` advances many people
at once with whole-array operations.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError

__all__ = ["BatchDecoded", "BatchDecoder", "Decoded", "OnlineDecoder"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_IMPOSSIBLE = 1e-300
"""A forward normaliser at or below this means the observation had probability 0."""


class Decoded(NamedTuple):
    """What one online step reports.

    Attributes
    ----------
    state
        The current Viterbi state: the last state of the most likely path so far.
    posterior
        The filtered distribution ``P(state_t | o_1..t)``, one probability per state.
    """

    state: int
    posterior: tuple[float, ...]


class BatchDecoded(NamedTuple):
    """What one batched step reports (views of the decoder's buffers, valid until its next step).

    Attributes
    ----------
    states
        Current Viterbi state per person, shape ``(N,)``.
    posterior
        Filtered posteriors, shape ``(N, S)``.
    """

    states: IntArray
    posterior: FloatArray


def _log(x: FloatArray) -> FloatArray:
    with np.errstate(divide="ignore"):
        return np.log(x)


class OnlineDecoder:
    """Per-frame forward filter and Viterbi decoder for one sequence.

    Build it with :meth:`regard.engagement.hmm.DiscreteHMM.online`.

    Parameters
    ----------
    pi, A, B
        The model (validated by :class:`~regard.engagement.hmm.DiscreteHMM`): shapes ``(S,)``,
        ``(S, S)``, ``(S, M)``.
    """

    __slots__ = (
        "_A",
        "_B",
        "_d",
        "_delta",
        "_first",
        "_log_A",
        "_log_B",
        "_log_pi",
        "_p",
        "_pi",
        "_posterior",
        "_state",
        "_table",
        "_two",
        "n_dropped",
        "n_missing",
        "n_steps",
    )

    def __init__(self, pi: FloatArray, A: FloatArray, B: FloatArray) -> None:
        self._set_model(pi, A, B)
        self.reset()

    # ------------------------------------------------------------------ public

    @property
    def n_states(self) -> int:
        """Number of hidden states ``S``."""
        return int(self._A.shape[0])

    @property
    def n_symbols(self) -> int:
        """Number of symbols ``M``."""
        return int(self._B.shape[1])

    @property
    def state(self) -> int | None:
        """The current Viterbi state, ``None`` before the first step."""
        return self._state

    @property
    def posterior(self) -> tuple[float, ...]:
        """The filtered posterior; the initial distribution before the first step."""
        if self._two:
            return (1.0 - self._p, self._p)
        return self._posterior

    def reset(self) -> None:
        """Forget everything: the next step is the first of a new sequence."""
        self._first = True
        self._state: int | None = None
        self._p = float(self._pi[1]) if self._two else 0.0
        self._d = (0.0, 0.0)
        self._posterior: tuple[float, ...] = tuple(float(v) for v in self._pi)
        self._delta = np.zeros(self.n_states)
        self.n_steps = 0
        self.n_missing = 0
        self.n_dropped = 0

    def set_model(self, pi: FloatArray, A: FloatArray, B: FloatArray) -> None:
        """Swap in re-estimated matrices, keeping the current belief (after Baum-Welch)."""
        if np.shape(A) != self._A.shape or np.shape(B) != self._B.shape:
            raise ConfigError(
                f"set_model needs matrices of the same shapes {self._A.shape}, {self._B.shape}; "
                f"got {np.shape(A)}, {np.shape(B)}"
            )
        self._set_model(pi, A, B)

    def step(self, symbol: int | None) -> Decoded:
        """Advance one frame.

        Parameters
        ----------
        symbol
            The observation of this frame, ``0 .. M-1``, or ``None`` when there was none. A
            symbol out of range, or one impossible in every state, is dropped (counted in
            :attr:`n_dropped`) and the frame treated as one without observation.

        Returns
        -------
        Decoded
            The current Viterbi state and the filtered posterior.
        """
        self.n_steps += 1
        if symbol is None:
            self.n_missing += 1
            k = self.n_symbols
        elif 0 <= symbol < self.n_symbols:
            k = symbol
        else:
            self.n_dropped += 1
            k = self.n_symbols
        if self._two and not self._first:
            return self._step_two(k)
        return self._step_general(k)

    # ------------------------------------------------------------------ internals

    def _set_model(self, pi: FloatArray, A: FloatArray, B: FloatArray) -> None:
        self._pi = np.asarray(pi, dtype=np.float64)
        self._A = np.asarray(A, dtype=np.float64)
        # A last column of ones is the emission of "no observation".
        self._B = np.asarray(B, dtype=np.float64)
        B1 = np.concatenate([self._B, np.ones((self._B.shape[0], 1))], axis=1)
        self._log_pi = _log(self._pi)
        self._log_A = _log(self._A)
        self._log_B = _log(B1)
        self._two = self._A.shape[0] == 2
        self._table: list[tuple[float, ...]] = []
        if self._two:
            (a00, a01), (a10, a11) = self._A.tolist()
            la = self._log_A.tolist()
            for k in range(B1.shape[1]):
                b0, b1 = float(B1[0, k]), float(B1[1, k])
                lb0, lb1 = float(self._log_B[0, k]), float(self._log_B[1, k])
                # p' = (c1 + c2 p) / (c3 + c4 p) with p = P(state 1), then the max-product terms.
                c1, c2 = b1 * a01, b1 * (a11 - a01)
                c3, c4 = c1 + b0 * a00, c2 + b0 * (a10 - a00)
                self._table.append(
                    (c1, c2, c3, c4, la[0][0] + lb0, la[1][0] + lb0, la[0][1] + lb1,
                     la[1][1] + lb1)
                )

    def _step_two(self, k: int) -> Decoded:
        c1, c2, c3, c4, l00, l10, l01, l11 = self._table[k]
        p = self._p
        den = c3 + c4 * p
        d0, d1 = self._d
        e0 = max(d0 + l00, d1 + l10)
        e1 = max(d0 + l01, d1 + l11)
        if den <= _IMPOSSIBLE or e0 == e1 == -math.inf:
            self.n_dropped += 1
            return self._step_two(self.n_symbols)
        p = (c1 + c2 * p) / den
        # Clip rounding excursions; the recursion itself stays in [0, 1].
        p = 0.0 if p < 0.0 else 1.0 if p > 1.0 else p
        if e1 > e0:
            state = 1
            self._d = (e0 - e1, 0.0)
        else:
            state = 0
            self._d = (0.0, e1 - e0)
        self._p = p
        self._state = state
        return Decoded(state, (1.0 - p, p))

    def _step_general(self, k: int) -> Decoded:
        emission = self._B[:, k] if k < self.n_symbols else 1.0
        log_emission = self._log_B[:, k]
        if self._first:
            prior = self._pi
            delta = self._log_pi + log_emission
        else:
            prior = np.asarray(self._posterior) @ self._A
            delta = (self._delta[:, None] + self._log_A).max(axis=0) + log_emission
        alpha = prior * emission
        total = float(alpha.sum())
        if total <= _IMPOSSIBLE or not np.isfinite(delta).any():
            self.n_dropped += 1
            return self._step_general(self.n_symbols)
        state = int(np.argmax(delta))
        self._delta = delta - delta[state]
        posterior = tuple((alpha / total).tolist())
        self._posterior = posterior
        if self._two:
            self._p = posterior[1]
            self._d = (float(self._delta[0]), float(self._delta[1]))
        self._first = False
        self._state = state
        return Decoded(state, posterior)


class BatchDecoder:
    """``N`` online decoders sharing one model, advanced together (one row per person).

    Build it with :meth:`regard.engagement.hmm.DiscreteHMM.batch`. Each row follows exactly the
    recursions of :class:`OnlineDecoder`; :meth:`reset` restarts chosen rows (a new person
    taking a free slot).

    Parameters
    ----------
    pi, A, B
        The model: shapes ``(S,)``, ``(S, S)``, ``(S, M)``.
    n
        Number of rows (people), >= 1.
    """

    def __init__(self, pi: FloatArray, A: FloatArray, B: FloatArray, n: int) -> None:
        if n < 1:
            raise ConfigError(f"a batch needs n >= 1 rows, got {n}")
        self.n = int(n)
        pi = np.asarray(pi, dtype=np.float64)
        A = np.asarray(A, dtype=np.float64)
        B = np.asarray(B, dtype=np.float64)
        S, M = B.shape
        self.n_states = int(S)
        self.n_symbols = int(M)
        B1 = np.concatenate([B, np.ones((S, 1)), np.ones((S, 1))], axis=1)  # missing, dropped
        # Symbol + 2 -> table row: -1 (missing) -> row M; anything out of range -> row M + 1.
        lut = np.concatenate([[M + 1, M], np.arange(M), [M + 1]]).astype(np.intp)
        self._lut = lut
        # M_k[i, j] = A[i, j] B[j, k]: the forward and max-product kernels of symbol k.
        kernel = A[None, :, :] * B1.T[:, None, :]
        self._kernel = kernel
        self._log_kernel = _log(kernel)
        self._first_alpha = pi[None, :] * B1.T  # (M + 2, S)
        self._first_delta = _log(pi)[None, :] + _log(B1.T)
        self._can_fail = bool(np.any(A == 0.0) or np.any(B.max(axis=0) == 0.0))
        self._two = S == 2
        if self._two:
            (a00, a01), (a10, a11) = A.tolist()
            b0, b1 = B1[0], B1[1]
            la = _log(A)
            c1 = b1 * a01
            c2 = b1 * (a11 - a01)
            self._table2 = np.stack(
                [c1, c2, c1 + b0 * a00, c2 + b0 * (a10 - a00),
                 la[0, 0] + _log(b0), la[1, 0] + _log(b0), la[0, 1] + _log(b1),
                 la[1, 1] + _log(b1)],
                axis=1,
            )  # (M + 2, 8)
        self._posterior = np.empty((self.n, S))
        self._delta = np.zeros((self.n, S))
        self._states = np.zeros(self.n, dtype=np.int64)
        self._fresh = np.ones(self.n, dtype=bool)
        self._any_fresh = True
        self._steps = 0
        self.n_dropped = 0
        self._posterior[:] = pi

    @property
    def states(self) -> IntArray:
        """Current Viterbi state per row (0 for rows not stepped yet)."""
        return self._states

    @property
    def posterior(self) -> FloatArray:
        """Current filtered posteriors, shape ``(N, S)``."""
        return self._posterior

    def reset(self, rows: npt.ArrayLike | None = None) -> None:
        """Restart ``rows`` (all when ``None``): their next step is the first of a sequence."""
        index = slice(None) if rows is None else np.asarray(rows, dtype=np.intp)
        self._fresh[index] = True
        self._any_fresh = True
        self._states[index] = 0
        self._delta[index] = 0.0

    def step(self, symbols: npt.ArrayLike) -> BatchDecoded:
        """Advance every row one frame.

        Parameters
        ----------
        symbols
            One symbol per row, shape ``(N,)``: ``0 .. M-1``, or ``-1`` for a row without an
            observation this frame. Anything else is dropped and counted in :attr:`n_dropped`.

        Returns
        -------
        BatchDecoded
            Views of the current states and posteriors (overwritten by the next step).
        """
        rows = self._lut.take(np.add(symbols, 2), mode="clip")
        if rows.shape != (self.n,):
            raise ConfigError(f"step needs one symbol per row, shape ({self.n},), got {rows.shape}")
        self.n_dropped += int(np.count_nonzero(rows > self.n_symbols))
        if self._two:
            self._step_two(rows)
        else:
            self._step_general(rows)
        if self._any_fresh:
            self._start(rows)
        self._steps += 1
        if self._steps % 64 == 0:  # keep delta near 0 for precision; argmax is unchanged
            self._delta -= self._delta.max(axis=1, keepdims=True)
        return BatchDecoded(self._states, self._posterior)

    def _step_two(self, rows: npt.NDArray[np.intp]) -> None:
        g = self._table2.take(rows, axis=0)
        post = self._posterior
        p = post[:, 1]
        d = self._delta
        d0 = d[:, 0]
        d1 = d[:, 1]
        num = g[:, 1] * p
        num += g[:, 0]
        den = g[:, 3] * p
        den += g[:, 2]
        e0 = np.maximum(d0 + g[:, 4], d1 + g[:, 5])
        e1 = np.maximum(d0 + g[:, 6], d1 + g[:, 7])
        if self._can_fail:
            bad = (den <= _IMPOSSIBLE) | ((e0 == -np.inf) & (e1 == -np.inf))
            if self._any_fresh:
                bad &= ~self._fresh
            if bad.any():
                self._redo_as_missing(rows, bad, num, den, e0, e1)
        np.divide(num, den, out=p)
        np.subtract(1.0, p, out=post[:, 0])
        np.greater(e1, e0, out=self._states, casting="unsafe")
        d[:, 0] = e0
        d[:, 1] = e1

    def _redo_as_missing(
        self,
        rows: npt.NDArray[np.intp],
        bad: npt.NDArray[np.bool_],
        num: FloatArray,
        den: FloatArray,
        e0: FloatArray,
        e1: FloatArray,
    ) -> None:
        self.n_dropped += int(bad.sum())
        g = self._table2[self.n_symbols + 1]
        p = self._posterior[bad, 1]
        d0 = self._delta[bad, 0]
        d1 = self._delta[bad, 1]
        num[bad] = g[0] + g[1] * p
        den[bad] = g[2] + g[3] * p
        e0[bad] = np.maximum(d0 + g[4], d1 + g[5])
        e1[bad] = np.maximum(d0 + g[6], d1 + g[7])
        rows[bad] = self.n_symbols + 1

    def _step_general(self, rows: npt.NDArray[np.intp]) -> None:
        kernel = self._kernel[rows]  # (N, S, S)
        alpha = np.einsum("ni,nij->nj", self._posterior, kernel)
        delta = (self._delta[:, :, None] + self._log_kernel[rows]).max(axis=1)
        if self._can_fail:
            bad = (alpha.sum(axis=1) <= _IMPOSSIBLE) | ~np.isfinite(delta).any(axis=1)
            if self._any_fresh:
                bad &= ~self._fresh
            if bad.any():
                self.n_dropped += int(bad.sum())
                rows[bad] = self.n_symbols + 1
                missing = self._kernel[self.n_symbols + 1]
                alpha[bad] = self._posterior[bad] @ missing
                delta[bad] = (self._delta[bad][:, :, None] + _log(missing)[None]).max(axis=1)
        alpha /= alpha.sum(axis=1, keepdims=True)
        self._posterior[:] = alpha
        self._delta[:] = delta
        self._states[:] = delta.argmax(axis=1)

    def _start(self, rows: npt.NDArray[np.intp]) -> None:
        """Overwrite fresh rows with the first-step recursion (from pi, no transition)."""
        fresh = np.flatnonzero(self._fresh)
        k = rows[fresh]
        alpha = self._first_alpha[k]
        delta = self._first_delta[k]
        total = alpha.sum(axis=1)
        bad = (total <= _IMPOSSIBLE) | ~np.isfinite(delta).any(axis=1)
        if bad.any():
            self.n_dropped += int(bad.sum())
            alpha[bad] = self._first_alpha[self.n_symbols + 1]
            delta[bad] = self._first_delta[self.n_symbols + 1]
            total = alpha.sum(axis=1)
        self._posterior[fresh] = alpha / total[:, None]
        self._delta[fresh] = delta
        self._states[fresh] = delta.argmax(axis=1)
        self._fresh[:] = False
        self._any_fresh = False
