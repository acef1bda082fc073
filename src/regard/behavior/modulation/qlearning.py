"""Separate tabular Q-learning per goal: the prior work [11] that 000 improves on.

000 §II-B: "separate Q-learning algorithms were required for different operational modes".
Here each goal has its own table over (state, action), updated only with that goal's
transitions; the state is the engagement category of 000 §III-B-1 by default (``n_bins = 3``
equal-width score bins would be the alternative; the category bands are used when
``state = "category"``). One-step Q-learning with epsilon-greedy exploration::

    Q_g(s, a) += lr * (r + gamma * max_a' Q_g(s', a') - Q_g(s, a))
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from regard.behavior.modulation.actions import KEEP, N_ACTIONS
from regard.behavior.modulation.goals import Goal, GoalBands
from regard.behavior.modulation.policy import Observation, write_policy_file
from regard.config import to_mapping
from regard.errors import ConfigError

__all__ = ["QLearningConfig", "QTablePolicy", "train_qlearning"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class QLearningConfig:
    """Hyperparameters of per-goal tabular Q-learning ([11]'s setting, values unstated there)."""

    learning_rate: float = 0.1
    """Step size of the tabular update, 0-1."""
    gamma: float = 0.9
    """Discount factor, 0-1 (same as the DQN's default)."""
    epsilon_start: float = 1.0
    """Initial exploration rate, 0-1."""
    epsilon_end: float = 0.05
    """Final exploration rate, 0-1."""
    exploration_fraction: float = 0.5
    """Fraction of the steps over which epsilon decays linearly, 0-1."""
    n_bins: int = 3
    """Number of score bins per goal; 3 uses the category bands (000 §III-B-1's state)."""

    def __post_init__(self) -> None:
        for name in (
            "learning_rate",
            "gamma",
            "epsilon_start",
            "epsilon_end",
            "exploration_fraction",
        ):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"QLearningConfig.{name}={value} is outside 0..1")
        if not 1 <= self.n_bins <= 100:
            raise ConfigError(f"QLearningConfig.n_bins={self.n_bins} is outside 1..100")


class QTablePolicy:
    """Greedy actions from one Q-table per goal, shape (3 goals, n_states, 81).

    Unvisited entries are 0 and ties go to :data:`~regard.behavior.modulation.actions.KEEP`
    first, so an untrained table keeps the levels.
    """

    kind: ClassVar[str] = "qtable"

    def __init__(self, table: npt.ArrayLike, bands: GoalBands | None = None) -> None:
        self.table = np.array(table, dtype=np.float64)
        if self.table.ndim != 3 or self.table.shape[0] != len(Goal) or self.table.shape[2] != 81:
            raise ConfigError(
                f"a Q-table must have shape (3, n_states, 81), got {self.table.shape}"
            )
        self.bands = GoalBands() if bands is None else bands
        self.n_states = self.table.shape[1]
        # Ties resolved in this order: keep first, then the others.
        self._order = np.r_[KEEP, np.delete(np.arange(N_ACTIONS), KEEP)]

    def state(self, observation: Observation) -> int:
        """The table row of the current score: its category, or its equal-width bin."""
        score = float(observation["achieved_goal"][len(Goal) + 1]) * 100.0
        if self.n_states == len(Goal):
            return int(self.bands.category(score))
        return min(int(score / 100.0 * self.n_states), self.n_states - 1)

    @staticmethod
    def goal(observation: Observation) -> int:
        """The goal index from the desired goal's one-hot."""
        return int(np.argmax(observation["desired_goal"][: len(Goal)]))

    def greedy(self, goal: int, state: int) -> int:
        """``argmax_a Q_goal(state, a)``, ties to KEEP first."""
        row = self.table[goal, state, self._order]
        return int(self._order[int(np.argmax(row))])

    def act(self, observation: Observation) -> int:
        """The greedy action of the goal's own table."""
        return self.greedy(self.goal(observation), self.state(observation))

    def reset(self) -> None:
        """Stateless: nothing to forget."""

    def save(self, path: str | Path) -> Path:
        """Write the tables to a policy file."""
        return write_policy_file(
            path, {"kind": self.kind, "bands": to_mapping(self.bands)}, {"table": self.table}
        )

    @classmethod
    def from_file_content(
        cls, meta: dict[str, Any], arrays: dict[str, npt.NDArray[Any]]
    ) -> QTablePolicy:
        """Rebuild from a policy file's content."""
        bands = meta.get("bands", {})
        return cls(
            arrays["table"],
            GoalBands(**{k: tuple(v) for k, v in bands.items()}),
        )


def train_qlearning(
    env: gym.Env[Any, Any],
    steps: int,
    *,
    config: QLearningConfig | None = None,
    seed: int = 0,
    callback: Callable[[int, QTablePolicy], None] | None = None,
) -> QTablePolicy:
    """Train per-goal Q-tables on ``env`` (a :class:`GazeModulationEnv`, possibly wrapped).

    Parameters
    ----------
    env
        The environment; episodes end when it truncates or terminates.
    steps
        Environment steps in total.
    config
        Hyperparameters; defaults when ``None``.
    seed
        Seeds the exploration generator and the first reset.
    callback
        Called as ``callback(step, policy)`` after every step (progress, evaluation).
    """
    config = QLearningConfig() if config is None else config
    if steps < 0:
        raise ConfigError(f"steps must be >= 0, got {steps}")
    bands = getattr(env.unwrapped, "bands", GoalBands())
    policy = QTablePolicy(np.zeros((len(Goal), config.n_bins, N_ACTIONS)), bands)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    decay_steps = max(1, int(config.exploration_fraction * steps))
    for step in range(steps):
        fraction = min(1.0, step / decay_steps)
        epsilon = config.epsilon_start + fraction * (config.epsilon_end - config.epsilon_start)
        goal, state = policy.goal(obs), policy.state(obs)
        if rng.random() < epsilon:
            action = int(rng.integers(N_ACTIONS))
        else:
            action = policy.greedy(goal, state)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        next_state = policy.state(next_obs)
        target = float(reward)
        if not terminated:
            target += config.gamma * float(policy.table[goal, next_state].max())
        policy.table[goal, state, action] += config.learning_rate * (
            target - policy.table[goal, state, action]
        )
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
        if callback is not None:
            callback(step + 1, policy)
    return policy
