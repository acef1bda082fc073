"""Personalisation: fine-tuning a policy on one person, counted in steps and minutes."""

from __future__ import annotations

import numpy as np
import pytest

from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.personalize import PAPER_ONLINE_MINUTES, personalize
from regard.behavior.modulation.sb3_dqn import DQNConfig
from regard.behavior.modulation.training import TrainConfig
from regard.errors import ConfigError
from tests.behavior.modulation.doubles import ScriptedParticipant

pytest.importorskip("stable_baselines3")

CONFIG = TrainConfig(
    episode_steps=10,
    eval_settle_steps=3,
    dqn=DQNConfig(learning_starts=20, batch_size=16, net_arch=(8,)),
)

pytestmark = pytest.mark.usefixtures("deterministic_torch")


def _policy(rng: np.random.Generator) -> DQNPolicy:
    return DQNPolicy(
        [(rng.normal(size=(8, 19)), rng.normal(size=8)), (rng.normal(size=(81, 8)), np.zeros(81))],
        "rich",
    )


@pytest.mark.slow
def test_already_good_enough_takes_zero_steps(rng: np.random.Generator) -> None:
    result = personalize(_policy(rng), ScriptedParticipant(), CONFIG, target=1e-9, max_steps=50)
    assert result.steps_to_target == 0
    assert result.minutes_to_target == 0.0
    assert result.curve[0][0] == 0


@pytest.mark.slow
def test_budget_and_curve(rng: np.random.Generator) -> None:
    result = personalize(
        _policy(rng), ScriptedParticipant(), CONFIG, target=1.0, max_steps=200, eval_every=100
    )
    steps = [step for step, _ in result.curve]
    assert steps == [0, 100, 200][: len(steps)]
    if result.steps_to_target is None:
        assert result.paper_ratio is None and len(result.curve) == 3
    else:
        assert result.minutes_to_target == pytest.approx(result.steps_to_target * 3.0 / 60.0)
        assert result.paper_ratio == pytest.approx(result.minutes_to_target / PAPER_ONLINE_MINUTES)
    assert result.policy.layers[0][0].shape == (8, 19)


@pytest.mark.slow
def test_an_ensemble_is_fine_tuned_from_its_weight_average(rng: np.random.Generator) -> None:
    members = [_policy(rng), _policy(rng)]
    ensemble = QEnsemblePolicy(members)
    result = personalize(ensemble, ScriptedParticipant(), CONFIG, target=1e-9, max_steps=50)
    assert result.steps_to_target == 0
    for i in range(2):
        np.testing.assert_allclose(
            result.policy.layers[i][0], (members[0].layers[i][0] + members[1].layers[i][0]) / 2
        )


def test_bad_arguments(rng: np.random.Generator) -> None:
    with pytest.raises(ConfigError, match=r"personalize target=1.5 is outside \(0, 1\]"):
        personalize(_policy(rng), ScriptedParticipant(), CONFIG, target=1.5)


@pytest.mark.slow
def test_last_layer_only_keeps_the_hidden_layers(rng: np.random.Generator) -> None:
    start = _policy(rng)
    result = personalize(
        start,
        ScriptedParticipant(),
        CONFIG,
        target=1.0,
        max_steps=100,
        eval_every=100,
        last_layer_only=True,
    )
    tuned = result.policy
    assert isinstance(tuned, DQNPolicy)
    np.testing.assert_allclose(tuned.layers[0][0], start.layers[0][0], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(tuned.layers[0][1], start.layers[0][1], rtol=1e-6, atol=1e-6)
    assert not np.allclose(tuned.layers[1][0], start.layers[1][0], atol=1e-6)
