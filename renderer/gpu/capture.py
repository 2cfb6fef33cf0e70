"""Read-back of the tessellation evaluation stage: what ``tess/*.tese`` computed, with its ``gl_TessCoord``.

The evaluation shaders the renderer draws with (``shaders/tess/*.tese``),
built with ``CAPTURE``, run over every primitive in point mode and append
what they computed, together with the ``gl_TessCoord`` they used, to a
storage buffer (``shaders/lib/capture.glsl``). :class:`Capturer` draws and
reads that buffer into a :class:`TessellationCapture`, one row per distinct
vertex, so a CPU reference can be evaluated at exactly the GPU's parameters.

Levels are either uniform (``level`` segments per piece / edge in all, split
over ``S`` sub-domains: :func:`renderer.gpu.levels.uniform_starts`) or computed
by the control stage itself from an object-space tolerance
(``lib/tess_levels.glsl``). :meth:`Capturer.values_on_grid` looks requested
parameters up on the tessellator's grid ``k / N``.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from curvepatch.geometry import GeometryError
from curvepatch.geometry.tessellate import EDGES
from curvepatch import shaders
from curvepatch.geometry.validation import as_int, positive_scalar
from curvepatch.shaders import compile_program

from curvepatch.renderer.gpu.context import make_current
from curvepatch.renderer.gpu.dispatch import BINDING_CONTROL_POINTS, BINDING_OUTPUT, BINDING_PRIMITIVES, Dispatcher
from curvepatch.renderer.gpu.levels import subdivisions_for, uniform_starts
from curvepatch.renderer.gpu.packing import GpuLimitError, PackedPrimitives, curve_program_defines, patch_program_defines
from curvepatch.renderer.gpu.uniforms import set_uniforms

#: The lower bounds of each net's denominator that the control stages' level bound reads (lib/buffers.glsl).
BINDING_DENOMINATORS = shaders.binding("DENOMINATORS")

#: Finest tessellation grid ``N`` that ``method="tessellation"`` searches for the requested parameters.
MAX_GRID = 4096
#: The primitive kinds a capture draws: ``tess/curve.*`` (isolines) and ``tess/patch.*`` (quads).
KINDS = ("curve", "patch")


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


def level_or_tolerance(level, tolerance) -> tuple[int | None, float | None]:
    """Exactly one of ``level`` (segments per piece / edge, ``1 .. MAX_GRID``) and ``tolerance``
    (object-space chordal error), validated; the other is ``None``."""
    if (level is None) == (tolerance is None):
        raise GeometryError("give exactly one of level= (segments per edge) or tolerance= (object-space chordal error)")
    if level is not None:
        return as_int(level, "level", minimum=1, maximum=MAX_GRID), None
    return None, positive_scalar(tolerance, "tolerance")


def grid_for(parameters: np.ndarray) -> int:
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


def grid_rows(capture: TessellationCapture, primitive: np.ndarray, local: np.ndarray, n: int) -> np.ndarray:
    """Rows of ``capture`` at the requested primitives ``(k,)`` and grid parameters ``local`` ``(k, c)``."""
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


class Capturer:
    """Draws packed primitives through the ``CAPTURE`` tessellation stages of ``dispatcher``'s context.

    ``dispatcher`` gives the context, the working precision, the program
    defines and the buffer limit; ``level_cap`` is the highest level one
    sub-domain may use (:func:`renderer.gpu.levels.safe_level`).
    """

    def __init__(self, dispatcher: Dispatcher, level_cap: int):
        self.dispatcher = dispatcher
        self.ctx = dispatcher.ctx
        self.level_cap = level_cap
        self._framebuffer = None

    def record_dtype(self) -> np.dtype:
        """One ``CaptureRecord`` of ``lib/capture.glsl`` in the working precision (std430)."""
        real = np.dtype(self.dispatcher.dtype)
        vec = 4 * real.itemsize
        return np.dtype(
            {
                "names": ["position", "vector", "parameters", "ids"],
                "formats": [(real, 4), (real, 4), (real, 4), (np.int32, 4)],
                "offsets": [0, vec, 2 * vec, 3 * vec],
                "itemsize": 64 if real.itemsize == 4 else 128,
            }
        )

    def capture(self, kind: str, packed: PackedPrimitives, subdivisions: int, level: int,
                tolerance: float | None = None) -> TessellationCapture:
        """Draw every primitive of ``packed`` (``kind`` one of :data:`KINDS`) with ``S = subdivisions``
        sub-domains and read the capture.

        Fixed: ``level`` segments per piece / edge in all, shared by the ``S``
        sub-domains (:func:`renderer.gpu.levels.uniform_starts`). With
        ``tolerance``: the levels the control stage computes itself (object
        space; ``level`` is then the cap, the largest level of one sub-domain).
        """
        if kind not in KINDS:
            raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")
        record = self.record_dtype()
        # std430: the record array starts at the record's alignment (vec4: 16, dvec4: 32).
        header = 32 if self.dispatcher.real_size == 8 else 16
        instances = subdivisions * subdivisions if kind == "patch" else subdivisions
        largest = level if tolerance is not None else int(np.diff(uniform_starts(level, self.level_cap)).max())
        per_instance = (largest + 1) ** 2 if kind == "patch" else largest + 1
        sizes = curve_program_defines if kind == "curve" else patch_program_defines
        defines = self.dispatcher.defines(CAPTURE=None, CURVEPATCH_POINT_MODE=None, **sizes(packed.max_degree))
        make_current(self.ctx)
        program = compile_program(
            self.ctx, vertex="tess/patch.vert", tess_control=f"tess/{kind}.tesc", tess_evaluation=f"tess/{kind}.tese",
            defines=defines,
        )
        identity = np.eye(4, dtype=np.float32).tobytes()
        set_uniforms(program, {"u_model": identity, "u_view": identity, "u_projection": identity,
                               "u_level_mode": 0 if tolerance is None else 1, "u_level": float(level),
                               "u_tolerance": 1.0 if tolerance is None else float(tolerance),
                               "u_max_level": float(self.level_cap), "u_subdivisions": subdivisions,
                               "u_viewport": (1.0, 1.0)})
        # Duplicate evaluations are allowed, so leave room for twice the distinct vertices.
        max_records = max(1, (self.dispatcher.max_buffer_bytes - header) // record.itemsize)
        per_primitive = 2 * instances * per_instance
        if per_primitive > max_records:
            raise GpuLimitError(f"one primitive's capture ({per_primitive} records) exceeds the buffer limit")
        chunk = max(1, max_records // per_primitive)
        rows = []
        # A standalone context has no default framebuffer; draws need one bound.
        # (Capture leaves this capturer's 2x2 framebuffer bound: pipelines bind their own.)
        if self._framebuffer is None:
            self._framebuffer = self.ctx.simple_framebuffer((2, 2))
        self._framebuffer.use()
        vao = self.ctx.vertex_array(program, [])
        self.ctx.patch_vertices = 1
        try:
            for start in range(0, packed.count, chunk):
                count = min(chunk, packed.count - start)
                rows.append(self._draw_chunk(vao, packed, start, count, instances, count * per_primitive, header, record))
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

    def _draw_chunk(self, vao, packed: PackedPrimitives, start: int, count: int, instances: int, capacity: int,
                    header: int, record: np.dtype) -> np.ndarray:
        """Draw primitives ``start .. start + count - 1`` into a capture buffer of ``capacity`` records;
        returns the records written."""
        head = np.zeros(header // 4, dtype=np.uint32)
        head[1] = capacity
        buffers = {
            BINDING_PRIMITIVES: self.ctx.buffer(np.ascontiguousarray(packed.table, dtype=np.int32).tobytes()),
            BINDING_CONTROL_POINTS: self.ctx.buffer(np.ascontiguousarray(packed.control_points).tobytes()),
            BINDING_OUTPUT: self.ctx.buffer(head.tobytes() + np.zeros(capacity, dtype=record).tobytes()),
            BINDING_DENOMINATORS: self.ctx.buffer(packed.denominator_bytes()),
        }
        try:
            for binding, buffer in buffers.items():
                buffer.bind_to_storage_buffer(binding)
            vao.render(mode=moderngl.PATCHES, vertices=count, first=start, instances=instances)
            self.ctx.memory_barrier()
            raw = buffers[BINDING_OUTPUT].read()
        finally:
            for buffer in buffers.values():
                buffer.release()
        written = int(np.frombuffer(raw[:4], dtype=np.uint32)[0])
        if written > capacity:
            raise RuntimeError(f"tessellation capture overflow: {written} vertices for {capacity} records")
        return np.frombuffer(raw[header:], dtype=record, count=written).copy()

    def values_on_grid(self, kind: str, packed: PackedPrimitives, primitive: np.ndarray,
                       local: np.ndarray) -> tuple[TessellationCapture, np.ndarray]:
        """Capture ``packed`` on the finest grid ``k / N`` that holds every local parameter ``local``
        (``(k, 1)`` curves, ``(k, 2)`` patches, on the primitives ``primitive`` ``(k,)``); returns the
        capture and the row of each requested sample."""
        n = grid_for(local.reshape(-1))
        capture = self.capture(kind, packed, subdivisions_for(n, self.level_cap), n)
        return capture, grid_rows(capture, primitive, local, n)
