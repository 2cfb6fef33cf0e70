"""Closest points (Curve.project, Surface.project): the global nearest parameter, against dense samples and exact cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curvepatch import geometry as G

RNG = np.random.default_rng(16)


def _curve_kinds() -> dict[str, G.Curve]:
    points2 = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 1.5], [4.0, 0.0], [3.0, -2.0]])
    return {
        "bezier": G.BezierCurve(points2[:4]),
        "rational": G.BezierCurve(points2[:4], [1.0, 3.0, 0.5, 1.0]),
        "bspline": G.BSplineCurve(points2, degree=3),
        "bspline-3d": G.BSplineCurve(RNG.normal(size=(9, 3)), degree=4),
        "nurbs-circle": G.nurbs_circle([0.5, -0.25], 1.5),
        "catmull-rom": G.CatmullRomSpline(points2),
        "hermite": G.HermiteCurve([0.0, 0.0], [1.0, 0.0], [3.0, 3.0], [3.0, -3.0]),
        "hermite-spline": G.HermiteSpline(points2[:3], [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]),
        "kappa": G.KappaCurve(points2),
        "cusp": G.BezierCurve([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]]),
        "parametric": G.ParametricCurve("cos(3*t)", "sin(2*t)"),
    }


KINDS = _curve_kinds()


def _sampled_distance(curve: G.Curve, points: np.ndarray, count: int = 1000) -> np.ndarray:
    lo, hi = curve.domain
    samples = curve.evaluate(np.linspace(lo, hi, count))
    return np.linalg.norm(points[:, None, :] - samples[None], axis=-1).min(axis=1)


@pytest.mark.parametrize("name", sorted(KINDS))
def test_never_farther_than_any_of_1000_samples(name):
    curve = KINDS[name]
    samples = curve.sample(64)
    lo, hi = samples.min(axis=0) - 1.0, samples.max(axis=0) + 1.0
    points = RNG.uniform(lo, hi, (300, curve.dimension))
    points[:20] = curve.evaluate(np.linspace(*curve.domain, 20)) + 1e-3 * RNG.normal(size=(20, curve.dimension))
    t, distance = curve.project(points)
    assert t.shape == distance.shape == (300,)
    lo_t, hi_t = curve.domain
    assert np.all((t >= lo_t) & (t <= hi_t))
    np.testing.assert_allclose(distance, np.linalg.norm(curve.evaluate(t) - points, axis=-1), rtol=0, atol=1e-14)
    # A native curve's guarantee is twice its tolerance (1e-6 of the sampled box by default).
    slack = 1e-12 if curve.has_bezier_form else 2e-6 * float(np.linalg.norm(hi - lo - 2.0))
    assert np.all(distance <= _sampled_distance(curve, points) + slack)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=2, max_size=7),
    st.lists(st.floats(0.2, 5.0), min_size=7, max_size=7),
    st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4)), min_size=1, max_size=8),
    st.booleans(),
)
def test_property_closest_point_beats_every_sample(control, weights, queries, rational):
    curve = G.BezierCurve(control, weights[: len(control)] if rational else None)
    points = np.array(queries)
    _, distance = curve.project(points)
    assert np.all(distance <= _sampled_distance(curve, points) + 1e-12)


def test_cusp_point_and_a_query_near_it():
    curve = KINDS["cusp"]
    cusp_t = 0.5  # x'(t) = y'(t) = 0 at t = 1/2 for this symmetric control polygon
    np.testing.assert_allclose(curve.derivative(cusp_t), [0.0, 0.0], atol=1e-15)
    cusp = curve.evaluate(cusp_t)
    t, distance = curve.project(cusp)
    assert distance < 1e-15 and abs(t - cusp_t) < 1e-7
    query = cusp + [0.0, -1e-3]
    t, distance = curve.project(query)
    sampled = np.min(np.linalg.norm(curve.sample(100001) - query, axis=1))
    assert sampled - 1e-9 <= distance <= sampled


def test_points_on_the_evolute_of_a_parabola():
    """y = x^2 as a quadratic on x in [-1, 1]: its evolute's cusp (0, 1/2) sees the vertex at 1/2;
    (0, 1) is equidistant from x = +-sqrt(1/2), at sqrt(3)/2."""
    parabola = G.BezierCurve([[-1.0, 1.0], [0.0, -1.0], [1.0, 1.0]])
    t, distance = parabola.project([0.0, 0.5])
    # At the centre of curvature the squared distance is flat to fourth order, so the distance is exact
    # while the parameter is fixed only to about round-off^(1/4).
    assert abs(distance - 0.5) < 1e-15 and abs(t - 0.5) < 1e-3
    t, distance = parabola.project([0.0, 1.0])
    assert abs(distance - math.sqrt(3.0) / 2.0) < 1e-15
    assert abs(abs(parabola.evaluate(t)[0]) - math.sqrt(0.5)) < 1e-12


def test_circle_centre_and_outside_points_exact():
    r = 1.5
    circle = G.nurbs_circle([0.5, -0.25], r)
    _, distance = circle.project([0.5, -0.25])
    assert abs(distance - r) < 1e-15
    angles = np.linspace(0.0, 2.0 * math.pi, 13)
    radii = np.linspace(0.1, 4.0, 13)
    points = np.array([0.5, -0.25]) + radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    _, distance = circle.project(points)
    np.testing.assert_allclose(distance, np.abs(radii - r), atol=1e-14)


def test_global_not_local():
    """An S-curve where Newton from the nearest sample of a coarse grid goes to the wrong branch."""
    curve = G.BezierCurve([[0.0, 0.0], [10.0, 0.0], [-9.0, 1.0], [1.0, 1.0]])
    points = np.array([[0.5, 0.5], [0.0, 0.6], [1.0, 0.45]])
    _, distance = curve.project(points)
    assert np.all(distance <= _sampled_distance(curve, points, 200001) + 1e-12)


def test_vectorized_shapes_and_a_single_point():
    curve = KINDS["bspline"]
    points = RNG.normal(size=(2, 3, 2))
    t, distance = curve.project(points)
    assert t.shape == distance.shape == (2, 3)
    t0, d0 = curve.project(points[1, 2])
    assert t0.shape == () and float(t0) == t[1, 2] and float(d0) == distance[1, 2]


def test_native_curve_guarantee_with_its_tolerance():
    curve = KINDS["parametric"]
    points = RNG.uniform(-1.5, 1.5, (200, 2))
    tolerance = 1e-4
    _, distance = curve.project(points, tolerance=tolerance)
    assert np.all(distance <= _sampled_distance(curve, points, 20000) + 2 * tolerance)


# -- surfaces -----------------------------------------------------------------------------------------
def test_sphere_distance_is_exact():
    sphere = G.nurbs_sphere([1.0, 0.0, -1.0], 2.0)
    points = RNG.normal(size=(200, 3)) * 3.0 + [1.0, 0.0, -1.0]
    points[0] = [1.0, 0.0, 5.0]  # above the pole: a degenerate corner of every polar patch
    points[1] = [1.0, 0.0, -1.0]  # the centre: every point is nearest
    uv, distance = sphere.project(points)
    assert uv.shape == (200, 2) and distance.shape == (200,)
    exact = np.abs(np.linalg.norm(points - [1.0, 0.0, -1.0], axis=1) - 2.0)
    np.testing.assert_allclose(distance, exact, atol=1e-13)
    np.testing.assert_allclose(np.linalg.norm(sphere.evaluate(uv[:, 0], uv[:, 1]) - points, axis=1), distance, atol=1e-14)


def test_torus_distance_is_exact():
    torus = G.nurbs_torus([0.0, 0.0, 0.0], 2.0, 0.5)
    points = RNG.uniform(-3.0, 3.0, (200, 3))
    _, distance = torus.project(points)
    ring = np.hypot(np.hypot(points[:, 0], points[:, 1]) - 2.0, points[:, 2])
    np.testing.assert_allclose(distance, np.abs(ring - 0.5), atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_patch_never_farther_than_any_of_1000_samples(seed):
    rng = np.random.default_rng(seed)
    patch = G.BezierPatch(rng.uniform(-1.0, 1.0, (4, 3, 3)), rng.uniform(0.5, 2.0, (4, 3)) if seed % 2 else None)
    points = rng.uniform(-1.5, 1.5, (150, 3))
    uv, distance = patch.project(points)
    samples = patch.evaluate(*rng.uniform(0.0, 1.0, (2, 1000)))
    sampled = np.linalg.norm(points[:, None] - samples[None], axis=-1).min(axis=1)
    corners = patch.evaluate([0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0])
    cornered = np.linalg.norm(points[:, None] - corners[None], axis=-1).min(axis=1)
    assert np.all(distance <= np.minimum(sampled, cornered) + 1e-12)


def test_bspline_surface_parameters_are_in_its_domain():
    surface = G.BSplineSurface(RNG.normal(size=(6, 5, 3)), knots_u=[0, 0, 0, 0, 1, 3, 4, 4, 4, 4],
                               knots_v=[2, 2, 2, 2.5, 4, 5, 5, 5], degree_u=3, degree_v=2)
    points = RNG.normal(size=(100, 3)) * 2
    uv, distance = surface.project(points)
    (u0, u1), (v0, v1) = surface.domain
    assert np.all((uv[:, 0] >= u0) & (uv[:, 0] <= u1) & (uv[:, 1] >= v0) & (uv[:, 1] <= v1))
    grid = surface.grid(40, 40).reshape(-1, 3)
    assert np.all(distance <= np.linalg.norm(points[:, None] - grid[None], axis=-1).min(axis=1) + 1e-12)


@settings(max_examples=12, deadline=None)
@given(
    st.integers(1, 3), st.integers(1, 3), st.integers(0, 2**32 - 1), st.booleans(),
)
def test_property_patch_closest_point_beats_every_sample(m, n, seed, rational):
    rng = np.random.default_rng(seed)
    patch = G.BezierPatch(rng.uniform(-1.0, 1.0, (m + 1, n + 1, 3)),
                          rng.uniform(0.3, 3.0, (m + 1, n + 1)) if rational else None)
    points = rng.uniform(-1.5, 1.5, (20, 3))
    _, distance = patch.project(points)
    samples = patch.evaluate(*rng.uniform(0.0, 1.0, (2, 1000)))
    assert np.all(distance <= np.linalg.norm(points[:, None] - samples[None], axis=-1).min(axis=1) + 1e-12)
