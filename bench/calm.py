"""Calm and robust attention regulation: the learned policies against the rules tuned per goal,
on held-out people of each participant family, measured on the score and on the person.

For each family (held-out population 1: the response model and the latent-interest model of
``regard.sim``, drawn as the 50/50 mixture the calm policy trained on; and, with ``--unseen``,
the switching family that no shipped policy ever trained on) and each policy, over ``--paired``
episodes per goal (the figure-3b protocol: 60 s from random levels, the first 20 s not scored;
every policy plays the same episodes):

- time in band on the DGEI 2.0 score (000's measure) and on the person's latent engagement
  mapped to the same scale (the constant-attention calibration of :func:`latent_calibration`);
- the share of steps that change the levels, overall, while seeking the band, and once the
  score has been in band for 15 s (``settled``), with the share of steps that are settled;
- per goal, the paired difference to the rules tuned per goal with its 95 % interval;
- Experiment 02 (1 min inactive, 3 min of the mode) with ``--exp02`` sessions per condition:
  time in band in each mode's active phase, the paired difference per session with its
  interval.

Then the score's noise at fixed levels, which bounds every controller: per family, the standard
deviation of the 3-s score with the levels held (after 20 s), and how often the score is in band
on the steps where the person's latent engagement is.

The rules tuned per goal are chosen as ``bench.gcrl`` chooses them (both grids, the best rules
at each goal), on the training mixture (population 0), ``--tune-sessions`` episodes per goal.
The rules tuned per goal *within the calm aims* are the same grids searched as the calm rule of
a Q-policy is chosen: the rules per goal with the best mean time in band whose pooled change
rates meet the aims the shipped policy's rule was chosen under (``[calm_rule]`` of
``default.toml``), on the same people and episodes: the rules on the footing of a calm robot.

The shipped policy is scored as shipped and, when it acts through a calm rule
(:class:`~regard.behavior.modulation.calm_policy.CalmPolicy`), as the greedy policy inside it
too; every policy's paired differences are printed against the rules and against the shipped
policy.

Run: ``.venv/bin/python -m bench.calm`` (``--quick`` for a smoke run; ``--policy NAME=PATH`` to
add a policy file, e.g. a training run's ensemble; every episode count is an option; the tuned
rules, deterministic, can be saved with ``--save-rules`` and reused with ``--rules``).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from bench.gcrl import (
    EXP02_GOALS,
    best_rules_per_goal,
    evaluation_protocol,
    patient_rules,
    plain_rules,
)
from regard.behavior.modulation.actions import KEEP
from regard.behavior.modulation.calm import (
    CalmRecord,
    LatentScore,
    calm_episodes,
    paired_difference,
)
from regard.behavior.modulation.calm_policy import CalmPolicy
from regard.behavior.modulation.calm_selection import (
    CalmSelectionConfig,
    best_per_goal,
    policy_counts,
)
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.heuristic import HeuristicConfig, HeuristicPolicy
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.participants import SampledParticipant
from regard.behavior.modulation.policy import Policy
from regard.behavior.modulation.random_policy import RandomPolicy
from regard.behavior.modulation.training import (
    TrainConfig,
    evaluate_time_in_band,
    load_train_config,
)
from regard.engagement.dgei import DGEI
from regard.sim import ParticipantPopulation, PopulationConfig, SeatedParticipantParams
from regard.sim.participant import SeatedParticipant
from regard.study.evaluation import evaluate_policy
from regard.study.protocols import EXPERIMENT_02
from regard.types import BehaviorLevels, Participant

CALM_RULES = "rules within calm aims"
"""The name of the rules tuned per goal within the calm aims (:func:`tune_calm_rules`)."""
TRAIN_POPULATION = 0
HELD_OUT_POPULATION = 1
MIXTURE = 0.5
"""The calm policy's training mixture: half of the people from each family."""


def latent_calibration(sessions: int = 4, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(attention shares, DGEI scores): the mean score of a person whose attention is constant.

    The median person of the response family with novelty, habituation and annoyance off, at
    fixed levels (1, 2, 5, 5), with thresholds that sweep the wanted share from its floor to its
    ceiling; each threshold held for ``sessions`` one-minute sessions, scored after 20 s. The
    latent engagement of any person is mapped to the DGEI scale through this curve (linear
    interpolation), so "latent in band" means "a steady person at this attention would score in
    band".
    """
    levels = BehaviorLevels(1, 2, 5, 5)
    shares, scores = [], []
    for threshold in np.linspace(1.2, 0.0, 25):
        params = SeatedParticipantParams(
            threshold=float(threshold),
            novelty_gain=0.0,
            habituation_max=0.0,
            annoyance_max=0.0,
        )
        values = []
        share = 0.0
        for s in range(sessions):
            person = SeatedParticipant(params, rng=np.random.default_rng([seed, s]))
            dgei = DGEI()
            for k in range(20):
                out = dgei.update_many(person.respond(levels, 3.0 * k, 3.0))
                if k >= 7 and out:
                    values.append(out[-1].score)
            share = person.attention_at(60.0)
        shares.append(share)
        scores.append(float(np.mean(values)))
    order = np.argsort(shares)
    return np.asarray(shares)[order], np.maximum.accumulate(np.asarray(scores)[order])


def latent_measure(
    sampler: SampledParticipant, calibration: tuple[np.ndarray, np.ndarray]
) -> LatentScore:
    """The current person's mean attention over a step, mapped to the DGEI scale."""
    shares, scores = calibration

    def latent(t0: float, t1: float) -> float:
        person = sampler.current
        attention_at = getattr(person, "attention_at", None)
        if attention_at is None:
            return float("nan")
        a = np.mean([attention_at(t0 + f * (t1 - t0)) for f in (0.125, 0.375, 0.625, 0.875)])
        return float(np.interp(a, shares, scores))

    return latent


def family_people(
    people: ParticipantPopulation, family: str, size: int
) -> Callable[[int], Participant]:
    """``f(j)``: the j-th person of ``family`` in ``people`` (indices in order, cycling)."""
    chosen: list[int] = []
    i = 0
    while len(chosen) < size:
        if people.family(i) == family:
            chosen.append(i)
        i += 1
    return lambda j: people(chosen[j % size])


def training_mixture() -> SampledParticipant:
    """The people the rules are tuned on: the calm policy's training mixture, 200 people."""
    return SampledParticipant(
        ParticipantPopulation(TRAIN_POPULATION, PopulationConfig(latent_share=MIXTURE)), 200
    )


def tune_rules(config: TrainConfig, sessions: int, limit: int | None = None) -> HeuristicPolicy:
    """The rules tuned per goal on the training mixture (both grids of ``bench.gcrl``; the
    first ``limit`` candidates only, for a smoke run)."""
    train = training_mixture()
    candidates: list[HeuristicConfig] = (plain_rules() + patient_rules())[:limit]
    scored = [
        (
            rules,
            evaluate_time_in_band(
                HeuristicPolicy(rules), train, config, sessions=sessions, seed=11
            ),
        )
        for rules in candidates
    ]
    policy, _ = best_rules_per_goal(scored)
    return policy


def tune_calm_rules(
    config: TrainConfig,
    sessions: int,
    aims: tuple[float, float],
    limit: int | None = None,
) -> HeuristicPolicy | None:
    """The rules tuned per goal within the calm aims: of both grids of ``bench.gcrl``, the
    rules per goal with the best mean time in band on the training mixture whose pooled change
    rates meet ``aims`` (all steps, after 15 s in band), chosen by the search that chooses the
    calm rule of a Q-policy (``best_per_goal``); ``None`` if no combination meets them."""
    train = training_mixture()
    candidates: list[HeuristicConfig] = (plain_rules() + patient_rules())[:limit]
    seeds = range(11, 11 + sessions)
    stats = np.stack(
        [policy_counts(HeuristicPolicy(rules), train, config, seeds) for rules in candidates]
    )
    chosen = best_per_goal(stats, *aims)
    if chosen is None:
        return None
    return HeuristicPolicy(per_goal={goal: candidates[i] for goal, i in chosen.items()})


def exp02_sessions(
    policy: Policy, people: Callable[[int], Participant], sessions: int, seed: int
) -> dict[Goal, np.ndarray]:
    """Per-session time in band of each mode's active phase of Experiment 02."""
    results = evaluate_policy(policy, people, EXPERIMENT_02, 3 * sessions, seed=seed)
    out: dict[Goal, np.ndarray] = {}
    for name, trace in results.traces.items():
        if not name.endswith("/active"):
            continue
        goal = EXP02_GOALS[trace.phase.mode]
        low, high = results.bands.band(goal)
        settled = trace.scores[:, trace.times >= results.settle_s]
        out[goal] = ((settled >= low) & (settled <= high)).mean(axis=1)
    return out


def _always(person: Participant) -> Callable[[int], Participant]:
    def population(_index: int) -> Participant:
        return person

    return population


def score_noise(
    people: Callable[[int], Participant],
    config: TrainConfig,
    calibration: tuple[np.ndarray, np.ndarray],
    n: int,
) -> tuple[float, float, dict[Goal, float]]:
    """(score sd, latent sd, P(score in band | latent in band) per goal) at fixed levels."""
    settings = (
        BehaviorLevels(0, 0, 0, 0),
        BehaviorLevels(1, 2, 5, 5),
        BehaviorLevels(2, 4, 10, 10),
    )
    score_sd, latent_sd = [], []
    agree: dict[Goal, list[bool]] = {goal: [] for goal in Goal}
    for j in range(n):
        person = people(j)
        sampler = SampledParticipant(_always(person), 1)
        latent = latent_measure(sampler, calibration)
        env = config.make_env(sampler, observation="paper")
        for k, levels in enumerate(settings):
            env.reset(seed=700 + 10 * j + k, options={"levels": levels, "goal": Goal.LOW})
            scores, latents = [], []
            for step in range(config.episode_steps):
                *_, info = env.step(KEEP)
                if step >= config.eval_settle_steps:
                    t1 = float(info["t"])
                    scores.append(float(info["score"]))
                    latents.append(latent(t1 - config.step_s, t1))
            score_sd.append(float(np.std(scores)))
            latent_sd.append(float(np.std(latents)))
            for goal in Goal:
                for s, z in zip(scores, latents, strict=True):
                    if config.bands.contains(goal, z):
                        agree[goal].append(config.bands.contains(goal, s))
    rates = {goal: float(np.mean(v)) if v else float("nan") for goal, v in agree.items()}
    return float(np.mean(score_sd)), float(np.mean(latent_sd)), rates


def _print_family(
    family: str,
    records: dict[str, dict[Goal, CalmRecord]],
    exp02: dict[str, dict[Goal, np.ndarray]],
    reference: str,
    also: tuple[str, ...] = (),
) -> None:
    print(f"   family {family}")
    print(
        f"     {'policy':<24} {'score: low':>10} {'med':>5} {'high':>5} {'mean':>5} | "
        f"{'latent: low':>11} {'med':>5} {'high':>5} | change  seek  settled (share) | "
        "Exp 02 low/med/high"
    )
    for name, rec in records.items():
        tib = [rec[g].time_in_band for g in Goal]
        lat = [rec[g].latent_time_in_band for g in Goal]
        steps = {g: rec[g] for g in Goal}
        change = np.mean([steps[g].change_rate for g in Goal])
        seek = _pooled(steps, "seeking")
        settled = _pooled(steps, "settled")
        share = np.mean([steps[g].settled_share for g in Goal])
        e02 = exp02.get(name, {})
        cells02 = " ".join(f"{float(np.mean(e02[g])):4.2f}" for g in Goal if g in e02)
        print(
            f"     {name:<24} {tib[0]:10.3f} {tib[1]:5.3f} {tib[2]:5.3f} {np.mean(tib):5.3f} | "
            f"{lat[0]:11.3f} {lat[1]:5.3f} {lat[2]:5.3f} | {change:6.2f} {seek:5.2f} "
            f"{settled:5.2f} ({share:4.2f}) | {cells02}"
        )
    for ref_name in (reference, *also):
        if ref_name not in records:
            continue
        _print_differences(records, exp02, ref_name)


def _print_differences(
    records: dict[str, dict[Goal, CalmRecord]],
    exp02: dict[str, dict[Goal, np.ndarray]],
    reference: str,
) -> None:
    """Each policy minus ``reference``, per goal and in Experiment 02, with 95 % intervals."""
    ref = records[reference]
    for name, rec in records.items():
        if name == reference or name == "random":
            continue
        cells = []
        for goal in Goal:
            mean, half = paired_difference(
                rec[goal].hits / rec[goal].scored, ref[goal].hits / ref[goal].scored
            )
            cells.append(f"{goal.name.lower()} {mean:+.3f} +- {half:.3f}")
        if name in exp02 and reference in exp02:
            for goal in Goal:
                if goal in exp02[name] and goal in exp02[reference]:
                    mean, half = paired_difference(exp02[name][goal], exp02[reference][goal])
                    cells.append(f"Exp02 {goal.name.lower()} {mean:+.3f} +- {half:.3f}")
        print(f"     {name} - {reference}: " + "; ".join(cells))


def _pooled(records: dict[Goal, CalmRecord], phase: str) -> float:
    steps = sum(int(getattr(r, f"{phase}_steps").sum()) for r in records.values())
    changes = sum(int(getattr(r, f"{phase}_changes").sum()) for r in records.values())
    return changes / steps if steps else float("nan")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small budgets everywhere")
    parser.add_argument("--paired", type=int, default=100, help="paired episodes per goal")
    parser.add_argument("--exp02", type=int, default=30, help="Exp 02 sessions per condition")
    parser.add_argument("--tune-sessions", type=int, default=24, help="tuning episodes per goal")
    parser.add_argument("--noise-people", type=int, default=8, help="people per family, noise")
    parser.add_argument("--people", type=int, default=100, help="held-out people per family")
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="NAME=PATH",
        help="another policy file to score (repeatable)",
    )
    parser.add_argument("--no-unseen", action="store_true", help="skip the unseen family")
    parser.add_argument("--rules", help="load the tuned rules from this file (skip tuning)")
    parser.add_argument("--save-rules", help="write the tuned rules to this file")
    parser.add_argument(
        "--calm-rules", help="load the rules tuned within the calm aims (skip their tuning)"
    )
    parser.add_argument("--save-calm-rules", help="write the rules tuned within the calm aims")
    args = parser.parse_args(argv)
    if args.quick:
        args.paired, args.exp02, args.tune_sessions = 3, 2, 1
        args.noise_people, args.people = 1, 4
    started = time.perf_counter()
    config = evaluation_protocol(load_train_config())
    calibration = latent_calibration(sessions=1 if args.quick else 4)
    if args.rules:
        rules: Policy = load_policy(args.rules)
        origin = f"rules from {args.rules}"
    else:
        rules = tune_rules(config, args.tune_sessions, limit=4 if args.quick else None)
        origin = f"rules tuned in {time.perf_counter() - started:.0f} s"
        if args.save_rules:
            rules.save(args.save_rules)
    selection = load_train_config().calm_rule or CalmSelectionConfig()
    aims = (selection.change_aim, selection.settled_aim)
    calm_rules: Policy | None
    if args.calm_rules:
        calm_rules = load_policy(args.calm_rules)
        origin += f"; within the calm aims from {args.calm_rules}"
    else:
        tuning = time.perf_counter()
        limit = 4 if args.quick else None
        calm_rules = tune_calm_rules(config, args.tune_sessions, aims, limit=limit)
        origin += f"; within the calm aims {aims} in {time.perf_counter() - tuning:.0f} s"
        if calm_rules is not None and args.save_calm_rules:
            calm_rules.save(args.save_calm_rules)
    print(
        f"6. calm and robust regulation ({args.paired} paired episodes per goal, "
        f"{args.people} held-out people per family; {origin})"
    )
    shipped = load_policy("default")
    policies: dict[str, Policy] = {"GCRL shipped": shipped}
    if isinstance(shipped, CalmPolicy):  # and the greedy policy inside it, eq. (4) argmax
        policies["GCRL shipped, greedy"] = shipped.inner
    for item in args.policy:
        name, _, path = item.partition("=")
        policies[name] = load_policy(path)
    policies["rules tuned per goal"] = rules
    if calm_rules is not None:
        policies[CALM_RULES] = calm_rules
    policies["random"] = RandomPolicy(seed=0)
    held_out = ParticipantPopulation(HELD_OUT_POPULATION, PopulationConfig(latent_share=MIXTURE))
    families: dict[str, Callable[[int], Participant]] = {
        "response": family_people(held_out, "response", args.people),
        "latent": family_people(held_out, "latent", args.people),
    }
    if not args.no_unseen:
        unseen = ParticipantPopulation(
            HELD_OUT_POPULATION, PopulationConfig(latent_share=0.0, switching_share=1.0)
        )
        families["switching (unseen)"] = family_people(unseen, "switching", args.people)
    seeds = range(5_000, 5_000 + args.paired)
    for family, people in families.items():
        sampler = SampledParticipant(people, args.people)
        latent = latent_measure(sampler, calibration)
        records = {
            name: calm_episodes(policy, sampler, config, seeds=seeds, latent=latent)
            for name, policy in policies.items()
        }
        exp02 = (
            {
                name: exp02_sessions(policy, people, args.exp02, seed=17)
                for name, policy in policies.items()
                if name != "random"
            }
            if args.exp02 > 0
            else {}
        )
        _print_family(family, records, exp02, "rules tuned per goal", ("GCRL shipped", CALM_RULES))
    print(
        "   change: share of all steps that change the levels; seek: of the steps before "
        "15 s in band; settled: of the steps after (share: of all steps)"
    )
    print("   score noise at fixed levels (0,0,0,0), (1,2,5,5), (2,4,10,10), after 20 s:")
    for family, people in families.items():
        sd, latent_sd, agree = score_noise(people, config, calibration, args.noise_people)
        cells = " ".join(f"{g.name.lower()} {agree[g]:.2f}" for g in Goal)
        print(
            f"     {family:<20} score sd {sd:5.1f} points (latent sd {latent_sd:4.1f}); "
            f"P(score in band | latent in band): {cells}"
        )
    print(f"   ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
