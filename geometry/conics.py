"""Exact circles and circular arcs as rational quadratic Bezier curves.

An arc of opening angle ``2 phi`` (``0 < 2 phi <= 90`` degrees here) with ends
``A = c + r u(a0)``, ``B = c + r u(a1)`` (``u(a) = (cos a, sin a)``) is exactly
the rational quadratic with control points ``A``, ``M = c + r u(mid) / cos(phi)``
(where the end tangents meet) and ``B``, and weights ``1, cos(phi), 1``.
Pieces of at most 90 degrees keep the middle weight >= cos(45 deg) ~ 0.707,
so the parameterization stays close to uniform in angle.
"""

from __future__ import annotations

import math

import numpy as np

from .validation import GeometryError, as_direction, as_point, as_scalar, positive_scalar
from .bezier import BezierCurve

#: Largest angle one rational quadratic piece spans.
MAX_PIECE_ANGLE = 0.5 * math.pi
#: Most pieces one arc may have (1024 full turns): a larger sweep is an error, not a memory exhaustion.
MAX_ARC_PIECES = 4096


def _plane_frame(center: np.ndarray, normal) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal ``(u, v)`` spanning the arc's plane; angles are measured from ``u`` towards ``v``.

    2D: ``u = x``, ``v = y`` (``normal`` must be ``None``). 3D: ``normal``
    defaults to ``+z``; ``u`` is the x axis projected into the plane (the y
    axis if the normal is parallel to x), ``v = n x u``, so angles run
    counter-clockwise seen from the tip of the normal.
    """
    d = center.shape[0]
    if d == 2:
        if normal is not None:
            raise GeometryError("normal: only for a 3D center; a 2D arc lies in the plane of the points")
        return np.array([1.0, 0.0]), np.array([0.0, 1.0])
    if d != 3:
        raise GeometryError(f"center: expected a 2D or 3D point, got {d} coordinates")
    n = np.array([0.0, 0.0, 1.0]) if normal is None else as_direction(normal, "normal")
    axis = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = axis - np.dot(axis, n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def circular_arc(center, radius: float, start_angle: float, end_angle: float, normal=None) -> list[BezierCurve]:
    """The circular arc from ``start_angle`` to ``end_angle`` (radians) as rational quadratics.

    ``center``: 2D ``(x, y)``, or 3D with an optional plane ``normal`` (see
    :func:`_plane_frame` for where angle 0 points). ``radius > 0``. The arc
    runs counter-clockwise when ``end_angle > start_angle`` and clockwise when
    smaller, and may wrap more than once; it is cut into
    ``ceil(|sweep| / 90 deg)`` equal pieces, in order, each with weights
    ``(1, cos(half-angle), 1)``.
    """
    c = as_point(center, "center")
    r = positive_scalar(radius, "radius")
    a0 = as_scalar(start_angle, "start_angle")
    a1 = as_scalar(end_angle, "end_angle")
    sweep = a1 - a0
    if sweep == 0:
        raise GeometryError("end_angle: equals start_angle, so the arc is empty; give two different angles")
    u, v = _plane_frame(c, normal)
    # A tiny relative slack keeps an exact quarter turn in one piece despite round-off.
    pieces = abs(sweep) / MAX_PIECE_ANGLE * (1.0 - 1e-12)
    if pieces > MAX_ARC_PIECES:
        raise GeometryError(
            f"end_angle: the sweep end_angle - start_angle = {sweep!r} rad would need more than {MAX_ARC_PIECES} "
            f"quarter-turn pieces; keep |sweep| <= {MAX_ARC_PIECES * MAX_PIECE_ANGLE:.6g} rad"
        )
    count = max(1, math.ceil(pieces))
    angles = a0 + sweep * np.arange(count + 1) / count
    half = 0.5 * sweep / count
    mid = 0.5 * (angles[:-1] + angles[1:])

    def on_circle(angle: np.ndarray, scale: float) -> np.ndarray:
        return c + scale * (np.cos(angle)[:, None] * u + np.sin(angle)[:, None] * v)

    starts, middles, ends = on_circle(angles[:-1], r), on_circle(mid, r / math.cos(half)), on_circle(angles[1:], r)
    weights = [1.0, math.cos(half), 1.0]
    return [BezierCurve(np.stack([starts[k], middles[k], ends[k]]), weights) for k in range(count)]


def circle(center, radius: float, normal=None) -> list[BezierCurve]:
    """The full circle as four quarter arcs, counter-clockwise from angle 0 (see :func:`circular_arc`)."""
    return circular_arc(center, radius, 0.0, 2.0 * math.pi, normal=normal)
