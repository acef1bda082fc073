"""The latency benchmark's pieces run and measure what they say (a few frames)."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("mediapipe")
pytest.importorskip("skimage")
pytest.importorskip("norfair")

from bench.latency import Latency, moving_frames, run

from regard.robots.simulated import SimulatedRobot


def test_percentiles_by_hand() -> None:
    assert Latency.ms([0.01, 0.03]) == pytest.approx(20.0)
    assert Latency.ms([0.0, 0.1], 95) == pytest.approx(95.0)
    assert math.isnan(Latency.ms([]))


@pytest.mark.slow
def test_every_command_is_split_into_its_parts() -> None:
    robot = SimulatedRobot()
    lat = run(moving_frames(12), robot, warmup=4)
    assert lat.total and lat.frames + lat.dropped == 12
    for total, *parts in zip(lat.total, lat.queue, lat.models, lat.perception, lat.command,
                             strict=True):  # fmt: skip
        assert all(p >= 0 for p in parts)
        assert sum(parts) == pytest.approx(total, abs=1e-6)


@pytest.mark.slow
def test_on_a_machine_slower_than_the_camera_every_frame_counts_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Each look at the clock finds 0.3 s gone (10 frames at 30 fps): most frames are dropped,
    the last one is processed, and none is counted twice."""
    import bench.latency

    now = [0.0]

    def slow_clock() -> float:
        now[0] += 0.3
        return now[0]

    monkeypatch.setattr(bench.latency.time, "perf_counter", slow_clock)
    lat = run(moving_frames(12), SimulatedRobot(), warmup=2)
    assert lat.frames + lat.dropped == 12
    assert lat.dropped > lat.frames >= 1
