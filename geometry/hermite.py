"""Cubic Hermite curves and piecewise-cubic C1 Hermite splines.

The cubic ``x(u) = a0 + a1 u + a2 u^2 + a3 u^3`` on ``u`` in [0, 1] is
fixed by the end values ``x(0) = p0``, ``x(1) = p1`` and end derivatives
``x'(0) = m0``, ``x'(1) = m1``:

``a0 = p0``, ``a1 = m0``, ``a2 = -3 p0 + 3 p1 - 2 m0 - m1``, ``a3 = 2 p0 - 2 p1 + m0 + m1``.

Its Bezier form follows from ``P'(0) = 3 (P1 - P0)`` and ``P'(1) = 3 (P3 - P2)``:
``P0 = p0``, ``P1 = p0 + m0 / 3``, ``P2 = p1 - m1 / 3``, ``P3 = p1``.
"""

from __future__ import annotations

import numpy as np

from .validation import GeometryError, as_float_array, as_int, as_point, as_points, require_finite
from .bezier import BezierCurve
from .curve import Curve


def hermite_coefficients(p0, p1, m0, m1) -> np.ndarray:
    """Power-basis coefficients ``a0..a3`` of the cubic(s): finite arrays ``(..., d)`` -> ``(..., 4, d)``.

    The four arguments broadcast to one shape ``(..., d)`` (a batch of cubics).
    """
    values = []
    for value, name in ((p0, "p0"), (p1, "p1"), (m0, "m0"), (m1, "m1")):
        array = require_finite(as_float_array(value, name), name)
        if array.ndim < 1 or array.shape[-1] < 1:
            raise GeometryError(f"{name}: expected points of shape (..., d) with d >= 1, got {array.shape}")
        values.append(array)
    try:
        p0, p1, m0, m1 = np.broadcast_arrays(*values)
    except ValueError:
        shapes = ", ".join(str(v.shape) for v in values)
        raise GeometryError(f"p0, p1, m0, m1: shapes {shapes} do not broadcast; give points of one dimension") from None
    return np.stack(
        [p0, m0, -3.0 * p0 + 3.0 * p1 - 2.0 * m0 - m1, 2.0 * p0 - 2.0 * p1 + m0 + m1],
        axis=-2,
    )


def _power_derivative(coefficients: np.ndarray, u: np.ndarray, order: int) -> np.ndarray:
    """``d^order/du^order sum_k a_k u^k`` by Horner; ``coefficients (..., 4, d)`` broadcast with ``u (...)``."""
    a = coefficients
    for _ in range(order):
        if a.shape[-2] == 1:
            return np.zeros(np.broadcast_shapes(a.shape[:-2], u.shape) + a.shape[-1:])
        a = a[..., 1:, :] * np.arange(1, a.shape[-2], dtype=np.float64)[:, None]
    uu = u[..., None]
    result = np.broadcast_to(a[..., -1, :], np.broadcast_shapes(a.shape[:-2], u.shape) + a.shape[-1:]).copy()
    for k in range(a.shape[-2] - 2, -1, -1):
        result = result * uu + a[..., k, :]
    return result


class HermiteCurve(Curve):
    """Cubic Hermite curve on ``u`` in [0, 1]: ends ``p0, p1``, end tangents ``m0, m1`` (each ``(d,)``)."""

    def __init__(self, p0, p1, m0, m1):
        first = as_point(p0, "p0")
        d = first.shape[0]
        values = [first] + [as_point(v, name, dimension=d) for v, name in ((p1, "p1"), (m0, "m0"), (m1, "m1"))]
        self._p0, self._p1, self._m0, self._m1 = (np.array(v) for v in values)
        for value in (self._p0, self._p1, self._m0, self._m1):
            value.setflags(write=False)
        self._coefficients = hermite_coefficients(self._p0, self._p1, self._m0, self._m1)
        self._coefficients.setflags(write=False)

    @property
    def p0(self) -> np.ndarray:
        return self._p0

    @property
    def p1(self) -> np.ndarray:
        return self._p1

    @property
    def m0(self) -> np.ndarray:
        return self._m0

    @property
    def m1(self) -> np.ndarray:
        return self._m1

    @property
    def coefficients(self) -> np.ndarray:
        """The power-basis coefficients ``a0..a3`` as rows of a ``(4, d)`` array (read-only)."""
        return self._coefficients

    @property
    def domain(self) -> tuple[float, float]:
        return (0.0, 1.0)

    @property
    def dimension(self) -> int:
        return self._p0.shape[0]

    def __repr__(self) -> str:
        return f"HermiteCurve(dimension={self.dimension})"

    def evaluate(self, t):
        """``x(t) = a0 + a1 t + a2 t^2 + a3 t^3`` (Horner), ``t`` of shape ``S`` in [0, 1] -> ``S + (d,)``."""
        t = self._check_t(t)
        return _power_derivative(self._coefficients, t, 0)

    def derivative(self, t, order: int = 1):
        """Exact ``order``-th derivative (zero above order 3): shape ``S + (d,)``."""
        order = as_int(order, "order", minimum=0)
        t = self._check_t(t)
        return _power_derivative(self._coefficients, t, order)

    def to_bezier(self) -> list[BezierCurve]:
        """``[BezierCurve([p0, p0 + m0/3, p1 - m1/3, p1])]``, the same cubic."""
        return [BezierCurve(np.stack([self._p0, self._p0 + self._m0 / 3.0, self._p1 - self._m1 / 3.0, self._p1]))]


class HermiteSpline(Curve):
    """Piecewise cubic Hermite interpolant, C1, through ``points`` with derivatives ``tangents``.

    ``points``, ``tangents``: ``(K + 1, d)`` with ``K >= 1``; ``knots``:
    strictly increasing ``(K + 1,)``, default ``0, 1, ..., K``. The domain is
    ``[knots[0], knots[-1]]``. On ``[t_k, t_(k+1)]``, with ``h = t_(k+1) - t_k``
    and ``u = (t - t_k) / h``, ``C(t) = H_k(u)`` where ``H_k`` is the Hermite
    cubic with ends ``points[k], points[k+1]`` and tangents ``h * tangents[k]``,
    ``h * tangents[k+1]`` (``dC/dt = dH/du / h``, so the tangents are
    derivatives with respect to ``t``). At an interior knot, orders >= 2 are
    the right-hand piece's (the spline is only C1 there).
    """

    def __init__(self, points, tangents, knots=None):
        p = np.array(as_points(points, "points", min_count=2))
        m = np.array(as_points(tangents, "tangents", min_count=1, dimension=p.shape[1]))
        if m.shape[0] != p.shape[0]:
            raise GeometryError(
                f"tangents: expected one tangent per point ({p.shape[0]}), got {m.shape[0]}"
            )
        if knots is None:
            k = np.arange(p.shape[0], dtype=np.float64)
        else:
            k = np.array(require_finite(as_float_array(knots, "knots"), "knots"))
            if k.shape != (p.shape[0],):
                raise GeometryError(f"knots: expected shape ({p.shape[0]},) (one per point), got {k.shape}")
            steps = np.diff(k)
            if np.any(steps <= 0):
                index = int(np.flatnonzero(steps <= 0)[0])
                raise GeometryError(
                    f"knots: must be strictly increasing, but knots[{index + 1}] = {float(k[index + 1])!r} "
                    f"<= knots[{index}] = {float(k[index])!r}"
                )
        for array in (p, m, k):
            array.setflags(write=False)
        self._points, self._tangents, self._knots = p, m, k
        h = np.diff(k)[:, None]
        self._coefficients = hermite_coefficients(p[:-1], p[1:], h * m[:-1], h * m[1:])
        self._coefficients.setflags(write=False)

    @property
    def points(self) -> np.ndarray:
        return self._points

    @property
    def tangents(self) -> np.ndarray:
        return self._tangents

    @property
    def knots(self) -> np.ndarray:
        return self._knots

    @property
    def domain(self) -> tuple[float, float]:
        return (float(self._knots[0]), float(self._knots[-1]))

    @property
    def dimension(self) -> int:
        return self._points.shape[1]

    def breakpoints(self) -> np.ndarray:
        return self._knots.copy()

    def __repr__(self) -> str:
        return f"HermiteSpline(pieces={self._knots.size - 1}, dimension={self.dimension})"

    def _locate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Piece index and local ``u`` in [0, 1] for validated ``t``."""
        index = np.clip(np.searchsorted(self._knots, t, side="right") - 1, 0, self._knots.size - 2)
        start = self._knots[index]
        width = self._knots[index + 1] - start
        return index, np.clip((t - start) / width, 0.0, 1.0)

    def evaluate(self, t):
        """Points at ``t`` (shape ``S``, in the domain) -> ``S + (d,)``."""
        t = self._check_t(t)
        index, u = self._locate(t)
        return _power_derivative(self._coefficients[index], u, 0)

    def derivative(self, t, order: int = 1):
        """Exact ``order``-th derivative in ``t``: ``H_k^(order)(u) / h^order``, shape ``S + (d,)``."""
        order = as_int(order, "order", minimum=0)
        t = self._check_t(t)
        index, u = self._locate(t)
        width = (self._knots[index + 1] - self._knots[index])[..., None]
        return _power_derivative(self._coefficients[index], u, order) / width**order

    def pieces(self) -> list[HermiteCurve]:
        """The cubic of each interval on its local ``u`` in [0, 1] (tangents scaled by ``h``)."""
        h = np.diff(self._knots)
        return [
            HermiteCurve(self._points[k], self._points[k + 1], h[k] * self._tangents[k], h[k] * self._tangents[k + 1])
            for k in range(h.size)
        ]

    def to_bezier(self) -> list[BezierCurve]:
        return [piece.to_bezier()[0] for piece in self.pieces()]
