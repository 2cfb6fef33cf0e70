"""The curve front end of :class:`renderer.gpu.evaluator.GpuEvaluator`: parameters to pieces, then a dispatch.

A curve's ``t`` lies in its own domain (``normalized=True`` maps ``[0, 1]``
onto each domain instead); a piecewise curve (a spline) is evaluated on the
piece that holds ``t``, at the local parameter ``(t - b_j) / (b_(j+1) - b_j)``
rounded to the working precision, and derivatives pick up the chain rule
through that mapping. Curves without a Bezier form (expression curves,
``has_bezier_form`` False) run ``compute/parametric.comp`` with their own
GLSL as the loader's prelude.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from curvepatch.geometry import GeometryError
from curvepatch.geometry.curve import Curve
from curvepatch.geometry.tessellate import net_curve_count
from curvepatch.geometry.validation import as_float_array, as_int, as_parameter, require_finite

from curvepatch.renderer.gpu.capture import Capturer, TessellationCapture, level_or_tolerance
from curvepatch.renderer.gpu.dispatch import Dispatcher
from curvepatch.renderer.gpu.levels import subdivisions_for
from curvepatch.renderer.gpu.packing import (GpuLimitError, PackedPrimitives, common_dimension, curve_layout,
                                             curve_program_defines, group_by_breakpoints, locate, pack_pieces)

#: How :meth:`CurveEvaluation.evaluate` may evaluate: compute kernels, or the captured tessellation stage.
METHODS = ("compute", "tessellation")


def check_method(method: str) -> None:
    """Raise unless ``method`` is one of :data:`METHODS`."""
    if method not in METHODS:
        raise GeometryError(f"method: expected one of {METHODS}, got {method!r}")


def shares_parameters(layout) -> bool:
    """Whether every model of ``layout`` is one Bezier piece and all share one breakpoint array, so that
    one array of local parameters serves every model (the shared-parameter dispatch)."""
    if layout.single_pieces:
        return True
    return len(layout.pieces) == len(layout.breakpoints) and len(group_by_breakpoints(layout.breakpoints)) == 1


def curve_list(curves) -> list:
    """``curves`` (any iterable of :class:`geometry.Curve`) as a list; anything else is a GeometryError
    naming its index."""
    if isinstance(curves, (str, bytes)) or not isinstance(curves, Iterable):
        raise GeometryError(f"curves: expected a sequence of curves (geometry.Curve), got {type(curves).__name__}")
    curves = list(curves)
    for k, curve in enumerate(curves):
        if not isinstance(curve, Curve):
            raise GeometryError(f"curves[{k}]: expected a curve (geometry.Curve), got {type(curve).__name__}")
    return curves


def _native(curve) -> bool:
    """Whether ``curve`` has no exact Bezier form and is evaluated from its own GLSL."""
    return not curve.has_bezier_form


class CurveEvaluation:
    """Curves on the GPU through ``dispatcher`` (compute kernels) and ``capturer`` (tessellation capture)."""

    def __init__(self, dispatcher: Dispatcher, capturer: Capturer):
        self.dispatcher = dispatcher
        self.capturer = capturer

    def _kernel(self, max_degree: int, order: int):
        return self.dispatcher.kernel("compute/curves.comp", **curve_program_defines(max_degree),
                                      CURVEPATCH_MAX_ORDER=max(order, 1))

    def segment_values(self, packed: PackedPrimitives, segment, local_t, order: int = 0) -> np.ndarray:
        """``order``-th derivatives of packed segments at their local parameters: ``(k, dimension)``.

        ``segment`` ``(k,)`` indexes ``packed``; ``local_t`` ``(k,)`` in [0, 1]
        (rounded to the working precision before use).
        """
        order = as_int(order, "order", minimum=0, maximum=8)
        segment = np.asarray(segment, dtype=np.int64).reshape(-1)
        local_t = np.asarray(local_t, dtype=np.float64).reshape(-1)
        if segment.size == 0:
            return np.zeros((0, packed.dimension))
        out = self.dispatcher.run(self._kernel(packed.max_degree, order), packed, segment,
                                  local_t.astype(self.dispatcher.dtype), 1, {"u_order": order})
        return out[:, 0, : packed.dimension].astype(np.float64)

    @staticmethod
    def parameters(t, normalized: bool) -> np.ndarray:
        """``t`` as a finite 1D float64 array (in ``[0, 1]`` when ``normalized``)."""
        t = require_finite(as_float_array(t, "t"), "t")
        if t.ndim != 1:
            raise GeometryError(f"t: expected a 1D array of parameters, got shape {t.shape}")
        if normalized:
            t = as_parameter(t, (0.0, 1.0), "t")
        return t

    @staticmethod
    def _locate(layout, t: np.ndarray, normalized: bool):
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

    def samples(self, curves, t, normalized: bool = False):
        """How the GPU sees ``curves`` at ``t``: ``(packed, piece, local, scale)``
        (see :meth:`renderer.gpu.evaluator.GpuEvaluator.curve_samples`)."""
        t = self.parameters(t, normalized)
        layout = curve_layout(curve_list(curves))
        packed = pack_pieces(layout.pieces, self.dispatcher.precision)
        piece, local, scale = self._locate(layout, t, normalized)
        return packed, piece, local.astype(self.dispatcher.dtype).astype(np.float64), scale

    def evaluate(self, curves, t, order: int, method: str, normalized: bool) -> np.ndarray:
        """``d^order C / dt^order`` of every curve at every ``t``: ``(n_curves, len(t), d)``."""
        check_method(method)
        curves = curve_list(curves)
        t = self.parameters(t, normalized)
        if not curves:
            return np.zeros((0, t.size, 0))
        dimension = common_dimension({c.dimension for c in curves}, "curves")
        out = np.zeros((len(curves), t.size, dimension))
        bezier = []
        for k, curve in enumerate(curves):
            if _native(curve):
                out[k] = self._evaluate_native(curve, t, order, method, normalized)
            else:
                bezier.append(k)
        if bezier and t.size:
            layout = curve_layout([curves[k] for k in bezier])
            if method == "compute" and shares_parameters(layout):
                out[bezier] = self._shared_values(layout, t, order, normalized)
                return out
            packed, piece, local, scale = self.samples([curves[k] for k in bezier], t, normalized)
            if method == "compute":
                values = self.segment_values(packed, piece.reshape(-1), local.reshape(-1), order)
            else:
                capture, rows = self.capturer.values_on_grid("curve", packed, piece.reshape(-1), local.reshape(-1, 1))
                values = (capture.positions if order == 0 else capture.vectors)[rows]
            out[bezier] = values.reshape(len(bezier), t.size, dimension) * (scale**order)[..., None]
        return out

    def _shared_values(self, layout, t: np.ndarray, order: int, normalized: bool) -> np.ndarray:
        """``(n, len(t), d)``: curves of one Bezier piece each over one breakpoint array, evaluated
        with the shared-parameter dispatch (one array of local parameters for every curve)."""
        packed = pack_pieces(layout.pieces, self.dispatcher.precision)
        lo, hi = layout.domains[0]
        params = lo + (hi - lo) * t if normalized else as_parameter(t, (lo, hi), "t")
        _, local, inverse_width = locate(layout.breakpoints[0], params)
        raw = self.dispatcher.run_shared(self._kernel(packed.max_degree, order), packed, layout.first_piece,
                                         local.astype(self.dispatcher.dtype), 1, {"u_order": order})
        return raw[:, :, 0, : packed.dimension].astype(np.float64) * (inverse_width**order)[None, :, None]

    def _evaluate_native(self, curve, t: np.ndarray, order: int, method: str, normalized: bool) -> np.ndarray:
        if method != "compute":
            raise GeometryError(f"method: {type(curve).__name__} has no Bezier form to tessellate; use method='compute'")
        if self.dispatcher.precision == "float64":
            raise GpuLimitError(
                f"precision: {type(curve).__name__} expressions use sin/cos/exp, which GLSL has only in float32; "
                "evaluate them with precision='float32'"
            )
        if order > 2:
            raise GpuLimitError(f"order: {type(curve).__name__} GLSL provides derivatives up to order 2")
        lo, hi = curve.domain
        params = lo + (hi - lo) * t if normalized else as_parameter(t, (lo, hi), "t")
        shader = self.dispatcher.kernel("compute/parametric.comp", prelude=curve.glsl(), prelude_name=f"<{curve!r}>")
        # The kernel reads no control data; one dummy primitive keeps the batching uniform.
        dtype = self.dispatcher.dtype
        empty = PackedPrimitives(np.zeros((1, 4), np.int32), np.zeros((1, 4), dtype), curve.dimension, 0)
        out = self.dispatcher.run(shader, empty, np.zeros(params.size, dtype=np.int64), params.astype(dtype), 1,
                                  {"u_function": order})  # 0 position, 1 derivative, 2 second derivative
        return out[:, 0, : curve.dimension].astype(np.float64)

    def tessellate(self, curves, level: int | None = None, tolerance: float | None = None) -> TessellationCapture:
        """Run ``tess/curve.tese`` (isolines) over every Bezier piece of ``curves``
        (see :meth:`renderer.gpu.evaluator.GpuEvaluator.tessellate_curves`)."""
        level, tolerance = level_or_tolerance(level, tolerance)
        curves = curve_list(curves)
        native = next((c for c in curves if _native(c)), None)
        if native is not None:
            raise GeometryError(f"curves: {type(native).__name__} has no Bezier form to tessellate; use method='compute'")
        pieces = curve_layout(curves).pieces
        packed = pack_pieces(pieces, self.dispatcher.precision)
        cap = self.capturer.level_cap
        if tolerance is not None:
            counts = [net_curve_count(p, tolerance) for p in pieces]
            return self.capturer.capture("curve", packed, subdivisions_for(int(max(counts, default=1)), cap), cap, tolerance)
        return self.capturer.capture("curve", packed, subdivisions_for(level, cap), level)
