"""Uniformly random actions: 000 §IV-A's baseline mode ("autonomous life ... random and non
adaptive")."""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from regard.behavior.modulation.actions import N_ACTIONS
from regard.behavior.modulation.policy import Observation, write_policy_file

__all__ = ["RandomPolicy"]


class RandomPolicy:
    """Draws each action uniformly from the 81, from its own seeded generator.

    Parameters
    ----------
    seed
        Seed of the generator; :meth:`reset` restarts it so every session is reproducible.
    """

    kind: ClassVar[str] = "random"

    def __init__(self, seed: int = 0) -> None:
        self.seed = int(seed)
        self._rng = np.random.default_rng(self.seed)

    def act(self, observation: Observation) -> int:
        """A uniformly random action, whatever the observation."""
        return int(self._rng.integers(N_ACTIONS))

    def reset(self) -> None:
        """Restart the generator from the seed."""
        self._rng = np.random.default_rng(self.seed)

    def reseed(self, seed: int) -> None:
        """Use a new seed from now on (one per participant in the study protocols)."""
        self.seed = int(seed)
        self.reset()

    def save(self, path: str | Path) -> Path:
        """Write the seed to a policy file."""
        return write_policy_file(path, {"kind": self.kind, "seed": self.seed})

    @classmethod
    def from_file_content(
        cls, meta: dict[str, Any], arrays: dict[str, npt.NDArray[Any]]
    ) -> RandomPolicy:
        """Rebuild from :func:`regard.behavior.modulation.policy.read_policy_file`'s output."""
        return cls(seed=int(meta["seed"]))
