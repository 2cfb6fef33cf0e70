"""Compute dispatches within the driver's limits: the work-group grid, batching, NaN poison, unwritten check.

Every compute kernel of curvepatch numbers its invocations on a 2D grid of
work groups, ``i = y * width + x`` with ``width = gl_NumWorkGroups.x *
local size`` (``shaders/lib/samples.glsl``), because GL guarantees only
:data:`MAX_GROUPS` groups along one axis: :func:`dispatch_grid` and
:func:`run_grid` size that grid, for the evaluator's kernels and the
``compute`` pipeline's alike.

:class:`Dispatcher` runs the per-sample evaluation kernels
(``shaders/compute/*.comp``) over the storage buffers of
``shaders/lib/buffers.glsl``:

* work that does not fit one storage buffer (the driver's
  ``GL_MAX_SHADER_STORAGE_BLOCK_SIZE``, or a smaller cap) is split into
  batches of whole primitives and runs of samples;
* every output buffer is filled with NaN on the GPU first
  (``compute/poison.comp``), and the outputs are checked after the dispatch,
  so a thread that failed to write is an error, never a silent NaN.
"""

from __future__ import annotations

import moderngl
import numpy as np

from curvepatch import shaders
from curvepatch.geometry.validation import GeometryError, as_int

from curvepatch.renderer.gpu.context import gl_info, make_current
from curvepatch.renderer.gpu.packing import GpuLimitError, PackedPrimitives, precision_dtype
from curvepatch.renderer.gpu.uniforms import set_uniforms

#: Largest number of work groups along one dispatch axis that GL guarantees.
MAX_GROUPS = 65535
#: Work-group size of ``compute/poison.comp``.
POISON_GROUP_SIZE = 256

BINDING_PRIMITIVES = shaders.binding("PRIMITIVES")
BINDING_CONTROL_POINTS = shaders.binding("CONTROL_POINTS")
BINDING_OUTPUT = shaders.binding("OUTPUT")
BINDING_SAMPLE_PRIMITIVES = shaders.binding("SAMPLE_PRIMITIVES")
BINDING_SAMPLE_PARAMETERS = shaders.binding("SAMPLE_PARAMETERS")


def dispatch_grid(items: int, group_size: int) -> tuple[int, int, int]:
    """Work groups ``(x, y, 1)`` that cover ``items`` invocations of ``group_size`` each (at least one group):
    ``x <= MAX_GROUPS``, rows of ``x`` groups; the kernel skips invocations ``i >= items``."""
    groups = max(1, -(-int(items) // int(group_size)))
    width = min(groups, MAX_GROUPS)
    return width, -(-groups // width), 1


def run_grid(kernel, items: int, group_size: int) -> None:
    """Run the compute ``kernel`` over ``items`` invocations on :func:`dispatch_grid`'s grid."""
    kernel.run(*dispatch_grid(items, group_size))


#: Control points beyond this magnitude make float32 products (squares, Bernstein sums) overflow, so a
#: NaN output of such input is the arithmetic's, not a thread the driver skipped.
FLOAT32_SAFE_MAGNITUDE = 1e18


def check_written(out: np.ndarray, count: int, packed: PackedPrimitives | None = None) -> None:
    """Raise if any of the ``count`` samples of ``out`` (``(count, ...)``) still holds the NaN poison.

    With ``packed`` (the dispatch's input), non-finite outputs (NaN or inf) from control points beyond
    :data:`FLOAT32_SAFE_MAGNITUDE` in float32 are a GeometryError saying the input overflows (a
    kernel's own NaN cannot be told from the poison)."""
    # A NaN anywhere makes the sum NaN, so a finite sum proves every output written without a
    # boolean array the size of the outputs; a non-finite sum (NaN, or overflow) takes the exact check.
    with np.errstate(over="ignore", invalid="ignore"):  # large finite outputs may overflow the sum
        total = out.sum()
    if np.isfinite(total):
        return
    rows = out.reshape(count, -1)
    if packed is not None and out.dtype == np.float32:
        largest = float(np.max(np.abs(packed.control_points), initial=0.0))
        overflowed = ~np.isfinite(rows).all(axis=1)
        if largest > FLOAT32_SAFE_MAGNITUDE and overflowed.any():
            raise GeometryError(
                f"control points: {int(overflowed.sum())} of {count} results are not finite: the input overflows "
                f"float32 arithmetic (coordinates reach {largest:.3g}, above {FLOAT32_SAFE_MAGNITUDE:g}); scale it "
                "down or use precision='float64'")
    unwritten = np.isnan(rows).any(axis=1)
    if unwritten.any():
        raise RuntimeError(
            f"GPU kernel left {int(unwritten.sum())} of {count} outputs unwritten (first: sample "
            f"{int(np.argmax(unwritten))}); the driver did not run every thread"
        )


class Dispatcher:
    """Per-sample kernel dispatches on ``ctx`` (a moderngl context, GL >= 4.3) in one working precision.

    ``precision``: ``"float32"`` or ``"float64"`` (needs fp64 in the driver).
    ``work_group_size``: threads per group of the evaluation kernels.
    ``max_buffer_bytes``: cap on any one storage buffer (default, and at
    most: the driver's ``GL_MAX_SHADER_STORAGE_BLOCK_SIZE``); larger work is
    batched.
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
        self.max_buffer_bytes = limit if max_buffer_bytes is None else min(
            limit, as_int(max_buffer_bytes, "max_buffer_bytes", minimum=256))
        #: Bytes of one ``real`` (4 or 8).
        self.real_size = np.dtype(self.dtype).itemsize

    def defines(self, **extra) -> dict:
        """Program defines for this precision and work-group size, plus ``extra``."""
        defines = {"CURVEPATCH_WORK_GROUP_SIZE": self.work_group_size}
        if self.precision == "float64":
            defines["CURVEPATCH_FLOAT64"] = None
        defines.update(extra)
        return defines

    def kernel(self, name: str, prelude: str | None = None, prelude_name: str = "<generated GLSL>", **extra):
        """The package compute shader ``name`` built with :meth:`defines` and ``extra`` defines, and the
        generated GLSL ``prelude`` if any (:func:`curvepatch.shaders.load`); cached per context and source."""
        make_current(self.ctx)
        return shaders.compile_compute(self.ctx, shaders.load(name, self.defines(**extra), prelude, prelude_name))

    def poison(self, slots: int) -> None:
        """Fill the first ``slots`` vec4 slots of the buffer bound at the output binding with NaN (all bits set)."""
        shader = shaders.compile_compute(self.ctx, "compute/poison.comp")
        shader["u_slot_count"].value = slots
        run_grid(shader, slots, POISON_GROUP_SIZE)
        self.ctx.memory_barrier()

    def max_samples(self, record_bytes: int) -> int:
        """Samples of ``record_bytes`` outputs each that fit one buffer and whose dispatch fits the grid."""
        return max(1, min(self.max_buffer_bytes // record_bytes, MAX_GROUPS * MAX_GROUPS * self.work_group_size // 2))

    def batches(self, packed: PackedPrimitives, primitive: np.ndarray, per_batch: int):
        """Yield ``(indices, local_packed, local_primitive)`` batches that fit the buffer limit.

        ``primitive`` holds one primitive index per item (a sample, or a row
        of samples sharing parameters); items are split by primitive chunks
        whose control points fit one buffer, then into runs of at most
        ``per_batch`` items. ``local_packed`` holds the chunk's primitives and
        ``local_primitive`` indexes it.
        """
        max_points = self.max_buffer_bytes // (4 * self.real_size)
        first = packed.table[:, 0].astype(np.int64)
        counts = np.diff(np.append(first, packed.control_points.shape[0]))
        if counts.max(initial=0) > max_points:
            raise GpuLimitError(f"one primitive's control points exceed the buffer limit of {self.max_buffer_bytes} bytes")
        # Primitive chunks: greedy runs of whole primitives under max_points.
        chunk_of = np.zeros(packed.count, dtype=np.int64)
        if counts.sum() <= max_points:
            chunk_starts = [0, packed.count]
        else:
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

    def dispatch_batch(self, shader, local: PackedPrimitives, primitive: np.ndarray, parameters: np.ndarray,
                       samples: int, records: int, uniforms: dict, into: np.ndarray | None = None) -> np.ndarray:
        """One dispatch over ``samples`` samples; returns their ``(samples, records, 4)`` outputs.

        ``into``: a C-contiguous array of the working precision with room for
        exactly those outputs, read back in place (no intermediate copy).

        The output buffer is reserved on the GPU (``ctx.buffer(reserve=...)``)
        and filled with NaN there by :meth:`poison`, not uploaded from the
        host: a thread that does not write leaves NaN, which the callers check.
        """
        output_bytes = samples * records * 4 * self.real_size
        buffers = {
            BINDING_PRIMITIVES: self.ctx.buffer(np.ascontiguousarray(local.table, dtype=np.int32)),
            BINDING_CONTROL_POINTS: self.ctx.buffer(np.ascontiguousarray(local.control_points)),
            BINDING_OUTPUT: self.ctx.buffer(reserve=output_bytes),
            BINDING_SAMPLE_PRIMITIVES: self.ctx.buffer(np.ascontiguousarray(primitive, dtype=np.int32)),
            BINDING_SAMPLE_PARAMETERS: self.ctx.buffer(np.ascontiguousarray(parameters, dtype=self.dtype)),
        }
        try:
            for binding, buffer in buffers.items():
                buffer.bind_to_storage_buffer(binding)
            self.poison(output_bytes // 16)
            shader["u_sample_count"].value = samples
            set_uniforms(shader, uniforms)
            run_grid(shader, samples, self.work_group_size)
            self.ctx.memory_barrier()
            output = buffers[BINDING_OUTPUT]
            if into is not None:
                output.read_into(into)
                return into
            return np.frombuffer(output.read(), dtype=self.dtype).reshape(samples, records, 4)
        finally:
            for buffer in buffers.values():
                buffer.release()

    def run(self, shader, packed: PackedPrimitives, primitive: np.ndarray, parameters: np.ndarray, records: int,
            uniforms: dict) -> np.ndarray:
        """Dispatch ``shader`` over samples; returns ``(count, records, 4)`` outputs in the working precision.

        One primitive index (``primitive`` ``(count,)``, into ``packed``) and
        one parameter entry (``parameters`` ``(count, ...)``) per sample.
        """
        count = primitive.size
        out = np.empty((count, records, 4), dtype=self.dtype)
        if count == 0:
            return out
        make_current(self.ctx)
        per_batch = self.max_samples(4 * self.real_size * records)
        for indices, local, local_primitive in self.batches(packed, primitive, per_batch):
            out[indices] = self.dispatch_batch(shader, local, local_primitive, parameters[indices], indices.size,
                                               records, {**uniforms, "u_shared_parameters": 0})
        check_written(out, count, packed)
        return out

    def run_shared(self, shader, packed: PackedPrimitives, row_primitive: np.ndarray, parameters: np.ndarray,
                   records: int, uniforms: dict) -> np.ndarray:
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
        max_samples = self.max_samples(4 * self.real_size * records)
        columns = min(k, max_samples)
        for column_lo in range(0, k, columns):
            shared = parameters[column_lo : column_lo + columns]
            width = shared.shape[0]
            for indices, local, local_primitive in self.batches(packed, row_primitive, max(1, max_samples // width)):
                settings = {**uniforms, "u_shared_parameters": width}
                first, last = int(indices[0]), int(indices[-1])
                if width == k and last - first + 1 == indices.size and np.all(np.diff(indices) == 1):
                    # Whole consecutive rows: read straight into the result.
                    self.dispatch_batch(shader, local, local_primitive, shared, indices.size * width, records, settings,
                                        into=out[first : last + 1])
                    continue
                values = self.dispatch_batch(shader, local, local_primitive, shared, indices.size * width, records, settings)
                out[indices, column_lo : column_lo + width] = values.reshape(indices.size, width, records, 4)
        check_written(out, rows * k, packed)
        return out
