"""Adaptive flattening's guarantee, Wang's formula and its rational bound, and the deviation helper."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

import curvepatch.geometry.flatten as flatten_module
from curvepatch.geometry import (
    BezierCurve,
    chord_distance_bound,
    GeometryError,
    HermiteCurve,
    circle,
    polyline_deviation,
    second_derivative_bound,
    segments_for_tolerance,
)

QUADRATIC = [[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]]
CURVES = {
    "cusp": BezierCurve([[0, 0], [1, 1], [0, 1], [1, 0]]),
    "loop": BezierCurve([[0, 0], [2, 1], [-1, 1], [1, 0]]),
    "closed loop": BezierCurve([[0, 0], [1, 1], [-1, 1], [0, 0]]),
    "inflection": BezierCurve([[0, 0], [1, 1], [1, -1], [2, 0]]),
    "coincident start": BezierCurve([[0, 0], [0, 0], [0, 0], [1, 1]]),
    "coincident middle": BezierCurve([[0, 0], [1, 1], [1, 1], [2, 0]]),
    "all coincident": BezierCurve([[0.5, 0.5]] * 4),
    "point": BezierCurve([[1.0, 2.0]]),
    "collinear overshoot": BezierCurve([[0, 0], [3, 0], [1, 0]]),
    "quintic 3d": BezierCurve([[0, 0, 0], [1, 2, 1], [2, -1, 0], [3, 2, -1], [4, 0, 2], [5, 1, 0]]),
    "w1 = 2": BezierCurve(QUADRATIC, [1, 2, 1]),
    "w1 = 0": BezierCurve(QUADRATIC, [1, 0, 1]),
    "w1 = -0.5": BezierCurve(QUADRATIC, [1, -0.5, 1]),
    "w1 = -0.9": BezierCurve(QUADRATIC, [1, -0.9, 1]),
    "all weights negative": BezierCurve(QUADRATIC, [-1, -2, -1]),
    "quarter circle": circle([0.0, 0.0], 1.0)[0],
    "rational cubic mixed": BezierCurve([[0, 0], [1, 3], [2, -2], [3, 0]], [1.0, -0.3, 2.0, 0.5]),
}
TOLERANCES = [1e-1, 1e-3, 1e-5]


@pytest.mark.parametrize("name", sorted(CURVES))
@pytest.mark.parametrize("tolerance", TOLERANCES)
def test_flatten_meets_the_tolerance(name, tolerance):
    curve = CURVES[name]
    polyline = curve.flatten(tolerance)
    t = curve.flatten_parameters(tolerance)
    assert polyline.shape == (t.size, curve.dimension) and t.size >= 2
    assert t[0] == 0.0 and t[-1] == 1.0 and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(polyline[[0, -1]], curve.evaluate([0.0, 1.0]), atol=1e-14)
    np.testing.assert_allclose(polyline, curve.evaluate(t), atol=1e-12)
    assert polyline_deviation(curve, polyline, t, samples=8193) <= tolerance
    if polyline.shape[0] < 1500:
        assert polyline_deviation(curve, polyline, samples=2049) <= tolerance


def random_curve_cases(degrees: tuple[int, int]) -> dict:
    """Hypothesis strategies for :func:`random_curve`'s arguments, degrees in ``degrees``."""
    return {"degree": st.integers(*degrees), "dimension": st.integers(1, 3), "seed": st.integers(0, 2**31),
            "weights": st.sampled_from(["none", "positive", "mixed"])}


def random_curve(degree, dimension, seed, weights, positive=(0.2, 4.0)):
    """A seeded random Bezier curve in [-1, 1]^dimension: polynomial (``weights="none"``), with weights in
    ``positive``, or with mixed-sign weights (end weights 1; polynomial if the denominator has a root)."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(-1, 1, (degree + 1, dimension))
    w = None
    if weights == "positive":
        w = rng.uniform(*positive, degree + 1)
    elif weights == "mixed":
        w = rng.uniform(-0.4, 2.0, degree + 1)
        w[[0, -1]] = 1.0
    try:
        return BezierCurve(points, w)
    except GeometryError:  # a random mixed denominator with a root on [0, 1]
        return BezierCurve(points)


@settings(max_examples=50, deadline=None)
@given(
    **random_curve_cases(degrees=(1, 9)),
    tolerance=st.sampled_from([3e-2, 1e-3, 1e-4]),
)
def test_flatten_property(degree, dimension, seed, weights, tolerance):
    curve = random_curve(degree, dimension, seed, weights, positive=(0.1, 5.0))
    polyline = curve.flatten(tolerance)
    t = curve.flatten_parameters(tolerance)
    assert polyline_deviation(curve, polyline, t, samples=4097) <= tolerance


@settings(max_examples=30, deadline=None)
@given(
    **random_curve_cases(degrees=(0, 9)),
    tolerance=st.sampled_from([3e-2, 1e-3, 1e-5]),
)
def test_flatten_vertices_are_the_curves_own_points_bit_for_bit(degree, dimension, seed, weights, tolerance):
    """The vertices are ``evaluate`` (de Casteljau) at the returned parameters, so neighbouring pieces and
    ``split`` agree to the last bit, whatever the piece samples between them are computed with."""
    curve = random_curve(degree, dimension, seed, weights)
    t = curve.flatten_parameters(tolerance)
    np.testing.assert_array_equal(curve.flatten(tolerance), curve.evaluate(t))


@pytest.mark.parametrize("name", ["cusp", "loop", "collinear overshoot", "w1 = -0.9", "quarter circle"])
@pytest.mark.parametrize("tolerance", [1e-2, 1e-3])
def test_every_polyline_point_is_near_the_curve(name, tolerance):
    """The other direction of the guarantee (Hausdorff): polyline -> curve."""
    curve = CURVES[name]
    polyline = curve.flatten(tolerance)
    s = np.linspace(0, 1, 21)[:, None, None]
    along = ((1 - s) * polyline[None, :-1] + s * polyline[None, 1:]).reshape(-1, curve.dimension)
    dense = curve.evaluate(np.linspace(0, 1, 200001))
    half_gap = 0.5 * float(np.max(np.linalg.norm(np.diff(dense, axis=0), axis=1)))
    nearest, _ = cKDTree(dense).query(along)
    assert nearest.max() <= tolerance + half_gap


def test_one_point_curve_flattens_to_two_equal_vertices():
    polyline = CURVES["point"].flatten(1e-3)
    np.testing.assert_array_equal(polyline, [[1.0, 2.0], [1.0, 2.0]])


def smallest_uniform_count(curve, tolerance):
    """The oracle: the fewest uniform segments that measure within the tolerance (scan n = 1, 2, ...)."""
    n = 1
    while True:
        t = np.linspace(0.0, 1.0, n + 1)
        if polyline_deviation(curve, curve.evaluate(t), t, samples=4097) <= tolerance:
            return n
        n += 1


def test_flatten_is_adaptive():
    """Six collinear control points, then a curl: the straight run gets few vertices, the curl most."""
    curve = BezierCurve([[0, 0], [0.4, 0], [0.8, 0], [1.2, 0], [1.6, 0], [2, 0], [2, 0.5], [1.5, 0.5]])
    t = curve.flatten_parameters(1e-3)
    assert np.sum(t >= 0.5) > 3 * np.sum(t < 0.5)
    assert t.size - 1 < 0.6 * smallest_uniform_count(curve, 1e-3)


def test_flatten_counts_shrink_with_the_tolerance():
    curve = CURVES["loop"]
    counts = [curve.flatten(tolerance).shape[0] for tolerance in (1e-1, 1e-2, 1e-3, 1e-4)]
    assert counts == sorted(counts) and counts[-1] > counts[0]


@pytest.mark.parametrize(
    "tolerance, pattern",
    [
        (0.0, "^tolerance: must be > 0"),
        (-1e-3, "^tolerance: must be > 0"),
        (np.nan, "^tolerance: expected a finite"),
        (np.inf, "^tolerance: expected a finite"),
        ("0.1", "^tolerance: expected a real number"),
        (1e-20, "^tolerance: 1e-20 is below what float64 resolves"),
    ],
)
def test_flatten_bad_tolerance(tolerance, pattern):
    with pytest.raises(GeometryError, match=pattern):
        CURVES["cusp"].flatten(tolerance)


def test_flatten_resolution_floor_scales_with_coordinates():
    far = BezierCurve(np.array([[0, 0], [1, 1], [2, 0]]) + 1e8)
    with pytest.raises(GeometryError, match="^tolerance: 1e-07 is below .*magnitude 1e\\+08"):
        far.flatten(1e-7)
    assert polyline_deviation(far, far.flatten(1e-3)) <= 1e-3


@pytest.mark.parametrize("exponent", [600, -600])
def test_flatten_is_scale_free_at_huge_and_tiny_coordinates(exponent):
    """Scaling by a power of two is exact: the same parameters, no overflow or underflow of squared distances."""
    factor = math.ldexp(1.0, exponent)
    for name in ("loop", "w1 = -0.5"):
        curve = CURVES[name]
        scaled = BezierCurve(curve.control_points * factor, curve.weights)
        with np.errstate(all="raise"):
            t = scaled.flatten_parameters(1e-3 * factor)
        np.testing.assert_array_equal(t, curve.flatten_parameters(1e-3))


def test_flatten_refuses_too_many_segments(monkeypatch):
    monkeypatch.setattr(flatten_module, "MAX_FLATTEN_SEGMENTS", 64)
    with pytest.raises(GeometryError, match="^tolerance: 1e-06 needs more than 64 segments"):
        CURVES["loop"].flatten(1e-6)


def test_flatten_depth_cap_terminates(monkeypatch):
    """With no splitting allowed a curved piece is refused, not looped on."""
    monkeypatch.setattr(flatten_module, "MAX_FLATTEN_DEPTH", 0)
    with pytest.raises(GeometryError, match="^tolerance: 1e-06 not reached after 0 subdivisions near t = 0"):
        CURVES["loop"].flatten(1e-6)


def test_curve_flatten_of_a_hermite_curve():
    curve = HermiteCurve([0.0, 0.0], [1.0, 0.0], [5.0, 5.0], [5.0, -5.0])
    polyline = curve.flatten(1e-4)
    assert polyline_deviation(curve, polyline, samples=4097) <= 1e-4


@pytest.mark.parametrize("name", ["cusp", "loop", "inflection", "quintic 3d", "w1 = -0.5", "quarter circle",
                                  "rational cubic mixed"])
@pytest.mark.parametrize("tolerance", [1e-2, 1e-3])
def test_flatten_needs_no_more_than_the_best_uniform_count(name, tolerance):
    """Adaptive placement is at least as economical as the best uniform step found by search."""
    curve = CURVES[name]
    assert curve.flatten_parameters(tolerance).size - 1 <= smallest_uniform_count(curve, tolerance)


# -- the flatness test: chord_distance_bound ---------------------------------------------------
def sampled_chord_distance(curve, samples=20001):
    """The oracle: the densely sampled max distance from the curve to its chord segment (a lower estimate)."""
    chord = curve.evaluate(np.array([0.0, 1.0]))
    return polyline_deviation(curve, chord, [0.0, 1.0], samples=samples)


@settings(max_examples=50, deadline=None)
@given(
    **random_curve_cases(degrees=(0, 8)),
    samples=st.sampled_from([1, 2, 16, 64]),
)
def test_chord_distance_bound_is_an_upper_bound(degree, dimension, seed, weights, samples):
    curve = random_curve(degree, dimension, seed, weights)
    assert chord_distance_bound(curve, samples) >= sampled_chord_distance(curve) - 1e-12


@settings(max_examples=40, deadline=None)
@given(degree=st.integers(2, 8), dimension=st.integers(1, 3), seed=st.integers(0, 2**31))
def test_chord_distance_bound_exceeds_the_truth_by_at_most_its_remainder(degree, dimension, seed):
    """Polynomial: bound - max distance <= h^2 / 8 * n (n - 1) max |second difference|, h = 1/16."""
    curve = random_curve(degree, dimension, seed, "none")
    second = np.diff(curve.control_points, n=2, axis=0)
    remainder = degree * (degree - 1) * float(np.max(np.linalg.norm(second, axis=1))) / (8 * 16**2)
    assert chord_distance_bound(curve) <= sampled_chord_distance(curve) + remainder + 1e-12


@settings(max_examples=30, deadline=None)
@given(degree=st.integers(1, 6), seed=st.integers(0, 2**31), weights=st.sampled_from(["positive", "mixed"]))
def test_rational_chord_distance_bound_converges_to_the_truth(degree, seed, weights):
    """The rational bound's excess shrinks as h^2: with 1024 samples it is within 1% (+ 1e-5) of the sampled maximum."""
    curve = random_curve(degree, 2, seed, weights)
    truth = sampled_chord_distance(curve)
    assert truth - 1e-12 <= chord_distance_bound(curve, 1024) <= truth * 1.01 + 1e-5


def test_chord_distance_bound_closed_forms():
    # Collinear overshoot: x(t) = 6t - 5t^2 peaks at 1.8, 0.8 past the chord's end; remainder 2 * 5 / 2048.
    overshoot = chord_distance_bound(BezierCurve([[0, 0], [3, 0], [1, 0]]))
    assert 0.8 <= overshoot <= 0.8 + 10 / 2048 + 1e-12
    # Parabola: apex 1 above the chord; remainder 2 * 4 / 2048.
    assert 1.0 <= chord_distance_bound(BezierCurve(QUADRATIC)) <= 1.0 + 8 / 2048 + 1e-12
    # Quarter circle: the sagitta 1 - cos(45 deg).
    sagitta = 1.0 - math.sqrt(0.5)
    assert sagitta <= chord_distance_bound(CURVES["quarter circle"]) <= 1.01 * sagitta
    assert chord_distance_bound(CURVES["point"]) == 0.0
    assert chord_distance_bound(BezierCurve([[0, 0], [1, 1]], [1.0, 3.0])) <= 1e-15
    # The lecture's w1 = 0 rational quadratic is its straight chord at uneven speed: every sample is on the chord, so
    # only the remainder term is left, and it shrinks as h^2 (16x the samples: 256x smaller).
    straight = CURVES["w1 = 0"]
    assert chord_distance_bound(straight, 256) <= chord_distance_bound(straight) / 250


def test_chord_distance_bound_bad_input():
    with pytest.raises(GeometryError, match="^curve: expected a BezierCurve, got HermiteCurve"):
        chord_distance_bound(HermiteCurve([0], [1], [0], [0]))
    with pytest.raises(GeometryError, match="^samples: must be >= 1"):
        chord_distance_bound(CURVES["cusp"], 0)


# -- Wang's formula and the rational bound --------------------------------------------------
def wang(points, tolerance):
    """The issue's formula, written out: ceil(sqrt(n(n-1)/8 * max |P_(i+2) - 2P_(i+1) + P_i| / tol))."""
    p = np.asarray(points, dtype=float)
    n = p.shape[0] - 1
    if n < 2:
        return 1
    m = max(np.linalg.norm(p[i + 2] - 2 * p[i + 1] + p[i]) for i in range(n - 1))
    return max(1, math.ceil(math.sqrt(n * (n - 1) / 8 * m / tolerance)))


@pytest.mark.parametrize("name", sorted(n for n, c in CURVES.items() if not c.is_rational))
@pytest.mark.parametrize("tolerance", TOLERANCES)
def test_wang_formula_value_and_guarantee(name, tolerance):
    curve = CURVES[name]
    n = segments_for_tolerance(curve, tolerance)
    assert n == wang(curve.control_points, tolerance)
    t = np.linspace(0, 1, n + 1)
    assert polyline_deviation(curve, curve.evaluate(t), t, samples=8193) <= tolerance


@pytest.mark.parametrize("name", sorted(n for n, c in CURVES.items() if c.is_rational))
@pytest.mark.parametrize("tolerance", TOLERANCES)
def test_rational_segment_bound_meets_the_tolerance(name, tolerance):
    curve = CURVES[name]
    n = segments_for_tolerance(curve, tolerance)
    t = np.linspace(0, 1, n + 1)
    assert polyline_deviation(curve, curve.evaluate(t), t, samples=8193) <= tolerance


@settings(max_examples=40, deadline=None)
@given(degree=st.integers(0, 7), seed=st.integers(0, 2**31), mixed=st.booleans())
def test_second_derivative_bound_is_an_upper_bound(degree, seed, mixed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(-1, 1, (degree + 1, 2))
    weights = rng.uniform(-0.3, 2.0, degree + 1) if mixed else rng.uniform(0.2, 4.0, degree + 1)
    try:
        curve = BezierCurve(points, weights)
    except GeometryError:
        return
    sampled = float(np.max(np.linalg.norm(curve.derivative(np.linspace(0, 1, 4001), 2), axis=1)))
    assert second_derivative_bound(curve) >= sampled * (1 - 1e-9)


def test_segments_for_tolerance_small_cases_and_errors():
    assert segments_for_tolerance(BezierCurve([[0, 0], [1, 1]]), 1e-9) == 1
    assert segments_for_tolerance(BezierCurve([[0, 0]]), 1e-9) == 1
    with pytest.raises(GeometryError, match="^tolerance: must be > 0"):
        segments_for_tolerance(CURVES["cusp"], 0.0)
    with pytest.raises(GeometryError, match="^curve: expected a BezierCurve, got HermiteCurve"):
        segments_for_tolerance(HermiteCurve([0], [1], [0], [0]), 1e-3)


# -- the deviation helper ---------------------------------------------------------------------
def test_polyline_deviation_of_the_chord():
    curve = BezierCurve(QUADRATIC)  # apex (1, 1) at t = 1/2, chord on y = 0
    chord = np.array([[0.0, 0.0], [2.0, 0.0]])
    assert polyline_deviation(curve, chord) == pytest.approx(1.0, abs=1e-12)
    assert polyline_deviation(curve, chord, [0.0, 1.0]) == pytest.approx(1.0, abs=1e-12)
    assert polyline_deviation(curve, [[1.0, 0.5]]) == pytest.approx(math.sqrt(1.25), abs=1e-12)
    # The per-segment measure is stricter: through the apex, but with the apex's parameter misplaced at 0.9,
    # P(0.8) = (1.6, 0.64) is 0.7 from its own segment (its end (1, 1)) yet close to the next one.
    through_apex = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    assert polyline_deviation(curve, through_apex, [0.0, 0.9, 1.0]) >= math.hypot(0.6, 0.36) - 1e-9
    assert polyline_deviation(curve, through_apex) < 0.2


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(polyline=[[0, 0, 0], [1, 1, 1]]), "^polyline: expected 2D points"),
        (dict(polyline=[[0, 0], [1, np.nan]]), "^polyline: non-finite"),
        (dict(polyline=[[0, 0], [2, 0]], parameters=[0.0]), "^parameters: expected one parameter per"),
        (dict(polyline=[[0, 0], [2, 0]], parameters=[0.0, 0.5]), "^parameters: must be finite"),
        (dict(polyline=[[0, 0], [1, 0], [2, 0]], parameters=[0.0, 0.7, 0.5]), "^parameters: must be finite"),
        (dict(polyline=[[0, 0], [2, 0]], samples=1), "^samples: must be >= 2"),
    ],
)
def test_polyline_deviation_bad_input(kwargs, pattern):
    with pytest.raises(GeometryError, match=pattern):
        polyline_deviation(BezierCurve(QUADRATIC), **kwargs)
