"""Tensor-product Bezier patches of any degree, polynomial or rational.

``S(u, v) = sum_i sum_j b_i^m(u) b_j^n(v) w_ij P_ij / sum_i sum_j b_i^m(u) b_j^n(v) w_ij``
on ``(u, v)`` in [0, 1]^2 (``w_ij = 1`` for polynomial patches; the bicubic
case is ``m = n = 3`` with 16 control points). Rational patches work in
homogeneous coordinates ``H_ij = (w_ij P_ij, w_ij)``: evaluation, subdivision
and degree elevation act on ``H`` and the projection divides by the last
coordinate. Weights may have either sign while the denominator keeps one
sign on the parameter square (checked by subdividing its Bernstein
coefficients, :func:`tensor_min_abs`); weights > 0 keep it positive and the
patch inside the convex hull of its control net.
"""

from __future__ import annotations

import numpy as np

from ._rational import control_from, project
from ._surface import TensorSurface, as_control_net
from .validation import DomainError, GeometryError, as_int, as_parameter, as_scalar, positive_scalar
from .bernstein import bernstein, bernstein_derivative, elevate_degree, split_polygons
from .bezier import BezierCurve

_UNIT = (0.0, 1.0)
#: Live pieces allowed in the bounding-box refinement before it settles for the (still containing) bound.
_BOX_PIECE_CAP = 4096
#: Refinement rounds of the bounding-box search (each halves every live piece once).
_BOX_ROUNDS = 80
#: Halvings per direction before the lower bound of a patch's denominator gives up (it is then 0: no bound).
DENOMINATOR_DEPTH = 24
#: Pieces that search keeps at once before it gives up (a denominator that nearly vanishes along a curve).
DENOMINATOR_PIECES = 1 << 14


def split_nets(nets: np.ndarray, axis: int, t) -> tuple[np.ndarray, np.ndarray]:
    """de Casteljau subdivision of stacked nets ``(N, m + 1, n + 1, c)`` along ``axis`` (1 = u, 2 = v).

    Returns the nets of the two halves ``[0, t]`` and ``[t, 1]`` of that
    parameter, each reparameterized to [0, 1]; ``t`` a scalar or ``(N,)``
    (trusted input). Each row of the net along ``axis`` is a control
    polygon split by :func:`geometry.bernstein.split_polygons`.
    """
    polygons = np.moveaxis(nets, axis, -2)  # (N, other, rows along axis, c)
    left, right = split_polygons(polygons, np.reshape(np.asarray(t, dtype=np.float64), (-1, 1)))
    return np.moveaxis(left, -2, axis), np.moveaxis(right, -2, axis)


def tensor_min_abs(weights: np.ndarray, relative: float = 0.5) -> float:
    """A lower bound of ``min |w(u, v)|`` on ``[0, 1]^2`` of the tensor-product Bernstein function with
    coefficients ``weights`` ``(m + 1, n + 1)`` (trusted float64); 0.0 where ``w`` may vanish.

    :func:`geometry.bernstein.bernstein_min_abs` in two variables: a piece
    whose coefficients share one strict sign bounds ``|w|`` there by its
    smallest ``|c|`` (convex hull), and its corner coefficients are values
    of ``w`` (an upper bound of the minimum, and a sign change or a zero
    there means ``w`` vanishes). Pieces are quartered (de Casteljau at 1/2
    along both directions) until every bound is within ``relative`` of the
    best upper bound; 0.0 after :data:`DENOMINATOR_DEPTH` halvings or with
    more than :data:`DENOMINATOR_PIECES` pieces left. The level bound of
    :mod:`geometry.tessellate` and the constructor's check use it.
    """
    live = weights[None, :, :, None]
    lower = upper = np.inf
    for depth in range(DENOMINATOR_DEPTH + 1):
        corners = live[:, [0, 0, -1, -1], [0, -1, 0, -1], 0]
        if np.any(corners == 0.0) or (np.any(corners > 0.0) and np.any(corners < 0.0)):
            return 0.0
        upper = min(upper, float(np.abs(corners).min()))
        values = live[..., 0].reshape(live.shape[0], -1)
        signed = np.all(values > 0.0, axis=1) | np.all(values < 0.0, axis=1)
        bound = np.where(signed, np.abs(values).min(axis=1), 0.0)
        settled = signed & (bound >= relative * upper)
        if settled.any():
            lower = min(lower, float(bound[settled].min()))
        live = live[~settled]
        if not live.size:
            return lower
        if depth == DENOMINATOR_DEPTH or live.shape[0] > DENOMINATOR_PIECES:
            return 0.0
        halves = np.concatenate(split_nets(live, 1, 0.5))
        live = np.concatenate(split_nets(halves, 2, 0.5))
    return 0.0


def _bend(values: np.ndarray, axis: int) -> np.ndarray:
    """How much stacked scalar nets ``(N, m + 1, n + 1)`` vary along ``axis``, per piece.

    The largest second difference (what subdivision along that axis
    shrinks by 4), plus a small share of the largest first difference so
    that straight but tilted directions still get split.
    """
    count = values.shape[0]
    first = np.abs(np.diff(values, 1, axis=axis)).reshape(count, -1).max(axis=1, initial=0.0)
    if values.shape[axis] < 3:
        return 1e-3 * first
    second = np.abs(np.diff(values, 2, axis=axis)).reshape(count, -1).max(axis=1)
    return second + 1e-3 * first


class BezierPatch(TensorSurface):
    """Bezier patch of degree ``(m, n)`` on ``(u, v)`` in [0, 1]^2, values in ``R^d``.

    ``control_net``: ``(m + 1, n + 1, d)``; ``control_net[i, j]`` is the
    coefficient of ``b_i^m(u) b_j^n(v)``. ``weights``: optional
    ``(m + 1, n + 1)`` whose denominator does not vanish on the square (all
    > 0, or any signs that keep it away from 0); given, the patch is
    rational. Parameters
    outside [0, 1] are a DomainError. Instances are immutable (read-only
    copies of the net and weights).
    """

    def __init__(self, control_net, weights=None):
        self._set_control(as_control_net(control_net), weights, positive=False)
        w = self._weights
        if w is not None and not (np.all(w > 0) or np.all(w < 0)) and tensor_min_abs(w) == 0.0:
            raise GeometryError(
                "weights: the rational denominator sum_ij b_i(u) b_j(v) w_ij vanishes (or comes too close to 0 "
                "to tell) on [0, 1]^2; choose weights that keep it away from 0 (e.g. all > 0)"
            )

    # -- properties --------------------------------------------------------------------
    @property
    def degree(self) -> tuple[int, int]:
        """``(m, n)``: degrees in ``u`` and ``v``."""
        return self._control.shape[0] - 1, self._control.shape[1] - 1

    @property
    def domain(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((0, 1), (0, 1))``: the parameter square."""
        return _UNIT, _UNIT

    @classmethod
    def from_homogeneous(cls, homogeneous) -> "BezierPatch":
        """Inverse of :meth:`homogeneous`: ``(m + 1, n + 1, d + 1)`` entries ``(w P, w)``, all ``w != 0``
        (and a denominator that keeps away from 0, as the constructor checks).

        The patch is polynomial when every weight is exactly 1.
        """
        h = as_control_net(homogeneous, "homogeneous")
        if h.shape[2] < 2:
            raise GeometryError(f"homogeneous: expected (m + 1, n + 1, d + 1) with d >= 1, got {h.shape}")
        w = h[..., -1]
        if np.any(w == 0):
            bad = tuple(int(i) for i in np.argwhere(w == 0)[0])
            raise GeometryError(f"homogeneous: weight 0 at index {bad} (a point at infinity); weights must be != 0")
        points = project(h)
        return cls(points) if np.all(w == 1.0) else cls(points, w)

    def _rebuild(self, coefficients: np.ndarray) -> "BezierPatch":
        """A patch of the same kind from coefficients laid out as ``_coefficients`` (homogeneous if rational)."""
        return BezierPatch(*control_from(coefficients, self.is_rational))

    def __repr__(self) -> str:
        kind = "rational " if self.is_rational else ""
        return f"BezierPatch({kind}degree={self.degree}, dimension={self.dimension})"

    # -- evaluation (the rest is TensorSurface's) ---------------------------------------------
    def _homogeneous_table(self, u: np.ndarray, v: np.ndarray, max_du: int, max_dv: int) -> np.ndarray:
        """Derivative table ``T[a, b]`` of the coefficients at ``(u, v)``: ``(max_du + 1, max_dv + 1) + S + (c,)``.

        Each entry is the double sum ``sum_i sum_j b_i^(m)(a)(u) b_j^(n)(b)(v) H_ij``
        done as two contractions (over ``i`` with a matrix product, then over ``j``).
        """
        m, n = self.degree
        coefficients = self._coefficients
        c = coefficients.shape[2]
        flat = coefficients.reshape(m + 1, (n + 1) * c)
        bv = [bernstein_derivative(n, v, b) for b in range(max_dv + 1)]
        table = np.empty((max_du + 1, max_dv + 1) + u.shape + (c,))
        for a in range(max_du + 1):
            rows = (bernstein_derivative(m, u, a) @ flat).reshape(u.shape + (n + 1, c))
            for b in range(max_dv + 1):
                table[a, b] = np.einsum("...j,...jc->...c", bv[b], rows)
        return table

    def _basis_matrices(self, us: np.ndarray, vs: np.ndarray, max_du: int, max_dv: int):
        """Bernstein derivative matrices ``bu[a] (nu, m + 1)``, ``bv[b] (nv, n + 1)``."""
        m, n = self.degree
        return (
            [bernstein_derivative(m, us, a) for a in range(max_du + 1)],
            [bernstein_derivative(n, vs, b) for b in range(max_dv + 1)],
        )

    # -- subdivision and conversion ------------------------------------------------------
    def to_bezier(self) -> tuple["BezierPatch"]:
        """The patch itself, its one exact Bezier piece (the :class:`~geometry.surface.Surfaces` contract)."""
        return (self,)

    def split_u(self, u: float = 0.5) -> tuple["BezierPatch", "BezierPatch"]:
        """The patch on ``[0, u] x [0, 1]`` and ``[u, 1] x [0, 1]``, each reparameterized to [0, 1]^2."""
        t = self._split_parameter(u, "u")
        left, right = split_nets(self._coefficients[None], 1, t)
        return self._rebuild(left[0]), self._rebuild(right[0])

    def split_v(self, v: float = 0.5) -> tuple["BezierPatch", "BezierPatch"]:
        """The patch on ``[0, 1] x [0, v]`` and ``[0, 1] x [v, 1]``, each reparameterized to [0, 1]^2."""
        t = self._split_parameter(v, "v")
        left, right = split_nets(self._coefficients[None], 2, t)
        return self._rebuild(left[0]), self._rebuild(right[0])

    @staticmethod
    def _split_parameter(t, name: str) -> float:
        value = float(as_parameter(as_scalar(t, name), _UNIT, name))
        if not 0.0 < value < 1.0:
            raise DomainError(f"{name}: a split parameter must lie strictly inside (0, 1), got {value!r}")
        return value

    def subpatch(self, u0: float, u1: float, v0: float, v1: float) -> "BezierPatch":
        """The patch restricted to ``[u0, u1] x [v0, v1]``, reparameterized to [0, 1]^2 (exact).

        Two de Casteljau splits per direction: at ``u1`` (keep the left
        part, now on ``[0, u1]``), then at ``u0 / u1`` (keep the right part).
        """
        net = self._coefficients[None]
        for axis, lo, hi, names in ((1, u0, u1, ("u0", "u1")), (2, v0, v1, ("v0", "v1"))):
            lo = float(as_parameter(as_scalar(lo, names[0]), _UNIT, names[0]))
            hi = float(as_parameter(as_scalar(hi, names[1]), _UNIT, names[1]))
            if not lo < hi:
                raise DomainError(f"{names[0]}, {names[1]}: need {names[0]} < {names[1]}, got {lo!r} >= {hi!r}")
            if hi < 1.0:
                net = split_nets(net, axis, hi)[0]
            if lo > 0.0:
                net = split_nets(net, axis, lo / hi)[1]
        return self._rebuild(net[0])

    def isocurve(self, u: float | None = None, v: float | None = None) -> BezierCurve:
        """The curve ``S(u, .)`` (give ``u``) or ``S(., v)`` (give ``v``) as an exact BezierCurve.

        Fixed ``u``: control points ``Q_j = sum_i b_i^m(u) H_ij`` (homogeneous), degree ``n``.
        """
        if (u is None) == (v is None):
            raise GeometryError("isocurve: give exactly one of u= (a curve in v) or v= (a curve in u)")
        m, n = self.degree
        c = self._coefficients.shape[2]
        if u is not None:
            t = as_parameter(as_scalar(u, "u"), _UNIT, "u")
            points = (bernstein(m, t) @ self._coefficients.reshape(m + 1, -1)).reshape(n + 1, c)
        else:
            t = as_parameter(as_scalar(v, "v"), _UNIT, "v")
            points = np.einsum("j,ijc->ic", bernstein(n, t), self._coefficients)
        return BezierCurve.from_homogeneous(points) if self.is_rational else BezierCurve(points)

    def transposed(self) -> "BezierPatch":
        """The same surface with ``u`` and ``v`` swapped: ``T(u, v) = S(v, u)``, so its normals flip."""
        return self._rebuild(self._coefficients.transpose(1, 0, 2))

    def elevate(self, du: int = 0, dv: int = 0) -> "BezierPatch":
        """The same surface with degree ``(m + du, n + dv)`` (exact degree elevation)."""
        du = as_int(du, "du", minimum=0)
        dv = as_int(dv, "dv", minimum=0)
        net = self._coefficients
        for _ in range(du):
            net = elevate_degree(net, 0)
        for _ in range(dv):
            net = elevate_degree(net, 1)
        return self._rebuild(net)

    # -- bounds ------------------------------------------------------------------------------
    def bounding_box(self, tolerance: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned box ``(lo, hi)`` (each ``(d,)``) of the surface itself.

        The box always contains the surface; it is tight to ``tolerance``
        (default ``1e-9`` times the control net's box diagonal). Per
        coordinate and side, branch and bound on subdivided nets: a piece's
        control-net extreme bounds the surface on it (convex hull), its
        corners are surface points; pieces that cannot beat the best corner
        by more than ``tolerance`` are dropped, the rest are halved across
        the direction where the coordinate bends most. If the live pieces
        exceed a budget (a ridge of extremes not aligned with the
        parameter lines) the search stops with the containing bound.
        """
        points = self._control.reshape(-1, self.dimension)
        net_lo, net_hi = points.min(axis=0), points.max(axis=0)
        diagonal = float(np.linalg.norm(net_hi - net_lo))
        if tolerance is None:
            tolerance = 1e-9 * diagonal
        else:
            tolerance = positive_scalar(tolerance, "tolerance")
        if diagonal == 0.0:
            return net_lo.copy(), net_hi.copy()
        lo = np.array([-self._coordinate_max(k, -1.0, tolerance) for k in range(self.dimension)])
        hi = np.array([self._coordinate_max(k, 1.0, tolerance) for k in range(self.dimension)])
        return lo, hi

    def _coordinate_max(self, k: int, sign: float, tolerance: float) -> float:
        """An upper bound of ``sign * S_k`` over the patch, within ``tolerance`` of the maximum."""
        nets = self._coefficients[None]

        def values(stack: np.ndarray) -> np.ndarray:
            if self.is_rational:
                return sign * stack[..., k] / stack[..., -1]
            return sign * stack[..., k]

        best_corner = -np.inf
        best_dropped = -np.inf
        for _ in range(_BOX_ROUNDS):
            f = values(nets)
            best_corner = max(best_corner, float(f[:, [0, 0, -1, -1], [0, -1, 0, -1]].max()))
            upper = self._piece_upper(nets, f)
            keep = upper > best_corner + tolerance
            if not keep.all():
                best_dropped = max(best_dropped, float(upper[~keep].max()))
            nets, f = nets[keep], f[keep]
            if nets.shape[0] == 0 or nets.shape[0] > _BOX_PIECE_CAP:
                break
            along_u = _bend(f, 1) >= _bend(f, 2)
            halves = []
            for axis, chosen in ((1, along_u), (2, ~along_u)):
                if chosen.any():
                    halves.extend(split_nets(nets[chosen], axis, 0.5))
            nets = np.concatenate(halves, axis=0)
        remaining = self._piece_upper(nets, values(nets)).max() if nets.shape[0] else -np.inf
        return float(max(best_dropped, remaining, best_corner))

    def _piece_upper(self, nets: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Upper bounds ``(N,)`` of a coordinate over pieces from its net values ``f``: the largest (convex
        hull), or inf on a rational piece whose weights do not share one sign (the surface leaves the hull)."""
        upper = f.reshape(f.shape[0], -1).max(axis=1)
        if self.is_rational:
            w = nets[..., -1].reshape(nets.shape[0], -1)
            upper = np.where(np.all(w > 0, axis=1) | np.all(w < 0, axis=1), upper, np.inf)
        return upper

    # -- tessellation ----------------------------------------------------------------------
    def tessellate(self, nu: int | None = None, nv: int | None = None, *, tolerance: float | None = None):
        """Triangle :class:`~geometry.mesh.Mesh` of this patch (see :meth:`geometry.PatchSet.tessellate`).

        ``tessellate(nu, nv)``: a uniform ``nu x nv`` grid of quads (two
        triangles each). ``tessellate(tolerance=eps)``: segment counts from
        the chordal-error bound of :func:`geometry.tessellate.patch_segment_counts`.
        """
        from .patchset import PatchSet

        return PatchSet([self]).tessellate(nu, nv, tolerance=tolerance)
