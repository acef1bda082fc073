"""Several training runs pooled into one ensemble: the same networks as the single runs of
their seeds, in this process or in processes of their own, and resumed without training."""

from __future__ import annotations

import dataclasses
import functools
import json
from pathlib import Path

import numpy as np
import pytest

from regard.behavior.modulation.checkpoint import has_checkpoint
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.multi_run import (
    RunFailed,
    pooled_ensemble,
    run_config,
    run_dir,
    train_runs,
)
from regard.behavior.modulation.training import (
    DQNConfig,
    TrainConfig,
    Trainer,
    TrainProgress,
    load_train_config,
)
from regard.cli.train_sim import simulated_people
from regard.errors import ConfigError, DataFormatError
from regard.types import Participant

pytest.importorskip("stable_baselines3")

TWO = TrainConfig(
    seed=4,
    runs=2,
    steps=300,
    episode_steps=10,
    population_size=3,
    eval_every=300,
    eval_participants=1,
    eval_settle_steps=3,
    checkpoint_every=300,
    snapshot_every=100,
    dqn=DQNConfig(learning_starts=100, buffer_size=2_000, batch_size=16, net_arch=(8,), her=False),
)
PEOPLE = functools.partial(simulated_people, 7)


def _arrays(policy: QEnsemblePolicy) -> list[np.ndarray]:
    return [*policy.weights, *policy.biases]


def test_run_configs_count_the_seeds_on() -> None:
    assert run_config(TWO, 1) == dataclasses.replace(TWO, seed=5, runs=1)
    with pytest.raises(ConfigError, match="run 2 is outside the 2 runs"):
        run_config(TWO, 2)
    with pytest.raises(ConfigError, match="runs=0 must be >= 1"):
        dataclasses.replace(TWO, runs=0)
    with pytest.raises(ConfigError, match="jobs must be >= 1"):
        train_runs(TWO, PEOPLE, Path("unused"), jobs=0)


@pytest.mark.slow
@pytest.mark.usefixtures("deterministic_torch")
def test_two_runs_pool_the_networks_of_their_seeds(tmp_path: Path) -> None:
    told: list[tuple[int, int]] = []

    def progress(k: int, state: TrainProgress) -> None:
        told.append((k, state.step))

    pooled = train_runs(TWO, PEOPLE, tmp_path / "two", progress=progress)
    assert [r.steps for r in pooled.runs] == [300, 300] and not pooled.paused
    assert (0, 300) in told and (1, 300) in told
    assert pooled.ensemble_policy_path == tmp_path / "two" / "ensemble_policy.npz"
    ensemble = load_policy(pooled.ensemble_policy_path)
    assert isinstance(ensemble, QEnsemblePolicy)
    assert ensemble.meta["member_seeds"] == [4, 4, 5, 5]
    assert ensemble.meta["member_steps"] == [200, 300, 200, 300]
    assert pooled.ensemble_score is not None
    assert load_train_config(tmp_path / "two" / "config.toml") == TWO
    # the single runs of seeds 4 and 5 give the same networks, in the same order
    singles = []
    for k in range(2):
        config = run_config(TWO, k)
        trainee, held_out = PEOPLE(config)
        result = Trainer(config, trainee, tmp_path / f"single{k}", eval_participant=held_out)
        single = result.train().ensemble_policy_path
        assert single is not None
        singles.append(load_policy(single))
    members = [m for single in singles for m in single.members()]  # type: ignore[attr-defined]
    assert not np.array_equal(members[0].layers[0][0], members[2].layers[0][0])  # two seeds
    assert ensemble.size == len(members) == 4
    for got, want in zip(ensemble.members(), members, strict=True):
        for (w, b), (w2, b2) in zip(got.layers, want.layers, strict=True):
            np.testing.assert_array_equal(w, w2)
            np.testing.assert_array_equal(b, b2)
    # resumed, the finished runs train nothing and pool the same ensemble
    again = train_runs(TWO, PEOPLE, tmp_path / "two")
    assert [r.steps for r in again.runs] == [300, 300]
    assert all(not r.metrics for r in again.runs)
    assert again.ensemble_policy_path is not None
    resumed = load_policy(again.ensemble_policy_path)
    assert isinstance(resumed, QEnsemblePolicy)
    for a, b in zip(_arrays(resumed), _arrays(ensemble), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.slow
@pytest.mark.usefixtures("deterministic_torch")
def test_runs_in_processes_of_their_own_give_the_same_networks(tmp_path: Path) -> None:
    here = train_runs(TWO, PEOPLE, tmp_path / "here")
    told: list[int] = []
    there = train_runs(
        TWO, PEOPLE, tmp_path / "there", jobs=2, progress=lambda k, _state: told.append(k)
    )
    assert sorted(set(told)) == [0, 1]
    assert here.ensemble_policy_path is not None and there.ensemble_policy_path is not None
    a, b = load_policy(here.ensemble_policy_path), load_policy(there.ensemble_policy_path)
    assert isinstance(a, QEnsemblePolicy) and isinstance(b, QEnsemblePolicy)
    for x, y in zip(_arrays(a), _arrays(b), strict=True):
        np.testing.assert_array_equal(x, y)
    assert here.ensemble_score == there.ensemble_score


def test_no_pool_while_a_run_has_no_snapshots(tmp_path: Path) -> None:
    assert pooled_ensemble(TWO, tmp_path) is None
    (run_dir(tmp_path, 0) / "snapshots").mkdir(parents=True)
    assert pooled_ensemble(dataclasses.replace(TWO, ensemble_from=None), tmp_path) is None


def _people_but_seed_5(config: TrainConfig) -> tuple[Participant, Participant | None]:
    """The test's people, except that run of seed 5 cannot be set up (picklable: spawned
    processes import it)."""
    if config.seed == 5:
        raise DataFormatError("no such participants", path=Path("people.csv"))
    return PEOPLE(config)


def test_a_stop_request_pauses_the_run_and_begins_no_other(tmp_path: Path) -> None:
    asked: list[int] = []

    def stop() -> bool:
        asked.append(1)
        return len(asked) > 150

    paused = train_runs(TWO, PEOPLE, tmp_path, stop=stop)
    assert paused.paused and paused.ensemble_policy_path is None
    assert [run.paused for run in paused.runs] == [True]
    assert 100 <= paused.runs[0].steps < TWO.steps
    assert has_checkpoint(run_dir(tmp_path, 0) / "checkpoint")
    assert not run_dir(tmp_path, 1).exists()
    resumed = train_runs(TWO, PEOPLE, tmp_path)
    assert not resumed.paused and resumed.ensemble_policy_path is not None
    assert [run.steps for run in resumed.runs] == [TWO.steps, TWO.steps]


def test_a_failing_run_is_named_with_its_seed(tmp_path: Path) -> None:
    with pytest.raises(RunFailed, match=r"run 1 \(seed 5\) failed: DataFormatError") as failed:
        train_runs(TWO, _people_but_seed_5, tmp_path)
    assert failed.value.run == 1 and failed.value.seed == 5
    assert isinstance(failed.value.error, DataFormatError)
    assert has_checkpoint(run_dir(tmp_path, 0) / "checkpoint")  # run 0 had finished


@pytest.mark.slow
def test_a_run_failing_in_its_process_pauses_the_others_at_once(tmp_path: Path) -> None:
    """Run 1 fails as it starts; run 0, far from done (200,000 steps), is paused with its
    checkpoint instead of training on until it ends, and the error names run 1."""
    long = dataclasses.replace(TWO, steps=200_000, checkpoint_every=100_000, eval_every=100_000)
    with pytest.raises(RunFailed, match=r"run 1 \(seed 5\) failed: DataFormatError"):
        train_runs(long, _people_but_seed_5, tmp_path, jobs=2)
    state = json.loads((run_dir(tmp_path, 0) / "checkpoint" / "state.json").read_text())
    assert 0 < state["steps"] < long.steps
