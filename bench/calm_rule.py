"""Choosing the calm decision rule for a Q-policy on the training population (selection only).

For one policy file, every rule of the grid of
:func:`regard.behavior.modulation.calm_selection.rule_grid` (hold in band, always or unless the
greedy action beats "keep" by a band margin of 0.1-0.4; patience 1-2; wait 0-2, always or only
within 15 points of the band) and the plain greedy policy play the same
``--episodes`` one-minute episodes per goal (the figure-3b protocol: random start levels, the
first 20 s not scored) on population 0's selection people 10000.. (the 50/50 mixture of the
response and latent families; never the held-out population 1 that ``bench/calm.py`` reports
on). Printed per rule: time in band per goal and its mean, the share of steps that change the
levels overall and once 15 s in band, and whether it meets the calm aims (at most 0.35
overall, 0.15 once in band). The rules kept are, per goal, those whose combination has the
best mean time in band and still meets ``--change-aim`` (default 0.30, the aim with a margin)
and ``--settled-aim`` pooled over the goals (every combination tried:
:func:`~regard.behavior.modulation.calm_selection.select_calm_rule`, what ``regard train`` runs
after training with the shipped config); ``--save PATH`` writes the policy with them (the rules
in the file's meta).

Run: ``.venv/bin/python -m bench.calm_rule src/regard/data/policies/default.npz``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import numpy.typing as npt

from regard.behavior.modulation.calm_policy import CalmPolicy, QPolicy
from regard.behavior.modulation.calm_selection import (
    COUNT_FIELDS,
    CalmSelection,
    CalmSelectionConfig,
    best_per_goal,
    meets_aims,
    pooled_rates,
    rule_grid,
    rule_label,
    select_calm_rule,
)
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.participants import SampledParticipant
from regard.behavior.modulation.training import load_train_config
from regard.sim import ParticipantPopulation, PopulationConfig

CHANGE_AIM = 0.35
SETTLED_AIM = 0.15
"""The calm aims each row is marked against."""


def _print_row(label: str, stats: npt.NDArray[np.float64]) -> None:
    tib = stats[:, 0] / stats[:, 1]
    change, settled = pooled_rates(stats)
    per_goal = "/".join(f"{c:.2f}" for c in stats[:, 3] / stats[:, 2])
    calm = "calm" if meets_aims(stats, CHANGE_AIM, SETTLED_AIM) else "-"
    print(
        f"  {label:<20} {tib[0]:5.3f} {tib[1]:5.3f} {tib[2]:5.3f} {tib.mean():5.3f}  "
        f"{change:4.2f} ({per_goal}) {settled:5.2f}  {calm}"
    )


def main(argv: list[str] | None = None) -> None:
    defaults = CalmSelectionConfig()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="policy file (a DQN or a snapshot ensemble)")
    parser.add_argument("--episodes", type=int, default=defaults.episodes, help="per goal")
    parser.add_argument("--people", type=int, default=defaults.people, help="selection people")
    parser.add_argument("--quick", action="store_true", help="a few rules and episodes")
    parser.add_argument("--save", help="write the policy with the rule kept to this file")
    parser.add_argument(
        "--change-aim", type=float, default=defaults.change_aim, help="largest change rate kept"
    )
    parser.add_argument(
        "--settled-aim", type=float, default=defaults.settled_aim, help="largest once in band"
    )
    parser.add_argument(
        "--towards-extreme",
        action=argparse.BooleanOptionalAction,
        default=defaults.towards_extreme,
        help="also try each rule moving only towards the extreme at low and high (81 rules)",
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
    rules = rule_grid(args.towards_extreme)
    if args.quick:
        rules, args.episodes, args.people = rules[:3], 2, 2
    selection = CalmSelectionConfig(
        people=args.people,
        episodes=args.episodes,
        change_aim=args.change_aim,
        settled_aim=args.settled_aim,
        towards_extreme=args.towards_extreme,
    )
    config = load_train_config()
    people = ParticipantPopulation(0, PopulationConfig(latent_share=selection.latent_share))
    sampler = SampledParticipant(people, selection.people, offset=selection.offset)
    print(
        f"calm rule for {args.policy}: {args.episodes} episodes per goal, {args.people} "
        "selection people of population 0 (mixture)"
    )
    print(
        f"  {'rule':<20} {'low':>5} {'med':>5} {'high':>5} {'mean':>5}  change (l/m/h) "
        "settled  aims"
    )
    shape = (len(rules), len(Goal), len(COUNT_FIELDS))
    cached = np.load(args.stats) if args.stats and Path(args.stats).is_file() else None
    if cached is not None and cached.shape != shape:
        parser.error(f"{args.stats}: counts of another grid {cached.shape}")
    if cached is not None:
        for rule, counts in zip(rules, cached, strict=True):
            _print_row(rule_label(rule), counts)
        chosen = best_per_goal(cached, selection.change_aim, selection.settled_aim)
        result = CalmSelection(rules, cached, chosen, selection)
    else:
        result = select_calm_rule(
            q_inner,
            sampler,
            config,
            selection,
            grid=rules,
            progress=lambda _r, rule, counts: _print_row(rule_label(rule), counts),
        )
        if args.stats:
            np.save(args.stats, result.stats)
    stats = result.stats
    one = [r for r in range(len(rules)) if meets_aims(stats[r], args.change_aim, args.settled_aim)]
    if one:
        r = max(one, key=lambda k: float(np.mean(stats[k, :, 0] / stats[k, :, 1])))
        mean = float(np.mean(stats[r, :, 0] / stats[r, :, 1]))
        print(f"  best single calm rule: {rule_label(rules[r])} (mean {mean:.3f})")
    if result.chosen is None:
        print("  no rules per goal meet the calm aims")
        return
    combined = np.stack([stats[result.chosen[g], g] for g in Goal])
    labels = ", ".join(f"{g.name.lower()} {rule_label(rules[result.chosen[g]])}" for g in Goal)
    _print_row("kept, per goal", combined)
    print(f"  kept: {labels}")
    if args.save:
        print(f"  wrote {result.policy(q_inner).save(args.save)}")
    print(f"  ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
