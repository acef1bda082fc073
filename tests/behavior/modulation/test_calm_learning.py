"""Fine-tuning a calm policy: the rule is kept, saved, loaded, and acted through while learning."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from regard.behavior.modulation.calm import calm_episodes
from regard.behavior.modulation.calm_learning import act_through_rule, keep_rule
from regard.behavior.modulation.calm_policy import CalmConfig, CalmPolicy
from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.personalize import personalize
from regard.behavior.modulation.sb3_dqn import DQNConfig, build_dqn, import_policy
from regard.behavior.modulation.training import TrainConfig
from tests.behavior.modulation.doubles import ScriptedParticipant

pytest.importorskip("stable_baselines3")

CONFIG = TrainConfig(
    episode_steps=10,
    eval_settle_steps=3,
    dqn=DQNConfig(learning_starts=20, batch_size=16, net_arch=(8,)),
)
RULES: Mapping[Goal | str | int, CalmConfig] = {
    Goal.LOW: CalmConfig(wait=2, wait_within=None, band_margin=0.1),
    Goal.HIGH: CalmConfig(patience=2, wait=2, wait_within=None, margin=0.05),
}
"""A rule per goal unlike the defaults, so that a rule lost on the way shows."""
MEDIUM = CalmConfig(wait=2, wait_within=None)

pytestmark = pytest.mark.usefixtures("deterministic_torch")


def _network(rng: np.random.Generator) -> DQNPolicy:
    return DQNPolicy(
        [(rng.normal(size=(8, 19)), rng.normal(size=8)), (rng.normal(size=(81, 8)), np.zeros(81))],
        "rich",
    )


def _same_rules(a: CalmPolicy, b: CalmPolicy) -> None:
    assert a.config == b.config
    for goal in Goal:
        assert a.rule(goal) == b.rule(goal)


def test_keep_rule_wraps_only_a_calm_start(rng: np.random.Generator) -> None:
    start, tuned = _network(rng), _network(rng)
    assert keep_rule(start, tuned) is tuned
    calm = keep_rule(CalmPolicy(start, MEDIUM, per_goal=RULES), tuned)
    assert isinstance(calm, CalmPolicy) and calm.inner is tuned
    _same_rules(calm, CalmPolicy(start, MEDIUM, per_goal=RULES))


@pytest.mark.slow
def test_a_fine_tuned_calm_policy_keeps_its_rule_through_its_file(
    rng: np.random.Generator, tmp_path: Path
) -> None:
    start = CalmPolicy(QEnsemblePolicy([_network(rng), _network(rng)]), MEDIUM, per_goal=RULES)
    result = personalize(
        start, ScriptedParticipant(), CONFIG, target=1.0, max_steps=60, eval_every=60
    )
    assert isinstance(result.policy, CalmPolicy)
    assert isinstance(result.policy.inner, DQNPolicy)
    _same_rules(result.policy, start)
    # the ensemble's own score on the same episodes is kept beside the average's
    assert result.given is not None and set(result.given) == set(Goal)
    loaded = load_policy(result.policy.save(tmp_path / "tuned.npz"))
    assert isinstance(loaded, CalmPolicy)
    _same_rules(loaded, start)
    assert isinstance(loaded.inner, DQNPolicy)
    for (w, b), (w0, b0) in zip(loaded.inner.layers, result.policy.inner.layers, strict=True):
        np.testing.assert_allclose(w, w0, rtol=1e-6)
        np.testing.assert_allclose(b, b0, rtol=1e-6)
    assert loaded.inner.meta["personalized_steps"] == 60


@pytest.mark.slow
def test_a_fine_tuned_calm_policy_is_still_calm(rng: np.random.Generator) -> None:
    """After a change the rule keeps the levels two steps (``wait`` 2, always), so at most one
    step in three changes them; the tuned network on its own changes them on most steps (a
    random network's argmax is rarely "keep")."""
    rule = CalmConfig(hold_in_band=False, wait=2, wait_within=None)
    start = CalmPolicy(_network(rng), rule)
    result = personalize(
        start, ScriptedParticipant(), CONFIG, target=1.0, max_steps=60, eval_every=60
    )
    assert isinstance(result.policy, CalmPolicy)
    seeds = range(5)
    calm = calm_episodes(result.policy, ScriptedParticipant(), CONFIG, seeds=seeds)
    plain = calm_episodes(result.policy.inner, ScriptedParticipant(), CONFIG, seeds=seeds)
    for goal in Goal:
        assert calm[goal].change_rate <= 4 / 10  # changes at steps 0, 3, 6, 9 at most
        assert plain[goal].change_rate > 0.5


def _levels_changed(model: Any, steps: int, callback: Any) -> int:
    """Steps of ``model.learn`` that changed the levels."""
    from stable_baselines3.common.callbacks import BaseCallback

    changes = [0]
    previous: list[Any] = [None]

    class Track(BaseCallback):
        def _on_step(self) -> bool:
            levels = self.locals["infos"][0]["levels"]
            if previous[0] is not None and levels != previous[0]:
                changes[0] += 1
            previous[0] = None if bool(self.locals["dones"][0]) else levels
            return True

    model.learn(total_timesteps=steps, callback=[Track(), *([callback] if callback else [])])
    return changes[0]


def _model(rng: np.random.Generator, epsilon: float) -> Any:
    env = CONFIG.make_env(ScriptedParticipant())
    env.reset(seed=0)
    dqn = DQNConfig(
        learning_starts=20,
        batch_size=16,
        net_arch=(8,),
        exploration_initial_eps=epsilon,
        exploration_final_eps=epsilon,
    )
    model = build_dqn(env, dqn, seed=0)
    import_policy(model, _network(rng))
    return model


@pytest.mark.slow
def test_learning_acts_through_the_rule_from_the_first_step(rng: np.random.Generator) -> None:
    """A rule that never lets a change through (margin far above any Q gap) with no exploration:
    not one level changes while learning, warm-up included, where SB3 alone acts at random
    until its first update and then on the network's argmax."""
    never = CalmPolicy(_network(rng), CalmConfig(hold_in_band=False, wait=0, margin=1e9))
    model = _model(rng, epsilon=0.0)
    assert _levels_changed(model, 40, act_through_rule(model, never, "rich")) == 0
    assert _levels_changed(_model(rng, epsilon=0.0), 40, None) > 10


@pytest.mark.slow
def test_learning_through_a_dwell_changes_at_most_every_third_step(
    rng: np.random.Generator,
) -> None:
    """``wait`` 2 (always): after a change two steps keep the levels; every episode (10 steps)
    starts the rule afresh, so at most 4 changes per episode."""
    dwell = CalmPolicy(_network(rng), CalmConfig(hold_in_band=False, wait=2, wait_within=None))
    model = _model(rng, epsilon=0.0)
    changed = _levels_changed(model, 40, act_through_rule(model, dwell, "rich"))
    assert 0 < changed <= 4 * 4
