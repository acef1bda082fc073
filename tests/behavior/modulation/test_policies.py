"""The Policy interface, the policy file format, load_policy and the baselines."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

from regard.behavior.modulation.actions import KEEP, N_ACTIONS, action_to_delta, delta_to_action
from regard.behavior.modulation.calm_policy import CalmConfig, CalmPolicy
from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.env import GazeModulationEnv
from regard.behavior.modulation.goals import Goal, GoalBands
from regard.behavior.modulation.heuristic import HeuristicConfig, HeuristicPolicy
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.policy import (
    Policy,
    default_policy_path,
    write_policy_file,
)
from regard.behavior.modulation.qlearning import QTablePolicy, train_qlearning
from regard.behavior.modulation.random_policy import RandomPolicy
from regard.behavior.modulation.reward import achieved_goal_vector, desired_goal_vector
from regard.errors import ConfigError, DataFormatError
from tests.behavior.modulation.doubles import FractionEstimator, ScriptedParticipant


def _obs(score: float, goal: Goal, mode: str = "rich") -> dict[str, np.ndarray]:
    bands = GoalBands()
    size = 3 if mode == "paper" else 9
    return {
        "observation": np.zeros(size, dtype=np.float32),
        "achieved_goal": achieved_goal_vector(score, score, bands),
        "desired_goal": desired_goal_vector(goal, bands),
    }


def _mlp(rng: np.random.Generator, mode: str = "rich") -> DQNPolicy:
    n_in = 10 + (3 if mode == "paper" else 9)
    return DQNPolicy(
        [
            (rng.normal(size=(8, n_in)), rng.normal(size=8)),
            (rng.normal(size=(81, 8)), rng.normal(size=81)),
        ],
        mode,
        {"seed": 3},
    )


@pytest.mark.parametrize(
    ("score", "goal", "expected"),
    [
        pytest.param(10.0, Goal.HIGH, 80, id="below-high-band-up"),
        pytest.param(90.0, Goal.LOW, 0, id="above-low-band-down"),
        pytest.param(50.0, Goal.MEDIUM, KEEP, id="in-band-keep"),
        pytest.param(34.0, Goal.MEDIUM, KEEP, id="band-edge-keep"),
        pytest.param(20.0, Goal.MEDIUM, 80, id="below-medium-up"),
    ],
)
def test_heuristic_rules(score: float, goal: Goal, expected: int) -> None:
    assert HeuristicPolicy().act(_obs(score, goal)) == expected


def test_heuristic_deadband_and_dimensions() -> None:
    policy = HeuristicPolicy(HeuristicConfig(up=(0, 0, 1, 1), down=(-1, 0, 0, 0), deadband=0.5))
    # Medium band [34, 66], G* = 50, keep zone 50 +- 8.
    assert policy.act(_obs(40.0, Goal.MEDIUM)) == delta_to_action((0, 0, 1, 1))
    assert policy.act(_obs(60.0, Goal.MEDIUM)) == delta_to_action((-1, 0, 0, 0))
    assert policy.act(_obs(55.0, Goal.MEDIUM)) == KEEP


def test_heuristic_config_checks() -> None:
    with pytest.raises(ConfigError, match=r"HeuristicConfig.deadband=1.5 is outside 0..1"):
        HeuristicConfig(deadband=1.5)
    with pytest.raises(ConfigError, match="four values"):
        HeuristicConfig(up=(2, 0, 0, 0))


def test_random_policy_is_seeded_and_covers_the_actions() -> None:
    a, b = RandomPolicy(seed=5), RandomPolicy(seed=5)
    obs = _obs(50.0, Goal.LOW)
    first = [a.act(obs) for _ in range(500)]
    assert first == [b.act(obs) for _ in range(500)]
    assert len(set(first)) > 70 and all(0 <= x < N_ACTIONS for x in first)
    a.reset()
    assert [a.act(obs) for _ in range(500)] == first


def test_mlp_forward_by_hand() -> None:
    n_in = 10 + 3
    w0 = np.zeros((2, n_in))
    w0[0, 4] = 1.0  # the current score / 100 of the achieved goal
    w0[1, 5] = 1.0  # desired goal: low
    w1 = np.zeros((81, 2))
    w1[7, 0] = 10.0
    w1[9, 1] = 1.0
    policy = DQNPolicy([(w0, np.zeros(2)), (w1, np.zeros(81))], "paper")
    q = policy.q_values(_obs(50.0, Goal.LOW, "paper"))
    assert q[7] == pytest.approx(5.0) and q[9] == pytest.approx(1.0)
    assert policy.act(_obs(50.0, Goal.LOW, "paper")) == 7
    assert policy.act(_obs(5.0, Goal.LOW, "paper")) == 9


def test_mlp_shape_checks() -> None:
    with pytest.raises(ConfigError, match="a 'rich' observation gives 19"):
        DQNPolicy([(np.zeros((81, 13)), np.zeros(81))], "rich")
    with pytest.raises(ConfigError, match="gives 5 Q-values, not 81"):
        DQNPolicy([(np.zeros((5, 19)), np.zeros(5))], "rich")


@pytest.mark.parametrize(
    "make",
    [
        pytest.param(lambda rng: RandomPolicy(seed=9), id="random"),
        pytest.param(lambda rng: HeuristicPolicy(HeuristicConfig(deadband=0.3)), id="heuristic"),
        pytest.param(lambda rng: QTablePolicy(rng.normal(size=(3, 3, 81))), id="qtable"),
        pytest.param(lambda rng: _mlp(rng), id="dqn-rich"),
        pytest.param(lambda rng: _mlp(rng, "paper"), id="dqn-paper"),
    ],
)
def test_save_load_round_trip(make, tmp_path: Path, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    policy = make(rng)
    assert isinstance(policy, Policy)
    path = policy.save(tmp_path / "p")
    assert path.suffix == ".npz"
    loaded = load_policy(path)
    assert loaded.kind == policy.kind
    mode = getattr(policy, "observation_mode", "rich")
    for score in np.linspace(0, 100, 23):
        for goal in Goal:
            obs = _obs(float(score), goal, mode)
            assert loaded.act(obs) == policy.act(obs)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        pytest.param(b"not a zip", "not a policy file", id="garbage"),
        pytest.param(None, "no such policy file", id="missing"),
    ],
)
def test_load_policy_bad_files(tmp_path: Path, content: bytes | None, message: str) -> None:
    path = tmp_path / "bad.npz"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(DataFormatError, match=message):
        load_policy(path)


def test_load_policy_unknown_kind_and_format(tmp_path: Path) -> None:
    path = write_policy_file(tmp_path / "x", {"kind": "alien"})
    with pytest.raises(DataFormatError, match="unknown policy kind 'alien'"):
        load_policy(path)
    np.savez(tmp_path / "old.npz", meta=np.array(json.dumps({"kind": "random", "format": 0})))
    with pytest.raises(DataFormatError, match="format 0 is not supported"):
        load_policy(tmp_path / "old.npz")
    path = write_policy_file(tmp_path / "broken", {"kind": "qtable"}, {"table": np.zeros(3)})
    with pytest.raises(DataFormatError, match="malformed qtable policy"):
        load_policy(path)


def test_builtin_names() -> None:
    assert load_policy("random").kind == "random"
    assert load_policy("heuristic").kind == "heuristic"


def test_shipped_default_policy_loads_and_acts() -> None:
    assert default_policy_path().is_file()
    # 5 runs x 31 networks of 64x64 in float32, compressed: about 5.8 MB.
    assert default_policy_path().stat().st_size < 7_000_000
    policy = load_policy("default")
    # The five runs of default.toml pooled, acting through the calm rule chosen for them on
    # population 0 by the same command's [calm_rule] (the policies README).
    assert isinstance(policy, CalmPolicy)
    assert policy.inner.kind == "dqn-ensemble"
    # What default.toml and the policies README say: seeds 0-4, the snapshots of steps
    # 75,000-150,000 of each, on the mixture of both trained families.
    steps = list(range(75_000, 150_001, 2_500))
    assert policy.meta["member_steps"] == steps * 5
    assert policy.meta["member_seeds"] == [seed for seed in range(5) for _ in steps]
    assert policy.meta["train_config"]["latent_share"] == 0.5
    assert policy.rule("low") == CalmConfig(patience=1, wait=0, wait_within=None, band_margin=0.1)
    assert policy.rule("medium") == CalmConfig(patience=1, wait=2, wait_within=15.0)
    assert policy.rule("high") == CalmConfig(patience=2, wait=2, wait_within=15.0, band_margin=0.2)
    env = GazeModulationEnv(
        ScriptedParticipant(),
        observation=getattr(policy, "observation_mode", "rich"),
        estimator=FractionEstimator(),
    )
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        action = policy.act(obs)
        assert 0 <= action < N_ACTIONS
        obs, *_ = env.step(action)


@pytest.mark.slow
def test_qtable_untrained_keeps_and_learns_the_obvious_rule() -> None:
    table = QTablePolicy(np.zeros((3, 3, 81)))
    assert table.act(_obs(10.0, Goal.HIGH)) == KEEP
    env = GazeModulationEnv(
        ScriptedParticipant(), estimator=FractionEstimator(), initial_levels="random"
    )
    policy = train_qlearning(TimeLimit(env, 20), 3000, seed=0)
    assert policy.table.shape == (3, 3, 81)
    # Below the high band the learned action raises the intensity, above the low band lowers it.
    assert sum(action_to_delta(policy.act(_obs(5.0, Goal.HIGH)))) >= 2
    assert sum(action_to_delta(policy.act(_obs(50.0, Goal.LOW)))) <= -2


def test_qtable_equal_width_bins() -> None:
    table = np.zeros((3, 5, 81))
    table[2, 4, 7] = 1.0  # high goal, score bin 80-100
    table[2, 0, 9] = 1.0  # high goal, score bin 0-20
    policy = QTablePolicy(table)
    assert policy.act(_obs(95.0, Goal.HIGH)) == 7
    assert policy.act(_obs(100.0, Goal.HIGH)) == 7
    assert policy.act(_obs(10.0, Goal.HIGH)) == 9
    assert policy.act(_obs(50.0, Goal.HIGH)) == KEEP
    with pytest.raises(ConfigError, match=r"shape \(3, n_states, 81\), got \(3, 5\)"):
        QTablePolicy(np.zeros((3, 5)))


@pytest.mark.slow
def test_acting_with_the_shipped_policy_imports_no_torch() -> None:
    code = (
        "import sys\n"
        "from regard.behavior.modulation.env import build_observation\n"
        "from regard.behavior.modulation.goals import Goal, GoalBands\n"
        "from regard.behavior.modulation.history import StepHistory\n"
        "from regard.behavior.modulation.loading import load_policy\n"
        "from regard.behavior.modulation import training, personalize, qlearning\n"
        "from regard.types import BehaviorLevels\n"
        "p = load_policy('default')\n"
        "history = StepHistory()\n"
        "history.reset(5.0, BehaviorLevels())\n"
        "history.record(BehaviorLevels(), 10.0)\n"
        "obs = build_observation(p.observation_mode, score=10.0, previous_score=5.0,\n"
        "    levels=BehaviorLevels(), goal=Goal.HIGH, bands=GoalBands(), history=history)\n"
        "assert 0 <= p.act(obs) < 81\n"
        "assert 'torch' not in sys.modules and 'stable_baselines3' not in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("bad", [np.nan, np.inf], ids=["nan", "inf"])
def test_a_policy_with_non_finite_weights_is_refused(
    tmp_path: Path, rng: np.random.Generator, bad: float
) -> None:
    path = _mlp(rng).save(tmp_path / "p")
    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files}
    name = next(n for n in arrays if n != "meta")
    arrays[name] = np.full_like(arrays[name], bad)
    np.savez(path, **arrays)
    with pytest.raises(DataFormatError, match=f"policy array '{name}' has .* non-finite"):
        load_policy(path)
