"""The snapshot ensemble: mean Q-values by hand, file round trip, what it refuses."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.goals import Goal, GoalBands
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.policy import write_policy_file
from regard.behavior.modulation.reward import achieved_goal_vector, desired_goal_vector
from regard.errors import ConfigError, DataFormatError

N_IN = 13  # 10 goal entries + the "paper" observation (3)


def _obs() -> dict[str, np.ndarray]:
    bands = GoalBands()
    return {
        "observation": np.array([0.0, 1.0, 0.0], dtype=np.float32),
        "achieved_goal": achieved_goal_vector(50.0, 40.0, bands),
        "desired_goal": desired_goal_vector(Goal.MEDIUM, bands),
    }


def _one_unit(scale: float, favoured: int) -> DQNPolicy:
    """A network whose one hidden ReLU unit is 1 on this module's observations (it reads the
    medium entry of the category), so Q = scale at ``favoured`` and 0 elsewhere."""
    w0 = np.zeros((1, N_IN))
    w0[0, 11] = 1.0  # inputs: achieved (5), desired (5), observation (3); index 11 = medium
    w1 = np.zeros((81, 1))
    w1[favoured, 0] = scale
    return DQNPolicy([(w0, np.zeros(1)), (w1, np.zeros(81))], "paper")


def test_q_values_are_the_members_mean_by_hand() -> None:
    """Member A puts 3 on action 10, member B 1 on action 20 and, through a bias, 2.5 on action
    30: mean 1.5 / 0.5 / 1.25, so the ensemble picks 10 where B alone picks 30."""
    a = _one_unit(3.0, 10)
    b_w0, b_b0 = a.layers[0]
    b_w1 = np.zeros((81, 1))
    b_w1[20, 0] = 1.0
    b_b1 = np.zeros(81)
    b_b1[30] = 2.5
    b = DQNPolicy([(b_w0, b_b0), (b_w1, b_b1)], "paper")
    ensemble = QEnsemblePolicy([a, b])
    q = ensemble.q_values(_obs())
    expected = np.zeros(81)
    expected[10], expected[20], expected[30] = 1.5, 0.5, 1.25
    np.testing.assert_allclose(q, expected, atol=1e-12)
    assert b.act(_obs()) == 30
    assert ensemble.act(_obs()) == 10


@pytest.mark.parametrize("hidden", [(), (16,), (16, 8)], ids=["linear", "one-hidden", "two-hidden"])
def test_matches_the_mean_of_random_members_and_round_trips(
    tmp_path: Path, hidden: tuple[int, ...]
) -> None:
    rng = np.random.default_rng(4)
    sizes = (N_IN, *hidden, 81)
    members = [
        DQNPolicy(
            [
                (rng.normal(size=(n_out, n_in)), rng.normal(size=n_out))
                for n_in, n_out in itertools.pairwise(sizes)
            ],
            "paper",
        )
        for _ in range(5)
    ]
    ensemble = QEnsemblePolicy(members, {"member_steps": [1, 2, 3, 4, 5]})
    mean = np.mean([m.q_values(_obs()) for m in members], axis=0)
    np.testing.assert_allclose(ensemble.q_values(_obs()), mean, rtol=1e-12)
    loaded = load_policy(ensemble.save(tmp_path / "ens"))
    assert isinstance(loaded, QEnsemblePolicy)
    assert loaded.size == 5 and loaded.meta["member_steps"] == [1, 2, 3, 4, 5]
    # Saved as float32: equal to the float32-rounded members.
    np.testing.assert_allclose(loaded.q_values(_obs()), mean, rtol=1e-4, atol=1e-4)
    for member, again in zip(members, loaded.members(), strict=True):
        np.testing.assert_allclose(again.layers[-1][0], member.layers[-1][0], rtol=1e-6)


def test_averaged_is_the_mean_weights() -> None:
    a, b = _one_unit(3.0, 10), _one_unit(1.0, 10)
    averaged = QEnsemblePolicy([a, b], {"seed": 4, "eval_time_in_band": {"low": 1.0}}).averaged()
    assert averaged.layers[1][0][10, 0] == pytest.approx(2.0)
    assert averaged.meta == {"seed": 4, "averaged_from": 2}


def test_a_pool_of_runs_averages_its_first_run_only() -> None:
    """Networks of other runs are not averaged with the first run's (no common solution)."""
    members = [_one_unit(3.0, 10), _one_unit(1.0, 10), _one_unit(-7.0, 10)]
    pooled = QEnsemblePolicy(members, {"member_seeds": [5, 5, 6]}).averaged()
    assert pooled.layers[1][0][10, 0] == pytest.approx(2.0)
    assert pooled.meta["averaged_from"] == 2
    one_run = QEnsemblePolicy(members, {"member_seeds": [5, 5, 5]}).averaged()
    assert one_run.layers[1][0][10, 0] == pytest.approx(-1.0)


def test_refuses_mixed_members_and_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="at least one member"):
        QEnsemblePolicy([])
    small = _one_unit(1.0, 0)
    wide = DQNPolicy(
        [(np.zeros((2, N_IN)), np.zeros(2)), (np.zeros((81, 2)), np.zeros(81))], "paper"
    )
    with pytest.raises(ConfigError, match=r"member 1 has layers"):
        QEnsemblePolicy([small, wide])
    rich = DQNPolicy([(np.zeros((1, 19)), np.zeros(1)), (np.zeros((81, 1)), np.zeros(81))], "rich")
    with pytest.raises(ConfigError, match=r"member 1 was trained on the 'rich' observation"):
        QEnsemblePolicy([small, rich])
    path = write_policy_file(
        tmp_path / "bad",
        {"kind": "dqn-ensemble", "observation_mode": "paper", "n_layers": 2, "n_members": 3},
        {
            "w0": np.zeros((2, 1, N_IN)),
            "b0": np.zeros((2, 1)),
            "w1": np.zeros((2, 81, 1)),
            "b1": np.zeros((2, 81)),
        },
    )
    with pytest.raises(DataFormatError, match=r"do not stack 3 members"):
        load_policy(path)
