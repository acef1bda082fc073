"""Choosing the calm decision rule for a Q-policy on the training population (selection only).

For one policy file, every rule of a small grid of
:class:`~regard.behavior.modulation.calm_policy.CalmConfig` (hold in band, always or unless the
greedy action beats "keep" by a band margin of 0.1-0.4; patience 1-2; wait 0-2, always or only
within 15 points of the band) and the plain greedy policy play the same
``--episodes`` one-minute episodes per goal (the figure-3b protocol: random start levels, the
first 20 s not scored) on population 0's selection people 10000.. (the 50/50 mixture of the
response and latent families the calm runs trained on; never the held-out population 1 that
``bench/calm.py`` reports on). Printed per rule: time in band per goal and its mean, the share
of steps that change the levels overall and once 15 s in band, and whether it meets the calm
aims (at most 0.35 overall, 0.15 once in band; ``--change-aim`` and ``--settled-aim`` choose
with a margin). The rules kept are, per goal, those whose
combination has the best mean time in band and still meets the calm aims pooled over the
goals (every combination tried); ``--save PATH`` writes the policy with them (the rules in the
file's meta).

Run: ``.venv/bin/python -m bench.calm_rule src/regard/data/policies/default.npz``.
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import numpy as np
import numpy.typing as npt

from bench.gcrl import evaluation_protocol
from regard.behavior.modulation.calm import calm_episodes
from regard.behavior.modulation.calm_policy import CalmConfig, CalmPolicy, QPolicy
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.participants import SampledParticipant
from regard.behavior.modulation.training import load_train_config
from regard.sim import ParticipantPopulation, PopulationConfig

SELECTION_OFFSET = 10_000
CHANGE_AIM = 0.35
SETTLED_AIM = 0.15


def rule_grid() -> list[CalmConfig]:
    """The rules tried (all hold in band), the plain greedy policy first."""
    rules = [CalmConfig.plain()]
    for band_margin, patience, wait, within in itertools.product(
        (None, 0.1, 0.2, 0.4), (1, 2), (0, 1, 2), (None, 15.0)
    ):
        if wait == 0 and within is not None:
            continue
        rules.append(
            CalmConfig(patience=patience, wait=wait, wait_within=within, band_margin=band_margin)
        )
    return rules


def _label(rule: CalmConfig) -> str:
    if not rule.hold_in_band and rule.margin == 0 and rule.wait == 0:
        return "plain greedy"
    band = "hold" if rule.band_margin is None else f"b{rule.band_margin:g}"
    within = "" if rule.wait_within is None else f"<{rule.wait_within:g}"
    return f"{band} p{rule.patience} w{rule.wait}{within} m{rule.margin:g}"


def _mean_tib(stats: npt.NDArray[np.float64]) -> float:
    """Mean over goals of the time in band, from per-goal stats (rows as in ``main``)."""
    return float(np.mean(stats[:, 0] / stats[:, 1]))


def _rates(stats: npt.NDArray[np.float64]) -> tuple[float, float]:
    """(change rate over all steps, change rate once settled), pooled over the goals."""
    settled = stats[:, 4].sum()
    return (
        float(stats[:, 3].sum() / stats[:, 2].sum()),
        float(stats[:, 5].sum() / settled) if settled else 0.0,
    )


def _calm(
    stats: npt.NDArray[np.float64], change_aim: float = CHANGE_AIM, settled_aim: float = SETTLED_AIM
) -> bool:
    change, settled = _rates(stats)
    return change <= change_aim and settled <= settled_aim


def best_per_goal(
    stats: npt.NDArray[np.float64],
    change_aim: float = CHANGE_AIM,
    settled_aim: float = SETTLED_AIM,
) -> dict[Goal, int] | None:
    """The rule per goal (indices) with the best mean time in band whose pooled change rates
    meet the calm aims (every combination tried; ``None`` if none does)."""
    n = stats.shape[0]
    tib = stats[:, :, 0] / stats[:, :, 1]
    best: tuple[float, dict[Goal, int]] | None = None
    for combo in itertools.product(range(n), repeat=len(Goal)):
        rows = stats[list(combo), list(range(len(Goal)))]
        if not _calm(rows, change_aim, settled_aim):
            continue
        mean = float(np.mean(tib[list(combo), list(range(len(Goal)))]))
        if best is None or mean > best[0]:
            best = (mean, {g: combo[g] for g in Goal})
    return None if best is None else best[1]


def _print_row(label: str, stats: npt.NDArray[np.float64]) -> None:
    tib = stats[:, 0] / stats[:, 1]
    change, settled = _rates(stats)
    per_goal = "/".join(f"{c:.2f}" for c in stats[:, 3] / stats[:, 2])
    print(
        f"  {label:<20} {tib[0]:5.3f} {tib[1]:5.3f} {tib[2]:5.3f} {tib.mean():5.3f}  "
        f"{change:4.2f} ({per_goal}) {settled:5.2f}  {'calm' if _calm(stats) else '-'}"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="policy file (a DQN or a snapshot ensemble)")
    parser.add_argument("--episodes", type=int, default=40, help="episodes per goal")
    parser.add_argument("--people", type=int, default=48, help="selection people")
    parser.add_argument("--quick", action="store_true", help="a few rules and episodes")
    parser.add_argument("--save", help="write the policy with the rule kept to this file")
    parser.add_argument(
        "--change-aim", type=float, default=CHANGE_AIM, help="largest change rate to keep"
    )
    parser.add_argument(
        "--settled-aim", type=float, default=SETTLED_AIM, help="largest rate once in band"
    )
    parser.add_argument("--stats", help="cache of the grid's counts (.npy): read if it exists")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    inner = load_policy(args.policy)
    if isinstance(inner, CalmPolicy):
        inner = inner.inner
    if not callable(getattr(inner, "q_values", None)):
        parser.error(f"{args.policy}: not a Q-policy")
    q_inner: QPolicy = inner  # type: ignore[assignment]
    rules = rule_grid()
    if args.quick:
        rules, args.episodes, args.people = rules[:3], 2, 2
    config = evaluation_protocol(load_train_config())
    people = ParticipantPopulation(0, PopulationConfig(latent_share=0.5))
    sampler = SampledParticipant(people, args.people, offset=SELECTION_OFFSET)
    seeds = range(9_000, 9_000 + args.episodes)
    print(
        f"calm rule for {args.policy}: {args.episodes} episodes per goal, {args.people} "
        "selection people of population 0 (mixture)"
    )
    print(
        f"  {'rule':<20} {'low':>5} {'med':>5} {'high':>5} {'mean':>5}  change (l/m/h) "
        "settled  aims"
    )
    # Per rule and goal: hits, scored steps, steps, changes, settled steps, settled changes.
    stats = np.zeros((len(rules), len(Goal), 6))
    cached = np.load(args.stats) if args.stats and Path(args.stats).is_file() else None
    if cached is not None and cached.shape != stats.shape:
        parser.error(f"{args.stats}: counts of another grid {cached.shape}")
    for r, rule in enumerate(rules):
        if cached is not None:
            stats[r] = cached[r]
            _print_row(_label(rule), stats[r])
            continue
        records = calm_episodes(CalmPolicy(q_inner, rule), sampler, config, seeds=seeds)
        for goal, rec in records.items():
            stats[r, goal] = (
                rec.hits.sum(),
                len(rec.hits) * rec.scored,
                rec.settled_steps.sum() + rec.seeking_steps.sum(),
                rec.settled_changes.sum() + rec.seeking_changes.sum(),
                rec.settled_steps.sum(),
                rec.settled_changes.sum(),
            )
        _print_row(_label(rule), stats[r])
    if args.stats and cached is None:
        np.save(args.stats, stats)
    one = [r for r in range(len(rules)) if _calm(stats[r], args.change_aim, args.settled_aim)]
    if one:
        r = max(one, key=lambda k: _mean_tib(stats[k]))
        print(f"  best single calm rule: {_label(rules[r])} (mean {_mean_tib(stats[r]):.3f})")
    chosen = best_per_goal(stats, args.change_aim, args.settled_aim)
    if chosen is None:
        print("  no rules per goal meet the calm aims")
        return
    combined = np.stack([stats[chosen[g], g] for g in Goal])
    labels = ", ".join(f"{g.name.lower()} {_label(rules[chosen[g]])}" for g in Goal)
    _print_row("kept, per goal", combined)
    print(f"  kept: {labels}")
    if args.save:
        policy = CalmPolicy(
            q_inner, rules[chosen[Goal.MEDIUM]], per_goal={g: rules[chosen[g]] for g in Goal}
        )
        print(f"  wrote {policy.save(args.save)}")
    print(f"  ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
