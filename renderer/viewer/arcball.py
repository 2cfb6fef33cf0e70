"""Arcball orbit, pan, zoom toward the cursor and view blending: the viewer's camera maths, without GL.

The viewer keeps its camera as an :class:`Orbit`: the point it circles
(``target``), the eye's distance from it, and the camera's orientation as a
unit :class:`geometry.Quaternion` (rotating camera axes into world axes:
its matrix has the columns right, up, back; the camera looks along -back).
Every operation returns a new orbit; every orientation it produces is
renormalized, so composing thousands of drags or turntable steps never
drifts away from a rotation.

Window coordinates are pixels with the origin top-left and y down (GLFW's
cursor, :meth:`renderer.scene.camera.Camera.project`); camera coordinates have x
right, y up and z toward the viewer.

Arcball (Shoemake, "ARCBALL", Graphics Interface 1992): a window point maps
to the unit sphere filling the viewport (:func:`sphere_point`). A drag from
sphere point ``a`` to ``b`` is the rotation about the axis
``w = (a x b) / |a x b|`` by the angle ``theta = atan2(|a x b|, a . b)``,
taking ``a`` onto ``b`` (so the grabbed point follows the cursor); as a
quaternion ``q = cos(theta/2) + w sin(theta/2)``.
That rotation acts on the scene in camera space; the camera itself turns
the opposite way about the target: orientation ``O' = O R^T``, i.e.
``q_camera' = q_camera conj(q)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from curvepatch.geometry import Quaternion, slerp

from curvepatch.renderer.scene.camera import Camera, Lens, lens_keywords, log_lerp

#: Below this ``|a x b|`` the drag is a no-op (or, for opposite points, a half turn).
_PARALLEL = 1e-12


def sphere_point(x: float, y: float, width: float, height: float) -> np.ndarray:
    """The arcball point (unit 3D vector, camera coordinates) under window pixel ``(x, y)``.

    The sphere is centred in the ``width`` x ``height`` viewport with radius
    ``r = min(width, height) / 2``. With ``p = ((x - cx) / r, (cy - y) / r)``
    (y flipped: window y grows downward), a point inside the disc lifts to
    ``(p, sqrt(1 - |p|^2))``; one outside goes to the rim ``(p / |p|, 0)``,
    where dragging rolls the view about its axis.
    """
    radius = 0.5 * min(width, height)
    px = (x - 0.5 * width) / radius
    py = (0.5 * height - y) / radius
    d2 = px * px + py * py
    if d2 <= 1.0:
        return np.array([px, py, math.sqrt(1.0 - d2)])
    d = math.sqrt(d2)
    return np.array([px / d, py / d, 0.0])


def drag_axis_angle(a, b) -> tuple[np.ndarray, float]:
    """Unit axis ``w = (a x b) / |a x b|`` and angle ``atan2(|a x b|, a . b)`` of the rotation taking
    unit vector ``a`` to unit vector ``b``; ``a == b`` gives ``((0, 0, 1), 0)`` and opposite vectors a half
    turn about a perpendicular axis."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    cross = np.cross(a, b)
    sine = float(np.linalg.norm(cross))
    cosine = float(a @ b)
    if sine < _PARALLEL:
        if cosine > 0.0:
            return np.array([0.0, 0.0, 1.0]), 0.0
        axis, angle = Quaternion.from_two_vectors(a, b).to_axis_angle()
        return axis, angle
    return cross / sine, math.atan2(sine, cosine)


def drag_rotation(a, b) -> Quaternion:
    """The arcball rotation of a drag from sphere point ``a`` to ``b``: ``cos(theta/2) + w sin(theta/2)``."""
    axis, angle = drag_axis_angle(a, b)
    return Quaternion.from_axis_angle(axis, angle)


def cursor_ray(camera: Camera, x: float, y: float, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """World ray ``(origin, unit direction)`` through window pixel ``(x, y)`` of a ``width`` x ``height`` image.

    With ``n = (2x/W - 1, 1 - 2y/H)`` in NDC: perspective rays start at the
    eye along ``O (n_x tan(fov/2) aspect, n_y tan(fov/2), -1)``; orthographic
    rays start on the image plane at ``eye + right n_x h_w + up n_y h_h`` and
    run along ``-back``. The inverse of :meth:`Camera.project`.
    """
    aspect = width / height
    nx = 2.0 * x / width - 1.0
    ny = 1.0 - 2.0 * y / height
    if camera.projection == "perspective":
        tan_half = math.tan(math.radians(camera.fov_deg) / 2.0)
        direction = camera.orientation @ np.array([nx * tan_half * aspect, ny * tan_half, -1.0])
        return camera.eye.copy(), direction / np.linalg.norm(direction)
    half_h = 0.5 * camera.height
    origin = camera.eye + camera.right * nx * half_h * aspect + camera.up * ny * half_h
    return origin, -camera.back.copy()


def ray_plane(origin, direction, point, normal) -> np.ndarray | None:
    """Where the ray meets the plane through ``point`` with ``normal``: ``o + s d`` with
    ``s = n . (p - o) / n . d``; ``None`` when the ray runs parallel to the plane."""
    normal = np.asarray(normal, dtype=np.float64)
    denominator = float(normal @ direction)
    if abs(denominator) < 1e-12 * float(np.linalg.norm(normal)):
        return None
    s = float(normal @ (np.asarray(point, dtype=np.float64) - origin)) / denominator
    return origin + s * np.asarray(direction, dtype=np.float64)


@lens_keywords
@dataclass(frozen=True, eq=False)
class Orbit:
    """A camera circling ``target`` ``(3,)`` at ``distance`` (world units), oriented by the unit quaternion
    ``orientation``, projecting through ``lens`` (:class:`renderer.scene.camera.Lens`; its parameters may
    also be given and read as the orbit's own, as with :class:`~renderer.scene.camera.Camera`).

    Compared by identity (it holds an array).
    """

    target: np.ndarray
    orientation: Quaternion
    distance: float
    lens: Lens = Lens()

    @classmethod
    def from_camera(cls, camera: Camera) -> "Orbit":
        return cls(target=np.asarray(camera.target, dtype=np.float64),
                   orientation=Quaternion.from_matrix(camera.orientation), distance=float(camera.focus_distance),
                   lens=camera.lens)

    def rotation(self) -> np.ndarray:
        """The orientation as a 3x3 matrix (columns right, up, back)."""
        return self.orientation.to_matrix()

    @property
    def eye(self) -> np.ndarray:
        """``target + back * distance``."""
        return self.target + self.rotation()[:, 2] * self.distance

    def camera(self) -> Camera:
        rotation = self.rotation()
        return Camera(eye=self.target + rotation[:, 2] * self.distance, orientation=rotation,
                      focus_distance=self.distance, lens=self.lens)

    def fitted(self, points, aspect: float) -> "Orbit":
        """This orbit's direction and lens framing ``points`` ``(N, 3)`` (:meth:`Camera.fit
        <renderer.scene.camera.Camera.fit>`) for ``aspect = width / height``; itself when there are none."""
        points = np.asarray(points, dtype=np.float64)
        if points.size == 0:
            return self
        return Orbit.from_camera(self.camera().fit(points, aspect))

    def with_orientation(self, orientation: Quaternion) -> "Orbit":
        """This orbit with ``orientation`` renormalized (the one place orientations enter)."""
        return replace(self, orientation=orientation.normalized())

    # -- orbit ---------------------------------------------------------------------------------
    def rotated(self, drag: Quaternion) -> "Orbit":
        """The scene turned by the camera-space rotation ``drag`` about the target: ``q' = q conj(drag)``."""
        return self.with_orientation(self.orientation * drag.conjugate())

    def turned(self, axis, angle: float) -> "Orbit":
        """The camera carried about the world ``axis`` through the target by ``angle`` radians:
        ``q' = r q`` with ``r = cos(angle/2) + w sin(angle/2)`` (turntables)."""
        return self.with_orientation(Quaternion.from_axis_angle(axis, angle) * self.orientation)

    # -- pan and zoom ------------------------------------------------------------------------------
    def half_height(self) -> float:
        """Half the visible world height at the target: ``d tan(fov/2)`` or ``height / 2``."""
        return 0.5 * self.lens.visible_height(self.distance)

    def world_per_pixel(self, viewport_height: int) -> float:
        """World units per pixel at the target's depth."""
        return 2.0 * self.half_height() / viewport_height

    def panned(self, dx: float, dy: float, viewport_height: int) -> "Orbit":
        """Shifted so the target's plane follows a cursor move of ``(dx, dy)`` pixels (y down):
        ``target' = target - s (dx right - dy up)`` with ``s`` the world size of a pixel there."""
        rotation = self.rotation()
        scale = self.world_per_pixel(viewport_height)
        return replace(self, target=self.target - scale * (dx * rotation[:, 0] - dy * rotation[:, 1]))

    def focal_point(self, x: float, y: float, width: int, height: int) -> np.ndarray:
        """The world point under window pixel ``(x, y)`` on the plane through the target facing the camera."""
        rotation = self.rotation()
        half_h = self.half_height()
        nx = 2.0 * x / width - 1.0
        ny = 1.0 - 2.0 * y / height
        return self.target + rotation[:, 0] * nx * half_h * (width / height) + rotation[:, 1] * ny * half_h

    def zoomed(self, factor: float, x: float, y: float, width: int, height: int) -> "Orbit":
        """Zoomed by ``factor`` (< 1 closer) toward the cursor ``(x, y)``.

        The focal-plane point ``P`` under the cursor stays put: the target
        moves to ``P + factor (target - P)`` while the visible size scales
        by ``factor`` (the distance, with near/far, for perspective; the
        height for orthographic), so ``P``'s offset from the target and the
        visible size shrink alike and ``P`` keeps its pixel.
        """
        if not (factor > 0.0 and math.isfinite(factor)):
            raise ValueError(f"factor: expected a positive finite zoom factor, got {factor!r}")
        anchor = self.focal_point(x, y, width, height)
        target = anchor + factor * (self.target - anchor)
        lens = self.lens
        if lens.projection == "perspective":
            return replace(self, target=target, distance=self.distance * factor,
                           lens=replace(lens, near=lens.near * factor, far=lens.far * factor))
        return replace(self, target=target, lens=replace(lens, height=lens.height * factor))


def smoothstep(s: float) -> float:
    """``3 s^2 - 2 s^3`` on [0, 1]: eases a transition in and out."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def interpolate(start: Orbit, end: Orbit, s: float) -> Orbit:
    """The orbit a fraction ``s`` in [0, 1] of the way from ``start`` to ``end``.

    Orientation by quaternion slerp (constant angular speed along the
    shortest arc); target linearly; distance geometrically
    (:func:`~renderer.scene.camera.log_lerp`, so zooming feels uniform); the
    lens by :meth:`Lens.toward <renderer.scene.camera.Lens.toward>`.
    """
    s = min(max(float(s), 0.0), 1.0)
    return Orbit(target=start.target + s * (end.target - start.target),
                 orientation=slerp(start.orientation, end.orientation, s).normalized(),
                 distance=log_lerp(start.distance, end.distance, s), lens=start.lens.toward(end.lens, s))

