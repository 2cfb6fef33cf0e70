"""Tessellations planned on the CPU (the ``compute`` and ``cpu`` pipelines): the :class:`Density` one
frame wants, and the :class:`PlannedDrawable` that rebuilds only when its last build does not serve it."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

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
        """Crack-free segment counts ``(P, 2)`` of a :class:`geometry.PatchSet` at this density."""
        if self.level is not None:
            return patch_set.segment_counts(self.level, self.level)
        return patch_set.segment_counts(tolerance=self.tolerance)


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
