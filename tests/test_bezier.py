"""BezierCurve: exact values, the two evaluation methods, subdivision, elevation, derivatives, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BPoly

from curvepatch.geometry import BezierCurve, DomainError, GeometryError, HermiteCurve

from ._bezier_exact import exact_derivative, exact_point

PARAMS = [0.0, 0.1, 0.25, 1 / 3, 0.5, 0.77, 1.0]


def random_curve(rng, degree, dimension, rational=False):
    points = rng.uniform(-1, 1, (degree + 1, dimension))
    weights = rng.uniform(0.2, 3.0, degree + 1) if rational else None
    return BezierCurve(points, weights)


@st.composite
def curves(draw, max_degree=8, rational=None):
    degree = draw(st.integers(0, max_degree))
    dimension = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**31))
    is_rational = draw(st.booleans()) if rational is None else rational
    return random_curve(np.random.default_rng(seed), degree, dimension, is_rational)


# -- exact values ----------------------------------------------------------------------
@pytest.mark.parametrize("degree", range(1, 9))
@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("method", ["de_casteljau", "bernstein"])
def test_matches_fraction_reference(degree, rational, method):
    curve = random_curve(np.random.default_rng(degree), degree, 3, rational)
    got = curve.evaluate(np.array(PARAMS), method=method)
    for row, t in zip(got, PARAMS):
        exact = [float(x) for x in exact_point(curve.control_points, t, curve.weights)]
        np.testing.assert_allclose(row, exact, rtol=0, atol=4e-16 * (degree + 1) * 3)


@pytest.mark.parametrize("degree", [1, 3, 6])
@pytest.mark.parametrize("rational", [False, True])
def test_derivative_matches_fraction_quotient_rule(degree, rational):
    curve = random_curve(np.random.default_rng(10 + degree), degree, 2, rational)
    got = curve.derivative(np.array(PARAMS))
    for row, t in zip(got, PARAMS):
        exact = [float(x) for x in exact_derivative(curve.control_points, t, curve.weights)]
        np.testing.assert_allclose(row, exact, rtol=1e-12, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(curve=curves(max_degree=12), t=st.lists(st.floats(0, 1), min_size=1, max_size=10))
def test_de_casteljau_equals_bernstein(curve, t):
    t = np.array(t)
    np.testing.assert_allclose(curve.evaluate(t), curve.evaluate(t, method="bernstein"), atol=1e-12)


@pytest.mark.parametrize("rational", [False, True])
def test_bernstein_method_across_evaluation_blocks(rational):
    # 200_013 parameters span several work-space blocks (and a short last
    # one): points sampled through the whole range, the ends included, match
    # the exact sum, and every point matches de Casteljau.
    curve = random_curve(np.random.default_rng(77), 3, 3, rational)
    t = np.linspace(0.0, 1.0, 200_013).reshape(11, 18_183, 1)
    got = curve.evaluate(t, method="bernstein")
    assert got.shape == (11, 18_183, 1, 3)
    flat_t, flat_got = t.reshape(-1), got.reshape(-1, 3)
    for index in list(range(0, flat_t.size, 9_091)) + [flat_t.size - 2, flat_t.size - 1]:
        exact = [float(x) for x in exact_point(curve.control_points, flat_t[index], curve.weights)]
        np.testing.assert_allclose(flat_got[index], exact, rtol=0, atol=4e-16 * 4 * 3)
    np.testing.assert_allclose(got, curve.evaluate(t), rtol=0, atol=1e-14)


@pytest.mark.parametrize("degree", [1, 2, 3, 5, 9])
def test_scipy_bpoly_oracle(degree):
    curve = random_curve(np.random.default_rng(degree), degree, 3)
    oracle = BPoly(np.asarray(curve.control_points)[:, None, :], [0.0, 1.0])
    t = np.linspace(0, 1, 37)
    np.testing.assert_allclose(curve.evaluate(t), oracle(t), atol=1e-14)
    for order in (1, 2, 3):
        np.testing.assert_allclose(curve.derivative(t, order), oracle.derivative(order)(t), atol=1e-11)


def test_cubic_equals_its_hermite_form():
    curve = BezierCurve([[0.0, 0.0], [1.0, 2.0], [3.0, 2.5], [4.0, 0.0]])
    hermite = curve.to_hermite()
    assert isinstance(hermite, HermiteCurve)
    t = np.linspace(0, 1, 21)
    np.testing.assert_allclose(hermite.evaluate(t), curve.evaluate(t), atol=1e-14)
    np.testing.assert_allclose(hermite.m0, [3.0, 6.0])
    np.testing.assert_allclose(hermite.m1, [3.0, -7.5])
    quadratic = BezierCurve([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]])
    np.testing.assert_allclose(quadratic.to_hermite().evaluate(t), quadratic.evaluate(t), atol=1e-14)


@settings(max_examples=50, deadline=None)
@given(curve=curves())
def test_endpoint_interpolation_and_shapes(curve):
    np.testing.assert_allclose(curve.evaluate(0.0), curve.control_points[0], atol=1e-14)
    np.testing.assert_allclose(curve.evaluate(1.0), curve.control_points[-1], atol=1e-14)
    assert curve.evaluate(0.5).shape == (curve.dimension,)
    assert curve.evaluate(np.full((2, 3), 0.5)).shape == (2, 3, curve.dimension)
    assert curve.derivative(np.full((4,), 0.2), order=2).shape == (4, curve.dimension)


def test_properties():
    curve = BezierCurve([[0, 0, 0], [1, 0, 0], [1, 1, 0]], weights=[1, 2, 1])
    assert (curve.degree, curve.dimension, curve.is_rational, curve.domain) == (2, 3, True, (0.0, 1.0))
    np.testing.assert_array_equal(curve.weights, [1, 2, 1])
    np.testing.assert_array_equal(curve.homogeneous()[1], [2, 0, 0, 2])
    assert not BezierCurve([[0, 0], [1, 1]]).is_rational
    assert BezierCurve([[0, 0], [1, 1]]).weights is None


def test_constructor_copies_and_freezes():
    points = np.array([[0.0, 0.0], [1.0, 1.0]])
    weights = np.array([1.0, 2.0])
    curve = BezierCurve(points, weights)
    points[0, 0] = 5.0
    weights[0] = 7.0
    assert curve.control_points[0, 0] == 0.0 and curve.weights[0] == 1.0
    assert points.flags.writeable and weights.flags.writeable
    with pytest.raises(ValueError):
        curve.control_points[0, 0] = 1.0


# -- subdivision, elevation, reversal -----------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(curve=curves(), t=st.floats(0, 1))
def test_split_halves_reproduce_the_curve(curve, t):
    left, right = curve.split(t)
    u = np.linspace(0, 1, 9)
    scale = 1 + float(np.max(np.abs(curve.control_points)))
    np.testing.assert_allclose(left.evaluate(u), curve.evaluate(t * u), atol=1e-12 * scale)
    np.testing.assert_allclose(right.evaluate(u), curve.evaluate(t + (1 - t) * u), atol=1e-12 * scale)
    assert left.degree == right.degree == curve.degree
    assert left.is_rational == curve.is_rational


@settings(max_examples=50, deadline=None)
@given(curve=curves(), t0=st.floats(0, 1), t1=st.floats(0, 1))
def test_segment_is_the_reparameterized_piece(curve, t0, t1):
    piece = curve.segment(t0, t1)
    u = np.linspace(0, 1, 9)
    scale = 1 + float(np.max(np.abs(curve.control_points)))
    np.testing.assert_allclose(piece.evaluate(u), curve.evaluate(t0 + (t1 - t0) * u), atol=1e-12 * scale)


@settings(max_examples=50, deadline=None)
@given(curve=curves(max_degree=6), times=st.integers(0, 4))
def test_elevation_keeps_the_curve(curve, times):
    raised = curve.elevate(times)
    assert raised.degree == curve.degree + times
    t = np.linspace(0, 1, 13)
    np.testing.assert_allclose(raised.evaluate(t), curve.evaluate(t), atol=1e-13)


@settings(max_examples=30, deadline=None)
@given(curve=curves())
def test_reversed(curve):
    t = np.linspace(0, 1, 7)
    back = curve.reversed()
    np.testing.assert_allclose(back.evaluate(t), curve.evaluate(1 - t), atol=1e-13)
    np.testing.assert_allclose(back.derivative(t), -curve.derivative(1 - t), atol=1e-10)


def test_seed_weight_figures_are_valid_and_w0_is_the_chord():
    points = [[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]]
    t = np.linspace(0, 1, 41)
    for w1 in (2.0, 1.0, 0.5, 0.0, -0.5):
        curve = BezierCurve(points, [1.0, w1, 1.0])
        assert np.all(np.isfinite(curve.evaluate(t)))
    flat = BezierCurve(points, [1.0, 0.0, 1.0]).evaluate(t)
    np.testing.assert_allclose(flat[:, 1], 0.0, atol=1e-15)  # w1 = 0: P1 has no pull
    below = BezierCurve(points, [1.0, -0.5, 1.0]).evaluate(0.5)
    assert below[1] < 0  # negative weight pushes away from P1


def test_zero_weight_survives_split_and_segment():
    curve = BezierCurve([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]], [1.0, 0.0, 1.0])
    u = np.linspace(0, 1, 9)
    _, right = curve.split(0.0)
    np.testing.assert_allclose(right.evaluate(u), curve.evaluate(u), atol=1e-15)
    np.testing.assert_allclose(curve.segment(0.0, 1.0).evaluate(u), curve.evaluate(u), atol=1e-15)


def test_from_homogeneous_round_trip_and_point_at_infinity():
    curve = BezierCurve([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]], [1.0, 3.0, 0.5])
    again = BezierCurve.from_homogeneous(curve.homogeneous())
    np.testing.assert_allclose(again.control_points, curve.control_points)
    np.testing.assert_allclose(again.weights, curve.weights)
    with pytest.raises(GeometryError, match="^homogeneous: row 1 .*infinity"):
        BezierCurve.from_homogeneous([[0, 0, 1], [1, 1, 0], [2, 0, 1]])
    with pytest.raises(GeometryError, match="^homogeneous:"):
        BezierCurve.from_homogeneous([[0, 0, 0], [0, 0, 0]])
    # Weights of both signs: an elevated control point can land exactly at infinity.
    mixed = BezierCurve([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]], [1.0, -1.0, 2.0])
    with pytest.raises(GeometryError, match="infinity"):
        mixed.elevate()


# -- derivatives ------------------------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(curve=curves(max_degree=7))
def test_derivative_against_central_differences(curve):
    t = np.linspace(0.05, 0.95, 7)
    h = 1e-6
    difference = (curve.evaluate(t + h) - curve.evaluate(t - h)) / (2 * h)
    scale = 1 + float(np.max(np.abs(curve.derivative(t))))
    np.testing.assert_allclose(curve.derivative(t), difference, atol=1e-6 * scale)
    second = (curve.derivative(t + h) - curve.derivative(t - h)) / (2 * h)
    scale2 = 1 + float(np.max(np.abs(curve.derivative(t, 2))))
    np.testing.assert_allclose(curve.derivative(t, 2), second, atol=1e-5 * scale2)


@settings(max_examples=50, deadline=None)
@given(curve=curves(max_degree=9, rational=False), t=st.lists(st.floats(0, 1), min_size=1, max_size=8))
def test_derivative_equals_hodograph(curve, t):
    t = np.array(t)
    hodograph = curve.hodograph()
    assert hodograph.degree == max(curve.degree - 1, 0)
    np.testing.assert_allclose(curve.derivative(t), hodograph.evaluate(t), atol=1e-12)
    np.testing.assert_allclose(curve.derivative(t, 2), hodograph.hodograph().evaluate(t), atol=1e-10)


def test_derivative_order_zero_and_above_degree():
    curve = BezierCurve([[0.0, 1.0], [2.0, 3.0]])
    np.testing.assert_allclose(curve.derivative(0.3, 0), curve.evaluate(0.3))
    assert np.all(curve.derivative([0.1, 0.9], 2) == 0)
    np.testing.assert_allclose(BezierCurve([[1.0, 2.0]]).hodograph().evaluate(0.5), [0.0, 0.0])


# -- bounding box ---------------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(curve=curves(max_degree=6))
def test_bounding_box_is_tight(curve):
    lower, upper = curve.bounding_box()
    samples = curve.evaluate(np.linspace(0, 1, 20001))
    scale = 1 + float(np.max(np.abs(samples)))
    assert np.all(samples >= lower - 1e-12 * scale) and np.all(samples <= upper + 1e-12 * scale)
    # Sampling misses an interior extreme by O(h^2 |C''|), h = 5e-5.
    curvature_scale = 1 + float(np.max(np.abs(curve.derivative(np.linspace(0, 1, 2001), 2))))
    np.testing.assert_allclose(samples.min(axis=0), lower, atol=3e-9 * curvature_scale)
    np.testing.assert_allclose(samples.max(axis=0), upper, atol=3e-9 * curvature_scale)


def test_bounding_box_of_a_quarter_circle_and_a_point():
    quarter = BezierCurve([[1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], [1.0, math.sqrt(0.5), 1.0])
    lower, upper = quarter.bounding_box()
    np.testing.assert_allclose(lower, [0, 0], atol=1e-15)
    np.testing.assert_allclose(upper, [1, 1], atol=1e-15)
    arc = BezierCurve([[1.0, -1.0], [2.0, 0.0], [1.0, 1.0]], [1.0, math.sqrt(0.5), 1.0])  # x peaks at sqrt 2
    assert arc.bounding_box()[1][0] == pytest.approx(math.sqrt(2), abs=1e-14)
    lower, upper = BezierCurve([[3.0, 4.0]]).bounding_box()
    np.testing.assert_array_equal(lower, [3, 4])
    np.testing.assert_array_equal(upper, [3, 4])


# -- bad input --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "points, weights, pattern",
    [
        ([[0, 0], [1]], None, "^control_points: expected a rectangular"),
        (np.zeros((0, 2)), None, "^control_points: need at least 1"),
        ([0.0, 1.0, 2.0], None, r"^control_points: expected shape \(n, d\)"),
        (np.zeros((3, 0)), None, "^control_points: points must have at least one coordinate"),
        ([[0, 0], [np.nan, 1]], None, "^control_points: non-finite"),
        ([[0, 0], [np.inf, 1]], None, "^control_points: non-finite"),
        ([[0, 0], [1, 1]], [1.0], r"^weights: expected \(2,\) weights"),
        ([[0, 0], [1, 1]], [[1.0, 1.0]], r"^weights: expected \(2,\) weights"),
        ([[0, 0], [1, 1]], [1.0, np.nan], "^weights: non-finite"),
        ([[0, 0], [1, 1], [2, 0]], [1.0, -1.0, 1.0], "^weights: .*vanishes at t = 0.5 "),
        ([[0, 0], [1, 1], [2, 0]], [1.0, -3.0, 1.0], "^weights: .*vanishes at t = 0.14644660"),
        ([[0, 0], [1, 1]], [1.0, 0.0], "^weights: .*vanishes at t = 1 "),
        ([[0, 0], [1, 1]], [0.0, 0.0], "^weights: .*vanishes at t = 0 "),
        ([[0, 0], [1, 1], [2, 0]], [1.0, -1.0 - 1e-9, 1.0], "^weights: .*vanishes at t = 0.4999"),
    ],
)
def test_bad_construction(points, weights, pattern):
    with pytest.raises(GeometryError, match=pattern):
        BezierCurve(points, weights)


def test_denominator_check_reports_the_exact_root():
    # w(t) = 1 - 8t + 8t^2 for weights (1, -3, 1): first root (2 - sqrt 2) / 4.
    with pytest.raises(GeometryError) as info:
        BezierCurve([[0, 0], [1, 1], [2, 0]], [1.0, -3.0, 1.0])
    reported = float(str(info.value).split("t = ")[1].split()[0])
    assert reported == pytest.approx((2 - math.sqrt(2)) / 4, abs=1e-12)


def test_near_vanishing_but_positive_denominator_is_accepted():
    curve = BezierCurve([[0, 0], [1, 1], [2, 0]], [1.0, -1.0 + 1e-6, 1.0])  # min w = 5e-7 > 0
    assert np.all(np.isfinite(curve.evaluate(np.linspace(0, 1, 101))))


@pytest.mark.parametrize(
    "call, error, pattern",
    [
        (lambda c: c.evaluate(1.5), DomainError, "^t: 1.5 is outside the domain"),
        (lambda c: c.evaluate([0.2, -0.1]), DomainError, "^t: -0.1 is outside"),
        (lambda c: c.evaluate(np.nan), GeometryError, "^t: non-finite"),
        (lambda c: c.evaluate(0.5, method="horner"), GeometryError, "^method:"),
        (lambda c: c.derivative(2.0), DomainError, "^t:"),
        (lambda c: c.derivative(0.5, order=-1), GeometryError, "^order:"),
        (lambda c: c.derivative(0.5, order=1.5), GeometryError, "^order:"),
        (lambda c: c.split(1.01), DomainError, "^t:"),
        (lambda c: c.split("half"), GeometryError, "^t:"),
        (lambda c: c.segment(-0.5, 0.5), DomainError, "^t0:"),
        (lambda c: c.segment(0.5, 3.0), DomainError, "^t1:"),
        (lambda c: c.elevate(-1), GeometryError, "^times:"),
        (lambda c: c.to_hermite(), GeometryError, "^to_hermite:"),
        (lambda c: c.hodograph(), GeometryError, "^hodograph:"),
        (lambda c: c.length(0.0, 2.0), DomainError, "^t1:"),
    ],
)
def test_bad_calls(call, error, pattern):
    rational_quartic = BezierCurve(np.random.default_rng(0).uniform(-1, 1, (5, 2)), [1, 2, 1, 2, 1])
    with pytest.raises(error, match=pattern):
        call(rational_quartic)


def test_round_off_outside_the_domain_is_clamped():
    curve = BezierCurve([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]])
    np.testing.assert_allclose(curve.evaluate([-1e-14, 1 + 1e-14]), [[0, 0], [2, 0]])


def test_bernstein_method_refuses_degree_beyond_its_range():
    curve = BezierCurve(np.zeros((1002, 1)))
    with pytest.raises(GeometryError, match="^method: 'bernstein' supports degree <= 1000"):
        curve.evaluate(0.5, method="bernstein")
    assert curve.evaluate(0.5)[0] == 0.0


def test_split_and_segment_at_the_ends_give_one_point_pieces():
    curve = BezierCurve([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]], [1.0, 2.0, 1.0])
    left, right = curve.split(0.0)
    np.testing.assert_allclose(left.control_points, np.zeros((3, 2)), atol=1e-15)
    np.testing.assert_allclose(right.evaluate([0.3, 0.6]), curve.evaluate([0.3, 0.6]), atol=1e-15)
    point = curve.segment(0.4, 0.4)
    np.testing.assert_allclose(point.control_points, np.broadcast_to(curve.evaluate(0.4), (3, 2)), atol=1e-15)


def test_from_homogeneous_places_a_weightless_point_between_its_neighbours():
    curve = BezierCurve.from_homogeneous([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [4.0, 2.0, 2.0]])
    np.testing.assert_allclose(curve.control_points, [[0, 0], [1, 0.5], [2, 1]])
    np.testing.assert_allclose(curve.weights, [1, 0, 2])
