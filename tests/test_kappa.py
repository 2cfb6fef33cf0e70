"""kappa-curves: every property listed in reference/kappa-curves.md, the solver pieces, editing, bad input.

Expectations come from geometry, not from the solver: the true curvature of
each quadratic segment (BezierCurve.curvature) sampled densely, the closed
form of a quadratic's maximum-curvature parameter, dense numpy solves for the
linear systems, numpy.roots for the cubic, and the symmetries of the problem.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curvepatch.geometry import BezierCurve, ConvergenceWarning, DomainError, GeometryError, KappaCurve
from curvepatch.geometry.kappa import (
    _Problem,
    _solve_block_tridiagonal,
    _solve_tridiagonal,
    max_curvature_parameter,
    unit_interval_cubic_root,
)

HAND_CLOSED = np.array([[0.0, 0.0], [2.0, -0.5], [4.0, 0.0], [4.5, 2.0], [3.0, 3.5], [0.5, 3.0], [-0.5, 1.5]])
#: A heart-like outline with a concave notch: the curve has inflections (G2 only up to sign there).
HAND_INFLECTED = np.array(
    [[0.0, -2.0], [2.0, 0.0], [1.5, 1.5], [0.5, 1.5], [0.0, 0.8], [-0.5, 1.5], [-1.5, 1.5], [-2.0, 0.0]]
)
HAND_OPEN = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 2.6], [4.2, 1.0], [6.0, 1.4], [7.0, 3.0]])


def jittered_circle(n, rng, jitter=0.2, closed=True):
    """Points on a circle (closed) or a 3/4 arc (open) with the angles jittered by a fraction of the spacing."""
    span = 2 * np.pi if closed else 1.5 * np.pi
    angles = np.linspace(0.0, span, n, endpoint=not closed)
    angles = angles + jitter * rng.uniform(-1, 1, n) * span / n
    return np.c_[np.cos(angles), np.sin(angles)]


def curvature_max_parameter(controls):
    """Closed-form maximum-curvature parameter of each quadratic: (c0 - c1).(c0 - 2c1 + c2) / |c0 - 2c1 + c2|^2."""
    second = controls[:, 0] - 2 * controls[:, 1] + controls[:, 2]
    return np.einsum("ij,ij->i", controls[:, 0] - controls[:, 1], second) / np.einsum("ij,ij->i", second, second)


def scale_of(points):
    return float(np.ptp(points, axis=0).max())


def check_kappa_properties(curve, points, closed):
    """The reference's list of properties of a converged kappa-curve."""
    assert curve.converged
    scale = scale_of(points)
    targets = points if closed else points[1:-1]
    segments = curve.segments
    n = len(segments)
    assert n == (len(points) if closed else len(points) - 2)
    # Interpolation at t_i (holds after every solve).
    at_t = np.array([segment.evaluate(t) for segment, t in zip(segments, curve.t)])
    np.testing.assert_allclose(at_t, targets, atol=1e-13 * scale)
    # t in [0, 1], lambda in (0, 1).
    assert np.all((curve.t >= 0) & (curve.t <= 1))
    assert np.all((curve.lambdas > 0) & (curve.lambdas < 1))
    # The maximum-curvature parameter of each final segment is t_i.
    np.testing.assert_allclose(curvature_max_parameter(curve.control_points), curve.t, atol=1e-8)
    # G1 at every join: shared end point, middle points on one line through it, on opposite sides.
    controls = curve.control_points
    pairs = list(zip(range(n), list(range(1, n)) + ([0] if closed else [])))
    if not closed:
        pairs = pairs[: n - 1]
    for i, j in pairs:
        join = controls[i, 2]
        np.testing.assert_allclose(controls[j, 0], join, atol=1e-15 * scale)
        before, after = join - controls[i, 1], controls[j, 1] - join
        cross = before[0] * after[1] - before[1] * after[0]
        assert abs(cross) <= 1e-12 * np.linalg.norm(before) * np.linalg.norm(after)
        assert before @ after > 0
        # |kappa| continuous (G2 up to sign at inflections).
        left, right = abs(segments[i].curvature(1.0)), abs(segments[j].curvature(0.0))
        assert left == pytest.approx(right, rel=1e-7)
    if not closed:
        np.testing.assert_allclose(controls[0, 0], points[0], atol=0)
        np.testing.assert_allclose(controls[-1, 2], points[-1], atol=0)
    # No spurious maxima: every local maximum of a dense |kappa| sample sits at a point.
    samples = 4000
    u = np.linspace(0.0, 1.0, samples, endpoint=False)
    kappa = np.concatenate([np.abs(segment.curvature(u)) for segment in segments])
    s = (np.arange(n)[:, None] + u[None, :]).reshape(-1)
    if closed:
        is_max = (kappa > np.roll(kappa, 1)) & (kappa >= np.roll(kappa, -1))
    else:
        is_max = np.zeros(kappa.size, bool)
        is_max[1:-1] = (kappa[1:-1] > kappa[:-2]) & (kappa[1:-1] >= kappa[2:])
    point_parameters = np.arange(n) + curve.t
    for where in s[is_max]:
        distance = np.abs(point_parameters - where)
        if closed:
            distance = np.minimum(distance, n - distance)
        assert distance.min() <= 2.0 / samples, f"curvature maximum at s = {where} is at no point"


def test_properties_hand_picked_closed_and_open():
    closed = KappaCurve(HAND_CLOSED, closed=True)
    check_kappa_properties(closed, HAND_CLOSED, closed=True)
    open_curve = KappaCurve(HAND_OPEN)
    check_kappa_properties(open_curve, HAND_OPEN, closed=False)
    assert open_curve.lambdas.shape == (3,)
    assert closed.lambdas.shape == (7,)
    inflected = KappaCurve(HAND_INFLECTED, closed=True)
    check_kappa_properties(inflected, HAND_INFLECTED, closed=True)
    signed = np.concatenate([segment.curvature(np.linspace(0, 1, 50)) for segment in inflected.segments])
    assert signed.min() < 0 < signed.max()


@pytest.mark.parametrize("n", [3, 4, 7, 12, 40, 100])
def test_properties_jittered_circles_closed(n):
    rng = np.random.default_rng(n)
    points = 3.0 * jittered_circle(n, rng) + [5.0, -2.0]
    check_kappa_properties(KappaCurve(points, closed=True), points, closed=True)


@pytest.mark.parametrize("n", [3, 4, 8, 20])
def test_properties_jittered_arcs_open(n):
    rng = np.random.default_rng(100 + n)
    points = jittered_circle(n, rng, closed=False)
    check_kappa_properties(KappaCurve(points), points, closed=False)


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(3, 16),
    jitter=st.floats(0.0, 0.25),
    seed=st.integers(0, 2**32 - 1),
    closed=st.booleans(),
)
def test_properties_random_well_spread(n, jitter, seed, closed):
    points = jittered_circle(n, np.random.default_rng(seed), jitter, closed)
    check_kappa_properties(KappaCurve(points, closed=closed), points, closed)


@pytest.mark.parametrize("n", [3, 4, 5, 8, 33])
def test_regular_polygon_has_symmetric_solution(n):
    angles = 2 * np.pi * np.arange(n) / n
    curve = KappaCurve(np.c_[np.cos(angles), np.sin(angles)], closed=True)
    assert curve.converged
    np.testing.assert_allclose(curve.t, 0.5, atol=1e-12)
    np.testing.assert_allclose(curve.lambdas, 0.5, atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    angle=st.floats(0, 2 * np.pi),
    log_scale=st.floats(-3, 3),
    shift=st.tuples(st.floats(-100, 100), st.floats(-100, 100)),
    closed=st.booleans(),
)
def test_similarity_transforms_commute(seed, angle, log_scale, shift, closed):
    rng = np.random.default_rng(seed)
    points = jittered_circle(int(rng.integers(4, 12)), rng, 0.2, closed)
    scale = 10.0**log_scale
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = scale * points @ rotation.T + np.array(shift)
    base = KappaCurve(points, closed=closed)
    image = KappaCurve(moved, closed=closed)
    assert base.converged and image.converged
    np.testing.assert_allclose(image.t, base.t, atol=1e-9)
    np.testing.assert_allclose(image.lambdas, base.lambdas, atol=1e-9)
    expected = scale * base.control_points @ rotation.T + np.array(shift)
    np.testing.assert_allclose(image.control_points, expected, atol=1e-9 * scale + 1e-12 * np.abs(shift).max())


def test_general_affine_maps_do_not_commute():
    """The cubic uses dot products: a shear of a regular pentagon (t = 1/2) moves t (the reference says so)."""
    angles = 2 * np.pi * np.arange(5) / 5 + 0.3
    pentagon = np.c_[np.cos(angles), np.sin(angles)]
    sheared = KappaCurve(pentagon @ np.array([[1.0, 0.4], [0.0, 1.0]]).T, closed=True)
    assert sheared.converged
    assert np.abs(sheared.t - 0.5).max() > 0.05


def test_reversal_maps_t_and_lambda():
    closed = KappaCurve(HAND_CLOSED, closed=True)
    reversed_closed = KappaCurve(HAND_CLOSED[::-1], closed=True)
    # Reversed segment j is segment n-1-j backwards; reversed join j is join n-2-j.
    np.testing.assert_allclose(reversed_closed.t, 1 - closed.t[::-1], atol=1e-10)
    np.testing.assert_allclose(reversed_closed.lambdas, 1 - np.roll(closed.lambdas[::-1], -1), atol=1e-10)
    open_curve = KappaCurve(HAND_OPEN)
    reversed_open = KappaCurve(HAND_OPEN[::-1])
    np.testing.assert_allclose(reversed_open.t, 1 - open_curve.t[::-1], atol=1e-10)
    np.testing.assert_allclose(reversed_open.lambdas, 1 - open_curve.lambdas[::-1], atol=1e-10)
    np.testing.assert_allclose(reversed_open.control_points, open_curve.control_points[::-1, ::-1], atol=1e-10)


@pytest.mark.parametrize("shift", [1, 2, 5])
def test_cyclic_shift_shifts_the_solution(shift):
    base = KappaCurve(HAND_CLOSED, closed=True)
    rolled = KappaCurve(np.roll(HAND_CLOSED, -shift, axis=0), closed=True)
    np.testing.assert_allclose(rolled.t, np.roll(base.t, -shift), atol=1e-10)
    np.testing.assert_allclose(rolled.lambdas, np.roll(base.lambdas, -shift), atol=1e-10)
    np.testing.assert_allclose(rolled.control_points, np.roll(base.control_points, -shift, axis=0), atol=1e-10)


def test_newton_polishing_reaches_the_reference_fixed_point():
    for points, closed in ((HAND_CLOSED, True), (HAND_OPEN, False)):
        plain = KappaCurve(points, closed=closed, accelerate=False, max_iterations=5000)
        fast = KappaCurve(points, closed=closed)
        assert plain.converged and fast.converged
        assert not plain.accelerate and fast.accelerate
        assert fast.iterations < plain.iterations
        np.testing.assert_allclose(fast.control_points, plain.control_points, atol=1e-10)
        np.testing.assert_allclose(fast.t, plain.t, atol=1e-10)


def test_collinear_and_nearly_collinear_input_is_finite():
    line = np.c_[[0.0, 1.0, 2.5, 3.0, 5.0], np.zeros(5)]
    for points, closed in [
        (line, False),
        (line, True),
        (line + np.c_[np.zeros(5), [0.0, 1e-9, -1e-9, 2e-9, 0.0]], False),
        (np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), False),
    ]:
        curve = KappaCurve(points, closed=closed)
        assert np.all(np.isfinite(curve.control_points))
        assert np.all(np.isfinite(curve.t)) and np.all(np.isfinite(curve.lambdas))
        assert np.isfinite(curve.final_step)
        targets = points if closed else points[1:-1]
        at_t = np.array([segment.evaluate(t) for segment, t in zip(curve.segments, curve.t)])
        np.testing.assert_allclose(at_t, targets, atol=1e-12)
    # Exactly collinear points: the areas vanish and the epsilon rule gives lambda = 1/2.
    np.testing.assert_allclose(KappaCurve(line).lambdas, 0.5)
    # On the line the segments stay on the line.
    np.testing.assert_array_equal(KappaCurve(line).control_points[..., 1], 0.0)


def test_iteration_cap_returns_best_finite_solution():
    rng = np.random.default_rng(11)
    # A random star polygon (uneven radii): inflections, slow convergence.
    angles = np.sort(rng.uniform(0, 2 * np.pi, 14))
    radii = rng.uniform(0.3, 1.0, 14)
    star = np.c_[radii * np.cos(angles), radii * np.sin(angles)]
    for max_iterations in (1, 2, 5):
        with pytest.warns(ConvergenceWarning, match="stopped unconverged"):
            curve = KappaCurve(star, closed=True, max_iterations=max_iterations)
        assert not curve.converged
        assert curve.iterations <= max_iterations
        assert np.isfinite(curve.final_step) and curve.final_step > curve.tolerance
        assert np.all(np.isfinite(curve.control_points))
        at_t = np.array([segment.evaluate(t) for segment, t in zip(curve.segments, curve.t)])
        np.testing.assert_allclose(at_t, star, atol=1e-13)
        assert np.all((curve.lambdas > 0) & (curve.lambdas < 1))
    with pytest.warns(ConvergenceWarning):
        capped = KappaCurve(HAND_CLOSED, closed=True, max_iterations=1)
    assert not capped.converged and capped.iterations == 1
    assert KappaCurve(HAND_CLOSED, closed=True, tolerance=1e-3).iterations < KappaCurve(HAND_CLOSED, closed=True).iterations


def test_evaluation_derivatives_and_bezier_form():
    curve = KappaCurve(HAND_CLOSED, closed=True)
    n = curve.segment_count
    assert curve.domain == (0.0, float(n)) and curve.dimension == 2
    np.testing.assert_array_equal(curve.breakpoints(), np.arange(n + 1))
    rng = np.random.default_rng(3)
    s = rng.uniform(0, n, 500)
    k = np.minimum(np.floor(s).astype(int), n - 1)
    u = s - k
    pieces = curve.to_bezier()
    assert all(isinstance(piece, BezierCurve) and piece.degree == 2 for piece in pieces)
    for order in (0, 1, 2):
        expected = np.array([pieces[kk].derivative(uu, order) for kk, uu in zip(k, u)])
        np.testing.assert_allclose(curve.derivative(s, order), expected, atol=1e-12)
    np.testing.assert_array_equal(curve.derivative(s, 3), np.zeros((500, 2)))
    np.testing.assert_allclose(curve.evaluate(s), curve.derivative(s, 0))
    # Integer s are the joins; s = n is the end of the last segment (the start, closed).
    np.testing.assert_allclose(curve.evaluate(np.arange(n)), curve.control_points[:, 0], atol=1e-15)
    np.testing.assert_allclose(curve.evaluate(float(n)), curve.control_points[0, 0], atol=1e-12)
    assert curve.evaluate(rng.uniform(0, n, (3, 4))).shape == (3, 4, 2)
    # Inherited contract: curvature is that of the segments (it is parameter invariant).
    np.testing.assert_allclose(curve.curvature(s), [pieces[kk].curvature(uu) for kk, uu in zip(k, u)], rtol=1e-10)
    polyline = curve.flatten(1e-4)
    np.testing.assert_allclose(polyline[0], polyline[-1], atol=1e-12)
    with pytest.raises(DomainError, match="s:"):
        curve.evaluate(n + 0.01)
    with pytest.raises(DomainError, match="s:"):
        curve.derivative(-0.5)
    with pytest.raises(GeometryError, match="order"):
        curve.derivative(0.5, order=-1)


def test_editing_warm_starts_match_cold_solves():
    base = KappaCurve(HAND_CLOSED, closed=True)
    edits = [
        (base.moved(2, [3.3, 1.2]), np.array(HAND_CLOSED).copy()),
        (base.inserted(3, [4.4, 1.0]), np.insert(HAND_CLOSED, 3, [4.4, 1.0], axis=0)),
        (base.inserted(6, [-0.4, 0.6]), np.insert(HAND_CLOSED, 6, [-0.4, 0.6], axis=0)),
        (base.inserted(7, [-0.4, 0.6]), np.insert(HAND_CLOSED, 7, [-0.4, 0.6], axis=0)),
        (base.removed(0), np.delete(HAND_CLOSED, 0, axis=0)),
    ]
    edits[0][1][2] = [3.3, 1.2]
    for warm, points in edits:
        cold = KappaCurve(points, closed=True)
        assert warm.converged and cold.converged
        np.testing.assert_array_equal(warm.points, points)
        np.testing.assert_allclose(warm.control_points, cold.control_points, atol=1e-9)
    # A small drag converges faster from the current solution than from scratch.
    dragged = base.moved(2, HAND_CLOSED[2] + [0.01, 0.0])
    assert dragged.iterations < KappaCurve(dragged.points, closed=True).iterations
    assert base.points[2, 0] == HAND_CLOSED[2, 0]  # the original is unchanged


@pytest.mark.parametrize("index", [0, 1, 3, 5, 6])
def test_editing_open_curves_at_ends_and_inside(index):
    base = KappaCurve(HAND_OPEN)
    point = [3.5, -1.0]
    inserted = base.inserted(index, point)
    np.testing.assert_allclose(
        inserted.control_points, KappaCurve(np.insert(HAND_OPEN, index, point, axis=0)).control_points, atol=1e-9
    )
    if index < len(HAND_OPEN):
        removed = base.removed(index)
        np.testing.assert_allclose(
            removed.control_points, KappaCurve(np.delete(HAND_OPEN, index, axis=0)).control_points, atol=1e-9
        )
        moved = base.moved(index, point)
        expected = HAND_OPEN.copy()
        expected[index] = point
        np.testing.assert_allclose(moved.control_points, KappaCurve(expected).control_points, atol=1e-9)


def test_bad_input_names_the_argument():
    with pytest.raises(GeometryError, match="points: need at least 3"):
        KappaCurve([[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(GeometryError, match="points: expected 2D"):
        KappaCurve([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.0, 0.0]])
    with pytest.raises(GeometryError, match="points: non-finite"):
        KappaCurve([[0.0, 0.0], [np.nan, 1.0], [2.0, 0.0]])
    with pytest.raises(GeometryError, match="points: non-finite"):
        KappaCurve([[0.0, 0.0], [1.0, np.inf], [2.0, 0.0]])
    with pytest.raises(GeometryError, match="points 1 and 2 coincide"):
        KappaCurve([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 0.0]])
    with pytest.raises(GeometryError, match="points 3 and 0 coincide"):
        KappaCurve([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [0.0, 0.0]], closed=True)
    with pytest.raises(GeometryError, match="all points coincide"):
        KappaCurve([[1.0, 1.0]] * 3, closed=True)
    with pytest.raises(GeometryError, match="closed"):
        KappaCurve(HAND_OPEN, closed=1)
    with pytest.raises(GeometryError, match="accelerate"):
        KappaCurve(HAND_OPEN, accelerate="yes")
    with pytest.raises(GeometryError, match="max_iterations"):
        KappaCurve(HAND_OPEN, max_iterations=0)
    with pytest.raises(GeometryError, match="tolerance"):
        KappaCurve(HAND_OPEN, tolerance=-1.0)
    curve = KappaCurve(HAND_OPEN)
    with pytest.raises(GeometryError, match="index"):
        curve.moved(6, [0.0, 0.0])
    with pytest.raises(GeometryError, match="new_point"):
        curve.moved(1, [0.0, np.nan])
    with pytest.raises(GeometryError, match="point: expected 2"):
        curve.inserted(1, [0.0, 0.0, 0.0])
    with pytest.raises(GeometryError, match="coincide"):
        curve.moved(1, HAND_OPEN[2])
    with pytest.raises(GeometryError, match="index: cannot remove"):
        KappaCurve(HAND_OPEN[:3]).removed(1)


# -- the solver's pieces -------------------------------------------------------------


@pytest.mark.parametrize("exponent", [-1070, -1040, -600, 600, 1020])
def test_max_curvature_parameter_is_scale_invariant_down_to_subnormals(exponent):
    """The root does not depend on the scale: the same triple times 2^k (exact) gives the same t, without
    overflow in the normalization (subnormal sizes included)."""
    start, end, point = np.array([0.25 + 0.5j]), np.array([3.0 - 1.0j]), np.array([1.0 + 2.0j])
    expected = max_curvature_parameter(start, end, point)
    scale = np.ldexp(1.0, exponent)
    with np.errstate(all="raise"):
        got = max_curvature_parameter(start * scale, end * scale, point * scale)
    assert 0.0 < expected[0] < 1.0
    assert got[0] == pytest.approx(expected[0], abs=1e-12)

@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=3, max_size=3))
def test_max_curvature_parameter_is_the_root_in_the_unit_interval(triple):
    start, end, point = (complex(*xy) for xy in triple)
    t = float(max_curvature_parameter(np.array([start]), np.array([end]), np.array([point]))[0])
    assert 0.0 <= t <= 1.0
    v, w = end - start, start - point
    scale = max(abs(v), abs(w)) or 1.0
    v, w = v / scale, w / scale
    vw = (v.conjugate() * w).real
    coefficients = [abs(v) ** 2, 3 * vw, 2 * abs(w) ** 2 - vw, -abs(w) ** 2]
    size = sum(abs(x) for x in coefficients)
    assert abs(np.polyval(coefficients, t)) <= 1e-12 * size
    # A simple root of a true cubic is pinned down: compare with numpy.roots.
    slope = np.polyval(np.polyder(coefficients), t)
    if abs(slope) > 1e-3 * size and coefficients[0] > 1e-6 * size:
        real = [r.real for r in np.roots(coefficients) if abs(r.imag) < 1e-7 and -1e-9 <= r.real <= 1 + 1e-9]
        assert min(abs(t - r) for r in real) < 1e-7  # numpy.roots itself is ~1e-8 near clustered roots
    # The defining property: the quadratic through the point at t has its curvature maximum there
    # (checked at simple roots; a near-multiple root is only resolved to about eps^(1/3)).
    if 1e-6 < t < 1 - 1e-6 and abs(v) > 1e-3 and abs(slope) > 1e-3 * size:
        a, b, p = 0.0, v, -w  # the same problem, translated to start at 0 and scaled
        middle = (p - t**2 * b) / (2 * t * (1 - t))
        controls = np.array([[[z.real, z.imag] for z in (a, middle, b)]])
        # (the closed form is ill-conditioned for a nearly straight quadratic: skip those)
        if np.linalg.norm(controls[0, 0] - 2 * controls[0, 1] + controls[0, 2]) > 1e-2 * abs(b):
            assert curvature_max_parameter(controls)[0] == pytest.approx(t, abs=1e-6)


def test_cubic_root_special_cases():
    # Three real roots, one in [0, 1]: (t + 2)(t - 0.3)(t - 4) = t^3 - 2.3 t^2 - 7.4 t + 2.4, negated for f(0) <= 0.
    assert float(unit_interval_cubic_root(-1.0, 2.3, 7.4, -2.4)) == pytest.approx(0.3, abs=1e-15)
    # p on the chord at fraction 0.3 gives t = 0.3; p at an end gives exactly 0 or 1 (triple roots).
    a, b = np.array([1.0 + 2.0j]), np.array([4.0 - 1.0j])
    for fraction in (0.3, 0.0, 1.0):
        t = max_curvature_parameter(a, b, a + fraction * (b - a))
        assert float(t[0]) == pytest.approx(fraction, abs=1e-14)
    vectorized = unit_interval_cubic_root(np.ones(4), np.zeros(4), np.zeros(4), -np.array([0.0, 0.001, 0.125, 1.0]))
    np.testing.assert_allclose(vectorized, [0.0, 0.1, 0.5, 1.0], atol=1e-15)


@pytest.mark.parametrize("n", [1, 2, 3, 9, 60])
def test_tridiagonal_solvers_match_dense(n):
    rng = np.random.default_rng(n)
    lower, diag, upper = rng.uniform(0, 1, (3, n))
    diag += 2.5
    rhs = rng.normal(size=n) + 1j * rng.normal(size=n)
    for cyclic in (False, True):
        if cyclic and n < 3:
            continue
        dense = np.diag(diag) + np.diag(lower[1:], -1) + np.diag(upper[:-1], 1)
        if cyclic:
            dense[0, -1] += lower[0]
            dense[-1, 0] += upper[-1]
        np.testing.assert_allclose(_solve_tridiagonal(lower, diag, upper, rhs, cyclic), np.linalg.solve(dense, rhs), atol=1e-13)
        blocks = rng.normal(size=(3, n, 2, 2))
        blocks[1] += 5 * np.eye(2)
        vector = rng.normal(size=(n, 2))
        dense = np.zeros((2 * n, 2 * n))
        for i in range(n):
            dense[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] += blocks[1, i]
            if i > 0 or cyclic:
                j = (i - 1) % n
                dense[2 * i : 2 * i + 2, 2 * j : 2 * j + 2] += blocks[0, i]
            if i < n - 1 or cyclic:
                j = (i + 1) % n
                dense[2 * i : 2 * i + 2, 2 * j : 2 * j + 2] += blocks[2, i]
        solved = _solve_block_tridiagonal(*blocks, vector, cyclic)
        np.testing.assert_allclose(solved.reshape(-1), np.linalg.solve(dense, vector.reshape(-1)), atol=1e-12)


@pytest.mark.filterwarnings("ignore::curvepatch.geometry.ConvergenceWarning")  # 3 iterations, on purpose
@pytest.mark.parametrize("closed", [True, False])
def test_newton_jacobian_matches_finite_differences(closed):
    rng = np.random.default_rng(21)
    points = 2.0 * jittered_circle(8, rng, 0.3, closed)
    problem = _Problem(points, closed)
    curve = KappaCurve(points, closed=closed, max_iterations=3)
    q = problem.unknown_joins(problem.normalize(curve._middle), curve.lambdas)
    residual, t, _, _, (lower, diag, upper) = problem.join_system(q, curve.t, True)
    m = q.size
    numeric = np.zeros((2 * m, 2 * m))
    h = 1e-7
    for j in range(m):
        for component, direction in ((0, h), (1, 1j * h)):
            bump = np.zeros(m, complex)
            bump[j] = direction
            delta = (problem.join_system(q + bump, t, False)[0] - problem.join_system(q - bump, t, False)[0]) / (2 * h)
            numeric[0::2, 2 * j + component] = delta.real
            numeric[1::2, 2 * j + component] = delta.imag
    analytic = np.zeros_like(numeric)
    for i in range(m):
        analytic[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] += diag[i]
        if i > 0 or closed:
            j = (i - 1) % m
            analytic[2 * i : 2 * i + 2, 2 * j : 2 * j + 2] += lower[i]
        if i < m - 1 or closed:
            j = (i + 1) % m
            analytic[2 * i : 2 * i + 2, 2 * j : 2 * j + 2] += upper[i]
    np.testing.assert_allclose(analytic, numeric, atol=1e-6 * np.abs(numeric).max())
