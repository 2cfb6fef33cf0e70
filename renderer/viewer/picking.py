"""Closest-point pick on the curves of a scene: the curve point nearest the cursor on screen. No GL.

The pick is in screen space, where the user sees the curve. Each Bezier
piece of a curve (:meth:`geometry.Curve.to_bezier`) is mapped through the
object's model matrix and the camera's view and projection matrices: in
homogeneous coordinates that map is linear, so the image of a rational
Bezier piece on screen is again a rational Bezier piece, exactly, for
orthographic and perspective cameras alike (the weights become the clip
``w`` of the control points). :meth:`geometry.Curve.project` of the cursor
pixel onto those 2D pieces then gives the global nearest parameter in
pixels. This is the nearest point on screen, which neither projecting the
cursor ray's closest approach (nearest in space, not on screen) nor a fixed
view plane through the curve (which ignores perspective) gives for a 3D
curve. A piece with a control point at or behind the eye plane (clip
``w <= 0``) has no such image and is skipped.

Curves without an exact Bezier form (``parametric``) are picked when
they are 2D: the cursor ray meets the object's plane and
:meth:`~geometry.NativeCurve.project` finds the nearest point there (the
nearest on screen too when the view looks straight at the plane, as a 2D
scene's camera does). 3D curves without a Bezier form are not picked.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from curvepatch.geometry.bezier import BezierCurve
from curvepatch.renderer.scene.styles import PickMarker
from curvepatch.renderer.viewer.arcball import cursor_ray, ray_plane
from curvepatch.renderer.viewer.display import restyle
from curvepatch.renderer.viewer.editing import object_plane, to_object


@dataclass(frozen=True, eq=False)
class CurvePick:
    """A picked curve point: ``scene.objects[object_index].curves()[curve_index]`` at parameter ``t``.

    ``distance``: from the cursor to the curve on screen, in pixels.
    ``point`` ``(3,)`` and ``tangent`` ``(3,)`` (the derivative ``C'(t)``) are
    in the object's own coordinates (2D curves get z = 0), as overlays are.
    """

    object_index: int
    curve_index: int
    t: float
    distance: float
    point: np.ndarray
    tangent: np.ndarray


def _lift(homogeneous: np.ndarray) -> np.ndarray:
    """Homogeneous coefficients ``(n + 1, d + 1)`` (d = 2 or 3) -> ``(n + 1, 4)`` with z = 0 for 2D."""
    out = np.zeros((homogeneous.shape[0], 4))
    d = homogeneous.shape[1] - 1
    out[:, :d] = homogeneous[:, :d]
    out[:, 3] = homogeneous[:, d]
    return out


def screen_pieces(obj, curve, camera, size) -> list[BezierCurve | None]:
    """The Bezier pieces of ``curve`` (one of ``obj``'s curves) as drawn on a ``size = (width, height)``
    image by ``camera``: 2D rational Bezier curves in pixel coordinates (origin top-left, y down), one
    per piece of ``curve.to_bezier()``; None for a piece reaching to or behind the eye plane."""
    width, height = size
    matrix = camera.projection_matrix(width / height) @ camera.view_matrix() @ obj.transform.matrix()
    to_pixels = np.array([[0.5 * width, 0.0, 0.0, 0.5 * width],
                          [0.0, -0.5 * height, 0.0, 0.5 * height],
                          [0.0, 0.0, 0.0, 1.0]])
    pieces = []
    for piece in curve.to_bezier():
        screen = _lift(piece.homogeneous()) @ (to_pixels @ matrix).T  # (n + 1, 3): (w x, w y, w)
        w = screen[:, 2]
        if not np.all(w > 0):
            pieces.append(None)
            continue
        pieces.append(BezierCurve(screen[:, :2] / w[:, None], weights=w))
    return pieces


def _screen_project(obj, curve, camera, size, cursor) -> tuple[float, float] | None:
    """``(t, pixels)``: the parameter of ``curve`` nearest to pixel ``cursor`` on screen and its distance."""
    best = None
    cuts = np.asarray(curve.breakpoints(), dtype=np.float64)
    for k, piece in enumerate(screen_pieces(obj, curve, camera, size)):
        if piece is None:
            continue
        u, distance = piece.project(cursor)
        if best is None or float(distance) < best[1]:
            best = (float(cuts[k] + float(u) * (cuts[k + 1] - cuts[k])), float(distance))
    if best is None:
        return None
    return float(np.clip(best[0], *curve.domain)), best[1]


def _plane_project(obj, curve, camera, size, cursor) -> tuple[float, float] | None:
    """The same for a 2D curve without a Bezier form: project where the cursor ray meets its plane."""
    hit = ray_plane(*cursor_ray(camera, cursor[0], cursor[1], *size), *object_plane(obj))
    if hit is None:
        return None
    t, _ = curve.project(to_object(obj, hit, 2))
    on_screen = camera.project(obj.transform.apply(curve.evaluate(np.atleast_1d(t))), *size)[0]
    return float(t), float(np.hypot(on_screen[0] - cursor[0], on_screen[1] - cursor[1]))


def pick_curve(scene, camera, size, x: float, y: float, radius: float) -> CurvePick | None:
    """The visible curve point nearest to pixel ``(x, y)`` on a ``size = (width, height)`` image drawn with
    ``camera``, when it is within ``radius`` pixels; else None. Ties go to the first object and curve."""
    cursor = np.array([x, y], dtype=np.float64)
    best = None
    for object_index, obj in enumerate(scene.objects):
        if not (obj.visible and obj.is_curve):
            continue
        for curve_index, curve in enumerate(obj.curves()):
            if curve.has_bezier_form:
                found = _screen_project(obj, curve, camera, size, cursor)
            elif curve.dimension == 2:
                found = _plane_project(obj, curve, camera, size, cursor)
            else:
                found = None
            if found is not None and found[1] <= radius and (best is None or found[1] < best[0][1]):
                best = (found, object_index, curve_index, curve)
    if best is None:
        return None
    (t, distance), object_index, curve_index, curve = best
    point = np.zeros(3)
    tangent = np.zeros(3)
    point[:curve.dimension] = curve.evaluate(np.atleast_1d(t))[0]
    tangent[:curve.dimension] = curve.derivative(np.atleast_1d(t), 1)[0]
    return CurvePick(object_index, curve_index, t, distance, point, tangent)


def show_pick(scene, pick: CurvePick | None) -> None:
    """Mark ``pick`` on its object (a :class:`~renderer.scene.styles.PickMarker` in a restyled copy, as the
    display toggles restyle) and clear any earlier mark; None clears only."""
    for index, obj in enumerate(scene.objects):
        if obj.is_curve and obj.style.pick is not None:
            restyle(scene, index, replace(obj.style, pick=None))
    if pick is not None:
        obj = scene.objects[pick.object_index]
        restyle(scene, pick.object_index, replace(obj.style, pick=PickMarker(pick.curve_index, pick.t)))
