"""Packing curves and patches into the storage buffers of ``shaders/lib/buffers.glsl``.

Layout (std430, shared with the render pipelines):

* binding 0, the primitive table: one ``ivec4`` per Bezier curve piece
  ``(first_point, degree, dimension, rational)`` or per Bezier patch
  ``(first_point, degree_u, degree_v, rational)``;
* binding 1, the control points: homogeneous ``(w x, w y, w z, w)`` as
  ``vec4`` (``float32``) or ``dvec4`` (``float64`` programs), a piece's
  ``degree + 1`` points in order, a patch's net row-major
  (``first_point + i * (degree_v + 1) + j``). 2D data has ``z = 0``,
  polynomial data ``w = 1``;
* binding 8, the denominator bounds (:attr:`PackedPrimitives.denominators`):
  float32 lower bounds of ``|w|`` over each primitive's domain, one per curve
  piece, five per patch (the patch, then its edges), that the level bound of
  the control stages takes for nets with a weight <= 0
  (:func:`geometry.tessellate.net_denominator_bounds`, rounded down).

Mixed degrees share one buffer, so one dispatch or draw handles them all.
Every curve kind arrives through its exact :meth:`Curve.to_bezier` pieces;
B-spline/NURBS surfaces through :meth:`BSplineSurface.to_bezier`; patch sets
through their Bezier patches.

The CPU reference of a consistency check must see what the GPU sees:
:func:`unpack_pieces` and :func:`unpack_patches` rebuild float64 models
from the (rounded) packed arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from curvepatch.geometry import BezierCurve, BezierPatch, GeometryError
from curvepatch.geometry.curve import Curve
from curvepatch.geometry.surface import Surface
from curvepatch.geometry.tessellate import net_denominator_bounds

#: Highest curve degree the GPU kernels take (``CURVEPATCH_MAX_POINTS`` = 32 in the curve programs).
MAX_CURVE_DEGREE = 31
#: Highest patch degree per direction (the general patch programs, ``CURVEPATCH_BASIS_POINTS`` = 8).
MAX_PATCH_DEGREE = 7
#: Coordinates the GPU carries per point (x, y, z; plus the weight).
MAX_DIMENSION = 3

PRECISIONS = {"float32": np.float32, "float64": np.float64}
#: ``CURVEPATCH_MAX_POINTS`` sizes of the curve programs (control points per piece).
CURVE_PROGRAM_POINTS = (4, 8, 16, 32)
#: ``CURVEPATCH_BASIS_POINTS`` sizes of the patch programs (points per row: bicubic or lower, general).
PATCH_PROGRAM_POINTS = (4, MAX_PATCH_DEGREE + 1)


class GpuLimitError(GeometryError):
    """Input the GPU path cannot take (degree, dimension); the message names the limit."""


def precision_dtype(precision: str) -> type:
    try:
        return PRECISIONS[precision]
    except KeyError:
        raise GeometryError(f"precision: expected 'float32' or 'float64', got {precision!r}") from None


def _program_points(max_degree: int, sizes: tuple[int, ...], what: str) -> int:
    for size in sizes:
        if max_degree + 1 <= size:
            return size
    raise GpuLimitError(f"{what}: degree {max_degree} exceeds the GPU limit of {sizes[-1] - 1}")


def curve_program_defines(max_degree: int) -> dict[str, int]:
    """Defines that size a curve program (``lib/curve.glsl``) for pieces of degree <= ``max_degree``.

    ``CURVEPATCH_MAX_POINTS``: degree + 1 rounded up to 4, 8, 16 or 32.
    """
    return {"CURVEPATCH_MAX_POINTS": _program_points(max_degree, CURVE_PROGRAM_POINTS, "curves")}


def patch_program_defines(max_degree: int) -> dict[str, int]:
    """Defines that size a patch program (``lib/patch.glsl``, ``tess/patch.*``) for degree <= ``max_degree``.

    ``CURVEPATCH_BASIS_POINTS`` 4 for bicubic and lower data, else 8 (the
    default of a program built without it, up to degree 7). The 4-point
    program holds a quarter of the table code, so it JITs faster and
    evaluates faster; on data both can take, both give bitwise-identical
    results (every table loop is guarded by the run-time degree, so spare
    capacity adds no arithmetic). A program meets a patch above its
    capacity with NaN outputs, never with a truncated evaluation.
    """
    return {"CURVEPATCH_BASIS_POINTS": _program_points(max_degree, PATCH_PROGRAM_POINTS, "patches")}


@dataclass(frozen=True)
class PackedPrimitives:
    """A primitive table and its control points, ready for ``ctx.buffer``.

    ``table``: ``(count, 4)`` int32 rows as in the module doc;
    ``control_points``: ``(points, 4)`` homogeneous, float32 or float64;
    ``dimension``: coordinates of the data (1 to 3); ``max_degree``: the
    largest degree (per direction for patches) in the batch;
    ``denominators``: float32 ``(count,)`` for curve pieces or ``(count, 5)``
    for patches (:func:`denominator_bounds`), ``None`` for data whose levels
    need none (polynomial, or not drawn with levels).
    """

    table: np.ndarray
    control_points: np.ndarray
    dimension: int
    max_degree: int
    denominators: np.ndarray | None = None

    def denominator_bytes(self) -> bytes:
        """The DENOMINATORS buffer's contents: at least one float (a buffer cannot be empty), 0 (no bound)
        without :attr:`denominators`."""
        values = np.zeros(1) if self.denominators is None or not self.denominators.size else self.denominators
        return np.ascontiguousarray(values, dtype=np.float32).tobytes()

    @property
    def count(self) -> int:
        return int(self.table.shape[0])


def _homogeneous4(homogeneous: np.ndarray, dimension: int) -> np.ndarray:
    """``(k, d + 1)`` homogeneous rows -> ``(k, 4)`` with zero-padded coordinates."""
    out = np.zeros((homogeneous.shape[0], 4))
    out[:, :dimension] = homogeneous[:, :dimension]
    out[:, 3] = homogeneous[:, dimension]
    return out


def common_dimension(dimensions: set[int], what: str) -> int:
    """The one dimension of a batch (``what``: "curves" or "patches"); at most :data:`MAX_DIMENSION`."""
    if len(dimensions) > 1:
        raise GeometryError(f"{what}: all need one dimension, got {sorted(dimensions)}; evaluate them in separate calls")
    dimension = dimensions.pop()
    if dimension > MAX_DIMENSION:
        raise GpuLimitError(
            f"{what}: {dimension}D data; the GPU path carries at most {MAX_DIMENSION} coordinates per point "
            "(evaluate it on the CPU with the model's own evaluate())"
        )
    return dimension


def _check_primitives(items: list, name: str, kind: str, accepts, limit: int, per: str = "") -> list:
    """Each item is a ``kind`` (``accepts``) of degree <= ``limit`` (``max`` over the patch directions).

    Returns the items' degrees (ints, or tuples for patches), read once.
    """
    degrees = []
    for k, item in enumerate(items):
        if not accepts(item):
            raise GeometryError(f"{name}[{k}]: expected a {kind}, got {type(item).__name__}")
        degree = item.degree
        if (max(degree) if isinstance(degree, tuple) else degree) > limit:
            raise GpuLimitError(
                f"{name}[{k}]: degree {degree} exceeds the GPU limit of {limit}{per} (split it or evaluate it on the CPU)"
            )
        degrees.append(degree)
    return degrees


def as_float32_below(values) -> np.ndarray:
    """``values`` as float32, each rounded toward 0 where the nearest float32 lies above it (a lower bound
    stays one)."""
    values = np.asarray(values, dtype=np.float64)
    rounded = values.astype(np.float32)
    return np.where(rounded.astype(np.float64) > values, np.nextafter(rounded, np.float32(0.0)), rounded)


def denominator_bounds(table: np.ndarray, points: np.ndarray, patches: bool) -> np.ndarray:
    """The DENOMINATORS values of packed data (float32 ``(count,)`` or ``(count, 5)``): 1 for polynomial
    primitives, :func:`geometry.tessellate.net_denominator_bounds` of the packed (rounded) weights of
    rational ones, rounded down to float32."""
    count = table.shape[0]
    bounds = np.ones((count, 5) if patches else count)
    rational = np.nonzero(table[:, 3] != 0)[0]
    shapes = table[:, 1:3] + 1 if patches else np.stack([table[:, 1] + 1, np.ones(count, np.int64)], 1)
    for shape in np.unique(shapes[rational], axis=0):
        rows = rational[np.all(shapes[rational] == shape, axis=1)]
        index = table[rows, 0][:, None] + np.arange(int(shape[0] * shape[1]))[None, :]
        nets = points[index].astype(np.float64).reshape(len(rows), int(shape[0]), int(shape[1]), 4)
        bounds[rows] = net_denominator_bounds(nets, patches)
    return as_float32_below(bounds)


def require_representable(points: np.ndarray, dtype, what: str) -> None:
    """Raise GeometryError when ``points`` hold values beyond the working precision's range: the cast
    would make them infinite and the kernels would compute NaN from them."""
    largest = float(np.max(np.abs(points), initial=0.0))
    limit = float(np.finfo(dtype).max)
    if largest > limit:
        hint = " or use precision='float64'" if np.dtype(dtype) == np.float32 else ""
        raise GeometryError(f"{what}: control points reach {largest:.3g}, beyond the range of the GPU's "
                            f"{np.dtype(dtype).name} ({limit:.3g}); the input overflows: scale it down{hint}")


def _pack(items: list, what: str, dtype, degrees: np.ndarray, polynomial_points) -> PackedPrimitives:
    """Table rows ``(first_point, middle, middle, rational)`` and the homogeneous points of ``items``.

    ``degrees``: ``(count, 1)`` for curve pieces (middle columns: degree,
    dimension) or ``(count, 2)`` for patches (degree_u, degree_v).
    ``polynomial_points(item)``: the control points of a polynomial item
    (any shape ending in ``d``); when no item is rational, the points are
    joined in one concatenation and given ``w = 1`` in one assignment
    instead of one homogeneous array per item.
    """
    if not items:
        return PackedPrimitives(np.zeros((0, 4), np.int32), np.zeros((0, 4), dtype), 0, 0)
    dimension = common_dimension({x.dimension for x in items}, what)
    rational = np.array([x.is_rational for x in items], dtype=np.int64)
    if rational.any():
        rows = [x.homogeneous().reshape(-1, dimension + 1) for x in items]
        counts = np.array([r.shape[0] for r in rows], dtype=np.int64)
        points = _homogeneous4(np.concatenate(rows, axis=0), dimension)
    else:
        counts = np.prod(degrees + 1, axis=1)
        points = np.zeros((int(counts.sum()), 4))
        points[:, :dimension] = np.concatenate([polynomial_points(x).reshape(-1, dimension) for x in items], axis=0)
        points[:, 3] = 1.0
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    middle = degrees if degrees.shape[1] == 2 else np.column_stack([degrees, np.full(len(items), dimension)])
    table = np.column_stack([first, middle, rational]).astype(np.int32)
    require_representable(points, dtype, what)
    points = points.astype(dtype)
    patches = degrees.shape[1] == 2
    return PackedPrimitives(table, points, dimension, int(degrees.max()),
                            denominator_bounds(table, points.astype(np.float32), patches))


def pack_pieces(pieces: Sequence[BezierCurve], precision: str = "float32") -> PackedPrimitives:
    """Pack Bezier pieces (any mix of degrees 0..31, rational or not) into one table."""
    dtype = precision_dtype(precision)
    pieces = list(pieces)
    degrees = _check_primitives(pieces, "pieces", "BezierCurve", lambda s: isinstance(s, BezierCurve), MAX_CURVE_DEGREE)
    return _pack(pieces, "curves", dtype, np.array(degrees, dtype=np.int64).reshape(-1, 1), lambda s: s.control_points)


def pack_patches(patches: Sequence, precision: str = "float32") -> PackedPrimitives:
    """Pack Bezier patches (degrees up to 7 x 7, rational or not) into one table."""
    dtype = precision_dtype(precision)
    patches = list(patches)
    degrees = _check_primitives(patches, "patches", "BezierPatch", lambda p: isinstance(p, BezierPatch),
                                MAX_PATCH_DEGREE, " per direction")
    return _pack(patches, "patches", dtype, np.array(degrees, dtype=np.int64).reshape(-1, 2), lambda p: p.control_net)


def _unpack_rows(packed: PackedPrimitives, index: int, count: int) -> tuple[np.ndarray, np.ndarray, bool]:
    first, _, _, rational = (int(x) for x in packed.table[index])
    rows = packed.control_points[first : first + count].astype(np.float64)
    weights = rows[:, 3]
    points = rows[:, : packed.dimension] / weights[:, None] if rational else rows[:, : packed.dimension]
    return points, weights, bool(rational)


def unpack_pieces(packed: PackedPrimitives) -> list[BezierCurve]:
    """The float64 Bezier pieces that the packed (rounded) data represents."""
    pieces = []
    for index in range(packed.count):
        degree = int(packed.table[index, 1])
        points, weights, rational = _unpack_rows(packed, index, degree + 1)
        pieces.append(BezierCurve(points, weights) if rational else BezierCurve(points))
    return pieces


def unpack_patches(packed: PackedPrimitives) -> list:
    """The float64 Bezier patches that the packed (rounded) data represents."""
    patches = []
    for index in range(packed.count):
        m, n = int(packed.table[index, 1]), int(packed.table[index, 2])
        points, weights, rational = _unpack_rows(packed, index, (m + 1) * (n + 1))
        net = points.reshape(m + 1, n + 1, packed.dimension)
        patches.append(BezierPatch(net, weights.reshape(m + 1, n + 1)) if rational else BezierPatch(net))
    return patches


# -- whole curves and surfaces: which Bezier piece holds a parameter ------------------------------
@dataclass(frozen=True)
class PiecewiseLayout:
    """Models (curves or surfaces) flattened into Bezier pieces.

    ``pieces``: every Bezier piece in order; model ``k`` owns pieces
    ``first_piece[k] ...``, laid out over its ``breakpoints[k]`` (curves: one
    array; surfaces: ``(bu, bv)`` with pieces ``[i][j]`` row-major).
    """

    pieces: list
    first_piece: np.ndarray
    breakpoints: list
    domains: list
    #: True when it is known without comparing arrays that every model is one piece over the same
    #: breakpoints (a list of plain BezierCurve); False means "not known", not "not shared".
    single_pieces: bool = False


def curve_layout(curves: Sequence[Curve]) -> PiecewiseLayout:
    """Pieces and breakpoints of ``curves`` (each via ``to_bezier()``)."""
    curves = list(curves)
    if curves and all(type(c) is BezierCurve for c in curves):
        # A plain Bezier curve is its own one piece on [0, 1]: no per-curve to_bezier()/breakpoints() calls.
        unit = np.array([0.0, 1.0])
        return PiecewiseLayout(curves, np.arange(len(curves), dtype=np.int64), [unit] * len(curves),
                               [(0.0, 1.0)] * len(curves), single_pieces=True)
    pieces: list[BezierCurve] = []
    first = []
    breakpoints = []
    domains = []
    for k, curve in enumerate(curves):
        if not isinstance(curve, Curve):
            raise GeometryError(f"curves[{k}]: expected a curve (geometry.Curve), got {type(curve).__name__}")
        parts = curve.to_bezier()
        cuts = np.asarray(curve.breakpoints(), dtype=np.float64)
        if cuts.size != len(parts) + 1:
            raise GeometryError(
                f"curves[{k}]: {type(curve).__name__}.to_bezier() gave {len(parts)} pieces but breakpoints() "
                f"has {cuts.size - 1} intervals; the GPU maps t to piece j on [b_j, b_(j+1)]"
            )
        first.append(len(pieces))
        pieces.extend(parts)
        breakpoints.append(cuts)
        domains.append(tuple(float(x) for x in curve.domain))
    return PiecewiseLayout(pieces, np.array(first, dtype=np.int64), breakpoints, domains)


def surface_layout(surfaces: Sequence) -> PiecewiseLayout:
    """Pieces of :class:`geometry.Surface` models (a Bezier patch is its own one piece; B-spline/NURBS
    surfaces give their Bezier grid, row-major, through ``to_bezier()`` and ``breakpoints()``)."""
    pieces = []
    first = []
    breakpoints = []
    domains = []
    for k, surface in enumerate(surfaces):
        if not isinstance(surface, Surface):
            raise GeometryError(
                f"patches[{k}]: expected a BezierPatch or a BSplineSurface, got {type(surface).__name__} "
                "(pass a PatchSet's .patches)"
            )
        first.append(len(pieces))
        patches = surface.to_bezier()
        bu, bv = (np.asarray(b, dtype=np.float64) for b in surface.breakpoints())
        if len(patches) != (bu.size - 1) * (bv.size - 1):
            raise GeometryError(f"patches[{k}]: to_bezier() gave {len(patches)} patches, but breakpoints() has "
                                f"{bu.size - 1} x {bv.size - 1} cells")
        pieces.extend(patches)
        breakpoints.append((bu, bv))
        domains.append(tuple(tuple(float(x) for x in d) for d in surface.domain))
    return PiecewiseLayout(pieces, np.array(first, dtype=np.int64), breakpoints, domains)


def locate(breakpoints: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Piece index, local parameter in [0, 1] and ``1 / width`` for each ``t`` (already in the domain).

    Piece ``j`` covers ``[b_j, b_(j+1)]``; an interior breakpoint belongs to
    the piece that starts there, the domain's end to the last piece.
    """
    pieces = breakpoints.size - 1
    index = np.clip(np.searchsorted(breakpoints, t, side="right") - 1, 0, pieces - 1)
    lo = breakpoints[index]
    width = breakpoints[index + 1] - lo
    local = np.clip((t - lo) / width, 0.0, 1.0)
    return index, local, 1.0 / width


def group_by_breakpoints(breakpoints: list) -> dict[bytes, list[int]]:
    """Model indices grouped by identical breakpoint arrays (so each group maps t once)."""
    groups: dict[bytes, list[int]] = {}
    for k, cuts in enumerate(breakpoints):
        key = b"|".join(np.ascontiguousarray(c).tobytes() for c in cuts) if isinstance(cuts, tuple) else cuts.tobytes()
        groups.setdefault(key, []).append(k)
    return groups
