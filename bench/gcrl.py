"""Attention regulation (000 §III-B): speed of the environment and the DQN, and how well each
policy holds a person's DGEI 2.0 in the goal band, on people the policies never trained on.

Figures:

1. Environment steps per second (CPU time of this process, so other jobs on a shared machine do
   not count): ``GazeModulationEnv.step`` with a simulated participant and the real DGEI 2.0,
   against the baseline of the same 3-s intervals run as bare ``participant.respond`` +
   ``DGEI.update_many`` (what any controller pays); aim 2,000 steps/s or more.
2. DQN training steps per second (SB3 DQN + HER, the shipped hyperparameters) on the
   environment, against the same DQN on SB3's ``BitFlippingEnv`` (an environment that costs
   nothing): the ratio is the share of training time the environment leaves to learning.
3. Time-in-band per goal on a held-out population (population seed 1; the shipped policy
   trained on population 0): 60-s episodes from random levels, the first 20 s not scored
   (:func:`evaluation_protocol`, whatever episodes the shipped policy trained on), and
   Experiment 02 (1 min inactive, 3 min of the mode, n = 30). Policies: the shipped GCRL
   (the snapshot ensemble of the ``regard train`` default run); GCRL variants trained here on
   a small budget of one-minute episodes, final network (history observation with HER; rich
   and paper, with and without HER); separate
   tabular Q-learning per goal (000's prior work [11]); the rule-based heuristic, tuned here
   by grid search on population 0, plain (which dimensions move, deadband), patient
   (smoothing, waiting, one dimension per step: :mod:`regard.behavior.modulation.heuristic`),
   and per goal (for each goal the grid's best rules at that goal, from both grids);
   random actions (the baseline of the ratios). With each: how restless it is, the share of
   steps that change the levels and the share that undo part of the previous change.
3b. The shipped GCRL against the rules tuned per goal on the same episodes (``--paired`` per
   goal, the difference with its 95 % interval), and Experiment 02 with ``--paired`` sessions
   per condition: whether the gaps of figure 3 are more than the draw of episodes.
4. Personalisation: the shipped policy fine-tuned online on held-out people, steps and simulated
   minutes until 80 % mean time-in-band, against 000's 7.5 h of online training.
5. Ceiling: per goal, the time-in-band of each held-out person's best constant setting, chosen
   with hindsight on other sessions and scored on fresh ones: the noise floor of a 3-s score
   bounds what any policy can reach (see :func:`bench_ceiling`).

6. Calm and robust regulation (``bench/calm.py``): on held-out people of each participant
   family and of a family no policy trained on, time in band on the score and on the latent
   engagement, the share of steps that change the levels before and after 15 s in band, the
   paired difference to the rules tuned per goal over ``--paired`` episodes per goal and
   Experiment 02, and the score's noise at fixed levels.
7. Bounds at fixed levels (``bench/calm_bounds.py``): per family, the population's best fixed
   setting per goal and each person's own best one (an oracle that never moves), on the score
   and on the latent engagement.

Run: ``.venv/bin/python -m bench.gcrl`` (``--quick`` for a shorter run; ``--variant-steps N``;
``--only 3,6`` for some figures; every episode count is an option, so the run can be sized to
the time there is).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import time
import warnings
from collections.abc import Callable, Iterable

import numpy as np

from regard.behavior.modulation.actions import KEEP, N_ACTIONS
from regard.behavior.modulation.env import GazeModulationEnv, make_env
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.heuristic import HeuristicConfig, HeuristicPolicy
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.participants import SampledParticipant
from regard.behavior.modulation.personalize import PAPER_ONLINE_MINUTES, personalize
from regard.behavior.modulation.policy import Policy
from regard.behavior.modulation.qlearning import train_qlearning
from regard.behavior.modulation.random_policy import RandomPolicy
from regard.behavior.modulation.sb3_dqn import build_dqn, configure_torch
from regard.behavior.modulation.training import (
    TrainConfig,
    Trainer,
    episode_hits,
    evaluate_time_in_band,
    load_train_config,
    scored_steps,
)
from regard.engagement.dgei import DGEI
from regard.sim import ParticipantPopulation, PopulationConfig
from regard.study.evaluation import evaluate_policy
from regard.study.protocols import EXPERIMENT_02
from regard.types import BehaviorLevels

TRAIN_POPULATION = 0
HELD_OUT_POPULATION = 1
PROTOCOL_EPISODE_STEPS = 20
"""Steps of an evaluation episode here (60 s, Experiment 01's time per goal), whatever episode
length the shipped policy trained on, so figures stay comparable across configs."""
PROTOCOL_SETTLE_STEPS = 7
"""Steps of each evaluation episode not scored (20 s)."""


def evaluation_protocol(config: TrainConfig) -> TrainConfig:
    """``config`` with this benchmark's episodes: 60 s from random levels, 20 s not scored."""
    return dataclasses.replace(
        config, episode_steps=PROTOCOL_EPISODE_STEPS, eval_settle_steps=PROTOCOL_SETTLE_STEPS
    )


def _cpu() -> float:
    return time.process_time()


def bench_env(steps: int) -> None:
    """Figure 1: env steps/s against bare participant + DGEI."""
    people = ParticipantPopulation(TRAIN_POPULATION)
    env = GazeModulationEnv(SampledParticipant(people, 50), initial_levels="random")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.integers(N_ACTIONS, size=steps)
    start = _cpu()
    for a in actions:
        env.step(int(a))
    env_rate = steps / (_cpu() - start)

    person = people(0)
    person.reset(np.random.default_rng(0))
    dgei = DGEI()
    levels = BehaviorLevels(1, 2, 5, 5)
    start = _cpu()
    t = 0.0
    for _ in range(steps):
        dgei.update_many(person.respond(levels, t, 3.0))
        t += 3.0
    raw_rate = steps / (_cpu() - start)
    print("1. environment steps per second (CPU time)")
    print(f"   participant + DGEI only (baseline) {raw_rate:8.0f} steps/s")
    print(
        f"   GazeModulationEnv.step             {env_rate:8.0f} steps/s  "
        f"ratio {env_rate / raw_rate:.2f}  (aim >= 2000: {'yes' if env_rate >= 2000 else 'no'})"
    )


def bench_training(steps: int, config: TrainConfig) -> None:
    """Figure 2: DQN training steps/s on the env against SB3's BitFlippingEnv."""
    configure_torch()  # process-wide: one thread, deterministic
    from stable_baselines3.common.envs import BitFlippingEnv

    people = ParticipantPopulation(TRAIN_POPULATION)
    dqn = dataclasses.replace(config.dqn, learning_starts=200)
    env = make_env(
        SampledParticipant(people, 50),
        max_episode_steps=config.episode_steps,
        initial_levels="random",
        reward_scale=config.reward_scale,
    )
    model = build_dqn(env, dqn, seed=0)
    start = _cpu()
    model.learn(steps)
    ours = steps / (_cpu() - start)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        flip = BitFlippingEnv(n_bits=8, continuous=False, max_steps=config.episode_steps)
        base = build_dqn(flip, dqn, seed=0)
        start = _cpu()
        base.learn(steps)
    theirs = steps / (_cpu() - start)
    print("2. DQN (+HER) training steps per second (CPU time)")
    print(f"   on BitFlippingEnv (baseline)       {theirs:8.0f} steps/s")
    print(f"   on GazeModulationEnv               {ours:8.0f} steps/s  ratio {ours / theirs:.2f}")


Scored = list[tuple[HeuristicConfig, dict[Goal, float]]]
"""Candidate rule sets with their time-in-band per goal on the training population."""


def score_rules(
    candidates: Iterable[HeuristicConfig], config: TrainConfig, sessions: int
) -> Scored:
    """Each candidate's time-in-band per goal on the training population (population 0)."""
    people = SampledParticipant(ParticipantPopulation(TRAIN_POPULATION), 200)
    return [
        (
            rules,
            evaluate_time_in_band(
                HeuristicPolicy(rules), people, config, sessions=sessions, seed=11
            ),
        )
        for rules in candidates
    ]


def best_rules(scored: Scored) -> tuple[HeuristicPolicy, float]:
    """The candidate with the best mean time-in-band over the goals, and that mean."""
    means = [float(np.mean(list(tib.values()))) for _, tib in scored]
    best = int(np.argmax(means))
    return HeuristicPolicy(scored[best][0]), means[best]


def best_rules_per_goal(scored: Scored) -> tuple[HeuristicPolicy, dict[Goal, float]]:
    """For each goal the candidate best at that goal, and those scores: the strongest
    heuristic the grid holds, since the extremes want speed and the medium goal patience."""
    chosen = {goal: max(scored, key=lambda item: item[1][goal]) for goal in Goal}
    policy = HeuristicPolicy(per_goal={goal: rules for goal, (rules, _) in chosen.items()})
    return policy, {goal: tib[goal] for goal, (_, tib) in chosen.items()}


def plain_rules() -> list[HeuristicConfig]:
    """The plain grid: which dimensions move (any non-empty set), and the deadband."""
    masks = [m for m in itertools.product((0, 1), repeat=4) if any(m)]
    return [
        HeuristicConfig(
            up=tuple(m),  # type: ignore[arg-type]
            down=tuple(-d for d in m),  # type: ignore[arg-type]
            deadband=deadband,
        )
        for m in masks
        for deadband in (1.0, 0.6)
    ]


def patient_rules() -> list[HeuristicConfig]:
    """The patient grid: smoothing, waiting, one dimension per step near the band (and how
    near), deadband; every dimension moves far from the band."""
    orders: tuple[tuple[int, ...], ...] = ((), (2, 3, 1, 0), (3, 2, 1, 0))
    return [
        HeuristicConfig(
            smoothing=smoothing, wait=wait, stepwise=stepwise, deadband=deadband, far=far
        )
        for smoothing, wait, stepwise, deadband, far in itertools.product(
            (1, 3), (0, 1), orders, (1.0, 0.6, 0.3), (20.0, 35.0)
        )
        if stepwise or far == 20.0
    ]


def restlessness(
    policy: Policy, participant: SampledParticipant, config: TrainConfig, sessions: int, seed: int
) -> tuple[float, float]:
    """(share of steps that change the levels, share that undo part of the previous change).

    Over the same held-out episodes as the time-in-band: a robot that reverses its head or
    voice every 3 s is restless to watch, whatever its score (eq. (4) puts no price on it).
    """
    env = config.make_env(participant, observation=str(getattr(policy, "observation_mode", "rich")))
    changes = reversals = steps = 0
    for goal in Goal:
        for session in range(sessions):
            policy.reset()
            obs, info = env.reset(seed=seed + session, options={"goal": goal})
            previous = np.zeros(4, dtype=int)
            for _ in range(config.episode_steps):
                before = np.array(info["levels"].as_tuple())
                obs, _, _, _, info = env.step(policy.act(obs))
                delta = np.array(info["levels"].as_tuple()) - before
                changes += bool(delta.any())
                reversals += bool((delta * previous < 0).any())
                previous = delta if delta.any() else previous
                steps += 1
    return changes / steps, reversals / steps


def _row(
    name: str,
    tib: dict[Goal, float],
    exp02: dict[Goal, float],
    random_mean: float,
    restless: tuple[float, float],
) -> None:
    mean = float(np.mean(list(tib.values())))
    cells = " ".join(f"{tib[g]:6.2f}" for g in Goal)
    cells02 = " ".join(f"{exp02[g]:6.2f}" for g in Goal) if exp02 else " " * 20
    print(
        f"   {name:<28} {cells} {mean:6.2f} {mean / random_mean:6.2f}x | {cells02} | "
        f"{restless[0]:5.2f} {restless[1]:5.2f}"
    )


def bench_policies(args: argparse.Namespace, config: TrainConfig) -> None:
    """Figure 3: time-in-band per goal on the held-out population."""
    held_out_people = ParticipantPopulation(HELD_OUT_POPULATION)
    held_out = SampledParticipant(held_out_people, 100)
    policies: list[tuple[str, Policy]] = []
    notes: list[str] = []

    shipped = load_policy("default")
    meta = getattr(shipped, "meta", {})
    policies.append((f"GCRL shipped ({meta.get('steps', '?')} st)", shipped))
    notes.append(
        f"shipped GCRL: {meta.get('steps', '?')} training steps, "
        f"{meta.get('train_wall_s', '?')} s wall on the 2-core shared machine, seed "
        f"{meta.get('seed', '?')}"
    )
    train_people = SampledParticipant(ParticipantPopulation(TRAIN_POPULATION), 200)
    variants = (
        ("history", True),
        ("rich", True),
        ("rich", False),
        ("paper", True),
        ("paper", False),
    )
    for observation, her in variants if args.variant_steps > 0 else ():
        variant = dataclasses.replace(
            config,
            steps=args.variant_steps,
            observation=observation,
            eval_every=10 * args.variant_steps,
            checkpoint_every=10 * args.variant_steps,
            ensemble_from=None,  # a small budget's final network, as before the ensembles
            dqn=dataclasses.replace(
                config.dqn,
                her=her,
                learning_starts=min(config.dqn.learning_starts, args.variant_steps // 5),
            ),
        )
        out = f"/tmp/regard-bench-gcrl/{observation}-{'her' if her else 'noher'}"
        started = time.perf_counter()
        result = Trainer(variant, train_people, out).train(resume=False)
        wall = time.perf_counter() - started
        name = f"GCRL {observation} {'HER' if her else 'no HER'} ({args.variant_steps} st)"
        policies.append((name, load_policy(result.policy_path)))
        notes.append(f"{name}: trained in {wall:.0f} s wall")

    if args.qlearning_steps > 0:
        qenv = make_env(
            train_people, max_episode_steps=config.episode_steps, initial_levels="random"
        )
        started = time.perf_counter()
        qtable = train_qlearning(qenv, args.qlearning_steps, seed=0)
        wall = time.perf_counter() - started
        notes.append(f"Q-learning per goal: {args.qlearning_steps} steps in {wall:.0f} s")
        policies.append((f"Q-learning per goal ({args.qlearning_steps} st)", qtable))
    plain_scored = score_rules(plain_rules(), config, args.tune_sessions)
    patient_scored = score_rules(patient_rules(), config, args.tune_sessions)
    heuristic, train_score = best_rules(plain_scored)
    c = heuristic.config
    notes.append(
        f"heuristic tuned on population 0: up {c.up} down {c.down} deadband {c.deadband} "
        f"(training-population mean {train_score:.2f})"
    )
    patient, patient_score = best_rules(patient_scored)
    c = patient.config
    notes.append(
        f"patient heuristic tuned on population 0: smoothing {c.smoothing} wait {c.wait} "
        f"stepwise {c.stepwise} deadband {c.deadband} far {c.far} (training-population mean "
        f"{patient_score:.2f})"
    )
    per_goal, per_goal_scores = best_rules_per_goal(plain_scored + patient_scored)
    notes.append(
        "heuristic tuned per goal on population 0 (training-population "
        + " / ".join(f"{per_goal_scores[g]:.2f}" for g in Goal)
        + "): "
        + "; ".join(
            f"{g.name.lower()} smoothing {r.smoothing} wait {r.wait} stepwise {r.stepwise} "
            f"deadband {r.deadband} far {r.far} up {r.up}"
            for g, r in per_goal.per_goal.items()
        )
    )
    policies.append(("heuristic, default rules", HeuristicPolicy()))
    policies.append(("heuristic, tuned", heuristic))
    policies.append(("heuristic, patient, tuned", patient))
    policies.append(("heuristic, tuned per goal", per_goal))
    policies.append(("random (baseline)", RandomPolicy(seed=0)))

    results: list[tuple[str, dict[Goal, float], dict[Goal, float], tuple[float, float]]] = []
    for name, policy in policies:
        tib = evaluate_time_in_band(policy, held_out, config, sessions=args.sessions, seed=1234)
        restless = restlessness(policy, held_out, config, args.sessions, seed=1234)
        exp02 = exp02_time_in_band(policy, args.exp02, seed=5) if args.exp02 > 0 else {}
        results.append((name, tib, exp02, restless))
    random_mean = float(np.mean(list(results[-1][1].values())))
    print(
        f"3. time in band on held-out population {HELD_OUT_POPULATION} "
        f"({args.sessions} episodes per goal; Experiment 02 n = {args.exp02})"
    )
    print(
        f"   {'policy':<28} {'low':>6} {'medium':>6} {'high':>6} {'mean':>6} {'vs rnd':>7} |"
        f"  Exp 02 low/medium/high | change  undo"
    )
    for name, tib, exp02, restless in results:
        _row(name, tib, exp02, random_mean, restless)
    print(
        "   change: share of steps that change the levels; undo: share that reverse part of "
        "the previous change"
    )
    for note in notes:
        print(f"   - {note}")
    if args.paired > 0:
        bench_paired(args, config, shipped, per_goal)


EXP02_GOALS: dict[str, Goal] = {"LGM": Goal.LOW, "MGM": Goal.MEDIUM, "HGM": Goal.HIGH}
"""000's mode names for the goals."""


def exp02_time_in_band(policy: Policy, sessions: int, *, seed: int) -> dict[Goal, float]:
    """Time-in-band of each mode's active phase in Experiment 02 on the held-out population;
    a mode without sessions (fewer than three in all) is left out."""
    people = ParticipantPopulation(HELD_OUT_POPULATION)
    results = evaluate_policy(policy, people, EXPERIMENT_02, sessions, seed=seed)
    return {
        EXP02_GOALS[row.goal]: row.time_in_band
        for row in results.summaries()
        if row.phase.endswith("/active")
    }


def bench_paired(
    args: argparse.Namespace, config: TrainConfig, gcrl: Policy, rules: Policy
) -> None:
    """Figure 3b: the shipped GCRL against the rules tuned per goal on the same episodes.

    Each of ``--paired`` episodes per goal is played by both (same person, same session seed),
    so the per-episode differences cancel who was drawn; the 95 % interval is 1.96 standard
    errors of their mean. Experiment 02 with ``--paired`` sessions per condition follows.
    """
    held_out = SampledParticipant(ParticipantPopulation(HELD_OUT_POPULATION), 100)
    seeds = range(5_000, 5_000 + args.paired)
    scored = scored_steps(config)
    gcrl_hits = episode_hits(gcrl, held_out, config, seeds=seeds)
    rules_hits = episode_hits(rules, held_out, config, seeds=seeds)
    print(f"3b. shipped GCRL - heuristic tuned per goal, {args.paired} paired episodes per goal")
    for goal in Goal:
        ours, theirs = gcrl_hits[goal] / scored, rules_hits[goal] / scored
        diff = ours - theirs
        half = 1.96 * float(np.std(diff, ddof=1)) / np.sqrt(len(diff))
        print(
            f"   {goal.name.lower():<6} GCRL {ours.mean():.3f}  rules {theirs.mean():.3f}  "
            f"difference {diff.mean():+.3f} +- {half:.3f}"
        )
    modes = {goal: mode for mode, goal in EXP02_GOALS.items()}
    for name, policy in (("GCRL", gcrl), ("rules", rules)):
        exp02 = exp02_time_in_band(policy, 3 * args.paired, seed=17)
        cells = "  ".join(f"{modes[goal]} {value:.3f}" for goal, value in exp02.items())
        print(f"   Experiment 02, {args.paired} sessions per condition, {name:<5} {cells}")


def bench_personalisation(args: argparse.Namespace, config: TrainConfig) -> None:
    """Figure 4: steps to the target (80 %) on new people, starting from the shipped policy."""
    shipped = load_policy("default")
    # The shipped config's mixture of participant families (0: the first family alone).
    families = PopulationConfig(latent_share=config.latent_share)
    people = ParticipantPopulation(HELD_OUT_POPULATION, families)
    print(
        "4. personalisation of the shipped policy on held-out people (target "
        f"{args.personalize_target:.2f} mean, {args.personalize_sessions} episodes per goal)"
    )
    minutes: list[float] = []
    for i in range(args.personalize):
        result = personalize(
            shipped,  # type: ignore[arg-type]
            people(100 + i),
            config,
            target=args.personalize_target,
            eval_participant=ParticipantPopulation(HELD_OUT_POPULATION, families)(100 + i),
            eval_sessions=args.personalize_sessions,
            max_steps=args.personalize_steps,
            eval_every=max(100, args.personalize_steps // 6),
            seed=i,
        )
        curve = " ".join(f"{step}:{value:.2f}" for step, value in result.curve)
        if result.steps_to_target is None or result.minutes_to_target is None:
            reached = f"not reached in {args.personalize_steps} steps"
        else:
            reached = (
                f"{result.steps_to_target} steps = {result.minutes_to_target:.1f} simulated min "
                f"({result.minutes_to_target / PAPER_ONLINE_MINUTES:.3f} of 000's 450 min)"
            )
            minutes.append(result.minutes_to_target)
        family = people.family(100 + i)
        print(f"   person p{100 + i} ({family}): {reached}; step:time-in-band {curve}")
    if minutes:
        print(
            f"   reached by {len(minutes)}/{args.personalize}; median {np.median(minutes):.1f} "
            f"simulated min vs 000's {PAPER_ONLINE_MINUTES:.0f} min"
        )


def _constant_time_in_band(
    config: TrainConfig, person: object, levels: tuple[int, ...], goal: Goal, seeds: range
) -> float:
    """Time-in-band of one constant setting, over fresh sessions (scored as the policies are)."""
    env = config.make_env(person, observation="paper")  # type: ignore[arg-type]
    hits: list[bool] = []
    for seed in seeds:
        env.reset(seed=seed, options={"goal": goal, "levels": BehaviorLevels(*levels)})
        for k in range(config.episode_steps):
            *_, info = env.step(KEEP)
            if k >= config.eval_settle_steps:
                hits.append(bool(info["in_band"]))
    return float(np.mean(hits))


def bench_ceiling(args: argparse.Namespace, config: TrainConfig) -> None:
    """Figure 5: what the best constant setting per person achieves, chosen with hindsight.

    Medium: for each held-out person, every setting of a grid (head 0-2, navigation 0-4,
    gesture and volume 0, 2, .., 10: 540 settings) held for one session, the 10 best held for 3
    more sessions, and the best of those scored on 5 fresh sessions. Low and high: the inactive
    and the maximal levels on the same 5 fresh sessions. A policy that must find the setting
    online cannot expect more, short of tracking the slow habituation drift.
    """
    people = ParticipantPopulation(HELD_OUT_POPULATION)
    grid = list(itertools.product(range(3), range(5), range(0, 11, 2), range(0, 11, 2)))
    fresh_seeds = range(400, 405)
    print(f"5. ceiling: each person's best constant setting (hindsight), {args.ceiling} people")
    extremes = {Goal.LOW: (0, 0, 0, 0), Goal.HIGH: (2, 4, 10, 10)}
    for goal, levels in extremes.items():
        fresh = [
            _constant_time_in_band(config, people(i), levels, goal, fresh_seeds)
            for i in range(args.ceiling)
        ]
        print(f"   {goal.name.lower():<6} levels {levels}: fresh sessions {np.mean(fresh):.2f}")
    chosen: list[float] = []
    fresh = []
    for i in range(args.ceiling):
        person = people(i)
        first = [
            _constant_time_in_band(config, person, s, Goal.MEDIUM, range(100, 101)) for s in grid
        ]
        top = [grid[j] for j in np.argsort(first)[-10:]]
        again = [
            _constant_time_in_band(config, person, s, Goal.MEDIUM, range(300, 303)) for s in top
        ]
        best = top[int(np.argmax(again))]
        chosen.append(max(first))
        fresh.append(_constant_time_in_band(config, person, best, Goal.MEDIUM, fresh_seeds))
    print(
        f"   medium best of {len(grid)} settings: {np.mean(chosen):.2f} on the session it was "
        f"chosen on, {np.mean(fresh):.2f} on fresh sessions "
        f"(per person {' '.join(f'{v:.2f}' for v in fresh)})"
    )


def bench_calm(args: argparse.Namespace) -> None:
    """Figure 6: ``bench.calm`` with this run's episode counts."""
    from bench.calm import main as calm_main

    calm_main(
        [
            "--paired",
            str(args.paired),
            "--exp02",
            str(args.exp02),
            "--tune-sessions",
            str(args.tune_sessions),
            "--people",
            str(args.calm_people),
        ]
        + (["--quick"] if args.quick else [])
    )


def bench_bounds(args: argparse.Namespace) -> None:
    """Figure 7: ``bench.calm_bounds`` with this run's people per family."""
    from bench.calm_bounds import main as bounds_main

    bounds_main(["--people", str(args.bounds_people)] + (["--quick"] if args.quick else []))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small budgets everywhere")
    parser.add_argument("--env-steps", type=int, default=3000)
    parser.add_argument("--train-steps", type=int, default=2000)
    parser.add_argument("--variant-steps", type=int, default=8000, help="0 skips the variants")
    parser.add_argument("--qlearning-steps", type=int, default=20000, help="0 skips it")
    parser.add_argument("--sessions", type=int, default=30, help="evaluation episodes per goal")
    parser.add_argument("--tune-sessions", type=int, default=24, help="tuning episodes per goal")
    parser.add_argument("--exp02", type=int, default=30, help="Experiment 02 sessions")
    parser.add_argument("--paired", type=int, default=100, help="paired episodes per goal")
    parser.add_argument("--personalize", type=int, default=3, help="people to personalise on")
    parser.add_argument("--personalize-steps", type=int, default=1200)
    parser.add_argument("--personalize-target", type=float, default=0.8)
    parser.add_argument("--personalize-sessions", type=int, default=6, help="per goal")
    parser.add_argument("--ceiling", type=int, default=6, help="people for the ceiling figure")
    parser.add_argument(
        "--only", default="1,2,3,4,5,6,7", help="the figures to run, e.g. 3,6 (3 includes 3b)"
    )
    parser.add_argument("--calm-people", type=int, default=100, help="figure 6: per family")
    parser.add_argument("--bounds-people", type=int, default=20, help="figure 7: per family")
    args = parser.parse_args(argv)
    if args.quick:
        args.env_steps, args.train_steps, args.variant_steps = 500, 500, 1000
        args.qlearning_steps, args.sessions, args.tune_sessions = 3000, 3, 2
        args.exp02, args.personalize, args.personalize_steps = 6, 1, 300
        args.paired = 4
        args.ceiling = 1
        args.calm_people = 4
    config = load_train_config()
    protocol = evaluation_protocol(config)
    sections: dict[str, Callable[[], None]] = {
        "1": lambda: bench_env(args.env_steps),
        "2": lambda: bench_training(args.train_steps, config),
        "3": lambda: bench_policies(args, protocol),
        "4": lambda: bench_personalisation(args, protocol),
        "5": lambda: bench_ceiling(args, protocol),
        "6": lambda: bench_calm(args),
        "7": lambda: bench_bounds(args),
    }
    chosen = [part.strip() for part in args.only.split(",") if part.strip()]
    unknown = [part for part in chosen if part not in sections]
    if unknown:
        parser.error(f"--only: no figure {', '.join(unknown)}; choose from {', '.join(sections)}")
    for key in chosen:
        section = sections[key]
        started = time.perf_counter()
        section()
        print(f"   ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
