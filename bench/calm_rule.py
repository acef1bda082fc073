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
aims (at most 0.35 overall, 0.15 once in band). The rule kept is the calm one with the best
mean time in band; ``--save PATH`` writes the policy with it (the rule in the file's meta).

Run: ``.venv/bin/python -m bench.calm_rule src/regard/data/policies/default.npz``.
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="policy file (a DQN or a snapshot ensemble)")
    parser.add_argument("--episodes", type=int, default=40, help="episodes per goal")
    parser.add_argument("--people", type=int, default=48, help="selection people")
    parser.add_argument("--quick", action="store_true", help="a few rules and episodes")
    parser.add_argument("--save", help="write the policy with the rule kept to this file")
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
    best: tuple[float, CalmConfig] | None = None
    for rule in rules:
        records = calm_episodes(CalmPolicy(q_inner, rule), sampler, config, seeds=seeds)
        tib = [records[g].time_in_band for g in Goal]
        steps = sum(int(r.settled_steps.sum() + r.seeking_steps.sum()) for r in records.values())
        changes = sum(
            int(r.settled_changes.sum() + r.seeking_changes.sum()) for r in records.values()
        )
        settled_steps = sum(int(r.settled_steps.sum()) for r in records.values())
        settled_changes = sum(int(r.settled_changes.sum()) for r in records.values())
        change = changes / steps
        settled = settled_changes / settled_steps if settled_steps else float("nan")
        calm = change <= CHANGE_AIM and not settled > SETTLED_AIM
        mean = float(np.mean(tib))
        per_goal = "/".join(f"{records[g].change_rate:.2f}" for g in Goal)
        print(
            f"  {_label(rule):<20} {tib[0]:5.3f} {tib[1]:5.3f} {tib[2]:5.3f} {mean:5.3f}  "
            f"{change:4.2f} ({per_goal}) {settled:5.2f}  {'calm' if calm else '-'}"
        )
        if calm and (best is None or mean > best[0]):
            best = (mean, rule)
    if best is None:
        print("  no rule meets the calm aims")
    else:
        print(f"  kept: {_label(best[1])} (mean {best[0]:.3f})")
        if args.save:
            print(f"  wrote {CalmPolicy(q_inner, best[1]).save(args.save)}")
    print(f"  ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
