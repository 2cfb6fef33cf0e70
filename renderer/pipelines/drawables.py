"""The pipeline interface: a :class:`Pipeline` makes one :class:`Drawable` per scene object's curves or
surface, which keeps that geometry on the GPU and draws it into a frame."""

from __future__ import annotations

import moderngl
import numpy as np

from curvepatch.renderer.gpu.context import gl_info
from curvepatch.renderer.gpu.levels import safe_level, subdivisions_for
from curvepatch.renderer.pipelines.frame import FrameState
from curvepatch.renderer.pipelines.planning import Density
from curvepatch.renderer.pipelines.programs import Programs


class Drawable:
    """One object's geometry on the GPU, as one pipeline draws it (:class:`CurveDrawable`, :class:`SurfaceDrawable`)."""

    def update(self, obj) -> None:  # pragma: no cover - interface
        """Refresh the buffers in place for the object's new geometry (after an edit)."""
        raise NotImplementedError

    def draw(self, frame: FrameState, uniforms: dict) -> None:  # pragma: no cover - interface
        """Draw into the bound framebuffer with ``uniforms`` (the frame's, the object's and its style's)."""
        raise NotImplementedError

    def release(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError


class CurveDrawable(Drawable):
    """An object's curves. ``piece_count``: the exact Bezier pieces drawn (an expression curve counts as one)."""

    piece_count: int = 0


class SurfaceDrawable(Drawable):
    """An object's surface. ``patch_count``: the Bezier patches drawn."""

    patch_count: int = 0


class Pipeline:
    """Makes GPU drawables for scene objects. Subclasses: ``tessellation``, ``compute``, ``cpu``.

    ``cap``: the driver's safe tessellation level (:func:`renderer.gpu.levels.safe_level`);
    uniform mode splits above it, with the same counts in every pipeline.
    """

    name = ""  # the key of each pipeline in PIPELINE_CLASSES

    def __init__(self, ctx: moderngl.Context, programs: Programs):
        self.ctx = ctx
        self.programs = programs
        self.cap = safe_level(gl_info(ctx))

    def uniform_split(self, level: int) -> tuple[int, int]:
        """Uniform mode's ``(S, N)`` for ``N = level`` segments per piece / edge: ``S = ceil(N / cap)``
        sub-domains sharing the ``N`` exactly (:func:`renderer.gpu.levels.uniform_starts`)."""
        return subdivisions_for(level, self.cap), level

    def density(self, frame: FrameState, obj, world_points: np.ndarray) -> Density:
        """What ``obj`` is tessellated to in ``frame`` (see :class:`Density`)."""
        return Density(frame.object_tolerance(obj, world_points), frame.uniform_level,
                       tolerance_px_wanted=frame.tolerance_px_for(obj))

    def curves(self, obj) -> CurveDrawable:  # pragma: no cover - interface
        raise NotImplementedError

    def surface(self, obj) -> SurfaceDrawable:  # pragma: no cover - interface
        raise NotImplementedError
