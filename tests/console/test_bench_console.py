"""Smoke test of bench/console.py: each kind of run completes and reports its figures."""

from __future__ import annotations

import pytest

pytest.importorskip("uvicorn")
pytest.importorskip("websockets")

import numpy as np
from bench.console import block_order, bootstrap_interval, run, verdict


def test_blocks_alternate_their_order_so_a_drift_favours_no_run() -> None:
    assert [block_order(k)[0] for k in range(4)] == ["baseline", "stalled"] * 2
    assert all(sorted(block_order(k)) == ["baseline", "console", "stalled"] for k in range(4))


def test_the_bootstrap_interval_brackets_the_geometric_mean() -> None:
    ratios = [0.9, 1.0, 1.1, 1.2, 1.05, 0.95]
    mean, low, high = bootstrap_interval(ratios, np.random.default_rng(0))
    assert mean == pytest.approx(float(np.exp(np.mean(np.log(ratios)))))
    assert low < mean < high and low >= 0.9 and high <= 1.2
    again = bootstrap_interval(ratios, np.random.default_rng(0))
    assert again == (mean, low, high)  # seeded
    wide = bootstrap_interval([0.5, 2.0], np.random.default_rng(0))
    assert wide[2] - wide[1] > high - low
    assert verdict(low, high) == "undecided"
    assert verdict(0.96, 1.049) == "within" and verdict(0.7, 0.94) == "faster"
    assert verdict(0.9, 1.03) == "not slower" and verdict(0.9, 1.2) == "undecided"
    nan = bootstrap_interval([1.0, float("nan")], np.random.default_rng(0))
    assert all(np.isnan(nan))


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["baseline", "console", "stalled"])
def test_a_run_reports_its_tick_figures(kind: str) -> None:
    result = run(kind, 1.5)
    assert result["ticks"] >= 1 and result["kind"] == kind
    assert set(result) >= {"median_ms", "p99_ms", "cpu_median_ms", "late_p99_ms", "rss_start",
                           "rss_end"}  # fmt: skip
    if kind == "console":
        assert result["sent"] >= 1  # a page was connected and the console sampled for it
        assert result["received"] >= 1  # and the page, in its own process, read updates
    if kind == "stalled":
        assert result["sent"] >= 1 and result["received"] == 0  # it never reads


@pytest.mark.slow
def test_a_run_reports_the_console_cpu_per_update() -> None:
    result = run("console", 1.5)
    assert result["update_cpu_ms"] > 0.0


def test_the_cluster_bootstrap_keeps_the_pairs_and_sees_a_slowdown() -> None:
    from bench.console import cluster_ratio

    rng = np.random.default_rng(1)
    drift = [1.0 + 0.3 * k / 10 for k in range(10)]  # the machine slows down over the run
    base = [list(d * rng.normal(1.0, 0.02, 50)) for d in drift]
    slower = [list(d * 1.1 * rng.normal(1.0, 0.02, 50)) for d in drift]
    ratio, low, high = cluster_ratio(slower, base, 0.5, np.random.default_rng(0), resamples=300)
    assert ratio == pytest.approx(1.1, abs=0.02)
    assert 1.05 < low < ratio < high < 1.15  # the drift, shared by both arms, cancels
    assert verdict(low, high) == "slower"


@pytest.mark.slow
def test_a_segmented_run_assigns_ticks_to_every_arm() -> None:
    from bench.console import ARMS, run_segments

    result = run_segments(2, 0.8)
    for arm in ARMS:
        assert len(result["ticks"][arm]) == 2 and all(result["ticks"][arm])
    assert set(result["growth_mib"]) == set(ARMS) and result["sent"] >= 1


@pytest.mark.slow
def test_the_memory_check_reads_python_and_resident_memory() -> None:
    from bench.console import run_memory

    readings = run_memory(2, 1.0, every=1)
    assert [at for at, _, _ in readings["page"]] == [0, 1, 2]
    assert [at for at, _, _ in readings["stalled"]] == [0, 1, 2]
    for kind in ("none", "hold"):
        assert len(readings[kind]) == 2 and readings[kind][-1][0] >= 1.0
    for kind in readings.values():
        assert all(traced > 0.0 and rss > traced for _, traced, rss in kind)
