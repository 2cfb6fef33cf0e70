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

The work is shared out by concern: :mod:`renderer.gpu.dispatch` runs the
kernels (batches within the driver's limits, the NaN poison and the
unwritten-output check), :mod:`renderer.gpu.capture` draws and reads the
tessellation capture, and the front ends :mod:`renderer.gpu.curves` and
:mod:`renderer.gpu.patches` map each model's parameters onto its Bezier
pieces (the parameter conventions are documented there).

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

import moderngl
import numpy as np

from curvepatch.geometry import GeometryError
from curvepatch.geometry.validation import as_int

from curvepatch.renderer.gpu.capture import MAX_GRID, Capturer, TessellationCapture
from curvepatch.renderer.gpu.curves import METHODS, CurveEvaluation
from curvepatch.renderer.gpu.dispatch import Dispatcher
from curvepatch.renderer.gpu.levels import safe_level
from curvepatch.renderer.gpu.packing import PackedPrimitives
from curvepatch.renderer.gpu.patches import PatchEvaluation

__all__ = ["GpuEvaluator", "TessellationCapture", "METHODS", "MAX_GRID"]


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
        self.dispatcher = Dispatcher(ctx, precision, work_group_size, max_buffer_bytes)
        self.ctx = ctx
        self.dtype = self.dispatcher.dtype
        self.precision = precision
        self.info = self.dispatcher.info
        self.work_group_size = self.dispatcher.work_group_size
        self.max_buffer_bytes = self.dispatcher.max_buffer_bytes
        self.level_cap = safe_level(self.info)
        self.capturer = Capturer(self.dispatcher, self.level_cap)
        self.curves = CurveEvaluation(self.dispatcher, self.capturer)
        self.patches = PatchEvaluation(self.dispatcher, self.capturer)

    # -- kernels over explicit samples ---------------------------------------------------------------
    def _run_kernel(self, shader, packed: PackedPrimitives, primitive, parameters, records: int,
                    uniforms: dict) -> np.ndarray:
        """``shader`` over one primitive and one parameter entry per sample (:meth:`Dispatcher.run`)."""
        return self.dispatcher.run(shader, packed, primitive, parameters, records, uniforms)

    def _run_shared_kernel(self, shader, packed: PackedPrimitives, row_primitive, parameters, records: int,
                           uniforms: dict) -> np.ndarray:
        """``shader`` over every row primitive at every shared parameter (:meth:`Dispatcher.run_shared`)."""
        return self.dispatcher.run_shared(shader, packed, row_primitive, parameters, records, uniforms)

    # -- curves --------------------------------------------------------------------------------------
    def segment_values(self, packed: PackedPrimitives, segment: np.ndarray, local_t: np.ndarray, order: int = 0) -> np.ndarray:
        """``order``-th derivatives of packed segments at their local parameters: ``(k, dimension)``.

        ``segment`` ``(k,)`` indexes ``packed``; ``local_t`` ``(k,)`` in [0, 1]
        (rounded to the working precision before use).
        """
        return self.curves.segment_values(packed, segment, local_t, order)

    def curve_samples(self, curves, t, normalized: bool = False):
        """How the GPU sees ``curves`` at ``t``: ``(packed, piece, local, scale)``.

        ``packed``: the curves' Bezier pieces as uploaded (rounded to the
        working precision); ``piece`` ``(n_curves, len(t))``: the piece index of
        each sample; ``local``: its parameter on that piece, rounded as the GPU
        reads it; ``scale``: ``1 / piece width`` (derivative of order ``k``
        picks up ``scale**k``). Curves with a Bezier form only.
        """
        return self.curves.samples(curves, t, normalized)

    def evaluate_curves(self, curves, t, method: str = "compute", normalized: bool = False) -> np.ndarray:
        """Points of every curve at every ``t``: ``(n_curves, len(t), d)``.

        ``curves``: any :class:`geometry.Curve` kinds of one dimension (<= 3),
        mixed degrees; :class:`geometry.ParametricCurve` is compiled from its
        GLSL. ``t``: 1D, in each curve's domain (or ``[0, 1]`` with ``normalized``).
        """
        return self.curves.evaluate(curves, t, 0, method, normalized)

    def curve_derivatives(self, curves, t, order: int = 1, method: str = "compute", normalized: bool = False) -> np.ndarray:
        """``d^order C / dt^order`` of every curve at every ``t``: ``(n_curves, len(t), d)``.

        Derivatives are with respect to the curve's own parameter (chain rule
        through the piece mapping). ``method="tessellation"`` captures first
        derivatives only.
        """
        order = as_int(order, "order", minimum=1, maximum=8)
        if method == "tessellation" and order != 1:
            raise GeometryError("order: the tessellation stage captures first derivatives only; use method='compute'")
        return self.curves.evaluate(curves, t, order, method, normalized)

    def tessellate_curves(self, curves, level: int | None = None, tolerance: float | None = None) -> TessellationCapture:
        """Run ``tess/curve.tese`` (isolines) over every Bezier piece of ``curves`` (``level`` or ``tolerance``
        as in :meth:`tessellate_patches`)."""
        return self.curves.tessellate(curves, level, tolerance)

    # -- patches ---------------------------------------------------------------------------------------
    def patch_samples(self, patches, u, v):
        """How the GPU sees ``patches`` at ``(u, v)``: ``(packed, piece, local, scale)``.

        As :meth:`curve_samples`: ``piece`` ``(n, len(u))``, ``local``
        ``(n, len(u), 2)`` rounded to the working precision, ``scale``
        ``(n, len(u), 2)`` = ``1 / piece widths`` in ``u`` and ``v``.
        """
        return self.patches.samples(patches, u, v)

    def patch_sample_values(self, packed: PackedPrimitives, patch: np.ndarray, uv: np.ndarray,
                            records: tuple[int, ...] = (0, 1, 2, 3)) -> np.ndarray:
        """``(k, len(records), dimension)``: of S, dS/du, dS/dv and the unit normal (zeros unless 3D) of
        packed patches (records 0 to 3), the consecutive ``records`` asked for; the kernel writes only those."""
        return self.patches.sample_values(packed, patch, uv, records)

    def evaluate_patches(self, patches, u, v, method: str = "compute") -> np.ndarray:
        """Points of every patch at the pairs ``(u[k], v[k])``: ``(n_patches, len(u), d)``.

        ``patches``: BezierPatch (degrees up to 7 x 7, rational or not) and
        BSplineSurface items, or a PatchSet; ``u``, ``v`` 1D of one length in
        each one's domain.
        """
        records, _ = self.patches.records(patches, u, v, method, (0,))
        return records[..., 0, :]

    def patch_derivatives(self, patches, u, v) -> tuple[np.ndarray, np.ndarray]:
        """``(dS/du, dS/dv)``, each ``(n_patches, len(u), d)`` (compute method)."""
        records, _ = self.patches.records(patches, u, v, "compute", (1, 2))
        return records[..., 0, :], records[..., 1, :]

    def patch_normals(self, patches, u, v, method: str = "compute") -> np.ndarray:
        """Unit normals ``(n_patches, len(u), 3)`` of 3D patches, with the limit normal at degenerate points."""
        records, dimension = self.patches.records(patches, u, v, method, (3,))
        if dimension not in (0, 3):
            raise GeometryError(f"patches: normals need 3D patches, got {dimension}D")
        return records[..., 0, :]

    def tessellate_patches(self, patches, level: int | None = None, tolerance: float | None = None) -> TessellationCapture:
        """Run ``tess/patch.tese`` over every Bezier patch and return what it evaluated.

        ``level``: segments per patch edge. Levels above the driver's safe
        cap are reached with ``S x S`` sub-domains of level ``ceil(level / S)``.
        ``tolerance``: object-space chordal error; the control stage computes
        every edge's and the interior's level itself (``lib/tess_levels.glsl``),
        with ``S`` from the largest count (:mod:`renderer.gpu.levels`).
        ``patches`` as in :meth:`evaluate_patches`; ``capture.primitive``
        indexes the Bezier pieces in ``capture.packed``.
        """
        return self.patches.tessellate(patches, level, tolerance)
