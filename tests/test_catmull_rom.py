"""Catmull-Rom splines: the Barry-Goldman pyramid, its exact Bezier/Hermite forms, knots, ends, repeats.

Oracles are independent of geometry/catmull_rom.py: the lecture's three-step (Barry-Goldman)
formula written out per scalar below (evaluated with a complex step for exact
derivatives), scipy's CubicHermiteSpline with tangents from the quadratic
through three neighbours (numpy.polyfit), and geometric facts.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline
from scipy.integrate import quad

from curvepatch.geometry import BezierCurve, CatmullRomSpline, DomainError, GeometryError

PARAMETERIZATIONS = ["uniform", "centripetal", "chordal", 0.3]
MODES = [
    dict(closed=False, endpoints="extrapolate"),
    dict(closed=False, endpoints="guide"),
    dict(closed=True),
]


def seed_pyramid(p, t_knots, t):
    """The Barry-Goldman pyramid's steps 1-3 for one span: four points ``p``, four knots, scalar (maybe complex) ``t``."""
    t0, t1, t2, t3 = t_knots

    def line(a, b, ta, tb):
        return (1 - (t - ta) / (tb - ta)) * a + (t - ta) / (tb - ta) * b

    l0, l1, l2 = line(p[0], p[1], t0, t1), line(p[1], p[2], t1, t2), line(p[2], p[3], t2, t3)
    q1 = (1 - (t - t0) / (t2 - t0)) * l0 + (t - t0) / (t2 - t0) * l1
    q2 = (1 - (t - t1) / (t3 - t1)) * l1 + (t - t1) / (t3 - t1) * l2
    return (1 - (t - t1) / (t2 - t1)) * q1 + (t - t1) / (t2 - t1) * q2


def complex_step_derivative(p, t_knots, t, h=1e-30):
    """Exact first derivative of the Barry-Goldman pyramid (complex-step differentiation)."""
    return seed_pyramid(p, t_knots, t + 1j * h).imag / h


def alpha_of(parameterization):
    return {"uniform": 0.0, "centripetal": 0.5, "chordal": 1.0}.get(parameterization, parameterization)


def independent_knots(points, alpha, closed):
    loop = np.vstack([points, points[:1]]) if closed else points
    gaps = np.array([np.sqrt(np.sum((b - a) ** 2)) ** alpha for a, b in zip(loop[:-1], loop[1:])])
    return np.concatenate([[0.0], np.cumsum(gaps)])


def spans(points, knots, closed, endpoints):
    """(window points, window knots) of every span, built by hand from the module docs."""
    n = len(points)
    if closed:
        period = knots[-1]
        idx = [(k - 1) % n for k in range(n + 3)]
        ext_p = points[idx]
        ext_t = np.concatenate([[knots[n - 1] - period], knots, [period + knots[1]]])
    elif endpoints == "extrapolate":
        ext_p = np.vstack([2 * points[0] - points[1], points, 2 * points[-1] - points[-2]])
        ext_t = np.concatenate([[-knots[1]], knots, [2 * knots[-1] - knots[-2]]])
    else:
        ext_p, ext_t = points, knots
    return [(ext_p[k : k + 4], ext_t[k : k + 4]) for k in range(len(ext_t) - 3)]


def random_points(rng, n, d=2):
    # Well-spread: a random walk with steps bounded away from zero.
    steps = rng.normal(size=(n, d))
    steps *= (0.3 + rng.random((n, 1))) / np.linalg.norm(steps, axis=1, keepdims=True)
    return np.cumsum(steps, axis=0)


def scale_of(points):
    return float(np.ptp(points, axis=0).max())


@pytest.mark.parametrize("parameterization", PARAMETERIZATIONS)
@pytest.mark.parametrize("mode", MODES, ids=["extrapolate", "guide", "closed"])
def test_knots_domain_and_interpolation(parameterization, mode):
    rng = np.random.default_rng(1)
    points = random_points(rng, 8)
    curve = CatmullRomSpline(points, parameterization=parameterization, **mode)
    expected = independent_knots(points, alpha_of(parameterization), mode["closed"])
    np.testing.assert_allclose(curve.knots, expected, rtol=1e-14, atol=0)
    assert curve.knots[0] == 0.0
    if mode["closed"]:
        assert curve.domain == pytest.approx((0.0, expected[-1]), rel=1e-14)
        targets = np.vstack([points, points[:1]])
        at = expected
    elif mode["endpoints"] == "guide":
        assert curve.domain == pytest.approx((expected[1], expected[-2]), rel=1e-14)
        targets, at = points[1:-1], expected[1:-1]
    else:
        assert curve.domain == pytest.approx((0.0, expected[-1]), rel=1e-14)
        targets, at = points, expected
    tol = 1e-13 * scale_of(points)
    np.testing.assert_allclose(curve.evaluate(at), targets, atol=tol)
    np.testing.assert_allclose(curve.evaluate(at, method="bezier"), targets, atol=tol)
    np.testing.assert_allclose(curve.evaluate(at, method="pyramid"), targets, atol=tol)


@pytest.mark.parametrize("parameterization", PARAMETERIZATIONS)
@pytest.mark.parametrize("mode", MODES, ids=["extrapolate", "guide", "closed"])
def test_pyramid_matches_seed_formula_and_bezier_form(parameterization, mode):
    rng = np.random.default_rng(2)
    points = random_points(rng, 9, d=3)
    curve = CatmullRomSpline(points, parameterization=parameterization, **mode)
    knots = independent_knots(points, alpha_of(parameterization), mode["closed"])
    windows = spans(points, knots, mode["closed"], mode.get("endpoints", "extrapolate"))
    assert curve.segment_count == len(windows)
    t = rng.uniform(*curve.domain, 1000)
    pyramid = curve.evaluate(t, method="pyramid")
    bezier = curve.evaluate(t, method="bezier")
    tol = 1e-12 * scale_of(points)
    np.testing.assert_allclose(pyramid, bezier, atol=tol)
    # The default Horner path (Taylor form of each span) is the same cubic.
    np.testing.assert_allclose(curve.evaluate(t), pyramid, atol=tol)
    np.testing.assert_allclose(curve.evaluate(t, method="horner"), pyramid, atol=tol)
    # The pyramid's formula on the span that contains each t.
    bounds = np.array([w[1][1] for w in windows] + [windows[-1][1][2]])
    which = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, len(windows) - 1)
    seed = np.array([seed_pyramid(*windows[k], tk) for k, tk in zip(which, t)])
    np.testing.assert_allclose(pyramid, seed, atol=tol)


@pytest.mark.parametrize("parameterization", PARAMETERIZATIONS)
@pytest.mark.parametrize("mode", MODES, ids=["extrapolate", "guide", "closed"])
def test_hermite_form_against_scipy(parameterization, mode):
    """Each span is the cubic Hermite interpolant whose tangents are the
    derivatives of the quadratic through the three neighbouring points."""
    rng = np.random.default_rng(3)
    points = random_points(rng, 7)
    curve = CatmullRomSpline(points, parameterization=parameterization, **mode)
    knots = independent_knots(points, alpha_of(parameterization), mode["closed"])
    windows = spans(points, knots, mode["closed"], mode.get("endpoints", "extrapolate"))

    def quadratic_slope(p3, t3):
        # Derivative at the middle knot of the parabola through three (t, p).
        return np.array([np.polyval(np.polyder(np.polyfit(t3, p3[:, i], 2)), t3[1]) for i in range(p3.shape[1])])

    nodes = np.array([w[1][1] for w in windows] + [windows[-1][1][2]])
    values = np.array([w[0][1] for w in windows] + [windows[-1][0][2]])
    slopes = np.array([quadratic_slope(w[0][:3], w[1][:3]) for w in windows] + [quadratic_slope(windows[-1][0][1:], windows[-1][1][1:])])
    np.testing.assert_allclose(curve.tangents, slopes, rtol=1e-9, atol=1e-9 * np.abs(slopes).max())
    oracle = CubicHermiteSpline(nodes, values, slopes)
    t = rng.uniform(*curve.domain, 1000)
    scale = scale_of(points)
    np.testing.assert_allclose(curve.evaluate(t), oracle(t), atol=1e-9 * scale)
    hermite = curve.to_hermite()
    np.testing.assert_allclose(hermite.knots, nodes, rtol=1e-14)
    np.testing.assert_allclose(hermite.evaluate(t), curve.evaluate(t), atol=1e-12 * scale)
    np.testing.assert_allclose(hermite.derivative(t), curve.derivative(t), atol=1e-11 * np.abs(slopes).max())
    for order in (1, 2, 3):
        reference = oracle(t, nu=order)
        np.testing.assert_allclose(curve.derivative(t, order), reference, atol=1e-8 * np.abs(reference).max())
    np.testing.assert_array_equal(curve.derivative(t, 4), np.zeros((t.size, 2)))


@pytest.mark.parametrize("parameterization", PARAMETERIZATIONS)
@pytest.mark.parametrize("mode", MODES, ids=["extrapolate", "guide", "closed"])
def test_c1_at_joins_and_exact_derivative(parameterization, mode):
    rng = np.random.default_rng(4)
    points = random_points(rng, 8)
    curve = CatmullRomSpline(points, parameterization=parameterization, **mode)
    knots = independent_knots(points, alpha_of(parameterization), mode["closed"])
    windows = spans(points, knots, mode["closed"], mode.get("endpoints", "extrapolate"))
    scale = max(np.abs(curve.tangents).max(), 1.0)
    for left, right in zip(windows[:-1], windows[1:]):
        join = right[1][1]
        from_left = complex_step_derivative(*left, join)
        from_right = complex_step_derivative(*right, join)
        np.testing.assert_allclose(from_left, from_right, atol=1e-12 * scale)
        np.testing.assert_allclose(seed_pyramid(*left, join), seed_pyramid(*right, join), atol=1e-13 * scale_of(points))
        np.testing.assert_allclose(curve.derivative(join), from_right, atol=1e-12 * scale)
    # Interior of spans: the exact derivative equals the pyramid's complex-step derivative.
    for window in windows:
        t = np.linspace(window[1][1], window[1][2], 7)
        expected = np.array([complex_step_derivative(*window, tk) for tk in t])
        np.testing.assert_allclose(curve.derivative(t), expected, atol=1e-11 * scale)


@pytest.mark.parametrize("mode", MODES, ids=["extrapolate", "guide", "closed"])
def test_to_bezier_reproduces_the_spline(mode):
    rng = np.random.default_rng(5)
    points = random_points(rng, 10, d=3)
    curve = CatmullRomSpline(points, **mode)
    pieces = curve.to_bezier()
    assert len(pieces) == curve.segment_count
    assert all(isinstance(piece, BezierCurve) and piece.degree == 3 for piece in pieces)
    bounds = curve.breakpoints()
    t = rng.uniform(*curve.domain, 1000)
    k = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, len(pieces) - 1)
    u = (t - bounds[k]) / (bounds[k + 1] - bounds[k])
    via_pieces = np.array([pieces[kk].evaluate(uu) for kk, uu in zip(k, u)])
    np.testing.assert_allclose(via_pieces, curve.evaluate(t), atol=1e-12 * scale_of(points))
    # Consecutive pieces join (C0) and the pieces' end derivatives match in t (C1).
    for a, b, wa, wb in zip(pieces[:-1], pieces[1:], np.diff(bounds)[:-1], np.diff(bounds)[1:]):
        np.testing.assert_allclose(a.control_points[-1], b.control_points[0], atol=1e-14 * scale_of(points))
        np.testing.assert_allclose(a.derivative(1.0) / wa, b.derivative(0.0) / wb, atol=1e-11 * scale_of(points))


@pytest.mark.parametrize("parameterization", PARAMETERIZATIONS)
def test_closed_curve_wraps_with_c1(parameterization):
    rng = np.random.default_rng(6)
    points = random_points(rng, 6)
    curve = CatmullRomSpline(points, parameterization=parameterization, closed=True)
    lo, hi = curve.domain
    scale = scale_of(points)
    np.testing.assert_allclose(curve.evaluate(lo), points[0], atol=1e-14 * scale)
    np.testing.assert_allclose(curve.evaluate(hi), points[0], atol=1e-13 * scale)
    np.testing.assert_allclose(curve.derivative(lo), curve.derivative(hi), rtol=1e-11, atol=1e-12 * scale)
    # The closing span is shaped by the wrapped neighbours: P_(n-2), P_(n-1), P_0, P_1.
    knots = independent_knots(points, alpha_of(parameterization), True)
    period = knots[-1]
    window = (points[[-2, -1, 0, 1]], np.array([knots[-3], knots[-2], period, period + knots[1]]))
    t = np.linspace(knots[-2], period, 9)
    expected = np.array([seed_pyramid(*window, tk) for tk in t])
    np.testing.assert_allclose(curve.evaluate(t), expected, atol=1e-13 * scale)


def test_extrapolated_ends_follow_the_chord():
    points = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 2.5], [4.0, 0.0]])
    for parameterization in PARAMETERIZATIONS:
        curve = CatmullRomSpline(points, parameterization=parameterization)
        t = curve.knots
        np.testing.assert_allclose(curve.derivative(t[0]), (points[1] - points[0]) / (t[1] - t[0]), rtol=1e-13)
        np.testing.assert_allclose(curve.derivative(t[-1]), (points[-1] - points[-2]) / (t[-1] - t[-2]), rtol=1e-13)


def test_guide_ends_only_shape_the_tangent():
    points = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.5], [3.0, 1.5], [4.0, 0.0]])
    moved = points.copy()
    moved[0] = [-3.0, 4.0]
    a = CatmullRomSpline(points, endpoints="guide", parameterization="uniform")
    b = CatmullRomSpline(moved, endpoints="guide", parameterization="uniform")
    assert a.segment_count == 2
    np.testing.assert_allclose(a.evaluate(a.domain[0]), points[1], atol=1e-15)
    # Uniform knots: the tangent at P_1 is (P_2 - P_0) / 2 (Catmull and Rom's original rule).
    np.testing.assert_allclose(a.derivative(1.0), (points[2] - points[0]) / 2, atol=1e-14)
    np.testing.assert_allclose(b.derivative(1.0), (points[2] - moved[0]) / 2, atol=1e-14)
    # Moving P_0 changes only the first span.
    t_last = np.linspace(2.0, 3.0, 11)
    np.testing.assert_allclose(a.evaluate(t_last), b.evaluate(t_last), atol=1e-15)
    assert np.abs(a.evaluate(1.5) - b.evaluate(1.5)).max() > 0.1


def test_repeated_points_are_dropped():
    points = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [0.0, 2.0]])
    for parameterization in PARAMETERIZATIONS:
        curve = CatmullRomSpline(points, parameterization=parameterization)
        np.testing.assert_array_equal(curve.point_indices, [0, 2, 3, 6])
        clean = CatmullRomSpline(points[[0, 2, 3, 6]], parameterization=parameterization)
        t = np.linspace(*clean.domain, 50)
        np.testing.assert_array_equal(curve.evaluate(t), clean.evaluate(t))
        assert np.all(np.isfinite(curve.evaluate(t)))
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    closed = CatmullRomSpline(square, closed=True)
    np.testing.assert_array_equal(closed.point_indices, [0, 1, 2, 3])
    assert closed.segment_count == 4


def test_chords_that_vanish_in_floating_point_are_dropped():
    # A chord of 1e-170 is non-zero, but its knot 1 + 1e-170 rounds to 1: the point cannot get its own knot.
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1e-170], [2.0, 1.0]])
    curve = CatmullRomSpline(points, parameterization=1.0)
    np.testing.assert_array_equal(curve.point_indices, [0, 1, 3])
    assert np.all(np.diff(curve.knots) > 0)
    assert np.all(np.isfinite(curve.sample(100)))


def test_too_few_distinct_points():
    with pytest.raises(GeometryError, match="at least 2 distinct"):
        CatmullRomSpline([[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]])
    with pytest.raises(GeometryError, match="at least 2"):
        CatmullRomSpline([[1.0, 2.0]])
    with pytest.raises(GeometryError, match="closed.*at least 3"):
        CatmullRomSpline([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], closed=True)
    with pytest.raises(GeometryError, match="guide.*at least 4"):
        CatmullRomSpline([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], endpoints="guide")
    two = CatmullRomSpline([[0.0, 0.0], [2.0, 1.0]])
    # Two points with reflected phantoms: the straight segment, at constant speed.
    np.testing.assert_allclose(two.evaluate(np.linspace(*two.domain, 5)), np.linspace([0, 0], [2, 1], 5), atol=1e-15)


def test_bad_input_names_the_argument():
    good = [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]
    with pytest.raises(GeometryError, match="points: non-finite"):
        CatmullRomSpline([[0.0, 0.0], [np.nan, 1.0], [2.0, 0.0]])
    with pytest.raises(GeometryError, match="points: non-finite"):
        CatmullRomSpline([[0.0, 0.0], [np.inf, 1.0], [2.0, 0.0]])
    with pytest.raises(GeometryError, match="points: expected shape"):
        CatmullRomSpline([0.0, 1.0, 2.0])
    with pytest.raises(GeometryError, match="parameterization: unknown value 'centripital'.*'uniform', 'centripetal', 'chordal'"):
        CatmullRomSpline(good, parameterization="centripital")
    with pytest.raises(GeometryError, match="parameterization: alpha must be >= 0"):
        CatmullRomSpline(good, parameterization=-0.5)
    with pytest.raises(GeometryError, match="parameterization"):
        CatmullRomSpline(good, parameterization=float("nan"))
    with pytest.raises(GeometryError, match="parameterization"):
        CatmullRomSpline(good, parameterization=True)
    with pytest.raises(GeometryError, match="endpoints: unknown value 'clamp'.*'extrapolate', 'guide'"):
        CatmullRomSpline(good, endpoints="clamp")
    with pytest.raises(GeometryError, match="closed"):
        CatmullRomSpline(good, closed="yes")
    curve = CatmullRomSpline(good)
    lo, hi = curve.domain
    with pytest.raises(DomainError, match="t:"):
        curve.evaluate(hi + 1e-3)
    with pytest.raises(DomainError, match="t:"):
        curve.derivative([lo, lo - 1.0])
    with pytest.raises(GeometryError, match="t: non-finite"):
        curve.evaluate(np.nan)
    with pytest.raises(GeometryError, match="order"):
        curve.derivative(lo, order=-1)
    with pytest.raises(GeometryError, match="method"):
        curve.evaluate(lo, method="matrix")
    # Round-off past the end is clamped, per the domain policy.
    np.testing.assert_allclose(curve.evaluate(hi * (1 + 1e-14)), good[-1], atol=1e-15)


def test_horner_path_over_many_parameters_matches_pyramid():
    # 70_001 parameters: the Horner path works in blocks of parameters; every
    # block (and the short last one) must land in its own rows.
    rng = np.random.default_rng(11)
    points = random_points(rng, 40, d=3)
    curve = CatmullRomSpline(points, closed=True)
    t = rng.uniform(*curve.domain, 70_001)
    t[-1] = curve.domain[1]
    np.testing.assert_allclose(curve.evaluate(t), curve.evaluate(t, method="pyramid"), atol=1e-12 * scale_of(points))


def test_shapes_dimensions_and_inherited_contract():
    rng = np.random.default_rng(7)
    for d in (1, 2, 3, 5):
        points = random_points(rng, 6, d=d)
        curve = CatmullRomSpline(points)
        assert curve.dimension == d
        t = rng.uniform(*curve.domain, (3, 4))
        assert curve.evaluate(t).shape == (3, 4, d)
        assert curve.derivative(t, 2).shape == (3, 4, d)
        assert curve.evaluate(curve.domain[0]).shape == (d,)
    points = random_points(rng, 6)
    curve = CatmullRomSpline(points)
    expected = sum(
        quad(lambda t: float(curve.speed(t)), a, b, epsabs=0, epsrel=1e-13)[0]
        for a, b in zip(curve.breakpoints()[:-1], curve.breakpoints()[1:])
    )
    assert curve.length() == pytest.approx(expected, rel=1e-11)
    polyline = curve.flatten(1e-4)
    np.testing.assert_allclose(polyline[[0, -1]], points[[0, -1]], atol=1e-15)


# -- the lecture's claim: centripetal knots avoid cusps and self-intersections ----------

def segments_cross(polyline):
    """True if two non-adjacent edges of the polyline properly intersect."""
    a, b = polyline[:-1], polyline[1:]
    i, j = np.triu_indices(len(a), 2)
    r, s, qp = b[i] - a[i], b[j] - a[j], a[j] - a[i]

    def cross(u, v):
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

    den = cross(r, s)
    ok = den != 0
    along_r = cross(qp[ok], s[ok]) / den[ok]
    along_s = cross(qp[ok], r[ok]) / den[ok]
    return bool(np.any((along_r > 0) & (along_r < 1) & (along_s > 0) & (along_s < 1)))


def middle_span(points, parameterization):
    return CatmullRomSpline(points, parameterization=parameterization, endpoints="guide")


def test_uniform_cusp_that_centripetal_avoids():
    """Yuksel et al.'s counter-example family: P_1, P_2 close, P_0, P_3 far out.

    Symmetric points (-a, -b), (-1, 0), (1, 0), (a, -b) with uniform knots
    give Bezier handles B_1x = -1 + (1 + a) / 6 = -B_2x, and the velocity at
    the middle is proportional to 4 - (1 + a) / 3 (x) and 0 (y, symmetry):
    a = 11 is an exact cusp, a > 11 a loop.
    """
    cusp = np.array([[-11.0, -4.0], [-1.0, 0.0], [1.0, 0.0], [11.0, -4.0]])
    uniform = middle_span(cusp, "uniform")
    assert uniform.domain == (1.0, 2.0)
    np.testing.assert_allclose(uniform.derivative(1.5), [0.0, 0.0], atol=1e-14)
    assert np.isinf(uniform.curvature(1.5))
    for parameterization in ("centripetal", "chordal"):
        curve = middle_span(cusp, parameterization)
        t = np.linspace(*curve.domain, 4001)
        speed = curve.speed(t)
        assert speed.min() > 0.5 * speed.mean()
        assert np.abs(curve.curvature(t)).max() < 1.0


def test_uniform_loop_that_centripetal_avoids():
    loop = np.array([[-20.0, -4.0], [-1.0, 0.0], [1.0, 0.0], [20.0, -4.0]])
    uniform = middle_span(loop, "uniform")
    assert segments_cross(uniform.sample(801))
    for parameterization in ("centripetal", "chordal"):
        assert not segments_cross(middle_span(loop, parameterization).sample(801))


coordinate = st.floats(-10, 10, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.tuples(coordinate, coordinate), min_size=4, max_size=4),
    st.floats(-3, 0),
    st.floats(0, 2 * np.pi),
)
def test_centripetal_span_never_self_intersects(corners, log_gap, angle):
    points = np.array(corners, dtype=float)
    points[2] = points[1] + 10**log_gap * np.array([np.cos(angle), np.sin(angle)])
    assume(min(np.linalg.norm(np.diff(points, axis=0), axis=1)) >= 1e-3)
    curve = middle_span(points, "centripetal")
    assert curve.point_indices.size == 4
    sample = curve.sample(401)
    assert not segments_cross(sample)
    # No cusp inside the span (a collinear fold-back may stop exactly at an end point).
    assert curve.speed(np.linspace(*curve.domain, 401)[1:-1]).min() > 0
