"""The ``"cpu"`` pipeline: geometry tessellates on the CPU, the GPU only rasterizes.

Curves: every exact Bezier piece (``to_bezier()``) is flattened adaptively
(:meth:`geometry.BezierCurve.flatten_parameters`) to a world tolerance of
``tolerance_px`` pixels at the object's nearest depth, and the polyline goes
up with exact tangents. Surfaces: the patches tessellate crack-free
(:meth:`geometry.PatchSet.tessellate` with the same tolerance) into a mesh
with exact normals. Both are redone only when the wanted tolerance leaves
what was built for (:meth:`~renderer.pipelines.planning.Density.covers`), or
the uniform level changes. In uniform mode each piece, span and patch edge gets the
tessellation pipeline's uniform count of equal parameter steps.
"""

from __future__ import annotations

import numpy as np

from curvepatch import geometry
from curvepatch.geometry.tessellate import net_segment_counts

from curvepatch.renderer.gpu.packing import MAX_CURVE_DEGREE, GpuLimitError
from curvepatch.renderer.pipelines.batches import (LineBatch, MeshBatch, line_records, mesh_records, polyline_vertices,
                                                   strip_line_indices)
from curvepatch.renderer.pipelines.drawables import CurveDrawable, Pipeline, SurfaceDrawable
from curvepatch.renderer.pipelines.frame import FrameState
from curvepatch.renderer.pipelines.planning import Density, PlannedDrawable
from curvepatch.renderer.pipelines.control_buffers import GpuPrimitives

#: The cpu pipeline's cap on segments per hair span; a span with no screen-space bound (a control point at or
#: behind the eye) gets it.
HAIR_MAX_SEGMENTS = 64


def require_drawable_degree(degree: int, index: int) -> None:
    """Raise GpuLimitError when Bezier piece ``index`` has a degree above the GPU pipelines' limit
    (:data:`renderer.gpu.packing.MAX_CURVE_DEGREE`): every pipeline draws the same scenes, and flattening
    such a piece on the CPU costs time that grows with the square of its degree per sample."""
    if degree > MAX_CURVE_DEGREE:
        raise GpuLimitError(f"pieces[{index}]: degree {degree} exceeds the limit of {MAX_CURVE_DEGREE} of every "
                            "pipeline; split the curve into pieces of lower degree")


def hair_screen_counts(nets: np.ndarray, frame: FrameState, model: np.ndarray, tolerance_px: float) -> np.ndarray:
    """Segments per cubic span ``(n * spans,)`` that the GPU's control stage would give each span of
    ``nets`` ``(n * spans, 4, 3)`` (:func:`geometry.tessellate.net_segment_counts`, the screen-space Wang bound),
    at most :data:`HAIR_MAX_SEGMENTS`."""
    homogeneous = np.concatenate([nets, np.ones(nets.shape[:2] + (1,))], axis=-1)[:, :, None, :]
    counts = net_segment_counts(homogeneous, tolerance_px, False, frame.projection @ frame.view @ model,
                                frame.viewport)
    counts = np.nan_to_num(counts, nan=float(HAIR_MAX_SEGMENTS))
    return np.clip(np.ceil(counts), 1, HAIR_MAX_SEGMENTS).astype(np.int64)


def family_records(nets: geometry.BezierNets, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stroke records (:func:`batches.line_records`) and GL_LINES indices of a curve family, vectorized over
    all its pieces.

    ``nets``: the family's Bezier pieces grouped by curve
    (:meth:`geometry.CurveFamily.to_bezier`); ``counts``: segments per piece
    (:func:`hair_screen_counts`, or uniform). Points and tangents from the
    Bernstein basis of the pieces' degree and its derivative.
    """
    control, degree = nets.control_points, nets.degree
    first = nets.first_pieces()  # a curve's first piece keeps its t = 0 sample
    samples = counts + first  # later pieces start where the previous one ended
    span_of = np.repeat(np.arange(counts.size), samples)
    offset = np.arange(span_of.size) - np.repeat(np.cumsum(samples) - samples, samples)
    t = (offset + (~first)[span_of]) / counts[span_of]
    points = np.einsum("sk,skd->sd", geometry.bernstein(degree, t), control[span_of])
    tangents = np.einsum("sk,skd->sd", geometry.bernstein_derivative(degree, t), control[span_of])
    strand_of = nets.curve_of_piece[span_of]
    per_strand = np.bincount(strand_of, minlength=nets.curve_count)
    local = np.arange(span_of.size) - (np.cumsum(per_strand) - per_strand)[strand_of]
    along = local / (per_strand[strand_of] - 1)  # 0 and 1 at each strand's ends only
    return line_records(points, along, tangents, strand_of), strip_line_indices(per_strand)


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
    """Stroke records (:func:`batches.line_records`) and GL_LINES indices of the tessellated curves: each
    exact Bezier piece sampled at :func:`_piece_parameters`, with exact tangents; an expression curve (no
    Bezier form) as a polyline with chord tangents."""
    records, lengths = [], []
    for index, curve in enumerate(curves):
        if not curve.has_bezier_form:
            record, _ = polyline_vertices([_parametric_points(curve, density)], [index])
        else:
            pieces = curve.to_bezier()
            # Each piece after the first starts where the previous one ended.
            parameters = [t if k == 0 else t[1:] for k, t in
                          enumerate(_piece_parameters(piece, density) for piece in pieces)]
            points = np.concatenate([piece.evaluate(t) for piece, t in zip(pieces, parameters)])
            tangents = np.concatenate([piece.derivative(t, 1) for piece, t in zip(pieces, parameters)])
            along = np.concatenate([(k + t) / len(pieces) for k, t in enumerate(parameters)])  # 0, 1 at the ends
            record = line_records(points, along, tangents, index)
        records.append(record)
        lengths.append(record.shape[0])
    return np.concatenate(records), strip_line_indices(lengths)


class CpuCurves(PlannedDrawable, CurveDrawable):
    def __init__(self, pipeline: "CpuPipeline", obj):
        self.pipeline = pipeline
        self.batch = LineBatch(pipeline.ctx, pipeline.programs.lines)
        self.update(obj)

    def update(self, obj) -> None:
        self.obj = obj
        if obj.family is not None:
            require_drawable_degree(obj.family.to_bezier().degree, 0)
            self.piece_count = obj.family.piece_count
        else:
            pieces = [piece for c in obj.curves() if c.has_bezier_form for piece in c.to_bezier()]
            for k, piece in enumerate(pieces):
                require_drawable_degree(piece.degree, k)
            self.piece_count = len(pieces) + sum(1 for c in obj.curves() if not c.has_bezier_form)
        self.invalidate()

    def build(self, density: Density, frame: FrameState) -> None:
        family = self.obj.family
        if family is not None:
            nets = family.to_bezier()
            counts = np.full(nets.count, density.level, dtype=np.int64) if density.level is not None else \
                hair_screen_counts(nets.control_points, frame, self.obj.transform.matrix(),
                                   density.tolerance_px(frame, self.obj))
            records, indices = family_records(nets, counts)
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
        self.update(obj)

    def update(self, obj) -> None:
        self.obj = obj
        patches = obj.patches()
        self.patch_set = geometry.PatchSet(patches)
        self.patch_count = len(patches)
        if self.primitives is not None:
            self.primitives.update_patches(patches)
        self.invalidate()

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
