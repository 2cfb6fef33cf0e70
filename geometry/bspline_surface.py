"""Tensor-product B-spline and NURBS surfaces, and the exact quadrics built from them.

``S(u, v) = sum_i sum_j N_(i,p)(u) N_(j,q)(v) w_ij P_ij / sum_i sum_j N_(i,p)(u) N_(j,q)(v) w_ij``
on ``[u_p, u_(n_u)] x [v_q, v_(n_v)]`` (``w_ij = 1``: a polynomial B-spline
surface). Everything runs on the homogeneous coefficients
``H_ij = (w_ij P_ij, w_ij)`` through :mod:`geometry.knots` (which works on
axis 0 of any array, so a control net is a spline in ``u`` whose
coefficients are rows, and its transpose one in ``v``); only the final
division is rational.

Exact quadrics: the quadratic NURBS circle (9 control points on the
circumscribed square, weights ``1, sqrt(2)/2, 1, ...``, double knots at the
quarters) swept around an axis turns any profile curve into a surface of
revolution, which gives the sphere (a semicircle profile), the torus (a full
circle) and the cylinder (a segment).
"""

from __future__ import annotations

import math

import numpy as np

from ._rational import control_from
from ._surface import TensorSurface, as_control_net
from .validation import (
    DomainError,
    GeometryError,
    as_direction,
    as_int,
    as_parameter,
    as_point,
    as_scalar,
    positive_scalar,
)
from . import bspline_ops
from .bezier import BezierCurve
from .bspline import BSplineCurve
from .knots import basis_function_derivatives, de_boor, decompose_to_bezier, insert_knot, validate_knots
from .mesh import Mesh
from .patch import BezierPatch
from .patchset import PatchSet
from .tessellate import patch_segment_counts, resolution

#: Parameters per block in pointwise evaluation (bounds the gathered ``(k, p+1, q+1, c)`` work array).
_BLOCK = 1 << 13
#: Knots of the quadratic NURBS circle on [0, 1] and the square-coordinates of its 9 control points.
_CIRCLE_KNOTS = np.array([0.0, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.0])
_CIRCLE_SQUARE = np.array(
    [[1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [-1.0, 1.0], [-1.0, 0.0], [-1.0, -1.0], [0.0, -1.0], [1.0, -1.0], [1.0, 0.0]]
)
_CIRCLE_WEIGHTS = np.array([1.0, math.sqrt(0.5)] * 4 + [1.0])


class BSplineSurface(TensorSurface):
    """B-spline (NURBS when ``weights`` are given) surface of degree ``(p, q)``.

    ``control_net``: ``(n_u, n_v, d)``; ``knots_u``: ``n_u + p + 1`` values,
    ``knots_v``: ``n_v + q + 1`` values, each valid for a curve (see
    :func:`geometry.knots.validate_knots`); ``degree_u``, ``degree_v`` >= 1;
    ``weights``: ``(n_u, n_v)``, all >= 0 (a weight 0 removes its control
    point from both sums; where every weight acting on ``(u, v)`` is 0 the
    denominator vanishes and evaluating there is a DomainError naming
    ``u, v``; :meth:`to_bezier` and what builds on it, tessellation
    included, need weights > 0). Domain
    ``[knots_u[p], knots_u[n_u]] x [knots_v[q], knots_v[n_v]]``; outside it
    is a DomainError. At interior knots derivatives are one-sided from the
    right (from the left at the domain end). Instances are immutable.
    """

    def __init__(self, control_net, knots_u, knots_v, degree_u: int, degree_v: int, weights=None):
        net = as_control_net(control_net)
        p = as_int(degree_u, "degree_u", minimum=1)
        q = as_int(degree_v, "degree_v", minimum=1)
        n_u, n_v = net.shape[:2]
        ku = np.array(validate_knots(knots_u, p, n_u, "knots_u"), dtype=np.float64)
        kv = np.array(validate_knots(knots_v, q, n_v, "knots_v"), dtype=np.float64)
        for array in (ku, kv):
            array.setflags(write=False)
        self._knots_u, self._knots_v, self._p, self._q = ku, kv, p, q
        self._set_control(net, weights, positive=False)
        if self._weights is not None and np.any(self._weights < 0):
            bad = tuple(int(i) for i in np.argwhere(self._weights < 0)[0])
            raise GeometryError(
                f"weights: B-spline surface weights must be >= 0, got {float(self._weights[bad])!r} at index {bad}"
            )

    # -- properties -----------------------------------------------------------------------
    @property
    def knots_u(self) -> np.ndarray:
        """Knot vector in ``u``, ``(n_u + p + 1,)`` (read-only float64)."""
        return self._knots_u

    @property
    def knots_v(self) -> np.ndarray:
        """Knot vector in ``v``, ``(n_v + q + 1,)`` (read-only float64)."""
        return self._knots_v

    @property
    def degree(self) -> tuple[int, int]:
        """``(p, q)``: degrees in ``u`` and ``v``."""
        return self._p, self._q

    @property
    def domain(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((knots_u[p], knots_u[n_u]), (knots_v[q], knots_v[n_v]))``."""
        n_u, n_v = self._control.shape[:2]
        return (
            (float(self._knots_u[self._p]), float(self._knots_u[n_u])),
            (float(self._knots_v[self._q]), float(self._knots_v[n_v])),
        )

    def _rebuild(self, coefficients: np.ndarray, knots_u: np.ndarray, knots_v: np.ndarray) -> "BSplineSurface":
        """A surface of the same kind from coefficients laid out as ``_coefficients`` (homogeneous if rational)."""
        points, weights = control_from(coefficients, self.is_rational)
        return BSplineSurface(points, knots_u, knots_v, self._p, self._q, weights)

    def __repr__(self) -> str:
        kind = "NURBS" if self.is_rational else "B-spline"
        return (
            f"BSplineSurface({kind}, degree={self.degree}, control_net={self._control.shape[:2]}, "
            f"dimension={self.dimension}, domain={self.domain})"
        )

    def breakpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """Distinct knots of each domain, ends included: the Bezier patches of :meth:`to_bezier` lie between them."""
        n_u, n_v = self._control.shape[:2]
        return np.unique(self._knots_u[self._p : n_u + 1]), np.unique(self._knots_v[self._q : n_v + 1])

    # -- evaluation (the rest is TensorSurface's) -----------------------------------------------
    def _homogeneous_table(self, u: np.ndarray, v: np.ndarray, max_du: int, max_dv: int) -> np.ndarray:
        """Derivative table of the coefficients ``(max_du + 1, max_dv + 1) + S + (c,)`` at points ``(u, v)`` of shape ``S``.

        Per point: the non-zero basis derivatives of its spans,
        ``T[a, b] = sum_i sum_j N_i^(a)(u) N_j^(b)(v) H_(span_u - p + i, span_v - q + j)``.
        """
        p, q = self._p, self._q
        coefficients = self._coefficients
        c = coefficients.shape[2]
        flat_u, flat_v = u.reshape(-1), v.reshape(-1)
        table = np.empty((max_du + 1, max_dv + 1, flat_u.size, c))
        for start in range(0, flat_u.size, _BLOCK):
            bu_span, bu = basis_function_derivatives(self._knots_u, p, flat_u[start : start + _BLOCK], max_du)
            bv_span, bv = basis_function_derivatives(self._knots_v, q, flat_v[start : start + _BLOCK], max_dv)
            rows = bu_span[:, None] - p + np.arange(p + 1)
            columns = bv_span[:, None] - q + np.arange(q + 1)
            local = coefficients[rows[:, :, None], columns[:, None, :]]  # (k, p+1, q+1, c)
            for a in range(max_du + 1):
                partial = np.einsum("ki,kijc->kjc", bu[:, a], local)
                for b in range(max_dv + 1):
                    table[a, b, start : start + _BLOCK] = np.einsum("kj,kjc->kc", bv[:, b], partial)
        table = table.reshape((max_du + 1, max_dv + 1) + u.shape + (c,))
        if self.is_rational:
            _check_denominator(table[0, 0, ..., -1], np.broadcast_to(u, v.shape), v)
        return table

    def _grid_table(self, us: np.ndarray, vs: np.ndarray, max_du: int, max_dv: int) -> np.ndarray:
        """:meth:`TensorSurface._grid_table` after checking the rational denominator on the grid."""
        if self.is_rational and np.any(self._weights == 0):
            bu, bv = self._basis_matrices(us, vs, 0, 0)
            denominator = bu[0] @ self._weights @ bv[0].T
            grid_u, grid_v = np.meshgrid(us, vs, indexing="ij")
            _check_denominator(denominator, grid_u, grid_v)
        return super()._grid_table(us, vs, max_du, max_dv)

    def _basis_matrices(self, us: np.ndarray, vs: np.ndarray, max_du: int, max_dv: int):
        """Dense collocation matrices ``bu[a] (nu, n_u)``, ``bv[b] (nv, n_v)`` of the basis derivatives."""
        n_u, n_v = self._control.shape[:2]
        return (
            _collocation(self._knots_u, self._p, n_u, us, max_du),
            _collocation(self._knots_v, self._q, n_v, vs, max_dv),
        )

    # -- editing and conversion ----------------------------------------------------------------
    def insert_knot_u(self, u: float, times: int = 1) -> "BSplineSurface":
        """The same surface with knot ``u`` inserted ``times`` times in ``knots_u`` (Boehm, on every column)."""
        u = float(as_parameter(as_scalar(u, "u"), self.domain[0], "u"))
        knots, coefficients = insert_knot(self._knots_u, self._p, self._coefficients, u, times)
        return self._rebuild(coefficients, knots, self._knots_v)

    def insert_knot_v(self, v: float, times: int = 1) -> "BSplineSurface":
        """The same surface with knot ``v`` inserted ``times`` times in ``knots_v`` (Boehm, on every row)."""
        v = float(as_parameter(as_scalar(v, "v"), self.domain[1], "v"))
        knots, coefficients = insert_knot(self._knots_v, self._q, self._coefficients.transpose(1, 0, 2), v, times)
        return self._rebuild(coefficients.transpose(1, 0, 2), self._knots_u, knots)

    def _along(self, axis: int) -> tuple[np.ndarray, int, np.ndarray]:
        """``(knots, degree, coefficients)`` with the coefficients' axis 0 running along ``u`` (0) or ``v`` (1)."""
        if axis == 0:
            return self._knots_u, self._p, self._coefficients
        return self._knots_v, self._q, self._coefficients.transpose(1, 0, 2)

    def _from_along(self, axis: int, knots: np.ndarray, degree: int, coefficients: np.ndarray) -> "BSplineSurface":
        """Inverse of :meth:`_along`: a surface with new knots, degree and coefficients in one direction."""
        if axis == 0:
            ku, kv, p, q, net = knots, self._knots_v, degree, self._q, coefficients
        else:
            ku, kv, p, q, net = self._knots_u, knots, self._p, degree, coefficients.transpose(1, 0, 2)
        if not self.is_rational:
            return BSplineSurface(net, ku, kv, p, q)
        weights = net[..., -1]
        safe = np.where(weights[..., None] != 0, weights[..., None], 1.0)
        return BSplineSurface(net[..., :-1] / safe, ku, kv, p, q, weights)

    def elevate(self, du: int = 0, dv: int = 0) -> "BSplineSurface":
        """The same surface as degree ``(p + du, q + dv)`` with the fewest control points (exact).

        Each direction as for curves (:meth:`BSplineCurve.elevate`, every
        knot gains ``du`` resp. ``dv`` copies), applied to every row or
        column of the homogeneous net at once.
        """
        du = as_int(du, "du", minimum=0)
        dv = as_int(dv, "dv", minimum=0)
        surface = self
        for axis, times in ((0, du), (1, dv)):
            if times:
                knots, degree, coefficients = surface._along(axis)
                knots, coefficients = bspline_ops.elevate(knots, degree, coefficients, times)
                surface = surface._from_along(axis, knots, degree + times, coefficients)
        return surface

    def _split(self, axis: int, value, name: str) -> tuple["BSplineSurface", "BSplineSurface"]:
        lo, hi = self.domain[axis]
        t = float(as_parameter(as_scalar(value, name), (lo, hi), name))
        if not lo < t < hi:
            raise DomainError(f"{name}: {t!r} must lie strictly inside the domain ({lo!r}, {hi!r}) to split there")
        knots, degree, coefficients = self._along(axis)
        knots, coefficients = bspline_ops.clamp(knots, degree, coefficients)
        (kl, cl), (kr, cr) = bspline_ops.split(knots, degree, coefficients, t)
        return self._from_along(axis, kl, degree, cl), self._from_along(axis, kr, degree, cr)

    def split_u(self, u: float) -> tuple["BSplineSurface", "BSplineSurface"]:
        """The pieces on ``u`` in ``[lo, u]`` and ``[u, hi]``: clamped surfaces over their sub-domains (exact).

        Knot insertion up to multiplicity ``p`` at ``u`` in every column
        (see :meth:`BSplineCurve.split`); the pieces share the isocurve at ``u``.
        """
        return self._split(0, u, "u")

    def split_v(self, v: float) -> tuple["BSplineSurface", "BSplineSurface"]:
        """The pieces on ``v`` in ``[lo, v]`` and ``[v, hi]`` (see :meth:`split_u`)."""
        return self._split(1, v, "v")

    def isocurve(self, u: float | None = None, v: float | None = None) -> BSplineCurve:
        """The curve ``S(u, .)`` (give ``u``) or ``S(., v)`` (give ``v``) as an exact :class:`BSplineCurve`.

        Fixed ``u``: control points ``Q_j = sum_i N_(i,p)(u) H_ij`` (de Boor
        on the homogeneous net's columns), the ``v`` knots and degree ``q``;
        NURBS give a NURBS curve. Its domain is the surface's ``v`` domain.
        """
        if (u is None) == (v is None):
            raise GeometryError("isocurve: give exactly one of u= (a curve in v) or v= (a curve in u)")
        axis, value, name = (0, u, "u") if u is not None else (1, v, "v")
        t = as_parameter(as_scalar(value, name), self.domain[axis], name)
        knots, degree, coefficients = self._along(axis)
        other_knots, other_degree, _ = self._along(1 - axis)
        rows = de_boor(knots, degree, coefficients, t)
        if not self.is_rational:
            return BSplineCurve(rows, other_knots, other_degree)
        weights = rows[:, -1]
        safe = np.where(weights != 0, weights, 1.0)
        return BSplineCurve(rows[:, :-1] / safe[:, None], other_knots, other_degree, weights)

    def _remove_knot(self, axis: int, value, times, tolerance, name: str) -> tuple["BSplineSurface", int]:
        lo, hi = self.domain[axis]
        knots, degree, coefficients = self._along(axis)
        t = float(as_scalar(value, name))
        present = int(np.count_nonzero(knots == t))
        if not (lo < t < hi) or present == 0:
            raise GeometryError(
                f"{name}: {t!r} is not an interior knot of this surface; interior knots are "
                f"{np.unique(knots[(knots > lo) & (knots < hi)]).tolist()}"
            )
        times = present if times is None else as_int(times, "times", minimum=1)
        limit = 1e-12 * max(1.0, float(np.abs(self._control).max())) if tolerance is None else positive_scalar(
            tolerance, "tolerance"
        )
        count, knots, coefficients, _ = bspline_ops.remove_knot(
            knots, degree, coefficients, t, min(times, present), limit, self.is_rational
        )
        return (self if count == 0 else self._from_along(axis, knots, degree, coefficients)), count

    def remove_knot_u(self, u: float, times: int | None = None, *, tolerance: float | None = None):
        """Remove the interior knot ``u`` of ``knots_u`` up to ``times`` times: ``(surface, removed)``.

        Tiller's algorithm on every column at once, as for curves
        (:meth:`BSplineCurve.remove_knot`): the surface moves at most
        ``tolerance`` (model units; None: round-off only) anywhere, proven
        by the coefficient bound over the whole net.
        """
        return self._remove_knot(0, u, times, tolerance, "u")

    def remove_knot_v(self, v: float, times: int | None = None, *, tolerance: float | None = None):
        """Remove the interior knot ``v`` of ``knots_v`` up to ``times`` times: ``(surface, removed)`` (see :meth:`remove_knot_u`)."""
        return self._remove_knot(1, v, times, tolerance, "v")

    def to_bezier(self) -> tuple[BezierPatch, ...]:
        """Exact Bezier form, flat and row-major: patch ``i * s_v + j`` is the surface on
        ``[bu_i, bu_(i+1)] x [bv_j, bv_(j+1)]`` (:meth:`breakpoints`, ``s_v = bv.size - 1``),
        reparameterized to [0, 1]^2 (see :meth:`to_bezier_grid`)."""
        return tuple(patch for row in self.to_bezier_grid() for patch in row)

    def to_bezier_grid(self) -> list[list[BezierPatch]]:
        """Exact Bezier form as rows: ``patches[i][j]`` is the surface on ``[bu_i, bu_(i+1)] x [bv_j, bv_(j+1)]``
        (:meth:`breakpoints`), reparameterized to [0, 1]^2.

        Extraction in ``u`` (every column of the net is a spline in ``u``),
        then in ``v``, by :func:`geometry.knots.decompose_to_bezier`. The
        pieces are assembled into one ``C^0`` net of shape
        ``(s_u p + 1, s_v q + 1)`` and sliced, so neighbouring patches hold
        bit-identical boundary control points (needed for crack-free
        tessellation).
        """
        p, q = self._p, self._q
        _, by_u = decompose_to_bezier(self._knots_u, p, self._coefficients)  # (s_u, p+1, n_v, c)
        s_u = by_u.shape[0]
        columns = by_u.reshape(s_u * (p + 1), by_u.shape[2], -1).transpose(1, 0, 2)  # (n_v, s_u (p+1), c)
        _, by_v = decompose_to_bezier(self._knots_v, q, columns)  # (s_v, q+1, s_u (p+1), c)
        s_v = by_v.shape[0]
        c = self._coefficients.shape[2]
        pieces = by_v.reshape(s_v, q + 1, s_u, p + 1, c).transpose(2, 3, 0, 1, 4)  # (s_u, p+1, s_v, q+1, c)
        big = np.empty((s_u * p + 1, s_v * q + 1, c))
        for i in range(s_u):
            for j in range(s_v):
                big[i * p : (i + 1) * p + 1, j * q : (j + 1) * q + 1] = pieces[i, :, j]
        if self.is_rational and np.any(big[..., -1] <= 0):
            raise GeometryError(
                "weights: Bezier patches need weights > 0, and this surface's weight-0 control points leave "
                "weight-0 Bezier points; evaluate it directly instead of converting it"
            )
        points, w = control_from(big, self.is_rational)
        if self.is_rational:
            _snap_collapsed_edges(points, p, q)
        return [
            [
                BezierPatch(
                    points[i * p : (i + 1) * p + 1, j * q : (j + 1) * q + 1],
                    None if w is None else w[i * p : (i + 1) * p + 1, j * q : (j + 1) * q + 1],
                )
                for j in range(s_v)
            ]
            for i in range(s_u)
        ]

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` of the surface itself (its Bezier patches' boxes, see :meth:`BezierPatch.bounding_box`)."""
        return self.to_patchset().bounding_box()

    def to_patchset(self) -> PatchSet:
        """The Bezier patches of :meth:`to_bezier` as a :class:`PatchSet` (row-major: ``i * s_v + j``)."""
        return PatchSet(self.to_bezier())

    def tessellate(self, nu: int | None = None, nv: int | None = None, *, tolerance: float | None = None) -> Mesh:
        """Crack-free triangle mesh; ``uvs`` are this surface's own parameters.

        ``tessellate(nu, nv)``: about ``nu x nv`` segments over the whole
        domain (span ``k`` gets ``ceil(n * width_k / width)``, at least 1);
        ``tessellate(tolerance=eps)``: chordal error <= ``eps`` per Bezier
        patch (:func:`geometry.tessellate.patch_segment_counts`). Counts are then
        unified across spans and the seam of closed surfaces
        (:meth:`PatchSet.segment_counts`); the vertex layout is the
        PatchSet's, patch ``i * s_v + j``.
        """
        self._require_3d("tessellate")
        nu, nv, tolerance = resolution(nu, nv, tolerance)
        patchset = self.to_patchset()
        breaks_u, breaks_v = self.breakpoints()
        if tolerance is None:
            per_u = [max(1, math.ceil(nu * w / (breaks_u[-1] - breaks_u[0]) - 1e-9)) for w in np.diff(breaks_u)]
            per_v = [max(1, math.ceil(nv * w / (breaks_v[-1] - breaks_v[0]) - 1e-9)) for w in np.diff(breaks_v)]
            initial = np.array([[a, b] for a in per_u for b in per_v], dtype=np.int64)
        else:
            initial = np.array([patch_segment_counts(patch, tolerance) for patch in patchset], dtype=np.int64)
        counts = patchset.unify_counts(initial)
        mesh = patchset.tessellate_counts(counts)
        uvs = mesh.uvs.copy()
        offset = 0
        s_v = breaks_v.size - 1
        for k, (cu, cv) in enumerate(counts):
            i, j = divmod(k, s_v)
            size = (cu + 1) * (cv + 1)
            block = slice(offset, offset + size)
            uvs[block, 0] = breaks_u[i] + uvs[block, 0] * (breaks_u[i + 1] - breaks_u[i])
            uvs[block, 1] = breaks_v[j] + uvs[block, 1] * (breaks_v[j + 1] - breaks_v[j])
            offset += size
        return Mesh(mesh.positions, mesh.triangles, mesh.normals, uvs)


def _check_denominator(denominator: np.ndarray, u: np.ndarray, v: np.ndarray) -> None:
    """DomainError naming ``u, v`` where the rational denominator is 0 (only with weight-0 control points)."""
    vanishing = ~(denominator > 0)
    if np.any(vanishing):
        index = np.argwhere(vanishing)[0] if vanishing.ndim else ()
        bad_u, bad_v = float(u[tuple(index)]), float(v[tuple(index)])
        raise DomainError(
            f"u, v: the rational denominator vanishes at (u, v) = ({bad_u!r}, {bad_v!r}) (every control point "
            "acting there has weight 0); evaluate elsewhere or give those control points weights > 0"
        )


def _collocation(knots: np.ndarray, degree: int, count: int, t: np.ndarray, order: int) -> list[np.ndarray]:
    """Dense basis-derivative matrices ``(t.size, count)`` for orders ``0..order``."""
    span, values = basis_function_derivatives(knots, degree, t, order)
    columns = span[:, None] - degree + np.arange(degree + 1)
    matrices = []
    for r in range(order + 1):
        dense = np.zeros((t.size, count))
        dense[np.arange(t.size)[:, None], columns] = values[:, r]
        matrices.append(dense)
    return matrices


def _snap_collapsed_edges(points: np.ndarray, p: int, q: int) -> None:
    """Make nearly collapsed patch edges of a projected C0 net ``(s_u p + 1, s_v q + 1, d)`` exact (in place).

    The projection ``(w P) / w`` of a pole (one point with different
    weights) differs from ``P`` by an ulp or so from entry to entry; a pole
    must be one exact point so that it is recognised as a collapsed edge
    and its mesh vertices coincide.
    """
    tolerance = 1e-13 * max(1.0, float(np.abs(points).max()))
    rows, columns = points.shape[0], points.shape[1]
    segments = [(slice(i, i + 1), slice(j, j + q + 1)) for i in range(0, rows, p) for j in range(0, columns - 1, q)]
    segments += [(slice(i, i + p + 1), slice(j, j + 1)) for j in range(0, columns, q) for i in range(0, rows - 1, p)]
    for rows_slice, columns_slice in segments:
        edge = points[rows_slice, columns_slice]
        first = edge.reshape(-1, edge.shape[-1])[0].copy()
        if np.abs(edge - first).max() <= tolerance:
            points[rows_slice, columns_slice] = first


# -- constructors -------------------------------------------------------------------------------
def _as_bspline_curve(curve, name: str) -> BSplineCurve:
    """A BezierCurve or BSplineCurve as a BSplineCurve (weights >= 0, degree >= 1)."""
    if isinstance(curve, BSplineCurve):
        return curve
    if isinstance(curve, BezierCurve):
        if curve.degree < 1:
            raise GeometryError(f"{name}: a degree-0 Bezier curve is a single point; give a curve of degree >= 1")
        if curve.is_rational and np.any(curve.weights < 0):
            raise GeometryError(
                f"{name}: NURBS surfaces need weights >= 0; this rational curve has weights {curve.weights.tolist()}"
            )
        return BSplineCurve.from_bezier([curve])
    raise GeometryError(f"{name}: expected a BezierCurve or BSplineCurve, got {type(curve).__name__}")


def _arc_square(angle: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Square coordinates ``(2 k + 1, 2)``, weights and knots of the quadratic NURBS arc from 0 to ``angle``.

    ``k = ceil(angle / 90 degrees)`` rational quadratic pieces of equal
    angle ``a``: end points ``(cos, sin)`` of the multiples of ``a``, middle
    points on the tangents' intersection, ``(cos, sin)`` of the half-way
    angle divided by ``cos(a / 2)``, with weight ``cos(a / 2)``; double
    interior knots at ``j / k``. The full turn is the classic 9-point circle.
    """
    if angle == 2.0 * math.pi:
        return _CIRCLE_SQUARE, _CIRCLE_WEIGHTS, _CIRCLE_KNOTS
    count = max(1, math.ceil(angle / (0.5 * math.pi) - 1e-12))
    step = angle / count
    angles = np.arange(2 * count + 1) * (0.5 * step)
    square = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    square[1::2] /= math.cos(0.5 * step)
    weights = np.ones(2 * count + 1)
    weights[1::2] = math.cos(0.5 * step)
    inner = np.repeat(np.arange(1, count) / count, 2)
    knots = np.concatenate([[0.0, 0.0, 0.0], inner, [1.0, 1.0, 1.0]])
    return square, weights, knots


def surface_of_revolution(
    profile, axis=(0.0, 0.0, 1.0), origin=(0.0, 0.0, 0.0), angle: float = 2.0 * math.pi
) -> BSplineSurface:
    """Revolution of a 3D ``profile`` (BezierCurve or BSplineCurve) about the line ``origin + s axis``.

    ``angle`` in (0, 2 pi] radians (default the full turn). ``u`` in [0, 1]
    is the rotation from the profile (counter-clockwise seen from the tip of
    ``axis``; exact: quadratic NURBS arcs of at most 90 degrees each, see
    :func:`_arc_square`; the full turn is the 9-point circle), ``v`` the
    profile's own parameter. Each profile control point ``Q_j`` (weight
    ``w_j``) becomes the circle around its foot ``O_j`` on the axis with
    radius vector ``X_j = Q_j - O_j`` and ``Y_j = axis x X_j``: control
    points ``O_j + a X_j + b Y_j`` for the square's ``(a, b)``, weights
    ``w_j`` times the circle's. A profile point on the axis (a pole) makes
    all 9 points equal, exactly. With the profile running along ``+axis``
    on the side ``X``, the normals ``Su x Sv`` point away from the axis.
    """
    curve = _as_bspline_curve(profile, "profile")
    if curve.dimension != 3:
        raise GeometryError(f"profile: needs a 3D curve, got dimension {curve.dimension}")
    turn = positive_scalar(angle, "angle")
    if turn > 2.0 * math.pi:
        raise GeometryError(f"angle: must lie in (0, 2 pi] radians, got {turn!r}")
    square, arc_weights, arc_knots = _arc_square(turn)
    direction = as_direction(axis, "axis")
    base = as_point(origin, "origin", dimension=3)
    points = curve.control_points
    offsets = points - base
    feet = base + (offsets @ direction)[:, None] * direction
    radial = points - feet
    scale = max(1.0, float(np.abs(points).max()))
    on_axis = np.linalg.norm(radial, axis=1) <= 1e-14 * scale
    feet[on_axis] = points[on_axis]
    radial[on_axis] = 0.0
    tangential = np.cross(direction, radial)
    a = square[:, 0][:, None, None]
    b = square[:, 1][:, None, None]
    net = feet[None] + a * radial[None] + b * tangential[None]  # (2 k + 1, n, 3)
    net[:, on_axis] = points[on_axis]
    profile_weights = np.ones(points.shape[0]) if curve.weights is None else curve.weights
    weights = arc_weights[:, None] * profile_weights[None, :]
    return BSplineSurface(net, arc_knots, curve.knots, 2, curve.degree, weights)


def nurbs_sphere(center=(0.0, 0.0, 0.0), radius: float = 1.0) -> BSplineSurface:
    """Exact sphere: the semicircle from the south to the north pole revolved about ``z``.

    Degree (2, 2), net 9 x 5, ``u`` = longitude from ``+x``, ``v`` = latitude
    from south (``v = 0``) to north (``v = 1``); outward normals; the poles
    are collapsed edges (limit normals there).
    """
    c = as_point(center, "center", dimension=3)
    r = positive_scalar(radius, "radius")
    profile = c + np.array([[0.0, 0.0, -r], [r, 0.0, -r], [r, 0.0, 0.0], [r, 0.0, r], [0.0, 0.0, r]])
    semicircle = BSplineCurve(
        profile, [0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0, 1.0], 2, [1.0, math.sqrt(0.5), 1.0, math.sqrt(0.5), 1.0]
    )
    return surface_of_revolution(semicircle, (0.0, 0.0, 1.0), c)


def nurbs_torus(center=(0.0, 0.0, 0.0), major_radius: float = 1.0, minor_radius: float = 0.25) -> BSplineSurface:
    """Exact torus about the ``z`` axis: the tube circle (``minor_radius`` around the point at ``major_radius``) revolved.

    ``major_radius > minor_radius > 0``. ``u`` goes around ``z``, ``v``
    around the tube (from the outer equator, upwards first); outward
    normals. Net 9 x 9, degree (2, 2).
    """
    c = as_point(center, "center", dimension=3)
    big = positive_scalar(major_radius, "major_radius")
    small = positive_scalar(minor_radius, "minor_radius")
    if small >= big:
        raise GeometryError(
            f"minor_radius: must be < major_radius ({big!r}) for a ring torus, got {small!r}"
        )
    tube = np.array([[big + small * x, 0.0, small * z] for x, z in _CIRCLE_SQUARE])
    circle = BSplineCurve(c + tube, _CIRCLE_KNOTS, 2, _CIRCLE_WEIGHTS)
    return surface_of_revolution(circle, (0.0, 0.0, 1.0), c)


def nurbs_cylinder(
    base_center=(0.0, 0.0, 0.0), radius: float = 1.0, height: float = 1.0, axis=(0.0, 0.0, 1.0)
) -> BSplineSurface:
    """Exact open cylinder: the segment at distance ``radius`` from the axis, revolved.

    The axis runs from ``base_center`` along ``axis`` for ``height``; ``u``
    goes around it, ``v`` from the base (0) to the top (1); outward normals.
    """
    base = as_point(base_center, "base_center", dimension=3)
    r = positive_scalar(radius, "radius")
    h = positive_scalar(height, "height")
    direction = as_direction(axis, "axis")
    helper = np.array([1.0, 0.0, 0.0]) if abs(direction[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    side = np.cross(direction, helper)
    side /= np.linalg.norm(side)
    start = base + r * side
    segment = BSplineCurve(np.array([start, start + h * direction]), [0.0, 0.0, 1.0, 1.0], 1)
    return surface_of_revolution(segment, direction, base)


def extrude(curve, vector) -> BSplineSurface:
    """The curve swept along ``vector``: ``S(u, v) = C(u) + v vector``, ``v`` in [0, 1] (linear in ``v``).

    ``curve``: a 3D BezierCurve or BSplineCurve (NURBS allowed); ``u`` is
    its own parameter. Normals ``C' x vector``.
    """
    spline = _as_bspline_curve(curve, "curve")
    if spline.dimension != 3:
        raise GeometryError(f"curve: needs a 3D curve, got dimension {spline.dimension}")
    offset = as_point(vector, "vector", dimension=3)
    if not np.any(offset):
        raise GeometryError("vector: must be non-zero (a zero extrusion is no surface)")
    points = spline.control_points
    net = np.stack([points, points + offset], axis=1)
    weights = None if spline.weights is None else np.stack([spline.weights, spline.weights], axis=1)
    return BSplineSurface(net, spline.knots, [0.0, 0.0, 1.0, 1.0], spline.degree, 1, weights)


def _on_unit_domain(curve: BSplineCurve) -> BSplineCurve:
    """The same curve over knots mapped affinely so that its domain is exactly [0, 1]."""
    lo, hi = curve.domain
    return BSplineCurve(curve.control_points, (curve.knots - lo) / (hi - lo), curve.degree, curve.weights)


def _is_clamped(curve: BSplineCurve) -> bool:
    p = curve.degree
    return bool(np.all(curve.knots[: p + 1] == curve.knots[0]) and np.all(curve.knots[-(p + 1) :] == curve.knots[-1]))


def _elevated(curve: BSplineCurve, degree: int) -> BSplineCurve:
    """The same curve as degree ``degree``: elevate each Bezier piece, join with C0 knots."""
    if curve.degree == degree:
        return curve
    pieces = [piece.elevate(degree - curve.degree) for piece in curve.to_bezier()]
    return BSplineCurve.from_bezier(pieces, curve.breakpoints())


def _with_knots_of(curve: BSplineCurve, other: BSplineCurve) -> BSplineCurve:
    """``curve`` with every knot of ``other`` inserted up to ``other``'s multiplicity."""
    values, counts = np.unique(other.knots, return_counts=True)
    lo, hi = curve.domain
    for value, count in zip(values, counts):
        if lo < value < hi:
            missing = int(count) - int(np.count_nonzero(curve.knots == value))
            if missing > 0:
                curve = curve.insert_knot(float(value), missing)
    return curve


def ruled(curve_a, curve_b) -> BSplineSurface:
    """The ruled surface between two 3D curves: ``v = 0`` is ``curve_a``, ``v = 1`` is ``curve_b``.

    Both are mapped to ``u`` in [0, 1] (affine in their own parameters),
    brought to a common degree (exact elevation of each Bezier piece) and
    a common knot vector (knot insertion); the net's two rows are their
    control points, linear in ``v``. Each ``v``-line is the straight
    segment from ``a(u)`` to ``b(u)``; for NURBS curves with different
    weights it is traversed non-uniformly (the projection of the
    homogeneous segment).
    """
    a = _on_unit_domain(_as_bspline_curve(curve_a, "curve_a"))
    b = _on_unit_domain(_as_bspline_curve(curve_b, "curve_b"))
    for curve, name in ((a, "curve_a"), (b, "curve_b")):
        if curve.dimension != 3:
            raise GeometryError(f"{name}: needs a 3D curve, got dimension {curve.dimension}")
    degree = max(a.degree, b.degree)
    a, b = _elevated(a, degree), _elevated(b, degree)
    if a.knots.shape != b.knots.shape or np.any(a.knots != b.knots):
        # Clamp unclamped curves (their Bezier pieces joined again), then merge the knot vectors.
        a, b = (c if _is_clamped(c) else BSplineCurve.from_bezier(c.to_bezier(), c.breakpoints()) for c in (a, b))
        a, b = _with_knots_of(a, b), _with_knots_of(b, a)
    net = np.stack([a.control_points, b.control_points], axis=1)
    weights = None
    if a.is_rational or b.is_rational:
        wa = np.ones(net.shape[0]) if a.weights is None else a.weights
        wb = np.ones(net.shape[0]) if b.weights is None else b.weights
        weights = np.stack([wa, wb], axis=1)
    return BSplineSurface(net, a.knots, [0.0, 0.0, 1.0, 1.0], degree, 1, weights)
