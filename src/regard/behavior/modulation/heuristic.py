"""A rule-based controller: raise the behaviour intensity below the band, lower it above.

000 §V leaves the comparison with "rule-based heuristics" / "heuristic finite state machine
baselines" to future work; regard runs it through the same evaluation. The rule reads the
current score and the goal from the observation's goal vectors (present in both observation
modes), so it needs no training:

- score below ``G* - deadband * (t_max - t_min) / 2``: apply the ``up`` delta;
- score above ``G* + deadband * (t_max - t_min) / 2``: apply the ``down`` delta;
- otherwise keep every level.

``deadband = 1`` keeps whenever the score is in the band; smaller values steer towards the
midpoint G* (eq. (2)). Which dimensions move is configurable; ``bench/gcrl.py`` tunes both on the
training population.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from regard.behavior.modulation.actions import KEEP, delta_to_action
from regard.behavior.modulation.goals import Goal, GoalBands
from regard.behavior.modulation.policy import Observation, write_policy_file
from regard.config import from_mapping, to_mapping
from regard.errors import ConfigError

__all__ = ["HeuristicConfig", "HeuristicPolicy"]


@dataclass(frozen=True)
class HeuristicConfig:
    """The rules of :class:`HeuristicPolicy`."""

    up: tuple[int, int, int, int] = (1, 1, 1, 1)
    """Delta (head, navigation, gesture, volume) applied below the band, each -1/0/+1."""
    down: tuple[int, int, int, int] = (-1, -1, -1, -1)
    """Delta applied above the band, each -1/0/+1."""
    deadband: float = 1.0
    """Half-width of the keep zone around G*, as a fraction of the band's half-width, 0-1."""
    bands: GoalBands = field(default_factory=GoalBands)
    """The goal bands the rule steers into."""

    def __post_init__(self) -> None:
        delta_to_action(self.up)  # raises ConfigError naming the bad delta
        delta_to_action(self.down)
        if not 0.0 <= self.deadband <= 1.0:
            raise ConfigError(f"HeuristicConfig.deadband={self.deadband} is outside 0..1")


class HeuristicPolicy:
    """The rule-based controller (see the module docstring)."""

    kind: ClassVar[str] = "heuristic"

    def __init__(self, config: HeuristicConfig | None = None) -> None:
        self.config = HeuristicConfig() if config is None else config
        self._up = delta_to_action(self.config.up)
        self._down = delta_to_action(self.config.down)

    def act(self, observation: Observation) -> int:
        """Up below the keep zone, down above it, keep inside."""
        goal = Goal(int(np.argmax(observation["desired_goal"][: len(Goal)])))
        score = float(observation["achieved_goal"][len(Goal) + 1]) * 100.0
        t_min, t_max = self.config.bands.band(goal)
        centre = (t_min + t_max) / 2.0
        half = self.config.deadband * (t_max - t_min) / 2.0
        if score < centre - half:
            return self._up
        if score > centre + half:
            return self._down
        return KEEP

    def reset(self) -> None:
        """Stateless: nothing to forget."""

    def save(self, path: str | Path) -> Path:
        """Write the rules to a policy file."""
        return write_policy_file(path, {"kind": self.kind, "config": to_mapping(self.config)})

    @classmethod
    def from_file_content(
        cls, meta: dict[str, Any], arrays: dict[str, npt.NDArray[Any]]
    ) -> HeuristicPolicy:
        """Rebuild from a policy file's content."""
        return cls(from_mapping(HeuristicConfig, meta["config"], source="heuristic policy"))
