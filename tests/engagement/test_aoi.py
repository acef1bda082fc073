"""Areas of interest: mapping gaze to AOIs, calibration, files (000 §III-A's calibrated A)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from regard.engagement.aoi import (
    AOI,
    AOIMap,
    CalibrationConfig,
    default_aoi_map,
    fit_aois,
    fit_aois_from_samples,
    load_aoi_map,
    save_aoi_map,
)
from regard.engagement.dgei import DGEI, DGEIConfig
from regard.errors import ConfigError, DataFormatError
from regard.types import GazeSample

D = math.radians


def two_region_map() -> AOIMap:
    return AOIMap(
        (
            AOI("robot_head", 0.0, 0.0, D(10), D(5)),
            AOI("screen", D(30), 0.0, D(15), D(10)),
        )
    )


@pytest.mark.parametrize(
    ("yaw_deg", "pitch_deg", "expected"),
    [
        pytest.param(0, 0, "robot_head", id="centre"),
        pytest.param(9.9, 0, "robot_head", id="inside-yaw-edge"),
        pytest.param(0, 5.1, "elsewhere", id="outside-pitch-edge"),
        pytest.param(7, 4, "elsewhere", id="outside-ellipse-corner"),
        pytest.param(30, -9, "screen", id="screen"),
        pytest.param(-90, 0, "elsewhere", id="far-away"),
    ],
)
def test_label(yaw_deg: float, pitch_deg: float, expected: str) -> None:
    assert two_region_map().label(D(yaw_deg), D(pitch_deg)) == expected


def test_overlap_goes_to_the_region_gaze_is_deepest_in() -> None:
    aoi_map = AOIMap((AOI("a", 0.0, 0.0, D(10), D(10)), AOI("b", D(8), 0.0, D(10), D(10))))
    assert aoi_map.label(D(3), 0.0) == "a"
    assert aoi_map.label(D(5), 0.0) == "b"  # equidistant: the later region, in both paths
    assert aoi_map.codes([D(5)], [0.0]).tolist() == [1]


def test_non_finite_directions_have_no_label() -> None:
    aoi_map = two_region_map()
    assert aoi_map.label(math.nan, 0.0) is None
    assert aoi_map.codes([math.inf, 0.0], [0.0, math.nan]).tolist() == [-1, -1]


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)), max_size=50))
def test_vectorised_codes_agree_with_label(points: list[tuple[float, float]]) -> None:
    aoi_map = default_aoi_map()
    yaw = [p[0] for p in points]
    pitch = [p[1] for p in points]
    assert aoi_map.label_many(yaw, pitch) == [aoi_map.label(y, p) for y, p in points]


def test_labels_and_robot_subset() -> None:
    aoi_map = default_aoi_map()
    assert aoi_map.labels == ("robot_head", "robot_body", "screen", "elsewhere")
    assert aoi_map.robot_labels == ("robot_head", "robot_body")
    assert aoi_map["screen"].yaw == pytest.approx(D(35))
    with pytest.raises(KeyError, match="no AOI 'door'"):
        aoi_map["door"]


def test_map_labels_unlabelled_samples_for_dgei() -> None:
    aoi_map = default_aoi_map()
    config = DGEIConfig(aois=aoi_map.labels, robot_prefix=aoi_map.robot_prefix)
    dgei = DGEI(config, aoi_map=aoi_map)
    for i in range(60):
        yaw = 0.0 if i < 30 else D(35)
        dgei.update(GazeSample(t=i / 30, person_id="p", yaw=yaw, pitch=0.0))
    assert dgei.components().ar == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        pytest.param(("", 0.0, 0.0, 0.1, 0.1), "AOI.name must not be empty", id="name"),
        pytest.param(("a", 4.0, 0.0, 0.1, 0.1), r"yaw=4.0 rad is outside \[-pi, pi\]", id="yaw"),
        pytest.param(("a", 0.0, 0.0, 0.0, 0.1), r"half_width=0.0 rad is outside", id="width"),
        pytest.param(("a", 0.0, 0.0, 0.1, math.nan), "half_height=nan", id="nan"),
    ],
)
def test_aoi_rejects_bad_geometry(
    args: tuple[str, float, float, float, float], message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        AOI(*args)


def test_map_rejects_bad_sets() -> None:
    a = AOI("a", 0.0, 0.0, 0.1, 0.1)
    with pytest.raises(ConfigError, match="at least one AOI"):
        AOIMap(())
    with pytest.raises(ConfigError, match="duplicate AOI names"):
        AOIMap((a, a))
    with pytest.raises(ConfigError, match="fallback 'a' is also a region's name"):
        AOIMap((a,), fallback="a")


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_save_load_round_trip(tmp_path: Path, suffix: str) -> None:
    aoi_map = AOIMap(two_region_map().aois, fallback="other", robot_prefix="robo")
    loaded = load_aoi_map(save_aoi_map(aoi_map, tmp_path / f"aois{suffix}"))
    assert loaded.labels == aoi_map.labels
    assert loaded.robot_prefix == "robo"
    for a, b in zip(loaded.aois, aoi_map.aois, strict=True):
        assert (a.yaw, a.pitch, a.half_width, a.half_height) == pytest.approx(
            (b.yaw, b.pitch, b.half_width, b.half_height)
        )


GOOD_ENTRY = {
    "name": "robot_head",
    "yaw_deg": 0,
    "pitch_deg": 0,
    "half_width_deg": 9,
    "half_height_deg": 8,
}


@pytest.mark.parametrize(
    ("data", "message"),
    [
        pytest.param({"aoi": []}, r"needs a non-empty list of \[\[aoi\]\] entries", id="empty"),
        pytest.param({"aoi": [GOOD_ENTRY], "colour": 1}, "unknown key.* colour", id="key"),
        pytest.param(
            {"aoi": [{**GOOD_ENTRY, "yaw_deg": "left"}]},
            r"aoi\[0\].yaw_deg: expected a number, got 'left'",
            id="yaw-text",
        ),
        pytest.param(
            {"aoi": [{"name": "x"}]}, r"aoi\[0\]: missing \['yaw_deg'", id="missing-field"
        ),
        pytest.param(
            {"aoi": [{**GOOD_ENTRY, "half_width_deg": -1}]},
            r"aoi\[0\]: AOI 'robot_head': half_width=.* is outside",
            id="negative-width",
        ),
        pytest.param({"aoi": [GOOD_ENTRY, GOOD_ENTRY]}, "duplicate AOI names", id="duplicate"),
    ],
)
def test_load_errors_name_file_and_entry(
    tmp_path: Path, data: dict[str, object], message: str
) -> None:
    path = tmp_path / "aois.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match=f"aois.json.*{message}"):
        load_aoi_map(path)


def test_load_errors_for_missing_and_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such AOI file"):
        load_aoi_map(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[aoi]\n")
    with pytest.raises(ConfigError, match="bad.toml: not valid TOML"):
        load_aoi_map(bad)


# --------------------------------------------------------------------------------------------
# Calibration
# --------------------------------------------------------------------------------------------

TRUTH = {"robot_head": (0.0, 0.0, D(2.0)), "screen": (D(35), D(-5), D(4.0))}


def calibration_session(
    rng: np.random.Generator, n: int = 120
) -> tuple[list[float], list[float], list[str]]:
    """n samples per AOI around its true centre with spread sigma, 10 % saccade outliers."""
    yaw: list[float] = []
    pitch: list[float] = []
    labels: list[str] = []
    for name, (cy, cp, sigma) in TRUTH.items():
        y = rng.normal(cy, sigma, n)
        p = rng.normal(cp, sigma, n)
        outliers = rng.random(n) < 0.1
        y[outliers] = rng.uniform(-1.0, 1.0, outliers.sum())
        yaw += y.tolist()
        pitch += p.tolist()
        labels += [name] * n
    return yaw, pitch, labels


def test_calibration_recovers_centres_and_extents(rng: np.random.Generator) -> None:
    yaw, pitch, labels = calibration_session(rng)
    aoi_map = fit_aois(yaw, pitch, labels)
    assert aoi_map.labels == ("robot_head", "screen", "elsewhere")
    for name, (cy, cp, sigma) in TRUTH.items():
        aoi = aoi_map[name]
        assert aoi.yaw == pytest.approx(cy, abs=D(1.0))
        assert aoi.pitch == pytest.approx(cp, abs=D(1.0))
        expected = max(D(3.0), 2.5 * sigma)
        assert aoi.half_width == pytest.approx(expected, rel=0.3)
        assert aoi.half_height == pytest.approx(expected, rel=0.3)
    fresh_yaw, fresh_pitch, fresh_labels = calibration_session(rng)
    fresh = zip(fresh_yaw, fresh_pitch, fresh_labels, strict=True)
    hits = np.mean([aoi_map.label(y, p) == lab for y, p, lab in fresh])
    assert hits > 0.8


def test_calibration_floor_and_sigma_are_configurable(rng: np.random.Generator) -> None:
    yaw, pitch, labels = calibration_session(rng)
    wide = fit_aois(yaw, pitch, labels, config=CalibrationConfig(min_half_width_deg=20.0))
    assert wide["robot_head"].half_width == pytest.approx(D(20.0))
    narrow = fit_aois(yaw, pitch, labels, config=CalibrationConfig(extent_sigma=1.0))
    assert narrow["screen"].half_width < fit_aois(yaw, pitch, labels)["screen"].half_width


def test_calibration_from_samples_ignores_invalid_and_fallback(rng: np.random.Generator) -> None:
    yaw, pitch, labels = calibration_session(rng)
    samples = [
        GazeSample(t=i / 30, person_id="p", yaw=y, pitch=p, aoi=lab)
        for i, (y, p, lab) in enumerate(zip(yaw, pitch, labels, strict=True))
    ]
    samples.append(GazeSample(t=99.0, person_id="p", aoi="elsewhere", yaw=0.0, pitch=0.0))
    samples.append(GazeSample(t=99.1, person_id="p", valid=False, aoi="door"))
    aoi_map = fit_aois_from_samples(samples)
    assert aoi_map.labels == ("robot_head", "screen", "elsewhere")


@pytest.mark.parametrize(
    ("yaw", "labels", "message"),
    [
        pytest.param([0.0] * 3, ["a", "a"], "of one length", id="lengths"),
        pytest.param([0.0] * 3, ["elsewhere", None, "elsewhere"], "name no AOI", id="fallback"),
        pytest.param(
            [0.0] * 10, ["a"] * 10, "AOI 'a' has 10 finite samples, needs at least 15", id="few"
        ),
        pytest.param([math.nan] * 20, ["a"] * 20, "AOI 'a' has 0 finite samples", id="non-finite"),
    ],
)
def test_calibration_errors(yaw: list[float], labels: list[str | None], message: str) -> None:
    with pytest.raises(DataFormatError, match=message):
        fit_aois(yaw, [0.0] * len(yaw), labels)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        pytest.param({"extent_sigma": 0.0}, r"extent_sigma=0.0 is outside \(0, 10\]", id="k"),
        pytest.param({"min_half_width_deg": 100.0}, "is outside", id="floor"),
        pytest.param({"min_samples": 1}, "min_samples=1 must be >= 2", id="samples"),
    ],
)
def test_calibration_config_ranges(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        CalibrationConfig(**kwargs)  # type: ignore[arg-type]
