"""A snapshot ensemble of a DQN run: the greedy action of the Q-values averaged over snapshots.

Why: the greedy policy of one goal-conditioned DQN moves from update to update. On 48
selection people its mean time-in-band swings by up to 0.11 between evaluations 2,500 steps
apart, because many of the 81 actions have Q-values within the noise of each other (one 3-s
DGEI score is a noisy reading) and the argmax flips between them. Picking the best evaluation
(``best_policy.npz``) then picks a lucky draw as much as a good network. Averaging the
Q-values of the snapshots taken over the second half of the run keeps what they agree on and
cancels what they do not: an ensemble over training time, as in Averaged-DQN (Anschel et al.,
ICML 2017, which averages the last K Q-networks in the target) and snapshot ensembles (Huang et
al., ICLR 2017), here at acting time. Averaging the weights instead (stochastic weight
averaging) gives one network, but it was less steady in the runs measured
(``src/regard/data/policies/README.md``); :meth:`QEnsemblePolicy.averaged` gives it for what
needs one network (fine-tuning).

SB3 keeps no snapshot ensemble, so this is a NumPy policy like
:class:`~regard.behavior.modulation.dqn_policy.DQNPolicy`: the members' weights are stacked per
layer and one batched matrix product per layer evaluates them all.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from regard.behavior.modulation.dqn_policy import (
    OBSERVATION_KEYS,
    DQNPolicy,
    check_network_meta,
    extra_meta,
    write_network_file,
)
from regard.behavior.modulation.policy import Observation
from regard.errors import ConfigError

__all__ = ["QEnsemblePolicy"]

F64 = npt.NDArray[np.float64]


class QEnsemblePolicy:
    """Greedy actions from the mean Q-values of several networks of one architecture.

    Parameters
    ----------
    members
        The snapshots (at least one), all with the same layer shapes and observation mode.
    meta
        Anything else to keep in the file (training configuration, the members' steps).
    """

    kind: ClassVar[str] = "dqn-ensemble"

    def __init__(self, members: Sequence[DQNPolicy], meta: Mapping[str, Any] | None = None) -> None:
        if not members:
            raise ConfigError("a Q-ensemble needs at least one member")
        first = members[0]
        shapes = [w.shape for w, _ in first.layers]
        for i, member in enumerate(members):
            if member.observation_mode != first.observation_mode:
                raise ConfigError(
                    f"ensemble member {i} was trained on the {member.observation_mode!r} "
                    f"observation, member 0 on {first.observation_mode!r}"
                )
            if [w.shape for w, _ in member.layers] != shapes:
                raise ConfigError(
                    f"ensemble member {i} has layers {[w.shape for w, _ in member.layers]}, "
                    f"member 0 {shapes}"
                )
        self.observation_mode = first.observation_mode
        self.meta = dict(meta or {})
        self.size = len(members)
        """Number of members."""
        self.weights = [np.stack([m.layers[i][0] for m in members]) for i in range(len(shapes))]
        """Per layer, the members' weights stacked: (K, out, in)."""
        self.biases = [np.stack([m.layers[i][1] for m in members]) for i in range(len(shapes))]
        """Per layer, the members' biases stacked: (K, out)."""
        # Acting evaluates all members in one product per layer: the first layers side by side
        # as one (K * out, in) matrix, the middle ones batched, and the mean over members of
        # the last (linear) layer folded into one (81, K * in) matrix scaled by 1/K.
        k = self.size
        self._first = (
            self.weights[0].reshape(-1, self.weights[0].shape[2]),
            self.biases[0].ravel(),
        )
        self._middle = [
            (w, b[:, :, None]) for w, b in zip(self.weights[1:-1], self.biases[1:-1], strict=True)
        ]
        last_w = self.weights[-1]
        self._last = (
            np.concatenate(list(last_w), axis=1) / k,
            self.biases[-1].mean(axis=0),
        )

    def q_values(self, observation: Observation) -> F64:
        """Mean over the members of Q(s, g, a) for the 81 actions, shape (81,)."""
        x = np.concatenate(
            [np.asarray(observation[k], dtype=np.float64).ravel() for k in OBSERVATION_KEYS]
        )
        if len(self.weights) == 1:  # linear members: the last layer is the first
            return np.asarray(self._last[0] @ np.tile(x, self.size) + self._last[1])
        w0, b0 = self._first
        h = w0 @ x + b0
        np.maximum(h, 0.0, out=h)
        if self._middle:
            stacked = h.reshape(self.size, -1, 1)
            for w, b in self._middle:
                stacked = np.matmul(w, stacked) + b
                np.maximum(stacked, 0.0, out=stacked)
            h = stacked.ravel()
        w_last, b_last = self._last
        return np.asarray(w_last @ h + b_last, dtype=np.float64)

    def act(self, observation: Observation) -> int:
        """The greedy action of the mean Q-values."""
        return int(np.argmax(self.q_values(observation)))

    def reset(self) -> None:
        """Stateless: nothing to forget."""

    def members(self) -> list[DQNPolicy]:
        """The member networks."""
        return [
            DQNPolicy(
                [(w[k], b[k]) for w, b in zip(self.weights, self.biases, strict=True)],
                self.observation_mode,
            )
            for k in range(self.size)
        ]

    def averaged(self) -> DQNPolicy:
        """One network with the members' mean weights (stochastic weight averaging), for
        what needs a single network, such as fine-tuning it on one person. Its meta keeps the
        ensemble's, less the ensemble's own evaluation.

        An ensemble pooled from several training runs (``member_seeds`` in its meta, more
        than one seed) averages the members of its first run only: the snapshots of one run
        lie along one path of weights, where their mean is a network of that path, but two
        runs from other initial weights find other solutions (hidden units in any order), and
        the mean of those is no network of either."""
        seeds = self.meta.get("member_seeds")
        chosen = np.arange(self.size)
        if isinstance(seeds, list) and len(seeds) == self.size and len(set(seeds)) > 1:
            chosen = np.flatnonzero(np.asarray(seeds) == seeds[0])
        return DQNPolicy(
            [
                (w[chosen].mean(axis=0), b[chosen].mean(axis=0))
                for w, b in zip(self.weights, self.biases, strict=True)
            ],
            self.observation_mode,
            {
                **{k: v for k, v in self.meta.items() if k != "eval_time_in_band"},
                "averaged_from": len(chosen),
            },
        )

    def save(self, path: str | Path) -> Path:
        """Write the stacked networks to a policy file."""
        layers = list(zip(self.weights, self.biases, strict=True))
        return write_network_file(
            path, self.kind, self.observation_mode, layers, self.meta, n_members=self.size
        )

    @classmethod
    def from_file_content(
        cls, meta: dict[str, Any], arrays: dict[str, npt.NDArray[Any]]
    ) -> QEnsemblePolicy:
        """Rebuild from a policy file's content."""
        n_layers, n_members = int(meta["n_layers"]), int(meta["n_members"])
        for i in range(n_layers):
            w, b = arrays[f"w{i}"], arrays[f"b{i}"]
            if w.ndim != 3 or b.ndim != 2 or w.shape[0] != n_members or b.shape[0] != n_members:
                raise ConfigError(
                    f"layer {i}: weights {w.shape} and biases {b.shape} do not stack "
                    f"{n_members} members"
                )
        check_network_meta(meta)
        mode = str(meta["observation_mode"])
        members = [
            DQNPolicy([(arrays[f"w{i}"][k], arrays[f"b{i}"][k]) for i in range(n_layers)], mode)
            for k in range(n_members)
        ]
        return cls(members, extra_meta(meta, "n_members"))
