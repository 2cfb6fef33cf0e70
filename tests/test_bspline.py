"""BSplineCurve / NURBS (geometry/bspline.py): scipy oracle, homogeneous quotient, exact circles, conversions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline

from curvepatch.geometry import BezierCurve, DomainError, GeometryError, circle, circular_arc, polyline_deviation
from curvepatch.geometry.bspline import BSplineCurve, nurbs_arc, nurbs_circle, periodic_bspline
from curvepatch.geometry.knots import clamped_knots

from .test_knots import random_knots


def random_curve(seed: int, rational: bool):
    rng = np.random.default_rng(seed)
    degree = int(rng.integers(1, 8))
    n_control = int(rng.integers(degree + 1, degree + 12))
    knots = random_knots(rng, degree, n_control, clamped=bool(rng.random() < 0.5))
    points = rng.normal(size=(n_control, int(rng.integers(1, 4))))
    weights = rng.uniform(0.2, 3.0, n_control) if rational else None
    return rng, BSplineCurve(points, knots, degree, weights)


def sample_parameters(rng, curve, count=60):
    lo, hi = curve.domain
    return np.concatenate([[lo, hi], curve.breakpoints(), rng.uniform(lo, hi, count)])


def quotient_oracle(curve, t, order):
    """NURBS value/derivatives from scipy splines of A = sum N w P and w = sum N w (closed-form quotient rule)."""
    w = curve.weights
    numerator = BSpline(curve.knots, curve.control_points * w[:, None], curve.degree)
    denominator = BSpline(curve.knots, w, curve.degree)
    a = [numerator(t, nu=k) if k <= curve.degree else np.zeros(t.shape + (curve.dimension,)) for k in range(3)]
    v = [denominator(t, nu=k)[:, None] if k <= curve.degree else np.zeros(t.shape + (1,)) for k in range(3)]
    if order == 0:
        return a[0] / v[0]
    if order == 1:
        return (a[1] * v[0] - a[0] * v[1]) / v[0] ** 2
    return (a[2] * v[0] ** 2 - 2 * a[1] * v[1] * v[0] - a[0] * v[2] * v[0] + 2 * a[0] * v[1] ** 2) / v[0] ** 3


SEEDS = list(range(40))


@pytest.mark.parametrize("seed", SEEDS)
def test_polynomial_curve_and_derivatives_match_scipy(seed):
    rng, curve = random_curve(seed, rational=False)
    t = sample_parameters(rng, curve)
    oracle = BSpline(curve.knots, curve.control_points, curve.degree)
    scale = max(1.0, np.abs(curve.control_points).max())
    for method in ("horner", "de_boor"):
        assert np.abs(curve.evaluate(t, method=method) - oracle(t)).max() <= 1e-12 * scale
    for order in range(1, curve.degree + 2):
        expected = oracle(t, nu=order) if order <= curve.degree else np.zeros((t.size, curve.dimension))
        assert np.abs(curve.derivative(t, order) - expected).max() <= 1e-10 * max(scale, np.abs(expected).max())


@pytest.mark.parametrize("seed", SEEDS)
def test_nurbs_curve_and_derivatives_match_homogeneous_quotient(seed):
    rng, curve = random_curve(seed, rational=True)
    t = sample_parameters(rng, curve)
    for order in range(3):
        expected = quotient_oracle(curve, t, order)
        assert np.abs(curve.derivative(t, order) - expected).max() <= 1e-10 * max(1.0, np.abs(expected).max())
    for method in ("horner", "de_boor"):
        assert np.abs(curve.evaluate(t, method=method) - quotient_oracle(curve, t, 0)).max() <= 1e-12 * max(
            1.0, np.abs(curve.control_points).max()
        )


@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("seed", SEEDS[:20])
def test_to_bezier_reproduces_curve_at_1000_parameters(seed, rational):
    rng, curve = random_curve(seed, rational)
    pieces = curve.to_bezier()
    breaks = curve.breakpoints()
    assert len(pieces) == breaks.size - 1
    assert all(isinstance(piece, BezierCurve) and piece.degree == curve.degree for piece in pieces)
    assert all(piece.is_rational == rational for piece in pieces)
    t = rng.uniform(*curve.domain, 1000)
    j = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, breaks.size - 2)
    local = (t - breaks[j]) / (breaks[j + 1] - breaks[j])
    from_pieces = np.empty((t.size, curve.dimension))
    for index, piece in enumerate(pieces):
        mask = j == index
        from_pieces[mask] = piece.evaluate(local[mask])
    scale = max(1.0, np.abs(curve.control_points).max())
    assert np.abs(from_pieces - curve.evaluate(t)).max() <= 1e-12 * scale
    # The chain of pieces joins up (C0 at every break).
    for left, right in zip(pieces[:-1], pieces[1:]):
        assert np.allclose(left.evaluate(1.0), right.evaluate(0.0), atol=1e-12 * scale, rtol=0)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_insert_knot_keeps_curve(seed, rational):
    rng, curve = random_curve(seed, rational)
    u = float(rng.uniform(*curve.domain))
    refined = curve.insert_knot(u)
    assert refined.control_points.shape[0] == curve.control_points.shape[0] + 1
    assert refined.is_rational == rational
    if rational:
        assert np.all(refined.weights > 0)
    t = sample_parameters(rng, curve)
    scale = max(1.0, np.abs(curve.control_points).max())
    assert np.abs(refined.evaluate(t) - curve.evaluate(t)).max() <= 1e-12 * scale
    assert refined.domain == curve.domain


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_basis_functions_reproduce_polynomial_curve(seed):
    rng, curve = random_curve(seed, rational=False)
    t = rng.uniform(*curve.domain, (7, 3))
    basis = curve.basis_functions(t)
    assert basis.shape == (7, 3, curve.control_points.shape[0])
    assert np.all(basis >= 0) and np.allclose(basis.sum(axis=-1), 1.0, atol=1e-14)
    assert np.allclose(basis @ curve.control_points, curve.evaluate(t), atol=1e-12 * max(1.0, np.abs(curve.control_points).max()))


def test_default_knots_are_clamped_uniform_and_interpolate_ends():
    points = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 1.0], [4.0, 0.0], [5.0, 2.0]])
    curve = BSplineCurve(points)
    assert curve.degree == 3 and curve.domain == (0.0, 1.0)
    assert np.array_equal(curve.knots, [0, 0, 0, 0, 1 / 3, 2 / 3, 1, 1, 1, 1])
    assert np.allclose(curve.evaluate([0.0, 1.0]), points[[0, -1]], atol=1e-15)
    # End tangent of a clamped curve: p (P1 - P0) / (u_(p+1) - u_1).
    assert np.allclose(curve.derivative(0.0), 3 * (points[1] - points[0]) / (1 / 3), atol=1e-13)
    assert curve.control_points.flags.writeable is False and curve.knots.flags.writeable is False


def test_single_span_curve_is_the_bezier_curve():
    rng = np.random.default_rng(5)
    points = rng.normal(size=(5, 3))
    weights = rng.uniform(0.5, 2.0, 5)
    curve = BSplineCurve(points, degree=4, weights=weights)
    bezier = BezierCurve(points, weights)
    t = np.linspace(0, 1, 33)
    for order in range(4):
        assert np.allclose(curve.derivative(t, order), bezier.derivative(t, order), atol=1e-11, rtol=1e-12)
    assert np.isclose(curve.length(), bezier.length(), rtol=1e-12)


def test_c0_corner_derivative_is_right_continuous_and_length_is_piecewise():
    # Degree 2 with a double knot at 0.5: the curve passes through P2 with a corner.
    points = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0], [4.0, 0.0]])
    curve = BSplineCurve(points, [0, 0, 0, 0.5, 0.5, 1, 1, 1], degree=2)
    assert np.allclose(curve.evaluate(0.5), points[2], atol=1e-15)
    right = curve.derivative(0.5)
    assert np.allclose(right, 2 * (points[3] - points[2]) / 0.5, atol=1e-13)
    assert np.allclose(curve.derivative(1.0), 2 * (points[4] - points[3]) / 0.5, atol=1e-13)
    # Each half is the quadratic Bezier on three points; lengths add up exactly.
    halves = [BezierCurve(points[:3]), BezierCurve(points[2:])]
    assert np.isclose(curve.length(), sum(h.length() for h in halves), rtol=1e-12)
    assert np.array_equal(curve.breakpoints(), [0.0, 0.5, 1.0])


def exact_circle_table(center, radius):
    """The textbook 9-point circle, written out independently of circular_arc."""
    square = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], dtype=float)
    half = math.sqrt(2.0) / 2.0
    weights = np.array([1, half, 1, half, 1, half, 1, half, 1])
    knots = np.array([0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1])
    return BSplineCurve(np.asarray(center) + radius * square, knots, 2, weights)


@pytest.mark.parametrize("center, radius", [((0.0, 0.0), 1.0), ((3.0, -2.0), 2.5), ((1e3, 1e3), 1e-2)])
def test_nurbs_circle_is_exact(center, radius):
    curve = nurbs_circle(center, radius)
    reference = exact_circle_table(center, radius)
    assert np.array_equal(curve.knots, reference.knots)
    assert np.allclose(curve.weights, reference.weights, atol=1e-16, rtol=0)
    assert np.allclose(curve.control_points, reference.control_points, atol=1e-15 * max(radius, abs(center[0])), rtol=0)
    t = np.random.default_rng(0).uniform(0, 1, 2000)
    distance = np.linalg.norm(curve.evaluate(t) - np.asarray(center), axis=-1)
    assert np.abs(distance - radius).max() <= 1e-14 * max(radius, np.abs(center).max())
    assert np.abs(reference.evaluate(t) - curve.evaluate(t)).max() <= 1e-13 * max(radius, np.abs(center).max())
    assert np.allclose(curve.curvature(t), 1.0 / radius, rtol=1e-10)
    assert math.isclose(curve.length(), 2 * math.pi * radius, rel_tol=1e-12)
    # Quarter knots hit the axes: angle 0, 90, 180, 270 degrees.
    quarters = curve.evaluate([0.0, 0.25, 0.5, 0.75, 1.0]) - np.asarray(center)
    assert np.allclose(quarters, radius * np.array([[1, 0], [0, 1], [-1, 0], [0, -1], [1, 0]]), atol=1e-14 * max(1, radius))


def test_nurbs_circle_to_bezier_is_the_rational_bezier_circle():
    pieces = nurbs_circle((1.0, 2.0), 3.0).to_bezier()
    expected = circle((1.0, 2.0), 3.0)
    assert len(pieces) == len(expected) == 4
    for piece, arc in zip(pieces, expected):
        assert np.allclose(piece.control_points, arc.control_points, atol=1e-14)
        assert np.allclose(piece.weights, arc.weights, atol=1e-15)


def test_nurbs_circle_in_3d_lies_in_its_plane():
    normal = np.array([1.0, 2.0, 2.0]) / 3.0
    center = np.array([0.5, -1.0, 2.0])
    curve = nurbs_circle(center, 2.0, normal=normal)
    t = np.linspace(0, 1, 257)
    offsets = curve.evaluate(t) - center
    assert np.allclose(offsets @ normal, 0.0, atol=1e-14)
    assert np.allclose(np.linalg.norm(offsets, axis=1), 2.0, atol=1e-14)
    assert np.allclose(curve.curvature(t), 0.5, rtol=1e-10)


@pytest.mark.parametrize("start, end", [(0.3, 2.0), (-1.0, 4.5), (2.0, -2.5), (0.0, 0.4)])
def test_nurbs_arc_matches_circular_arc(start, end):
    curve = nurbs_arc((0.5, 0.5), 2.0, start, end)
    arcs = circular_arc((0.5, 0.5), 2.0, start, end)
    assert len(curve.to_bezier()) == len(arcs)
    assert np.allclose(curve.evaluate([0.0, 1.0]), [a.evaluate(u) for a, u in ((arcs[0], 0.0), (arcs[-1], 1.0))], atol=1e-14)
    assert np.allclose(curve.evaluate(0.0), 0.5 + 2.0 * np.array([math.cos(start), math.sin(start)]), atol=1e-14)
    assert np.allclose(curve.evaluate(1.0), 0.5 + 2.0 * np.array([math.cos(end), math.sin(end)]), atol=1e-14)
    t = np.linspace(0, 1, 301)
    assert np.allclose(np.linalg.norm(curve.evaluate(t) - 0.5, axis=1), 2.0, atol=1e-14)
    assert math.isclose(curve.length(), 2.0 * abs(end - start), rel_tol=1e-12)
    # Signed curvature: +1/r counter-clockwise, -1/r clockwise.
    assert np.allclose(curve.curvature(t), math.copysign(0.5, end - start), rtol=1e-10)


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_periodic_bspline_is_closed_and_smooth_at_the_seam(degree):
    rng = np.random.default_rng(degree)
    points = rng.normal(size=(8, 2))
    curve = periodic_bspline(points, degree)
    lo, hi = curve.domain
    assert (lo, hi) == (0.0, 1.0)
    for order in range(degree):
        assert np.allclose(curve.derivative(lo, order), curve.derivative(hi, order), atol=1e-9 * 8.0**order)
    # scipy's periodic extrapolation of the same wrapped data agrees across the seam.
    oracle = BSpline(curve.knots, curve.control_points, degree, extrapolate="periodic")
    t = rng.uniform(lo, hi, 200)
    assert np.allclose(curve.evaluate(t), oracle(t), atol=1e-13)
    # Shifting the loop by one point shifts the parameter by one span.
    shifted = periodic_bspline(np.roll(points, -1, axis=0), degree)
    s = rng.uniform(0, 1 - 1 / 8, 50)
    assert np.allclose(shifted.evaluate(s), curve.evaluate(s + 1 / 8), atol=1e-13)


def test_periodic_nurbs_wraps_weights():
    points = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    curve = periodic_bspline(points, 2, weights=[1.0, 2.0, 1.0, 2.0])
    assert curve.is_rational and np.array_equal(curve.weights, [1, 2, 1, 2, 1, 2])
    for order in range(2):
        assert np.allclose(curve.derivative(0.0, order), curve.derivative(1.0, order), atol=1e-12)


def test_from_bezier_joins_pieces_and_rescales_rational_weights():
    rng = np.random.default_rng(11)
    first = BezierCurve(rng.normal(size=(4, 2)), [1.0, 2.0, 0.5, 3.0])
    second_points = np.concatenate([first.control_points[-1:], rng.normal(size=(3, 2))])
    second = BezierCurve(second_points, [0.7, 1.0, 1.5, 1.0])
    curve = BSplineCurve.from_bezier([first, second], breaks=[1.0, 2.0, 4.0])
    assert curve.domain == (1.0, 4.0) and curve.is_rational
    u = np.linspace(0, 1, 21)
    assert np.allclose(curve.evaluate(1.0 + u), first.evaluate(u), atol=1e-13)
    assert np.allclose(curve.evaluate(2.0 + 2.0 * u), second.evaluate(u), atol=1e-13)
    with pytest.raises(GeometryError, match=r"pieces\[1\]: starts .* away from the end of pieces\[0\]"):
        BSplineCurve.from_bezier([first, BezierCurve(rng.normal(size=(4, 2)))])
    with pytest.raises(GeometryError, match=r"pieces\[1\]: degree 2"):
        BSplineCurve.from_bezier([first, BezierCurve(second_points[:3])])
    with pytest.raises(GeometryError, match="breaks: expected 3 strictly increasing"):
        BSplineCurve.from_bezier([first, second], breaks=[0.0, 0.0, 1.0])


def test_flatten_and_sampling_work_through_the_shared_contract():
    curve = BSplineCurve(np.random.default_rng(2).normal(size=(9, 2)), degree=3)
    polyline = curve.flatten(1e-4)
    assert polyline.shape[1] == 2 and polyline.shape[0] > 9
    assert np.allclose(polyline[[0, -1]], curve.evaluate([0.0, 1.0]), atol=1e-14)
    assert polyline_deviation(curve, polyline) <= 1e-4
    total = curve.length()
    t = curve.parameter_at_length(np.linspace(0.0, total, 11))
    pieces = [curve.length(a, b) for a, b in zip(t[:-1], t[1:])]
    assert np.allclose(pieces, total / 10, rtol=1e-9)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(control_points=[[0, 0], [1, 1], [2, 0]], degree=3), GeometryError, r"degree: a degree-3 B-spline needs at least 4 control points, got 3"),
        (dict(control_points=[[0, 0], [1, 1], [2, 0]], degree=0), GeometryError, r"degree: must be >= 1"),
        (dict(control_points=[[0, 0], [1, 1], [2, 0]], degree=2, weights=[1, -0.5, 1]), GeometryError, r"weights: B-spline weights must be >= 0, got -0\.5 at index \(1,\)"),
        (dict(control_points=[[0, 0], [1, 1], [2, 0]], degree=2, weights=[1, -2, 1]), GeometryError, r"weights: .*at index \(1,\)"),
        (dict(control_points=[[0, 0], [1, 1], [2, 0]], degree=2, weights=[1, 1]), GeometryError, r"weights: expected \(3,\) weights"),
        (dict(control_points=[[0, 0], [1, np.nan], [2, 0]], degree=2), GeometryError, r"control_points: non-finite value"),
        (dict(control_points=[[0, 0], [1, 1], [2, 0]], degree=2, knots=[0, 0, 0, 1, 1]), GeometryError, r"knots: expected 6 knots"),
        (dict(control_points=[[0, 0], [1, 1], [2, 0]], degree=2, knots=[0, 0, 1, 0.5, 1, 1]), GeometryError, r"knots: knots must be non-decreasing, but knots\[3\]"),
        (dict(control_points=[[0, 0], [1, 1], [2, 0], [3, 1]], degree=1, knots=[0, 0, 0.5, 0.5, 1, 1]), GeometryError, r"interior knot 0.5 at index 2 is repeated 2 times"),
        (dict(control_points=[[0, 0]], degree=1), GeometryError, r"control_points: need at least 2 point"),
        (dict(control_points=[[0, 0], [1, 1], [2, 0]], degree=2, knots=[0, 0, 0, np.inf, 1, 1]), GeometryError, r"knots: non-finite"),
    ],
)
def test_bad_construction_is_a_clear_error(kwargs, error, match):
    with pytest.raises(error, match=match):
        BSplineCurve(**kwargs)


def test_bad_parameters_and_edits():
    curve = BSplineCurve([[0, 0], [1, 1], [2, 0], [3, 1]], degree=2)
    with pytest.raises(DomainError, match=r"t: .*1\.25.* is outside the domain"):
        curve.evaluate([0.5, 1.25])
    with pytest.raises(DomainError, match="t:"):
        curve.derivative(-0.1)
    with pytest.raises(GeometryError, match="t: non-finite"):
        curve.evaluate(np.nan)
    with pytest.raises(GeometryError, match="order: must be >= 0"):
        curve.derivative(0.5, -1)
    with pytest.raises(GeometryError, match="method: expected 'horner' or 'de_boor', got 'bernstein'"):
        curve.evaluate(0.5, method="bernstein")
    with pytest.raises(GeometryError, match="times: knot 0.5 already has multiplicity 1; inserting it 2 more"):
        curve.insert_knot(0.5, 2)
    with pytest.raises(DomainError, match="t:"):
        curve.insert_knot(2.0)
    with pytest.raises(GeometryError, match=r"degree: a closed degree-3 B-spline needs at least 4 points, got 3"):
        periodic_bspline([[0, 0], [1, 0], [0, 1]], 3)
    with pytest.raises(GeometryError, match=r"points: need at least 3"):
        periodic_bspline([[0, 0], [1, 0]], 1)
    with pytest.raises(GeometryError, match="radius: must be > 0"):
        nurbs_circle((0, 0), 0.0)
    # Inserting at a C0 corner up to the degree is fine and keeps the curve.
    corner = BSplineCurve([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]], clamped_knots(5, 2), degree=2)
    refined = corner.insert_knot(corner.knots[3], 1)
    assert np.allclose(refined.evaluate(np.linspace(0, 1, 9)), corner.evaluate(np.linspace(0, 1, 9)), atol=1e-15)
