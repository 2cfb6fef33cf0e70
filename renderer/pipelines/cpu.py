"""The ``"cpu"`` pipeline: geometry tessellates on the CPU, the GPU only rasterizes.

Curves: every exact Bezier piece (``to_bezier()``) is flattened adaptively
(:meth:`geometry.BezierCurve.flatten_parameters`) to a world tolerance of
``tolerance_px`` pixels at the object's nearest depth, and the polyline goes
up with exact tangents. Surfaces: the patches tessellate crack-free
(:meth:`geometry.PatchSet.tessellate` with the same tolerance) into a mesh
with exact normals. Both are redone only when the camera's scale moves the
tolerance outside ``[0.5, 1]`` of what was built, or the uniform level
changes. In uniform mode each piece, span and patch edge gets the
tessellation pipeline's uniform count of equal parameter steps.
"""

from __future__ import annotations

import numpy as np

from curvepatch import geometry
from curvepatch.geometry.tessellate import net_segment_counts

from curvepatch.renderer.scene.overlays import to_3d
from curvepatch.renderer.pipelines.base import (CurveDrawable, Density, FrameState, LineBatch, MeshBatch, Pipeline, PlannedDrawable, SurfaceDrawable,
                   mesh_records, polyline_vertices)
from curvepatch.renderer.pipelines.control_buffers import GpuPrimitives

#: The cpu pipeline's cap on segments per hair span; a span with no screen-space bound (a control point at or
#: behind the eye) gets it.
HAIR_MAX_SEGMENTS = 64


def hair_screen_counts(nets: np.ndarray, frame: FrameState, model: np.ndarray, tolerance_px: float) -> np.ndarray:
    """Segments per cubic span ``(n * spans,)`` that the GPU's control stage would give each span of
    ``nets`` ``(n * spans, 4, 3)`` (:func:`geometry.tessellate.net_segment_counts`, the screen-space Wang bound),
    at most :data:`HAIR_MAX_SEGMENTS`."""
    homogeneous = np.concatenate([nets, np.ones(nets.shape[:2] + (1,))], axis=-1)[:, :, None, :]
    counts = net_segment_counts(homogeneous, tolerance_px, False, frame.projection @ frame.view @ model,
                                frame.viewport)
    counts = np.nan_to_num(counts, nan=float(HAIR_MAX_SEGMENTS))
    return np.clip(np.ceil(counts), 1, HAIR_MAX_SEGMENTS).astype(np.int64)


def hair_records(nets: np.ndarray, strand_count: int, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Records and GL_LINES indices of hair strands, vectorized over all spans.

    ``nets``: the strands' cubic spans ``(strand_count * spans, 4, 3)``,
    strand-major (:meth:`geometry.HairStrands.to_bezier_control_points`);
    ``counts``: segments per span (:func:`hair_screen_counts`, or uniform).
    Points from the Bernstein basis, tangents from the hodograph.
    """
    spans = nets.shape[0] // strand_count
    first = (np.arange(counts.size) % spans) == 0  # a strand's first span keeps its t = 0 sample
    samples = counts + first  # later spans start where the previous one ended
    span_of = np.repeat(np.arange(counts.size), samples)
    offset = np.arange(span_of.size) - np.repeat(np.cumsum(samples) - samples, samples)
    t = (offset + (~first)[span_of]) / counts[span_of]
    basis = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t ** 2 * (1 - t), t ** 3], axis=1)
    points = np.einsum("sk,skd->sd", basis, nets[span_of])
    hodograph = 3.0 * np.diff(nets, axis=1)
    quadratic = np.stack([(1 - t) ** 2, 2 * t * (1 - t), t ** 2], axis=1)
    tangents = np.einsum("sk,skd->sd", quadratic, hodograph[span_of])
    strand_of = span_of // spans
    per_strand = np.bincount(strand_of, minlength=strand_count)
    start = np.cumsum(per_strand) - per_strand
    local = np.arange(span_of.size) - start[strand_of]
    record = np.zeros((span_of.size, 8), dtype=np.float32)
    record[:, :3] = points
    record[:, 3] = local / (per_strand[strand_of] - 1)  # 0 and 1 at each strand's ends only
    record[:, 4:7] = tangents
    record[:, 7] = strand_of.astype(np.int32).view(np.float32)
    starts = np.nonzero(local < per_strand[strand_of] - 1)[0]
    indices = np.stack([starts, starts + 1], axis=1).reshape(-1).astype(np.int32)
    return record, indices


def _piece_parameters(piece, density: Density) -> np.ndarray:
    """Parameters in [0, 1] at which a Bezier piece is sampled: ``level`` equal steps, or adaptive."""
    if density.level is not None:
        return np.linspace(0.0, 1.0, density.level + 1)
    return piece.flatten_parameters(density.tolerance)


def _parametric_points(curve, density: Density) -> np.ndarray:
    """Polyline of an expression curve: ``level`` equal steps over its domain, or its adaptive flattening."""
    if density.level is not None:
        lo, hi = curve.domain
        return curve.evaluate(np.linspace(lo, hi, density.level + 1))
    return curve.flatten(density.tolerance)


def curve_records(curves, density: Density) -> tuple[np.ndarray, np.ndarray]:
    """Vertex records and GL_LINES indices of the tessellated curves (see :func:`base.polyline_vertices`)."""
    records, indices, base = [], [], 0
    for index, curve in enumerate(curves):
        if isinstance(curve, geometry.ParametricCurve):
            # No Bezier form: tangents from the chords.
            record, index_pairs = polyline_vertices([_parametric_points(curve, density)], [index])
            records.append(record)
            indices.append(index_pairs + base)
            base += record.shape[0]
            continue
        pieces = curve.to_bezier()
        for k, piece in enumerate(pieces):
            t = _piece_parameters(piece, density)
            if k:
                t = t[1:]  # the previous piece ended here
            point = to_3d(piece.evaluate(t))
            tangent = to_3d(piece.derivative(t, 1))
            record = np.zeros((t.size, 8), dtype=np.float32)
            record[:, :3] = point
            record[:, 3] = (k + t) / len(pieces)  # 0 and 1 exactly at the curve's ends only
            record[:, 4:7] = tangent
            record[:, 7] = np.array([index], dtype=np.int32).view(np.float32)[0]
            records.append(record)
        n = sum(r.shape[0] for r in records) - base
        segment = np.arange(n - 1, dtype=np.int32) + base
        indices.append(np.stack([segment, segment + 1], axis=1).reshape(-1))
        base += n
    return np.concatenate(records), np.concatenate(indices)


class CpuCurves(PlannedDrawable, CurveDrawable):
    def __init__(self, pipeline: "CpuPipeline", obj):
        self.pipeline = pipeline
        self.batch = LineBatch(pipeline.ctx, pipeline.programs.lines)
        self.updated(obj)

    def updated(self, obj) -> "CpuCurves":
        self.obj = obj
        if isinstance(obj.geometry, geometry.HairStrands):
            self.piece_count = len(obj.geometry) * obj.geometry.segments_per_strand
        else:
            self.piece_count = sum(1 if isinstance(c, geometry.ParametricCurve) else len(c.to_bezier())
                                   for c in obj.curves())
        self.invalidate()
        return self

    def build(self, density: Density, frame: FrameState) -> None:
        strands = self.obj.geometry
        if isinstance(strands, geometry.HairStrands):
            nets = strands.to_bezier_control_points()
            counts = np.full(nets.shape[0], density.level, dtype=np.int64) if density.level is not None else \
                hair_screen_counts(nets, frame, self.obj.transform.matrix(), density.tolerance_px(frame, self.obj))
            records, indices = hair_records(nets, len(strands), counts)
        else:
            records, indices = curve_records(self.obj.curves(), density)
        self.batch.set_records(records, indices)

    def draw(self, frame: FrameState, uniforms: dict) -> None:
        self.refresh(frame)
        self.batch.draw(uniforms)

    def release(self) -> None:
        self.batch.release()


class CpuSurface(PlannedDrawable, SurfaceDrawable):
    def __init__(self, pipeline: "CpuPipeline", obj):
        self.pipeline = pipeline
        curvature = obj.style.shading == "curvature"
        self.batch = MeshBatch(pipeline.ctx, pipeline.programs.mesh(curvature))
        # The curvature colour evaluates the patches per pixel from their control points.
        self.primitives = GpuPrimitives(pipeline.ctx) if curvature else None
        self.updated(obj)

    def updated(self, obj) -> "CpuSurface":
        self.obj = obj
        patches = obj.patches()
        self.patch_set = geometry.PatchSet(patches)
        self.patch_count = len(patches)
        if self.primitives is not None:
            self.primitives.update_patches(patches)
        self.invalidate()
        return self

    def build(self, density: Density, frame: FrameState) -> None:
        counts = density.patch_counts(self.patch_set)
        mesh = self.patch_set.tessellate_counts(counts)
        patch_ids = np.repeat(np.arange(len(counts)), (counts[:, 0] + 1) * (counts[:, 1] + 1))
        self.batch.set_records(mesh_records(mesh.positions, mesh.normals, mesh.uvs, patch_ids), mesh.triangles)

    def draw(self, frame: FrameState, uniforms: dict) -> None:
        self.refresh(frame)
        if self.primitives is not None:
            self.primitives.bind()
        self.batch.draw(uniforms)

    def release(self) -> None:
        self.batch.release()
        if self.primitives is not None:
            self.primitives.release()


class CpuPipeline(Pipeline):
    name = "cpu"

    def curves(self, obj) -> CpuCurves:
        return CpuCurves(self, obj)

    def surface(self, obj) -> CpuSurface:
        return CpuSurface(self, obj)
