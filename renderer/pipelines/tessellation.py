"""The ``"tessellation"`` pipeline (the default): the GPU evaluates while it draws.

Curves: one GL patch per exact Bezier piece through the GPU core's
``tess/curve.tesc`` (isolines, levels from the tolerance in pixels) and
``tess/curve.tese``, then the shared stroke stages (``render/stroke.geom``
expands each line to a screen-space capsule). Expression curves use
``tess/parametric.tese`` with their generated GLSL at a uniform level
planned on the CPU.

Patches: one GL patch per Bezier patch through ``tess/patch.tesc`` (per-edge
levels from the tolerance in pixels, crack-free) and ``tess/patch.tese``
(analytic normals), then ``render/surface.geom`` (edge distances for the
wireframe) and ``render/surface.frag``.

Levels are capped at the driver's safe level (32 on llvmpipe, whose output
is wrong above about 40); when the densest primitive needs more, the draw is
split into ``S`` sub-domains per direction (instances remapped in the
evaluation stage), ``S = ceil(N_max / cap)`` from the screen-space bounds of
:mod:`renderer.pipelines.control_buffers` (the ones the control stage computes).

Uniform mode (``settings.tessellation = "uniform"``) uses the control
stages' uniform-level mode: every curve piece and patch edge gets exactly
``N = uniform_level`` segments, shared by ``S = ceil(N / cap)`` sub-domains
(:meth:`Pipeline.uniform_split`, :func:`renderer.gpu.levels.uniform_starts`), at
the parameters ``k / N`` the compute and cpu pipelines use too, with no bound
evaluated at all.
"""

from __future__ import annotations

import moderngl

from curvepatch.renderer.gpu.levels import subdivisions_for
from curvepatch.renderer.gpu.uniforms import set_uniforms
from curvepatch.renderer.pipelines.drawables import CurveDrawable, Pipeline, SurfaceDrawable
from curvepatch.renderer.pipelines.frame import FrameState
from curvepatch.renderer.pipelines.planning import capped_subdivisions
from curvepatch.renderer.pipelines.control_buffers import LEVELS_UNIFORM, LEVELS_SCREEN, GpuPrimitives, parametric_source


class TessellationPipeline(Pipeline):
    name = "tessellation"

    def uniform_levels(self, subdivisions: int, segments: int) -> dict:
        """Control-stage uniforms for ``segments`` per piece / edge shared by ``subdivisions`` sub-domains."""
        return {"u_level_mode": LEVELS_UNIFORM, "u_level": float(segments), "u_max_level": float(self.cap),
                "u_subdivisions": subdivisions}

    def screen_levels(self, primitives: GpuPrimitives, frame: FrameState, obj, tolerance_px: float) -> dict:
        """Control-stage uniforms for levels from the pixel tolerance, split so that the densest of
        ``primitives`` stays within the cap (:meth:`GpuPrimitives.screen_subdivisions`)."""
        subdivisions = capped_subdivisions(
            primitives.screen_subdivisions(frame.model_view_projection(obj), frame.viewport, tolerance_px, self.cap),
            primitives.count, self.cap, primitives.is_patches)
        return {"u_level_mode": LEVELS_SCREEN, "u_max_level": float(self.cap), "u_subdivisions": subdivisions,
                "u_tolerance_px": tolerance_px}

    def curve_program(self, sizes: dict[str, int]):
        """The Bezier-piece program sized by ``sizes`` (:meth:`GpuPrimitives.curve_defines`)."""
        return self.programs.get(f"tess-curves-{sizes['CURVEPATCH_MAX_POINTS']}", vertex="tess/patch.vert",
                                 tess_control="tess/curve.tesc", tess_evaluation="tess/curve.tese",
                                 geometry="render/stroke.geom", fragment="render/stroke.frag",
                                 defines={"PIECE_CURVE_TABLE": 1, **sizes})

    def parametric_program(self, curve):
        return self.programs.get(f"tess-parametric-{curve!r}", vertex="tess/patch.vert",
                                 tess_control="tess/curve.tesc",
                                 tess_evaluation=parametric_source(curve, "tess/parametric.tese"),
                                 geometry="render/stroke.geom", fragment="render/stroke.frag")

    def surface_program(self, curvature: bool):
        return self.programs.get(f"tess-surface-{curvature}", vertex="tess/patch.vert",
                                 tess_control="tess/patch.tesc", tess_evaluation="tess/patch.tese",
                                 geometry="render/surface.geom", fragment="render/surface.frag",
                                 defines={"CURVATURE": 1} if curvature else None)

    def curves(self, obj) -> "TessCurves":
        return TessCurves(self, obj)

    def surface(self, obj) -> "TessSurface":
        return TessSurface(self, obj)


def _patches_draw(ctx, vao, vertices: int, instances: int) -> None:
    ctx.patch_vertices = 1
    vao.render(moderngl.PATCHES, vertices=vertices, instances=instances)


class TessCurves(CurveDrawable):
    """Bezier pieces as isoline patches (or one expression curve at a planned uniform level)."""

    def __init__(self, pipeline: TessellationPipeline, obj):
        self.pipeline = pipeline
        self.ctx = pipeline.ctx
        self.primitives = GpuPrimitives(self.ctx)
        self.vao: moderngl.VertexArray | None = None
        self.program: moderngl.Program | None = None
        self.update(obj)

    def update(self, obj) -> None:
        self.obj = obj
        self.parametric = self.primitives.update_object_curves(obj)
        program = (self.pipeline.parametric_program(self.parametric) if self.parametric is not None
                   else self.pipeline.curve_program(self.primitives.curve_defines()))
        self.piece_count = 1 if self.parametric is not None else self.primitives.count
        if program is not self.program:
            if self.vao is not None:
                self.vao.release()
            self.program = program
            self.vao = self.ctx.vertex_array(program, [])
        self.world_points = obj.sample_points()

    def draw(self, frame: FrameState, uniforms: dict) -> None:
        pipeline = self.pipeline
        if self.parametric is None and self.primitives.count == 0:
            return
        if frame.uniform_level is not None:
            levels = pipeline.uniform_levels(*pipeline.uniform_split(frame.uniform_level))
        elif self.parametric is not None:
            # No control points to bound in the control stage: a uniform count planned here.
            count = self.parametric.segment_bound(frame.object_tolerance(self.obj, self.world_points))
            subdivisions = capped_subdivisions(subdivisions_for(count, pipeline.cap), 1, pipeline.cap, False)
            count = min(count, subdivisions * pipeline.cap)
            levels = pipeline.uniform_levels(subdivisions, count)
        else:
            levels = pipeline.screen_levels(self.primitives, frame, self.obj, frame.tolerance_px_for(self.obj))
        set_uniforms(self.program, {**uniforms, **levels, "u_piece_count": self.primitives.count})
        if self.parametric is None:
            self.primitives.bind()
        _patches_draw(self.ctx, self.vao, 1 if self.parametric is not None else self.primitives.count,
                      levels["u_subdivisions"])

    def release(self) -> None:
        if self.vao is not None:
            self.vao.release()
            self.vao = None
        self.primitives.release()


class TessSurface(SurfaceDrawable):
    """Bezier patches as quad patches, shaded by the shared surface stages."""

    def __init__(self, pipeline: TessellationPipeline, obj):
        self.pipeline = pipeline
        self.ctx = pipeline.ctx
        self.primitives = GpuPrimitives(self.ctx)
        self.program = pipeline.surface_program(obj.style.shading == "curvature")
        self.vao = self.ctx.vertex_array(self.program, [])
        self.update(obj)

    def update(self, obj) -> None:
        self.obj = obj
        self.primitives.update_patches(obj.patches())
        self.patch_count = self.primitives.count
        self.world_points = obj.sample_points()

    def draw(self, frame: FrameState, uniforms: dict) -> None:
        pipeline = self.pipeline
        if frame.uniform_level is not None:
            levels = pipeline.uniform_levels(*pipeline.uniform_split(frame.uniform_level))
        else:
            levels = pipeline.screen_levels(self.primitives, frame, self.obj, frame.tolerance_px_for(self.obj))
        set_uniforms(self.program, {**uniforms, **levels})
        self.primitives.bind()
        subdivisions = levels["u_subdivisions"]
        _patches_draw(self.ctx, self.vao, self.primitives.count, subdivisions * subdivisions)

    def release(self) -> None:
        self.vao.release()
        self.primitives.release()
