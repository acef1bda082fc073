"""Loading a policy by name or from its file: the one module that knows every concrete policy.

:mod:`regard.behavior.modulation.policy` holds the :class:`Policy` contract and the file format;
the policies import it, and this module imports them, so the contract never imports an
implementation (no import cycle). To add a kind of policy, register its loader in
:func:`_loaders` (see CONTRIBUTING.md).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy.typing as npt

from regard.behavior.modulation.calm_policy import CALM_META_KEY, CalmPolicy
from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.heuristic import HeuristicPolicy
from regard.behavior.modulation.policy import Policy, default_policy_path, read_policy_file
from regard.behavior.modulation.qlearning import QTablePolicy
from regard.behavior.modulation.random_policy import RandomPolicy
from regard.errors import ConfigError, DataFormatError

__all__ = ["BUILTIN_POLICIES", "load_policy"]

BUILTIN_POLICIES: tuple[str, ...] = ("default", "random", "heuristic")
"""Names :func:`load_policy` accepts besides a path."""

Loader = Callable[[dict[str, Any], dict[str, npt.NDArray[Any]]], Policy]


def _loaders() -> dict[str, Loader]:
    """The loader of each policy kind, by the ``kind`` string written in its files."""
    return {
        RandomPolicy.kind: RandomPolicy.from_file_content,
        HeuristicPolicy.kind: HeuristicPolicy.from_file_content,
        QTablePolicy.kind: QTablePolicy.from_file_content,
        DQNPolicy.kind: DQNPolicy.from_file_content,
        QEnsemblePolicy.kind: QEnsemblePolicy.from_file_content,
    }


def load_policy(name_or_path: str | Path, *, seed: int | None = None) -> Policy:
    """A policy by name or from a file.

    Parameters
    ----------
    name_or_path
        ``"default"`` (the shipped goal-conditioned DQN), ``"random"`` (000's autonomous-life
        baseline), ``"heuristic"`` (the rule-based controller with its default rules), or the
        path of a policy file. A file whose meta holds a ``"calm"`` rule comes back as a
        :class:`~regard.behavior.modulation.calm_policy.CalmPolicy` around its Q-policy.
    seed
        Seed of the random policy's generator (only used by ``"random"``).

    Raises
    ------
    DataFormatError
        If the file cannot be read or holds an unknown kind of policy.
    """
    if isinstance(name_or_path, str) and name_or_path == "random":
        return RandomPolicy(seed=0 if seed is None else seed)
    if isinstance(name_or_path, str) and name_or_path == "heuristic":
        return HeuristicPolicy()
    path = default_policy_path() if name_or_path == "default" else Path(name_or_path)
    meta, arrays = read_policy_file(path)
    loader = _loaders().get(str(meta["kind"]))
    if loader is None:
        raise DataFormatError(
            f"unknown policy kind {meta['kind']!r}; known: {', '.join(sorted(_loaders()))}",
            path=path,
        )
    calm = meta.pop(CALM_META_KEY, None)
    try:
        policy = loader(meta, arrays)
        if calm is None:
            return policy
        # A Q-policy saved through the calm decision rule: the rule travels in the meta.
        if not isinstance(calm, dict):
            raise ConfigError(f"'{CALM_META_KEY}' must be a table, got {calm!r}")
        return CalmPolicy.from_meta(policy, calm)  # type: ignore[arg-type]
    except (KeyError, ValueError, TypeError, ConfigError) as exc:
        raise DataFormatError(f"malformed {meta['kind']} policy: {exc}", path=path) from exc
