"""Choosing the calm decision rule per goal for a Q-policy, on selection people only.

For a trained Q-policy (a training run's snapshot ensemble), every rule of a small grid of
:class:`~regard.behavior.modulation.calm_policy.CalmConfig` (:func:`rule_grid`: the plain greedy
policy; hold in band always or unless the greedy action beats "keep" by a band margin of 0.1,
0.2 or 0.4; patience 1 or 2; wait 0, 1 or 2 steps, always or only within 15 points of the
band; optionally each of those again moving only towards the extreme at low and high) plays
the same ``episodes`` one-minute episodes per goal (the figure-3b protocol: random start
levels, the first 20 s not scored) on the selection people the caller gives (for the shipped
policy: population 0's participants 10000.., the 50/50 mixture of the response and
latent families, never the held-out population the policy is reported on). Of the
``len(grid) ** 3`` combinations of one rule per goal, the one with the best mean time in band
whose change rates, pooled over the goals, meet the calm aims (at most ``change_aim`` of all
steps change the levels, at most ``settled_aim`` of the steps taken once the score has been in
band for 15 s) is kept (:func:`best_per_goal`).

``regard train`` runs it after training when the config has a ``[calm_rule]`` table
(:class:`CalmSelectionConfig`; :func:`choose_after_training`), and writes ``calm_policy.npz``:
the ensemble acting through the rules chosen, the form of the shipped ``default.npz``.
``python -m bench.calm_rule`` runs it on any policy file and prints the whole grid.

No library chooses a decision rule this way; it is an exhaustive search over a grid of 41 (or
81) rules, every combination of counts (68,921 or 531,441, scored at once as arrays) after the
episodes are played.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from regard.behavior.modulation.calm import calm_episodes
from regard.behavior.modulation.calm_policy import CalmConfig, CalmPolicy, QPolicy
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.policy import Policy
from regard.behavior.modulation.training import CalmSelectionConfig, TrainConfig
from regard.config import to_mapping
from regard.errors import ConfigError, DataFormatError
from regard.types import Participant

__all__ = [
    "CalmSelection",
    "CalmSelectionConfig",
    "best_per_goal",
    "choose_after_training",
    "policy_counts",
    "rule_counts",
    "rule_grid",
    "rule_label",
    "select_calm_rule",
]

logger = logging.getLogger(__name__)

F64 = npt.NDArray[np.float64]

COUNT_FIELDS = ("hits", "scored", "steps", "changes", "settled_steps", "settled_changes")
"""The columns of the counts per rule and goal (:func:`rule_counts`)."""


def rule_grid(towards_extreme: bool = False) -> list[CalmConfig]:
    """The rules tried (41), the plain greedy policy first, then every rule that holds in band:
    band margin none/0.1/0.2/0.4 x patience 1/2 x wait 0, 1 or 2 (always or within 15 points);
    with ``towards_extreme``, each of the 40 again with ``towards_extreme`` (81 in all)."""
    rules = [CalmConfig.plain()]
    for band_margin, patience, wait, within in itertools.product(
        (None, 0.1, 0.2, 0.4), (1, 2), (0, 1, 2), (None, 15.0)
    ):
        if wait == 0 and within is not None:
            continue
        rules.append(
            CalmConfig(patience=patience, wait=wait, wait_within=within, band_margin=band_margin)
        )
    if towards_extreme:
        rules += [dataclasses.replace(rule, towards_extreme=True) for rule in rules[1:]]
    return rules


def rule_label(rule: CalmConfig) -> str:
    """A short name: ``hold``/``bM`` (band margin), ``pN`` patience, ``wN[<D]`` wait, ``mM``
    margin, ``x`` towards the extreme."""
    extreme = " x" if rule.towards_extreme else ""
    if not rule.hold_in_band and rule.margin == 0 and rule.wait == 0:
        return "plain greedy" + extreme
    band = "hold" if rule.band_margin is None else f"b{rule.band_margin:g}"
    within = "" if rule.wait_within is None else f"<{rule.wait_within:g}"
    return f"{band} p{rule.patience} w{rule.wait}{within} m{rule.margin:g}{extreme}"


def selection_protocol(config: TrainConfig, selection: CalmSelectionConfig) -> TrainConfig:
    """``config`` with the selection's episodes (length and unscored settling steps)."""
    return dataclasses.replace(
        config, episode_steps=selection.episode_steps, eval_settle_steps=selection.settle_steps
    )


def rule_counts(
    policy: QPolicy,
    rule: CalmConfig,
    participant: Participant,
    config: TrainConfig,
    seeds: Sequence[int],
) -> F64:
    """Counts per goal (rows in :class:`Goal` order, columns :data:`COUNT_FIELDS`) of ``policy``
    acting through ``rule`` on one episode per seed and goal."""
    return policy_counts(CalmPolicy(policy, rule), participant, config, seeds)


def policy_counts(
    policy: Policy, participant: Participant, config: TrainConfig, seeds: Sequence[int]
) -> F64:
    """Counts per goal (rows in :class:`Goal` order, columns :data:`COUNT_FIELDS`) of any
    ``policy`` on one episode per seed and goal (the rules tuned within the calm aims are
    chosen from these, as the calm rule is)."""
    records = calm_episodes(policy, participant, config, seeds=seeds)
    counts = np.zeros((len(Goal), len(COUNT_FIELDS)))
    for goal, rec in records.items():
        counts[goal] = (
            rec.hits.sum(),
            len(rec.hits) * rec.scored,
            rec.settled_steps.sum() + rec.seeking_steps.sum(),
            rec.settled_changes.sum() + rec.seeking_changes.sum(),
            rec.settled_steps.sum(),
            rec.settled_changes.sum(),
        )
    return counts


def pooled_rates(counts: F64) -> tuple[float, float]:
    """(share of all steps that change the levels, share of the settled steps that do), pooled
    over the goals of ``counts`` (rows as :func:`rule_counts` gives them)."""
    settled = counts[:, 4].sum()
    return (
        float(counts[:, 3].sum() / counts[:, 2].sum()),
        float(counts[:, 5].sum() / settled) if settled else 0.0,
    )


def meets_aims(counts: F64, change_aim: float, settled_aim: float) -> bool:
    """Whether the pooled change rates of ``counts`` are within the aims."""
    change, settled = pooled_rates(counts)
    return change <= change_aim and settled <= settled_aim


def best_per_goal(stats: F64, change_aim: float, settled_aim: float) -> dict[Goal, int] | None:
    """The rule per goal (indices into the grid) with the best mean time in band whose pooled
    change rates meet the aims, every combination tried; ``None`` if none does.

    ``stats`` has one row of counts per rule (``(rules, goals, fields)``, as
    :func:`rule_counts` gives one rule's). A tie keeps the first combination in grid order.
    Every combination is scored at once, as arrays of one axis per goal (``rules ** 3``
    entries: 0.7 million for 90 rules), summed over the goals in goal order as
    :func:`pooled_rates` sums them.
    """
    n = stats.shape[0]

    def over_goals(values: F64) -> F64:
        """``values[:, g]`` of each goal's rule, summed over the goals: shape (n,) * goals."""
        total = np.zeros((1,) * len(Goal))
        for g in range(len(Goal)):
            shape = [1] * len(Goal)
            shape[g] = n
            total = total + values[:, g].reshape(shape)
        return total

    tib = over_goals(stats[:, :, 0] / stats[:, :, 1]) / len(Goal)
    steps, changes = over_goals(stats[:, :, 2]), over_goals(stats[:, :, 3])
    settled, settled_changes = over_goals(stats[:, :, 4]), over_goals(stats[:, :, 5])
    settled_rate = np.divide(
        settled_changes, settled, out=np.zeros_like(settled), where=settled > 0
    )
    ok = (changes / steps <= change_aim) & (settled_rate <= settled_aim)
    if not ok.any():
        return None
    best = np.unravel_index(int(np.argmax(np.where(ok, tib, -np.inf))), tib.shape)
    return {g: int(best[g]) for g in Goal}


@dataclass(frozen=True)
class CalmSelection:
    """The outcome of :func:`select_calm_rule`."""

    grid: list[CalmConfig]
    """The rules tried."""
    stats: F64
    """Counts per rule, goal and field (:data:`COUNT_FIELDS`)."""
    chosen: dict[Goal, int] | None
    """The rule kept per goal (indices into ``grid``), ``None`` if no combination meets the
    aims."""
    selection: CalmSelectionConfig
    """The selection's settings."""

    @property
    def rules(self) -> dict[Goal, CalmConfig] | None:
        """The rule kept per goal."""
        return None if self.chosen is None else {g: self.grid[i] for g, i in self.chosen.items()}

    def time_in_band(self, rule: int) -> dict[Goal, float]:
        """Time in band per goal of rule ``rule`` on the selection episodes."""
        return {g: float(self.stats[rule, g, 0] / self.stats[rule, g, 1]) for g in Goal}

    def kept(self) -> tuple[dict[Goal, float], float, float]:
        """(time in band per goal, change rate, settled change rate) of the rules kept."""
        if self.chosen is None:
            raise ConfigError("no rules per goal meet the calm aims")
        rows = np.stack([self.stats[self.chosen[g], g] for g in Goal])
        change, settled = pooled_rates(rows)
        return {g: float(rows[g, 0] / rows[g, 1]) for g in Goal}, change, settled

    def policy(self, inner: QPolicy) -> CalmPolicy:
        """``inner`` acting through the rules kept (the medium goal's as the default rule)."""
        rules = self.rules
        if rules is None:
            raise ConfigError(
                f"no rules per goal meet the calm aims (change <= {self.selection.change_aim}, "
                f"after 15 s in band <= {self.selection.settled_aim})"
            )
        return CalmPolicy(inner, rules[Goal.MEDIUM], per_goal={g: r for g, r in rules.items()})


def select_calm_rule(
    policy: QPolicy,
    participant: Participant,
    config: TrainConfig,
    selection: CalmSelectionConfig | None = None,
    *,
    grid: Sequence[CalmConfig] | None = None,
    progress: Callable[[int, CalmConfig, F64], None] | None = None,
) -> CalmSelection:
    """Play every rule of ``grid`` (default :func:`rule_grid`) on the selection episodes and
    keep the best rule per goal within the calm aims (module docstring).

    Parameters
    ----------
    policy
        The Q-policy (a DQN or an ensemble; a :class:`CalmPolicy` is unwrapped).
    participant
        The selection people (a population sampler), never those the policy is reported on.
    config
        The training config (bands, step, observation); its episodes are replaced by the
        selection's (:func:`selection_protocol`).
    selection
        Episodes, seeds and aims (default :class:`CalmSelectionConfig`'s).
    grid
        The rules to try (default :func:`rule_grid` with the selection's ``towards_extreme``).
    progress
        Called after each rule with (index, rule, its counts).
    """
    selection = CalmSelectionConfig() if selection is None else selection
    inner: QPolicy = policy.inner if isinstance(policy, CalmPolicy) else policy
    if not callable(getattr(inner, "q_values", None)):
        raise ConfigError(f"a calm rule is chosen for a Q-policy, not {type(inner).__name__}")
    rules = list(rule_grid(selection.towards_extreme) if grid is None else grid)
    if not rules:
        raise ConfigError("the calm rule selection needs at least one rule to try")
    protocol = selection_protocol(config, selection)
    seeds = range(selection.seed, selection.seed + selection.episodes)
    stats = np.zeros((len(rules), len(Goal), len(COUNT_FIELDS)))
    for r, rule in enumerate(rules):
        stats[r] = rule_counts(inner, rule, participant, protocol, seeds)
        if progress is not None:
            progress(r, rule, stats[r])
    chosen = best_per_goal(stats, selection.change_aim, selection.settled_aim)
    return CalmSelection(rules, stats, chosen, selection)


def choose_after_training(
    config: TrainConfig,
    ensemble_path: Path | None,
    participant: Participant,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[Path | None, dict[Goal, CalmConfig] | None]:
    """The ``[calm_rule]`` step of a training run: choose the rule per goal for the run's
    snapshot ensemble and write ``calm_policy.npz`` and ``calm_selection.csv`` beside it.

    Parameters
    ----------
    config
        The run's config; nothing is done without its ``calm_rule``.
    ensemble_path
        The run's snapshot ensemble (``TrainResult.ensemble_policy_path``, or the pooled one of
        several runs); nothing is done without it (a paused run, or ``ensemble_from`` unset).
    participant
        The selection people (for ``regard train``: ``calm_rule.people`` participants from
        ``calm_rule.offset`` of the training population's seed, drawn with
        ``calm_rule.latent_share``), never those the policy is reported on.
    progress
        Called after each rule with (rules done, rules in all).

    Returns
    -------
    tuple
        The calm policy's path and the rule kept per goal, or ``(None, None)`` when nothing
        was chosen (no table, no ensemble, or no combination within the aims: logged).
    """
    selection = config.calm_rule
    if selection is None or ensemble_path is None:
        return None, None
    path = Path(ensemble_path)
    ensemble = load_policy(path)
    if not isinstance(ensemble, QEnsemblePolicy):
        raise DataFormatError(f"expected a snapshot ensemble, got {ensemble.kind!r}", path=path)
    grid = rule_grid(selection.towards_extreme)

    def told(done: int, rule: CalmConfig, _counts: F64) -> None:
        logger.info("calm rule %d of %d: %s", done + 1, len(grid), rule_label(rule))
        if progress is not None:
            progress(done + 1, len(grid))

    chosen = select_calm_rule(ensemble, participant, config, selection, grid=grid, progress=told)
    with (path.parent / "calm_selection.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["rule", "goal", *COUNT_FIELDS])
        for r, rule in enumerate(grid):
            for goal in Goal:
                counts = (int(v) for v in chosen.stats[r, goal])
                writer.writerow([rule_label(rule), goal.name.lower(), *counts])
    rules = chosen.rules
    if rules is None:
        logger.warning(
            "no calm rules per goal meet the aims (change <= %s, after 15 s in band <= %s); "
            "no calm_policy.npz written",
            selection.change_aim,
            selection.settled_aim,
        )
        return None, None
    tib, change, settled = chosen.kept()
    ensemble.meta["calm_selection"] = {
        "rules": {goal.name.lower(): rule_label(rule) for goal, rule in rules.items()},
        "time_in_band": {goal.name.lower(): round(v, 4) for goal, v in tib.items()},
        "change_rate": round(change, 4),
        "settled_change_rate": round(settled, 4),
        "selection": to_mapping(selection),
    }
    written = chosen.policy(ensemble).save(path.parent / "calm_policy.npz")
    logger.info("calm rule per goal: %s", ensemble.meta["calm_selection"]["rules"])
    return written, rules
