"""Shared fixtures. ``seed`` prints its value and honours REGARD_TEST_SEED (as hmmlearn does)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import settings

# The same examples on every run and machine, no example database left behind: a property
# test fails for a change, not for a draw. `pytest --hypothesis-profile=explore` draws afresh.
settings.register_profile("repeatable", derandomize=True, database=None)
settings.register_profile("explore")
settings.load_profile("repeatable")


@pytest.fixture
def seed() -> int:
    """A test seed: REGARD_TEST_SEED if set, else 0; printed so a failure can be replayed."""
    value = int(os.environ.get("REGARD_TEST_SEED", "0"))
    print(f"seed = {value} (set REGARD_TEST_SEED to change it)")
    return value


@pytest.fixture
def rng(seed: int) -> np.random.Generator:
    """A numpy Generator seeded by :func:`seed`."""
    return np.random.default_rng(seed)


@pytest.fixture
def deterministic_torch() -> None:
    """One torch thread and deterministic algorithms, as ``regard train`` sets them."""
    from regard.behavior.modulation.sb3_dqn import configure_torch

    configure_torch()
