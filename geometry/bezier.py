"""Bezier curves of any degree, polynomial or rational.

``P(t) = sum_i b_i^n(t) w_i P_i / sum_i b_i^n(t) w_i``, ``t`` in [0, 1]
(``w_i = 1`` for polynomial curves). Rational curves are handled in
homogeneous coordinates ``(w_i P_i, w_i)`` in ``R^(d+1)``: evaluation,
subdivision, elevation and flattening act on the homogeneous points, and the
projection divides by the last coordinate.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .validation import GeometryError, as_int, as_points, as_scalar, positive_scalar
from .bernstein import (
    MAX_BERNSTEIN_DEGREE,
    bernstein_product,
    bernstein_roots,
    bernstein_sum,
    de_casteljau,
    elevate_degree,
    split_polygons,
)
from ._rational import Rational, curve_derivatives
from .curve import Curve

if TYPE_CHECKING:  # pragma: no cover
    from .hermite import HermiteCurve

class BezierCurve(Rational, Curve):
    """Bezier curve of degree ``n = len(control_points) - 1`` on ``t`` in [0, 1].

    ``control_points``: array-like ``(n + 1, d)``, any ``n >= 0`` and ``d >= 1``.
    ``weights``: optional ``(n + 1,)``; given, the curve is rational. Weights may
    be zero or negative (the rational Bezier figures' w1 = 0 and w1 = -0.5), but the
    denominator ``w(t) = sum_i b_i^n(t) w_i`` must not vanish on [0, 1]; the
    constructor checks this exactly (Bernstein root isolation) and names the
    parameter where it does. Parameters outside [0, 1] are a ``DomainError``.
    Instances are immutable: the arrays they expose are read-only copies.
    """

    def __init__(self, control_points, weights=None):
        self._set_control(as_points(control_points, "control_points", min_count=1), weights, positive=False)
        if weights is not None:
            w = self._weights
            if not (np.all(w > 0) or np.all(w < 0)):
                roots = bernstein_roots(w) if np.any(w) else np.zeros(1)
                if roots.size:
                    raise GeometryError(
                        f"weights: the rational denominator sum_i b_i(t) w_i vanishes at t = {roots[0]:.12g} "
                        "in [0, 1]; choose weights that keep it non-zero (e.g. all > 0)"
                    )

    # -- properties ---------------------------------------------------------------
    @property
    def control_points(self) -> np.ndarray:
        """Control points ``(n + 1, d)`` (read-only float64)."""
        return self._control

    @property
    def degree(self) -> int:
        return self._control.shape[0] - 1

    @property
    def domain(self) -> tuple[float, float]:
        return (0.0, 1.0)

    def _from_coefficients(self, coefficients: np.ndarray) -> "BezierCurve":
        """A curve of the same kind from coefficients laid out as ``_coefficients`` (homogeneous if rational)."""
        return BezierCurve.from_homogeneous(coefficients) if self.is_rational else BezierCurve(coefficients)

    @classmethod
    def from_homogeneous(cls, homogeneous) -> "BezierCurve":
        """Inverse of :meth:`homogeneous`: rows ``(w P, w)`` ``(n + 1, d + 1)`` -> a rational curve.

        A row ``(0, 0)`` (weight 0, as in the rational Bezier figure ``w1 = 0``) carries no point:
        any point gives the same curve, and the midpoint of its neighbours'
        points is used. A row ``(v, 0)`` with ``v != 0`` is a point at
        infinity, which ``(control_points, weights)`` cannot represent: error.
        """
        h = as_points(homogeneous, "homogeneous", min_count=1)
        if h.shape[1] < 2:
            raise GeometryError(f"homogeneous: rows must be (w P, w) with d >= 1, got shape {h.shape}")
        w = h[:, -1]
        zero = w == 0
        if np.any(zero & np.any(h[:, :-1] != 0, axis=1)):
            index = int(np.flatnonzero(zero & np.any(h[:, :-1] != 0, axis=1))[0])
            raise GeometryError(
                f"homogeneous: row {index} has weight 0 and a non-zero vector part, a control point at "
                "infinity, which (control_points, weights) cannot represent; keep this curve in homogeneous form"
            )
        if np.all(zero):
            raise GeometryError("homogeneous: every weight is 0; the curve is undefined")
        points = np.empty((h.shape[0], h.shape[1] - 1))
        points[~zero] = h[~zero, :-1] / w[~zero, None]
        finite = np.flatnonzero(~zero)
        for index in np.flatnonzero(zero):
            before = finite[finite < index]
            after = finite[finite > index]
            neighbours = [points[k] for k in (before[-1:].tolist() + after[:1].tolist())]
            points[index] = np.mean(neighbours, axis=0)
        return cls(points, w)

    def __repr__(self) -> str:
        kind = "rational " if self.is_rational else ""
        return f"BezierCurve({kind}degree={self.degree}, dimension={self.dimension})"

    # -- evaluation -----------------------------------------------------------------
    def evaluate(self, t, method: str = "de_casteljau"):
        """Points at ``t`` (shape ``S``, in [0, 1]) -> ``S + (d,)``.

        ``method="de_casteljau"`` (default): repeated convex combinations,
        ``O(n^2)`` per point, stable at every degree. ``method="bernstein"``:
        the direct sum ``sum_i b_i^n(t) P_i``, one matrix product per
        cache-sized block of parameters, degree <= 1000. docs/curves.md has their measured error against exact rational
        arithmetic at degrees 5 to 30 and why de Casteljau is the default.
        """
        if method not in ("de_casteljau", "bernstein"):
            raise GeometryError(f"method: expected 'de_casteljau' or 'bernstein', got {method!r}")
        t = self._check_t(t)
        if method == "de_casteljau":
            values = de_casteljau(self._coefficients, t)
        else:
            if self.degree > MAX_BERNSTEIN_DEGREE:
                raise GeometryError(
                    f"method: 'bernstein' supports degree <= {MAX_BERNSTEIN_DEGREE} (the binomials overflow "
                    f"float64), this curve has degree {self.degree}; use method='de_casteljau'"
                )
            values = bernstein_sum(self._coefficients, t)
        if self.is_rational:
            return values[..., :-1] / values[..., -1:]
        return values

    def _coefficient_derivatives(self, t: np.ndarray, order: int) -> list[np.ndarray]:
        """``[H(t), H'(t), ..., H^(order)(t)]`` of the homogeneous (or plain) curve."""
        points = self._coefficients
        result = [de_casteljau(points, t)]
        current = points
        for _ in range(order):
            if current.shape[0] <= 1:
                result.append(np.zeros(t.shape + (points.shape[1],)))
                continue
            current = (current.shape[0] - 1) * np.diff(current, axis=0)
            result.append(de_casteljau(current, t))
        return result

    def derivative(self, t, order: int = 1):
        """Exact ``order``-th derivative at ``t`` (shape ``S``, in [0, 1]): shape ``S + (d,)``.

        Polynomial: the hodograph ``n (P_(i+1) - P_i)`` applied ``order`` times
        (orders above the degree give zeros). Rational: with ``H = (A, w)``
        homogeneous and ``P = A / w``, Leibniz on ``A = w P`` gives
        ``P^(k) = (A^(k) - sum_(j=1..k) C(k, j) w^(j) P^(k-j)) / w``.
        """
        order = as_int(order, "order", minimum=0)
        t = self._check_t(t)
        derivatives = self._coefficient_derivatives(t, order)
        if not self.is_rational:
            return derivatives[order]
        return curve_derivatives(np.stack(derivatives))[order]

    def hodograph(self) -> "BezierCurve":
        """The derivative curve ``P'(t)``: degree ``n - 1``, points ``n (P_(i+1) - P_i)``.

        Only for polynomial curves (a rational curve's derivative is not a
        Bezier curve of the same kind); degree 0 gives the zero curve.
        """
        if self.is_rational:
            raise GeometryError("hodograph: only defined for polynomial curves; use derivative(t) for rational ones")
        if self.degree == 0:
            return BezierCurve(np.zeros_like(self._control))
        return BezierCurve(self.degree * np.diff(self._control, axis=0))

    def to_bezier(self) -> list["BezierCurve"]:
        return [self]

    # -- subdivision and re-representation ---------------------------------------------
    def split(self, t: float) -> tuple["BezierCurve", "BezierCurve"]:
        """The pieces on ``[0, t]`` and ``[t, 1]``, each reparameterized to [0, 1].

        de Casteljau at ``t``: the left polygon is the first point of every
        level, the right one the last point. ``left(u) = P(t u)``,
        ``right(u) = P(t + (1 - t) u)``. ``t = 0`` or ``1`` gives a one-point piece.
        """
        t = float(self._check_t(as_scalar(t, "t")))
        left, right = split_polygons(self._coefficients, t)
        return self._from_coefficients(left), self._from_coefficients(right)

    def segment(self, t0: float, t1: float) -> "BezierCurve":
        """The piece between ``t0`` and ``t1`` reparameterized to [0, 1]: ``Q(u) = P(t0 + (t1 - t0) u)``.

        Control points are blossom values ``Q_i = B(t0 [n - i times], t1 [i times])``,
        computed by de Casteljau with parameter ``t1`` in the first ``i``
        levels and ``t0`` in the rest (the blossom is symmetric). ``t1 < t0``
        gives the piece traversed backwards; ``t1 == t0`` a one-point curve.
        """
        t0 = float(self._check_t(as_scalar(t0, "t0"), "t0"))
        t1 = float(self._check_t(as_scalar(t1, "t1"), "t1"))
        points = self._coefficients
        n = self.degree
        index = np.arange(n + 1)
        work = np.broadcast_to(points, (n + 1,) + points.shape).copy()
        for level in range(1, n + 1):
            s = np.where(level <= index, t1, t0)[:, None, None]
            work = (1.0 - s) * work[:, :-1] + s * work[:, 1:]
        return self._from_coefficients(work[:, 0])

    def elevate(self, times: int = 1) -> "BezierCurve":
        """The same curve as degree ``n + times``.

        One step: ``Q_0 = P_0``, ``Q_i = (i / (n + 1)) P_(i-1) + (1 - i / (n + 1)) P_i``,
        ``Q_(n+1) = P_n`` (on homogeneous points for rational curves). A rare
        rational curve with weights of both signs can acquire a control point
        at infinity (weight exactly 0): that is a GeometryError.
        """
        times = as_int(times, "times", minimum=0)
        work = self._coefficients
        for _ in range(times):
            work = elevate_degree(work)
        return self._from_coefficients(work)

    def reduce_degree(self, times: int = 1, *, tolerance: float | None = None, method: str = "least_squares"):
        """The closest curve of degree ``n - times`` and a bound on its distance: ``(curve, error)``.

        ``method="least_squares"``: the reduced points minimize
        ``integral_0^1 |P(t) - R(t)|^2 dt`` (on homogeneous points for
        rational curves); ``"constrained"``: the same with ``R(0) = P(0)``
        and ``R(1) = P(1)`` kept (degree ``n - times >= 1``). ``error`` is a
        proof, not a sample: ``R`` elevated back to degree ``n`` and
        :func:`geometry.bspline_ops.piece_deviation_bound` of the two control
        polygons, so ``max_t |P(t) - R(t)| <= error``. A curve that is an
        elevated one comes back exactly (``error`` at round-off).
        ``tolerance`` (model units, or None for no limit): when ``error``
        exceeds it, a GeometryError naming ``tolerance``.
        """
        from .bspline_ops import piece_deviation_bound, reduce_pieces

        times = as_int(times, "times", minimum=1)
        if method not in ("least_squares", "constrained"):
            raise GeometryError(f"method: expected 'least_squares' or 'constrained', got {method!r}")
        limit = None if tolerance is None else positive_scalar(tolerance, "tolerance")
        target = self.degree - times
        lowest = 1 if method == "constrained" else 0
        if target < lowest:
            raise GeometryError(
                f"times: a degree-{self.degree} curve can be reduced at most {max(self.degree - lowest, 0)} times "
                f"with method={method!r}, got times={times}"
            )
        end_order = 0 if method == "constrained" else -1
        reduced = reduce_pieces(self._coefficients[None], target, end_order, end_order)[0]
        back = reduced
        for _ in range(times):
            back = elevate_degree(back)
        error = piece_deviation_bound(self._coefficients[None], back[None], self.is_rational)
        if limit is not None and not error <= limit:
            raise GeometryError(
                f"tolerance: the best degree-{target} curve ({method}) is up to {error:.3g} away, more than "
                f"tolerance = {limit!r}; raise the tolerance or reduce fewer times"
            )
        return self._from_coefficients(reduced), error

    def reversed(self) -> "BezierCurve":
        """The same curve traversed backwards: ``Q(t) = P(1 - t)``."""
        weights = None if self._weights is None else self._weights[::-1]
        return BezierCurve(self._control[::-1], weights)

    def to_hermite(self) -> "HermiteCurve":
        """The polynomial curve of degree <= 3 as a cubic Hermite curve.

        The Bezier-Hermite endpoint relation read backwards: ``m0 = P'(0) = 3 (P_1 - P_0)``,
        ``m1 = P'(1) = 3 (P_3 - P_2)`` (lower degrees are elevated to 3 first).
        """
        from .hermite import HermiteCurve

        if self.is_rational or self.degree > 3:
            raise GeometryError(
                f"to_hermite: needs a polynomial curve of degree <= 3, this is a {self!r}; "
                "a Hermite cubic cannot represent it exactly"
            )
        p = self.elevate(3 - self.degree).control_points
        return HermiteCurve(p[0], p[3], 3.0 * (p[1] - p[0]), 3.0 * (p[3] - p[2]))

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Tight axis-aligned box of the curve on [0, 1]: ``(lower, upper)``, each ``(d,)``.

        Extremes of each coordinate lie at ``t = 0, 1`` or at roots of its
        derivative: ``x_j'`` (Bernstein coefficients ``n (x_(j,i+1) - x_(j,i))``)
        for polynomial curves, the quotient-rule numerator
        ``a_j' w - a_j w'`` (a Bernstein product, degree ``2n - 1``) for rational ones.
        """
        n = self.degree
        if n == 0:
            return self._control[0].copy(), self._control[0].copy()
        work = self._coefficients
        lower = np.empty(self.dimension)
        upper = np.empty(self.dimension)
        for j in range(self.dimension):
            if self.is_rational:
                w = work[:, -1]
                numerator = bernstein_product(n * np.diff(work[:, j]), w) - bernstein_product(work[:, j], n * np.diff(w))
            else:
                numerator = n * np.diff(work[:, j])
            candidates = np.concatenate([[0.0, 1.0], bernstein_roots(numerator)])
            values = self.evaluate(candidates)[:, j]
            lower[j], upper[j] = values.min(), values.max()
        return lower, upper

    # -- flattening ---------------------------------------------------------------------
    def flatten(self, tolerance: float) -> np.ndarray:
        """Polyline ``(m, d)`` whose distance from the curve is at most ``tolerance``.

        Guarantee: every curve point ``P(t)`` lies within ``tolerance`` of the
        polyline segment between the vertices whose parameters bracket ``t``
        (and every polyline point within ``tolerance`` of the curve), for
        polynomial and rational curves alike; see :meth:`flatten_parameters`
        for the algorithm and the proof. The vertices are ``P(t_k)``, the
        first and last ``P(0)`` and ``P(1)``; a one-point curve gives two
        equal vertices.
        """
        from .flatten import _flatten_bezier

        return _flatten_bezier(self, tolerance)[1]

    def flatten_parameters(self, tolerance: float) -> np.ndarray:
        """Parameters ``(m,)`` of the :meth:`flatten` vertices, strictly increasing from 0 to 1.

        A piece ``[t0, t1]`` is accepted when
        :func:`geometry.flatten.chord_distance_bound` of it (16 samples) is
        ``<= tolerance - r`` (``r``: the round-off allowance
        :func:`geometry.flatten.flatten_resolution`). That bound is a proof:
        with ``L`` the polyline through the samples, ``|P(t) - L(t)|`` is at
        most ``h^2 / 8`` times the piece's ``max |P''|`` (a hull bound of its
        second differences), and ``L`` is no farther from the chord segment
        than the samples are, distance to a segment being convex. Rational
        pieces bound their homogeneous numerator and denominator the same
        way, which also proves the denominator positive, so zero and negative
        weights need no special case.

        Split points follow the curve instead of halving: a failing piece is
        cut into ``ceil(N)`` children at equal steps of a cumulative need
        ``N`` (each sample cell of parameter width ``h`` whose midpoint is
        ``e`` from the cell's chord needs ``sqrt(e / (0.95 tolerance))``
        segments, since chord distance grows as the width squared). When a
        child fails, the piece is placed again, up to twice, with each
        child's need corrected to ``sqrt(bound / (0.95 tolerance))``; after
        that its failing children are split on their own. Counts end up
        within about 10% of the fewest segments with vertices on the curve
        (docs/curves.md).

        Raises a GeometryError (never recurses forever) when ``tolerance`` is
        below float64 resolution for the curve's coordinates, or would need
        more than ``MAX_FLATTEN_SEGMENTS`` segments or splitting failing
        children on their own more than ``MAX_FLATTEN_DEPTH`` times in a row
        (both in :mod:`geometry.flatten`).
        """
        from .flatten import _flatten_bezier

        return _flatten_bezier(self, tolerance)[0]
