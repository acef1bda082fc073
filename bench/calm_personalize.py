"""Does a few minutes of online fine-tuning from the calm default improve time in band?

000 §III-B-3 fine-tuned its policy online, for 7.5 h with people. Here the start is the shipped
policy (the snapshot ensemble acting through its calm rule per goal), and each held-out person
of population 1 (``--people`` per family: the response and the latent-interest families the
policy's rule was chosen on) gets ``--steps`` fine-tuning steps of 3 s
(:func:`~regard.behavior.modulation.personalize.personalize`: the ensemble's weight average is
fine-tuned with a fifth of the training's learning rate and epsilon 0.05, the rule is kept).
Every evaluation plays the same ``--sessions`` one-minute episodes per goal on that person (the
figure-3b protocol: random start levels, the first 20 s not scored), so "before" and "after"
are paired episode by episode:

- ``shipped``: the policy as shipped (the ensemble in its rule), no fine-tuning;
- ``step 0``: the weight average in the rule, where fine-tuning starts;
- ``step N``: after N fine-tuning steps (every ``--eval-every``);

and per family the paired difference "after - shipped" of each person's mean over the goals,
with its 95 % interval over the people, and the tuned policy's change rates on the same
episodes (overall, and once 15 s in band). Two arms: the robot acts through the rule while it
learns (``calm``, the default of ``personalize``) or as SB3's DQN does (``greedy``:
epsilon-greedy on the network, random before the first update); both are scored in the rule.

Run: ``.venv/bin/python -m bench.calm_personalize`` (``--quick`` for a smoke run;
``--learning-rate`` for another step size, ``--last-layer`` to fine-tune the output layer
alone, ``--policy`` for another calm policy file).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench.calm import HELD_OUT_POPULATION, MIXTURE, family_people
from bench.gcrl import evaluation_protocol
from regard.behavior.modulation.calm import calm_episodes, paired_difference
from regard.behavior.modulation.calm_policy import CalmPolicy
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.personalize import personalize
from regard.behavior.modulation.sb3_dqn import configure_torch
from regard.behavior.modulation.training import load_train_config
from regard.sim import ParticipantPopulation, PopulationConfig

FAMILIES = ("response", "latent")
EVAL_SEED_OFFSET = 7_919
"""``personalize`` plays its evaluation episodes from ``seed + 7919``."""


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="default", help="the calm policy to start from")
    parser.add_argument("--people", type=int, default=10, help="held-out people per family")
    parser.add_argument("--steps", type=int, default=600, help="fine-tuning steps (3 s each)")
    parser.add_argument("--eval-every", type=int, default=100, help="steps between scores")
    parser.add_argument("--sessions", type=int, default=10, help="episodes per goal and score")
    parser.add_argument("--arms", default="calm,greedy", help="calm, greedy or both")
    parser.add_argument(
        "--learning-rate", type=float, help="Adam step (default: a fifth of the training's)"
    )
    parser.add_argument(
        "--last-layer", action="store_true", help="fine-tune the output layer alone"
    )
    parser.add_argument("--quick", action="store_true", help="a smoke run")
    args = parser.parse_args(argv)
    if args.quick:
        args.people, args.steps, args.eval_every, args.sessions = 1, 40, 20, 1
    arms = [arm.strip() for arm in args.arms.split(",") if arm.strip()]
    if not arms or set(arms) - {"calm", "greedy"}:
        parser.error(f"--arms: choose from calm, greedy, not {args.arms!r}")
    configure_torch()
    started = time.perf_counter()
    shipped = load_policy(args.policy)
    if not isinstance(shipped, CalmPolicy):
        parser.error(f"{args.policy}: not a policy in a calm rule")
    protocol = evaluation_protocol(load_train_config())
    people = ParticipantPopulation(HELD_OUT_POPULATION, PopulationConfig(latent_share=MIXTURE))
    print(
        f"personalisation from {args.policy} (calm rule kept): {args.people} held-out people per "
        f"family of population {HELD_OUT_POPULATION}, {args.steps} steps "
        f"({args.steps * protocol.step_s / 60:.0f} simulated min), {args.sessions} paired "
        "episodes per goal at every score"
    )
    for family in FAMILIES:
        person = family_people(people, family, args.people)
        for arm in arms:
            rows: list[list[float]] = []
            per_goal_after: list[list[float]] = []
            per_goal_shipped: list[list[float]] = []
            changes: list[tuple[float, float]] = []
            for j in range(args.people):
                result = personalize(
                    shipped,
                    person(j),
                    protocol,
                    target=1.0,
                    max_steps=args.steps,
                    eval_every=args.eval_every,
                    eval_sessions=args.sessions,
                    seed=j,
                    eval_participant=person(j),
                    calm_while_learning=arm == "calm",
                    learning_rate=args.learning_rate,
                    last_layer_only=args.last_layer,
                )
                given = result.given if result.given is not None else result.initial
                curve = [value for _, value in result.curve]
                curve += [curve[-1]] * (args.steps // args.eval_every + 1 - len(curve))
                rows.append([float(np.mean(list(given.values()))), *curve])
                per_goal_after.append([result.final[g] for g in Goal])
                per_goal_shipped.append([given[g] for g in Goal])
                seeds = range(j + EVAL_SEED_OFFSET, j + EVAL_SEED_OFFSET + args.sessions)
                records = calm_episodes(result.policy, person(j), protocol, seeds=seeds)
                changed = sum(int(r.settled_changes.sum()) for r in records.values())
                settled = sum(int(r.settled_steps.sum()) for r in records.values())
                total = sum(
                    int(r.settled_steps.sum() + r.seeking_steps.sum()) for r in records.values()
                )
                moved = sum(
                    int(r.settled_changes.sum() + r.seeking_changes.sum()) for r in records.values()
                )
                changes.append((moved / total, changed / settled if settled else 0.0))
                cells = " ".join(f"{v:.2f}" for v in rows[-1])
                print(f"   {family:<8} {arm:<6} person {j}: shipped, step 0, ... {cells}")
            table = np.asarray(rows)
            steps = [0, *range(args.eval_every, args.steps + 1, args.eval_every)]
            means = "  ".join(
                f"{s}: {v:.3f}" for s, v in zip(steps, table[:, 1:].mean(axis=0), strict=False)
            )
            print(
                f"  {family} ({arm} while learning): shipped {table[:, 0].mean():.3f}; step {means}"
            )
            if args.people >= 2:
                diff, half = paired_difference(table[:, -1], table[:, 0])
                goals = np.asarray(per_goal_after) - np.asarray(per_goal_shipped)
                by_goal = " / ".join(f"{v:+.3f}" for v in goals.mean(axis=0))
                print(
                    f"    after {args.steps} steps - shipped: {diff:+.3f} +- {half:.3f} "
                    f"(low / medium / high {by_goal}); tuned change rate "
                    f"{np.mean([c for c, _ in changes]):.2f}, after 15 s in band "
                    f"{np.mean([s for _, s in changes]):.2f}"
                )
    print(f"  ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
