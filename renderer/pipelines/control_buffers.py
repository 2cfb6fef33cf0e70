"""An object's control data in storage buffers (the GPU core's layout), updated in place.

The ``tessellation`` and ``compute`` pipelines read curves and patches from
the storage buffers of ``shaders/lib/buffers.glsl``, packed by
:mod:`renderer.gpu.packing` (binding 0 the primitive table, binding 1 the
homogeneous control points, binding 8 the lower bounds of each net's
denominator that the level bound takes where a weight is <= 0). The ``cpu`` pipeline binds the patch buffers
too, for the per-pixel curvature colour. A control-point edit rewrites the
buffers (``GpuPrimitives.update_*``), it does not rebuild the draw.

Sub-domain splits: the tessellation pipeline must know, before it draws,
how many segments the densest primitive will ask for, to split the draw into
``S`` sub-domains that keep every level under the driver's safe cap.
:func:`geometry.tessellate.net_segment_counts` computes on the CPU the
bound the GPU's control stage computes (the projected, rational net of each
primitive); the compute pipeline runs that control stage's own GLSL in a
kernel (``compute/curve_counts.comp``) and the cpu pipeline uses the CPU
mirror for its hair, so all three sample the same parameters. Bounding
every net costs microseconds per net, seconds per frame for 100,000 hair
strands (700,000 nets); so the tessellation pipeline first asks
:class:`NetExtent` for one bound over all of an object's nets, from maxima
gathered once when the object is packed, in O(1) per frame. Only where that
bound exceeds the cap (a split may be needed) are the nets bounded one by
one. Curve pieces also keep an object-space *bend bound* ``M >= |C''|``
(:func:`geometry.tessellate.net_second_derivative_bounds`: Wang's for
polynomial pieces, the quotient-rule bound for rational ones), the compute
pipeline's fallback where no screen-space bound exists.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import moderngl
import numpy as np

from curvepatch import geometry
from curvepatch import shaders
from curvepatch.geometry.tessellate import (curve_numerator, homogeneous_net, hull_bounds, inner_numerators,
                                            net_second_derivative_bounds, net_segment_counts, quotient_rule_bounds)

from curvepatch.renderer.gpu.buffers import write_buffer
from curvepatch.renderer.gpu.packing import PackedPrimitives, curve_layout, curve_program_defines, pack_patches, pack_pieces

#: Storage bindings of ``lib/buffers.glsl``: the primitive table, the control points, the per-piece
#: curve index (hair colour variation).
PRIMITIVES_BINDING = shaders.binding("PRIMITIVES")
CONTROL_POINTS_BINDING = shaders.binding("CONTROL_POINTS")
PIECE_CURVE_BINDING = shaders.binding("PIECE_CURVES")
DENOMINATORS_BINDING = shaders.binding("DENOMINATORS")
#: ``u_level_mode`` values of ``lib/tess_uniforms.glsl``: uniform levels, levels from a pixel tolerance.
LEVELS_UNIFORM, LEVELS_SCREEN = 0, 2
#: Parameters where bend bounds are estimated by sampling (pieces without a closed-form bound).
SAMPLES = np.linspace(0.0, 1.0, 257)


def _largest_spectral_norm(matrices: np.ndarray) -> float:
    """``max ||M||_2`` over stacked ``(k, 2, c)`` matrices, in closed form: the square root of the larger
    eigenvalue of the 2 x 2 ``M M^T = [[a, b], [b, d]]``, ``(a + d) / 2 + sqrt(((a - d) / 2)^2 + b^2)``."""
    a = np.einsum("kc,kc->k", matrices[:, 0], matrices[:, 0])
    d = np.einsum("kc,kc->k", matrices[:, 1], matrices[:, 1])
    b = np.einsum("kc,kc->k", matrices[:, 0], matrices[:, 1])
    return float(np.sqrt(0.5 * (a + d) + np.hypot(0.5 * (a - d), b)).max())


@dataclass(frozen=True)
class NetExtent:
    """Maxima over all of an object's nets that bound every net's screen-space count at once.

    :func:`geometry.tessellate.net_segment_counts` bounds a net ``q_i = (w_i P_i, w_i)`` projected to
    pixels: with ``W(P) = g . P + g0`` the clip ``w`` (one row of the MVP)
    and ``N(P) = W pix = H P + h`` (the viewport rows), the projected net has
    weights ``w_i W(P_i)`` and ``a_i = w_i W(P_i) (pix_i - c) = L_c q_i``,
    ``L_c = [H | h] - c [g | g0]``, ``c`` the centre of its pixel box. So its
    differences are ``|D a| <= ||L_c|| |D q|`` and ``|D w| <= |(g, g0)| |D q|``,
    its smallest weight is at least ``min w * min W`` and its radius at most
    ``(max ||H - c g^T|| / min W) * diameter / sqrt(2)`` (the Lipschitz bound of
    ``pix`` times the net's size). Over the control-point box (all corners in
    front of the eye) ``W`` is smallest at a corner, ``c`` lies in the box
    of the projected corners and ``||L_c||`` is convex in ``c``, so its
    largest value is at one of that box's corners. The quotient-rule bound
    grows with every one of these, so the object's maxima of
    ``d1 = (m max|D_u q|, n max|D_v q|)``,
    ``d2 = (m (m-1) max|D_uu q|, m n max|D_uv q|, n (n-1) max|D_vv q|)``
    and of the net diameters bound all of its nets in O(1) per frame.
    """

    box: np.ndarray  # (2, 3): smallest and largest coordinates of the Euclidean control points
    weight_min: float
    rational: bool
    d1: tuple[float, float]
    d2: tuple[float, float, float]
    diameter: float  # largest diagonal of one net's control-point box
    patches: bool

    @functools.cached_property
    def corners(self) -> np.ndarray:
        """The 8 corners of :attr:`box` as homogeneous rows ``(8, 4)``."""
        corners = np.array(list(itertools.product(*self.box.T)))
        return np.concatenate([corners, np.ones((8, 1))], axis=1)

    @classmethod
    def of(cls, groups: list[np.ndarray], patches: bool) -> "NetExtent | None":
        """The extent of homogeneous nets grouped by shape (``(k, m + 1, n + 1, 4)`` each); ``None`` without
        nets or with a weight <= 0 (no quotient-rule bound there)."""
        weight_min = min((float(nets[..., 3].min()) for nets in groups), default=0.0)
        if weight_min <= 0.0:
            return None
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        d1, d2, diameter, rational = np.zeros(2), np.zeros(3), 0.0, False
        for nets in groups:
            m, n = nets.shape[1] - 1, nets.shape[2] - 1
            euclidean = nets[..., :3] / nets[..., 3:]
            flat = euclidean.reshape(len(nets), -1, 3)
            net_lo, net_hi = flat.min(axis=1), flat.max(axis=1)
            lo, hi = np.minimum(lo, net_lo.min(axis=0)), np.maximum(hi, net_hi.max(axis=0))
            diameter = max(diameter, float(np.linalg.norm(net_hi - net_lo, axis=1).max()))
            rational = rational or bool(np.any(nets[..., 3] != 1.0))
            first, second = hull_bounds(nets)
            d1, d2 = np.maximum(d1, first.max(axis=0)), np.maximum(d2, second.max(axis=0))
        return cls(np.stack([lo, hi]), weight_min, rational, tuple(d1), tuple(d2), diameter, patches)

    def count_bound(self, mvp: np.ndarray, viewport, tolerance_px: float) -> float | None:
        """An upper bound of every finite :func:`geometry.tessellate.net_segment_counts` value of the nets, or
        ``None`` when part of the control-point box is behind the eye (then only the per-net bound can tell)."""
        clip = self.corners @ mvp.T
        w = clip[:, 3]
        # The GPU's visibility test per point is w > 1e-6 max(1, |clip.xyz|); over the box w is smallest
        # and |clip.xyz| largest at corners, so this passes for every point of the box.
        if not w.min() > 1e-6 * max(1.0, float(np.linalg.norm(clip[:, :3], axis=1).max())):
            return None
        viewport = np.asarray(viewport, dtype=np.float64)
        pixels = (clip[:, :2] / w[:, None] * 0.5 + 0.5) * viewport
        (x0, y0), (x1, y1) = pixels.min(axis=0), pixels.max(axis=0)
        centres = np.array([[x0, y0], [x0, y1], [x1, y0], [x1, y1]])
        rows = 0.5 * viewport[:, None] * (mvp[:2] + mvp[3])  # [H | h]: N(P) = W pix, affine in P
        g = mvp[3]
        matrices = rows[None] - centres[:, :, None] * g[None, None, :]  # L_c at the box corners
        columns = 4 if self.rational else 3  # polynomial nets: D q has no weight component
        norm_l = _largest_spectral_norm(matrices[..., :columns])
        norm_h = _largest_spectral_norm(matrices[..., :3]) if self.rational else norm_l
        norm_g = float(np.linalg.norm(g[:columns]))
        w_box = float(w.min())
        w_min = w_box * self.weight_min
        radius = norm_h / w_box * self.diameter / math.sqrt(2.0)
        d1, d2 = np.asarray(self.d1), np.asarray(self.d2)
        m_uu, m_uv, m_vv = quotient_rule_bounds(norm_l * d1, norm_l * d2, norm_g * d1, norm_g * d2, radius, w_min)
        # Patches: the inner counts and every edge's (an edge's differences are among its net's).
        bound = max(*inner_numerators(m_uu, m_uv, m_vv), curve_numerator(m_uu), curve_numerator(m_vv)) \
            if self.patches else curve_numerator(m_uu)
        return math.sqrt(float(bound) / tolerance_px)


def curve_bend_bounds(pieces) -> np.ndarray:
    """``M >= |C''|`` per Bezier piece, object units per parameter^2 (see the module docstring)."""
    bounds = np.zeros(len(pieces))
    groups: dict[tuple[int, bool], list[int]] = {}
    for k, piece in enumerate(pieces):
        if piece.is_rational and not np.all(piece.weights > 0):
            # Weights <= 0 (allowed while the denominator stays non-zero) void the quotient-rule
            # bound: estimate max |C''| from samples, with a quarter of margin.
            bounds[k] = 1.25 * float(np.linalg.norm(piece.derivative(SAMPLES, 2), axis=-1).max())
        else:
            groups.setdefault((piece.degree, piece.is_rational), []).append(k)
    for (_, rational), members in groups.items():
        nets = np.stack([homogeneous_net(pieces[k]) for k in members])
        bounds[members] = net_second_derivative_bounds(nets, rational)[0]
    return bounds


class GpuPrimitives:
    """Primitive table + control points of one object on the GPU (``patches`` or curve ``pieces``)."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.table: moderngl.Buffer | None = None
        self.points: moderngl.Buffer | None = None
        self.piece_curves: moderngl.Buffer | None = None
        self.denominators: moderngl.Buffer | None = None
        self.count = 0
        self.max_degree = 0
        self.bounds = np.zeros(0)
        self.pieces: list = []
        self.curve_of_piece = np.zeros(0, dtype=np.int32)
        self.is_patches = False
        self.groups: list[np.ndarray] = []
        self.group_denominators: list[np.ndarray | None] = []
        self.extent: NetExtent | None = None

    def curve_defines(self) -> dict[str, int]:
        """Defines that size a curve program for this object's pieces (``CURVEPATCH_MAX_POINTS`` = degree + 1
        rounded up to 4, 8, 16 or 32; :func:`renderer.gpu.packing.curve_program_defines`): a cubic-only object
        (hair, Catmull-Rom, cubic B-splines) gets the 4-point program, whose bound loops have an eighth of
        the 32-point program's guarded iterations to run and to compile."""
        return curve_program_defines(self.max_degree)

    def update_object_curves(self, obj):
        """Pack a curve object's curves: a curve family's Bezier nets, or the exact Bezier pieces of its curves.

        A curve with no Bezier form (``has_bezier_form`` False, a
        :class:`geometry.NativeCurve`) has no control points: it is returned,
        for the pipeline to evaluate through its own GLSL, and nothing is
        packed. Otherwise returns ``None``.
        """
        if obj.family is not None:
            self.update_nets(obj.family.to_bezier())
            return None
        curves = obj.curves()
        if curves and not curves[0].has_bezier_form:
            return curves[0]
        self.update_curves(curves)
        return None

    def update_nets(self, nets: geometry.BezierNets) -> None:
        """Pack a curve family's equal-degree polynomial pieces straight from their stacked nets."""
        count, size, dimension = nets.control_points.shape
        homogeneous = np.zeros((count, size, 4))
        homogeneous[..., :dimension] = nets.control_points
        homogeneous[..., 3] = 1.0
        table = np.stack([np.arange(count) * size, np.full(count, nets.degree), np.full(count, dimension),
                          np.zeros(count, int)], 1)
        self.curve_of_piece = nets.curve_of_piece.astype(np.int32)
        self.piece_curves = write_buffer(self.ctx, self.piece_curves, self.curve_of_piece.tobytes())
        self.is_patches = False
        self._store(PackedPrimitives(table.astype(np.int32), homogeneous.reshape(-1, 4).astype(np.float32),
                                     dimension, nets.degree), [])
        self.bounds = net_second_derivative_bounds(homogeneous.reshape(count, size, 1, 4), False)[0]

    def update_curves(self, curves) -> None:
        """Pack the exact Bezier pieces of ``curves`` (one object's)."""
        layout = curve_layout(curves)
        packed = pack_pieces(layout.pieces)
        self.is_patches = False
        counts = np.diff(np.append(layout.first_piece, len(layout.pieces)))
        self.curve_of_piece = np.repeat(np.arange(len(curves), dtype=np.int32), counts)
        self.piece_curves = write_buffer(self.ctx, self.piece_curves, self.curve_of_piece.tobytes())
        self._store(packed, layout.pieces)
        self.bounds = curve_bend_bounds(layout.pieces)

    def update_patches(self, patches) -> None:
        """Pack Bezier ``patches`` (one object's, in its patch order)."""
        patches = list(patches)
        self.is_patches = True
        self._store(pack_patches(patches), patches)

    def _store(self, packed, pieces) -> None:
        self.table = write_buffer(self.ctx, self.table, np.ascontiguousarray(packed.table, dtype=np.int32).tobytes())
        self.points = write_buffer(self.ctx, self.points,
                             np.ascontiguousarray(packed.control_points, dtype=np.float32).tobytes())
        self.denominators = write_buffer(self.ctx, self.denominators, packed.denominator_bytes())
        self.count = packed.count
        self.max_degree = packed.max_degree
        self.pieces = list(pieces)
        # Nets grouped by shape for the vectorized screen-space bounds: (m + 1, n + 1) -> (rows, k x net x 4).
        table, points = packed.table, packed.control_points.astype(np.float64)
        shapes = table[:, 1:3] + 1 if self.is_patches else np.stack([table[:, 1] + 1, np.ones(len(table), int)], 1)
        self.groups = []
        self.group_denominators = []
        for shape in np.unique(shapes, axis=0):
            rows = np.nonzero(np.all(shapes == shape, axis=1))[0]
            size = int(shape[0] * shape[1])
            index = table[rows, 0][:, None] + np.arange(size)[None, :]
            self.groups.append(points[index].reshape(len(rows), int(shape[0]), int(shape[1]), 4))
            self.group_denominators.append(None if packed.denominators is None else packed.denominators[rows])
        self.extent = NetExtent.of(self.groups, self.is_patches)

    def screen_subdivisions(self, mvp: np.ndarray, viewport, tolerance_px: float, cap: int) -> int:
        """``S = ceil(N_max / cap)``, the sub-domains per direction that keep the densest primitive's level
        within ``cap``: 1 at once where the object's :class:`NetExtent` bound is within the cap, else from
        :meth:`screen_segments`."""
        if self.extent is not None:
            bound = self.extent.count_bound(mvp, viewport, tolerance_px)
            if bound is not None and bound <= cap:
                return 1
        return math.ceil(self.screen_segments(mvp, viewport, tolerance_px) / cap)

    def screen_segments(self, mvp: np.ndarray, viewport, tolerance_px: float) -> int:
        """The largest per-direction segment count the GPU's control stage will ask for
        (:func:`geometry.tessellate.net_segment_counts` over every net of this object)."""
        best = 1.0
        for nets, denominators in zip(self.groups, self.group_denominators):
            counts = net_segment_counts(nets, tolerance_px, self.is_patches, mvp, viewport,
                                        denominators=denominators)
            finite = counts[np.isfinite(counts)]
            if finite.size:
                best = max(best, float(finite.max()))
        return math.ceil(best)

    def bind(self) -> None:
        self.table.bind_to_storage_buffer(PRIMITIVES_BINDING)
        self.points.bind_to_storage_buffer(CONTROL_POINTS_BINDING)
        self.denominators.bind_to_storage_buffer(DENOMINATORS_BINDING)
        if self.piece_curves is not None:
            self.piece_curves.bind_to_storage_buffer(PIECE_CURVE_BINDING)

    def release(self) -> None:
        for buffer in (self.table, self.points, self.piece_curves, self.denominators):
            if buffer is not None:
                buffer.release()
        self.table = self.points = self.piece_curves = self.denominators = None


def parametric_source(curve, main: str):
    """The package shader ``main`` (``tess/parametric.tese``, ``compute/mesh_parametric.comp``) for an
    expression curve: its generated GLSL (:meth:`geometry.NativeCurve.glsl`, ``parametric_position``
    etc.) as the loader's prelude, as :class:`renderer.gpu.evaluator.GpuEvaluator` builds its kernel."""
    return shaders.load(main, prelude=curve.glsl(), prelude_name=f"<{curve!r}>")
