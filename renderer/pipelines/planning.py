"""Tessellations planned on the CPU (the ``compute`` and ``cpu`` pipelines): the :class:`Density` one
frame wants, and the :class:`PlannedDrawable` that rebuilds only when its last build does not serve it."""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from curvepatch.geometry.tessellate import MAX_SEGMENTS
from curvepatch.renderer.pipelines.frame import FrameState

#: An adaptive build for tolerance ``tau`` (object units) is reused while the wanted tolerance stays in
#: ``[tau, tau / REUSE_TOLERANCE_RATIO]``: this is the smallest ratio built / wanted that is reused
#: (zooming out a little reuses the build, zooming in rebuilds it).
REUSE_TOLERANCE_RATIO = 0.5
#: A rebuild because the view came closer (a finer tolerance is wanted) plans for this fraction of the
#: wanted tolerance, so that a camera still approaching, or an orbit whose nearest point wobbles in
#: depth, does not rebuild every frame: it may come 1 / APPROACH_MARGIN closer first. Counts grow by
#: ``1 / sqrt(APPROACH_MARGIN)`` (12%) in such a rebuild only.
APPROACH_MARGIN = 0.8


@contextmanager
def blame(obj, source=None):
    """Re-raise a ValueError (GeometryError, SceneError, numpy's) from planning or drawing ``obj`` as the
    same type with the scene file ``source`` (when known) and the object's path (``objects[3]``) in front,
    unless the message already starts with them."""
    try:
        yield
    except ValueError as exc:
        text = str(exc)
        prefix = f"{source}: " if source is not None else ""
        if text.startswith(prefix + obj.path) or text.startswith(obj.path):
            raise
        try:
            blamed = type(exc)(f"{prefix}{obj.path}: {text}")
        except TypeError:  # an exception type whose constructor takes other arguments
            raise exc from None
        raise blamed from None


#: Most mesh vertices one object's planned tessellation has (compute and cpu pipelines): a close-up that
#: wants more is drawn with proportionally fewer segments per edge (coarser than the tolerance, but
#: within memory; 4 million vertices are about 200 MB of mesh records).
MAX_PLANNED_VERTICES = 4_000_000


def capped_counts(counts: np.ndarray, limit: int = MAX_PLANNED_VERTICES) -> np.ndarray:
    """Segment counts ``(P, 2)`` scaled down by one common factor until their mesh has at most ``limit``
    vertices (at least 1 segment each). The scaled count is a function of the count alone, so counts
    that agree across a shared edge still agree: the mesh stays crack-free."""
    counts = np.asarray(counts, dtype=np.int64)
    scale = 1.0
    while True:
        scaled = np.maximum(1, np.floor(counts * scale)).astype(np.int64) if scale < 1.0 else counts
        vertices = float(np.sum((scaled[:, 0] + 1.0) * (scaled[:, 1] + 1.0)))
        if vertices <= limit or np.all(scaled == 1):
            return scaled
        scale *= min(0.95, math.sqrt(limit / vertices))


#: Pixels beyond the viewport's edges within which an object's box still counts as in view: strokes,
#: dots and their anti-aliasing reach past the geometry by their width.
CULL_MARGIN_PX = 64.0


def _hull_points(obj) -> list[np.ndarray] | None:
    """Object-space points whose convex hull holds everything ``obj`` draws: the control points of its
    exact Bezier pieces, family nets or patches (the convex-hull property), or None where no hull is
    known (an expression curve, a rational piece with a weight <= 0)."""
    if obj.family is not None:
        return [obj.family.to_bezier().control_points.reshape(-1, obj.family.dimension)]
    primitives = obj.patches() if not obj.is_curve else []
    for curve in obj.curves() if obj.is_curve else ():
        if not curve.has_bezier_form:
            return None
        primitives.extend(curve.to_bezier())
    points = []
    for primitive in primitives:
        if primitive.is_rational and np.any(primitive.weights <= 0):
            return None
        net = primitive.control_points if obj.is_curve else primitive.control_net
        points.append(np.asarray(net, dtype=np.float64).reshape(-1, net.shape[-1]))
    return points


def object_box(obj, extra_points=()) -> np.ndarray | None:
    """Corners ``(8, 3)`` of an object-space box holding everything ``obj`` draws: its geometry's hull
    points (:func:`_hull_points`) and ``extra_points`` (object-space arrays ``(N, 3)``: overlays); None
    when no hull is known. Its transform maps the corners onto a parallelepiped holding the drawing."""
    points = _hull_points(obj)
    if points is None:
        return None
    points = [np.pad(p[:, :3], ((0, 0), (0, 3 - min(p.shape[1], 3)))) for p in points]
    points += [np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in extra_points]
    stacked = np.concatenate(points)
    lo, hi = stacked.min(axis=0), stacked.max(axis=0)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def outside_view(frame: FrameState, corners: np.ndarray | None, margin_px: float = CULL_MARGIN_PX) -> bool:
    """Whether the world points ``corners`` ``(8, 3)`` (a box's, or its transformed parallelepiped's)
    lie wholly outside the frame's view volume widened by ``margin_px`` pixels at the sides: every
    corner beyond one clip plane. Each plane is a half-space in homogeneous clip coordinates, so for
    either projection a box that reaches into view is never culled; None (no box known) never is."""
    if corners is None:
        return False
    clip = np.concatenate([corners, np.ones((8, 1))], axis=1) @ (frame.projection @ frame.view).T
    x, y, z, w = clip.T
    sx = 1.0 + 2.0 * margin_px / frame.viewport[0]
    sy = 1.0 + 2.0 * margin_px / frame.viewport[1]
    return bool(np.all(x > sx * w) or np.all(x < -sx * w) or np.all(y > sy * w) or np.all(y < -sy * w)
                or np.all(z > w) or np.all(z < -w))


@dataclass(frozen=True)
class Density:
    """How densely the compute and cpu pipelines tessellate an object for one frame.

    ``level``: uniform mode, segments per curve piece / patch edge (the
    tessellation pipeline draws exactly that many too);
    ``None``: adaptive, to ``tolerance`` (object units: the object's pixel
    tolerance at its point nearest the camera).
    """

    tolerance: float
    level: int | None = None
    #: The fraction of the frame's pixel tolerance that screen-space counts are planned for
    #: (:data:`APPROACH_MARGIN` after a rebuild for a closer view, else 1); ``tolerance`` includes it.
    margin: float = 1.0
    #: The frame's pixel tolerance for the object (the viewer's motion frames use a coarser one).
    tolerance_px_wanted: float | None = None

    def covers(self, wanted: "Density") -> bool:
        """Whether a tessellation built for ``self`` serves ``wanted``: the same uniform level, or adaptive
        with the wanted tolerance in ``[built, built / REUSE_TOLERANCE_RATIO]`` (never coarser than wanted)."""
        if self.level is not None or wanted.level is not None:
            return self.level == wanted.level
        return self.tolerance <= wanted.tolerance <= self.tolerance / REUSE_TOLERANCE_RATIO

    def for_rebuild(self, built: "Density | None") -> "Density":
        """What to build when ``self`` is wanted and ``built`` does not cover it: ``self``, or after a
        view that came closer (adaptive, finer than ``built`` at the same pixel tolerance: not the switch
        from motion to still frames), :data:`APPROACH_MARGIN` times finer."""
        if (built is None or self.level is not None or built.level is not None or self.tolerance >= built.tolerance
                or self.tolerance_px_wanted != built.tolerance_px_wanted):
            return self
        return replace(self, tolerance=self.tolerance * APPROACH_MARGIN, margin=APPROACH_MARGIN)

    def tolerance_px(self, frame: FrameState, obj) -> float:
        """The pixel tolerance screen-space counts of ``obj`` are planned for in ``frame``."""
        return frame.tolerance_px_for(obj) * self.margin

    def patch_counts(self, patch_set) -> np.ndarray:
        """Crack-free segment counts ``(P, 2)`` of a :class:`geometry.PatchSet` at this density, at most
        :data:`MAX_PLANNED_VERTICES` mesh vertices (:func:`capped_counts`)."""
        if self.level is not None:
            return capped_counts(patch_set.segment_counts(self.level, self.level))
        return capped_counts(patch_set.segment_counts(tolerance=self.tolerance))


def capped_subdivisions(subdivisions: int, primitives: int, cap: int, patches: bool,
                        limit: int = MAX_PLANNED_VERTICES) -> int:
    """Sub-domains per direction ``S`` of a tessellation-pipeline draw of ``primitives`` curve pieces or
    patches at levels up to ``cap``, lowered until the draw makes at most ``limit`` vertices
    (``(S cap + 1)`` per piece, ``(S cap + 1)^2`` per patch) and no piece or edge more than
    :data:`geometry.tessellate.MAX_SEGMENTS` segments, the compute pipeline's clip. Beyond these the draw
    gets fewer segments than the tolerance asks, as :func:`capped_counts` gives the planned pipelines; the
    same ``S`` for every primitive keeps shared edges equal."""
    per_primitive = max(1, limit // max(1, primitives))
    vertices_per_direction = math.isqrt(per_primitive) if patches else per_primitive
    return max(1, min(subdivisions, (vertices_per_direction - 1) // cap, MAX_SEGMENTS // cap))


class PlannedDrawable:
    """A drawable whose tessellation is planned on the CPU (the compute and cpu pipelines).

    :meth:`refresh` rebuilds it (``build(density, frame)``) only when the
    frame wants a density the last build does not cover; :meth:`invalidate`
    after the object's geometry changed.
    """

    pipeline: object  # the Pipeline that made it (its ``density`` plans each frame)
    obj: object
    world_points: np.ndarray
    built: Density | None = None

    def invalidate(self) -> None:
        self.world_points = self.obj.sample_points()
        self.built = None

    def refresh(self, frame: FrameState) -> None:
        """Rebuild for ``frame`` if the last build does not cover the density it wants."""
        wanted = self.pipeline.density(frame, self.obj, self.world_points)
        if self.built is None or not self.built.covers(wanted):
            planned = wanted.for_rebuild(self.built)
            self.build(planned, frame)
            self.built = planned

    def build(self, density: Density, frame: FrameState) -> None:  # pragma: no cover - interface
        raise NotImplementedError
