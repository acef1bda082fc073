"""A run's snapshot ensemble against its single networks (000 §III-B's goal-conditioned DQN).

Given the directory of a finished ``regard train`` run, this scores on fresh episodes:

- ``best_policy.npz``: the one snapshot the run's model selection picked (the best of its
  evaluations, so its recorded score is the maximum of many noisy ones);
- ``policy.npz``: the final network;
- ``ensemble_policy.npz``: the Q-values averaged over the snapshots of the second half
  (:mod:`regard.behavior.modulation.ensemble`);
- the same snapshots' weight average (one network; what fine-tuning starts from);

each on the selection people (population 0, participants 10000.., ``--selection`` episodes
per goal on seeds no evaluation of the run used) and on held-out population 1 with
``bench/gcrl.py``'s protocol (30 one-minute episodes per goal, Experiment 02 with n = 30, and
how restless the policy is), in one-minute episodes whatever the run trained on. Last, the
cost of acting: microseconds per ``act`` of the ensemble against one of its networks.

Given the directory of a run of several seeds pooled (``run_K`` folders,
:mod:`regard.behavior.modulation.multi_run`), it scores each run's snapshot ensemble and the
pooled one instead, with the cost of acting of the pool.

Run: ``.venv/bin/python -m bench.ensemble runs/default`` (after ``regard train --population 0
--out runs/default``), or on any single run folder.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from bench.gcrl import (
    HELD_OUT_POPULATION,
    TRAIN_POPULATION,
    evaluation_protocol,
    exp02_time_in_band,
    restlessness,
)
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.participants import SampledParticipant
from regard.behavior.modulation.policy import Policy
from regard.behavior.modulation.training import (
    TrainConfig,
    evaluate_time_in_band,
    load_train_config,
)
from regard.sim import ParticipantPopulation, PopulationConfig

SELECTION_SEED = 777
"""Episode seeds of the selection re-score (the run's own evaluations use seed + 1,000,003)."""


def _cells(values: dict[Goal, float]) -> str:
    """Low, medium, high and their mean; a goal without sessions prints as nan."""
    row = [values.get(g, float("nan")) for g in Goal]
    return " ".join(f"{v:5.2f}" for v in row) + f" {np.mean(row):5.3f}"


def _act_us(policy: Policy, observation: dict[str, np.ndarray], repeats: int) -> float:
    started = time.perf_counter()
    for _ in range(repeats):
        policy.act(observation)
    return (time.perf_counter() - started) / repeats * 1e6


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="a finished regard train --out directory")
    parser.add_argument("--selection", type=int, default=100, help="episodes per goal")
    parser.add_argument("--sessions", type=int, default=30, help="population-1 episodes per goal")
    parser.add_argument("--exp02", type=int, default=30, help="Experiment 02 sessions")
    args = parser.parse_args(argv)
    config: TrainConfig = evaluation_protocol(load_train_config(args.run / "config.toml"))
    ensemble = load_policy(args.run / "ensemble_policy.npz")
    if not isinstance(ensemble, QEnsemblePolicy):
        raise SystemExit(f"{args.run / 'ensemble_policy.npz'} is not a snapshot ensemble")
    steps = ensemble.meta.get("member_steps", [])
    runs = sorted(args.run.glob("run_*/ensemble_policy.npz"))
    policies: list[tuple[str, Policy]]
    if runs:
        policies = [(f"{path.parent.name} ensemble", load_policy(path)) for path in runs]
        policies.append((f"pooled ({len(runs)} runs, {ensemble.size})", ensemble))
    else:
        policies = [
            ("best single snapshot", load_policy(args.run / "best_policy.npz")),
            ("final network", load_policy(args.run / "policy.npz")),
            (f"snapshot ensemble ({ensemble.size})", ensemble),
            ("weight average (same)", ensemble.averaged()),
        ]
    print(
        f"run {args.run}: ensemble of {ensemble.size} snapshots"
        + (f" from {len(runs)} runs" if runs else "")
        + f", steps {steps[0] if steps else '?'}..{steps[-1] if steps else '?'}"
    )
    # The run's own mixture of participant families (latent_share 0: the first family alone).
    families = PopulationConfig(latent_share=config.latent_share)
    selection = SampledParticipant(
        ParticipantPopulation(TRAIN_POPULATION, families),
        10 * args.selection,
        offset=config.eval_offset,
    )
    held_out = SampledParticipant(ParticipantPopulation(HELD_OUT_POPULATION, families), 100)
    print(
        f"   {'policy':<26} | selection ({args.selection}/goal) low med high mean | "
        f"population {HELD_OUT_POPULATION} low med high mean | Exp 02 low med high mean | "
        "change undo"
    )
    for name, policy in policies:
        chosen = evaluate_time_in_band(
            policy, selection, config, sessions=args.selection, seed=SELECTION_SEED
        )
        held = evaluate_time_in_band(policy, held_out, config, sessions=args.sessions, seed=1234)
        exp02 = exp02_time_in_band(policy, args.exp02, seed=5)
        change, undo = restlessness(policy, held_out, config, args.sessions, seed=1234)
        print(
            f"   {name:<26} | {_cells(chosen):>37} | {_cells(held):>33} | {_cells(exp02):>24} | "
            f"{change:5.2f} {undo:5.2f}"
        )
    env = config.make_env(held_out)
    observation, _ = env.reset(seed=0)
    single = ensemble.members()[-1]
    repeats = 2_000
    for policy in (single, ensemble):  # warm up
        _act_us(policy, observation, 100)
    one, many = _act_us(single, observation, repeats), _act_us(ensemble, observation, repeats)
    print(
        f"   act: ensemble {many:.1f} us, one network {one:.1f} us ({many / one:.1f}x; "
        f"{ensemble.size} networks)"
    )


if __name__ == "__main__":
    main()
