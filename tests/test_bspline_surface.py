"""BSplineSurface / NURBS: scipy NdBSpline as oracle, exact quadrics, Bezier extraction, sweeps, demo models, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import NdBSpline

from curvepatch.geometry import (
    DEMO_MODELS,
    BezierCurve,
    BSplineCurve,
    BSplineSurface,
    DomainError,
    GeometryError,
    PatchSet,
    demo_model,
    extrude,
    nurbs_cylinder,
    nurbs_sphere,
    nurbs_torus,
    ruled,
    surface_of_revolution,
)
from curvepatch.geometry.knots import clamped_knots, uniform_knots


def random_knots(rng, n_control: int, degree: int, clamped: bool) -> np.ndarray:
    """A valid knot vector with random interior spacing (and one repeated knot when there is room)."""
    if clamped:
        inner = np.sort(rng.uniform(0.0, 1.0, n_control - degree - 1))
        if inner.size >= 2 and degree >= 2:
            inner[1] = inner[0]  # a double knot
        return np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])
    return np.sort(rng.uniform(-1.0, 2.0, n_control + degree + 1)) + np.arange(n_control + degree + 1) * 0.05


def random_surface(rng, p=3, q=2, n_u=6, n_v=5, rational=False, clamped=True) -> BSplineSurface:
    net = rng.uniform(-1.0, 1.0, (n_u, n_v, 3))
    weights = rng.uniform(0.4, 2.0, (n_u, n_v)) if rational else None
    return BSplineSurface(net, random_knots(rng, n_u, p, clamped), random_knots(rng, n_v, q, clamped), p, q, weights)


def domain_points(surface, rng, count=40):
    (u0, u1), (v0, v1) = surface.domain
    return rng.uniform(u0, u1, count), rng.uniform(v0, v1, count)


# -- scipy as the oracle for polynomial surfaces ------------------------------------------------------
@pytest.mark.parametrize("degrees", [(1, 1), (2, 3), (3, 3), (4, 1)])
@pytest.mark.parametrize("clamped", [True, False])
def test_evaluation_and_derivatives_match_scipy_ndbspline(degrees, clamped):
    rng = np.random.default_rng(sum(degrees) * 7 + clamped)
    surface = random_surface(rng, *degrees, n_u=7, n_v=6, clamped=clamped)
    oracle = NdBSpline((surface.knots_u, surface.knots_v), surface.control_net, degrees)
    u, v = domain_points(surface, rng)
    (u0, u1), (v0, v1) = surface.domain
    u = np.concatenate([u, [u0, u1, u0, u1]])
    v = np.concatenate([v, [v0, v0, v1, v1]])
    xi = np.stack([u, v], axis=1)
    np.testing.assert_allclose(surface.evaluate(u, v), oracle(xi), atol=1e-12)
    for du, dv in [(1, 0), (0, 1), (1, 1), (2, 1), (0, 2)]:
        expected = oracle(xi, nu=(du, dv))
        scale = max(1.0, np.abs(expected).max())
        np.testing.assert_allclose(surface.derivative(u, v, du, dv), expected, atol=1e-10 * scale, err_msg=f"{du},{dv}")
    us = np.linspace(u0, u1, 9)
    vs = np.linspace(v0, v1, 7)
    grid_xi = np.stack(np.meshgrid(us, vs, indexing="ij"), axis=-1)
    np.testing.assert_allclose(surface.grid(9, 7), oracle(grid_xi), atol=1e-12)


def test_rational_derivatives_match_finite_differences():
    rng = np.random.default_rng(3)
    surface = random_surface(rng, rational=True)
    (u0, u1), (v0, v1) = surface.domain
    # Stay inside single spans so the central differences see one polynomial piece.
    breaks_u, breaks_v = surface.breakpoints()
    u = 0.5 * (breaks_u[1] + breaks_u[2]) + np.linspace(-0.01, 0.01, 5) * (breaks_u[2] - breaks_u[1])
    v = 0.5 * (breaks_v[0] + breaks_v[1]) + np.linspace(-0.01, 0.01, 5) * (breaks_v[1] - breaks_v[0])
    h = 1e-6
    for du, dv in [(1, 0), (0, 1), (1, 1), (2, 0), (1, 2)]:
        if du:
            fd = (surface.derivative(u + h, v, du - 1, dv) - surface.derivative(u - h, v, du - 1, dv)) / (2 * h)
        else:
            fd = (surface.derivative(u, v + h, du, dv - 1) - surface.derivative(u, v - h, du, dv - 1)) / (2 * h)
        exact = surface.derivative(u, v, du, dv)
        np.testing.assert_allclose(exact, fd, atol=1e-5 * max(1.0, np.abs(exact).max()))


# -- exact quadrics ----------------------------------------------------------------------------------------
def test_nurbs_sphere_points_and_normals_are_exact():
    center = np.array([1.5, -2.0, 0.25])
    radius = 2.5
    sphere = nurbs_sphere(center, radius)
    u, v = np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41), indexing="ij")  # includes poles and seam
    points = sphere.evaluate(u, v)
    np.testing.assert_allclose(np.linalg.norm(points - center, axis=-1), radius, rtol=0, atol=1e-14 * radius)
    normals = sphere.normal(u, v)
    np.testing.assert_allclose(normals, (points - center) / radius, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sphere.evaluate(0.3, 0.0), center - [0, 0, radius], atol=1e-15)
    np.testing.assert_allclose(sphere.normal(0.3, 1.0), [0.0, 0.0, 1.0], atol=1e-15)  # pole: limit normal
    np.testing.assert_allclose(sphere.grid(41, 41), points, atol=1e-14)


def test_grid_with_normals_matches_pointwise_normals_including_the_poles():
    sphere = nurbs_sphere((0.5, 0.0, -1.0), 2.0)
    us, vs = np.linspace(0.0, 1.0, 9), np.linspace(0.0, 1.0, 7)  # v = 0 and v = 1 are the poles
    points, normals = sphere.grid_with_normals(us, vs)
    uu, vv = np.meshgrid(us, vs, indexing="ij")
    np.testing.assert_allclose(points, sphere.evaluate(uu, vv), atol=1e-14)
    np.testing.assert_allclose(normals, sphere.normal(uu, vv), atol=1e-13)
    np.testing.assert_allclose(normals, (points - [0.5, 0.0, -1.0]) / 2.0, atol=1e-12)  # outward radial


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.5, 3.0), st.floats(0.05, 0.45))
def test_nurbs_torus_points_lie_on_the_torus(u, v, major, ratio):
    minor = ratio * major
    torus = nurbs_torus((0.0, 1.0, -1.0), major, minor)
    point = torus.evaluate(u, v) - [0.0, 1.0, -1.0]
    rho = math.hypot(point[0], point[1])
    assert math.hypot(rho - major, point[2]) == pytest.approx(minor, abs=1e-14 * major)
    tube_centre = np.array([major * point[0] / rho, major * point[1] / rho, 0.0])
    np.testing.assert_allclose(torus.normal(u, v), (point - tube_centre) / minor, atol=1e-12)


def test_nurbs_cylinder_on_a_tilted_axis():
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    base = np.array([0.5, 0.0, -1.0])
    cylinder = nurbs_cylinder(base, 0.75, 2.0, axis)
    u, v = np.meshgrid(np.linspace(0, 1, 17), np.linspace(0, 1, 5), indexing="ij")
    offset = cylinder.evaluate(u, v) - base
    along = offset @ axis
    radial = offset - along[..., None] * axis
    np.testing.assert_allclose(np.linalg.norm(radial, axis=-1), 0.75, atol=1e-14)
    np.testing.assert_allclose(along, 2.0 * v, atol=1e-14)
    np.testing.assert_allclose(cylinder.normal(u, v), radial / 0.75, atol=1e-12)


# -- conversion and editing ----------------------------------------------------------------------------------
@pytest.mark.parametrize("rational", [False, True])
def test_to_bezier_reproduces_the_surface_with_shared_boundaries(rational):
    rng = np.random.default_rng(8 + rational)
    surface = random_surface(rng, 3, 2, n_u=7, n_v=6, rational=rational)
    rows = surface.to_bezier_grid()
    flat = surface.to_bezier()  # the same patches, flat and row-major
    assert len(flat) == sum(len(row) for row in rows)
    for patch, expected in zip(flat, (patch for row in rows for patch in row)):
        np.testing.assert_array_equal(patch.control_net, expected.control_net)
    breaks_u, breaks_v = surface.breakpoints()
    assert len(rows) == breaks_u.size - 1 and len(rows[0]) == breaks_v.size - 1
    s, t = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 6), indexing="ij")
    for i, row in enumerate(rows):
        for j, patch in enumerate(row):
            assert patch.degree == (3, 2) and patch.is_rational == rational
            u = breaks_u[i] + s * (breaks_u[i + 1] - breaks_u[i])
            v = breaks_v[j] + t * (breaks_v[j + 1] - breaks_v[j])
            np.testing.assert_allclose(patch.evaluate(s, t), surface.evaluate(u, v), atol=1e-12)
            if i:
                np.testing.assert_array_equal(patch.control_net[0], rows[i - 1][j].control_net[-1])
            if j:
                np.testing.assert_array_equal(patch.control_net[:, 0], row[j - 1].control_net[:, -1])


@pytest.mark.parametrize("rational", [False, True])
def test_knot_insertion_keeps_the_surface(rational):
    rng = np.random.default_rng(21)
    surface = random_surface(rng, rational=rational)
    u, v = domain_points(surface, rng)
    (u0, u1), (v0, v1) = surface.domain
    refined = surface.insert_knot_u(0.5 * (u0 + u1), 2).insert_knot_v(v0 + 0.3 * (v1 - v0))
    assert refined.control_net.shape[:2] == (surface.control_net.shape[0] + 2, surface.control_net.shape[1] + 1)
    np.testing.assert_allclose(refined.evaluate(u, v), surface.evaluate(u, v), atol=1e-13)
    assert refined.is_rational == rational


# -- sweeps ----------------------------------------------------------------------------------------------
def test_surface_of_revolution_keeps_each_profile_point_on_its_circle():
    profile = BSplineCurve(
        [[0.4, 0.0, 0.0], [0.9, 0.1, 0.3], [0.3, -0.2, 0.8], [0.5, 0.0, 1.2], [0.2, 0.3, 1.5]],
        clamped_knots(5, 3), 3,
    )
    axis = np.array([0.0, 0.6, 0.8])
    origin = np.array([0.1, -0.2, 0.0])
    surface = surface_of_revolution(profile, axis, origin)
    v = np.linspace(0, 1, 9)
    curve = profile.evaluate(v)
    for u in np.linspace(0, 1, 13):
        points = surface.evaluate(np.full_like(v, u), v)
        for p, c in ((points, curve),):
            height_p, height_c = (p - origin) @ axis, (c - origin) @ axis
            np.testing.assert_allclose(height_p, height_c, atol=1e-14)
            radius_p = np.linalg.norm((p - origin) - height_p[:, None] * axis, axis=1)
            radius_c = np.linalg.norm((c - origin) - height_c[:, None] * axis, axis=1)
            np.testing.assert_allclose(radius_p, radius_c, atol=1e-14)
    np.testing.assert_allclose(surface.evaluate(np.zeros_like(v), v), curve, atol=1e-14)  # u = 0 is the profile
    bezier_profile = BezierCurve([[1.0, 0.0, 0.0], [1.5, 0.0, 1.0], [1.0, 0.0, 2.0]])
    vase = surface_of_revolution(bezier_profile)
    np.testing.assert_allclose(vase.evaluate(0.25, 0.5), [0.0, 1.25, 1.0], atol=1e-14)  # a quarter turn about z


def test_extrude_is_the_curve_plus_a_multiple_of_the_vector():
    curve = BSplineCurve([[0, 0, 0], [1, 2, 0], [2, -1, 0.5], [3, 0, 0]], uniform_knots(4, 2), 2, [1.0, 2.0, 0.5, 1.0])
    vector = np.array([0.0, 0.5, 2.0])
    surface = extrude(curve, vector)
    lo, hi = curve.domain
    u = np.linspace(lo, hi, 11)
    for v in (0.0, 0.3, 1.0):
        np.testing.assert_allclose(surface.evaluate(u, np.full_like(u, v)), curve.evaluate(u) + v * vector, atol=1e-13)
    np.testing.assert_allclose(surface.derivative(0.4 * (lo + hi), 0.5, 0, 1), vector, atol=1e-13)


def test_ruled_surface_between_curves_of_different_kind_degree_and_domain():
    a = BezierCurve([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.0, 0.0]])
    b = BSplineCurve([[0, 0, 1], [0.5, -1, 1], [1, 0, 1.5], [1.5, 1, 1], [2, 0, 1]], [2, 2, 2, 2, 3, 4, 4, 4, 4], 3)
    surface = ruled(a, b)
    assert surface.degree == (3, 1)
    u = np.linspace(0, 1, 17)
    np.testing.assert_allclose(surface.evaluate(u, np.zeros_like(u)), a.evaluate(u), atol=1e-14)
    np.testing.assert_allclose(surface.evaluate(u, np.ones_like(u)), b.evaluate(2 + 2 * u), atol=1e-14)
    middle = 0.5 * (a.evaluate(u) + b.evaluate(2 + 2 * u))
    np.testing.assert_allclose(surface.evaluate(u, np.full_like(u, 0.5)), middle, atol=1e-14)
    periodic_like = BSplineCurve([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], uniform_knots(4, 2), 2)
    lifted = BSplineCurve(periodic_like.control_points + [0, 0, 1], clamped_knots(4, 2), 2)
    mixed = ruled(periodic_like, lifted)  # unclamped against clamped: both rebuilt on common knots
    lo, hi = periodic_like.domain
    np.testing.assert_allclose(mixed.evaluate(u, 0.0 * u), periodic_like.evaluate(lo + u * (hi - lo)), atol=1e-14)
    np.testing.assert_allclose(mixed.evaluate(u, 1.0 + 0.0 * u), lifted.evaluate(u), atol=1e-14)


# -- tessellation and demo models ---------------------------------------------------------------------------
def test_sphere_tessellation_is_closed_and_within_tolerance():
    center = np.array([0.0, 0.0, 1.0])
    sphere = nurbs_sphere(center, 2.0)
    tolerance = 1e-2
    mesh = sphere.tessellate(tolerance=tolerance)
    _, inverse = np.unique(mesh.positions, axis=0, return_inverse=True)
    triangles = inverse.reshape(-1)[mesh.triangles]
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    assert np.all(uses == 2)  # closed and manifold: poles and seam are crack-free
    np.testing.assert_allclose(np.linalg.norm(mesh.positions - center, axis=1), 2.0, atol=1e-14)
    corners = mesh.positions[mesh.triangles]
    for weights in ([1 / 3, 1 / 3, 1 / 3], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5], [0.6, 0.2, 0.2]):
        inside = np.einsum("k,tkc->tc", weights, corners)
        distance = 2.0 - np.linalg.norm(inside - center, axis=1)  # chord sag below the sphere
        assert distance.min() >= -1e-14 and distance.max() <= tolerance
    # uvs are the sphere's own parameters: evaluating them gives the vertices.
    np.testing.assert_allclose(sphere.evaluate(mesh.uvs[:, 0], mesh.uvs[:, 1]), mesh.positions, atol=1e-14)
    np.testing.assert_allclose(mesh.normals, (mesh.positions - center) / 2.0, atol=1e-12)


def test_uniform_counts_spread_over_the_spans():
    sphere = nurbs_sphere()
    mesh = sphere.tessellate(16, 8)  # 4 x 2 spans: 4 x 4 segments each
    assert mesh.vertex_count == 8 * 5 * 5


@pytest.mark.parametrize("name", sorted(DEMO_MODELS))
def test_demo_models_tessellate_cleanly(name):
    model = demo_model(name)
    mesh = model.tessellate(tolerance=5e-3)
    assert mesh.triangle_count > 100
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)
    lo, hi = model.bounding_box()
    assert np.all(mesh.positions >= lo - 1e-12) and np.all(mesh.positions <= hi + 1e-12)
    np.testing.assert_allclose(mesh.bounding_box()[0], lo, atol=5e-3)
    np.testing.assert_allclose(mesh.bounding_box()[1], hi, atol=5e-3)


def test_demo_wave_patches_join_smoothly_and_vase_is_open_only_at_the_rim():
    wave = demo_model("wave")
    assert isinstance(wave, PatchSet) and len(wave) == 16 and all(p.degree == (3, 3) for p in wave)
    report = wave.edge_continuity()
    assert len(report) == 24 and all(r.gap == 0.0 for r in report) and max(r.angle for r in report) < 1e-12
    vase = demo_model("vase")
    top = vase.evaluate(np.linspace(0, 1, 9), np.ones(9))
    np.testing.assert_allclose(top[:, 2], 1.8, atol=1e-14)
    np.testing.assert_allclose(np.hypot(top[:, 0], top[:, 1]), 0.45, atol=1e-14)
    np.testing.assert_allclose(vase.normal(0.3, 0.0), [0.0, 0.0, -1.0], atol=1e-14)  # the bottom pole faces down
    with pytest.raises(GeometryError, match="unknown demo model"):
        demo_model("teapot")


# -- bad input ------------------------------------------------------------------------------------------------
def test_bad_surfaces():
    net = np.zeros((4, 3, 3))
    ku, kv = clamped_knots(4, 2), clamped_knots(3, 1)
    with pytest.raises(GeometryError, match="knots_u: expected 7 knots"):
        BSplineSurface(net, ku[:-1], kv, 2, 1)
    with pytest.raises(GeometryError, match="knots_v: knots must be non-decreasing"):
        BSplineSurface(net, ku, [0, 0, 0.6, 0.4, 1], 2, 1)
    with pytest.raises(GeometryError, match="weights must be >= 0"):
        BSplineSurface(net, ku, kv, 2, 1, np.r_[np.ones(11), -1.0].reshape(4, 3))
    with pytest.raises(GeometryError, match="weights"):
        BSplineSurface(net, ku, kv, 2, 1, np.ones((3, 4)))
    with pytest.raises(GeometryError, match="control_net"):
        BSplineSurface([[[0, 0, 0]], [[0, 0]]], ku, kv, 2, 1)
    with pytest.raises(GeometryError, match="non-finite"):
        BSplineSurface(np.full((4, 3, 3), np.inf), ku, kv, 2, 1)
    with pytest.raises(GeometryError, match="degree_u"):
        BSplineSurface(net, ku, kv, 0, 1)
    with pytest.raises(GeometryError, match="at least 5 control points"):
        BSplineSurface(net, clamped_knots(5, 4)[:-1], kv, 4, 1)
    surface = BSplineSurface(np.random.default_rng(0).normal(size=(4, 3, 3)), ku, kv, 2, 1)
    with pytest.raises(DomainError, match="u"):
        surface.evaluate(1.2, 0.5)
    with pytest.raises(GeometryError, match="multiplicity"):
        surface.insert_knot_u(0.5, 3)


def test_bad_constructor_arguments():
    with pytest.raises(GeometryError, match="radius"):
        nurbs_sphere((0, 0, 0), -1.0)
    with pytest.raises(GeometryError, match="center"):
        nurbs_sphere((0, 0), 1.0)
    with pytest.raises(GeometryError, match="minor_radius"):
        nurbs_torus((0, 0, 0), 1.0, 1.0)
    with pytest.raises(GeometryError, match="axis"):
        nurbs_cylinder((0, 0, 0), 1.0, 1.0, (0, 0, 0))
    with pytest.raises(GeometryError, match="vector"):
        extrude(BezierCurve([[0, 0, 0], [1, 0, 0]]), (0, 0, 0))
    with pytest.raises(GeometryError, match="3D"):
        surface_of_revolution(BezierCurve([[1, 0], [1, 1]]))
    with pytest.raises(GeometryError, match="profile: expected a BezierCurve or BSplineCurve"):
        surface_of_revolution([[1, 0, 0], [1, 0, 1]])
    with pytest.raises(GeometryError, match="weights >= 0"):
        surface_of_revolution(BezierCurve([[1, 0, 0], [2, 0, 1], [1, 0, 2]], [1.0, -0.5, 1.0]))
    with pytest.raises(GeometryError, match="curve_b"):
        ruled(BezierCurve([[0, 0, 0], [1, 0, 0]]), "line")
