"""The ``"compute"`` pipeline: compute shaders write vertex and index buffers, then an ordinary draw.

For drivers without tessellation shaders. The density is planned first
(how many segments each Bezier piece or patch edge gets: for curve
segments the count the tessellation pipeline's control stage chooses,
Wang's bound on the projected net, computed by that stage's GLSL in
``compute/curve_counts.comp`` and summed into a plan on the CPU;
:meth:`geometry.PatchSet.segment_counts` for patches, which unifies counts
across shared edges so the mesh is crack-free), then a compute shader evaluates
every vertex from the control points in the storage buffers
(``compute/mesh_curves.comp``, ``compute/mesh_patches.comp``,
``compute/mesh_parametric.comp``) and writes the lines/triangles, and the
result is drawn through the same stroke and surface stages as the ``cpu``
pipeline's meshes. The buffers are rebuilt only when the wanted tolerance
leaves what they were built for (:meth:`~renderer.pipelines.planning.Density.covers`),
the uniform level changes, or the object changes
(:class:`~renderer.pipelines.planning.PlannedDrawable`). In uniform mode every
curve piece and patch edge gets ``uniform_level`` segments, as in the
tessellation pipeline.
"""

from __future__ import annotations

import moderngl
import numpy as np

from curvepatch import geometry
from curvepatch import shaders
from curvepatch.geometry.tessellate import curve_numerator

from curvepatch.renderer.gpu.buffers import reserve_buffer, write_buffer
from curvepatch.renderer.gpu.dispatch import run_grid
from curvepatch.renderer.gpu.uniforms import mat4, set_uniforms
from curvepatch.renderer.pipelines.batches import LineBatch, MeshBatch
from curvepatch.renderer.pipelines.control_buffers import LEVELS_SCREEN, GpuPrimitives, parametric_source
from curvepatch.renderer.pipelines.drawables import CurveDrawable, Pipeline, SurfaceDrawable
from curvepatch.renderer.pipelines.frame import FrameState
from curvepatch.geometry.tessellate import MAX_SEGMENTS
from curvepatch.renderer.pipelines.planning import Density, PlannedDrawable

#: Work-group size of the mesh and count kernels (``lib/mesh.glsl``, ``compute/curve_counts.comp``).
WORK_GROUP = 64
BINDING_OUTPUT = shaders.binding("OUTPUT")
BINDING_MESH_INDICES = shaders.binding("MESH_INDICES")
BINDING_MESH_PLAN = shaders.binding("MESH_PLAN")


def dispatch(ctx: moderngl.Context, program, items: int) -> None:
    """Run ``program`` over ``items`` invocations on the dispatch grid (:func:`renderer.gpu.dispatch.run_grid`)
    and wait for its writes."""
    run_grid(program, items, WORK_GROUP)
    ctx.memory_barrier()


class ComputePipeline(Pipeline):
    name = "compute"

    def kernel(self, name: str, source=None, defines: dict | None = None):
        """A compute program (cached by the loader per context and defines)."""
        return shaders.compile_compute(self.ctx, source if source is not None else name, defines)

    def curves(self, obj) -> "ComputeCurves":
        return ComputeCurves(self, obj)

    def surface(self, obj) -> "ComputeSurface":
        return ComputeSurface(self, obj)


class _KernelMesh(PlannedDrawable):
    """A batch filled by a compute kernel, one invocation per vertex. Storage bindings
    (``lib/buffers.glsl``): the object's primitives (:class:`GpuPrimitives`), the vertex records at the
    output binding, the indices and the plan (per primitive: where its vertices and indices go and how
    many)."""

    def __init__(self, pipeline: ComputePipeline, batch, obj):
        self.pipeline = pipeline
        self.ctx = pipeline.ctx
        self.batch = batch
        self.primitives = GpuPrimitives(self.ctx)
        self.plan: moderngl.Buffer | None = None
        self.update(obj)

    def _fill(self, vertices: int, indices: int, uniforms: dict, plan: np.ndarray | None = None) -> None:
        """Size the batch for ``vertices`` records and ``indices`` indices and run :attr:`kernel` over them
        (``plan``: ``(primitives, 4)`` integer rows, with the primitives bound; none for an expression curve)."""
        self.batch.allocate(vertices, indices)
        if plan is not None:
            self.plan = write_buffer(self.ctx, self.plan, plan.astype(np.int32).tobytes())
            self.plan.bind_to_storage_buffer(BINDING_MESH_PLAN)
            self.primitives.bind()
        self.batch.vbo.bind_to_storage_buffer(BINDING_OUTPUT)
        self.batch.ibo.bind_to_storage_buffer(BINDING_MESH_INDICES)
        set_uniforms(self.kernel, uniforms)
        dispatch(self.ctx, self.kernel, vertices)

    def release(self) -> None:
        self.batch.release()
        self.primitives.release()
        if self.plan is not None:
            self.plan.release()


class ComputeCurves(_KernelMesh, CurveDrawable):
    def __init__(self, pipeline: ComputePipeline, obj):
        self.counts: moderngl.Buffer | None = None  # compute/curve_counts.comp's output
        super().__init__(pipeline, LineBatch(pipeline.ctx, pipeline.programs.lines), obj)

    def update(self, obj) -> None:
        self.obj = obj
        self.parametric = self.primitives.update_object_curves(obj)
        if self.parametric is None:
            self.kernel = self.pipeline.kernel("compute/mesh_curves.comp", defines=self.primitives.curve_defines())
        else:
            self.kernel = self.pipeline.kernel(
                None, parametric_source(self.parametric, "compute/mesh_parametric.comp"))
        self.piece_count = 1 if self.parametric is not None else self.primitives.count
        self.invalidate()

    def build(self, density: Density, frame: FrameState) -> None:
        if self.parametric is not None:
            count = density.level or min(self.parametric.segment_bound(density.tolerance), MAX_SEGMENTS * 16)
            self._fill(count + 1, 2 * count, {"u_segments": count})
            return
        if density.level is not None:
            counts = np.full(self.primitives.count, density.level, dtype=np.int64)
        else:
            # The counts the tessellation pipeline's control stage chooses (screen-space Wang bound, the same
            # GLSL on the GPU), so both pipelines sample the same parameters; where it has none (behind the
            # eye, weights <= 0), the object-space bound at the object tolerance.
            counts = self._screen_counts(frame, density.tolerance_px(frame, self.obj))
            fallback = np.ceil(np.sqrt(curve_numerator(np.maximum(self.primitives.bounds, 0.0)) / density.tolerance))
            counts = np.where(np.isfinite(counts), np.ceil(counts), fallback)
            counts = np.clip(counts, 1, MAX_SEGMENTS).astype(np.int64)
        first_vertex = np.concatenate([[0], np.cumsum(counts + 1)[:-1]])
        first_line = np.concatenate([[0], np.cumsum(counts)[:-1]])
        vertices = int(first_vertex[-1] + counts[-1] + 1)
        self._fill(vertices, int(2 * counts.sum()), {"u_piece_count": self.primitives.count, "u_vertex_count": vertices},
                   np.stack([first_vertex, counts, first_line, self.primitives.curve_of_piece], axis=1))

    def _screen_counts(self, frame: FrameState, tolerance_px: float) -> np.ndarray:
        """Per-piece screen-space counts from ``compute/curve_counts.comp``, the control stage's own GLSL run
        as a kernel (its CPU mirror, :func:`geometry.tessellate.net_segment_counts`, is too slow per frame for
        hair-sized objects). NaN where no screen-space bound exists, as there: a control point behind the eye,
        or a piece with a weight <= 0 that is not wholly in front of it."""
        count = self.primitives.count
        self.counts = reserve_buffer(self.ctx, self.counts, 4 * count)
        kernel = self.pipeline.kernel("compute/curve_counts.comp", defines=self.primitives.curve_defines())
        self.primitives.bind()
        self.counts.bind_to_storage_buffer(BINDING_OUTPUT)
        set_uniforms(kernel, {**frame.common_uniforms(), "u_model": mat4(self.obj.transform.matrix()),
                              "u_level_mode": LEVELS_SCREEN, "u_tolerance_px": float(tolerance_px),
                              "u_piece_count": count})
        dispatch(self.ctx, kernel, count)
        counts = np.frombuffer(self.counts.read(size=4 * count), dtype=np.float32).astype(np.float64)
        return np.where(counts < 0.0, np.nan, counts)

    def draw(self, frame: FrameState, uniforms: dict) -> None:
        if self.parametric is None and self.primitives.count == 0:
            return
        self.refresh(frame)
        self.batch.draw(uniforms)

    def release(self) -> None:
        super().release()
        if self.counts is not None:
            self.counts.release()


class ComputeSurface(_KernelMesh, SurfaceDrawable):
    def __init__(self, pipeline: ComputePipeline, obj):
        self.kernel = pipeline.kernel("compute/mesh_patches.comp")
        super().__init__(pipeline, MeshBatch(pipeline.ctx, pipeline.programs.mesh(obj.style.shading == "curvature")),
                         obj)

    def update(self, obj) -> None:
        self.obj = obj
        patches = obj.patches()
        self.patch_set = geometry.PatchSet(patches)
        self.primitives.update_patches(patches)
        self.patch_count = len(patches)
        self.invalidate()

    def build(self, density: Density, frame: FrameState) -> None:
        counts = np.clip(density.patch_counts(self.patch_set), 1, MAX_SEGMENTS).astype(np.int64)
        per_patch = (counts[:, 0] + 1) * (counts[:, 1] + 1)
        quads = counts[:, 0] * counts[:, 1]
        first_vertex = np.concatenate([[0], np.cumsum(per_patch)[:-1]])
        first_quad = np.concatenate([[0], np.cumsum(quads)[:-1]])
        vertices = int(per_patch.sum())
        self._fill(vertices, int(6 * quads.sum()), {"u_patch_count": self.patch_count, "u_vertex_count": vertices},
                   np.stack([first_vertex, counts[:, 0], counts[:, 1], first_quad], axis=1))

    def draw(self, frame: FrameState, uniforms: dict) -> None:
        self.refresh(frame)
        self.primitives.bind()  # the curvature colour reads the patches per pixel
        self.batch.draw(uniforms)
