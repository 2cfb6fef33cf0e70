"""Cubic Hermite curves and C1 Hermite splines, with scipy's CubicHermiteSpline as oracle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline

from curvepatch.geometry import BezierCurve, DomainError, GeometryError, HermiteCurve, HermiteSpline


@st.composite
def hermite_data(draw):
    d = draw(st.integers(1, 4))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    return rng.uniform(-2, 2, (4, d))


def test_coefficients_solve_the_seeds_four_constraints():
    p0, p1, m0, m1 = np.array([[0.5, -1.0], [2.0, 3.0], [1.0, 0.0], [-4.0, 2.0]])
    curve = HermiteCurve(p0, p1, m0, m1)
    # x(0) = a0, x(1) = a0 + a1 + a2 + a3, x'(0) = a1, x'(1) = a1 + 2 a2 + 3 a3
    system = np.array([[1, 0, 0, 0], [1, 1, 1, 1], [0, 1, 0, 0], [0, 1, 2, 3]], dtype=float)
    expected = np.linalg.solve(system, np.stack([p0, p1, m0, m1]))
    np.testing.assert_allclose(curve.coefficients, expected, atol=1e-14)
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(curve.evaluate(t), (t[:, None] ** np.arange(4)) @ expected, atol=1e-14)


@settings(max_examples=50, deadline=None)
@given(data=hermite_data())
def test_end_constraints_and_bezier_form(data):
    p0, p1, m0, m1 = data
    curve = HermiteCurve(p0, p1, m0, m1)
    np.testing.assert_allclose(curve.evaluate(0.0), p0, atol=1e-14)
    np.testing.assert_allclose(curve.evaluate(1.0), p1, atol=1e-13)
    np.testing.assert_allclose(curve.derivative(0.0), m0, atol=1e-13)
    np.testing.assert_allclose(curve.derivative(1.0), m1, atol=1e-13)
    (bezier,) = curve.to_bezier()
    np.testing.assert_allclose(bezier.control_points, [p0, p0 + m0 / 3, p1 - m1 / 3, p1], atol=1e-15)
    t = np.linspace(0, 1, 17)
    np.testing.assert_allclose(bezier.evaluate(t), curve.evaluate(t), atol=1e-13)
    np.testing.assert_allclose(bezier.derivative(t, 2), curve.derivative(t, 2), atol=1e-12)
    back = bezier.to_hermite()
    for got, want in zip((back.p0, back.p1, back.m0, back.m1), (p0, p1, m0, m1)):
        np.testing.assert_allclose(got, want, atol=1e-13)


def test_derivatives_against_differences_and_zero_above_three():
    curve = HermiteCurve([0.0, 1.0, 2.0], [1.0, -1.0, 0.5], [3.0, 0.0, 1.0], [0.0, 2.0, -1.0])
    t = np.linspace(0.1, 0.9, 5)
    h = 1e-6
    np.testing.assert_allclose(curve.derivative(t), (curve.evaluate(t + h) - curve.evaluate(t - h)) / (2 * h),
                               atol=1e-8)
    np.testing.assert_allclose(curve.derivative(t, 3), np.broadcast_to(6 * curve.coefficients[3], (5, 3)), atol=1e-12)
    assert np.all(curve.derivative(t, 4) == 0)
    assert curve.derivative(t, 4).shape == (5, 3)


@pytest.mark.parametrize("knots", [None, [0.0, 0.5, 2.0, 2.25, 4.0]])
def test_spline_matches_scipy_cubic_hermite(knots):
    rng = np.random.default_rng(7)
    points = rng.uniform(-1, 1, (5, 3))
    tangents = rng.uniform(-2, 2, (5, 3))
    spline = HermiteSpline(points, tangents, knots)
    x = np.arange(5.0) if knots is None else np.array(knots)
    oracle = CubicHermiteSpline(x, points, tangents, axis=0)
    t = np.linspace(x[0], x[-1], 201)
    np.testing.assert_allclose(spline.evaluate(t), oracle(t), atol=1e-13)
    np.testing.assert_allclose(spline.derivative(t), oracle(t, 1), atol=1e-12)
    # At interior knots orders >= 2 are one-sided; compare away from them.
    inside = np.min(np.abs(t[:, None] - x[None, 1:-1]), axis=1) > 1e-9
    np.testing.assert_allclose(spline.derivative(t[inside], 2), oracle(t[inside], 2), atol=1e-10)
    np.testing.assert_array_equal(spline.breakpoints(), x)
    assert spline.domain == (x[0], x[-1])


def test_spline_is_c1_at_the_knots_and_interpolates():
    knots = np.array([0.0, 1.0, 3.0, 3.5])
    points = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, -1.0], [4.0, 0.0]])
    tangents = np.array([[1.0, 1.0], [2.0, 0.0], [0.0, -3.0], [1.0, 1.0]])
    spline = HermiteSpline(points, tangents, knots)
    np.testing.assert_allclose(spline.evaluate(knots), points, atol=1e-14)
    np.testing.assert_allclose(spline.derivative(knots), tangents, atol=1e-13)
    eps = 1e-7
    for knot in knots[1:-1]:
        np.testing.assert_allclose(spline.evaluate(knot - eps), spline.evaluate(knot + eps), atol=1e-6)
        np.testing.assert_allclose(spline.derivative(knot - eps), spline.derivative(knot + eps), atol=1e-5)


def test_spline_bezier_pieces_and_length():
    knots = [0.0, 2.0, 2.5]
    spline = HermiteSpline([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], [[1.0, 0.0], [0.5, 0.5], [1.0, -1.0]], knots)
    pieces = spline.to_bezier()
    assert len(pieces) == 2
    u = np.linspace(0, 1, 9)
    for piece, a, b in zip(pieces, knots[:-1], knots[1:]):
        np.testing.assert_allclose(piece.evaluate(u), spline.evaluate(a + (b - a) * u), atol=1e-14)
    assert spline.length() == pytest.approx(sum(piece.length() for piece in pieces), rel=1e-13)


@pytest.mark.parametrize(
    "call, pattern",
    [
        (lambda: HermiteCurve([0, 0], [1, 1, 1], [0, 0], [0, 0]), "^p1: expected 2 coordinates"),
        (lambda: HermiteCurve([0, 0], [1, 1], [0, np.nan], [0, 0]), "^m0: non-finite"),
        (lambda: HermiteCurve([[0, 0]], [1, 1], [0, 0], [0, 0]), "^p0: expected one point"),
        (lambda: HermiteSpline([[0, 0]], [[1, 0]]), "^points: need at least 2"),
        (lambda: HermiteSpline([[0, 0], [1, 1]], [[1, 0]]), "^tangents: expected one tangent per point"),
        (lambda: HermiteSpline([[0, 0], [1, 1]], [[1, 0, 0], [1, 0, 0]]), "^tangents: expected 2D"),
        (lambda: HermiteSpline([[0, 0], [1, 1], [2, 0]], [[1, 0]] * 3, [0, 1, 1]), r"^knots: must be strictly increasing, but knots\[2\]"),
        (lambda: HermiteSpline([[0, 0], [1, 1]], [[1, 0]] * 2, [0, 1, 2]), r"^knots: expected shape \(2,\)"),
        (lambda: HermiteSpline([[0, 0], [1, 1]], [[1, 0]] * 2, [0, np.inf]), "^knots: non-finite"),
        (lambda: HermiteSpline([[0, 0], [np.inf, 1]], [[1, 0]] * 2), "^points: non-finite"),
    ],
)
def test_bad_construction(call, pattern):
    with pytest.raises(GeometryError, match=pattern):
        call()


def test_parameters_outside_the_domain():
    spline = HermiteSpline([[0, 0], [1, 1]], [[1, 0]] * 2, [1.0, 3.0])
    with pytest.raises(DomainError, match="^t: 0.5 is outside the domain"):
        spline.evaluate(0.5)
    with pytest.raises(DomainError, match="^t:"):
        HermiteCurve([0], [1], [0], [0]).derivative(-1.0)
    with pytest.raises(GeometryError, match="^order:"):
        spline.derivative(2.0, order=-2)
    assert isinstance(HermiteCurve([0], [1], [0], [0]).to_bezier()[0], BezierCurve)


def test_hermite_objects_copy_their_inputs():
    p0 = np.array([0.0, 0.0])
    points = np.array([[0.0, 0.0], [1.0, 1.0]])
    curve = HermiteCurve(p0, [1.0, 1.0], [0.0, 0.0], [0.0, 0.0])
    spline = HermiteSpline(points, np.zeros((2, 2)))
    p0[0] = 9.0
    points[0, 0] = 9.0
    assert curve.p0[0] == 0.0 and spline.points[0, 0] == 0.0
    assert p0.flags.writeable and points.flags.writeable
    with pytest.raises(ValueError):
        spline.knots[0] = 1.0
