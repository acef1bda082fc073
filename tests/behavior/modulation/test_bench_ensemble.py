"""bench/ensemble.py runs on a finished training run and prints every row."""

from __future__ import annotations

from pathlib import Path

import pytest

from regard.behavior.modulation.sb3_dqn import DQNConfig
from regard.behavior.modulation.training import TrainConfig, Trainer
from tests.behavior.modulation.doubles import ScriptedParticipant

pytest.importorskip("stable_baselines3")

pytestmark = pytest.mark.usefixtures("deterministic_torch")


@pytest.mark.slow
def test_bench_ensemble_scores_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from bench.ensemble import main

    config = TrainConfig(
        steps=400,
        episode_steps=10,
        eval_settle_steps=3,
        eval_every=200,
        eval_participants=1,
        checkpoint_every=10_000,
        snapshot_every=100,
        dqn=DQNConfig(learning_starts=50, batch_size=16, net_arch=(8,), buffer_size=1_000),
    )
    person = ScriptedParticipant(weights=(1.0, 1.0, 0.0, 0.0))
    Trainer(config, person, tmp_path, eval_participant=person).train()
    main([str(tmp_path), "--selection", "1", "--sessions", "1", "--exp02", "3"])
    printed = capsys.readouterr().out
    assert "ensemble of 3 snapshots, steps 200..400" in printed
    for row in ("best single snapshot", "final network", "snapshot ensemble (3)", "weight average"):
        assert row in printed
    assert "act: ensemble" in printed


@pytest.mark.slow
def test_bench_ensemble_scores_pooled_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import functools

    from bench.ensemble import main

    from regard.behavior.modulation.multi_run import train_runs
    from regard.cli.train_sim import simulated_people

    config = TrainConfig(
        runs=2,
        steps=300,
        episode_steps=10,
        eval_settle_steps=3,
        eval_every=300,
        eval_participants=1,
        population_size=2,
        checkpoint_every=10_000,
        snapshot_every=100,
        dqn=DQNConfig(learning_starts=50, batch_size=16, net_arch=(8,), buffer_size=1_000),
    )
    train_runs(config, functools.partial(simulated_people, 3), tmp_path)
    main([str(tmp_path), "--selection", "1", "--sessions", "1", "--exp02", "3"])
    printed = capsys.readouterr().out
    assert "ensemble of 4 snapshots from 2 runs, steps 200..300" in printed
    for row in ("run_0 ensemble", "run_1 ensemble", "pooled (2 runs, 4)", "act: ensemble"):
        assert row in printed
