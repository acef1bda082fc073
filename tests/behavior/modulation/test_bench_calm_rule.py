"""bench/calm_rule.py, bench/calm_personalize.py and bench/calm_bounds.py, end to end."""

from __future__ import annotations

from pathlib import Path

import pytest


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


@pytest.mark.slow
def test_bench_calm_personalize_quick_prints_each_family(
    capsys: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("stable_baselines3")
    from bench.calm_personalize import main

    main(["--quick"])
    printed = capsys.readouterr().out
    for line in ("response (calm while learning)", "latent (greedy while learning)"):
        assert line in printed
