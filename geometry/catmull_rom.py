"""Catmull-Rom splines on non-uniform knots (uniform, centripetal, chordal, any alpha).

Knots (the ways of setting the parameter values ``t_k``): ``t_0 = 0`` and

    t_k = t_(k-1) + |P_k - P_(k-1)|^alpha

with ``alpha = 0`` (uniform), ``1/2`` (centripetal) or ``1`` (chordal).

The span ``[t_k, t_(k+1)]`` is the cubic ``x_k(t)`` built from the four
points ``P_(k-1), P_k, P_(k+1), P_(k+2)`` by the three-step Barry-Goldman
pyramid: lines, then quadratics, then the cubic,

    l_j(t) = ((t_(j+1) - t) P_j + (t - t_j) P_(j+1)) / (t_(j+1) - t_j)           j = k-1, k, k+1
    q_j(t) = ((t_(j+1) - t) l_(j-1) + (t - t_(j-1)) l_j) / (t_(j+1) - t_(j-1))    j = k, k+1
    x_k(t) = ((t_(k+1) - t) q_k + (t - t_k) q_(k+1)) / (t_(k+1) - t_k).

Each span is a cubic Hermite interpolant: ``x_k(t_k) = P_k``, ``x_k(t_(k+1)) = P_(k+1)``
and the end derivatives are those of the quadratic through three neighbours,

    m_k = (P_k - P_(k-1)) / (t_k - t_(k-1)) - (P_(k+1) - P_(k-1)) / (t_(k+1) - t_(k-1))
          + (P_(k+1) - P_k) / (t_(k+1) - t_k),

so neighbouring spans share value and derivative (C1) and the exact cubic
Bezier form of a span of width ``h = t_(k+1) - t_k`` is
``[P_k, P_k + h m_k / 3, P_(k+1) - h m_(k+1) / 3, P_(k+1)]``.

Ends of an open curve:

* ``endpoints="extrapolate"`` (default): phantom points reflect the second
  and second-to-last points through the ends, ``P_(-1) = 2 P_0 - P_1`` and
  ``P_n = 2 P_(n-1) - P_(n-2)``, with knots extended by the same rule
  (``t_(-1) = t_0 - (t_1 - t_0)``, ``t_n = t_(n-1) + (t_(n-1) - t_(n-2))``,
  since the phantom chord equals the reflected one). The curve passes through
  every point, and its end derivative is the chord direction
  ``(P_1 - P_0) / (t_1 - t_0)``.
* ``endpoints="guide"``: no phantoms; the first and last points only shape
  the end tangents (the ``x_(k-1) .. x_(k+2)`` window of each span), so the curve runs
  from ``P_1`` to ``P_(n-2)``.

Closed curves wrap the point list: the closing chord ``P_(n-1) -> P_0`` gets
the knot ``t_n``, and the windows read points and knot gaps cyclically.

Repeated points: a point whose knot would not advance past its
predecessor's (an exact repeat, or a chord so short that ``|chord|^alpha``
vanishes in floating point) is dropped, because a zero-width span divides by
zero in every step of the pyramid. For closed curves a last point repeating
the first is dropped too. :attr:`CatmullRomSpline.point_indices` says which
input points were kept.
"""

from __future__ import annotations

import numbers

import numpy as np

from .validation import GeometryError, as_int, as_points, as_scalar
from .bernstein import bernstein_derivative
from .bezier import BezierCurve
from .curve import Curve
from .hermite import HermiteSpline
from .knots import bezier_taylor_table, evaluate_taylor

#: Named parameterizations and their knot exponent alpha.
PARAMETERIZATIONS = {"uniform": 0.0, "centripetal": 0.5, "chordal": 1.0}
#: Allowed ``endpoints`` values for open curves.
ENDPOINTS = ("extrapolate", "guide")

# Index pattern of the four-point window of each span.
_WINDOW = np.arange(4)


def parameterization_alpha(parameterization) -> float:
    """Knot exponent alpha for ``"uniform"`` / ``"centripetal"`` / ``"chordal"`` or a float in [0, 1].

    The Catmull-Rom family spans uniform (0) to chordal (1) knots; beyond 1 a long chord's span grows
    faster than the chord itself and the spline overshoots away from the points, and below 0 longer
    chords get shorter spans."""
    if isinstance(parameterization, str):
        if parameterization not in PARAMETERIZATIONS:
            allowed = ", ".join(repr(name) for name in PARAMETERIZATIONS)
            raise GeometryError(
                f"parameterization: unknown value {parameterization!r}; use one of {allowed} or a float alpha in [0, 1]"
            )
        return PARAMETERIZATIONS[parameterization]
    if isinstance(parameterization, bool) or not isinstance(parameterization, numbers.Real):
        raise GeometryError(
            f"parameterization: expected 'uniform', 'centripetal', 'chordal' or a float alpha in [0, 1], "
            f"got {parameterization!r}"
        )
    alpha = as_scalar(parameterization, "parameterization")
    if not 0.0 <= alpha <= 1.0:
        bound = ">= 0" if alpha < 0 else "<= 1"
        raise GeometryError(f"parameterization: alpha must be {bound} (the family runs from 0 uniform through "
                            f"0.5 centripetal to 1 chordal), got {alpha!r}")
    return alpha


def knot_gaps(points: np.ndarray, alpha: float) -> np.ndarray:
    """``|P_(k+1) - P_k|^alpha`` along axis -2 of ``points (..., k, d)``: shape ``(..., k - 1)``."""
    chords = np.linalg.norm(np.diff(points, axis=-2), axis=-1)
    return chords**alpha


def span_bezier(extended_points: np.ndarray, extended_knots: np.ndarray) -> np.ndarray:
    """Exact cubic Bezier control points of every span of an extended point sequence.

    ``extended_points (..., m + 3, d)``, ``extended_knots (..., m + 3)`` (strictly
    increasing) hold ``P_(k-1) .. P_(k+2)`` for spans ``k = 0 .. m - 1``: span
    ``k`` is ``[t_(k+1), t_(k+2)]`` of the extended knots, reparameterized to
    ``u`` in [0, 1]. Returns ``(..., m, 4, d)``. Works on shifted views of
    the arrays, so batches (hair strands) convert without gathering windows.
    """
    m = extended_knots.shape[-1] - 3
    p0, p1, p2, p3 = (extended_points[..., i : i + m, :] for i in range(4))
    t0, t1, t2, t3 = (extended_knots[..., i : i + m, None] for i in range(4))
    h = t2 - t1
    # Hermite tangents: derivative at t_k (t_(k+1)) of the quadratic through
    # the three points around it, scaled by h / 3 for the Bezier handles.
    m1 = (p1 - p0) / (t1 - t0) - (p2 - p0) / (t2 - t0) + (p2 - p1) / h
    m2 = (p2 - p1) / h - (p3 - p1) / (t3 - t1) + (p3 - p2) / (t3 - t2)
    out = np.empty(p1.shape[:-1] + (4, p1.shape[-1]))
    out[..., 0, :] = p1
    out[..., 1, :] = p1 + m1 * (h / 3.0)
    out[..., 2, :] = p2 - m2 * (h / 3.0)
    out[..., 3, :] = p2
    return out


def extend_with_phantoms(points: np.ndarray, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Add the reflected phantom points and knots at both ends (``endpoints="extrapolate"``).

    ``points (..., k, d)``, ``knots (..., k)`` -> ``(..., k + 2, d)``, ``(..., k + 2)``.
    """
    first = 2.0 * points[..., :1, :] - points[..., 1:2, :]
    last = 2.0 * points[..., -1:, :] - points[..., -2:-1, :]
    t_first = 2.0 * knots[..., :1] - knots[..., 1:2]
    t_last = 2.0 * knots[..., -1:] - knots[..., -2:-1]
    return (
        np.concatenate([first, points, last], axis=-2),
        np.concatenate([t_first, knots, t_last], axis=-1),
    )


def windows(extended_points: np.ndarray, extended_knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sliding four-point windows: ``(..., m + 3, d)`` -> ``(..., m, 4, d)`` and knots ``(..., m, 4)``."""
    count = extended_knots.shape[-1] - 3
    index = np.arange(count)[:, None] + _WINDOW
    return extended_points[..., index, :], extended_knots[..., index]


def _drop_repeats(points: np.ndarray, alpha: float, closed: bool) -> np.ndarray:
    """Indices of the points to keep so that every knot gap (and the closing one) is > 0."""
    keep = np.arange(points.shape[0])
    while True:
        kept = points[keep]
        if closed:
            kept = np.concatenate([kept, kept[:1]])
        gaps = knot_gaps(kept, alpha)
        knots = np.concatenate([[0.0], np.cumsum(gaps)])
        # A point stays if its knot advances past the previous one; chords of
        # length 0 are repeats even for alpha = 0 (where 0^0 = 1).
        chords = np.linalg.norm(np.diff(kept, axis=0), axis=1)
        stalled = (np.diff(knots) <= 0) | (chords == 0)
        if not stalled.any():
            return keep
        # Gap k joins kept point k to k + 1: drop point k + 1 (for the closing
        # gap that is the wrap to point 0, so drop the last point instead).
        drop = np.flatnonzero(stalled) + 1
        drop[drop == keep.size] = keep.size - 1
        keep = np.delete(keep, np.unique(drop))
        if keep.size < 2:
            return keep


class CatmullRomSpline(Curve):
    """Cubic Catmull-Rom spline through ``points`` on knots ``t_k`` (see module docs).

    ``points``: ``(n, d)``, any ``d >= 1``, finite. ``parameterization``:
    ``"uniform"``, ``"centripetal"`` (default), ``"chordal"`` or a float
    alpha in [0, 1]. ``closed``: wrap around (needs 3 distinct points).
    ``endpoints`` (open curves only): ``"extrapolate"`` (pass through every
    point, needs 2 distinct points) or ``"guide"`` (the end points only shape
    the tangents, needs 4).

    The parameter is the knot value ``t``; :attr:`domain` is
    ``[t_0, t_(n-1)]`` (extrapolate), ``[t_1, t_(n-2)]`` (guide) or
    ``[0, t_n]`` (closed, ``t_n`` being the return to ``P_0``).
    """

    def __init__(self, points, parameterization="centripetal", closed: bool = False, endpoints: str = "extrapolate"):
        given = as_points(points, "points", min_count=2)
        self._alpha = parameterization_alpha(parameterization)
        self._parameterization = parameterization if isinstance(parameterization, str) else self._alpha
        if not isinstance(closed, (bool, np.bool_)):
            raise GeometryError(f"closed: expected True or False, got {closed!r}")
        self._closed = bool(closed)
        if endpoints not in ENDPOINTS:
            allowed = ", ".join(repr(name) for name in ENDPOINTS)
            raise GeometryError(f"endpoints: unknown value {endpoints!r}; use one of {allowed}")
        self._endpoints = endpoints

        keep = _drop_repeats(given, self._alpha, self._closed)
        needed = 3 if self._closed else (4 if endpoints == "guide" else 2)
        if keep.size < needed:
            kind = "a closed" if self._closed else f"an open (endpoints={endpoints!r})"
            raise GeometryError(
                f"points: {kind} Catmull-Rom spline needs at least {needed} distinct consecutive points, "
                f"got {keep.size} after dropping repeats (from {given.shape[0]} given)"
            )
        self._point_indices = keep
        self._points = given[keep]
        loop = np.concatenate([self._points, self._points[:1]]) if self._closed else self._points
        self._knots = np.concatenate([[0.0], np.cumsum(knot_gaps(loop, self._alpha))])

        if self._closed:
            # Cyclic windows: P_(n-1), P_0 .. P_(n-1), P_0, P_1 with knots
            # continued by the wrapped gaps.
            n = self._points.shape[0]
            period = self._knots[-1]
            ext_points = np.concatenate([self._points[-1:], self._points, self._points[:2]])
            ext_knots = np.concatenate([[self._knots[n - 1] - period], self._knots, [period + self._knots[1]]])
        elif endpoints == "extrapolate":
            ext_points, ext_knots = extend_with_phantoms(self._points, self._knots)
        else:
            ext_points, ext_knots = self._points, self._knots
        self._window_points, self._window_knots = windows(ext_points, ext_knots)
        self._breakpoints = ext_knots[1:-1]
        self._bezier = span_bezier(ext_points, ext_knots)
        # Span k in power form about its start: x_k(t) = sum_i c_i (t - b_k)^i.
        self._taylor = bezier_taylor_table(self._breakpoints, self._bezier)
        for array in (self._points, self._knots, self._breakpoints, self._bezier, self._point_indices, self._taylor):
            array.setflags(write=False)

    # -- properties ---------------------------------------------------------------
    @property
    def points(self) -> np.ndarray:
        """The points kept after dropping repeats, ``(n, d)``."""
        return self._points

    @property
    def point_indices(self) -> np.ndarray:
        """Indices into the given ``points`` of the kept points, ``(n,)``."""
        return self._point_indices

    @property
    def knots(self) -> np.ndarray:
        """Knots ``t_k`` of the kept points, ``t_0 = 0``: ``(n,)``, or ``(n + 1,)`` closed (last = return to P_0)."""
        return self._knots

    @property
    def alpha(self) -> float:
        """Knot exponent: 0 uniform, 0.5 centripetal, 1 chordal."""
        return self._alpha

    @property
    def parameterization(self):
        return self._parameterization

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def endpoints(self) -> str:
        return self._endpoints

    @property
    def segment_count(self) -> int:
        """Number of cubic spans."""
        return self._bezier.shape[0]

    @property
    def dimension(self) -> int:
        return self._points.shape[1]

    @property
    def domain(self) -> tuple[float, float]:
        return (float(self._breakpoints[0]), float(self._breakpoints[-1]))

    def breakpoints(self) -> np.ndarray:
        return self._breakpoints

    @property
    def bezier_control_points(self) -> np.ndarray:
        """Cubic Bezier control points of every span, ``(segment_count, 4, d)`` (read-only)."""
        return self._bezier

    @property
    def tangents(self) -> np.ndarray:
        """Derivative ``dC/dt`` at each breakpoint, ``(segment_count + 1, d)`` (the Hermite tangents)."""
        widths = np.diff(self._breakpoints)[:, None]
        start = 3.0 * (self._bezier[:, 1] - self._bezier[:, 0]) / widths
        end = 3.0 * (self._bezier[-1, 3] - self._bezier[-1, 2]) / widths[-1]
        return np.concatenate([start, end[None]])

    def to_hermite(self) -> HermiteSpline:
        """The same curve as a :class:`HermiteSpline` on the breakpoints (values and :attr:`tangents`)."""
        values = np.concatenate([self._bezier[:, 0], self._bezier[-1:, 3]])
        return HermiteSpline(values, self.tangents, self._breakpoints)

    def __repr__(self) -> str:
        return (
            f"CatmullRomSpline(points={self._points.shape[0]}, parameterization={self._parameterization!r}, "
            f"closed={self._closed}, endpoints={self._endpoints!r})"
        )

    # -- evaluation -----------------------------------------------------------------
    def _locate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Span index and flat parameters for validated ``t``."""
        flat = t.reshape(-1)
        span = np.searchsorted(self._breakpoints, flat, side="right") - 1
        return np.clip(span, 0, self.segment_count - 1), flat

    def evaluate(self, t, method: str = "horner"):
        """Points at ``t`` (shape ``S``, in :attr:`domain`) -> ``S + (d,)``.

        ``method="horner"`` (default, the fast path): each span's exact cubic
        in Taylor form about the span start, ``c_0 + c_1 u + c_2 u^2 + c_3 u^3``
        with ``u = t - t_k`` (from the span's Bezier points, computed once),
        by Horner's rule: 3 multiply-adds per coordinate after a table lookup.
        ``method="pyramid"``: the Barry-Goldman pyramid's three interpolation steps on the
        span's window (the definition the other forms are tested against).
        ``method="bezier"``: the span's cubic Bezier form. All three agree to
        round-off.
        """
        t = self._check_t(t)
        if method == "horner":
            values = evaluate_taylor(self._breakpoints, self._taylor, t.reshape(-1))
        elif method == "pyramid":
            span, flat = self._locate(t)
            values = _pyramid(self._window_points[span], self._window_knots[span], flat)
        elif method == "bezier":
            values = self._bezier_derivative(t, 0)
        else:
            raise GeometryError(f"method: expected 'horner', 'pyramid' or 'bezier', got {method!r}")
        return values.reshape(t.shape + (self.dimension,))

    def _bezier_derivative(self, t: np.ndarray, order: int) -> np.ndarray:
        span, flat = self._locate(t)
        left = self._breakpoints[span]
        width = self._breakpoints[span + 1] - left
        u = np.clip((flat - left) / width, 0.0, 1.0)
        # d^r/dt^r B(u(t)) = width^-r d^r/du^r B(u)
        basis = bernstein_derivative(3, u, order)
        values = np.einsum("si,sid->sd", basis, self._bezier[span]) / width[:, None] ** order
        return values.reshape(t.shape + (self.dimension,))

    def derivative(self, t, order: int = 1):
        """Exact ``order``-th derivative ``d^r C / dt^r`` (from each span's Bezier form): ``S + (d,)``.

        The spline is C1 at the breakpoints; there the higher derivatives
        are those of the span to the right (the last span at the domain end).
        """
        order = as_int(order, "order", minimum=0)
        t = self._check_t(t)
        return self._bezier_derivative(t, order)

    def to_bezier(self) -> list[BezierCurve]:
        """One cubic :class:`BezierCurve` per span: span k on ``u = (t - b_k) / (b_(k+1) - b_k)``."""
        return [BezierCurve(control) for control in self._bezier]


def _pyramid(window_points: np.ndarray, window_knots: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Barry-Goldman pyramid: ``window_points (s, 4, d)``, ``window_knots (s, 4)``, ``t (s,)`` -> ``(s, d)``."""
    k = window_knots
    p = window_points
    tt = t[:, None]

    def lerp(a, b, t_start, t_end):
        # Affine interpolation that reaches a at t_start and b at t_end.
        return ((t_end - tt) * a + (tt - t_start) * b) / (t_end - t_start)

    k0, k1, k2, k3 = (k[:, i, None] for i in range(4))
    line0 = lerp(p[:, 0], p[:, 1], k0, k1)
    line1 = lerp(p[:, 1], p[:, 2], k1, k2)
    line2 = lerp(p[:, 2], p[:, 3], k2, k3)
    quad0 = lerp(line0, line1, k0, k2)
    quad1 = lerp(line1, line2, k1, k3)
    return lerp(quad0, quad1, k1, k2)
