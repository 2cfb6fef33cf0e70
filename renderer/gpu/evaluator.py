"""GPU evaluation of curves and patches: compute kernels and captured tessellation.

``GpuEvaluator(ctx, precision="float32")`` evaluates many curves or patches
in one dispatch from the storage buffers of :mod:`renderer.gpu.packing`:

* ``method="compute"``: ``shaders/compute/curves.comp`` / ``patches.comp``
  evaluate at per-sample parameters into a storage buffer.
* ``method="tessellation"``: the evaluation shaders the renderer draws with
  (``shaders/tess/*.tese``, built with ``CAPTURE``) run over a uniform
  tessellation and append what they computed, together with the
  ``gl_TessCoord`` they used, to a storage buffer. The requested parameters
  must lie on that grid (``k / N``); :meth:`GpuEvaluator.tessellate_patches`
  and :meth:`GpuEvaluator.tessellate_curves` return the raw capture instead,
  so a CPU reference can be evaluated at exactly the GPU's parameters.

Parameters: a curve's ``t`` lies in its own domain (``normalized=True``
maps ``[0, 1]`` onto each domain instead); a piecewise curve (a spline) is
evaluated on the piece that holds ``t``, at the local parameter
``(t - b_j) / (b_(j+1) - b_j)`` rounded to the working precision.
Patches and B-spline surfaces take ``(u, v)`` in their own domains.

Programs are sized for the data (:func:`renderer.gpu.packing.curve_program_defines`,
:func:`renderer.gpu.packing.patch_program_defines`: bicubic-or-lower patches
get tables a quarter the size, which JIT and run faster with the same bits).

Limits and fallbacks: degrees above :data:`renderer.gpu.packing.MAX_CURVE_DEGREE`
(31) or :data:`renderer.gpu.packing.MAX_PATCH_DEGREE` (7 per direction) and
data of more than 3 coordinates raise :class:`GpuLimitError` naming the
limit; there is no silent CPU fallback. Buffers larger than the driver's
storage-block limit are split into batches. Empty inputs give empty results.
Every output is initialised to NaN and checked after the dispatch, so a
thread that failed to write is an error, never a silent NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from curvepatch.geometry import GeometryError
from curvepatch.geometry.validation import as_float_array, as_int, as_parameter, positive_scalar, require_finite
from curvepatch.geometry.tessellate import EDGES
from curvepatch.shaders import compile_compute, compile_program, preprocess

from curvepatch.renderer.gpu.context import gl_info, make_current
from curvepatch.renderer.gpu.packing import (
    GpuLimitError,
    PackedPrimitives,
    common_dimension,
    curve_layout,
    curve_program_defines,
    group_by_breakpoints,
    locate,
    pack_patches,
    pack_segments,
    patch_program_defines,
    precision_dtype,
    surface_layout,
)
from curvepatch.renderer.gpu.levels import fixed_split, patch_counts, safe_level, segment_count, subdivisions_for

METHODS = ("compute", "tessellation")
#: Finest tessellation grid ``N`` that ``method="tessellation"`` searches for the requested parameters.
MAX_GRID = 4096
#: Largest number of work groups along one dispatch axis that GL guarantees.
_MAX_GROUPS = 65535


@dataclass(frozen=True)
class TessellationCapture:
    """What the tessellation evaluation stage computed, one row per distinct vertex.

    ``primitive``: index into ``packed`` (segment or patch); ``subdomain``:
    instance (sub-domain) index; ``tess_coord``: ``gl_TessCoord.xy``;
    ``parameters``: what was evaluated (patches ``(u, v)``, curves ``t`` in
    column 0, the segment's own parameter); ``positions`` ``(N, d)``;
    ``vectors``: unit normals (patches) or ``dC/dt`` (curves), ``(N, 3)`` /
    ``(N, d)``; ``packed``: the data drawn (unpack it for a CPU reference);
    ``subdivisions`` and ``level``: the draw's ``S`` and its segments per
    piece / edge in all (for a tolerance-driven capture: the cap, the levels
    being the GPU's own).
    """

    primitive: np.ndarray
    subdomain: np.ndarray
    tess_coord: np.ndarray
    parameters: np.ndarray
    positions: np.ndarray
    vectors: np.ndarray
    packed: PackedPrimitives
    subdivisions: int
    level: int

    def edge_rows(self, primitive: int, edge: str) -> np.ndarray:
        """Indices of the rows of patch ``primitive`` on ``edge`` (``"u0"``, ``"v0"``, ``"u1"``, ``"v1"``:
        ``u`` or ``v`` exactly 0 or 1, as :data:`geometry.tessellate.EDGES` names them)."""
        if edge not in EDGES:
            raise GeometryError(f"edge: expected one of {EDGES}, got {edge!r}")
        column = 0 if edge[0] == "u" else 1
        on_edge = self.parameters[:, column] == (0.0 if edge[1] == "0" else 1.0)
        return np.flatnonzero((self.primitive == primitive) & on_edge)


def _patch_list(patches) -> list:
    """A PatchSet's patches, or the given sequence as a list."""
    if hasattr(patches, "patches") and not isinstance(patches, (list, tuple)):
        return list(patches.patches)
    return list(patches)


def _record_uniforms(packed: PackedPrimitives, records: tuple[int, ...]) -> dict:
    """``compute/patches.comp`` uniforms writing the consecutive ``records`` (0 S, 1 dS/du, 2 dS/dv,
    3 normal) of every sample."""
    if list(records) != list(range(records[0], records[0] + len(records))) or not 0 <= records[0] <= records[-1] <= 3:
        raise ValueError(f"records: expected consecutive record numbers in 0..3, got {records!r}")
    return {"u_normals": int(packed.dimension == 3), "u_first_record": records[0], "u_record_count": len(records)}


def _is_parametric(curve) -> bool:
    return hasattr(curve, "glsl") and hasattr(curve, "glsl_expressions")


class GpuEvaluator:
    """Evaluate curves and patches on the GPU of ``ctx`` (a moderngl context, GL >= 4.3).

    ``precision``: ``"float32"`` or ``"float64"`` (needs fp64 in the driver;
    GLSL has no double sin/cos, so parametric expression curves are float32
    only). ``work_group_size``: compute threads per group.
    ``max_buffer_bytes``: cap on any one storage buffer (default: the
    driver's ``GL_MAX_SHADER_STORAGE_BLOCK_SIZE``); larger work is batched.
    """

    def __init__(self, ctx: moderngl.Context, precision: str = "float32", work_group_size: int = 64,
                 max_buffer_bytes: int | None = None):
        self.ctx = ctx
        self.dtype = precision_dtype(precision)
        self.precision = precision
        self.info = gl_info(ctx)
        if precision == "float64" and not self.info.fp64:
            raise GpuLimitError(f"precision: this driver ({self.info.renderer}) has no double-precision shaders")
        self.work_group_size = as_int(work_group_size, "work_group_size", minimum=1,
                                      maximum=self.info.max_work_group_invocations)
        limit = self.info.max_shader_storage_block_size
        self.max_buffer_bytes = limit if max_buffer_bytes is None else min(limit, as_int(max_buffer_bytes, "max_buffer_bytes", minimum=256))
        self.level_cap = safe_level(self.info)
        self._real_size = np.dtype(self.dtype).itemsize
        self._capture_framebuffer = None

    # -- shared plumbing -------------------------------------------------------------------------
    def _defines(self, **extra) -> dict:
        defines = {"CURVEPATCH_WORK_GROUP_SIZE": self.work_group_size}
        if self.precision == "float64":
            defines["CURVEPATCH_FLOAT64"] = None
        defines.update(extra)
        return defines

    def _dispatch(self, shader, count: int) -> None:
        groups = -(-count // self.work_group_size)
        width = min(groups, _MAX_GROUPS)
        shader.run(width, -(-groups // width), 1)

    def _poison(self, slots: int) -> None:
        """Fill the first ``slots`` vec4 slots of the buffer bound at binding 2 with NaN (all bits set)."""
        shader = compile_compute(self.ctx, "compute/poison.comp")
        shader["u_slot_count"].value = slots
        groups = -(-slots // 256)
        width = min(groups, _MAX_GROUPS)
        shader.run(width, -(-groups // width), 1)
        self.ctx.memory_barrier()

    def _sample_batches(self, packed: PackedPrimitives, primitive: np.ndarray, per_batch: int):
        """Yield ``(indices, local_packed, local_primitive)`` batches that fit the buffer limit.

        ``primitive`` holds one primitive index per item (a sample, or a row
        of samples sharing parameters); items are split by primitive chunks
        whose control points fit one buffer, then into runs of at most
        ``per_batch`` items.
        """
        point_bytes = 4 * self._real_size
        max_points = self.max_buffer_bytes // point_bytes
        first = packed.table[:, 0].astype(np.int64)
        counts = np.diff(np.append(first, packed.control_points.shape[0]))
        if counts.max(initial=0) > max_points:
            raise GpuLimitError(f"one primitive's control points exceed the buffer limit of {self.max_buffer_bytes} bytes")
        # Primitive chunks: greedy runs of whole primitives under max_points.
        if counts.sum() <= max_points:
            chunk_starts = [0, packed.count]
            chunk_of = np.zeros(packed.count, dtype=np.int64)
        else:
            chunk_of = np.zeros(packed.count, dtype=np.int64)
            chunk_starts = [0]
            total = 0
            for k, c in enumerate(counts):
                if total + c > max_points:
                    chunk_starts.append(k)
                    total = 0
                chunk_of[k] = len(chunk_starts) - 1
                total += c
            chunk_starts.append(packed.count)
        if len(chunk_starts) == 2:
            groups = [(0, packed.count, np.arange(primitive.size))]
        else:
            item_chunk = chunk_of[primitive]
            order = np.argsort(item_chunk, kind="stable")
            bounds = np.searchsorted(item_chunk[order], np.arange(len(chunk_starts)))
            groups = [(chunk_starts[c], chunk_starts[c + 1], order[bounds[c] : bounds[c + 1]])
                      for c in range(len(chunk_starts) - 1)]
        for lo, hi, members in groups:
            if members.size == 0:
                continue
            point_lo = int(first[lo])
            point_hi = int(first[hi]) if hi < packed.count else packed.control_points.shape[0]
            if lo == 0 and hi == packed.count:
                local = packed
            else:
                table = packed.table[lo:hi].copy()
                table[:, 0] -= point_lo
                local = PackedPrimitives(table, packed.control_points[point_lo:point_hi], packed.dimension, packed.max_degree)
            for start in range(0, members.size, per_batch):
                indices = members[start : start + per_batch]
                yield indices, local, primitive[indices] - lo

    def _max_samples(self, record_bytes: int) -> int:
        """Samples whose outputs fit one buffer and whose dispatch fits the work-group grid."""
        return max(1, min(self.max_buffer_bytes // record_bytes, _MAX_GROUPS * _MAX_GROUPS * self.work_group_size // 2))

    def _dispatch_batch(self, shader, local: PackedPrimitives, primitive: np.ndarray, parameters: np.ndarray,
                        samples: int, records: int, uniforms: dict, into: np.ndarray | None = None) -> np.ndarray:
        """One dispatch over ``samples`` samples; returns their ``(samples, records, 4)`` outputs.

        ``into``: a C-contiguous array of the working precision with room for
        exactly those outputs, read back in place (no intermediate copy).

        The output buffer is reserved on the GPU (``ctx.buffer(reserve=...)``)
        and filled with NaN there by ``compute/poison.comp``, not uploaded
        from the host: a thread that does not write leaves NaN, which the
        callers check. (The pass is ~15x faster on llvmpipe than
        ``Buffer.clear`` with a NaN chunk, which fills on the CPU.)
        """
        output_bytes = samples * records * 4 * self._real_size
        buffers = [
            self.ctx.buffer(np.ascontiguousarray(local.table, dtype=np.int32)),
            self.ctx.buffer(np.ascontiguousarray(local.control_points)),
            self.ctx.buffer(reserve=output_bytes),
            self.ctx.buffer(np.ascontiguousarray(primitive, dtype=np.int32)),
            self.ctx.buffer(np.ascontiguousarray(parameters, dtype=self.dtype)),
        ]
        try:
            for binding, buffer in enumerate(buffers):
                buffer.bind_to_storage_buffer(binding)
            self._poison(output_bytes // 16)
            shader["u_sample_count"].value = samples
            for name, value in uniforms.items():
                if name in shader:
                    shader[name].value = value
            self._dispatch(shader, samples)
            self.ctx.memory_barrier()
            if into is not None:
                buffers[2].read_into(into)
                return into
            return np.frombuffer(buffers[2].read(), dtype=self.dtype).reshape(samples, records, 4)
        finally:
            for buffer in buffers:
                buffer.release()

    @staticmethod
    def _check_written(out: np.ndarray, count: int) -> None:
        """Raise if any sample's outputs (``out`` ``(count, ...)``) still hold the NaN poison."""
        # A NaN anywhere makes the sum NaN, so a finite sum proves every output written without a
        # boolean array the size of the outputs; a non-finite sum (NaN, or overflow) takes the exact check.
        if np.isfinite(out.sum()):
            return
        unwritten = np.isnan(out.reshape(count, -1)).any(axis=1)
        if unwritten.any():
            raise RuntimeError(
                f"GPU kernel left {int(unwritten.sum())} of {count} outputs unwritten (first: sample "
                f"{int(np.argmax(unwritten))}); the driver did not run every thread"
            )

    def _run_kernel(self, shader, packed, primitive, parameters, records: int, uniforms: dict) -> np.ndarray:
        """Dispatch ``shader`` over samples; returns ``(count, records, 4)`` outputs in the working precision.

        One primitive index and one parameter entry per sample.
        """
        count = primitive.size
        out = np.empty((count, records, 4), dtype=self.dtype)
        if count == 0:
            return out
        make_current(self.ctx)
        per_batch = self._max_samples(4 * self._real_size * records)
        for indices, local, local_primitive in self._sample_batches(packed, primitive, per_batch):
            out[indices] = self._dispatch_batch(shader, local, local_primitive, parameters[indices], indices.size,
                                                records, {**uniforms, "u_shared_parameters": 0})
        self._check_written(out, count)
        return out

    def _run_shared_kernel(self, shader, packed, row_primitive, parameters, records: int, uniforms: dict) -> np.ndarray:
        """Dispatch ``shader`` over every row primitive at every one of the shared ``parameters``.

        ``row_primitive`` ``(rows,)`` indexes ``packed``; ``parameters``
        ``(K, ...)`` in the working precision are uploaded once per batch and
        shared by all rows (``u_shared_parameters = K``, ``lib/samples.glsl``).
        Returns ``(rows, K, records, 4)`` in the working precision.
        """
        rows, k = row_primitive.size, parameters.shape[0]
        out = np.empty((rows, k, records, 4), dtype=self.dtype)
        if rows == 0 or k == 0:
            return out
        make_current(self.ctx)
        max_samples = self._max_samples(4 * self._real_size * records)
        columns = min(k, max_samples)
        for column_lo in range(0, k, columns):
            shared = parameters[column_lo : column_lo + columns]
            width = shared.shape[0]
            for indices, local, local_primitive in self._sample_batches(packed, row_primitive, max(1, max_samples // width)):
                settings = {**uniforms, "u_shared_parameters": width}
                first, last = int(indices[0]), int(indices[-1])
                if width == k and last - first + 1 == indices.size and np.all(np.diff(indices) == 1):
                    # Whole consecutive rows: read straight into the result.
                    self._dispatch_batch(shader, local, local_primitive, shared, indices.size * width, records, settings,
                                         into=out[first : last + 1])
                    continue
                values = self._dispatch_batch(shader, local, local_primitive, shared, indices.size * width, records, settings)
                out[indices, column_lo : column_lo + width] = values.reshape(indices.size, width, records, 4)
        self._check_written(out, rows * k)
        return out

    # -- Bezier segments at explicit (segment, local t) ----------------------------------------------
    def segment_values(self, packed: PackedPrimitives, segment: np.ndarray, local_t: np.ndarray, order: int = 0) -> np.ndarray:
        """``order``-th derivatives of packed segments at their local parameters: ``(k, dimension)``.

        ``segment`` ``(k,)`` indexes ``packed``; ``local_t`` ``(k,)`` in [0, 1]
        (rounded to the working precision before use).
        """
        order = as_int(order, "order", minimum=0, maximum=8)
        segment = np.asarray(segment, dtype=np.int64).reshape(-1)
        local_t = np.asarray(local_t, dtype=np.float64).reshape(-1)
        if segment.size == 0:
            return np.zeros((0, packed.dimension))
        make_current(self.ctx)
        shader = compile_compute(
            self.ctx, "compute/curves.comp",
            self._defines(**curve_program_defines(packed.max_degree), CURVEPATCH_MAX_ORDER=max(order, 1)),
        )
        out = self._run_kernel(shader, packed, segment, local_t.astype(self.dtype), 1, {"u_order": order})
        return out[:, 0, : packed.dimension].astype(np.float64)

    # -- curves --------------------------------------------------------------------------------------
    def _curve_parameters(self, t, normalized: bool):
        t = require_finite(as_float_array(t, "t"), "t")
        if t.ndim != 1:
            raise GeometryError(f"t: expected a 1D array of parameters, got shape {t.shape}")
        if normalized:
            t = as_parameter(t, (0.0, 1.0), "t")
        return t

    def _curve_samples(self, layout, t: np.ndarray, normalized: bool):
        """Per (curve, t): piece index (into layout.pieces), local parameter, 1 / piece width."""
        n_curves, k = len(layout.breakpoints), t.size
        piece = np.zeros((n_curves, k), dtype=np.int64)
        local = np.zeros((n_curves, k))
        scale = np.zeros((n_curves, k))
        for members in group_by_breakpoints(layout.breakpoints).values():
            cuts = layout.breakpoints[members[0]]
            lo, hi = layout.domains[members[0]]
            params = lo + (hi - lo) * t if normalized else as_parameter(t, (lo, hi), "t")
            index, s, inverse_width = locate(cuts, params)
            rows = np.asarray(members)
            piece[rows] = layout.first_piece[rows, None] + index[None, :]
            local[rows] = s[None, :]
            scale[rows] = inverse_width[None, :]
        return piece, local, scale

    def curve_samples(self, curves, t, normalized: bool = False):
        """How the GPU sees ``curves`` at ``t``: ``(packed, piece, local, scale)``.

        ``packed``: the curves' Bezier pieces as uploaded (rounded to the
        working precision); ``piece`` ``(n_curves, len(t))``: the piece index of
        each sample; ``local``: its parameter on that piece, rounded as the GPU
        reads it; ``scale``: ``1 / piece width`` (derivative of order ``k``
        picks up ``scale**k``). Non-parametric curves only.
        """
        t = self._curve_parameters(t, normalized)
        layout = curve_layout(list(curves))
        packed = pack_segments(layout.pieces, self.precision)
        piece, local, scale = self._curve_samples(layout, t, normalized)
        return packed, piece, local.astype(self.dtype).astype(np.float64), scale

    def _evaluate_curves(self, curves, t, order: int, method: str, normalized: bool) -> np.ndarray:
        if method not in METHODS:
            raise GeometryError(f"method: expected one of {METHODS}, got {method!r}")
        curves = list(curves)
        t = self._curve_parameters(t, normalized)
        if not curves:
            return np.zeros((0, t.size, 0))
        dimension = common_dimension({c.dimension for c in curves}, "curves")
        out = np.zeros((len(curves), t.size, dimension))
        parametric = [k for k, c in enumerate(curves) if _is_parametric(c)]
        bezier = [k for k, c in enumerate(curves) if not _is_parametric(c)]
        for k in parametric:
            out[k] = self._evaluate_parametric(curves[k], t, order, method, normalized)
        if bezier and t.size:
            layout = curve_layout([curves[k] for k in bezier])
            if method == "compute" and self._shared_layout(layout):
                out[bezier] = self._shared_curve_values(layout, t, order, normalized)
                return out
            packed, piece, local, scale = self.curve_samples([curves[k] for k in bezier], t, normalized)
            if method == "compute":
                values = self.segment_values(packed, piece.reshape(-1), local.reshape(-1), order)
            else:
                values = self._segment_values_by_tessellation(packed, piece.reshape(-1), local.reshape(-1), order)
            out[bezier] = values.reshape(len(bezier), t.size, dimension) * (scale**order)[..., None]
        return out

    def _shared_curve_values(self, layout, t: np.ndarray, order: int, normalized: bool) -> np.ndarray:
        """``(n, len(t), d)``: curves of one Bezier piece each over one breakpoint array, evaluated
        with the shared-parameter dispatch (one array of local parameters for every curve)."""
        packed = pack_segments(layout.pieces, self.precision)
        lo, hi = layout.domains[0]
        params = lo + (hi - lo) * t if normalized else as_parameter(t, (lo, hi), "t")
        _, local, inverse_width = locate(layout.breakpoints[0], params)
        make_current(self.ctx)
        shader = compile_compute(
            self.ctx, "compute/curves.comp",
            self._defines(**curve_program_defines(packed.max_degree), CURVEPATCH_MAX_ORDER=max(order, 1)),
        )
        raw = self._run_shared_kernel(shader, packed, layout.first_piece, local.astype(self.dtype), 1, {"u_order": order})
        return raw[:, :, 0, : packed.dimension].astype(np.float64) * (inverse_width**order)[None, :, None]

    def evaluate_curves(self, curves, t, method: str = "compute", normalized: bool = False) -> np.ndarray:
        """Points of every curve at every ``t``: ``(n_curves, len(t), d)``.

        ``curves``: any :class:`geometry.Curve` kinds of one dimension (<= 3),
        mixed degrees; :class:`geometry.ParametricCurve` is compiled from its
        GLSL. ``t``: 1D, in each curve's domain (or ``[0, 1]`` with ``normalized``).
        """
        return self._evaluate_curves(curves, t, 0, method, normalized)

    def curve_derivatives(self, curves, t, order: int = 1, method: str = "compute", normalized: bool = False) -> np.ndarray:
        """``d^order C / dt^order`` of every curve at every ``t``: ``(n_curves, len(t), d)``.

        Derivatives are with respect to the curve's own parameter (chain rule
        through the piece mapping). ``method="tessellation"`` captures first
        derivatives only.
        """
        order = as_int(order, "order", minimum=1, maximum=8)
        if method == "tessellation" and order != 1:
            raise GeometryError("order: the tessellation stage captures first derivatives only; use method='compute'")
        return self._evaluate_curves(curves, t, order, method, normalized)

    def _evaluate_parametric(self, curve, t: np.ndarray, order: int, method: str, normalized: bool) -> np.ndarray:
        if method != "compute":
            raise GeometryError("method: ParametricCurve has no Bezier form to tessellate; use method='compute'")
        if self.precision == "float64":
            raise GpuLimitError(
                "precision: ParametricCurve expressions use sin/cos/exp, which GLSL has only in float32; "
                "evaluate parametric curves with precision='float32'"
            )
        if order > 2:
            raise GpuLimitError("order: ParametricCurve GLSL provides derivatives up to order 2")
        lo, hi = curve.domain
        params = lo + (hi - lo) * t if normalized else as_parameter(t, (lo, hi), "t")
        shader = self._parametric_shader(curve)
        # The kernel reads no control data; one dummy primitive keeps the batching uniform.
        empty = PackedPrimitives(np.zeros((1, 4), np.int32), np.zeros((1, 4), self.dtype), curve.dimension, 0)
        out = self._run_kernel(shader, empty, np.zeros(params.size, dtype=np.int64), params.astype(self.dtype), 1,
                               {"u_function": order})  # 0 position, 1 derivative, 2 second derivative
        return out[:, 0, : curve.dimension].astype(np.float64)

    def _parametric_shader(self, curve):
        name = "curve"
        source = (
            "#version 430\n"
            '#include "lib/precision.glsl"\n'
            + curve.glsl(name)
            + f"#define CURVEPATCH_CURVE_POSITION {name}_position\n"
            f"#define CURVEPATCH_CURVE_DERIVATIVE {name}_derivative\n"
            f"#define CURVEPATCH_CURVE_SECOND_DERIVATIVE {name}_second_derivative\n"
            '#include "compute/parametric.glsl"\n'
        )
        make_current(self.ctx)
        return compile_compute(self.ctx, preprocess(source, name="<ParametricCurve GLSL>", defines=self._defines()))

    # -- patches ---------------------------------------------------------------------------------------
    def _patch_samples(self, layout, u: np.ndarray, v: np.ndarray):
        n, k = len(layout.breakpoints), u.size
        piece = np.zeros((n, k), dtype=np.int64)
        local = np.zeros((n, k, 2))
        scale = np.zeros((n, k, 2))
        for members in group_by_breakpoints(layout.breakpoints).values():
            bu, bv = layout.breakpoints[members[0]]
            (u0, u1), (v0, v1) = layout.domains[members[0]]
            iu, su, wu = locate(bu, as_parameter(u, (u0, u1), "u"))
            iv, sv, wv = locate(bv, as_parameter(v, (v0, v1), "v"))
            rows = np.asarray(members)
            piece[rows] = layout.first_piece[rows, None] + (iu * (bv.size - 1) + iv)[None, :]
            local[rows] = np.stack([su, sv], axis=1)[None]
            scale[rows] = np.stack([wu, wv], axis=1)[None]
        return piece, local, scale

    def patch_samples(self, patches, u, v):
        """How the GPU sees ``patches`` at ``(u, v)``: ``(packed, piece, local, scale)``.

        As :meth:`curve_samples`: ``piece`` ``(n, len(u))``, ``local``
        ``(n, len(u), 2)`` rounded to the working precision, ``scale``
        ``(n, len(u), 2)`` = ``1 / piece widths`` in ``u`` and ``v``.
        """
        u, v = self._patch_parameters(u, v)
        layout = surface_layout(_patch_list(patches))
        packed = pack_patches(layout.pieces, self.precision)
        piece, local, scale = self._patch_samples(layout, u, v)
        return packed, piece, local.astype(self.dtype).astype(np.float64), scale

    def _patch_parameters(self, u, v) -> tuple[np.ndarray, np.ndarray]:
        u = require_finite(as_float_array(u, "u"), "u")
        v = require_finite(as_float_array(v, "v"), "v")
        if u.ndim != 1 or v.shape != u.shape:
            raise GeometryError(f"u, v: expected two 1D arrays of one length, got shapes {u.shape} and {v.shape}")
        return u, v

    @staticmethod
    def _shared_layout(layout) -> bool:
        """Whether every model is one Bezier piece and all share one breakpoint array, so that one
        array of local parameters serves every model (the shared-parameter dispatch)."""
        if layout.single_pieces:
            return True
        return len(layout.pieces) == len(layout.breakpoints) and len(group_by_breakpoints(layout.breakpoints)) == 1

    def _patch_records(self, patches, u, v, method: str, select: tuple[int, ...]):
        """``(n_patches, len(u), len(select), d)`` float64 records of (S, Su, Sv, normal), indexed by
        ``select`` (consecutive record numbers), in each surface's own parameters; and the dimension."""
        if method not in METHODS:
            raise GeometryError(f"method: expected one of {METHODS}, got {method!r}")
        u, v = self._patch_parameters(u, v)
        patches = _patch_list(patches)
        layout = surface_layout(patches)
        packed = pack_patches(layout.pieces, self.precision)
        if not patches or u.size == 0:
            return np.zeros((len(patches), u.size, len(select), packed.dimension)), packed.dimension
        if method == "compute" and self._shared_layout(layout):
            # One (u, v) array for every patch: map it onto the shared pieces once.
            bu, bv = layout.breakpoints[0]
            (u0, u1), (v0, v1) = layout.domains[0]
            _, su, wu = locate(bu, as_parameter(u, (u0, u1), "u"))
            _, sv, wv = locate(bv, as_parameter(v, (v0, v1), "v"))
            local = np.stack([su, sv], axis=1).astype(self.dtype)
            scale = np.stack([wu, wv], axis=1)[None]
            make_current(self.ctx)
            shader = compile_compute(self.ctx, "compute/patches.comp", self._defines(**patch_program_defines(packed.max_degree)))
            raw = self._run_shared_kernel(shader, packed, layout.first_piece, local, len(select),
                                          _record_uniforms(packed, select))
            records = raw[..., : packed.dimension].astype(np.float64)
        else:
            piece, local, scale = self._patch_samples(layout, u, v)
            local = local.astype(self.dtype).astype(np.float64)
            if method == "compute":
                values = self.patch_sample_values(packed, piece.reshape(-1), local.reshape(-1, 2), select)
                records = values.reshape(len(patches), u.size, len(select), -1)
            else:
                values = self._patch_values_by_tessellation(packed, piece.reshape(-1), local.reshape(-1, 2))
                records = values.reshape(len(patches), u.size, 4, -1)[:, :, select[0] : select[-1] + 1]
        for slot, record in enumerate(select):
            if record in (1, 2):
                # Chain rule through the piece mapping: d/du = (1 / width_u) d/ds.
                records[..., slot, :] *= scale[..., record - 1 : record]
        return records, packed.dimension

    def patch_sample_values(self, packed: PackedPrimitives, patch: np.ndarray, uv: np.ndarray,
                            records: tuple[int, ...] = (0, 1, 2, 3)) -> np.ndarray:
        """``(k, len(records), dimension)``: of S, dS/du, dS/dv and the unit normal (zeros unless 3D) of
        packed patches (records 0 to 3), the consecutive ``records`` asked for; the kernel writes only those."""
        patch = np.asarray(patch, dtype=np.int64).reshape(-1)
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        if patch.size == 0:
            return np.zeros((0, len(records), packed.dimension))
        make_current(self.ctx)
        shader = compile_compute(self.ctx, "compute/patches.comp", self._defines(**patch_program_defines(packed.max_degree)))
        out = self._run_kernel(shader, packed, patch, uv.astype(self.dtype), len(records),
                               _record_uniforms(packed, records))
        return out[:, :, : packed.dimension].astype(np.float64)

    def evaluate_patches(self, patches, u, v, method: str = "compute") -> np.ndarray:
        """Points of every patch at the pairs ``(u[k], v[k])``: ``(n_patches, len(u), d)``.

        ``patches``: BezierPatch (degrees up to 7 x 7, rational or not) and
        BSplineSurface items, or a PatchSet; ``u``, ``v`` 1D of one length in
        each one's domain.
        """
        records, _ = self._patch_records(patches, u, v, method, (0,))
        return records[..., 0, :]

    def patch_derivatives(self, patches, u, v) -> tuple[np.ndarray, np.ndarray]:
        """``(dS/du, dS/dv)``, each ``(n_patches, len(u), d)`` (compute method)."""
        records, _ = self._patch_records(patches, u, v, "compute", (1, 2))
        return records[..., 0, :], records[..., 1, :]

    def patch_normals(self, patches, u, v, method: str = "compute") -> np.ndarray:
        """Unit normals ``(n_patches, len(u), 3)`` of 3D patches, with the limit normal at degenerate points."""
        records, dimension = self._patch_records(patches, u, v, method, (3,))
        if dimension not in (0, 3):
            raise GeometryError(f"patches: normals need 3D patches, got {dimension}D")
        return records[..., 0, :]

    # -- tessellation capture --------------------------------------------------------------------
    def _capture_dtype(self) -> np.dtype:
        real = np.dtype(self.dtype)
        vec = 4 * real.itemsize
        return np.dtype(
            {
                "names": ["position", "vector", "parameters", "ids"],
                "formats": [(real, 4), (real, 4), (real, 4), (np.int32, 4)],
                "offsets": [0, vec, 2 * vec, 3 * vec],
                "itemsize": 64 if real.itemsize == 4 else 128,
            }
        )

    def _capture(self, kind: str, packed: PackedPrimitives, subdivisions: int, level: int,
                 tolerance: float | None = None) -> TessellationCapture:
        """Draw every primitive of ``packed`` with ``S`` sub-domains and read the capture.

        Fixed: ``level`` segments per piece / edge in all, shared by the ``S``
        sub-domains (:func:`renderer.gpu.levels.fixed_split`). With
        ``tolerance``: the levels the control stage computes itself (object
        space; ``level`` is then the cap, the largest level of one sub-domain).
        """
        record = self._capture_dtype()
        # std430: the record array starts at the record's alignment (vec4: 16, dvec4: 32).
        header = 32 if self._real_size == 8 else 16
        instances = subdivisions * subdivisions if kind == "patch" else subdivisions
        largest = level if tolerance is not None else int(np.diff(fixed_split(level, self.level_cap)).max())
        per_instance = (largest + 1) ** 2 if kind == "patch" else largest + 1
        sizes = curve_program_defines if kind == "curve" else patch_program_defines
        defines = self._defines(CAPTURE=None, CURVEPATCH_POINT_MODE=None, **sizes(packed.max_degree))
        make_current(self.ctx)
        program = compile_program(
            self.ctx, vertex="tess/patch.vert", tess_control=f"tess/{kind}.tesc", tess_evaluation=f"tess/{kind}.tese",
            defines=defines,
        )
        identity = np.eye(4, dtype=np.float32).tobytes()
        for name in ("u_model", "u_view", "u_projection"):
            if name in program:
                program[name].write(identity)
        settings = {"u_level_mode": 0 if tolerance is None else 1, "u_level": float(level),
                    "u_tolerance": 1.0 if tolerance is None else float(tolerance),
                    "u_max_level": float(self.level_cap), "u_subdivisions": subdivisions, "u_viewport": (1.0, 1.0)}
        for name, value in settings.items():
            if name in program:
                program[name].value = value
        # Duplicate evaluations are allowed, so leave room for twice the distinct vertices.
        max_records = max(1, (self.max_buffer_bytes - header) // record.itemsize)
        per_primitive = 2 * instances * per_instance
        if per_primitive > max_records:
            raise GpuLimitError(f"one primitive's capture ({per_primitive} records) exceeds the buffer limit")
        chunk = max(1, max_records // per_primitive)
        rows = []
        make_current(self.ctx)
        # A standalone context has no default framebuffer; draws need one bound.
        # (Capture leaves this evaluator's 2x2 framebuffer bound: pipelines bind their own.)
        if self._capture_framebuffer is None:
            self._capture_framebuffer = self.ctx.simple_framebuffer((2, 2))
        self._capture_framebuffer.use()
        vao = self.ctx.vertex_array(program, [])
        self.ctx.patch_vertices = 1
        try:
            for start in range(0, packed.count, chunk):
                count = min(chunk, packed.count - start)
                rows.append(self._capture_chunk(vao, packed, start, count, instances, count * per_primitive, header, record))
        finally:
            vao.release()
        data = np.concatenate(rows) if rows else np.zeros(0, dtype=record)
        ids = data["ids"][:, :2].astype(np.int64)
        params = data["parameters"].astype(np.float64)
        # One row per distinct (primitive, sub-domain, tess coord), in that order.
        keys = np.stack([ids[:, 0], ids[:, 1], params[:, 0], params[:, 1]], axis=1)
        _, unique = np.unique(keys, axis=0, return_index=True)
        data, ids, params = data[unique], ids[unique], params[unique]
        d = packed.dimension
        positions = data["position"][:, :d].astype(np.float64)
        vectors = data["vector"][:, : (3 if kind == "patch" else d)].astype(np.float64)
        parameters = params[:, 2:4] if kind == "patch" else params[:, 2:3]
        return TessellationCapture(ids[:, 0], ids[:, 1], params[:, :2], parameters, positions, vectors, packed,
                                   subdivisions, level)

    def _capture_chunk(self, vao, packed, start, count, instances, capacity, header, record) -> np.ndarray:
        table = self.ctx.buffer(np.ascontiguousarray(packed.table, dtype=np.int32).tobytes())
        points = self.ctx.buffer(np.ascontiguousarray(packed.control_points).tobytes())
        head = np.zeros(header // 4, dtype=np.uint32)
        head[1] = capacity
        capture = self.ctx.buffer(head.tobytes() + np.zeros(capacity, dtype=record).tobytes())
        try:
            table.bind_to_storage_buffer(0)
            points.bind_to_storage_buffer(1)
            capture.bind_to_storage_buffer(2)
            vao.render(mode=moderngl.PATCHES, vertices=count, first=start, instances=instances)
            self.ctx.memory_barrier()
            raw = capture.read()
        finally:
            for buffer in (table, points, capture):
                buffer.release()
        written = int(np.frombuffer(raw[:4], dtype=np.uint32)[0])
        if written > capacity:
            raise RuntimeError(f"tessellation capture overflow: {written} vertices for {capacity} records")
        return np.frombuffer(raw[header:], dtype=record, count=written).copy()

    @staticmethod
    def _one_of(level, tolerance) -> tuple[int | None, float | None]:
        if (level is None) == (tolerance is None):
            raise GeometryError("give exactly one of level= (segments per edge) or tolerance= (object-space chordal error)")
        if level is not None:
            return as_int(level, "level", minimum=1, maximum=MAX_GRID), None
        return None, positive_scalar(tolerance, "tolerance")

    def tessellate_patches(self, patches, level: int | None = None, tolerance: float | None = None) -> TessellationCapture:
        """Run ``tess/patch.tese`` over every Bezier patch and return what it evaluated.

        ``level``: segments per patch edge. Levels above the driver's safe
        cap are reached with ``S x S`` sub-domains of level ``ceil(level / S)``
        (256 on llvmpipe: 8 x 8 sub-domains of level 32).
        ``tolerance``: object-space chordal error; the control stage computes
        every edge's and the interior's level itself (``lib/tess_levels.glsl``),
        with ``S`` from the largest count (:mod:`renderer.gpu.levels`).
        ``patches`` as in :meth:`evaluate_patches`; ``capture.primitive``
        indexes the Bezier pieces in ``capture.packed``.
        """
        level, tolerance = self._one_of(level, tolerance)
        pieces = surface_layout(_patch_list(patches)).pieces
        packed = pack_patches(pieces, self.precision)
        if tolerance is not None:
            counts = [np.concatenate(patch_counts(p, tolerance)) for p in pieces]
            subdivisions = subdivisions_for(int(np.max(counts, initial=1)), self.level_cap)
            return self._capture("patch", packed, subdivisions, self.level_cap, tolerance)
        return self._capture("patch", packed, subdivisions_for(level, self.level_cap), level)

    def tessellate_curves(self, curves, level: int | None = None, tolerance: float | None = None) -> TessellationCapture:
        """Run ``tess/curve.tese`` (isolines) over every Bezier piece of ``curves`` (``level`` or ``tolerance`` as above)."""
        level, tolerance = self._one_of(level, tolerance)
        curves = list(curves)
        if any(_is_parametric(c) for c in curves):
            raise GeometryError("curves: ParametricCurve has no Bezier form to tessellate; use method='compute'")
        pieces = curve_layout(curves).pieces
        packed = pack_segments(pieces, self.precision)
        if tolerance is not None:
            counts = [segment_count(p, tolerance) for p in pieces]
            subdivisions = subdivisions_for(int(max(counts, default=1)), self.level_cap)
            return self._capture("curve", packed, subdivisions, self.level_cap, tolerance)
        return self._capture("curve", packed, subdivisions_for(level, self.level_cap), level)

    # -- evaluate_* with method="tessellation": look up the grid ----------------------------------------
    @staticmethod
    def _grid_for(parameters: np.ndarray) -> int:
        """Smallest ``N <= MAX_GRID`` with every parameter a multiple of ``1 / N`` (to 1e-6 of a step)."""
        values = np.unique(parameters)
        for n in range(1, MAX_GRID + 1):
            scaled = values * n
            if np.all(np.abs(scaled - np.round(scaled)) <= 1e-6):
                return n
        raise GeometryError(
            "method='tessellation' evaluates on the tessellator's grid k / N (N <= "
            f"{MAX_GRID}); these parameters are not on one. Use method='compute', or tessellate_*() "
            "for the GPU's own parameters"
        )

    def _lookup(self, capture: TessellationCapture, primitive: np.ndarray, local: np.ndarray, n: int) -> np.ndarray:
        """Rows of ``capture`` at the requested primitives and grid parameters ``local (k, c)``."""
        grid = np.round(capture.parameters * n).astype(np.int64)
        keys = capture.primitive * (n + 1) ** 2 + grid[:, 0] * (n + 1) + (grid[:, 1] if grid.shape[1] > 1 else 0)
        want_grid = np.round(local * n).astype(np.int64)
        want = primitive * (n + 1) ** 2 + want_grid[:, 0] * (n + 1) + (want_grid[:, 1] if want_grid.shape[1] > 1 else 0)
        order = np.argsort(keys, kind="stable")
        position = np.searchsorted(keys[order], want)
        position = np.clip(position, 0, order.size - 1)
        found = order[position]
        if np.any(keys[found] != want):
            raise RuntimeError("tessellation capture is missing requested grid vertices")
        return found

    def _segment_values_by_tessellation(self, packed, segment, local_t, order: int) -> np.ndarray:
        n = self._grid_for(local_t)
        capture = self._capture("curve", packed, subdivisions_for(n, self.level_cap), n)
        rows = self._lookup(capture, segment, local_t[:, None], n)
        return (capture.positions if order == 0 else capture.vectors)[rows]

    def _patch_values_by_tessellation(self, packed, patch, uv) -> np.ndarray:
        n = self._grid_for(uv.reshape(-1))
        capture = self._capture("patch", packed, subdivisions_for(n, self.level_cap), n)
        rows = self._lookup(capture, patch, uv, n)
        records = np.zeros((patch.size, 4, packed.dimension))
        records[:, 0] = capture.positions[rows]
        if packed.dimension == 3:
            records[:, 3] = capture.vectors[rows]
        records[:, 1:3] = np.nan  # partials are not captured; patch_derivatives uses compute
        return records
