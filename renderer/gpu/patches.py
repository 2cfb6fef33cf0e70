"""The patch front end of :class:`renderer.gpu.evaluator.GpuEvaluator`: ``(u, v)`` to pieces, then a dispatch.

Bezier patches and B-spline surfaces take ``(u, v)`` in their own domains;
a B-spline surface is evaluated on the Bezier piece that holds ``(u, v)``,
at local parameters rounded to the working precision, and its partials pick
up the chain rule through that mapping. ``compute/patches.comp`` writes the
records S, dS/du, dS/dv and the unit normal (0 to 3), only the consecutive
ones asked for.
"""

from __future__ import annotations

import numpy as np

from curvepatch.geometry import GeometryError
from curvepatch.geometry.tessellate import net_patch_counts
from curvepatch.geometry.validation import as_float_array, as_parameter, require_finite

from curvepatch.renderer.gpu.capture import Capturer, TessellationCapture, level_or_tolerance
from curvepatch.renderer.gpu.curves import check_method, shares_parameters
from curvepatch.renderer.gpu.dispatch import Dispatcher
from curvepatch.renderer.gpu.levels import subdivisions_for
from curvepatch.renderer.gpu.packing import (PackedPrimitives, group_by_breakpoints, locate, pack_patches,
                                             patch_program_defines, surface_layout)


def patch_list(patches) -> list:
    """The given patches as a list: a sequence, or a :class:`geometry.PatchSet` (which iterates its patches)."""
    return list(patches)


def record_uniforms(packed: PackedPrimitives, records: tuple[int, ...]) -> dict:
    """``compute/patches.comp`` uniforms writing the consecutive ``records`` (0 S, 1 dS/du, 2 dS/dv,
    3 normal) of every sample."""
    if list(records) != list(range(records[0], records[0] + len(records))) or not 0 <= records[0] <= records[-1] <= 3:
        raise ValueError(f"records: expected consecutive record numbers in 0..3, got {records!r}")
    return {"u_normals": int(packed.dimension == 3), "u_first_record": records[0], "u_record_count": len(records)}


class PatchEvaluation:
    """Patches on the GPU through ``dispatcher`` (compute kernels) and ``capturer`` (tessellation capture)."""

    def __init__(self, dispatcher: Dispatcher, capturer: Capturer):
        self.dispatcher = dispatcher
        self.capturer = capturer

    def _kernel(self, max_degree: int):
        return self.dispatcher.kernel("compute/patches.comp", **patch_program_defines(max_degree))

    @staticmethod
    def parameters(u, v) -> tuple[np.ndarray, np.ndarray]:
        """``u``, ``v`` as finite 1D float64 arrays of one length."""
        u = require_finite(as_float_array(u, "u"), "u")
        v = require_finite(as_float_array(v, "v"), "v")
        if u.ndim != 1 or v.shape != u.shape:
            raise GeometryError(f"u, v: expected two 1D arrays of one length, got shapes {u.shape} and {v.shape}")
        return u, v

    @staticmethod
    def _locate(layout, u: np.ndarray, v: np.ndarray):
        """Per (surface, sample): piece index (into layout.pieces), local ``(s, t)``, 1 / piece widths."""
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

    def samples(self, patches, u, v):
        """How the GPU sees ``patches`` at ``(u, v)``: ``(packed, piece, local, scale)``
        (see :meth:`renderer.gpu.evaluator.GpuEvaluator.patch_samples`)."""
        u, v = self.parameters(u, v)
        layout = surface_layout(patch_list(patches))
        packed = pack_patches(layout.pieces, self.dispatcher.precision)
        piece, local, scale = self._locate(layout, u, v)
        return packed, piece, local.astype(self.dispatcher.dtype).astype(np.float64), scale

    def sample_values(self, packed: PackedPrimitives, patch, uv, records: tuple[int, ...] = (0, 1, 2, 3)) -> np.ndarray:
        """``(k, len(records), dimension)``: the consecutive ``records`` of packed patches at their local
        ``uv`` (see :meth:`renderer.gpu.evaluator.GpuEvaluator.patch_sample_values`)."""
        patch = np.asarray(patch, dtype=np.int64).reshape(-1)
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        if patch.size == 0:
            return np.zeros((0, len(records), packed.dimension))
        out = self.dispatcher.run(self._kernel(packed.max_degree), packed, patch, uv.astype(self.dispatcher.dtype),
                                  len(records), record_uniforms(packed, records))
        return out[:, :, : packed.dimension].astype(np.float64)

    def records(self, patches, u, v, method: str, select: tuple[int, ...]):
        """``(n_patches, len(u), len(select), d)`` float64 records of (S, Su, Sv, normal), indexed by
        ``select`` (consecutive record numbers), in each surface's own parameters; and the dimension."""
        check_method(method)
        u, v = self.parameters(u, v)
        patches = patch_list(patches)
        layout = surface_layout(patches)
        packed = pack_patches(layout.pieces, self.dispatcher.precision)
        if not patches or u.size == 0:
            return np.zeros((len(patches), u.size, len(select), packed.dimension)), packed.dimension
        if method == "compute" and shares_parameters(layout):
            # One (u, v) array for every patch: map it onto the shared pieces once.
            bu, bv = layout.breakpoints[0]
            (u0, u1), (v0, v1) = layout.domains[0]
            _, su, wu = locate(bu, as_parameter(u, (u0, u1), "u"))
            _, sv, wv = locate(bv, as_parameter(v, (v0, v1), "v"))
            local = np.stack([su, sv], axis=1).astype(self.dispatcher.dtype)
            scale = np.stack([wu, wv], axis=1)[None]
            raw = self.dispatcher.run_shared(self._kernel(packed.max_degree), packed, layout.first_piece, local,
                                             len(select), record_uniforms(packed, select))
            records = raw[..., : packed.dimension].astype(np.float64)
        else:
            piece, local, scale = self._locate(layout, u, v)
            local = local.astype(self.dispatcher.dtype).astype(np.float64)
            if method == "compute":
                values = self.sample_values(packed, piece.reshape(-1), local.reshape(-1, 2), select)
                records = values.reshape(len(patches), u.size, len(select), -1)
            else:
                values = self._values_by_tessellation(packed, piece.reshape(-1), local.reshape(-1, 2))
                records = values.reshape(len(patches), u.size, 4, -1)[:, :, select[0] : select[-1] + 1]
        for slot, record in enumerate(select):
            if record in (1, 2):
                # Chain rule through the piece mapping: d/du = (1 / width_u) d/ds.
                records[..., slot, :] *= scale[..., record - 1 : record]
        return records, packed.dimension

    def _values_by_tessellation(self, packed: PackedPrimitives, patch: np.ndarray, uv: np.ndarray) -> np.ndarray:
        """``(k, 4, d)`` records from the captured ``tess/patch.tese``: positions and normals (partials NaN,
        the stage does not capture them)."""
        capture, rows = self.capturer.values_on_grid("patch", packed, patch, uv)
        records = np.zeros((patch.size, 4, packed.dimension))
        records[:, 0] = capture.positions[rows]
        if packed.dimension == 3:
            records[:, 3] = capture.vectors[rows]
        records[:, 1:3] = np.nan
        return records

    def tessellate(self, patches, level: int | None = None, tolerance: float | None = None) -> TessellationCapture:
        """Run ``tess/patch.tese`` over every Bezier patch
        (see :meth:`renderer.gpu.evaluator.GpuEvaluator.tessellate_patches`)."""
        level, tolerance = level_or_tolerance(level, tolerance)
        pieces = surface_layout(patch_list(patches)).pieces
        packed = pack_patches(pieces, self.dispatcher.precision)
        cap = self.capturer.level_cap
        if tolerance is not None:
            counts = [np.concatenate(net_patch_counts(p, tolerance)) for p in pieces]
            subdivisions = subdivisions_for(int(np.max(counts, initial=1)), cap)
            return self.capturer.capture("patch", packed, subdivisions, cap, tolerance)
        return self.capturer.capture("patch", packed, subdivisions_for(level, cap), level)
