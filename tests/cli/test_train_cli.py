"""``regard train``: a tiny run through the CLI writes a loadable policy and resumes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from regard.behavior.modulation.loading import load_policy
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


@pytest.mark.slow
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
        ["train", "--config", str(config), "--out", str(out), "--steps", "400", "--no-her"],
    )
    assert again.exit_code == 0, again.output
    assert "resuming the checkpoint" in again.output
    assert "done: 400 steps" in again.output
    other = runner.invoke(  # HER's buffer is another model: a clear error, not a crash
        build_app(), ["train", "--config", str(config), "--out", str(out), "--steps", "500"]
    )
    assert other.exit_code == 2
    assert "trained with another model configuration: dqn.her False (now True)" in " ".join(
        other.stderr.split()
    )


@pytest.mark.slow
def test_train_twice_in_fresh_processes_writes_the_same_policy(tmp_path: Path) -> None:
    """``regard train`` is reproducible across processes (other hash seeds): the same config,
    seed and population give the same Q-weights."""
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    regard = Path(sys.executable).with_name("regard")
    command = [str(regard), "train", "--config", str(config), "--population", "5", "--steps", "150"]
    weights = []
    for run, hash_seed in (("one", "1"), ("two", "2")):
        out = tmp_path / run
        subprocess.run(
            [*command, "--out", str(out)],
            check=True,
            capture_output=True,
            env={**os.environ, "PYTHONHASHSEED": hash_seed},
            timeout=300,
        )
        policy = load_policy(out / "policy.npz")
        weights.append([a for layer in policy.layers for a in layer])  # type: ignore[attr-defined]
    for first, second in zip(*weights, strict=True):
        np.testing.assert_array_equal(first, second)


@pytest.mark.slow
def test_train_bad_config_is_a_clean_error(tmp_path: Path) -> None:
    config = tmp_path / "bad.toml"
    config.write_text('observation = "full"\n')
    result = CliRunner().invoke(build_app(), ["train", "--config", str(config)])
    assert result.exit_code == 2
    assert "TrainConfig.observation='full' is not one of" in result.output


@pytest.mark.slow
def test_train_several_runs_in_processes_pools_them(tmp_path: Path) -> None:
    """``--runs 2 --jobs 2``: two seeds trained at once in ``run_0`` and ``run_1``, pooled."""
    config = tmp_path / "two.toml"
    config.write_text(TINY.replace("seed = 3", "seed = 3\nsnapshot_every = 100"))
    out = tmp_path / "two"
    argv = ["train", "--config", str(config), "--out", str(out), "--no-her", "--runs", "2"]
    result = CliRunner().invoke(build_app(), [*argv, "--jobs", "2"])
    assert result.exit_code == 0, result.output
    assert "run 0: done: 300 steps" in result.output
    assert "run 1: done: 300 steps" in result.output
    assert "ensemble of 2 runs" in result.output
    ensemble = load_policy(out / "ensemble_policy.npz")
    assert ensemble.meta["member_seeds"] == [3, 3, 4, 4]
    assert load_policy(out / "run_1" / "policy.npz").meta["seed"] == 4
    again = CliRunner().invoke(build_app(), argv)
    assert again.exit_code == 0, again.output
    assert "resuming runs [0, 1]" in again.output


@pytest.mark.slow
@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_pauses_the_runs_with_their_checkpoints(tmp_path: Path, jobs: str) -> None:
    """Ctrl-C (SIGINT to the terminal's whole process group, run processes included) pauses
    every run at its current step with a checkpoint, says how to resume, and exits 130."""
    config = tmp_path / "long.toml"
    config.write_text(
        TINY.replace("steps = 300", "steps = 200000\nruns = 2\nsnapshot_every = 100")
        .replace("eval_every = 300", "eval_every = 100000")
        .replace("checkpoint_every = 150", "checkpoint_every = 100000")
    )
    out = tmp_path / "out"
    code = (
        "import signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
        "from regard.cli.main import main; sys.argv[0] = 'regard'; main()"
    )
    argv = ["train", "--config", str(config), "--out", str(out), "--no-her", "--jobs", jobs]
    process = subprocess.Popen(
        [sys.executable, "-c", code, *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        first = out / "run_0" / "snapshots" / "step_0000100.npz"
        deadline = time.monotonic() + 240
        while not first.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert first.exists(), "no snapshot written"
        os.killpg(process.pid, signal.SIGINT)
        output, _ = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == 130, output
    assert "SIGINT: paused with a checkpoint" in output
    assert "the same command resumes" in output
    state = json.loads((out / "run_0" / "checkpoint" / "state.json").read_text())
    assert 100 <= state["steps"] < 200000
    assert not (out / "ensemble_policy.npz").exists()
    if jobs == "1":
        assert "1 run(s) not begun" in output
        assert not (out / "run_1" / "checkpoint").exists()
    else:
        assert "run 1: paused" in output
