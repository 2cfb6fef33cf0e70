"""Knot machinery (geometry/knots.py) against scipy.interpolate.BSpline, exact arithmetic and properties."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline

from curvepatch.geometry import DomainError, GeometryError
from curvepatch.geometry import knots as K
from curvepatch.geometry.bernstein import de_casteljau


def random_knots(rng: np.random.Generator, degree: int, n_control: int, clamped: bool) -> np.ndarray:
    """A valid knot vector on domain [0, 1]: random interior knots, some repeated up to ``degree`` times."""
    n_inner = n_control - degree - 1
    inner = np.sort(rng.uniform(0.02, 0.98, n_inner))
    # Repeat some interior knots (multiplicity <= degree keeps the curve connected).
    i = 0
    while i < n_inner:
        if rng.random() < 0.3:
            run = int(rng.integers(1, degree + 1))
            inner[i : i + run] = inner[i]
            i += run
        else:
            i += 1
    inner = np.sort(inner)
    if clamped:
        return np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])
    before = np.sort(rng.uniform(-1.0, -0.01, degree))
    after = np.sort(rng.uniform(1.01, 2.0, degree))
    return np.concatenate([before, [0.0], inner, [1.0], after])


def random_case(seed: int):
    rng = np.random.default_rng(seed)
    degree = int(rng.integers(1, 8))
    n_control = int(rng.integers(degree + 1, degree + 14))
    knots = random_knots(rng, degree, n_control, clamped=bool(rng.random() < 0.5))
    coefficients = rng.normal(size=(n_control, 3))
    t = np.concatenate([[0.0, 1.0], knots[(knots > 0) & (knots < 1)], rng.uniform(0.0, 1.0, 40)])
    return rng, degree, knots, coefficients, t


def scipy_derivative(knots, degree, coefficients, t, order):
    if order > degree:
        return np.zeros(t.shape + coefficients.shape[1:])
    return BSpline(knots, coefficients, degree)(t, nu=order)


SEEDS = list(range(60))


@pytest.mark.parametrize("seed", SEEDS)
def test_de_boor_matches_scipy(seed):
    _, degree, knots, coefficients, t = random_case(seed)
    expected = BSpline(knots, coefficients, degree)(t)
    scale = max(1.0, np.abs(coefficients).max())
    assert np.abs(K.de_boor(knots, degree, coefficients, t) - expected).max() <= 1e-12 * scale


@pytest.mark.parametrize("seed", SEEDS)
def test_basis_and_derivatives_match_scipy(seed):
    _, degree, knots, coefficients, t = random_case(seed)
    n_control = coefficients.shape[0]
    span, values = K.basis_function_derivatives(knots, degree, t, degree + 2)
    assert values.shape == t.shape + (degree + 3, degree + 1)
    columns = span[:, None] - degree + np.arange(degree + 1)
    for order in range(degree + 3):
        # All basis functions at once: coefficients = identity.
        expected = scipy_derivative(knots, degree, np.eye(n_control), t, order)
        scale = max(1.0, np.abs(expected).max())
        assert np.abs(values[:, order] - np.take_along_axis(expected, columns, axis=1)).max() <= 1e-10 * scale
        # The basis outside the span's window is zero.
        outside = np.ones_like(expected, dtype=bool)
        np.put_along_axis(outside, columns, False, axis=1)
        assert np.all(expected[outside] == 0.0)
    span0, basis = K.basis_functions(knots, degree, t)
    assert np.array_equal(span0, span)
    assert np.allclose(basis, values[:, 0], atol=1e-15, rtol=0)


@pytest.mark.parametrize("seed", SEEDS[:30])
def test_derivative_coefficients_match_scipy_derivative(seed):
    _, degree, knots, coefficients, t = random_case(seed)
    d_knots, d_coefficients = K.derivative_coefficients(knots, degree, coefficients)
    assert d_knots.size == knots.size - 2 and d_coefficients.shape[0] == coefficients.shape[0] - 1
    expected = BSpline(knots, coefficients, degree)(t, nu=1)
    scale = max(1.0, np.abs(expected).max())
    assert np.abs(K.de_boor(d_knots, degree - 1, d_coefficients, t) - expected).max() <= 1e-11 * scale
    if degree >= 2 and np.all(np.unique(knots[(knots > 0) & (knots < 1)], return_counts=True)[1] < degree):
        # Where scipy can differentiate twice, so can the derivative spline.
        dd_knots, dd_coefficients = K.derivative_coefficients(d_knots, degree - 1, d_coefficients)
        expected2 = BSpline(knots, coefficients, degree).derivative(2)(t)
        scale2 = max(1.0, np.abs(expected2).max())
        assert np.abs(K.de_boor(dd_knots, degree - 2, dd_coefficients, t) - expected2).max() <= 1e-10 * scale2


def cox_de_boor_exact(knots, degree, i, t):
    """N_(i,degree)(t) by the textbook recursion in exact rationals (0/0 := 0)."""
    if degree == 0:
        return Fraction(1) if knots[i] <= t < knots[i + 1] else Fraction(0)
    value = Fraction(0)
    if knots[i + degree] != knots[i]:
        value += (t - knots[i]) / (knots[i + degree] - knots[i]) * cox_de_boor_exact(knots, degree - 1, i, t)
    if knots[i + degree + 1] != knots[i + 1]:
        value += (
            (knots[i + degree + 1] - t)
            / (knots[i + degree + 1] - knots[i + 1])
            * cox_de_boor_exact(knots, degree - 1, i + 1, t)
        )
    return value


def test_basis_functions_full_matches_exact_recursion():
    knots = [Fraction(v) for v in ("0", "0", "0", "0", "1/5", "1/2", "1/2", "7/10", "1", "1", "1", "1")]
    degree = 3
    n_control = len(knots) - degree - 1
    ts = [Fraction(k, 17) for k in range(17)]
    full = K.basis_functions_full(np.array([float(v) for v in knots]), degree, np.array([float(v) for v in ts]))
    assert full.shape == (len(ts), n_control)
    for row, t in zip(full, ts):
        exact = [float(cox_de_boor_exact(knots, degree, i, t)) for i in range(n_control)]
        assert np.allclose(row, exact, atol=1e-15, rtol=0)
    # At t = hi the last basis function is 1 (closed domain end, not the half-open recursion).
    end = K.basis_functions_full(np.array([float(v) for v in knots]), degree, 1.0)
    assert np.allclose(end, np.eye(n_control)[-1], atol=0)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_basis_partition_of_unity_and_nonnegative(seed):
    rng, degree, knots, _, t = random_case(seed)
    _, values = K.basis_functions(knots, degree, t)
    assert np.all(values >= 0.0)
    assert np.allclose(values.sum(axis=-1), 1.0, atol=1e-14, rtol=0)
    full = K.basis_functions_full(knots, degree, t)
    assert np.allclose(full.sum(axis=-1), 1.0, atol=1e-14, rtol=0)
    assert np.all(np.count_nonzero(full, axis=-1) <= degree + 1)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_find_span_brackets_parameter(seed):
    rng, degree, knots, coefficients, t = random_case(seed)
    n_control = coefficients.shape[0]
    span = K.find_span(knots, degree, t)
    assert np.all((span >= degree) & (span <= n_control - 1))
    assert np.all(knots[span] < knots[span + 1])  # never an empty span
    inner = t < 1.0
    assert np.all((knots[span] <= t)[inner] & (t < knots[span + 1])[inner])
    assert np.all(knots[span[~inner] + 1] == 1.0)  # t = hi: the last non-empty span


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_insert_knot_keeps_the_spline(seed):
    rng, degree, knots, coefficients, t = random_case(seed)
    u = float(rng.uniform(0.0, 1.0))
    existing = int(np.count_nonzero(knots == u))
    times = int(rng.integers(1, degree - existing + 1))
    new_knots, new_coefficients = K.insert_knot(knots, degree, coefficients, u, times)
    assert new_coefficients.shape == (coefficients.shape[0] + times, 3)
    assert np.count_nonzero(new_knots == u) == existing + times
    assert np.all(np.diff(new_knots) >= 0)
    expected = BSpline(knots, coefficients, degree)(t)
    assert np.abs(BSpline(new_knots, new_coefficients, degree)(t) - expected).max() <= 1e-12 * max(
        1.0, np.abs(coefficients).max()
    )


def test_insert_knot_refuses_multiplicity_above_degree():
    knots = K.clamped_knots(7, 3)  # interior knots 1/4, 1/2, 3/4
    coefficients = np.arange(14.0).reshape(7, 2)
    once, c_once = K.insert_knot(knots, 3, coefficients, 0.5, 2)
    assert np.count_nonzero(once == 0.5) == 3  # 0.5 was already a knot
    with pytest.raises(GeometryError, match=r"times: knot 0.5 already has multiplicity 3"):
        K.insert_knot(once, 3, c_once, 0.5)
    with pytest.raises(GeometryError, match="times"):
        K.insert_knot(knots, 3, coefficients, 0.0)  # a clamped end already has degree + 1
    with pytest.raises(DomainError, match="t:"):
        K.insert_knot(knots, 3, coefficients, 1.5)


def test_insert_knot_at_unclamped_end_puts_end_point_on_curve():
    degree = 3
    knots = K.uniform_knots(7, degree)
    coefficients = np.random.default_rng(3).normal(size=(7, 2))
    assert np.count_nonzero(knots == 0.0) == 1
    new_knots, new_coefficients = K.insert_knot(knots, degree, coefficients, 0.0, degree - 1)
    t = np.linspace(0.0, 1.0, 50)
    assert np.allclose(K.de_boor(new_knots, degree, new_coefficients, t), BSpline(knots, coefficients, degree)(t), atol=1e-13)
    # With the end knot at multiplicity p the curve starts at the control point before the run,
    # and the control points before that one no longer influence the domain (accepted, never used).
    first = int(np.flatnonzero(new_knots == 0.0)[0])
    assert first == degree and new_knots[degree + 1] == 0.0
    assert np.allclose(new_coefficients[first - 1], K.de_boor(knots, degree, coefficients, 0.0), atol=1e-14)
    moved = new_coefficients.copy()
    moved[: first - 1] += 100.0
    assert np.allclose(K.de_boor(new_knots, degree, moved, t), K.de_boor(new_knots, degree, new_coefficients, t), atol=0)
    with pytest.raises(GeometryError, match="at most 0 more allowed"):
        K.insert_knot(new_knots, degree, new_coefficients, 0.0)


def bezier_values(breaks, pieces, t):
    j = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, breaks.size - 2)
    local = (t - breaks[j]) / (breaks[j + 1] - breaks[j])
    return np.array([de_casteljau(pieces[jj], s) for jj, s in zip(j, local)])


@pytest.mark.parametrize("seed", SEEDS[:30])
def test_decompose_to_bezier_reproduces_and_equals_knot_insertion(seed):
    rng, degree, knots, coefficients, _ = random_case(seed)
    breaks, pieces = K.decompose_to_bezier(knots, degree, coefficients)
    inside = np.unique(knots[(knots >= 0) & (knots <= 1)])
    assert np.array_equal(breaks, inside)
    assert pieces.shape == (breaks.size - 1, degree + 1, 3)
    t = rng.uniform(0.0, 1.0, 1000)
    expected = BSpline(knots, coefficients, degree)(t)
    assert np.abs(bezier_values(breaks, pieces, t) - expected).max() <= 1e-12 * max(1.0, np.abs(coefficients).max())
    # Independent route: Boehm-insert every domain knot to multiplicity p, then read off the pieces.
    k, c = knots, coefficients
    for value in inside:
        need = degree - int(np.count_nonzero(k == value))
        if need > 0:
            k, c = K.insert_knot(k, degree, c, value, need)
    # C(0) = c[k - p] with k the last index of the knot 0 (clamped: c[0]).
    first = int(np.flatnonzero(k == 0.0)[-1]) - degree
    for j in range(breaks.size - 1):
        assert np.allclose(pieces[j], c[first + j * degree : first + j * degree + degree + 1], atol=1e-12, rtol=0)


def test_trailing_shapes_act_componentwise():
    rng = np.random.default_rng(7)
    knots = random_knots(rng, 4, 9, clamped=False)
    grid = rng.normal(size=(9, 2, 3))
    t = rng.uniform(0, 1, (5, 4))
    values = K.de_boor(knots, 4, grid, t)
    assert values.shape == (5, 4, 2, 3)
    flat = K.de_boor(knots, 4, grid.reshape(9, 6), t)
    assert np.array_equal(values.reshape(5, 4, 6), flat)
    scalar = K.de_boor(knots, 4, grid[:, 0, 0], 0.25)
    assert scalar.shape == () and np.isclose(scalar, BSpline(knots, grid[:, 0, 0], 4)(0.25), atol=1e-13)
    new_knots, new_grid = K.insert_knot(knots, 4, grid, 0.3)
    assert new_grid.shape == (10, 2, 3)
    breaks, pieces = K.decompose_to_bezier(knots, 4, grid)
    assert pieces.shape == (breaks.size - 1, 5, 2, 3)
    d_knots, d_grid = K.derivative_coefficients(knots, 4, grid)
    assert d_grid.shape == (8, 2, 3)


def test_knot_constructors():
    clamped = K.clamped_knots(7, 3, domain=(2.0, 5.0))
    assert clamped.tolist() == [2.0] * 4 + [2.75, 3.5, 4.25] + [5.0] * 4
    assert K.knot_domain(clamped, 3) == (2.0, 5.0)
    uniform = K.uniform_knots(7, 3, domain=(0.0, 4.0))
    assert np.allclose(uniform, np.arange(-3.0, 8.0), atol=1e-15)
    assert K.knot_domain(uniform, 3) == (0.0, 4.0)
    assert np.allclose(np.diff(K.uniform_knots(9, 2, domain=(-1.0, 0.5))), 1.5 / 7)
    # A clamped spline with n_control = degree + 1 is the Bezier curve on its control points.
    points = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [4.0, 0.0]])
    t = np.linspace(0, 1, 11)
    assert np.allclose(K.de_boor(K.clamped_knots(4, 3), 3, points, t), de_casteljau(points, t), atol=1e-15)


@pytest.mark.parametrize(
    "knots, degree, n_control, match",
    [
        ([0, 0, 1, 1], 1, 3, r"knots: expected 5 knots \(control points 3 \+ degree 1 \+ 1\), got 4"),
        ([0, 0, 0.6, 0.4, 1, 1], 1, 4, r"knots: knots must be non-decreasing, but knots\[3\] = 0.4 < knots\[2\] = 0.6"),
        ([0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1], 2, 6, r"interior knot 0.5 at index 3 is repeated 3 times.*disconnected"),
        ([0, 0, 0, 0, 0, 1, 1, 1, 1], 3, 5, r"knot 0.0 at index 0 is repeated 5 times; a degree-3 spline allows at most degree \+ 1 = 4"),
        ([0, 0, 1, np.nan], 1, 2, r"knots: non-finite value (np\.float64\()?nan\)? at index \(3,\)"),
        ([0, 0, 0, 0, 0, 0], 2, 3, r"knots: empty domain"),
        ([0, 1, 2], 3, 1, r"knots: a degree-3 spline needs at least 4 control points, got 1"),
        ([[0, 0], [1, 1]], 1, 2, r"knots: expected a 1-D knot vector"),
    ],
)
def test_validate_knots_rejects_bad_vectors(knots, degree, n_control, match):
    with pytest.raises(GeometryError, match=match):
        K.validate_knots(knots, degree, n_control)


def test_validate_knots_names_the_argument_and_accepts_c0_joins():
    with pytest.raises(GeometryError, match=r"^u_knots: "):
        K.validate_knots([0, 0, 1], 1, 3, name="u_knots")
    with pytest.raises(GeometryError, match="degree: must be >= 1"):
        K.validate_knots([0, 1, 2], 0, 2)
    # Multiplicity == degree inside is a C0 corner: allowed, and the curve passes through that control point.
    knots = K.validate_knots([0, 0, 0, 0.5, 0.5, 1, 1, 1], 2, 5)
    points = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0], [4.0, 0.0]])
    assert np.allclose(K.de_boor(knots, 2, points, 0.5), points[2], atol=1e-15)


def test_array_level_evaluators_accept_a_jump_and_evaluate_right_continuously():
    # Degree 1 derivative of a C0 quadratic: multiplicity 2 = degree + 1 at 0.5 (a jump).
    knots = np.array([0, 0, 0, 0.5, 0.5, 1, 1, 1.0])
    points = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0], [4.0, 0.0]])
    d_knots, d_points = K.derivative_coefficients(knots, 2, points)
    right = BSpline(d_knots, d_points, 1)(0.5)
    assert np.allclose(K.de_boor(d_knots, 1, d_points, 0.5), right, atol=1e-14)
    left = BSpline(d_knots, d_points, 1)(np.nextafter(0.5, 0))
    assert not np.allclose(left, right)
    with pytest.raises(GeometryError, match="jumps there"):
        K.derivative_coefficients(d_knots, 1, d_points)


def test_parameters_outside_domain_and_bad_coefficients():
    knots = K.clamped_knots(5, 2)
    points = np.zeros((5, 2))
    with pytest.raises(DomainError, match=r"t: (np\.float64\()?1\.5\)? is outside the domain \[0\.0, 1\.0\]"):
        K.de_boor(knots, 2, points, [0.2, 1.5])
    with pytest.raises(GeometryError, match="t: non-finite"):
        K.basis_functions(knots, 2, np.inf)
    # Round-off within the slack is clamped onto the end.
    assert np.isfinite(K.de_boor(knots, 2, points, 1.0 + 1e-14)).all()
    with pytest.raises(GeometryError, match="coefficients: non-finite"):
        K.de_boor(knots, 2, [[0, 0]] * 4 + [[np.nan, 0]], 0.5)
    with pytest.raises(GeometryError, match=r"knots: expected 7 knots \(control points 4"):
        K.de_boor(knots, 2, points[:4], 0.5)
    with pytest.raises(GeometryError, match="order: must be >= 0"):
        K.basis_function_derivatives(knots, 2, 0.5, -1)
    with pytest.raises(GeometryError, match="domain"):
        K.clamped_knots(5, 2, domain=(1.0, 1.0))
    with pytest.raises(GeometryError, match="n_control: must be >= 3"):
        K.uniform_knots(2, 2)
