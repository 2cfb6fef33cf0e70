"""BezierPatch: exact double sums, the separable grid, derivatives, limit normals, subdivision, bounds, bad input."""

from __future__ import annotations

from fractions import Fraction
from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from curvepatch.geometry import BezierCurve, BezierPatch, DomainError, GeometryError


# -- independent references ---------------------------------------------------------------------
def exact_point(net, u, v, weights=None) -> list[Fraction]:
    """``sum_i sum_j b_i(u) b_j(v) w_ij P_ij / sum w b b`` in exact rational arithmetic (definition)."""
    m, n = len(net) - 1, len(net[0]) - 1
    u, v = Fraction(float(u)), Fraction(float(v))

    def b(k: int, i: int, t: Fraction) -> Fraction:
        return comb(k, i) * t**i * (1 - t) ** (k - i)

    numerator = [Fraction(0)] * len(net[0][0])
    denominator = Fraction(0)
    for i in range(m + 1):
        for j in range(n + 1):
            w = Fraction(1) if weights is None else Fraction(float(weights[i][j]))
            basis = b(m, i, u) * b(n, j, v) * w
            denominator += basis
            for c, x in enumerate(net[i][j]):
                numerator[c] += basis * Fraction(float(x))
    return [x / denominator for x in numerator]


def random_patch(rng, m, n, d=3, rational=False) -> BezierPatch:
    net = rng.uniform(-1.0, 1.0, (m + 1, n + 1, d))
    return BezierPatch(net, rng.uniform(0.3, 2.5, (m + 1, n + 1)) if rational else None)


@st.composite
def patches(draw, max_degree=5, rational=None):
    m = draw(st.integers(0, max_degree))
    n = draw(st.integers(0, max_degree))
    is_rational = draw(st.booleans()) if rational is None else rational
    seed = draw(st.integers(0, 2**31))
    return random_patch(np.random.default_rng(seed), m, n, draw(st.integers(1, 4)), is_rational)


unit = st.floats(0.0, 1.0, allow_nan=False)


def teapot_lid_patch() -> BezierPatch:
    """The Utah teapot's lid-knob patch 21 (its u = 0 edge collapses to the apex (0, 0, 3.15))."""
    rows = [
        [[0.0, 0.0, 3.15]] * 4,
        [[0.8, 0.0, 3.15], [0.8, -0.45, 3.15], [0.45, -0.8, 3.15], [0.0, -0.8, 3.15]],
        [[0.0, 0.0, 2.85]] * 4,
        [[0.2, 0.0, 2.7], [0.2, -0.112, 2.7], [0.112, -0.2, 2.7], [0.0, -0.2, 2.7]],
    ]
    return BezierPatch(rows)


# -- evaluation -----------------------------------------------------------------------------------
@pytest.mark.parametrize("degrees", [(3, 3), (1, 4), (5, 2), (0, 3), (7, 6)])
@pytest.mark.parametrize("rational", [False, True])
def test_evaluate_matches_the_exact_double_sum(degrees, rational):
    rng = np.random.default_rng(sum(degrees) + rational)
    patch = random_patch(rng, *degrees, rational=rational)
    u = np.array([0.0, 0.125, 1 / 3, 0.5, 0.9, 1.0])
    v = np.array([1.0, 0.75, 0.2, 0.5, 0.01, 0.0])
    values = patch.evaluate(u, v)
    weights = None if patch.weights is None else patch.weights.tolist()
    for k in range(u.size):
        expected = [float(x) for x in exact_point(patch.control_net.tolist(), u[k], v[k], weights)]
        np.testing.assert_allclose(values[k], expected, rtol=0, atol=1e-14)


def test_seed_bicubic_formula_and_corner_interpolation():
    rng = np.random.default_rng(1)
    patch = random_patch(rng, 3, 3)
    net = patch.control_net
    s, t = 0.3, 0.8
    b = lambda x: np.array([(1 - x) ** 3, 3 * x * (1 - x) ** 2, 3 * x**2 * (1 - x), x**3])  # the cubic Bernstein basis written out
    expected = sum(b(s)[i] * b(t)[j] * net[i, j] for i in range(4) for j in range(4))
    np.testing.assert_allclose(patch(s, t), expected, atol=1e-15)
    for u, v, corner in ((0, 0, net[0, 0]), (0, 1, net[0, 3]), (1, 0, net[3, 0]), (1, 1, net[3, 3])):
        np.testing.assert_array_equal(patch.evaluate(u, v), corner)


@settings(max_examples=40, deadline=None)
@given(patches(), st.integers(2, 9), st.integers(2, 9))
def test_grid_equals_evaluate(patch, nu, nv):
    grid = patch.grid(nu, nv)
    uu, vv = np.meshgrid(np.linspace(0, 1, nu), np.linspace(0, 1, nv), indexing="ij")
    assert grid.shape == (nu, nv, patch.dimension)
    np.testing.assert_allclose(grid, patch.evaluate(uu, vv), rtol=0, atol=1e-13)


def test_grid_accepts_parameter_arrays_and_broadcasting_shapes():
    patch = random_patch(np.random.default_rng(2), 3, 2, rational=True)
    us, vs = np.array([0.0, 0.2, 0.7]), np.array([0.5, 1.0])
    np.testing.assert_allclose(patch.grid(us, vs), patch.evaluate(us[:, None], vs[None, :]), atol=1e-14)
    assert patch.evaluate(0.5, 0.5).shape == (3,)
    assert patch.evaluate(np.zeros((2, 5)), 0.3).shape == (2, 5, 3)
    points, normals = patch.grid_with_normals(us, vs)
    np.testing.assert_allclose(points, patch.grid(us, vs), atol=1e-15)
    np.testing.assert_allclose(normals, patch.normal(us[:, None], vs[None, :]), atol=1e-12)


# -- derivatives -------------------------------------------------------------------------------------
@pytest.mark.parametrize("rational", [False, True])
def test_partial_derivatives_match_finite_differences(rational):
    rng = np.random.default_rng(5 + rational)
    patch = random_patch(rng, 3, 4, rational=rational)
    u = rng.uniform(0.1, 0.9, 20)
    v = rng.uniform(0.1, 0.9, 20)
    h = 1e-5
    # Each order against the central difference of the order below it (all exact derivatives).
    for du, dv in [(1, 0), (0, 1), (1, 1), (2, 0), (0, 2), (2, 1), (1, 2), (3, 0), (2, 2)]:
        if du:
            lower = lambda a, b: patch.derivative(a, b, du - 1, dv)
            fd = (lower(u + h, v) - lower(u - h, v)) / (2 * h)
        else:
            lower = lambda a, b: patch.derivative(a, b, du, dv - 1)
            fd = (lower(u, v + h) - lower(u, v - h)) / (2 * h)
        exact = patch.derivative(u, v, du, dv)
        scale = max(1.0, np.abs(exact).max())
        np.testing.assert_allclose(exact, fd, rtol=0, atol=2e-6 * scale, err_msg=f"du={du}, dv={dv}")


def test_derivative_orders_above_the_degree_vanish():
    patch = random_patch(np.random.default_rng(3), 2, 1)
    np.testing.assert_array_equal(patch.derivative(0.3, 0.6, 3, 0), np.zeros(3))
    np.testing.assert_array_equal(patch.derivative(0.3, 0.6, 0, 2), np.zeros(3))
    # Bilinear in v of degree 1: d/dv is the constant difference of the rows, blended in u.
    np.testing.assert_allclose(patch.derivative(0.0, 0.4, 0, 1), patch.control_net[0, 1] - patch.control_net[0, 0])


# -- normals ---------------------------------------------------------------------------------------------
def test_normal_is_the_unit_cross_product_at_regular_points():
    patch = random_patch(np.random.default_rng(9), 3, 3, rational=True)
    u, v = np.meshgrid(np.linspace(0.05, 0.95, 7), np.linspace(0.05, 0.95, 7))
    cross = np.cross(patch.derivative(u, v, 1, 0), patch.derivative(u, v, 0, 1))
    np.testing.assert_allclose(patch.normal(u, v), cross / np.linalg.norm(cross, axis=-1, keepdims=True), atol=1e-13)


def test_teapot_lid_apex_has_the_limit_normal():
    patch = teapot_lid_patch()
    v = np.linspace(0.0, 1.0, 9)
    apex = patch.normal(np.zeros_like(v), v)
    assert np.all(np.isfinite(apex))
    np.testing.assert_allclose(np.linalg.norm(apex, axis=-1), 1.0, atol=1e-15)
    # The lid top is flat (all of rows 0 and 1 at z = 3.15): the tangent plane is horizontal.
    np.testing.assert_allclose(np.abs(apex[:, 2]), 1.0, atol=1e-14)
    # ... and the limit of the normals of nearby regular points, converging linearly.
    gaps = [np.abs(patch.normal(np.full_like(v, delta), v) - apex).max() for delta in (1e-3, 1e-5, 1e-7)]
    assert gaps[0] < 1e-2 and gaps[1] < 1e-4 and gaps[2] < 1e-6
    assert gaps[2] < gaps[1] < gaps[0]


def test_cone_apex_limit_normal_depends_on_the_approach_line():
    # A bilinear-in-v cone: u = 0 collapses to the apex, generators run to a circle-ish base.
    angles = np.linspace(0.0, np.pi / 2, 4)
    base = np.stack([np.cos(angles), np.sin(angles), np.zeros(4)], axis=1)
    apex = np.array([0.0, 0.0, 1.0])
    net = np.stack([np.tile(apex, (4, 1)), 0.5 * (apex + base), base], axis=0)  # (3, 4, 3): straight generators
    patch = BezierPatch(net)
    v = np.linspace(0.0, 1.0, 7)
    limit = patch.normal(np.zeros_like(v), v)
    nearby = patch.normal(np.full_like(v, 1e-8), v)
    np.testing.assert_allclose(limit, nearby, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(limit, axis=-1), 1.0, atol=1e-15)
    assert np.ptp(limit[:, 0]) > 0.1  # different generators, different limit normals
    # Along a straight generator the cone normal is constant: the limit equals the mid-generator normal.
    np.testing.assert_allclose(limit, patch.normal(np.full_like(v, 0.5), v), atol=1e-12)


def test_collapsed_corner_rational_pole_gives_unit_normals():
    # A rational quarter-disc patch whose v = 0 edge is the centre point.
    s = np.sqrt(0.5)
    rim = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    net = np.stack([np.zeros((3, 3)), 0.5 * rim, rim], axis=1)  # (3 along the arc, 3 radial, 3)
    weights = np.array([[1.0] * 3, [s] * 3, [1.0] * 3])
    patch = BezierPatch(net, weights)
    u = np.linspace(0.0, 1.0, 11)
    normals = patch.normal(u, np.zeros_like(u))
    np.testing.assert_allclose(np.abs(normals), np.tile([0.0, 0.0, 1.0], (11, 1)), atol=1e-14)


def test_normal_of_a_degenerate_patch_is_an_error():
    line = np.stack([np.linspace(0, 1, 4)] * 3, axis=-1)
    patch = BezierPatch(np.stack([line, line * 2.0], axis=1))  # every control point on one line
    with pytest.raises(GeometryError, match="no tangent plane"):
        patch.normal(0.5, 0.5)
    with pytest.raises(GeometryError, match="3D"):
        random_patch(np.random.default_rng(0), 2, 2, d=2).normal(0.5, 0.5)


# -- subdivision, isocurves, elevation ---------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(patches(), st.floats(0.05, 0.95), unit, unit)
def test_split_pieces_reproduce_the_parent(patch, t, s, r):
    low_u, high_u = patch.split_u(t)
    np.testing.assert_allclose(low_u(s, r), patch(t * s, r), atol=1e-12)
    np.testing.assert_allclose(high_u(s, r), patch(t + (1 - t) * s, r), atol=1e-12)
    low_v, high_v = patch.split_v(t)
    np.testing.assert_allclose(low_v(s, r), patch(s, t * r), atol=1e-12)
    np.testing.assert_allclose(high_v(s, r), patch(s, t + (1 - t) * r), atol=1e-12)
    assert low_u.degree == patch.degree and high_v.is_rational == patch.is_rational


@settings(max_examples=30, deadline=None)
@given(
    patches(max_degree=4), st.floats(0.0, 0.45), st.floats(0.55, 1.0), st.floats(0.0, 0.45), st.floats(0.55, 1.0), unit, unit
)
def test_subpatch_reproduces_its_rectangle(patch, u0, u1, v0, v1, s, r):
    piece = patch.subpatch(u0, u1, v0, v1)
    np.testing.assert_allclose(piece(s, r), patch(u0 + s * (u1 - u0), v0 + r * (v1 - v0)), atol=1e-11)


@settings(max_examples=30, deadline=None)
@given(patches(), unit, unit)
def test_isocurves_are_the_patch_restricted(patch, fixed, t):
    along_v = patch.isocurve(u=fixed)
    along_u = patch.isocurve(v=fixed)
    assert isinstance(along_v, BezierCurve) and along_v.degree == patch.degree[1]
    np.testing.assert_allclose(along_v.evaluate(t), patch(fixed, t), atol=1e-12)
    np.testing.assert_allclose(along_u.evaluate(t), patch(t, fixed), atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(patches(max_degree=4), st.integers(0, 3), st.integers(0, 3), unit, unit)
def test_elevation_keeps_the_surface(patch, du, dv, s, r):
    higher = patch.elevate(du, dv)
    assert higher.degree == (patch.degree[0] + du, patch.degree[1] + dv)
    np.testing.assert_allclose(higher(s, r), patch(s, r), atol=1e-12)


def test_transposed_swaps_the_parameters_and_flips_the_normal():
    patch = random_patch(np.random.default_rng(12), 3, 2, rational=True)
    swapped = patch.transposed()
    assert swapped.degree == (2, 3)
    u, v = np.array([0.1, 0.5, 0.9]), np.array([0.3, 0.7, 0.2])
    np.testing.assert_allclose(swapped(v, u), patch(u, v), atol=1e-14)
    np.testing.assert_allclose(swapped.normal(v, u), -patch.normal(u, v), atol=1e-12)


def test_homogeneous_round_trip():
    patch = random_patch(np.random.default_rng(4), 2, 3, rational=True)
    again = BezierPatch.from_homogeneous(patch.homogeneous())
    np.testing.assert_allclose(again.control_net, patch.control_net, atol=1e-15)
    np.testing.assert_allclose(again.weights, patch.weights)
    assert not BezierPatch.from_homogeneous(random_patch(np.random.default_rng(4), 2, 2).homogeneous()).is_rational


def test_patch_copies_the_callers_arrays():
    net = np.random.default_rng(3).uniform(-1.0, 1.0, (3, 2, 3))
    weights = np.full((3, 2), 2.0)
    patch = BezierPatch(net, weights)
    assert net.flags.writeable and weights.flags.writeable  # the caller's arrays are left alone
    net[0, 0] = 7.0
    weights[0, 0] = 5.0
    assert patch.control_net[0, 0, 0] != 7.0 and patch.weights[0, 0] == 2.0
    assert not patch.control_net.flags.writeable and not patch.weights.flags.writeable


# -- bounding box ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("rational", [False, True])
def test_bounding_box_is_tight_against_an_optimizer(rational):
    rng = np.random.default_rng(11 + rational)
    patch = random_patch(rng, 3, 3, rational=rational)
    lo, hi = patch.bounding_box()
    grid = patch.grid(201, 201)
    for k in range(3):
        for sign, bound in ((1.0, hi[k]), (-1.0, -lo[k])):
            values = sign * grid[..., k]
            i, j = np.unravel_index(np.argmax(values), values.shape)
            start = np.array([i / 200, j / 200])
            result = minimize(
                lambda x: -sign * patch.evaluate(x[0], x[1])[k], start, bounds=[(0, 1), (0, 1)],
                method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-12},
            )
            best = max(-result.fun, values.max())
            assert bound >= best - 1e-12  # contains the surface
            assert bound - best <= 1e-8  # and is tight


def test_bounding_box_of_the_teapot_lid_and_a_point_patch():
    lo, hi = teapot_lid_patch().bounding_box()
    np.testing.assert_allclose(hi[2], 3.15, atol=1e-12)  # the apex
    assert lo[2] == pytest.approx(2.7, abs=1e-9)  # the knob's neck edge
    point = BezierPatch(np.ones((2, 3, 3)))
    lo, hi = point.bounding_box()
    np.testing.assert_array_equal(lo, np.ones(3))
    np.testing.assert_array_equal(hi, np.ones(3))


# -- tessellation of one patch --------------------------------------------------------------------------------
def test_single_patch_tessellation_layout():
    x = np.linspace(0.0, 1.0, 4)
    xx, yy = np.meshgrid(x, x, indexing="ij")
    heights = np.random.default_rng(6).uniform(-0.2, 0.2, (4, 4))
    patch = BezierPatch(np.stack([xx, yy, heights], axis=-1))  # a gentle height field: no folds
    mesh = patch.tessellate(4, 6)
    assert mesh.vertex_count == 5 * 7 and mesh.triangle_count == 2 * 4 * 6
    np.testing.assert_allclose(mesh.positions, patch.grid(5, 7).reshape(-1, 3), atol=1e-15)
    np.testing.assert_allclose(mesh.uvs[8], [1 / 4, 1 / 6])
    # Winding agrees with the normals.
    face = mesh.face_normals()
    vertex = mesh.normals[mesh.triangles].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", face, vertex) > 0)


# -- bad input -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "net, weights, match",
    [
        ([[[0, 0, 0], [1, 0, 0]], [[0, 1, 0]]], None, "control_net"),  # ragged
        (np.zeros((4, 3)), None, r"\(m \+ 1, n \+ 1, d\)"),  # wrong rank
        (np.zeros((0, 3, 3)), None, "at least one"),  # empty
        (np.zeros((2, 2, 0)), None, "at least one"),
        (np.array([[[0, 0, np.nan]] * 2] * 2), None, "non-finite"),
        (np.array([[[0, 0, np.inf]] * 2] * 2), None, "non-finite"),
        (np.zeros((2, 2, 3)), np.ones((2, 3)), "weights"),
        (np.zeros((2, 2, 3)), [[1, 1], [1, 0]], "> 0"),
        (np.zeros((2, 2, 3)), [[1, 1], [1, -2]], "> 0"),
        (np.zeros((2, 2, 3)), [[1, 1], [1, np.nan]], "non-finite"),
        ([[["a", 0, 0]] * 2] * 2, None, "control_net"),
    ],
)
def test_bad_control_nets_and_weights(net, weights, match):
    with pytest.raises(GeometryError, match=match):
        BezierPatch(net, weights)


def test_bad_parameters():
    patch = random_patch(np.random.default_rng(0), 2, 2)
    with pytest.raises(DomainError, match="u"):
        patch.evaluate(1.5, 0.5)
    with pytest.raises(DomainError, match="v"):
        patch.derivative(0.5, -0.1)
    with pytest.raises(GeometryError, match="broadcast"):
        patch.evaluate(np.zeros(3), np.zeros(4))
    with pytest.raises(GeometryError, match="non-finite"):
        patch.normal(np.nan, 0.2)
    with pytest.raises(DomainError, match="strictly inside"):
        patch.split_u(0.0)
    with pytest.raises(DomainError, match="u0 < u1"):
        patch.subpatch(0.6, 0.4, 0.0, 1.0)
    with pytest.raises(GeometryError, match="exactly one"):
        patch.isocurve()
    with pytest.raises(GeometryError, match="exactly one"):
        patch.isocurve(u=0.1, v=0.2)
    with pytest.raises(GeometryError, match="nu"):
        patch.grid(1, 4)
    with pytest.raises(GeometryError, match="du"):
        patch.derivative(0.5, 0.5, -1, 0)
    with pytest.raises(GeometryError, match="either"):
        patch.tessellate()
    # Round-off just outside the domain is clamped, not an error.
    np.testing.assert_array_equal(patch.evaluate(1.0 + 1e-14, 0.0), patch.control_net[-1, 0])
