"""The perception benchmark's pieces run and measure what they say (a few frames)."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("mediapipe")
pytest.importorskip("skimage")
pytest.importorskip("norfair")

from bench.perception import (
    FOUR,
    WARMUP,
    Timing,
    face_frames,
    interleaved,
    mesh_runner,
    stage_runner,
)

from regard.perception.faces import FaceDetectorConfig
from regard.perception.pipeline import PerceptionConfig


def test_timing_figures_by_hand() -> None:
    t = Timing("x", seconds=[0.01, 0.03], cpu=[0.02, 0.02], found=[1, 3], own_s=[0.005, 0.015])
    assert t.fps == pytest.approx(50.0)
    assert t.cpu_fps == pytest.approx(50.0)
    assert t.median_ms == pytest.approx(20.0)
    assert t.faces == 2.0
    assert t.own_share == pytest.approx(0.5)
    assert math.isnan(Timing("y", seconds=[0.1]).own_share)


@pytest.mark.slow
def test_interleaved_runs_find_the_four_faces() -> None:
    frames = face_frames(WARMUP + 3, FOUR)
    mesh, close = mesh_runner(4)
    stage_run, stage = stage_runner(PerceptionConfig(faces=FaceDetectorConfig(max_faces=4)))
    try:
        timings = interleaved(frames, {"mesh": mesh, "stage": stage_run})
    finally:
        close()
        stage.close()
    assert len(timings["stage"].seconds) == 3 and len(timings["mesh"].cpu) == 3
    assert timings["stage"].faces == 4.0
    assert 0.0 < timings["stage"].own_share < 1.0
