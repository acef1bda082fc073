"""``regard train``: a tiny run through the CLI writes a loadable policy and resumes."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from regard.behavior.modulation.policy import load_policy
from regard.cli.main import build_app

pytest.importorskip("stable_baselines3")

TINY = """
seed = 3
steps = 300
episode_steps = 10
population_size = 4
eval_participants = 1
eval_every = 300
eval_settle_steps = 3
checkpoint_every = 150

[dqn]
learning_starts = 50
buffer_size = 2000
batch_size = 16
"""


def test_train_tiny_run_and_resume(tmp_path: Path) -> None:
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    out = tmp_path / "run"
    runner = CliRunner()
    result = runner.invoke(
        build_app(),
        ["train", "--config", str(config), "--population", "5", "--out", str(out), "--no-her"],
    )
    assert result.exit_code == 0, result.output
    assert "done: 300 steps" in result.output
    policy = load_policy(out / "policy.npz")
    assert policy.kind == "dqn"
    assert (out / "metrics.csv").read_text().count("\n") == 2
    again = runner.invoke(
        build_app(),
        ["train", "--config", str(config), "--out", str(out), "--steps", "400"],
    )
    assert again.exit_code == 0, again.output
    assert "resuming the checkpoint" in again.output
    assert "done: 400 steps" in again.output


def test_train_bad_config_is_a_clean_error(tmp_path: Path) -> None:
    config = tmp_path / "bad.toml"
    config.write_text('observation = "full"\n')
    result = CliRunner().invoke(build_app(), ["train", "--config", str(config)])
    assert result.exit_code == 2
    assert "TrainConfig.observation='full' is not one of" in result.output
