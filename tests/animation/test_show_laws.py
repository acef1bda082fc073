"""The algebra's laws, stated in regard.animation.show's docstring, as hypothesis properties."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from regard.animation.show import Show, group, loop, sequence
from tests.animation.strategies import shows, times

FAST = settings(max_examples=60, deadline=None)


def close(a: dict[str, float], b: dict[str, float], tol: float = 1e-9) -> bool:
    return a.keys() == b.keys() and all(
        math.isclose(a[k], b[k], rel_tol=tol, abs_tol=tol) for k in a
    )


@FAST
@given(shows(), shows())
def test_sequence_durations_add(a: Show, b: Show) -> None:
    assert sequence(a, b).duration == a.duration + b.duration


@FAST
@given(shows(selects=False), shows(selects=False), shows(selects=False), times)
def test_sequence_is_associative(a: Show, b: Show, c: Show, t: float) -> None:
    # Without random_select a show does not depend on the key that positions derive.
    left = sequence(sequence(a, b), c)
    right = sequence(a, sequence(b, c))
    assert math.isclose(left.duration, right.duration)
    if not math.isclose(t, a.duration + b.duration) and not math.isclose(t, a.duration):
        assert close(left.sample(t), right.sample(t))


@FAST
@given(shows(), shows(), times)
def test_adding_then_subtracting_b_gives_back_a(a: Show, b: Show, t: float) -> None:
    got = ((a + b) - b).sample(t)
    want = a.sample(t)
    scale = 1.0 + max((abs(v) for v in b.sample(t).values()), default=0.0)
    for dof in want:
        assert math.isclose(got[dof], want[dof], abs_tol=1e-9 * scale)
    for dof in got.keys() - want.keys():
        assert math.isclose(got[dof], 0.0, abs_tol=1e-9 * scale)


@pytest.mark.slow
@FAST
@given(shows(), shows(), shows(), times)
def test_sum_is_commutative_and_associative(a: Show, b: Show, c: Show, t: float) -> None:
    assert close((a + b).sample(t), (b + a).sample(t))
    assert close(((a + b) + c).sample(t), (a + (b + c)).sample(t), tol=1e-9)


@FAST
@given(shows(), shows(), st.floats(-3, 3), st.floats(-3, 3), times)
def test_scalar_laws(a: Show, b: Show, k: float, m: float, t: float) -> None:
    assert (1 * a).sample(t) == a.sample(t)
    assert close((k * (m * a)).sample(t), ((k * m) * a).sample(t))
    assert close((k * (a + b)).sample(t), (k * a + k * b).sample(t))


@FAST
@given(shows(dofs=("head_lr", "head_ud")), shows(dofs=("eyes_lr", "lid_left")), times)
def test_group_of_disjoint_dofs_is_commutative(a: Show, b: Show, t: float) -> None:
    assert group(a, b).sample(t) == group(b, a).sample(t)
    assert group(a, b).duration == max(a.duration, b.duration)


@FAST
@given(shows(), st.integers(1, 4), st.floats(0.001, 0.999))
def test_loop_duration_and_periodicity(a: Show, n: int, phase: float) -> None:
    looped = loop(a, times=n) if a.duration > 0 else None
    if looped is None:
        return
    assert math.isclose(looped.duration, n * a.duration)
    _assert_periodic(a, looped, n, phase * a.duration)


def _assert_periodic(a: Show, looped: Show, n: int, t: float) -> None:
    """Iteration i of ``looped`` at ``t`` is ``a`` at ``t`` under key mix(0, i), wherever ``a``
    is continuous at ``t``: where it jumps (the end of an iteration of a loop inside ``a``),
    the rounding of ``t + i * duration`` decides which side is sampled."""
    from regard.animation.show import mix_key

    for i in range(n):
        key = mix_key(0, i)
        if not close(a.sample(t - 1e-9, key), a.sample(t + 1e-9, key), tol=1e-5):
            continue
        assert close(looped.sample(t + i * a.duration), a.sample(t, key), tol=1e-6)


def test_loop_periodicity_skips_the_boundary_of_a_loop_inside() -> None:
    """A loop of three 0.389-s moves sampled at a third of its duration: exactly where its
    first move ends and the second starts, so the law holds only away from it."""
    from regard.animation.primitives import move_to

    inner = loop(loop(move_to("head_lr", 1.0, 0.38910380958784974), 3), 1)
    _assert_periodic(inner, loop(inner, times=2), 2, inner.duration / 3)
    _assert_periodic(inner, loop(inner, times=2), 2, inner.duration / 3 + 0.05)


@FAST
@given(shows(), shows(), times)
def test_combinators_do_not_mutate_their_arguments(a: Show, b: Show, t: float) -> None:
    before_a, before_b = a.sample(t), b.sample(t)
    for combined in (group(a, b), sequence(a, b), a + b, a - b, 2.0 * a):
        combined.sample(t)
        combined.bind({"head_lr": 1.0})
    assert a.sample(t) == before_a
    assert b.sample(t) == before_b
