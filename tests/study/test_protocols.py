"""000 §IV's Experiment 01 and 02 protocols."""

from __future__ import annotations

from collections import Counter

import pytest

from regard.behavior.modulation.goals import Goal
from regard.errors import ConfigError
from regard.study.protocols import (
    EXPERIMENT_01,
    EXPERIMENT_02,
    REFERENCE_LEVELS,
    Controller,
    Experiment02,
    Phase,
    get_protocol,
)


def test_reference_levels_are_the_papers() -> None:
    assert REFERENCE_LEVELS == {Goal.LOW: 0.0, Goal.MEDIUM: 50.0, Goal.HIGH: 100.0}


def test_experiment_01_is_six_minutes_counterbalanced() -> None:
    condition, phases = EXPERIMENT_01.session(0)
    assert condition == "dynamic-first"
    assert [p.name for p in phases] == [
        "dynamic/LGM", "dynamic/MGM", "dynamic/HGM",
        "baseline/LGM", "baseline/MGM", "baseline/HGM",
    ]  # fmt: skip
    assert sum(p.duration_s for p in phases) == 360.0
    assert {p.controller for p in phases[:3]} == {Controller.POLICY}
    assert {p.controller for p in phases[3:]} == {Controller.RANDOM}
    condition, phases = EXPERIMENT_01.session(1)
    assert condition == "baseline-first"
    assert [p.mode for p in phases] == ["baseline"] * 3 + ["dynamic"] * 3


def test_experiment_02_gives_ten_per_condition_for_thirty() -> None:
    counts = Counter(EXPERIMENT_02.session(i)[0] for i in range(30))
    assert counts == {"LGM": 10, "MGM": 10, "HGM": 10}
    condition, (inactive, active) = EXPERIMENT_02.session(2)
    assert condition == "HGM"
    assert (inactive.controller, inactive.duration_s) == (Controller.INACTIVE, 60.0)
    assert (active.controller, active.duration_s, active.goal) == (
        Controller.POLICY,
        180.0,
        Goal.HIGH,
    )


@pytest.mark.parametrize(
    ("name", "expected"),
    [pytest.param("01", "01", id="01"), pytest.param("2", "02", id="2")],
)
def test_get_protocol(name: str, expected: str) -> None:
    assert get_protocol(name).name == expected


def test_bad_protocols_raise() -> None:
    with pytest.raises(ConfigError, match="unknown experiment '03'; use one of 01, 02"):
        get_protocol("03")
    with pytest.raises(ConfigError, match="Phase 'x': duration_s=0.0 must be > 0 s"):
        Phase("x", "m", Goal.LOW, Controller.POLICY, 0.0)
    with pytest.raises(ConfigError, match="Experiment02 phases must be > 0 s"):
        Experiment02(inactive_s=-1.0)
