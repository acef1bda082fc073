"""Online personalisation from a policy in a calm rule: the rule is kept and acted through."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from regard.behavior.modulation.calm_policy import CalmConfig, CalmPolicy
from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.sb3_dqn import DQNConfig
from regard.behavior.modulation.training import TrainConfig
from regard.runtime.online import OnlineConfig, run_online
from tests.behavior.modulation.doubles import ScriptedParticipant

pytest.importorskip("stable_baselines3")
pytestmark = pytest.mark.usefixtures("deterministic_torch")


@pytest.mark.slow
def test_online_from_a_calm_policy_writes_a_calm_policy(
    rng: np.random.Generator, tmp_path: Path
) -> None:
    """A rule that lets no change through (margin far above any Q gap), no exploration: the
    robot keeps its start levels for the whole session (SB3 alone would act at random before
    its first update), and the tuned network comes back in the same rules."""
    network = DQNPolicy(
        [(rng.normal(size=(8, 19)), rng.normal(size=8)), (rng.normal(size=(81, 8)), np.zeros(81))],
        "rich",
    )
    never = CalmConfig(hold_in_band=False, wait=0, margin=1e9)
    start = CalmPolicy(network, never, per_goal={Goal.LOW: dataclasses.replace(never, wait=1)})
    train = TrainConfig(
        observation="rich",
        episode_steps=40,
        eval_settle_steps=2,
        dqn=DQNConfig(batch_size=8, net_arch=(8,), her=False),
    )
    result = run_online(
        start, ScriptedParticipant(), tmp_path / "run",
        OnlineConfig(minutes=1.0, learning_starts=5, epsilon=0.0), train_config=train,
    )  # fmt: skip
    assert result.steps == 20
    with (tmp_path / "run" / "steps.csv").open() as handle:
        levels = {
            tuple(r[k] for k in ("head", "navigation", "gesture", "volume"))
            for r in csv.DictReader(handle)
        }
    assert len(levels) == 1
    loaded = load_policy(result.policy_path)
    assert isinstance(loaded, CalmPolicy) and isinstance(loaded.inner, DQNPolicy)
    assert loaded.rule(Goal.LOW) == start.rule(Goal.LOW)
    assert loaded.rule(Goal.HIGH) == never
