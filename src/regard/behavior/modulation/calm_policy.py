"""A calm decision rule around any Q-policy: hold a setting once the goal is reached.

000 reports that once the goal is reached the robot "predominantly maintains" its behaviours
(000 §IV, Figs. 4, 6, 8). A greedy Q-policy of eq. (4) does not: many of the 81 actions have
Q-values within the noise of each other (one 3-s DGEI 2.0 score is a noisy reading), so the
argmax moves the levels on most steps even with the score in band. :class:`CalmPolicy` puts
the decision rule of a careful operator around the greedy policy, without retraining it:

- **hold in band** (a longer decision interval once in band): while the score (the mean of the
  last ``smoothing`` scores since the levels last changed) lies in the goal's band, keep every
  level, or, with ``band_margin``, change only for an action whose Q-value beats "keep" by
  more than that (on the way to an extreme goal a reading in band comes long before the levels
  that hold it, and the greedy policy knows it);
- **hysteresis** (``patience``): once the score has been in band, leave the setting only after
  ``patience`` steps in a row out of band, so that one noisy reading does not move the robot;
- **dwell** (``wait``): after a change, keep the new levels ``wait`` steps before deciding again
  (the novelty response of a change fades over seconds), with ``wait_within`` only while the
  score is that close to the band (far from it, move on at once: the extremes want the
  fastest approach);
- **action persistence** (``margin``): change only when the greedy action's Q-value beats
  "keep" (the zero delta, :data:`~regard.behavior.modulation.actions.KEEP`) by more than
  ``margin`` (in the Q-network's units: eq. (4) points times the training's reward scale);
- **towards the extreme** (``towards_extreme``): at the low and high goals, the greedy action is
  the best-valued one among those that move no level away from that goal's extreme (on high
  none is lowered, on low none raised). Both extremes are best served by the extreme levels
  for nearly every simulated person (``bench/calm_bounds.py``: the maximal levels give high,
  the inactive ones low), while a Q-policy on people unlike those it trained on lowers one
  level while raising others on the way up (on selection people of the latent family, the
  shipped ensemble through its first rule ended its high minutes with the head at 1.7 of 2 and
  gestures at 8 of 10, where the rules tuned per goal reach 2 and 10).

Every rule keeps the levels or passes a greedy action through; none invents an action, so
the policy inside decides where to go and the rule only when (and, towards the extreme, only
which way). The wrapped policy and eq. (4)
stay as they are (``CalmPolicy.inner``, the plain greedy policy).

The score and the goal are read from the observation's goal vectors (present in every
observation mode, as :class:`~regard.behavior.modulation.heuristic.HeuristicPolicy` reads
them); whether the levels changed, from the levels in the ``"rich"`` and ``"history"``
observations (in the ``"paper"`` mode, from whether the chosen action was "keep").

Each goal may have a rule of its own (``per_goal``): on the way to an extreme goal the levels
must keep moving while a noisy reading in band comes and goes, where the medium goal is best
held. A change of goal within a session (Experiment 02's modes) starts the new goal's rule
afresh, as not yet reached.

File format: the inner policy's file (its kind and arrays) with a ``"calm"`` entry in its meta
holding ``{"config": CalmConfig, "per_goal": {"low": CalmConfig, ...}}``;
:func:`~regard.behavior.modulation.loading.load_policy` restores the wrapper from it, and a
reader without this module still gets the plain greedy policy.

No library provides this: SB3 and the Gymnasium wrappers act greedily or repeat actions for a
fixed number of frames (frame skip), which is not conditioned on the goal being reached.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np
import numpy.typing as npt

from regard.behavior.modulation.actions import KEEP, LEVEL_HIGH, N_ACTIONS, action_to_delta
from regard.behavior.modulation.goals import Goal, GoalBands, parse_goal
from regard.behavior.modulation.policy import Observation, Policy
from regard.config import from_mapping, to_mapping
from regard.errors import ConfigError

__all__ = ["CALM_META_KEY", "CalmConfig", "CalmPolicy", "QPolicy"]

CALM_META_KEY = "calm"
"""The policy-file meta entry that holds a :class:`CalmConfig`."""

_SCORE_INDEX = len(Goal) + 1
"""Where the current score / 100 sits in the achieved-goal vector (see ``reward``)."""
_LEVELS = slice(len(Goal), len(Goal) + 4)
"""Where the scaled levels sit in the ``"rich"`` and ``"history"`` observations."""
_DELTAS = np.array([action_to_delta(a) for a in range(N_ACTIONS)])
_TOWARDS: dict[Goal, npt.NDArray[np.bool_]] = {
    Goal.LOW: (_DELTAS <= 0).all(axis=1),
    Goal.HIGH: (_DELTAS >= 0).all(axis=1),
}
"""The actions that move no level away from each extreme goal's levels."""


class QPolicy(Policy, Protocol):
    """A policy that exposes its Q-values (DQN and snapshot ensemble)."""

    observation_mode: str

    def q_values(self, observation: Observation) -> npt.NDArray[np.float64]:
        """Q(s, g, a) for the 81 actions."""
        ...


@dataclass(frozen=True)
class CalmConfig:
    """The calm decision rule of :class:`CalmPolicy`. The defaults are the shipped policy's rule
    at the medium goal (hold in band, act on the first reading out of it, two steps kept after a
    change within 15 points of the band), chosen on population 0
    (``src/regard/data/policies/README.md``)."""

    hold_in_band: bool = True
    """Keep every level while the (smoothed) score lies in the goal's band."""
    smoothing: int = 1
    """Scores averaged for the in-band test (the last ones since the levels last changed, at
    most this many), >= 1; 1 is the current score."""
    patience: int = 1
    """Once in band: out-of-band steps in a row before the levels may change, >= 1 (1: act on
    the first reading out of band)."""
    wait: int = 2
    """Steps the levels are kept after a change before deciding again, >= 0."""
    wait_within: float | None = 15.0
    """Apply ``wait`` only while the score is at most this many points from the band (DGEI
    points, >= 0); ``None``: always."""
    margin: float = 0.0
    """Change only if ``max_a Q - Q(keep)`` exceeds this (Q units), >= 0."""
    band_margin: float | None = None
    """With ``hold_in_band``, in band: ``None`` keeps always; a number lets the greedy action
    through when ``max_a Q - Q(keep)`` exceeds it (Q units, >= ``margin``)."""
    bands: GoalBands = field(default_factory=GoalBands)
    """The goal bands (those the policy was trained and is evaluated with)."""
    towards_extreme: bool = False
    """At the low and high goals, take the best action among those that lower no level (high)
    or raise none (low); no effect at medium."""

    def __post_init__(self) -> None:
        if self.smoothing < 1:
            raise ConfigError(f"CalmConfig.smoothing must be >= 1, got {self.smoothing}")
        if self.patience < 1:
            raise ConfigError(f"CalmConfig.patience must be >= 1, got {self.patience}")
        if self.wait < 0:
            raise ConfigError(f"CalmConfig.wait must be >= 0, got {self.wait}")
        if self.wait_within is not None and not (
            np.isfinite(self.wait_within) and self.wait_within >= 0.0
        ):
            raise ConfigError(
                f"CalmConfig.wait_within must be finite and >= 0, got {self.wait_within}"
            )
        if not (np.isfinite(self.margin) and self.margin >= 0.0):
            raise ConfigError(f"CalmConfig.margin must be finite and >= 0, got {self.margin}")
        if self.band_margin is not None and not (
            np.isfinite(self.band_margin) and self.band_margin >= self.margin
        ):
            raise ConfigError(
                f"CalmConfig.band_margin must be finite and >= margin ({self.margin}), got "
                f"{self.band_margin}"
            )

    @classmethod
    def plain(cls) -> CalmConfig:
        """The rule that changes nothing: the greedy policy inside, unchanged."""
        return cls(hold_in_band=False, smoothing=1, patience=1, wait=0, margin=0.0)


class CalmPolicy:
    """A Q-policy acting through the calm decision rule of :class:`CalmConfig`.

    Parameters
    ----------
    inner
        The greedy Q-policy (a :class:`~regard.behavior.modulation.dqn_policy.DQNPolicy` or a
        :class:`~regard.behavior.modulation.ensemble.QEnsemblePolicy`).
    config
        The rule (default :class:`CalmConfig`'s defaults).
    per_goal
        Rules that replace ``config`` for their goal.
    """

    kind: ClassVar[str] = "calm"
    """Not written as the file's kind: the file keeps the inner policy's kind (module doc)."""

    def __init__(
        self,
        inner: QPolicy,
        config: CalmConfig | None = None,
        *,
        per_goal: Mapping[Goal | str | int, CalmConfig] | None = None,
    ) -> None:
        if isinstance(inner, CalmPolicy):
            raise ConfigError("a CalmPolicy wraps a Q-policy, not another CalmPolicy")
        if not callable(getattr(inner, "q_values", None)):
            raise ConfigError(
                f"a CalmPolicy needs a policy with Q-values, not {type(inner).__name__}"
            )
        self.inner = inner
        self.config = config or CalmConfig()
        self.per_goal: dict[Goal, CalmConfig] = {
            parse_goal(goal): rule for goal, rule in (per_goal or {}).items()
        }
        """Rules that replace ``config`` for their goal."""
        self._rules = {goal: self.per_goal.get(goal, self.config) for goal in Goal}
        self.observation_mode = inner.observation_mode
        self.meta: dict[str, Any] = dict(getattr(inner, "meta", {}))
        self._scores: deque[float] = deque(
            maxlen=max(rule.smoothing for rule in self._rules.values())
        )
        self._levels: tuple[float, ...] | None = None
        self._since_change = 0
        self._goal: Goal | None = None
        self._reached = False
        self._out = 0
        self.reset()

    def rule(self, goal: Goal | str | int) -> CalmConfig:
        """The rule applied at ``goal``."""
        return self._rules[parse_goal(goal)]

    def reset(self) -> None:
        """Start a session: no scores remembered, the goal not reached."""
        self.inner.reset()
        self._scores.clear()
        self._levels = None
        # The first decision is not delayed.
        self._since_change = max(rule.wait for rule in self._rules.values())
        self._goal = None
        self._reached = False
        self._out = 0

    def _note_levels(self, observation: Observation) -> None:
        """Whether the levels changed since the previous observation (rich/history modes)."""
        obs = np.asarray(observation["observation"], dtype=np.float64).ravel()
        if obs.size < _LEVELS.stop:
            return
        levels = tuple(float(v) for v in np.rint(obs[_LEVELS] * LEVEL_HIGH))
        if self._levels is not None and levels != self._levels:
            self._changed()
        self._levels = levels

    def _changed(self) -> None:
        self._scores.clear()
        self._since_change = 0
        self._reached = False
        self._out = 0

    def act(self, observation: Observation) -> int:
        """Keep the levels as the rule says, else the greedy action (module docstring)."""
        goal = Goal(int(np.argmax(np.asarray(observation["desired_goal"])[: len(Goal)])))
        if goal != self._goal:
            self._goal, self._reached, self._out = goal, False, 0
        cfg = self._rules[goal]
        # Rounded: the vector holds score / 100 in float32 (66 would read 66.0000026).
        score = round(100.0 * float(np.asarray(observation["achieved_goal"])[_SCORE_INDEX]), 3)
        self._note_levels(observation)
        self._scores.append(score)
        self._since_change += 1
        recent = list(self._scores)[-cfg.smoothing :]
        smoothed = float(np.mean(recent))
        t_min, t_max = cfg.bands.band(goal)
        distance = max(t_min - smoothed, smoothed - t_max, 0.0)
        action = self._decide(cfg, observation, distance, goal)
        if action != KEEP and self._levels is None:  # "paper" mode: no levels to compare
            self._changed()
        return action

    def _decide(
        self, cfg: CalmConfig, observation: Observation, distance: float, goal: Goal
    ) -> int:
        """The action under rule ``cfg``, ``distance`` points (smoothed score) from the band."""
        in_band = distance == 0.0
        margin = cfg.margin
        if in_band:
            self._reached = True
            self._out = 0
            if cfg.hold_in_band:
                if cfg.band_margin is None:
                    return KEEP
                margin = cfg.band_margin
        else:
            self._out += 1
        if self._since_change <= cfg.wait and (
            cfg.wait_within is None or distance <= cfg.wait_within
        ):
            return KEEP
        if cfg.hold_in_band and not in_band and self._reached and self._out < cfg.patience:
            return KEEP
        q = np.asarray(self.inner.q_values(observation), dtype=np.float64)
        if cfg.towards_extreme and goal in _TOWARDS:
            q = np.where(_TOWARDS[goal], q, -np.inf)
        best = int(np.argmax(q))
        if best == KEEP or q[best] - q[KEEP] <= margin:
            return KEEP
        return best

    def file_entry(self) -> dict[str, Any]:
        """The ``"calm"`` meta entry of this policy's file."""
        entry: dict[str, Any] = {"config": to_mapping(self.config)}
        if self.per_goal:
            entry["per_goal"] = {
                goal.name.lower(): to_mapping(rule) for goal, rule in self.per_goal.items()
            }
        return entry

    def save(self, path: str | Path) -> Path:
        """The inner policy's file with this rule in its meta."""
        inner_meta = getattr(self.inner, "meta", None)
        if not isinstance(inner_meta, dict):
            raise ConfigError(f"{type(self.inner).__name__} keeps no meta to store the rule in")
        before = dict(inner_meta)
        inner_meta[CALM_META_KEY] = self.file_entry()
        try:
            return self.inner.save(path)
        finally:
            inner_meta.clear()
            inner_meta.update(before)

    @classmethod
    def from_meta(cls, inner: QPolicy, entry: Mapping[str, Any]) -> CalmPolicy:
        """The wrapper of ``inner`` with the rule stored in a policy file's ``"calm"`` meta."""
        unknown = sorted(set(entry) - {"config", "per_goal"})
        if unknown or "config" not in entry:
            raise ConfigError(
                f"policy meta 'calm' needs 'config' (and optionally 'per_goal'), got "
                f"{sorted(entry)}"
            )
        config = from_mapping(CalmConfig, entry["config"], source="policy meta calm.config")
        per_goal = {
            goal: from_mapping(CalmConfig, rule, source=f"policy meta calm.per_goal.{goal}")
            for goal, rule in dict(entry.get("per_goal", {})).items()
        }
        return cls(inner, config, per_goal=per_goal)
