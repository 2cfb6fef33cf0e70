"""B-spline and NURBS editing: elevation, reduction, knot removal, splitting, isocurves, periodic
interpolation, partial revolution and zero weights.

Oracles: dense samples of the original model, Splipy (exact order raising
and periodic cubic interpolation), geomdl (knot insertion and removal, NURBS
evaluation with a zero weight), exact Gauss-Legendre least squares, and
closed forms (circles of revolution).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import splipy
import splipy.curve_factory
from geomdl import BSpline, NURBS
from geomdl import operations as geomdl_operations
from hypothesis import given, settings
from hypothesis import strategies as st

from curvepatch.geometry import (
    BezierCurve,
    BSplineCurve,
    BSplineSurface,
    DomainError,
    GeometryError,
    interpolating_bspline,
    nurbs_sphere,
    nurbs_torus,
    periodic_bspline,
    surface_of_revolution,
)
from curvepatch.geometry.spline_interpolation import data_parameters

DENSE = np.linspace(0.0, 1.0, 4001)


def random_curve(seed: int, count: int = 7, degree: int = 3, rational: bool = False, dimension: int = 2, knots=None):
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0.3, 3.0, count) if rational else None
    return BSplineCurve(rng.uniform(-2.0, 2.0, (count, dimension)), knots, degree, weights)


def dense(curve: BSplineCurve, count: int = 4001) -> np.ndarray:
    return np.linspace(*curve.domain, count)


def max_gap(a: BSplineCurve, b: BSplineCurve, t: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(a.evaluate(t) - b.evaluate(t), axis=-1)))


def splipy_curve(curve: BSplineCurve) -> splipy.Curve:
    return splipy.Curve(splipy.BSplineBasis(curve.degree + 1, curve.knots), curve.control_points)


# -- degree elevation -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("times", [1, 2, 3])
def test_elevation_leaves_the_curve_in_place(rational, times):
    curve = random_curve(1, 8, 3, rational, knots=[0, 0, 0, 0, 0.2, 0.5, 0.5, 0.7, 1, 1, 1, 1])
    elevated = curve.elevate(times)
    assert elevated.degree == 3 + times and elevated.is_rational == rational
    assert max_gap(curve, elevated, DENSE) <= 1e-12 * 4
    # Every distinct knot gains `times` copies: continuity stays C^(p-m) at each.
    for value in np.unique(curve.knots):
        assert np.count_nonzero(elevated.knots == value) == np.count_nonzero(curve.knots == value) + times


def test_three_span_cubic_elevated_once_has_nine_points():
    curve = random_curve(2, 6, 3)
    assert curve.breakpoints().size - 1 == 3
    assert curve.elevate().control_points.shape[0] == 9


@pytest.mark.parametrize("times", [1, 2])
def test_elevation_matches_splipy_raise_order(times):
    curve = random_curve(3, 7, 3, knots=[0, 0, 0, 0, 0.3, 0.3, 0.6, 1, 1, 1, 1])
    oracle = splipy_curve(curve)
    oracle.raise_order(times)
    elevated = curve.elevate(times)
    np.testing.assert_allclose(elevated.knots, oracle.knots(0, with_multiplicities=True), atol=1e-15)
    np.testing.assert_allclose(elevated.control_points, oracle.controlpoints, atol=1e-12)


def test_elevation_of_a_closed_curve_stays_closed_and_unclamped():
    curve = periodic_bspline(np.random.default_rng(4).uniform(-1, 1, (6, 2)), degree=3)
    elevated = curve.elevate()
    t = dense(curve)
    assert max_gap(curve, elevated, t) <= 1e-12
    lo, hi = elevated.domain
    for order in range(3):
        np.testing.assert_allclose(elevated.derivative(lo, order), elevated.derivative(hi, order), atol=1e-9)
    assert elevated.knots[0] < lo


@pytest.mark.parametrize("du, dv", [(1, 0), (0, 2), (2, 1)])
def test_surface_elevation_in_either_direction(du, dv):
    sphere = nurbs_sphere()
    elevated = sphere.elevate(du, dv)
    assert elevated.degree == (2 + du, 2 + dv)
    rng = np.random.default_rng(5)
    u, v = rng.uniform(size=(2, 3000))
    assert np.abs(elevated.evaluate(u, v) - sphere.evaluate(u, v)).max() <= 1e-12
    np.testing.assert_allclose(np.linalg.norm(elevated.evaluate(u, v), axis=-1), 1.0, atol=1e-13)


def test_polynomial_surface_elevation_matches_splipy():
    rng = np.random.default_rng(6)
    net = rng.uniform(-1, 1, (5, 4, 3))
    surface = BSplineSurface(net, [0, 0, 0, 0.4, 0.7, 1, 1, 1], [0, 0, 0.3, 0.7, 1, 1], 2, 1)
    oracle = splipy.Surface(
        splipy.BSplineBasis(3, surface.knots_u), splipy.BSplineBasis(2, surface.knots_v), net.transpose(1, 0, 2).reshape(-1, 3)
    )
    oracle.raise_order(1, 2)
    elevated = surface.elevate(1, 2)
    np.testing.assert_allclose(elevated.knots_u, oracle.knots(0, with_multiplicities=True), atol=1e-15)
    np.testing.assert_allclose(elevated.knots_v, oracle.knots(1, with_multiplicities=True), atol=1e-15)
    np.testing.assert_allclose(elevated.control_net, oracle.controlpoints, atol=1e-12)


# -- degree reduction -------------------------------------------------------------------------------------------
def gauss_least_squares(curve: BezierCurve, target: int, fixed_ends: bool) -> np.ndarray:
    """The L2-best degree-``target`` control points by exact Gauss-Legendre quadrature (degree 2n integrand)."""
    nodes, weights = np.polynomial.legendre.leggauss(curve.degree + 1)
    t = 0.5 * (nodes + 1.0)
    basis = np.array([[math.comb(target, i) * s**i * (1 - s) ** (target - i) for i in range(target + 1)] for s in t])
    values = curve.evaluate(t)
    root = np.sqrt(weights)[:, None]
    if not fixed_ends:
        return np.linalg.lstsq(root * basis, root * values, rcond=None)[0]
    ends = curve.control_points[[0, -1]]
    rhs = values - basis[:, [0, -1]] @ ends
    inner = np.linalg.lstsq(root * basis[:, 1:-1], root * rhs, rcond=None)[0]
    return np.concatenate([ends[:1], inner, ends[1:]])


@pytest.mark.parametrize("method", ["least_squares", "constrained"])
@pytest.mark.parametrize("degree, times", [(3, 1), (5, 2), (6, 1)])
def test_bezier_reduction_is_the_least_squares_best_and_its_bound_holds(method, degree, times):
    curve = BezierCurve(np.random.default_rng(degree).uniform(-1, 1, (degree + 1, 3)))
    reduced, error = curve.reduce_degree(times, method=method)
    assert reduced.degree == degree - times
    expected = gauss_least_squares(curve, degree - times, method == "constrained")
    np.testing.assert_allclose(reduced.control_points, expected, atol=1e-10)
    sampled = float(np.max(np.linalg.norm(reduced.evaluate(DENSE) - curve.evaluate(DENSE), axis=-1)))
    assert sampled <= error <= 1.1 * sampled + 1e-15
    if method == "constrained":
        np.testing.assert_array_equal(reduced.control_points[[0, -1]], curve.control_points[[0, -1]])


def test_rational_bezier_reduction_bound_holds():
    curve = BezierCurve([[0, 0], [1, 2], [2, -1], [3, 1]], [1.0, 2.0, 0.5, 1.0])
    reduced, error = curve.reduce_degree(method="constrained")
    sampled = float(np.max(np.linalg.norm(reduced.evaluate(DENSE) - curve.evaluate(DENSE), axis=-1)))
    assert sampled <= error < 1.0


def test_reduction_refuses_an_unmet_tolerance():
    curve = BezierCurve([[0, 0], [1, 3], [2, -3], [3, 0]])
    _, error = curve.reduce_degree()
    with pytest.raises(GeometryError, match="^tolerance: .*more than tolerance"):
        curve.reduce_degree(tolerance=0.5 * error)
    assert curve.reduce_degree(tolerance=2 * error)[1] == error
    spline = random_curve(7, 7, 3)
    _, spline_error = spline.reduce_degree()
    with pytest.raises(GeometryError, match="^tolerance: "):
        spline.reduce_degree(tolerance=0.5 * spline_error)


@pytest.mark.parametrize("rational", [False, True])
def test_bspline_reduction_bound_holds_against_dense_samples(rational):
    curve = random_curve(8, 9, 4, rational, knots=[0, 0, 0, 0, 0, 0.25, 0.5, 0.5, 0.8, 1, 1, 1, 1, 1])
    _, exact_removals_error = curve.reduce_degree()
    for tolerance in (None, 1.5 * exact_removals_error, 3.0 * exact_removals_error):
        reduced, error = curve.reduce_degree(tolerance=tolerance)
        assert reduced.degree == 3
        assert max_gap(curve, reduced, DENSE) <= error
        if tolerance is not None:
            assert error <= tolerance


def test_a_nurbs_reduction_with_non_positive_weights_is_refused():
    points = [[1.181, -0.236], [-1.247, -1.637], [0.738, 0.363], [-0.182, -1.561], [0.044, -0.011], [1.301, -0.267]]
    curve = BSplineCurve(points, degree=3, weights=[2.377, 0.355, 0.938, 2.65, 1.245, 2.818])
    with pytest.raises(GeometryError, match="^reduce_degree: .*weights <= 0"):
        curve.reduce_degree()


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    degree=st.integers(1, 6),
    times=st.integers(1, 3),
    method=st.sampled_from(["least_squares", "constrained"]),
)
def test_bezier_elevation_then_reduction_returns_the_original(seed, degree, times, method):
    curve = BezierCurve(np.random.default_rng(seed).uniform(-1, 1, (degree + 1, 2)))
    back, error = curve.elevate(times).reduce_degree(times, method=method)
    np.testing.assert_allclose(back.control_points, curve.control_points, atol=1e-9)
    assert error <= 1e-9


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    degree=st.integers(1, 4),
    spans=st.integers(1, 4),
    times=st.integers(1, 2),
    rational=st.booleans(),
)
def test_bspline_elevation_then_reduction_returns_the_original(seed, degree, spans, times, rational):
    rng = np.random.default_rng(seed)
    interior = np.sort(rng.uniform(0.1, 0.9, spans - 1))
    knots = np.concatenate([np.zeros(degree + 1), interior, np.ones(degree + 1)])
    curve = random_curve(seed, degree + spans, degree, rational, knots=knots)
    back, error = curve.elevate(times).reduce_degree(times)
    assert back.degree == degree
    np.testing.assert_allclose(back.knots, curve.knots, atol=1e-15)
    np.testing.assert_allclose(back.control_points, curve.control_points, atol=1e-8)
    assert error <= 1e-8


# -- knot removal -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("rational", [False, True])
def test_an_inserted_knot_is_removed_exactly(rational):
    curve = random_curve(9, 7, 3, rational)
    refined = curve.insert_knot(0.42, 2)
    removed, count = refined.remove_knot(0.42)
    assert count == 2
    np.testing.assert_allclose(removed.knots, curve.knots, atol=0)
    np.testing.assert_allclose(removed.control_points, curve.control_points, atol=1e-12)


def test_removal_undoes_geomdls_knot_insertion():
    curve = random_curve(10, 6, 3)
    oracle = BSpline.Curve()
    oracle.degree = 3
    oracle.ctrlpts = curve.control_points.tolist()
    oracle.knotvector = curve.knots.tolist()
    geomdl_operations.insert_knot(oracle, [0.6], [2])
    refined = BSplineCurve(oracle.ctrlpts, oracle.knotvector, 3)
    np.testing.assert_allclose(refined.control_points, curve.insert_knot(0.6, 2).control_points, atol=1e-14)
    removed, count = refined.remove_knot(0.6)
    assert count == 2
    np.testing.assert_array_equal(removed.knots, curve.knots)
    np.testing.assert_allclose(removed.control_points, curve.control_points, atol=1e-12)


def test_impossible_removal_reports_zero_where_geomdl_moves_the_curve():
    # The peer's case: a knot whose removal cannot be exact. geomdl removes it anyway.
    curve = BSplineCurve(
        [[5, 5], [10, 10], [20, 15], [35, 15], [45, 10], [50, 5]], [0, 0, 0, 0, 0.33, 0.66, 1, 1, 1, 1], 3
    )
    oracle = BSpline.Curve()
    oracle.degree = 3
    oracle.ctrlpts = curve.control_points.tolist()
    oracle.knotvector = curve.knots.tolist()
    geomdl_operations.remove_knot(oracle, [0.33], [1])
    moved = np.max(np.linalg.norm(np.array(oracle.evaluate_list(DENSE.tolist())) - curve.evaluate(DENSE), axis=-1))
    assert moved > 0.5
    same, count = curve.remove_knot(0.33)
    assert count == 0 and same is curve
    assert curve.remove_knot(0.33, tolerance=0.1 * moved)[1] == 0
    removed, count = curve.remove_knot(0.33, tolerance=10 * moved)
    assert count == 1
    assert max_gap(curve, removed, DENSE) <= 10 * moved


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), tolerance=st.floats(1e-4, 1.0), rational=st.booleans())
def test_removal_never_moves_the_curve_more_than_the_tolerance(seed, tolerance, rational):
    curve = random_curve(seed, 8, 3, rational, knots=[0, 0, 0, 0, 0.3, 0.5, 0.5, 0.8, 1, 1, 1, 1])
    for knot in (0.3, 0.5, 0.8):
        removed, count = curve.remove_knot(knot, tolerance=tolerance)
        assert np.count_nonzero(removed.knots == knot) == np.count_nonzero(curve.knots == knot) - count
        assert max_gap(curve, removed, DENSE) <= tolerance


def test_surface_knot_removal_in_either_direction():
    sphere = nurbs_sphere()
    rng = np.random.default_rng(11)
    u, v = rng.uniform(size=(2, 2000))
    refined = sphere.insert_knot_u(0.4, 2).insert_knot_v(0.3)
    back_u, count_u = refined.remove_knot_u(0.4)
    back, count_v = back_u.remove_knot_v(0.3)
    assert (count_u, count_v) == (2, 1)
    np.testing.assert_allclose(back.control_net, sphere.control_net, atol=1e-12)
    assert sphere.remove_knot_u(0.25)[1] == 0
    loose, count = sphere.remove_knot_v(0.5, tolerance=0.2)
    assert np.abs(loose.evaluate(u, v) - sphere.evaluate(u, v)).max() <= 0.2
    assert count == np.count_nonzero(sphere.knots_v == 0.5) - np.count_nonzero(loose.knots_v == 0.5)


# -- splitting and segments -------------------------------------------------------------------------------------
def is_clamped(curve: BSplineCurve) -> bool:
    p = curve.degree
    return bool(np.all(curve.knots[: p + 1] == curve.knots[0]) and np.all(curve.knots[-p - 1 :] == curve.knots[-1]))


@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("t", [0.37, 0.5])
def test_split_gives_two_exact_clamped_pieces(rational, t):
    curve = random_curve(12, 8, 3, rational, knots=[0, 0, 0, 0, 0.2, 0.5, 0.5, 0.7, 1, 1, 1, 1])
    left, right = curve.split(t)
    assert left.domain == (0.0, t) and right.domain == (t, 1.0)
    assert is_clamped(left) and is_clamped(right)
    a, b = np.linspace(0.0, t, 2001), np.linspace(t, 1.0, 2001)
    assert max_gap(curve, left, a) <= 1e-12 * 4 and max_gap(curve, right, b) <= 1e-12 * 4


def test_split_of_a_closed_curve_and_a_segment():
    curve = periodic_bspline(np.random.default_rng(13).uniform(-1, 1, (6, 3)))
    left, right = curve.split(0.45)
    assert is_clamped(left) and is_clamped(right)
    piece = curve.segment(0.1, 0.8)
    assert piece.domain == (0.1, 0.8) and is_clamped(piece)
    t = np.linspace(0.1, 0.8, 2001)
    assert max_gap(curve, piece, t) <= 1e-12
    whole = curve.segment(*curve.domain)
    assert max_gap(curve, whole, dense(curve)) <= 1e-12 and is_clamped(whole)


def test_split_agrees_with_geomdl():
    curve = random_curve(14, 7, 3)
    oracle = BSpline.Curve()
    oracle.degree = 3
    oracle.ctrlpts = curve.control_points.tolist()
    oracle.knotvector = curve.knots.tolist()
    pieces = geomdl_operations.split_curve(oracle, 0.3)
    for mine, theirs in zip(curve.split(0.3), pieces):
        np.testing.assert_allclose(mine.control_points, theirs.ctrlpts, atol=1e-12)
        lo, hi = mine.domain  # geomdl maps each piece's knots onto [0, 1]
        np.testing.assert_allclose((mine.knots - lo) / (hi - lo), theirs.knotvector, atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), degree=st.integers(1, 5), at_knot=st.booleans(), t=st.floats(0.05, 0.95))
def test_split_pieces_join_with_the_curves_continuity(seed, degree, at_knot, t):
    rng = np.random.default_rng(seed)
    multiplicity = int(rng.integers(1, degree + 1)) if at_knot else 0
    knots = np.concatenate([np.zeros(degree + 1), [0.3], np.full(multiplicity, t if at_knot else 0.6), np.ones(degree + 1)])
    knots.sort()
    if at_knot and t == 0.3:
        return
    curve = random_curve(seed, knots.size - degree - 1, degree, knots=knots)
    left, right = curve.split(t)
    m = int(np.count_nonzero(curve.knots == t))
    scale = max(1.0, float(np.abs(curve.derivative(t, degree)).max()))
    for order in range(degree - m + 1):
        np.testing.assert_allclose(left.derivative(t, order), right.derivative(t, order), atol=1e-7 * scale * 10**order)


def test_surface_split_in_either_direction():
    torus = nurbs_torus()
    rng = np.random.default_rng(15)
    u, v = rng.uniform(size=(2, 2000))
    a, b = torus.split_u(0.3)
    assert a.domain[0] == (0.0, 0.3) and b.domain[0] == (0.3, 1.0)
    assert np.abs(a.evaluate(0.3 * u, v) - torus.evaluate(0.3 * u, v)).max() <= 1e-12
    assert np.abs(b.evaluate(0.3 + 0.7 * u, v) - torus.evaluate(0.3 + 0.7 * u, v)).max() <= 1e-12
    c, d = torus.split_v(0.6)
    assert np.abs(c.evaluate(u, 0.6 * v) - torus.evaluate(u, 0.6 * v)).max() <= 1e-12
    assert np.abs(d.evaluate(u, 0.6 + 0.4 * v) - torus.evaluate(u, 0.6 + 0.4 * v)).max() <= 1e-12


# -- isocurves ----------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [0.0, 0.3, 0.5, 1.0])
def test_isocurves_are_exact_bspline_curves(value):
    sphere = nurbs_sphere()
    along_v = sphere.isocurve(u=value)
    along_u = sphere.isocurve(v=value)
    assert isinstance(along_v, BSplineCurve) and along_v.is_rational
    np.testing.assert_array_equal(along_v.knots, sphere.knots_v)
    assert np.abs(along_v.evaluate(DENSE) - sphere.evaluate(value, DENSE)).max() <= 1e-14
    assert np.abs(along_u.evaluate(DENSE) - sphere.evaluate(DENSE, value)).max() <= 1e-14
    # A latitude circle of the unit sphere: radius cos(latitude) at constant height.
    height = sphere.evaluate(0.0, value)[2]
    np.testing.assert_allclose(np.hypot(*along_u.evaluate(DENSE)[:, :2].T), math.sqrt(max(0.0, 1 - height**2)), atol=1e-14)


# -- periodic interpolation -------------------------------------------------------------------------------------
@pytest.mark.parametrize("count", [3, 4, 9])
def test_periodic_interpolation_matches_splipy(count):
    points = np.random.default_rng(count).uniform(-1, 1, (count, 3))
    curve = interpolating_bspline(points, periodic=True)
    oracle = splipy.curve_factory.cubic_curve(points, boundary=splipy.curve_factory.Boundary.PERIODIC)
    t = dense(curve)
    assert oracle.end(0) == pytest.approx(curve.domain[1], abs=1e-14)
    assert np.abs(oracle(t) - curve.evaluate(t)).max() <= 1e-12
    params = data_parameters(np.concatenate([points, points[:1]]), "chordal")
    assert np.abs(curve.evaluate(params[:-1]) - points).max() <= 1e-13
    lo, hi = curve.domain
    for order in range(3):
        np.testing.assert_allclose(curve.derivative(lo, order), curve.derivative(hi, order), atol=1e-11)


def test_periodic_interpolation_takes_a_closed_input_and_other_parameterizations():
    points = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    closed = interpolating_bspline(np.concatenate([points, points[:1]]), periodic=True)
    open_ = interpolating_bspline(points, periodic=True)
    np.testing.assert_array_equal(closed.control_points, open_.control_points)
    uniform = interpolating_bspline(points, periodic=True, parameterization="uniform")
    assert uniform.domain == (0.0, 4.0)
    np.testing.assert_allclose(uniform.evaluate([0.0, 1.0, 2.0, 3.0]), points, atol=1e-15)


# -- partial revolution -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("angle", [0.2, math.pi / 2, 2.0, math.pi, 4.5, 1.5 * math.pi, 2 * math.pi])
def test_partial_revolution_is_exact(angle):
    profile = BSplineCurve([[1.0, 0.0, 0.0], [2.0, 0.0, 1.0], [1.5, 0.0, 2.0], [1.0, 0.0, 3.0]], degree=2)
    surface = surface_of_revolution(profile, angle=angle)
    arcs = math.ceil(angle / (math.pi / 2) - 1e-12)
    assert surface.control_net.shape[0] == 2 * arcs + 1
    grid = surface.grid(np.linspace(0, 1, 801), np.linspace(0, 1, 9))
    expected = profile.evaluate(np.linspace(0, 1, 9))
    np.testing.assert_allclose(np.hypot(grid[..., 0], grid[..., 1]), np.broadcast_to(expected[:, 0], grid.shape[:2]), atol=1e-14)
    np.testing.assert_allclose(grid[..., 2], np.broadcast_to(expected[:, 2], grid.shape[:2]), atol=1e-14)
    theta = np.unwrap(np.arctan2(grid[..., 1], grid[..., 0]), axis=0)
    assert np.all(np.diff(theta, axis=0) > 0)
    np.testing.assert_allclose(theta[-1], angle, atol=1e-13)


def test_full_revolution_is_unchanged_by_the_default_angle():
    profile = BSplineCurve([[1.0, 0.0, 0.0], [2.0, 0.0, 1.0], [1.0, 0.0, 2.0]], degree=2)
    full = surface_of_revolution(profile)
    explicit = surface_of_revolution(profile, angle=2 * math.pi)
    np.testing.assert_array_equal(full.control_net, explicit.control_net)
    np.testing.assert_array_equal(full.weights, explicit.weights)


# -- zero weights -------------------------------------------------------------------------------------------------
def test_a_zero_weight_drops_its_point_from_both_sums_as_geomdl_does():
    points = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 1.0], [4.0, 0.0]])
    weights = np.array([1.0, 0.0, 2.0, 1.0, 1.0])
    curve = BSplineCurve(points, degree=2, weights=weights)
    basis = curve.basis_functions(DENSE) * weights
    expected = (basis @ points) / basis.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(curve.evaluate(DENSE), expected, atol=1e-14)
    oracle = NURBS.Curve()
    oracle.degree = 2
    oracle.ctrlpts = points.tolist()
    oracle.weights = weights.tolist()
    oracle.knotvector = curve.knots.tolist()
    np.testing.assert_allclose(curve.evaluate(DENSE), oracle.evaluate_list(DENSE.tolist()), atol=1e-12)
    assert np.all(np.isfinite(curve.derivative(DENSE, 2)))


def test_a_vanishing_denominator_is_a_domain_error_naming_the_parameter():
    curve = BSplineCurve([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0]], degree=2, weights=[0.0, 1.0, 1.0, 0.0])
    assert np.all(np.isfinite(curve.evaluate([0.1, 0.5, 0.9])))
    for t in (0.0, 1.0):
        with pytest.raises(DomainError, match=f"^t: .*vanishes at t = {t!r}"):
            curve.evaluate([0.5, t])
        with pytest.raises(DomainError, match="^t: "):
            curve.derivative(t)
    net = np.random.default_rng(16).uniform(-1, 1, (3, 3, 3))
    weights = np.ones((3, 3))
    weights[0, 0] = 0.0
    surface = BSplineSurface(net, [0, 0, 0, 1, 1, 1], [0, 0, 0, 1, 1, 1], 2, 2, weights)
    assert np.all(np.isfinite(surface.evaluate(0.5, [0.0, 0.5])))
    with pytest.raises(DomainError, match=r"^u, v: .*\(0\.0, 0\.0\)"):
        surface.evaluate([0.5, 0.0], [0.5, 0.0])
    with pytest.raises(DomainError, match="^u, v: "):
        surface.grid(3, 3)
    assert np.all(np.isfinite(surface.grid([0.2, 0.8], [0.0, 1.0])))


def test_zero_weight_curves_split_elevate_and_keep_their_shape():
    curve = BSplineCurve(
        [[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 1.0], [4.0, 0.0]], degree=3, weights=[1.0, 0.0, 0.0, 1.0, 1.0]
    )
    assert max_gap(curve, curve.elevate(), DENSE) <= 1e-12
    left, right = curve.split(0.4)
    assert max_gap(curve, left, np.linspace(0, 0.4, 1001)) <= 1e-12
    assert max_gap(curve, right, np.linspace(0.4, 1.0, 1001)) <= 1e-12


def test_zero_weight_points_survive_bezier_conversion_and_revolution():
    curve = BSplineCurve(
        [[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 1.0], [4.0, 0.0]], degree=3, weights=[1.0, 0.0, 1.0, 1.0, 1.0]
    )
    pieces = curve.to_bezier()
    joined = BSplineCurve.from_bezier(pieces, curve.breakpoints())
    assert max_gap(curve, joined, DENSE) <= 1e-12
    profile = BezierCurve([[1.0, 0.0, 0.0], [2.0, 0.0, 1.0], [1.0, 0.0, 2.0]], [1.0, 0.0, 1.0])  # a segment
    surface = surface_of_revolution(profile, angle=1.0)
    grid = surface.grid(np.linspace(0, 1, 11), np.linspace(0, 1, 11))
    np.testing.assert_allclose(np.hypot(grid[..., 0], grid[..., 1]), 1.0, atol=1e-14)
    np.testing.assert_allclose(grid[:, :, 2], np.broadcast_to(profile.evaluate(np.linspace(0, 1, 11))[:, 2], (11, 11)), atol=1e-14)


# -- properties over random knot vectors ------------------------------------------------------------------------
@st.composite
def knot_vectors(draw, max_degree: int = 5):
    """A clamped knot vector with random interior knots and multiplicities, and its degree."""
    degree = draw(st.integers(1, max_degree))
    interior = draw(st.lists(st.sampled_from([0.1, 0.25, 0.4, 0.5, 0.75, 0.9]), max_size=6))
    values, counts = np.unique(interior, return_counts=True)
    counts = np.minimum(counts, degree)
    inner = np.repeat(values, counts)
    return degree, np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])


@settings(max_examples=50, deadline=None)
@given(knots=knot_vectors(), times=st.integers(1, 3), rational=st.booleans(), seed=st.integers(0, 10_000))
def test_elevation_is_exact_and_minimal_on_any_knot_vector(knots, times, rational, seed):
    degree, vector = knots
    curve = random_curve(seed, vector.size - degree - 1, degree, rational, knots=vector)
    elevated = curve.elevate(times)
    spans = curve.breakpoints().size - 1
    assert elevated.control_points.shape[0] == curve.control_points.shape[0] + times * spans
    assert max_gap(curve, elevated, DENSE) <= 1e-11


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), count=st.integers(3, 12), dimension=st.integers(1, 3))
def test_periodic_interpolation_is_closed_c2_through_the_points(seed, count, dimension):
    points = np.random.default_rng(seed).uniform(-1, 1, (count, dimension))
    curve = interpolating_bspline(points, periodic=True, parameterization="centripetal")
    params = data_parameters(np.concatenate([points, points[:1]]), "centripetal")
    assert np.abs(curve.evaluate(params[:-1]) - points).max() <= 1e-10
    lo, hi = curve.domain
    assert hi == params[-1]
    for order in range(3):
        scale = max(1.0, float(np.abs(curve.derivative(lo, order)).max()))
        np.testing.assert_allclose(curve.derivative(lo, order), curve.derivative(hi, order), atol=1e-9 * scale)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), value=st.floats(0.0, 1.0), along_u=st.booleans(), rational=st.booleans())
def test_isocurves_match_the_surface(seed, value, along_u, rational):
    rng = np.random.default_rng(seed)
    net = rng.uniform(-1, 1, (5, 4, 3))
    weights = rng.uniform(0.5, 2.0, (5, 4)) if rational else None
    surface = BSplineSurface(net, [0, 0, 0, 0.3, 0.6, 1, 1, 1], [0, 0, 0, 0.5, 1, 1, 1], 2, 2, weights)
    t = np.linspace(0.0, 1.0, 501)
    if along_u:
        curve, expected = surface.isocurve(v=value), surface.evaluate(t, value)
    else:
        curve, expected = surface.isocurve(u=value), surface.evaluate(value, t)
    assert curve.is_rational == rational
    assert np.abs(curve.evaluate(t) - expected).max() <= 1e-13
