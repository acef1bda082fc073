"""The calm rule per goal chosen on selection people, and the training config's ``[calm_rule]``."""

from __future__ import annotations

import csv
import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest

from regard.behavior.modulation.calm_policy import CalmConfig, CalmPolicy
from regard.behavior.modulation.calm_selection import (
    CalmSelectionConfig,
    best_per_goal,
    choose_after_training,
    rule_grid,
    rule_label,
    select_calm_rule,
)
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.sb3_dqn import DQNConfig
from regard.behavior.modulation.training import TrainConfig, Trainer, load_train_config
from regard.errors import ConfigError
from tests.behavior.modulation.doubles import ScriptedParticipant

CHANGE, SETTLED = 0.35, 0.15


def _row(tib: float, change: float, settled: float) -> list[float]:
    """hits, scored, steps, changes, settled steps, settled changes (100 steps, 50 settled)."""
    return [100 * tib, 100, 100, 100 * change, 50, 50 * settled]


def test_the_rules_per_goal_are_the_best_calm_combination() -> None:
    """Rule 0 is good and restless, rule 1 calm and worse. All-0 changes 0.6 of the steps; the
    calm combinations: (1,1,1) mean 0.6, (0,1,1) pooled change (0.6+0.2+0.2)/3 = 0.33 with
    mean (0.9+0.6+0.6)/3 = 0.70, (1,0,1) and (1,1,0) 0.67; two 0s pool 0.47 (too restless)."""
    stats = np.array(
        [
            [_row(0.9, 0.6, 0.1), _row(0.8, 0.6, 0.1), _row(0.8, 0.6, 0.1)],
            [_row(0.6, 0.2, 0.0), _row(0.6, 0.2, 0.0), _row(0.6, 0.2, 0.0)],
        ]
    )
    assert best_per_goal(stats, CHANGE, SETTLED) == {Goal.LOW: 0, Goal.MEDIUM: 1, Goal.HIGH: 1}
    # a tighter aim (0.30) leaves only the all-calm combination
    assert best_per_goal(stats, 0.30, SETTLED) == {Goal.LOW: 1, Goal.MEDIUM: 1, Goal.HIGH: 1}


def test_the_settled_aim_counts_too() -> None:
    """Rule 0 now changes 0.5 of its settled steps: (0,1,1) pools 25/150 = 0.17 > 0.15."""
    stats = np.array(
        [
            [_row(0.9, 0.6, 0.5), _row(0.8, 0.6, 0.5), _row(0.8, 0.6, 0.5)],
            [_row(0.6, 0.2, 0.0), _row(0.6, 0.2, 0.0), _row(0.6, 0.2, 0.0)],
        ]
    )
    assert best_per_goal(stats, CHANGE, SETTLED) == {Goal.LOW: 1, Goal.MEDIUM: 1, Goal.HIGH: 1}
    assert best_per_goal(stats[:1], CHANGE, SETTLED) is None


def _best_one_by_one(stats: np.ndarray, change_aim: float, settled_aim: float) -> object:
    """The selection written as its docstring says: every combination in grid order, the
    first with the best mean time in band among those whose pooled rates meet the aims."""
    best: tuple[float, dict[Goal, int]] | None = None
    for combo in itertools.product(range(stats.shape[0]), repeat=len(Goal)):
        rows = stats[list(combo), list(range(len(Goal)))]
        settled = rows[:, 4].sum()
        if rows[:, 3].sum() / rows[:, 2].sum() > change_aim:
            continue
        if (rows[:, 5].sum() / settled if settled else 0.0) > settled_aim:
            continue
        mean = float(np.mean(rows[:, 0] / rows[:, 1]))
        if best is None or mean > best[0]:
            best = (mean, {g: combo[g] for g in Goal})
    return None if best is None else best[1]


def test_every_combination_at_once_is_the_one_by_one_search() -> None:
    """On random grids with many ties (small counts), the array search keeps what the loop
    over every combination keeps, ties and the "none meets the aims" case included."""
    rng = np.random.default_rng(0)
    nones = 0
    for _ in range(200):
        n = int(rng.integers(1, 7))
        stats = np.zeros((n, len(Goal), 6))
        stats[:, :, 1] = rng.integers(1, 5, (n, len(Goal))) * 4
        stats[:, :, 0] = np.minimum(stats[:, :, 1], rng.integers(0, 20, (n, len(Goal))))
        stats[:, :, 2] = 20
        stats[:, :, 3] = rng.integers(0, 20, (n, len(Goal)))
        stats[:, :, 4] = rng.integers(0, 5, (n, len(Goal)))
        stats[:, :, 5] = np.minimum(stats[:, :, 4], rng.integers(0, 3, (n, len(Goal))))
        change_aim, settled_aim = rng.uniform(0.2, 0.8), rng.uniform(0.0, 0.6)
        expected = _best_one_by_one(stats, change_aim, settled_aim)
        assert best_per_goal(stats, change_aim, settled_aim) == expected
        nones += expected is None
    assert 0 < nones < 200


def test_the_grid_is_the_documented_one() -> None:
    grid = rule_grid()
    assert len(grid) == 41 and grid[0] == CalmConfig.plain()
    assert rule_label(grid[0]) == "plain greedy"
    assert len({rule_label(rule) for rule in grid}) == 41
    assert all(rule.hold_in_band for rule in grid[1:])
    wider = rule_grid(towards_extreme=True)
    assert wider[:41] == grid and len(wider) == 81
    assert [dataclasses.replace(r, towards_extreme=False) for r in wider[41:]] == grid[1:]
    assert len({rule_label(rule) for rule in wider}) == 81


@pytest.mark.parametrize(
    ("table", "message"),
    [
        pytest.param("people = 0", r"CalmSelectionConfig.people=0 must be >= 1", id="people"),
        pytest.param(
            "change_aim = 1.5", r"CalmSelectionConfig.change_aim=1.5 is outside 0..1", id="aim"
        ),
        pytest.param(
            "settle_steps = 20",
            r"CalmSelectionConfig.settle_steps=20 must be below episode_steps=20",
            id="settle",
        ),
        pytest.param(
            "episodes = 'many'", r"CalmSelectionConfig.episodes: expected an integer", id="type"
        ),
        pytest.param("aim = 0.3", r"unknown field\(s\) aim for CalmSelectionConfig", id="unknown"),
    ],
)
def test_a_bad_calm_rule_table_names_the_file_and_field(
    tmp_path: Path, table: str, message: str
) -> None:
    path = tmp_path / "train.toml"
    path.write_text(f"steps = 10\n\n[calm_rule]\n{table}\n")
    with pytest.raises(ConfigError, match=message) as caught:
        load_train_config(path)
    assert str(path) in str(caught.value)


def test_the_shipped_config_chooses_the_calm_rule_as_shipped() -> None:
    """The shipped default's rule was chosen at a change aim of 0.30 on 48 people, 40 episodes,
    with the rules towards the extreme in the grid."""
    assert load_train_config().calm_rule == CalmSelectionConfig()
    assert CalmSelectionConfig().change_aim == 0.30
    assert CalmSelectionConfig().towards_extreme


pytest.importorskip("stable_baselines3")

TINY = TrainConfig(
    seed=0,
    steps=400,
    episode_steps=10,
    eval_every=400,
    eval_participants=1,
    eval_settle_steps=3,
    checkpoint_every=400,
    snapshot_every=100,
    dqn=DQNConfig(learning_starts=100, buffer_size=2_000, batch_size=16, net_arch=(8,), her=False),
    calm_rule=CalmSelectionConfig(
        people=1,
        episodes=2,
        episode_steps=6,
        settle_steps=2,
        change_aim=0.5,
        settled_aim=0.5,
        towards_extreme=False,
    ),
)


@pytest.mark.slow
@pytest.mark.usefixtures("deterministic_torch")
def test_a_run_with_a_calm_rule_writes_the_rule_the_selection_chose(tmp_path: Path) -> None:
    """After a tiny run, the [calm_rule] step writes the ensemble (unchanged arrays) in the
    rules that the same selection, run again on the saved ensemble, chooses; and a run without
    the table, or without an ensemble, writes nothing."""
    person = ScriptedParticipant(weights=(1.0, 1.0, 0.0, 0.0))
    told: list[tuple[int, int]] = []
    result = Trainer(TINY, person, tmp_path).train()
    calm_path, calm_rules = choose_after_training(
        TINY,
        result.ensemble_policy_path,
        ScriptedParticipant(weights=(1.0, 1.0, 0.0, 0.0)),
        progress=lambda done, total: told.append((done, total)),
    )
    assert told == [(i, 41) for i in range(1, 42)]
    ensemble = load_policy(tmp_path / "ensemble_policy.npz")
    assert isinstance(ensemble, QEnsemblePolicy)
    # the same selection, run again on the saved ensemble, picks the same rules
    again = select_calm_rule(
        ensemble, ScriptedParticipant(weights=(1.0, 1.0, 0.0, 0.0)), TINY, TINY.calm_rule
    )
    assert again.rules is not None and again.chosen is not None
    assert calm_rules == again.rules
    assert calm_path == tmp_path / "calm_policy.npz"
    calm = load_policy(calm_path)
    assert isinstance(calm, CalmPolicy) and isinstance(calm.inner, QEnsemblePolicy)
    for goal in Goal:
        assert calm.rule(goal) == again.rules[goal]
    for got, want in zip(
        calm.inner.weights + calm.inner.biases, ensemble.weights + ensemble.biases, strict=True
    ):
        np.testing.assert_array_equal(got, want)
    assert calm.inner.meta["calm_selection"]["rules"]["low"] == rule_label(again.rules[Goal.LOW])
    with (tmp_path / "calm_selection.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 41 * 3 and rows[0]["rule"] == "plain greedy"
    kept_low = rule_label(again.rules[Goal.LOW])
    low = next(r for r in rows if r["rule"] == kept_low and r["goal"] == "low")
    assert int(low["hits"]) == int(again.stats[again.chosen[Goal.LOW], Goal.LOW, 0])
    plain = dataclasses.replace(TINY, calm_rule=None)
    assert choose_after_training(plain, result.ensemble_policy_path, person) == (None, None)
    assert choose_after_training(TINY, None, person) == (None, None)
