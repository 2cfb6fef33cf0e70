"""Quaternion, slerp and reflect against scipy's Rotation/Slerp and the lecture's derivations (quaternions as scalar + vector, reflections)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from curvepatch.geometry import DomainError, GeometryError, Quaternion, reflect, slerp

finite = st.floats(-10.0, 10.0, allow_nan=False)
components = st.tuples(finite, finite, finite, finite).filter(lambda c: math.hypot(*c) > 1e-3)
vectors = st.tuples(finite, finite, finite).filter(lambda v: math.hypot(*v) > 1e-3)
angles = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)


def scipy_rotation(q: Quaternion) -> Rotation:
    """scipy orders components scalar-last: (x, y, z, w)."""
    return Rotation.from_quat([q.x, q.y, q.z, q.w])


def same_rotation(a, b) -> bool:
    """Two (w, x, y, z) arrays are the same rotation iff equal up to sign (double cover)."""
    a, b = np.asarray(a), np.asarray(b)
    return min(np.abs(a - b).max(), np.abs(a + b).max()) < 1e-9


POINTS = np.random.default_rng(7).normal(size=(16, 3)) * 3.0


# -- algebra -----------------------------------------------------------------------------
def test_basis_multiplication_table():
    one, i, j, k = Quaternion(1), Quaternion(0, 1), Quaternion(0, 0, 1), Quaternion(0, 0, 0, 1)
    minus_one = Quaternion(-1)
    assert i * i == minus_one and j * j == minus_one and k * k == minus_one
    assert i * j == k and j * k == i and k * i == j
    assert j * i == -k and k * j == -i and i * k == -j
    assert one * i == i and i * one == i


@settings(max_examples=40, deadline=None)
@given(components, components)
def test_product_matches_seed_formula_and_norm_is_multiplicative(c1, c2):
    p, q = Quaternion(*c1), Quaternion(*c2)
    a1, v1, a2, v2 = p.w, p.vector, q.w, q.vector
    expected_scalar = a1 * a2 - v1 @ v2
    expected_vector = a1 * v2 + a2 * v1 + np.cross(v1, v2)
    product = p * q
    assert product.w == pytest.approx(expected_scalar, abs=1e-9)
    np.testing.assert_allclose(product.vector, expected_vector, atol=1e-9)
    assert (p * q).norm() == pytest.approx(p.norm() * q.norm(), rel=1e-12)
    np.testing.assert_allclose((p * q).conjugate().as_array(), (q.conjugate() * p.conjugate()).as_array(), atol=1e-9)


def test_scalar_multiplication_addition_and_inverse():
    q = Quaternion(1.0, -2.0, 0.5, 3.0)
    assert 2 * q == Quaternion(2.0, -4.0, 1.0, 6.0)
    assert q * 2.0 == 2 * q
    assert np.float64(2.0) * q == 2 * q
    assert q + q == 2 * q and (q - q) == Quaternion(0.0)
    np.testing.assert_allclose((q * q.inverse()).as_array(), [1, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose((q.inverse() * q).as_array(), [1, 0, 0, 0], atol=1e-15)
    assert q.normalized().norm() == pytest.approx(1.0, abs=1e-15)
    assert q.dot(q) == pytest.approx(q.norm() ** 2)
    # pure vectors: v v = -|v|^2, v^-1 = -v / |v|^2 (the lecture's notable properties of pure quaternions)
    v = Quaternion(0.0, 1.0, 2.0, 2.0)
    assert v * v == Quaternion(-9.0)
    np.testing.assert_allclose(v.inverse().as_array(), -v.as_array() / 9.0)


# -- rotation against scipy -------------------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(components, st.floats(0.01, 100.0))
def test_rotate_matches_scipy_and_sandwich_and_scaling_cancels(c, scale):
    q = Quaternion(*c)
    expected = scipy_rotation(q).apply(POINTS)
    np.testing.assert_allclose(q.rotate(POINTS), expected, atol=1e-9)
    np.testing.assert_allclose(q.rotate_sandwich(POINTS), expected, atol=1e-9)
    scaled = q * scale
    np.testing.assert_allclose(scaled.rotate(POINTS), expected, atol=1e-9)
    np.testing.assert_allclose(scaled.rotate_sandwich(POINTS), expected, atol=1e-9)
    np.testing.assert_allclose(q.to_matrix(), scipy_rotation(q).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(q.rotate(POINTS[0]), expected[0], atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(components)
def test_double_cover(c):
    q = Quaternion(*c)
    np.testing.assert_allclose((-q).rotate(POINTS), q.rotate(POINTS), atol=1e-9)
    np.testing.assert_allclose((-q).to_matrix(), q.to_matrix(), atol=1e-12)
    axis, angle = q.to_axis_angle()
    neg_axis, neg_angle = (-q).to_axis_angle()
    if angle > 1e-6:
        np.testing.assert_allclose(neg_axis, -axis, atol=1e-9)
        assert neg_angle == pytest.approx(2 * math.pi - angle, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(vectors, angles)
def test_axis_angle_matches_scipy_rotvec(axis, angle):
    unit = np.array(axis) / np.linalg.norm(axis)
    q = Quaternion.from_axis_angle(axis, angle)
    assert q.norm() == pytest.approx(1.0, abs=1e-15)
    oracle = Rotation.from_rotvec(unit * angle)
    np.testing.assert_allclose(q.rotate(POINTS), oracle.apply(POINTS), atol=1e-9)
    back_axis, back_angle = q.to_axis_angle()
    assert 0.0 <= back_angle <= 2 * math.pi
    np.testing.assert_allclose(Rotation.from_rotvec(back_axis * back_angle).apply(POINTS), oracle.apply(POINTS), atol=1e-8)


def test_identity_axis_angle_and_full_turn():
    axis, angle = Quaternion.identity().to_axis_angle()
    assert angle == 0.0 and np.linalg.norm(axis) == 1.0
    full_turn = Quaternion.from_axis_angle([0, 0, 1], 2 * math.pi)
    np.testing.assert_allclose(full_turn.as_array(), [-1, 0, 0, 0], atol=1e-15)  # -1: same pose, other sheet
    np.testing.assert_allclose(full_turn.rotate(POINTS), POINTS, atol=1e-12)


# -- matrices ------------------------------------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(components)
def test_matrix_round_trip_and_scipy_from_matrix(c):
    q = Quaternion(*c).normalized()
    m = q.to_matrix()
    back = Quaternion.from_matrix(m)
    assert back.w >= 0
    assert same_rotation(back.as_array(), q.as_array())
    x, y, z, w = Rotation.from_matrix(m).as_quat()
    assert same_rotation(back.as_array(), [w, x, y, z])


@pytest.mark.parametrize("axis", [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [1, -1e-9, 0]])
@pytest.mark.parametrize("angle", [math.pi, math.pi - 1e-9, 1e-12, 0.0, 3.0])
def test_from_matrix_every_shepperd_branch(axis, angle):
    # Near pi the trace is ~ -1 and the diagonal branches carry the result.
    q = Quaternion.from_axis_angle(axis, angle)
    m = Rotation.from_rotvec(np.array(axis) / np.linalg.norm(axis) * angle).as_matrix()
    back = Quaternion.from_matrix(m)
    assert same_rotation(back.as_array(), q.as_array())
    np.testing.assert_allclose(back.to_matrix(), m, atol=1e-12)


def test_from_matrix_rejects_non_rotations():
    with pytest.raises(GeometryError, match="m: not a rotation matrix"):
        Quaternion.from_matrix(np.diag([1.0, 1.0, -1.0]))  # a reflection
    with pytest.raises(GeometryError, match="m: not a rotation matrix"):
        Quaternion.from_matrix(2 * np.eye(3))
    with pytest.raises(GeometryError, match="m: expected a 3x3"):
        Quaternion.from_matrix(np.eye(4))
    with pytest.raises(GeometryError, match="m: non-finite"):
        Quaternion.from_matrix([[np.nan, 0, 0], [0, 1, 0], [0, 0, 1]])


# -- reflections (the lecture's derivation) --------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(vectors, vectors, st.floats(-3.0, 3.0))
def test_two_reflections_compose_into_the_rotation(axis, point, angle):
    omega = np.array(axis) / np.linalg.norm(axis)
    x = np.array(point)
    u = x - (omega @ x) * omega  # "right"
    v = np.cross(omega, x)  # "up"
    if np.linalg.norm(v) < 1e-3:  # x on the axis: the derivation's frame degenerates
        return
    f = v
    g = -math.sin(angle / 2) * u + math.cos(angle / 2) * v
    composed = reflect(g, reflect(f, x))
    expected = Rotation.from_rotvec(omega * angle).apply(x)
    np.testing.assert_allclose(composed, expected, atol=1e-9)
    # and g f is -L^2 (cos(theta/2) + omega sin(theta/2)), as derived in the lecture on reflections
    L2 = float(u @ u)
    gf = Quaternion.from_scalar_vector(0, g) * Quaternion.from_scalar_vector(0, f)
    expected_q = Quaternion.from_axis_angle(omega, angle) * (-L2)
    np.testing.assert_allclose(gf.as_array(), expected_q.as_array(), atol=1e-9 * max(1.0, L2))


@settings(max_examples=30, deadline=None)
@given(vectors)
def test_reflect_properties(normal):
    f = np.array(normal)
    householder = POINTS - 2 * np.outer(POINTS @ f, f) / (f @ f)
    np.testing.assert_allclose(reflect(f, POINTS), householder, atol=1e-9)
    np.testing.assert_allclose(reflect(f, f), -f, atol=1e-9)
    in_plane = np.cross(f, [0.3, -0.7, 0.2])
    np.testing.assert_allclose(reflect(f, in_plane), in_plane, atol=1e-9)
    np.testing.assert_allclose(reflect(Quaternion(0.0, *f), POINTS), householder, atol=1e-9)
    np.testing.assert_allclose(reflect(f, reflect(f, POINTS)), POINTS, atol=1e-9)


# -- slerp ------------------------------------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(components, components)
def test_slerp_matches_scipy(c0, c1):
    q0, q1 = Quaternion(*c0), Quaternion(*c1)
    t = np.linspace(0.0, 1.0, 9)
    ours = slerp(q0, q1, t)
    assert ours.shape == (9, 4)
    key = Rotation.from_quat(np.array([[q.x, q.y, q.z, q.w] for q in (q0, q1)]))
    oracle = Slerp([0.0, 1.0], key)(t)
    np.testing.assert_allclose(
        Rotation.from_quat(ours[:, [1, 2, 3, 0]]).as_matrix(), oracle.as_matrix(), atol=1e-9
    )
    # endpoints (up to the shortest-arc sign flip of q1)
    assert same_rotation(ours[0], q0.normalized().as_array())
    assert same_rotation(ours[-1], q1.normalized().as_array())
    np.testing.assert_allclose(np.linalg.norm(ours, axis=1), 1.0, atol=1e-14)


def test_slerp_constant_angular_speed_and_shortest_arc():
    q0 = Quaternion.from_axis_angle([1, 2, 0.5], 0.3)
    q1 = Quaternion.from_axis_angle([-1, 0.4, 2], 2.5)
    t = np.linspace(0.0, 1.0, 41)
    path = slerp(q0, q1, t)
    steps = [
        Rotation.from_quat(path[k, [1, 2, 3, 0]]).inv() * Rotation.from_quat(path[k + 1, [1, 2, 3, 0]])
        for k in range(40)
    ]
    step_angles = np.array([s.magnitude() for s in steps])
    np.testing.assert_allclose(step_angles, step_angles.mean(), rtol=1e-9)
    total = (scipy_rotation(q0).inv() * scipy_rotation(q1)).magnitude()  # <= pi: the short way
    assert step_angles.sum() == pytest.approx(total, rel=1e-9)
    np.testing.assert_allclose(slerp(q0, -q1, t), path, atol=1e-12)


def test_slerp_normalizes_inputs():
    q0 = Quaternion.from_axis_angle([0, 0, 1], 0.0)
    q1 = Quaternion.from_axis_angle([0, 0, 1], 2.0)
    t = np.linspace(0, 1, 5)
    np.testing.assert_allclose(slerp(q0 * 10.0, q1 * 0.1, t), slerp(q0, q1, t), atol=1e-14)
    # the rotation angle about z advances linearly: 2 * t radians
    expected = np.stack([np.cos(t), 0 * t, 0 * t, np.sin(t)], axis=1)
    np.testing.assert_allclose(slerp(q0 * 10.0, q1 * 0.1, t), expected, atol=1e-14)


@pytest.mark.parametrize("gap", [0.0, 1e-15, 1e-9, 1e-6])
def test_slerp_stable_for_nearly_equal_inputs(gap):
    q0 = Quaternion.from_axis_angle([1, 1, 0], 0.7)
    q1 = Quaternion.from_axis_angle([1, 1, 0], 0.7 + gap)
    t = np.linspace(0, 1, 7)
    path = slerp(q0, q1, t)
    assert np.all(np.isfinite(path))
    expected = np.array([Quaternion.from_axis_angle([1, 1, 0], 0.7 + gap * s).as_array() for s in t])
    np.testing.assert_allclose(path, expected, atol=1e-14)


def test_slerp_scalar_and_array_inputs_and_domain():
    q0, q1 = [1, 0, 0, 0], [0, 0, 1, 0]
    mid = slerp(q0, q1, 0.5)
    assert isinstance(mid, Quaternion)
    np.testing.assert_allclose(mid.as_array(), [math.sqrt(0.5), 0, math.sqrt(0.5), 0], atol=1e-15)
    assert slerp(q0, q1, np.zeros((2, 3))).shape == (2, 3, 4)
    with pytest.raises(DomainError, match=r"t: .*1\.5.* is outside the domain"):
        slerp(q0, q1, 1.5)


# -- constructors for cameras and arcballs ----------------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(vectors, vectors)
def test_from_two_vectors_is_the_shortest_rotation(a, b):
    a, b = np.array(a), np.array(b)
    q = Quaternion.from_two_vectors(a, b)
    ua, ub = a / np.linalg.norm(a), b / np.linalg.norm(b)
    np.testing.assert_allclose(q.rotate(ua), ub, atol=1e-7)
    _, angle = q.to_axis_angle()
    assert angle == pytest.approx(math.acos(np.clip(ua @ ub, -1, 1)), abs=1e-6)


def test_from_two_vectors_antiparallel_and_equal():
    a = np.array([0.0, 2.0, 0.0])
    q = Quaternion.from_two_vectors(a, -a)
    np.testing.assert_allclose(q.rotate(a), -a, atol=1e-12)
    assert q.to_axis_angle()[1] == pytest.approx(math.pi)
    np.testing.assert_allclose(Quaternion.from_two_vectors(a, 3 * a).as_array(), [1, 0, 0, 0], atol=1e-15)


def test_look_at_maps_camera_axes():
    forward, up = np.array([1.0, -2.0, 0.5]), np.array([0.0, 1.0, 0.0])
    q = Quaternion.look_at(forward, up)
    f = forward / np.linalg.norm(forward)
    np.testing.assert_allclose(q.rotate([0, 0, -1]), f, atol=1e-12)
    camera_up = q.rotate([0, 1, 0])
    assert abs(camera_up @ f) < 1e-12 and camera_up @ up > 0
    np.testing.assert_allclose(q.rotate([1, 0, 0]), np.cross(f, camera_up), atol=1e-12)
    with pytest.raises(GeometryError, match="up: is parallel to forward"):
        Quaternion.look_at([0, 3, 0], [0, 1, 0])


# -- bad input ------------------------------------------------------------------------------------------------
def test_bad_input_names_the_argument():
    zero = Quaternion(0.0)
    with pytest.raises(GeometryError, match="quaternion: is zero.*inverse"):
        zero.inverse()
    with pytest.raises(GeometryError, match="quaternion: is zero.*normalized"):
        zero.normalized()
    with pytest.raises(GeometryError, match="quaternion: is zero"):
        zero.rotate([1, 0, 0])
    with pytest.raises(GeometryError, match="axis: has zero length"):
        Quaternion.from_axis_angle([0, 0, 0], 1.0)
    with pytest.raises(GeometryError, match="q1: is the zero quaternion"):
        slerp([1, 0, 0, 0], zero, 0.5)
    with pytest.raises(GeometryError, match="f: has zero length"):
        reflect([0, 0, 0], POINTS)
    with pytest.raises(GeometryError, match="f: must be a pure vector"):
        reflect(Quaternion(1, 1, 0, 0), POINTS)
    with pytest.raises(GeometryError, match="v: expected 3D vector"):
        Quaternion(1).rotate(np.zeros((4, 2)))
    with pytest.raises(GeometryError, match="x: expected a finite number"):
        Quaternion(1, float("nan"))
    with pytest.raises(GeometryError, match="w: expected a real number"):
        Quaternion("1")
    with pytest.raises(GeometryError, match="a: has zero length"):
        Quaternion.from_two_vectors([0, 0, 0], [1, 0, 0])
    with pytest.raises(GeometryError, match="components: expected shape"):
        Quaternion.from_array([1, 2, 3])
