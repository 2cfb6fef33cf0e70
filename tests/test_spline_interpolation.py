"""C2 interpolating cubic B-splines and the banded solver (geometry/spline_interpolation.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline, make_interp_spline
from scipy.linalg import solve_banded as scipy_solve_banded

from curvepatch.geometry import GeometryError
from curvepatch.geometry.bspline import BSplineCurve
from curvepatch.geometry.spline_interpolation import data_parameters, interpolating_bspline, solve_banded

PARAMETERIZATIONS = ["chordal", "centripetal", "uniform"]


def well_spread_points(rng, m, d=2):
    """A random walk with steps of length in [0.2, 2]: no repeated points."""
    steps = rng.normal(size=(m - 1, d))
    steps *= (rng.uniform(0.2, 2.0, m - 1) / np.linalg.norm(steps, axis=1))[:, None]
    return np.concatenate([rng.normal(size=(1, d)), steps]).cumsum(axis=0)


def scipy_bc(end_conditions, tangents):
    if end_conditions == "clamped":
        return ([(1, tangents[0])], [(1, tangents[1])])
    return end_conditions


def test_data_parameters_follow_the_seed_definitions():
    points = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0], [3.0, 9.0]])
    assert np.array_equal(data_parameters(points, "uniform"), [0, 1, 2, 3])
    assert np.array_equal(data_parameters(points, "chordal"), [0, 5, 6, 10])
    assert np.allclose(data_parameters(points, "centripetal"), [0, 5**0.5, 5**0.5 + 1, 5**0.5 + 3], atol=1e-15)
    assert np.allclose(data_parameters(points, 0.25), np.concatenate([[0], np.cumsum([5**0.25, 1, 4**0.25])]))


@pytest.mark.parametrize("parameterization", PARAMETERIZATIONS)
@pytest.mark.parametrize(
    "m, end_conditions",
    [(m, bc) for m in (2, 3, 4, 7, 40) for bc in ("natural", "clamped", "not-a-knot") if bc != "not-a-knot" or m >= 4],
)
def test_matches_scipy_make_interp_spline(m, end_conditions, parameterization):
    rng = np.random.default_rng(m)
    points = well_spread_points(rng, m, d=3)
    tangents = rng.normal(size=(2, 3)) if end_conditions == "clamped" else None
    curve = interpolating_bspline(points, end_conditions, parameterization, tangents=tangents)
    t = data_parameters(points, parameterization)
    oracle = make_interp_spline(t, points, k=3, bc_type=scipy_bc(end_conditions, tangents))
    assert isinstance(curve, BSplineCurve) and curve.degree == 3
    assert np.array_equal(curve.knots, oracle.t)
    scale = max(1.0, np.abs(oracle.c).max())
    assert np.abs(curve.control_points - oracle.c).max() <= 1e-12 * scale
    x = rng.uniform(0, t[-1], 500)
    for order in range(3):
        assert np.abs(curve.derivative(x, order) - oracle(x, nu=order)).max() <= 1e-11 * scale


@pytest.mark.parametrize("end_conditions", ["natural", "clamped", "not-a-knot"])
def test_matches_scipy_cubic_spline(end_conditions):
    rng = np.random.default_rng(3)
    points = well_spread_points(rng, 12)
    tangents = rng.normal(size=(2, 2)) if end_conditions == "clamped" else None
    curve = interpolating_bspline(points, end_conditions, "centripetal", tangents=tangents)
    t = data_parameters(points, "centripetal")
    bc_type = ((1, tangents[0]), (1, tangents[1])) if end_conditions == "clamped" else end_conditions
    oracle = CubicSpline(t, points, bc_type=bc_type)
    x = np.linspace(0, t[-1], 1001)
    assert np.allclose(curve.evaluate(x), oracle(x), atol=1e-12, rtol=0)


def jumps_at_joins(curve, order):
    """|left - right| of the order-th derivative at each interior break, from the exact Bezier pieces."""
    breaks = curve.breakpoints()
    pieces = curve.to_bezier()
    widths = np.diff(breaks)
    left = np.array([p.derivative(1.0, order) / widths[j] ** order for j, p in enumerate(pieces[:-1])])
    right = np.array([p.derivative(0.0, order) / widths[j + 1] ** order for j, p in enumerate(pieces[1:])])
    return np.linalg.norm(left - right, axis=-1)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(4, 25),
    st.sampled_from(PARAMETERIZATIONS),
    st.sampled_from(["natural", "clamped", "not-a-knot"]),
)
def test_interpolates_and_is_c2(seed, m, parameterization, end_conditions):
    rng = np.random.default_rng(seed)
    points = well_spread_points(rng, m)
    tangents = rng.normal(size=(2, 2)) if end_conditions == "clamped" else None
    curve = interpolating_bspline(points, end_conditions, parameterization, tangents=tangents)
    t = data_parameters(points, parameterization)
    assert curve.domain == (0.0, t[-1])
    assert np.allclose(curve.evaluate(t), points, atol=1e-12 * max(1.0, np.abs(points).max()), rtol=0)
    scale = max(1.0, np.abs(curve.control_points).max())
    for order in range(3):
        assert jumps_at_joins(curve, order).max() <= 1e-9 * scale * max(1.0, 1.0 / np.diff(t).min()) ** order
    if end_conditions == "natural":
        assert np.allclose(curve.derivative([0.0, t[-1]], 2), 0.0, atol=1e-9 * scale)
    elif end_conditions == "clamped":
        assert np.allclose(curve.derivative([0.0, t[-1]], 1), tangents, atol=1e-10 * scale)
    else:
        # not-a-knot: t_1 and t_(m-2) are not breaks, so the third derivative is continuous there too.
        assert not np.isin(t[[1, -2]], curve.breakpoints()).any()


def test_third_derivative_jumps_so_the_joins_are_real():
    points = np.array([[0.0, 0.0], [1.0, 2.0], [2.5, 0.5], [3.0, 3.0], [5.0, 1.0]])
    curve = interpolating_bspline(points)
    assert jumps_at_joins(curve, 3).min() > 1e-3


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_natural_spline_minimizes_bending_energy(seed):
    """Among C2 cubic interpolants on the same parameters, natural ends minimize the integral of |C''|^2."""
    rng = np.random.default_rng(seed)
    points = well_spread_points(rng, 8)
    natural = interpolating_bspline(points, "natural")
    other = interpolating_bspline(points, "clamped", tangents=natural.derivative([0.0, natural.domain[1]]) + rng.normal(size=(2, 2)))
    nodes, weights = np.polynomial.legendre.leggauss(4)  # exact for the degree-2 integrand |C''|^2 per span

    def energy(curve):
        breaks = curve.breakpoints()
        a, b = breaks[:-1, None], breaks[1:, None]
        t = 0.5 * (a + b) + 0.5 * (b - a) * nodes
        second = curve.derivative(t, 2)
        return float(np.sum(0.5 * (b - a) * (np.einsum("sqd,sqd->sq", second, second) @ np.diag(weights))))

    assert energy(natural) < energy(other)


def test_two_points_give_a_line_or_a_hermite_cubic():
    points = np.array([[0.0, 0.0], [3.0, 4.0]])
    line = interpolating_bspline(points)
    t = np.linspace(0, 5, 11)
    assert np.allclose(line.evaluate(t), np.outer(t / 5, points[1]), atol=1e-14)
    tangents = np.array([[1.0, 0.0], [0.0, 1.0]])
    cubic = interpolating_bspline(points, "clamped", tangents=tangents)
    # Hermite cubic on [0, 5]: Bezier points P0, P0 + 5/3 T0, P1 - 5/3 T1, P1.
    assert np.allclose(cubic.control_points, [points[0], points[0] + 5 / 3 * tangents[0], points[1] - 5 / 3 * tangents[1], points[1]], atol=1e-14)


def test_repeated_points_with_uniform_parameters_are_allowed():
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 1.0]])
    curve = interpolating_bspline(points, parameterization="uniform")
    assert np.allclose(curve.evaluate([0, 1, 2, 3]), points, atol=1e-14)


def banded_storage(matrix, lower, upper):
    n = matrix.shape[0]
    band = np.zeros((lower + upper + 1, n))
    for i in range(n):
        for j in range(max(0, i - lower), min(n, i + upper + 1)):
            band[upper + i - j, j] = matrix[i, j]
    return band


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40), st.integers(0, 3), st.integers(0, 3))
def test_solve_banded_matches_scipy(seed, n, lower, upper):
    rng = np.random.default_rng(seed)
    matrix = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - lower), min(n, i + upper + 1)):
            matrix[i, j] = rng.normal()
    matrix += (lower + upper + 1) * 2.0 * np.eye(n)  # well conditioned, but pivoting still happens
    band = banded_storage(matrix, lower, upper)
    rhs = rng.normal(size=(n, 2))
    expected = scipy_solve_banded((lower, upper), band, rhs)
    assert np.allclose(solve_banded((lower, upper), band, rhs), expected, atol=1e-12, rtol=1e-12)
    assert np.allclose(solve_banded((lower, upper), band, rhs[:, 0]), expected[:, 0], atol=1e-12, rtol=1e-12)


def test_solve_banded_pivots_past_a_zero_diagonal_and_reports_singular():
    matrix = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 2.0], [0.0, 3.0, 1.0]])
    band = banded_storage(matrix, 1, 1)
    rhs = np.array([1.0, 2.0, 3.0])
    assert np.allclose(solve_banded((1, 1), band, rhs), np.linalg.solve(matrix, rhs), atol=1e-15)
    singular = banded_storage(np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 1.0, 1.0]]), 1, 1)
    with pytest.raises(GeometryError, match="band: the matrix is singular"):
        solve_banded((1, 1), singular, rhs)
    with pytest.raises(GeometryError, match=r"band: expected shape \(3, n\)"):
        solve_banded((1, 1), band[:2], rhs)
    with pytest.raises(GeometryError, match=r"rhs: expected shape \(3,\)"):
        solve_banded((1, 1), band, rhs[:2])


@pytest.mark.parametrize(
    "points, kwargs, match",
    [
        ([[0, 0], [1, 0], [1, 0], [2, 1]], {}, r"points: points\[1\] and points\[2\] coincide"),
        ([[0, 0], [1, 0], [1, 0], [2, 1]], {"parameterization": "centripetal"}, r"points\[1\] and points\[2\] coincide"),
        ([[0, 0]], {}, r"points: need at least 2 point"),
        ([[0, 0], [1, 0], [2, 1]], {"end_conditions": "not-a-knot"}, r"points: need at least 4 point"),
        ([[0, 0], [1, 0], [2, 1]], {"end_conditions": "periodic"}, r"end_conditions: unknown value 'periodic'"),
        ([[0, 0], [1, 0], [2, 1]], {"end_conditions": "clamped"}, r"tangents: clamped end conditions need tangents"),
        ([[0, 0], [1, 0], [2, 1]], {"end_conditions": "clamped", "tangents": [[1, 0]]}, r"tangents: expected shape \(2, 2\)"),
        ([[0, 0], [1, 0], [2, 1]], {"tangents": [[1, 0], [0, 1]]}, r"tangents: only used with end_conditions='clamped'"),
        ([[0, 0], [1, np.inf], [2, 1]], {}, r"points: non-finite"),
        ([[0, 0], [1, 0], [2, 1]], {"parameterization": "arc"}, r"parameterization: unknown value 'arc'"),
        ([[0, 0], [1, 0], [2, 1]], {"parameterization": -1.0}, r"parameterization: alpha must be >= 0"),
    ],
)
def test_bad_input(points, kwargs, match):
    with pytest.raises(GeometryError, match=match):
        interpolating_bspline(points, **kwargs)
