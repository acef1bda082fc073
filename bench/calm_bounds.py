"""What bounds time in band on the simulated people: fixed levels, an oracle, the score's noise.

For each participant family (held-out population 1, as ``bench/calm.py``) and ``--people``
people of it, every setting of a grid (head 0-2, navigation 0/2/4, gesture and volume
0/5/10: 81 settings) is held for one minute from the first step, the first 20 s not scored
(the figure-3b scoring, without the random start):

- **population's best fixed setting**: per goal, the one setting that is best on average over
  the people (chosen on the choosing sessions, scored on fresh ones);
- **oracle**: per goal and person, the person's own best setting, chosen on ``--choose``
  sessions and scored on ``--fresh`` other sessions; a controller that knew the person in
  advance and never moved. The same setting scored on the latent engagement (mapped to the
  DGEI scale as in ``bench/calm.py``) says how much of the gap is the score's noise;
- **in-sample**: the best setting's score on the sessions it was chosen on (optimistic).

Then the **oracle controller** under the figure-3b protocol itself (random start levels, the
first 20 s not scored), on the same people: straight to the population's best setting, and
straight to each person's own best setting (one unit per dimension per step, then held),
beside the shipped policy (and any ``--policy``) on the same episodes.

With ``--mechanisms`` the response family is measured again with annoyance off (at fixed levels
only the loud calls annoy; the habituation of the orienting response needs changes, so it
costs nothing here). Last, what the highest score of each person is when their attention is
saturated: the latent engagement at the maximal levels on the DGEI scale.

Run: ``.venv/bin/python -m bench.calm_bounds`` (``--quick`` for a smoke run).
"""

from __future__ import annotations

import argparse
import itertools
import time
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from bench.calm import (
    HELD_OUT_POPULATION,
    MIXTURE,
    family_people,
    latent_calibration,
    latent_measure,
)
from bench.gcrl import evaluation_protocol
from regard.behavior.modulation.actions import KEEP, LEVEL_HIGH, delta_to_action
from regard.behavior.modulation.calm import calm_episodes
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.participants import SampledParticipant
from regard.behavior.modulation.policy import Observation, Policy
from regard.behavior.modulation.training import TrainConfig, load_train_config
from regard.sim import ParticipantPopulation, PopulationConfig
from regard.types import BehaviorLevels, Participant

GRID: tuple[tuple[int, int, int, int], ...] = tuple(
    itertools.product(range(3), (0, 2, 4), (0, 5, 10), (0, 5, 10))
)
"""The settings tried: 81 of the 3 x 5 x 11 x 11 level combinations."""

F64 = npt.NDArray[np.float64]


def _one(person: Participant) -> Callable[[int], Participant]:
    return lambda _i: person


def held_setting(
    person: Participant,
    config: TrainConfig,
    levels: tuple[int, ...],
    seeds: range,
    calibration: tuple[F64, F64],
) -> tuple[F64, F64]:
    """(score in band, latent in band) per goal, shares over ``seeds`` sessions at ``levels``."""
    sampler = SampledParticipant(_one(person), 1)
    latent = latent_measure(sampler, calibration)
    env = config.make_env(sampler, observation="paper")
    bands = config.bands
    hits = np.zeros(len(Goal))
    latent_hits = np.zeros(len(Goal))
    scored = 0
    for seed in seeds:
        env.reset(seed=seed, options={"levels": BehaviorLevels(*levels), "goal": Goal.LOW})
        for step in range(config.episode_steps):
            *_, info = env.step(KEEP)
            if step < config.eval_settle_steps:
                continue
            t1 = float(info["t"])
            score = float(info["score"])
            z = latent(t1 - config.step_s, t1)
            scored += 1
            for goal in Goal:
                hits[goal] += bands.contains(goal, score)
                latent_hits[goal] += bands.contains(goal, z)
    return hits / scored, latent_hits / scored


def family_bounds(
    people: Callable[[int], Participant],
    n: int,
    config: TrainConfig,
    calibration: tuple[F64, F64],
    choose: range,
    fresh: range,
) -> dict[str, F64]:
    """Per goal: the population's best fixed setting, the oracle (score and latent), in-sample."""
    chosen = np.zeros((n, len(GRID), len(Goal)))
    for j in range(n):
        person = people(j)
        for s, levels in enumerate(GRID):
            chosen[j, s] = held_setting(person, config, levels, choose, calibration)[0]
    population_best = chosen.mean(axis=0).argmax(axis=0)  # per goal
    oracle = np.zeros((n, len(Goal)))
    oracle_latent = np.zeros((n, len(Goal)))
    common = np.zeros((n, len(Goal)))
    for j in range(n):
        person = people(j)
        cache: dict[int, tuple[F64, F64]] = {}
        for goal in Goal:
            for target, index in (
                ("oracle", int(chosen[j, :, goal].argmax())),
                ("common", int(population_best[goal])),
            ):
                if index not in cache:
                    cache[index] = held_setting(person, config, GRID[index], fresh, calibration)
                score, latent = cache[index]
                if target == "oracle":
                    oracle[j, goal], oracle_latent[j, goal] = score[goal], latent[goal]
                else:
                    common[j, goal] = score[goal]
    return {
        "own_levels": chosen.argmax(axis=1),  # (people, goal): index into GRID
        "common": common.mean(axis=0),
        "common_levels": population_best,
        "oracle": oracle.mean(axis=0),
        "oracle_latent": oracle_latent.mean(axis=0),
        "oracle_reach": (oracle >= 0.8).mean(axis=0),
        "in_sample": chosen.max(axis=1).mean(axis=0),
    }


class StraightTo:
    """The oracle controller: from wherever the episode starts, move every level one unit per
    step towards the target setting of this person and goal (the fastest approach the 81
    actions allow), then hold it. It reads the levels from the ``"rich"`` observation."""

    kind = "oracle"
    observation_mode = "rich"

    def __init__(self, target: Callable[[Goal], tuple[int, ...]]) -> None:
        self.target = target

    def act(self, observation: Observation) -> int:
        goal = Goal(int(np.argmax(np.asarray(observation["desired_goal"])[: len(Goal)])))
        levels = np.rint(np.asarray(observation["observation"])[3:7] * LEVEL_HIGH)
        delta = np.sign(np.asarray(self.target(goal)) - levels).astype(int)
        return delta_to_action(tuple(int(d) for d in delta))

    def reset(self) -> None:
        """Stateless."""

    def save(self, path: object) -> None:  # pragma: no cover - never saved
        raise NotImplementedError


def protocol_oracles(
    people: Callable[[int], Participant],
    n: int,
    own: npt.NDArray[np.int64],
    common: npt.NDArray[np.int64],
    config: TrainConfig,
    episodes: int,
    others: dict[str, Policy],
) -> dict[str, list[float]]:
    """Time in band per goal under the figure-3b protocol (random start, 20 s not scored) on
    the same ``n`` people: straight to the population's best setting, straight to the person's
    own best one, and ``others`` (the same episodes)."""
    sampler = SampledParticipant(people, n)

    def own_target(goal: Goal) -> tuple[int, ...]:
        return GRID[int(own[sampler.index, goal])]

    def common_target(goal: Goal) -> tuple[int, ...]:
        return GRID[int(common[goal])]

    policies: dict[str, Policy] = {
        "straight to the population's best": StraightTo(common_target),  # type: ignore[dict-item]
        "straight to the own best (oracle)": StraightTo(own_target),  # type: ignore[dict-item]
        **others,
    }
    seeds = range(5_000, 5_000 + episodes)
    out = {}
    for name, policy in policies.items():
        records = calm_episodes(policy, sampler, config, seeds=seeds)
        out[name] = [records[g].time_in_band for g in Goal] + [
            float(np.mean([records[g].change_rate for g in Goal]))
        ]
    return out


def saturated_scores(
    people: Callable[[int], Participant], n: int, calibration: tuple[F64, F64]
) -> F64:
    """Each person's latent engagement at the maximal levels after 20-60 s, on the DGEI scale."""
    shares, scores = calibration
    top = BehaviorLevels(2, 4, 10, 10)
    out = []
    for j in range(n):
        person = people(j)
        person.reset(np.random.default_rng([99, j]))
        person.respond(top, 0.0, 60.0)
        attention_at = getattr(person, "attention_at", None)
        if attention_at is None:
            continue
        a = float(np.mean([attention_at(t) for t in np.linspace(20.0, 60.0, 9)]))
        out.append(float(np.interp(a, shares, scores)))
    return np.asarray(out)


def _print(name: str, bounds: dict[str, F64]) -> None:
    def cells(key: str) -> str:
        return " / ".join(f"{v:.2f}" for v in bounds[key])

    levels = " ".join(str(GRID[int(i)]).replace(" ", "") for i in bounds["common_levels"])
    print(f"   {name}")
    print(f"     population's best fixed setting   {cells('common')}   ({levels})")
    print(f"     oracle: own best setting (fresh)  {cells('oracle')}")
    print(f"       the same on latent engagement   {cells('oracle_latent')}")
    print(f"       people whose oracle >= 0.80     {cells('oracle_reach')}")
    print(f"     in-sample best (optimistic)       {cells('in_sample')}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--people", type=int, default=20, help="people per family")
    parser.add_argument("--choose", type=int, default=2, help="sessions to choose a setting on")
    parser.add_argument("--fresh", type=int, default=4, help="sessions to score it on")
    parser.add_argument("--mechanisms", action="store_true", help="also without annoyance etc.")
    parser.add_argument("--episodes", type=int, default=60, help="protocol episodes per goal")
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="NAME=PATH",
        help="a policy to score on the protocol episodes too (repeatable)",
    )
    parser.add_argument("--quick", action="store_true", help="small budgets")
    args = parser.parse_args(argv)
    if args.quick:
        args.people, args.choose, args.fresh, args.episodes = 1, 1, 1, 2
    started = time.perf_counter()
    config = evaluation_protocol(load_train_config())
    calibration = latent_calibration(sessions=1 if args.quick else 4)
    choose = range(800, 800 + args.choose)
    fresh = range(900, 900 + args.fresh)
    held_out = ParticipantPopulation(HELD_OUT_POPULATION, PopulationConfig(latent_share=MIXTURE))
    unseen = ParticipantPopulation(
        HELD_OUT_POPULATION, PopulationConfig(latent_share=0.0, switching_share=1.0)
    )
    families: dict[str, Callable[[int], Participant]] = {
        "response": family_people(held_out, "response", args.people),
        "latent": family_people(held_out, "latent", args.people),
        "switching": family_people(unseen, "switching", args.people),
    }
    if args.mechanisms:
        plain = PopulationConfig(annoyance_range=(0.0, 0.0), loudness_annoyance_range=(0.0, 0.0))
        families["response, no annoyance"] = family_people(
            ParticipantPopulation(HELD_OUT_POPULATION, plain), "response", args.people
        )
    print(
        f"7. bounds at fixed levels ({args.people} people per family, {len(GRID)} settings, "
        f"chosen on {args.choose} sessions, scored on {args.fresh} fresh ones; low / medium / "
        "high)"
    )
    others: dict[str, Policy] = {"GCRL shipped": load_policy("default")}
    for item in args.policy:
        name, _, path = item.partition("=")
        others[name] = load_policy(path)
    for name, people in families.items():
        bounds = family_bounds(people, args.people, config, calibration, choose, fresh)
        _print(name, bounds)
        scored = protocol_oracles(
            people,
            args.people,
            bounds["own_levels"].astype(np.int64),
            bounds["common_levels"].astype(np.int64),
            config,
            args.episodes,
            others,
        )
        print(f"     the figure-3b protocol, {args.episodes} episodes per goal (and change):")
        for policy, cells in scored.items():
            row = " / ".join(f"{v:.2f}" for v in cells[:3])
            print(f"       {policy:<36} {row}  ({cells[3]:.2f})")
    high_low = config.bands.band(Goal.HIGH)[0]
    for name, people in families.items():
        top = saturated_scores(people, args.people, calibration)
        if top.size:
            print(
                f"   {name}: latent at the maximal levels on the DGEI scale, median "
                f"{np.median(top):.0f}, {np.mean(top >= high_low + 10):.2f} of people at "
                f">= {high_low + 10:.0f} (the high band starts at {high_low:.0f})"
            )
    print(f"   ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
