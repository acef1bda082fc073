"""bench/calm_rule.py's choice of rules per goal, and bench/calm_bounds.py end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench.calm_rule import best_per_goal

from regard.behavior.modulation.goals import Goal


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
    assert best_per_goal(stats) == {Goal.LOW: 0, Goal.MEDIUM: 1, Goal.HIGH: 1}


def test_the_settled_aim_counts_too() -> None:
    """Rule 0 now changes 0.5 of its settled steps: (0,1,1) pools 25/150 = 0.17 > 0.15."""
    stats = np.array(
        [
            [_row(0.9, 0.6, 0.5), _row(0.8, 0.6, 0.5), _row(0.8, 0.6, 0.5)],
            [_row(0.6, 0.2, 0.0), _row(0.6, 0.2, 0.0), _row(0.6, 0.2, 0.0)],
        ]
    )
    assert best_per_goal(stats) == {Goal.LOW: 1, Goal.MEDIUM: 1, Goal.HIGH: 1}
    assert best_per_goal(stats[:1]) is None


@pytest.mark.slow
def test_bench_calm_rule_quick_writes_a_calm_policy(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from bench.calm_rule import main

    from regard.behavior.modulation.calm_policy import CalmPolicy
    from regard.behavior.modulation.loading import load_policy

    main(["src/regard/data/policies/default.npz", "--quick", "--save", str(tmp_path / "c.npz")])
    printed = capsys.readouterr().out
    assert "plain greedy" in printed and "kept" in printed
    if "wrote" in printed:
        assert isinstance(load_policy(tmp_path / "c.npz"), CalmPolicy)


@pytest.mark.slow
def test_bench_calm_bounds_quick_prints_each_family(capsys: pytest.CaptureFixture[str]) -> None:
    from bench.calm_bounds import main

    main(["--quick", "--mechanisms"])
    printed = capsys.readouterr().out
    for line in ("response", "latent", "switching", "response, no annoyance", "oracle"):
        assert line in printed
