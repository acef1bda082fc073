"""bench/calm.py runs end to end on a tiny budget and prints every family and column."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.slow
def test_bench_calm_quick_prints_each_family(capsys: pytest.CaptureFixture[str]) -> None:
    from bench.calm import main

    main(["--quick", "--paired", "2", "--people", "2"])
    printed = capsys.readouterr().out
    for family in ("family response", "family latent", "family switching (unseen)"):
        assert family in printed
    rows = ("GCRL shipped", "rules tuned per goal", "rules within calm aims", "random", "score sd")
    for row in rows:
        assert row in printed
    assert "GCRL shipped - rules tuned per goal: low" in printed
    assert "P(score in band | latent in band)" in printed


def test_the_latent_calibration_is_monotone_and_spans_the_bands() -> None:
    from bench.calm import latent_calibration

    shares, scores = latent_calibration(sessions=1)
    assert np.all(np.diff(shares) >= 0) and np.all(np.diff(scores) >= 0)
    assert scores[0] < 10.0 and scores[-1] > 67.0


def test_the_rules_within_the_calm_aims_meet_them_on_their_episodes() -> None:
    """Each goal's rule is one of the grid's, its counts are those it had alone, and pooled
    over the goals they meet the aims; aims no rule meets give no rules."""
    from bench.calm import training_mixture, tune_calm_rules
    from bench.gcrl import evaluation_protocol, plain_rules

    from regard.behavior.modulation.calm_selection import policy_counts, pooled_rates
    from regard.behavior.modulation.goals import Goal
    from regard.behavior.modulation.heuristic import HeuristicPolicy
    from regard.behavior.modulation.training import load_train_config

    config = evaluation_protocol(load_train_config())
    seeds = range(11, 13)
    rules = tune_calm_rules(config, 2, (0.4, 0.15), limit=6)
    assert rules is not None
    counts = policy_counts(rules, training_mixture(), config, seeds)
    change, settled = pooled_rates(counts)
    assert change <= 0.4 and settled <= 0.15
    for goal in Goal:
        alone = HeuristicPolicy(rules.per_goal[goal])
        assert rules.per_goal[goal] in plain_rules()[:6]
        np.testing.assert_array_equal(
            policy_counts(alone, training_mixture(), config, seeds)[goal], counts[goal]
        )
    assert tune_calm_rules(config, 2, (0.0, 0.0), limit=6) is None
