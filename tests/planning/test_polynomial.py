"""Degree-9 flat-output polynomials meet their ten boundary conditions."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import polynomial as npoly
from numpy.testing import assert_allclose

from rollocli.planning import FlatPolynomials, hermite_weights

vec = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3)


@settings(max_examples=60, deadline=None)
@given(vec, vec, vec, vec, st.floats(0.3, 8.0))
def test_boundary_conditions(
    p0: list[float], v0: list[float], p1: list[float], v1: list[float], T: float
) -> None:
    f = FlatPolynomials.make(p0, v0, [p1], [v1], T)
    # Independent check: differentiate the power-series coefficients with numpy.
    c = f.coefficients()[0]  # (10, 3) in powers of t
    for axis in range(3):
        ca = c[:, axis]
        for r, (start, end) in enumerate(
            [(p0[axis], p1[axis]), (v0[axis], v1[axis]), (0, 0), (0, 0), (0, 0)]
        ):
            d = npoly.polyder(ca, r) if r else ca
            scale = max(1.0, abs(start), abs(end)) / min(1.0, T) ** r
            assert_allclose(npoly.polyval(0.0, d), start, atol=1e-8 * scale)
            assert_allclose(npoly.polyval(T, d), end, atol=1e-8 * scale)
    # The vectorised evaluation agrees with the power series inside the interval.
    tau = np.linspace(0.0, 1.0, 7)
    for r in range(3):
        got = f.evaluate(tau, r)[0]
        want = np.stack([npoly.polyval(tau * T, npoly.polyder(c[:, a], r)) for a in range(3)], 1)
        assert_allclose(got, want, atol=1e-7 * max(1.0, float(np.abs(want).max())))


def test_shapes_and_hand_values() -> None:
    # Rest to rest over 1 m along x: symmetric, so the midpoint is at 0.5 m.
    f = FlatPolynomials.make(
        [0.0, 0.0], [0.0, 0.0], [[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]], [0.0, 0.0], [2.0, 1.0, 4.0]
    )
    out = f.evaluate(np.linspace(0, 1, 5), 0)
    assert out.shape == (3, 5, 2)
    assert_allclose(out[0, 2], [0.5, 0.0], atol=1e-12)
    assert_allclose(f.at_time(1.0)[0], [0.5, 0.0], atol=1e-12)
    assert_allclose(hermite_weights([0.0, 1.0]), [[1, 0, 0, 0], [0, 0, 1, 0]], atol=1e-12)
