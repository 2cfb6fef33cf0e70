"""The viewer's camera maths (renderer.viewer.arcball), without a window: scipy rotations and Camera.project as oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from curvepatch.geometry import Quaternion
from curvepatch.renderer.viewer.arcball import (Orbit, cursor_ray, drag_axis_angle, drag_rotation, interpolate, ray_plane, smoothstep,
                              sphere_point)
from curvepatch.renderer.scene.camera import Camera

W, H = 800, 600


def unit_vectors():
    return st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 3).filter(
        lambda v: math.hypot(*v) > 0.1).map(lambda v: np.array(v) / math.hypot(*v))


def as_scipy(q: Quaternion) -> Rotation:
    return Rotation.from_quat([q.x, q.y, q.z, q.w])


def same_rotation(a: Quaternion, b: Quaternion, tol: float = 1e-9) -> bool:
    x, y = a.normalized().as_array(), b.normalized().as_array()
    return min(np.abs(x - y).max(), np.abs(x + y).max()) < tol


def perspective_orbit() -> Orbit:
    camera = Camera.look_at((3.0, 2.0, 5.0), (0.5, -0.25, 0.0), (0.0, 1.0, 0.0), fov_deg=35.0, near=0.5, far=50.0)
    return Orbit.from_camera(camera)


def orthographic_orbit() -> Orbit:
    camera = Camera.look_at((1.0, 2.0, 10.0), (1.0, 2.0, 0.0), (0.0, 1.0, 0.0), projection="orthographic",
                            height=4.0, near=1.0, far=20.0)
    return Orbit.from_camera(camera)


# -- the sphere --------------------------------------------------------------------------------
def test_sphere_point_centre_rim_and_orientation():
    np.testing.assert_allclose(sphere_point(W / 2, H / 2, W, H), [0.0, 0.0, 1.0])
    radius = min(W, H) / 2
    np.testing.assert_allclose(sphere_point(W / 2 + radius, H / 2, W, H), [1.0, 0.0, 0.0], atol=1e-12)
    # Window y grows downward: a point above the centre has a positive camera y.
    above = sphere_point(W / 2, H / 2 - radius / 2, W, H)
    np.testing.assert_allclose(above, [0.0, 0.5, math.sqrt(0.75)], atol=1e-12)
    # Outside the disc: on the rim (z = 0), in the cursor's direction.
    outside = sphere_point(W / 2 + 3 * radius, H / 2 + 4 * radius, W, H)
    np.testing.assert_allclose(outside, [0.6, -0.8, 0.0], atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.floats(0, W), st.floats(0, H))
def test_sphere_points_are_unit_vectors_facing_the_viewer(x, y):
    p = sphere_point(x, y, W, H)
    assert np.linalg.norm(p) == pytest.approx(1.0, abs=1e-12)
    assert p[2] >= 0.0


# -- drag -> axis and angle -> quaternion ------------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(unit_vectors(), unit_vectors())
def test_drag_rotation_takes_a_to_b_about_their_normal(a, b):
    if abs(a @ b) > 1.0 - 1e-6:
        return
    axis, angle = drag_axis_angle(a, b)
    assert abs(axis @ a) < 1e-12 and abs(axis @ b) < 1e-12
    assert angle == pytest.approx(math.acos(np.clip(a @ b, -1, 1)), abs=1e-9)
    q = drag_rotation(a, b)
    np.testing.assert_allclose(as_scipy(q).apply(a), b, atol=1e-12)
    expected = Rotation.from_rotvec(axis * angle)
    assert same_rotation(q, Quaternion(expected.as_quat()[3], *expected.as_quat()[:3]))
    # The arcball quaternion: cos(theta/2) + w sin(theta/2).
    assert q.w == pytest.approx(math.cos(angle / 2), abs=1e-12)
    np.testing.assert_allclose(q.vector, axis * math.sin(angle / 2), atol=1e-12)


def test_degenerate_drags():
    a = np.array([0.0, 0.0, 1.0])
    assert same_rotation(drag_rotation(a, a), Quaternion.identity())
    half_turn = drag_rotation(a, -a)
    np.testing.assert_allclose(as_scipy(half_turn).apply(a), -a, atol=1e-12)


def test_rotated_turns_the_camera_opposite_to_the_scene_about_the_target():
    orbit = perspective_orbit()
    drag = Quaternion.from_axis_angle((0.3, 1.0, -0.2), 0.7)
    turned = orbit.rotated(drag)
    O = orbit.rotation()
    R = as_scipy(drag).as_matrix()
    np.testing.assert_allclose(turned.rotation(), O @ R.T, atol=1e-12)
    np.testing.assert_allclose(turned.target, orbit.target)
    assert np.linalg.norm(turned.eye - turned.target) == pytest.approx(orbit.distance, rel=1e-12)
    # A world point fixed to the scene, seen from the new camera, sits where the scene rotation puts it.
    world = np.array([1.0, 0.5, -0.75])
    before = orbit.camera().view_matrix() @ np.append(world, 1.0)
    after = turned.camera().view_matrix() @ np.append(world, 1.0)
    target_camera = orbit.camera().view_matrix() @ np.append(orbit.target, 1.0)
    np.testing.assert_allclose(after[:3] - target_camera[:3], R @ (before[:3] - target_camera[:3]), atol=1e-12)


def test_composition_never_drifts():
    """10,000 drags and turntable steps keep a unit quaternion and an orthonormal matrix; a full turn in
    720 steps returns to the start."""
    rng = np.random.default_rng(3)
    orbit = perspective_orbit()
    for axis, angle in zip(rng.normal(size=(10000, 3)), rng.normal(scale=0.05, size=10000)):
        orbit = orbit.rotated(Quaternion.from_axis_angle(axis, angle))
    assert orbit.orientation.norm() == pytest.approx(1.0, abs=1e-14)
    R = orbit.rotation()
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
    start = orbit
    for _ in range(720):
        orbit = orbit.turned((0.0, 1.0, 0.0), 2 * math.pi / 720)
    np.testing.assert_allclose(orbit.rotation(), start.rotation(), atol=1e-11)
    np.testing.assert_allclose(orbit.eye, start.eye, atol=1e-10)


# -- pan, zoom, rays ------------------------------------------------------------------------------------
@pytest.mark.parametrize("make", [perspective_orbit, orthographic_orbit])
def test_pan_moves_the_target_with_the_cursor(make):
    orbit = make()
    target_pixel = orbit.camera().project(orbit.target[None], W, H)[0, :2]
    np.testing.assert_allclose(target_pixel, [W / 2, H / 2], atol=1e-9)
    panned = orbit.panned(37.0, -21.0, H)
    moved = panned.camera().project(orbit.target[None], W, H)[0, :2]
    np.testing.assert_allclose(moved, [W / 2 + 37.0, H / 2 - 21.0], atol=1e-9)
    np.testing.assert_allclose(panned.rotation(), orbit.rotation())
    assert panned.distance == orbit.distance


@pytest.mark.parametrize("make", [perspective_orbit, orthographic_orbit])
@pytest.mark.parametrize("factor", [0.85, 1.0 / 0.85, 0.25])
def test_zoom_keeps_the_point_under_the_cursor(make, factor):
    orbit = make()
    x, y = 612.0, 143.0
    anchor = orbit.focal_point(x, y, W, H)
    np.testing.assert_allclose(orbit.camera().project(anchor[None], W, H)[0, :2], [x, y], atol=1e-9)
    zoomed = orbit.zoomed(factor, x, y, W, H)
    np.testing.assert_allclose(zoomed.camera().project(anchor[None], W, H)[0, :2], [x, y], atol=1e-8)
    if orbit.projection == "perspective":
        assert zoomed.distance == pytest.approx(orbit.distance * factor)
    else:
        assert zoomed.height == pytest.approx(orbit.height * factor)
    with pytest.raises(ValueError, match="factor"):
        orbit.zoomed(0.0, x, y, W, H)


@pytest.mark.parametrize("make", [perspective_orbit, orthographic_orbit])
def test_cursor_ray_points_project_back_to_the_cursor(make):
    camera = make().camera()
    origin, direction = cursor_ray(camera, 123.0, 456.0, W, H)
    assert np.linalg.norm(direction) == pytest.approx(1.0)
    points = origin + np.outer([1.0, 2.5, 7.0], direction)
    np.testing.assert_allclose(camera.project(points, W, H)[:, :2], [[123.0, 456.0]] * 3, atol=1e-8)


def test_ray_plane():
    hit = ray_plane(np.zeros(3), np.array([0.0, 0.0, -1.0]), (5.0, 5.0, -3.0), (0.0, 0.0, 2.0))
    np.testing.assert_allclose(hit, [0.0, 0.0, -3.0])
    assert ray_plane(np.zeros(3), np.array([1.0, 0.0, 0.0]), (0.0, 0.0, -3.0), (0.0, 0.0, 1.0)) is None


# -- view transitions -------------------------------------------------------------------------------------
def test_interpolate_ends_and_midpoint():
    a = perspective_orbit()
    b = Orbit(target=np.array([1.0, 1.0, 1.0]), orientation=Quaternion.from_axis_angle((1.0, 2.0, 0.5), 2.0),
              distance=a.distance * 4.0, fov_deg=50.0, near=0.1, far=10.0)
    start, end = interpolate(a, b, 0.0), interpolate(a, b, 1.0)
    assert same_rotation(start.orientation, a.orientation) and same_rotation(end.orientation, b.orientation)
    np.testing.assert_allclose(end.target, b.target)
    middle = interpolate(a, b, 0.5)
    oracle = Slerp([0.0, 1.0], Rotation.concatenate([as_scipy(a.orientation), as_scipy(b.orientation)]))(0.5)
    x, y, z, w = oracle.as_quat()
    assert same_rotation(middle.orientation, Quaternion(w, x, y, z))
    assert middle.distance == pytest.approx(math.sqrt(a.distance * b.distance))
    np.testing.assert_allclose(middle.target, 0.5 * (a.target + b.target))
    assert middle.fov_deg == pytest.approx(0.5 * (a.fov_deg + b.fov_deg))


def test_smoothstep():
    assert smoothstep(-1.0) == 0.0 and smoothstep(0.5) == 0.5 and smoothstep(2.0) == 1.0
    assert smoothstep(0.25) == pytest.approx(3 * 0.0625 - 2 * 0.015625)
