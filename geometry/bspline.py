"""B-spline and NURBS curves, closed (periodic) B-splines, exact NURBS circles and arcs.

``C(t) = sum_i N_(i,p)(t) w_i P_i / sum_i N_(i,p)(t) w_i`` on the domain
``[u_p, u_(n+1)]`` of the knot vector (``w_i = 1``: a polynomial B-spline).
A NURBS curve is a polynomial B-spline in homogeneous coordinates
``H_i = (w_i P_i, w_i)`` followed by the projection ``(x, w) -> x / w``, so
every algorithm (de Boor, knot insertion, Bezier extraction, derivative
splines) runs on the homogeneous coefficients through
:mod:`geometry.knots`, and only the final division is rational.
"""

from __future__ import annotations

import math

import numpy as np

from .validation import (
    DomainError,
    GeometryError,
    as_float_array,
    as_instances,
    as_int,
    as_parameter,
    as_points,
    as_scalar,
    as_weights,
    positive_scalar,
    require_finite,
)
from ._rational import Rational, curve_derivatives
from .bezier import BezierCurve
from .conics import circular_arc
from .curve import Curve
from .knots import (
    _bezier_pieces,
    _derivative_spline,
    _evaluate,
    basis_functions_full,
    bezier_taylor_table,
    clamped_knots,
    evaluate_taylor,
    uniform_knots,
    validate_knots,
)
from .knots import insert_knot as _insert_knot_array
from . import bspline_ops
from .bernstein import elevate_degree

#: Relative distance allowed between the end of one Bezier piece and the start of the next in ``from_bezier``.
JOIN_TOLERANCE = 1e-12


class BSplineCurve(Rational, Curve):
    """B-spline (or NURBS) curve of any degree over any valid knot vector.

    ``control_points``: ``(n + 1, d)``, any ``d >= 1``, finite.
    ``degree``: ``p >= 1`` and ``p <= n`` (at least ``p + 1`` control points).
    ``knots``: ``n + p + 2`` non-decreasing values (see
    :func:`geometry.knots.validate_knots`: interior multiplicity ``m <= p``
    gives continuity ``C^(p-m)`` there); ``None`` means clamped uniform on
    [0, 1], so the curve starts at the first and ends at the last control point.
    ``weights``: ``(n + 1,)``, all ``>= 0``, makes the curve rational (NURBS).
    A weight 0 removes its control point from both sums (the rational
    Bezier figure's ``w1 = 0``); the denominator ``sum_i N_i w_i`` is then
    zero only where every active weight is, and evaluating there is a
    DomainError naming ``t``. Positive weights keep it positive everywhere.

    The parameter domain is ``[knots[p], knots[n + 1]]``; parameters outside
    it are a ``DomainError``. At a knot of multiplicity ``p`` (a ``C^0``
    corner) derivatives are one-sided from the right (from the left at the
    domain end). Instances are immutable.
    """

    def __init__(self, control_points, knots=None, degree: int = 3, weights=None):
        points = as_points(control_points, "control_points", min_count=2)
        n_control = points.shape[0]
        degree = as_int(degree, "degree", minimum=1)
        if degree >= n_control:
            raise GeometryError(
                f"degree: a degree-{degree} B-spline needs at least {degree + 1} control points, got "
                f"{n_control}; lower the degree (at most {n_control - 1}) or add control points"
            )
        knot_vector = clamped_knots(n_control, degree) if knots is None else validate_knots(knots, degree, n_control)
        knot_vector = np.array(knot_vector, dtype=np.float64)
        knot_vector.setflags(write=False)
        self._knots = knot_vector
        self._degree = degree
        self._set_control(points, weights, positive=False)
        if self._weights is not None and np.any(self._weights < 0):
            bad = int(np.flatnonzero(self._weights < 0)[0])
            raise GeometryError(
                f"weights: B-spline weights must be >= 0, got {float(self._weights[bad])!r} at index {(bad,)}"
            )
        # Derivative splines of the (homogeneous) coefficients, built on demand: level r has degree p - r.
        self._levels: list[tuple[np.ndarray, np.ndarray]] = [(self._knots, self._coefficients)]
        # Per-span Taylor table for the fast evaluate path, built on first use.
        self._taylor: tuple[np.ndarray, np.ndarray] | None = None

    # -- properties -----------------------------------------------------------------
    @property
    def degree(self) -> int:
        return self._degree

    @property
    def knots(self) -> np.ndarray:
        """Knot vector ``(n + p + 2,)`` (read-only float64)."""
        return self._knots

    @property
    def control_points(self) -> np.ndarray:
        """Control points ``(n + 1, d)`` (read-only float64)."""
        return self._control

    @property
    def domain(self) -> tuple[float, float]:
        return (float(self._knots[self._degree]), float(self._knots[self._control.shape[0]]))

    def __repr__(self) -> str:
        kind = "NURBS" if self.is_rational else "B-spline"
        return (
            f"BSplineCurve({kind}, degree={self._degree}, control_points={self._control.shape[0]}, "
            f"dimension={self.dimension}, domain={self.domain})"
        )

    def breakpoints(self) -> np.ndarray:
        """Distinct knots inside the domain, ends included: the curve is polynomial (rational) between them."""
        return np.unique(self._knots[self._degree : self._control.shape[0] + 1])

    # -- evaluation -----------------------------------------------------------------
    def _values(self, level: int, t: np.ndarray) -> np.ndarray:
        """Level-``level`` derivative of the (homogeneous) coefficient spline at validated ``t``."""
        width = self._coefficients.shape[1]
        if level > self._degree:
            return np.zeros(t.shape + (width,))
        while len(self._levels) <= level:
            knots, coefficients = self._levels[-1]
            self._levels.append(_derivative_spline(knots, self._degree - len(self._levels) + 1, coefficients))
        knots, coefficients = self._levels[level]
        values = _evaluate(knots, self._degree - level, coefficients, t.reshape(-1))
        return values.reshape(t.shape + (width,))

    def evaluate(self, t, method: str = "horner"):
        """Points ``C(t)`` for ``t`` of shape ``S`` in the domain: shape ``S + (d,)``.

        ``method="horner"`` (default, the fast path): each span's exact
        polynomial in Taylor form about the span start (from the Bezier
        pieces of :meth:`to_bezier`, computed once per curve), evaluated with
        Horner's rule, ``p`` multiply-adds per coordinate.
        ``method="de_boor"``: de Boor's algorithm on each parameter's span
        (``p`` levels of convex combinations), the reference the fast path is
        tested against. Both run on the homogeneous coefficients for NURBS
        and are vectorized over ``t``; they agree to round-off (a few ulps
        times ``3^p`` relative to the control points for Horner).
        """
        t = self._check_t(t)
        if method == "horner":
            if self._taylor is None:
                breaks, pieces = _bezier_pieces(self._knots, self._degree, self._coefficients)
                self._taylor = (breaks, bezier_taylor_table(breaks, pieces))
            values = evaluate_taylor(*self._taylor, t.reshape(-1)).reshape(t.shape + (self._coefficients.shape[1],))
        elif method == "de_boor":
            values = self._values(0, t)
        else:
            raise GeometryError(f"method: expected 'horner' or 'de_boor', got {method!r}")
        if self.is_rational:
            self._check_denominator(t, values[..., -1])
            return values[..., :-1] / values[..., -1:]
        return values

    def _check_denominator(self, t: np.ndarray, denominator: np.ndarray) -> None:
        """DomainError naming ``t`` where ``sum_i N_i(t) w_i`` is 0 (only possible with weight-0 control points)."""
        vanishing = ~(denominator > 0)
        if np.any(vanishing):
            bad = float(t[vanishing].flat[0]) if t.ndim else float(t)
            raise DomainError(
                f"t: the rational denominator sum_i N_i(t) w_i vanishes at t = {bad!r} (every control point "
                "acting there has weight 0); evaluate elsewhere or give those control points weights > 0"
            )

    def derivative(self, t, order: int = 1):
        """Exact ``order``-th derivative ``C^(order)(t)``: shape ``S + (d,)``.

        The ``r``-th derivative of ``sum_i N_(i,p) c_i`` is the degree ``p - r``
        spline of :func:`geometry.knots.derivative_coefficients` applied ``r``
        times (zero for ``r > p``). NURBS: the same on the homogeneous
        coefficients, then the quotient (Leibniz) rule
        ``P^(k) = (A^(k) - sum_(j=1..k) C(k, j) w^(j) P^(k-j)) / w``.
        """
        order = as_int(order, "order", minimum=0)
        t = self._check_t(t)
        if not self.is_rational:
            return self._values(order, t)
        levels = np.stack([self._values(level, t) for level in range(order + 1)])
        self._check_denominator(t, levels[0][..., -1])
        return curve_derivatives(levels)[order]

    def basis_functions(self, t):
        """All basis functions ``N_(i,p)(t)``, shape ``S + (n + 1,)`` (teaching view; Cox-de Boor).

        For a polynomial curve ``evaluate(t) == basis_functions(t) @ control_points``;
        for NURBS the rational basis is ``N_i w_i / sum_j N_j w_j``.
        """
        t = self._check_t(t)
        return basis_functions_full(self._knots, self._degree, t)

    # -- editing and conversion --------------------------------------------------------
    def _with_coefficients(self, knots: np.ndarray, coefficients: np.ndarray, degree: int | None = None) -> "BSplineCurve":
        """A curve of the same kind from coefficients laid out as ``_coefficients`` (homogeneous if rational).

        A homogeneous row ``(0, 0)`` (weight 0) carries no point; it gets the
        point of the nearest row with a weight, which changes nothing.
        """
        degree = self._degree if degree is None else degree
        if not self.is_rational:
            return BSplineCurve(coefficients, knots, degree)
        weights = coefficients[:, -1]
        valid = np.flatnonzero(weights != 0)
        nearest = valid[np.abs(np.arange(weights.size)[:, None] - valid[None, :]).argmin(axis=1)]
        points = coefficients[nearest, :-1] / weights[nearest, None]
        return BSplineCurve(points, knots, degree, weights)

    def insert_knot(self, t: float, times: int = 1) -> "BSplineCurve":
        """The same curve with the knot ``t`` inserted ``times`` times (Boehm's algorithm).

        ``t`` must lie in the domain; the resulting multiplicity must not
        exceed the degree. NURBS insert on the homogeneous coefficients, so
        the new weights are positive convex combinations of the old ones.
        """
        knots, coefficients = _insert_knot_array(self._knots, self._degree, self._coefficients, t, times)
        return self._with_coefficients(knots, coefficients)

    def elevate(self, times: int = 1) -> "BSplineCurve":
        """The same curve as degree ``p + times``, with the fewest control points (exact).

        Every distinct knot gains ``times`` copies, which keeps the
        continuity at each knot; a clamped curve with ``s`` spans gains
        ``times s`` control points (a 3-span cubic elevated once has 9).
        Control points by blossoming (:func:`geometry.bspline_ops.elevate`);
        NURBS elevate their homogeneous coefficients.
        """
        times = as_int(times, "times", minimum=0)
        knots, coefficients = bspline_ops.elevate(self._knots, self._degree, self._coefficients, times)
        return self._with_coefficients(knots, coefficients, self._degree + times)

    def reduce_degree(self, times: int = 1, *, tolerance: float | None = None) -> tuple["BSplineCurve", float]:
        """A curve of degree ``p - times`` within a proven distance: ``(curve, error)``, ``max |C - R| <= error``.

        The curve is clamped, each Bezier piece reduced by least squares with
        its end derivatives kept up to the order the curve is continuous at
        that end (at most ``(p - times - 1) // 2``; the domain ends keep
        their points), so the pieces join as smoothly as the reduced degree
        allows; then each interior knot is removed (Tiller) towards
        multiplicity ``m - times`` within what is left of ``tolerance``.
        ``error`` is the reduction's bound
        (:func:`geometry.bspline_ops.piece_deviation_bound`) plus the
        removals' bounds. An elevated curve comes back as the original.
        ``tolerance`` (model units; None: no limit, knots removed only where
        exact to round-off): exceeded, a GeometryError naming ``tolerance``.
        A NURBS curve whose reduced homogeneous points get weights <= 0 is a
        GeometryError too.
        """
        times = as_int(times, "times", minimum=1)
        limit = None if tolerance is None else positive_scalar(tolerance, "tolerance")
        p = self._degree
        target = p - times
        if target < 1:
            raise GeometryError(f"times: a degree-{p} B-spline can be reduced at most {p - 1} times, got {times}")
        knots, coefficients = bspline_ops.clamp(self._knots, p, self._coefficients)
        breaks, pieces = _bezier_pieces(knots, p, coefficients)
        multiplicity = np.array([np.count_nonzero(knots == b) for b in breaks[1:-1]], dtype=np.int64)
        orders = np.minimum(p - multiplicity, (target - 1) // 2)
        start_orders = np.concatenate([[0], orders])
        end_orders = np.concatenate([orders, [0]])
        reduced = np.concatenate(
            [
                bspline_ops.reduce_pieces(pieces[j : j + 1], target, int(start_orders[j]), int(end_orders[j]))
                for j in range(pieces.shape[0])
            ]
        )
        if self.is_rational and np.any(reduced[..., -1] <= 0):
            raise GeometryError(
                f"reduce_degree: the degree-{target} least-squares fit of this NURBS curve's homogeneous points "
                "has weights <= 0, which a NURBS curve cannot carry; reduce fewer times or split the curve first"
            )
        back = reduced
        for _ in range(times):
            back = elevate_degree(back, axis=1)
        error = bspline_ops.piece_deviation_bound(pieces, back, self.is_rational)
        if limit is not None and not error <= limit:
            raise GeometryError(
                f"tolerance: the best degree-{target} curve is up to {error:.3g} away, more than tolerance = "
                f"{limit!r}; raise the tolerance or reduce fewer times"
            )
        rows = np.concatenate([reduced[:1, 0], reduced[:, 1:].reshape(-1, reduced.shape[2])])
        lo, hi = breaks[0], breaks[-1]
        new_knots = np.concatenate([np.full(target + 1, lo), np.repeat(breaks[1:-1], target), np.full(target + 1, hi)])
        budget = self._round_off() if limit is None else limit - error
        for value, m in zip(breaks[1:-1], multiplicity):
            wanted = target - max(int(m) - times, 0)
            count, new_knots, rows, bound = bspline_ops.remove_knot(
                new_knots, target, rows, float(value), wanted, budget, self.is_rational
            )
            if limit is not None:
                budget -= bound
            error += bound
        return self._with_coefficients(new_knots, rows, target), error

    def _round_off(self) -> float:
        """The distance below which two curves of this size are equal in float64: ``1e-12 max(1, max |P_i|)``."""
        return 1e-12 * max(1.0, float(np.abs(self._control).max()))

    def remove_knot(self, t: float, times: int | None = None, *, tolerance: float | None = None) -> tuple["BSplineCurve", int]:
        """Remove the interior knot ``t`` up to ``times`` times (default: all its copies): ``(curve, removed)``.

        Tiller's algorithm, one copy at a time, each checked with a proof
        (:func:`geometry.bspline_ops.remove_knot`): the result never moves
        more than ``tolerance`` (model units; None: round-off,
        ``1e-12 max(1, max |P_i|)``, so only exact removals) from this curve
        anywhere, and ``removed`` says how many copies went (0 when even one
        would move it too far; then the curve is returned unchanged).
        """
        lo, hi = self.domain
        u = float(as_scalar(t, "t"))
        present = int(np.count_nonzero(self._knots == u))
        if not (lo < u < hi) or present == 0:
            raise GeometryError(
                f"t: {u!r} is not an interior knot of this curve; interior knots are "
                f"{np.unique(self._knots[(self._knots > lo) & (self._knots < hi)]).tolist()}"
            )
        times = present if times is None else as_int(times, "times", minimum=1)
        limit = self._round_off() if tolerance is None else positive_scalar(tolerance, "tolerance")
        count, knots, coefficients, _ = bspline_ops.remove_knot(
            self._knots, self._degree, self._coefficients, u, min(times, present), limit, self.is_rational
        )
        return (self if count == 0 else self._with_coefficients(knots, coefficients)), count

    def split(self, t: float) -> tuple["BSplineCurve", "BSplineCurve"]:
        """The pieces on ``[lo, t]`` and ``[t, hi]``, each a clamped curve over its own sub-domain (exact).

        ``t`` strictly inside the domain. Knot insertion up to multiplicity
        ``p`` at ``t`` (after clamping unclamped ends): the left piece keeps
        the knots up to ``t``, the right one those from ``t``, and they share
        the control point ``C(t)``; each piece is the curve itself there.
        """
        lo, hi = self.domain
        u = float(as_parameter(as_scalar(t, "t"), (lo, hi)))
        if not lo < u < hi:
            raise DomainError(f"t: {u!r} must lie strictly inside the domain ({lo!r}, {hi!r}) to split there")
        knots, coefficients = bspline_ops.clamp(self._knots, self._degree, self._coefficients)
        (kl, cl), (kr, cr) = bspline_ops.split(knots, self._degree, coefficients, u)
        return self._with_coefficients(kl, cl), self._with_coefficients(kr, cr)

    def segment(self, t0: float, t1: float) -> "BSplineCurve":
        """The curve on ``[t0, t1]`` (``lo <= t0 < t1 <= hi``) as a clamped curve over that sub-domain (exact)."""
        lo, hi = self.domain
        a = float(as_parameter(as_scalar(t0, "t0"), (lo, hi), "t0"))
        b = float(as_parameter(as_scalar(t1, "t1"), (lo, hi), "t1"))
        if not a < b:
            raise GeometryError(f"t1: must be greater than t0 = {a!r}, got {b!r}")
        knots, coefficients = bspline_ops.clamp(self._knots, self._degree, self._coefficients)
        if a > lo:
            knots, coefficients = bspline_ops.split(knots, self._degree, coefficients, a)[1]
        if b < hi:
            knots, coefficients = bspline_ops.split(knots, self._degree, coefficients, b)[0]
        return self._with_coefficients(knots, coefficients)

    def to_bezier(self) -> list[BezierCurve]:
        """Exact Bezier pieces, one per interval of :meth:`breakpoints`, in order.

        Each piece is the span's polynomial (rational for NURBS, with the
        span's homogeneous Bezier points) reparameterized to [0, 1]: piece
        ``j`` at ``u`` equals ``C(b_j + u (b_(j+1) - b_j))``. Computed by
        full knot insertion (:func:`geometry.knots.decompose_to_bezier`).
        """
        _, pieces = _bezier_pieces(self._knots, self._degree, self._coefficients)
        if not self.is_rational:
            return [BezierCurve(piece) for piece in pieces]
        return [BezierCurve.from_homogeneous(piece) for piece in pieces]

    @classmethod
    def from_bezier(cls, pieces, breaks=None) -> "BSplineCurve":
        """Join Bezier curves of one degree end to end into one B-spline (NURBS if any is rational).

        ``pieces``: a non-empty sequence of :class:`BezierCurve` of the same
        degree ``p >= 1`` and dimension, each ending where the next starts
        (to ``1e-12`` relative). ``breaks``: ``len(pieces) + 1`` increasing
        parameters (default ``j / len(pieces)``). The result has interior
        knots of multiplicity ``p`` at the breaks (``C^0`` joins) and
        reproduces piece ``j`` on ``[breaks[j], breaks[j + 1]]``. Rational
        pieces are rescaled (``H -> s H``, the same curve) so the two weights
        at each join agree.
        """
        pieces = as_instances(pieces, "pieces", BezierCurve)
        degree = pieces[0].degree
        dimension = pieces[0].dimension
        for j, piece in enumerate(pieces):
            if piece.degree != degree or piece.dimension != dimension:
                raise GeometryError(
                    f"pieces[{j}]: degree {piece.degree}, dimension {piece.dimension} differs from pieces[0] "
                    f"(degree {degree}, dimension {dimension}); elevate the pieces to one degree first"
                )
        if degree < 1:
            raise GeometryError("pieces: degree-0 Bezier curves (single points) cannot form a B-spline")
        count = len(pieces)
        if breaks is None:
            break_values = np.arange(count + 1) / count
        else:
            break_values = require_finite(as_float_array(breaks, "breaks"), "breaks")
            if break_values.shape != (count + 1,) or np.any(np.diff(break_values) <= 0):
                raise GeometryError(
                    f"breaks: expected {count + 1} strictly increasing parameters (one more than the pieces), "
                    f"got {break_values.tolist()!r}"
                )
        rational = any(piece.is_rational for piece in pieces)
        scale = max(float(np.abs(piece.control_points).max()) for piece in pieces)
        rows = []
        factor = 1.0
        for j, piece in enumerate(pieces):
            h = piece.homogeneous()
            if j:
                previous_end = rows[-1][-1]
                gap = np.abs(h[0, :-1] / h[0, -1] - previous_end[:-1] / previous_end[-1]).max()
                if gap > JOIN_TOLERANCE * max(scale, 1.0):
                    raise GeometryError(
                        f"pieces[{j}]: starts {gap:.3g} away from the end of pieces[{j - 1}]; "
                        "the pieces must join end to end"
                    )
                factor = previous_end[-1] / h[0, -1]
            h = h * factor
            rows.append(h if not j else h[1:])
        homogeneous = np.concatenate(rows, axis=0)
        inner = np.repeat(break_values[1:-1], degree)
        knots = np.concatenate([np.full(degree + 1, break_values[0]), inner, np.full(degree + 1, break_values[-1])])
        if not rational:
            return cls(homogeneous[:, :-1], knots, degree)
        # The pieces' own points (rescaling H changes no point), so weight-0 points keep theirs.
        points = np.concatenate([pieces[0].control_points] + [piece.control_points[1:] for piece in pieces[1:]])
        return cls(points, knots, degree, homogeneous[:, -1])


def periodic_bspline(points, degree: int = 3, weights=None, domain=(0.0, 1.0)) -> BSplineCurve:
    """Closed B-spline (NURBS with ``weights``) whose control polygon is the closed loop ``points``.

    ``points``: ``(m, d)`` with ``m >= max(3, degree + 1)``. The control
    points are ``points`` followed by its first ``degree`` points again
    (``weights`` wrapped alike), over unclamped uniform knots with domain
    ``domain``: the ``m`` spans each see ``p + 1`` consecutive points of the
    loop, so ``C(lo) = C(hi)`` and the curve is ``C^(p-1)`` everywhere,
    seam included. It passes through none of the points in general.
    """
    degree = as_int(degree, "degree", minimum=1)
    loop = as_points(points, "points", min_count=3)
    m = loop.shape[0]
    if degree >= m:
        raise GeometryError(
            f"degree: a closed degree-{degree} B-spline needs at least {degree + 1} points, got {m}; "
            f"lower the degree (at most {m - 1}) or add points"
        )
    wrapped = np.concatenate([loop, loop[:degree]], axis=0)
    knots = uniform_knots(m + degree, degree, domain)
    if weights is None:
        return BSplineCurve(wrapped, knots, degree)
    w = as_weights(weights, "weights", (m,), positive=True)
    return BSplineCurve(wrapped, knots, degree, np.concatenate([w, w[:degree]]))


def nurbs_arc(center, radius: float, start_angle: float, end_angle: float, normal=None) -> BSplineCurve:
    """Exact circular arc as one quadratic NURBS curve on [0, 1].

    Joins the rational quadratic pieces of :func:`geometry.circular_arc`
    (at most 90 degrees each, weights ``1, cos(half-angle), 1``) with double
    interior knots at ``j / count``. Same arguments and orientation as
    ``circular_arc``; the parameter is proportional to the angle only at the
    knots (inside a piece it is the rational quadratic's).
    """
    return BSplineCurve.from_bezier(circular_arc(center, radius, start_angle, end_angle, normal=normal))


def nurbs_circle(center, radius: float, normal=None) -> BSplineCurve:
    """The full circle as the classic 9-point quadratic NURBS curve on [0, 1].

    Control points are the corners and edge midpoints of the circumscribed
    square (counter-clockwise from angle 0), knots
    ``0, 0, 0, 1/4, 1/4, 1/2, 1/2, 3/4, 3/4, 1, 1, 1`` and weights
    ``1, sqrt(2)/2, 1, sqrt(2)/2, ..., 1``. ``center`` 2D, or 3D with an
    optional plane ``normal`` (as :func:`geometry.circle`).
    """
    return nurbs_arc(center, radius, 0.0, 2.0 * math.pi, normal=normal)
