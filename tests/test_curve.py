"""The shared Curve algorithms (curvature, length, arc-length inversion, sampling), through Bezier and Hermite kinds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from curvepatch.geometry import BezierCurve, DomainError, GeometryError, HermiteSpline, circular_arc

PARABOLA = BezierCurve([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]])
CUSP = BezierCurve([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]])  # P'(1/2) = 0


def quad_length(curve, a, b, points=None):
    value, _ = quad(lambda t: float(curve.speed(t)), a, b, points=points, epsabs=1e-14, epsrel=1e-13, limit=500)
    return value


def test_length_of_the_quadratic_closed_form():
    assert PARABOLA.length() == pytest.approx(math.sqrt(5) + math.asinh(2) / 2, rel=1e-14)


def test_length_pieces_add_up_and_reverse_sign():
    total = PARABOLA.length()
    assert PARABOLA.length(0.0, 0.3) + PARABOLA.length(0.3, 1.0) == pytest.approx(total, rel=1e-14)
    assert PARABOLA.length(0.8, 0.2) == pytest.approx(-PARABOLA.length(0.2, 0.8), rel=1e-14)
    assert PARABOLA.length(0.4, 0.4) == 0.0


def test_length_through_a_cusp_matches_quad():
    assert CUSP.length() == pytest.approx(quad_length(CUSP, 0, 1, points=[0.5]), rel=1e-12)
    assert CUSP.length(0.2, 0.7) == pytest.approx(quad_length(CUSP, 0.2, 0.7, points=[0.5]), rel=1e-12)


def test_length_of_a_degenerate_curve_is_zero():
    assert BezierCurve([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]).length() == 0.0


def test_length_at_the_tightest_tolerance_and_below_it():
    wiggly = BezierCurve(np.random.default_rng(5).uniform(-1, 1, (13, 2)))
    assert wiggly.length(tolerance=1e-15) == pytest.approx(quad_length(wiggly, 0, 1), rel=1e-12)
    with pytest.raises(GeometryError, match="^tolerance: 1e-16 is below float64 round-off"):
        wiggly.length(tolerance=1e-16)


def test_parameter_at_length_inverts_length():
    total = CUSP.length()
    s = np.linspace(0, total, 9).reshape(3, 3)
    t = CUSP.parameter_at_length(s)
    assert t.shape == (3, 3)
    for sk, tk in zip(s.ravel(), t.ravel()):
        assert quad_length(CUSP, 0.0, tk, points=[0.5] if tk > 0.5 else None) == pytest.approx(sk, abs=1e-12 * total)
    assert CUSP.parameter_at_length(0.0) == 0.0
    assert CUSP.parameter_at_length(total) == 1.0


def test_spaced_points_on_an_arc_are_equally_spaced():
    """Equal arc length on a circle means equal angle and equal chords."""
    arc = circular_arc([1.0, -2.0], 3.0, 0.2, 1.5)[0]
    points = arc.spaced_points(11)
    angles = np.arctan2(points[:, 1] + 2.0, points[:, 0] - 1.0)
    np.testing.assert_allclose(angles, np.linspace(0.2, 1.5, 11), atol=1e-12)
    chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
    np.testing.assert_allclose(chords, 2 * 3.0 * math.sin(1.3 / 20), rtol=1e-11)


def test_spaced_points_have_equal_arc_length_on_a_cusp():
    points = CUSP.spaced_points(7)
    np.testing.assert_allclose(points[[0, -1]], CUSP.control_points[[0, -1]], atol=1e-15)
    # Arc length of each point from the start, by quad on the parameter found by bisection on x.
    step = CUSP.length() / 6
    t_values = CUSP.parameter_at_length(np.arange(7) * step)
    np.testing.assert_allclose(CUSP.evaluate(t_values), points, atol=1e-15)
    lengths = [quad_length(CUSP, 0, t, points=[0.5] if t > 0.5 else None) for t in t_values]
    np.testing.assert_allclose(lengths, np.arange(7) * step, atol=1e-11)


def test_sample_is_uniform_in_parameter():
    np.testing.assert_allclose(PARABOLA.sample(5), PARABOLA.evaluate(np.linspace(0, 1, 5)))
    assert PARABOLA.sample(2).shape == (2, 2)


def test_curvature_of_the_parabola_is_signed():
    # This quadratic is y = x^2 for x = 2t - 1: kappa = 2 / (1 + 4 x^2)^1.5, positive (turning left).
    curve = BezierCurve([[-1.0, 1.0], [0.0, -1.0], [1.0, 1.0]])
    t = np.linspace(0, 1, 11)
    x = 2 * t - 1
    np.testing.assert_allclose(curve.curvature(t), 2 / (1 + 4 * x**2) ** 1.5, rtol=1e-13)
    np.testing.assert_allclose(curve.reversed().curvature(t), -(2 / (1 + 4 * x[::-1] ** 2) ** 1.5), rtol=1e-13)


def test_curvature_in_3d_is_unsigned_and_infinite_at_a_cusp():
    planar = BezierCurve([[-1.0, 1.0], [0.0, -1.0], [1.0, 1.0]])
    lifted = BezierCurve(np.column_stack([planar.control_points, np.zeros(3)]) @ np.array(
        [[1, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]]
    ))
    t = np.linspace(0, 1, 7)
    np.testing.assert_allclose(lifted.reversed().curvature(t), planar.curvature(t)[::-1], rtol=1e-12)
    assert CUSP.curvature(0.5) == np.inf
    assert BezierCurve([[0.0], [1.0], [3.0]]).curvature(0.5) == 0.0


def test_curve_flatten_joins_pieces_without_duplicates():
    spline = HermiteSpline([[0, 0], [1, 1], [2, 0], [3, 1]], [[1, 0], [1, 0], [1, 0], [1, 0]])
    polyline = spline.flatten(1e-3)
    assert np.all(np.linalg.norm(np.diff(polyline, axis=0), axis=1) > 0)
    for knot_point in spline.points:
        assert np.min(np.linalg.norm(polyline - knot_point, axis=1)) == 0.0


@pytest.mark.parametrize(
    "call, error, pattern",
    [
        (lambda: PARABOLA.length(tolerance=0.0), GeometryError, "^tolerance: must be > 0"),
        (lambda: PARABOLA.length(-0.1), DomainError, "^t0:"),
        (lambda: PARABOLA.length(0.0, np.nan), GeometryError, "^t1:"),
        (lambda: PARABOLA.parameter_at_length(100.0), DomainError, "^s: 100.0 is outside"),
        (lambda: PARABOLA.parameter_at_length(-1.0), DomainError, "^s:"),
        (lambda: PARABOLA.spaced_points(1), GeometryError, "^n: must be >= 2"),
        (lambda: PARABOLA.sample(2.5), GeometryError, "^n: expected an integer"),
        (lambda: PARABOLA.curvature(1.2), DomainError, "^t:"),
        (lambda: PARABOLA.flatten(-1.0), GeometryError, "^tolerance:"),
    ],
)
def test_bad_input(call, error, pattern):
    with pytest.raises(error, match=pattern):
        call()
