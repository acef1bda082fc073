"""``regard train`` with a ``[calm_rule]`` table writes the ensemble in its calm rule."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from regard.behavior.modulation.calm_policy import CalmPolicy
from regard.behavior.modulation.loading import load_policy

pytest.importorskip("stable_baselines3")


@pytest.mark.slow
def test_regard_train_with_a_calm_rule_table(tmp_path: Path) -> None:
    from regard.cli.main import build_app

    config = tmp_path / "tiny.toml"
    config.write_text(
        "seed = 1\nsteps = 300\nepisode_steps = 10\npopulation_size = 4\neval_participants = 1\n"
        "eval_every = 300\neval_settle_steps = 3\ncheckpoint_every = 300\nsnapshot_every = 100\n"
        "\n[dqn]\nlearning_starts = 50\nbuffer_size = 2000\nbatch_size = 16\nher = false\n"
        "\n[calm_rule]\npeople = 2\nepisodes = 1\nepisode_steps = 6\nsettle_steps = 2\n"
        "change_aim = 1.0\nsettled_aim = 1.0\n"
    )
    result = CliRunner().invoke(
        build_app(), ["train", "--config", str(config), "--population", "5", "--out",
                      str(tmp_path / "run")]
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "calm rule per goal (low " in result.output
    assert isinstance(load_policy(tmp_path / "run" / "calm_policy.npz"), CalmPolicy)
