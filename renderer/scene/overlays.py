"""CPU-built overlay geometry: control polygons and nets, control points, de Casteljau
construction lines, curvature combs, tangent arrows, curve-curve intersection markers.

Everything here is the same for every pipeline (it is teaching/inspection
geometry, not the rendered curve itself), returned as polylines ``(N, 3)``
and point sets ``(M, 3)`` in the object's own coordinates (2D input gets
z = 0); the pipelines draw them with the shared stroke and point stages.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from curvepatch.geometry import de_casteljau_pyramid

from curvepatch.renderer.scene.fields import SceneError
from curvepatch.renderer.scene.styles import CombStyle, LineStyle, PointStyle, TangentStyle


def to_3d(points) -> np.ndarray:
    """Points ``(N, d)`` with ``d`` in (1, 2, 3) -> ``(N, 3)`` (missing coordinates 0)."""
    points = np.asarray(points, dtype=np.float64)
    out = np.zeros(points.shape[:-1] + (3,))
    out[..., : min(points.shape[-1], 3)] = points[..., :3]
    return out


@dataclass
class LineSet:
    """Polylines sharing one line style."""

    style: LineStyle
    polylines: list[np.ndarray] = field(default_factory=list)


@dataclass
class PointSet:
    """Dots sharing one point style."""

    style: PointStyle
    points: np.ndarray


@dataclass
class Overlays:
    """An object's overlays in drawing order: ``below`` the object (polygons, combs),
    ``above`` it (construction lines), and the dots on top of everything of the object."""

    below: list[LineSet] = field(default_factory=list)
    above: list[LineSet] = field(default_factory=list)
    points: list[PointSet] = field(default_factory=list)

    def empty(self) -> bool:
        return not (self.below or self.above or self.points)


def control_polygon(obj) -> np.ndarray | None:
    """The points ``(N, 3)`` a curve object's control polygon joins, or None when its kind has none.

    Each kind's table row says which (:attr:`renderer.scene.kinds.ObjectKind.polygon`):
    kinds with ``control_points`` show those (Bezier, B-spline); interpolating
    kinds (``points``: Catmull-Rom, kappa, Hermite spline) show their data
    points; a Hermite curve shows its Bezier form ``P0, P0 + m0/3, P1 - m1/3, P1``.
    Circles and arcs, parametric curves and strands have none.
    """
    polygon = obj.control_polygon()
    return None if polygon is None else to_3d(polygon)


def construction(curve, t: float) -> tuple[list[np.ndarray], np.ndarray]:
    """De Casteljau's construction of a Bezier ``curve`` at ``t``.

    Returns the intermediate polygons (levels 1 .. n-1 of the pyramid; level
    0 is the control polygon) and all the construction points including
    ``P(t)`` last. Rational curves run the pyramid on homogeneous points
    ``(w P, w)`` and project each level.
    """
    if curve.is_rational:
        levels = [h[:, :-1] / h[:, -1:] for h in de_casteljau_pyramid(curve.homogeneous(), t)]
    else:
        levels = de_casteljau_pyramid(curve.control_points, t)
    polygons = [to_3d(level) for level in levels[1:-1] if level.shape[0] >= 2]
    points = to_3d(np.concatenate(levels[1:])) if len(levels) > 1 else to_3d(levels[0])
    return polygons, points


def curvature_comb(curves, style: CombStyle) -> tuple[list[np.ndarray], float]:
    """Comb teeth ``[C(t), C(t) - s kappa(t) N(t)]`` and the envelope polyline through the tips.

    2D: ``N`` is the left normal ``perp(T)`` and ``kappa`` signed, so teeth sit
    on the convex side. 3D: ``N`` is the principal normal and ``kappa >= 0``.
    ``s = style.scale``, or automatic: 15 % of the object's size over the
    99th percentile of ``|kappa|`` (cusps would otherwise dominate).
    Returns the polylines and the scale used.
    """
    samples = []
    for curve in curves:
        lo, hi = curve.domain
        count = max(2, int(round(style.count / max(len(curves), 1))))
        t = np.linspace(lo, hi, count)
        points = to_3d(curve.evaluate(t))
        d1 = to_3d(curve.derivative(t, 1))
        d2 = to_3d(curve.derivative(t, 2))
        kappa = np.asarray(curve.curvature(t), dtype=np.float64)
        speed = np.linalg.norm(d1, axis=1)
        ok = (speed > 0) & np.isfinite(kappa)
        tangent = np.where(ok[:, None], d1 / np.where(speed > 0, speed, 1.0)[:, None], 0.0)
        if curve.dimension == 2:
            normal = np.stack([-tangent[:, 1], tangent[:, 0], np.zeros(len(t))], axis=1)
        else:
            across = d2 - np.sum(d2 * tangent, axis=1)[:, None] * tangent
            length = np.linalg.norm(across, axis=1)
            normal = np.where((length > 0)[:, None], across / np.where(length > 0, length, 1.0)[:, None], 0.0)
        samples.append((points, normal, np.where(ok, kappa, 0.0)))
    all_points = np.concatenate([s[0] for s in samples])
    size = float(np.linalg.norm(all_points.max(axis=0) - all_points.min(axis=0))) or 1.0
    magnitudes = np.abs(np.concatenate([s[2] for s in samples]))
    reference = float(np.percentile(magnitudes, 99)) if magnitudes.size else 0.0
    scale = style.scale if style.scale is not None else (0.15 * size / reference if reference > 0 else 0.0)
    polylines = []
    for points, normal, kappa in samples:
        tips = points - scale * kappa[:, None] * normal
        polylines.extend(np.stack([points, tips], axis=1))
        polylines.append(tips)
    return polylines, scale


def tangent_arrows(curves, style: TangentStyle) -> list[np.ndarray]:
    """Arrows ``C(t) -> C(t) + s C'(t)`` with two-stroke heads (25 degrees, 22 % of the shaft).

    ``count`` parameters per curve, ends included; ``s = style.scale`` or
    12 % of the object's size over the median speed. 3D heads open in the
    plane of the tangent and the principal normal (or any perpendicular).
    """
    samples = []
    for curve in curves:
        lo, hi = curve.domain
        t = np.linspace(lo, hi, style.count) if style.count > 1 else np.array([0.5 * (lo + hi)])
        samples.append((to_3d(curve.evaluate(t)), to_3d(curve.derivative(t, 1))))
    points = np.concatenate([s[0] for s in samples])
    size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) or 1.0
    speeds = np.linalg.norm(np.concatenate([s[1] for s in samples]), axis=1)
    median = float(np.median(speeds[speeds > 0])) if np.any(speeds > 0) else 0.0
    scale = style.scale if style.scale is not None else (0.12 * size / median if median > 0 else 0.0)
    return [line for base, d1 in samples for p, d in zip(base, d1) for line in arrow(p, scale * d)]


def arrow(base: np.ndarray, shaft: np.ndarray) -> list[np.ndarray]:
    """An arrow ``base -> base + shaft`` (both ``(3,)``) with a two-stroke head (25 degrees, 22 % of the
    shaft): two polylines, or none for a zero shaft. The head opens in the plane of the shaft and +z (or +x)."""
    length = float(np.linalg.norm(shaft))
    if length == 0.0:
        return []
    angle = np.radians(25.0)
    tip = base + shaft
    direction = shaft / length
    side = np.cross(direction, [0.0, 0.0, 1.0])
    if np.linalg.norm(side) < 1e-9:
        side = np.cross(direction, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    head = 0.22 * length
    back = -direction * np.cos(angle) * head
    return [np.stack([base, tip]),
            np.stack([tip + back + side * np.sin(angle) * head, tip, tip + back - side * np.sin(angle) * head])]


def pick_marker(obj, marker) -> tuple[PointSet, LineSet] | None:
    """The dot at ``C(t)`` and the arrow along ``C'(t)`` (12 % of the object's size long) of a
    :class:`~renderer.scene.styles.PickMarker` on ``obj``; None when an edit left fewer curves."""
    curves = obj.curves()
    if marker.curve >= len(curves):
        return None
    curve = curves[marker.curve]
    t = np.clip(np.array([marker.t]), *curve.domain)
    samples = np.concatenate([to_3d(c.sample(64)) for c in curves])
    size = float(np.linalg.norm(samples.max(axis=0) - samples.min(axis=0))) or 1.0
    point, tangent = to_3d(curve.evaluate(t))[0], to_3d(curve.derivative(t, 1))[0]
    speed = float(np.linalg.norm(tangent))
    shaft = 0.12 * size * tangent / speed if speed > 0 else np.zeros(3)
    return (PointSet(PointStyle(marker.color, size=11.0), point[None]),
            LineSet(LineStyle(marker.color, 2.5, 1.0), arrow(point, shaft)))


def intersection_group(scene) -> list:
    """The visible curve objects of ``scene`` whose style sets ``intersections``, in scene order."""
    return [o for o in scene.visible_objects() if o.is_curve and o.style.intersections is not None]


def overlay_revision(obj, scene):
    """What ``obj``'s overlays depend on: its own revision, and for a member of the intersection group
    the identities and revisions of the whole group (editing one member moves the others' markers)."""
    if scene is None or not obj.is_curve or obj.style.intersections is None:
        return obj.revision
    return obj.revision, tuple((id(o), o.revision) for o in intersection_group(scene))


def _at_end(t: np.ndarray, curve) -> np.ndarray:
    lo, hi = curve.domain
    return np.abs(t - np.where(np.abs(t - lo) < np.abs(t - hi), lo, hi)) <= 1e-9 * max(hi - lo, 1.0)


def _crossing_points(found, curve, other=None) -> list[np.ndarray]:
    """The points of a :class:`geometry.intersect.CurveIntersections` on ``curve`` (its first curve),
    overlapping stretches by their two ends. With ``other`` (a piece of the same object), hits at an
    end of both pieces are where the pieces join, not crossings, and are left out."""
    points = np.asarray(found.points, dtype=np.float64).reshape(-1, 2)
    if other is not None and len(found):
        t = np.asarray(found.parameters, dtype=np.float64)
        points = points[~(_at_end(t[:, 0], curve) & _at_end(t[:, 1], other))]
    points = [points]
    if len(found.overlaps):
        ends = np.asarray(found.overlaps, dtype=np.float64)[:, 0, :].reshape(-1)
        points.append(np.asarray(curve.evaluate(ends), dtype=np.float64).reshape(-1, 2))
    return points


def intersection_points(obj, others=()) -> np.ndarray:
    """Markers ``(K, 3)`` (object coordinates, z = 0) where the 2D curve object ``obj`` crosses itself
    (each of its curves, and its curves pairwise away from their joins) and where it crosses each
    object of ``others``.

    Computed on the CPU with :meth:`Curve.self_intersections` and :meth:`Curve.intersections`.
    Raises SceneError when ``obj`` or one of ``others`` is not 2D, or when the two objects have
    different transforms (the crossings are found in the shared object coordinates).
    """
    if obj.dimension != 2:
        raise SceneError(f"{obj.path}.style.intersections: intersection markers are for 2D curves, this "
                         f"object is {obj.dimension}D; remove the key")
    for other in others:
        if other.dimension != 2:
            raise SceneError(f"{other.path}.style.intersections: intersection markers are for 2D curves, "
                             f"this object is {other.dimension}D; remove the key")
        if other.transform != obj.transform:
            raise SceneError(f"{obj.path}.style.intersections: {other.path} is in the same intersection group "
                             "with a different transform; give the group one transform (or none)")
    curves = obj.curves()
    points: list[np.ndarray] = [np.zeros((0, 2))]
    for i, curve in enumerate(curves):
        points.extend(_crossing_points(curve.self_intersections(), curve))
        for later in curves[i + 1:]:
            points.extend(_crossing_points(curve.intersections(later), curve, later))
        for other in others:
            for theirs in other.curves():
                points.extend(_crossing_points(curve.intersections(theirs), curve))
    return to_3d(np.concatenate(points))


def curve_overlays(obj, scene=None) -> Overlays:
    """Overlays of a curve object per its :class:`~renderer.scene.styles.CurveStyle`; ``scene`` (when
    given) supplies the other members of the intersection group (:func:`intersection_group`)."""
    style = obj.style
    out = Overlays()
    polygon = control_polygon(obj) if (style.control_polygon or style.control_points) else None
    if style.control_polygon is not None and polygon is not None and polygon.shape[0] >= 2:
        closed = bool(obj.params.get("closed", False))
        line = np.concatenate([polygon, polygon[:1]]) if closed else polygon
        out.below.append(LineSet(style.control_polygon, [line]))
    if style.curvature_comb is not None:
        lines, _ = curvature_comb(obj.curves(), style.curvature_comb)
        out.below.append(LineSet(LineStyle(style.curvature_comb.color, style.curvature_comb.width, 0.9), lines))
    if style.tangents is not None:
        arrows = tangent_arrows(obj.curves(), style.tangents)
        out.above.append(LineSet(LineStyle(style.tangents.color, style.tangents.width, 1.0), arrows))
    if style.construction is not None:
        polygons, points = construction(obj.geometry, style.construction.t)
        c = style.construction
        if polygons:
            out.above.append(LineSet(LineStyle(c.color, c.width, 0.9), polygons))
        out.points.append(PointSet(PointStyle(c.color, size=5.0), points[:-1]))
        out.points.append(PointSet(PointStyle(style.color, size=9.0), points[-1:]))
    if style.control_points is not None and polygon is not None:
        out.points.append(PointSet(style.control_points, polygon))
    if style.intersections is not None:
        others = [o for o in intersection_group(scene) if o is not obj] if scene is not None else []
        crossings = intersection_points(obj, others)
        if crossings.shape[0]:
            out.points.append(PointSet(style.intersections, crossings))
    marker = pick_marker(obj, style.pick) if style.pick is not None else None
    if marker is not None:
        out.above.append(marker[1])
        out.points.append(marker[0])
    return out


def surface_overlays(obj) -> Overlays:
    """Control nets (rows and columns of each Bezier patch's net) and their points."""
    style = obj.style
    out = Overlays()
    if style.control_net is None and style.control_points is None:
        return out
    nets = [to_3d(p.control_net) for p in obj.patches()]
    if style.control_net is not None:
        lines = []
        for net in nets:
            lines.extend(net[i] for i in range(net.shape[0]))
            lines.extend(net[:, j] for j in range(net.shape[1]))
        out.above.append(LineSet(style.control_net, lines))
    if style.control_points is not None:
        unique = np.unique(np.concatenate([n.reshape(-1, 3) for n in nets]).round(12), axis=0)
        out.points.append(PointSet(style.control_points, unique))
    return out
