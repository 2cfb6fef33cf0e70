"""Homogeneous coordinates shared by every weighted model (Bezier and B-spline curves and surfaces).

A rational model with control points ``P_i`` (index ``i`` of any shape
``I``, points in ``R^d``) and weights ``w_i`` is the projection of the
polynomial model with homogeneous coefficients ``H_i = (w_i P_i, w_i)`` in
``R^(d+1)``: every algorithm (evaluation, subdivision, knot insertion,
degree elevation) runs on ``H`` as on a polynomial model one coordinate
wider, and only the final projection ``(A, w) -> A / w`` is rational.

Derivatives of the projection ``P = A / w`` follow from Leibniz's rule on
``A = w P``. In one variable
``A^(k) = sum_(j=0..k) C(k, j) w^(j) P^(k-j)``, so

    P^(k) = (A^(k) - sum_(j=1..k) C(k, j) w^(j) P^(k-j)) / w,

solved for ``k = 0, 1, 2, ...`` in turn. In several variables the same holds
with multi-indices ``k = (k_1, k_2)``, ``C(k, j) = C(k_1, j_1) C(k_2, j_2)``
and the sum over ``0 != j <= k`` componentwise (:func:`surface_derivatives`).
"""

from __future__ import annotations

import math
from math import comb

import numpy as np

from .validation import GeometryError, as_weights


def lift(points: np.ndarray, weights: np.ndarray | None) -> np.ndarray:
    """Homogeneous coefficients ``I + (d + 1,)``: ``(w P, w)``, or ``(P, 1)`` when ``weights`` is None."""
    if weights is None:
        return np.concatenate([points, np.ones(points.shape[:-1] + (1,))], axis=-1)
    return np.concatenate([points * weights[..., None], weights[..., None]], axis=-1)


def project(homogeneous: np.ndarray) -> np.ndarray:
    """The points ``A / w`` of homogeneous rows ``(A, w)``: ``(..., d + 1) -> (..., d)``."""
    return homogeneous[..., :-1] / homogeneous[..., -1:]


def control_from(coefficients: np.ndarray, rational: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """``(control points, weights)`` from coefficients laid out as :attr:`Rational._coefficients`.

    Polynomial: the coefficients are the points and there are no weights.
    Rational: rows ``(A, w)`` give points ``A / w`` and weights ``w``.
    """
    if not rational:
        return coefficients, None
    return project(coefficients), coefficients[..., -1]


def _leibniz_quotient(homogeneous: np.ndarray, variables: int) -> np.ndarray:
    """Derivative table of ``P = A / w`` from that of ``H = (A, w)`` in ``variables`` parameters.

    ``homogeneous[k]`` (``k`` a multi-index over the first ``variables``
    axes) is ``d^|k| H / dt^k``; the result has the same layout with the
    last axis one shorter. See the module notes for the rule.
    """
    orders = homogeneous.shape[:variables]
    a = homogeneous[..., :-1]
    w = homogeneous[..., -1:]
    w0 = w[(0,) * variables]
    result = np.empty_like(a)
    for k in np.ndindex(*orders):
        acc = a[k].copy()
        for j in np.ndindex(*(order + 1 for order in k)):
            if any(j):
                binomial = math.prod(comb(kr, jr) for kr, jr in zip(k, j))
                acc -= binomial * w[j] * result[tuple(kr - jr for kr, jr in zip(k, j))]
        result[k] = acc / w0
    return result


def curve_derivatives(homogeneous: np.ndarray) -> np.ndarray:
    """``[P, P', .., P^(K)]`` from ``[H, H', .., H^(K)]``: ``(K + 1,) + S + (d + 1,) -> (K + 1,) + S + (d,)``."""
    return _leibniz_quotient(homogeneous, 1)


def surface_derivatives(table: np.ndarray) -> np.ndarray:
    """Table ``T[a, b] = d^(a+b) S / du^a dv^b`` of ``S = A / w`` from the table of ``H = (A, w)``.

    ``table``: ``(K + 1, L + 1) + S + (d + 1,)`` -> ``(K + 1, L + 1) + S + (d,)``.
    """
    return _leibniz_quotient(table, 2)


class Rational:
    """Control points, optional weights and homogeneous coefficients of a (possibly rational) model.

    Subclasses call :meth:`_set_control` once from their constructor and then
    run their algorithms on :attr:`_coefficients`: the control points
    themselves for a polynomial model (no copy, no extra coordinate), the
    rows ``(w P, w)`` for a rational one. All three arrays are read-only
    copies, so instances are immutable and never alias the caller's arrays.
    """

    _control: np.ndarray
    _weights: np.ndarray | None
    _coefficients: np.ndarray

    def _set_control(self, points: np.ndarray, weights, positive: bool = True) -> None:
        """Store validated float64 ``points`` ``I + (d,)`` and ``weights`` (array-like ``I``, or None).

        ``positive`` demands every weight > 0 (B-splines and patches, whose
        convex-hull properties need it); a product ``w P`` that overflows
        float64 is a GeometryError naming ``weights``.
        """
        control = np.array(points, dtype=np.float64)
        control.setflags(write=False)
        self._control = control
        if weights is None:
            self._weights = None
            self._coefficients = control
            return
        w = np.array(as_weights(weights, "weights", control.shape[:-1], positive=positive), dtype=np.float64)
        w.setflags(write=False)
        with np.errstate(over="ignore", invalid="ignore"):
            homogeneous = lift(control, w)
        if not np.all(np.isfinite(homogeneous)):
            index = tuple(int(i) for i in np.argwhere(~np.isfinite(homogeneous))[0][:-1])
            raise GeometryError(
                f"weights: weights[{', '.join(map(str, index))}] times its control point overflows float64; "
                "scale the weights or the control points down"
            )
        homogeneous.setflags(write=False)
        self._weights = w
        self._coefficients = homogeneous

    @property
    def weights(self) -> np.ndarray | None:
        """Weights (one per control point: the control points' shape less the last axis), or None."""
        return self._weights

    @property
    def is_rational(self) -> bool:
        """True when the model has weights."""
        return self._weights is not None

    @property
    def dimension(self) -> int:
        """Number of coordinates ``d`` of each point."""
        return self._control.shape[-1]

    def homogeneous(self) -> np.ndarray:
        """Homogeneous coefficients ``I + (d + 1,)``: ``(w P, w)`` per control point (``w = 1`` if polynomial)."""
        if self._weights is None:
            return lift(self._control, None)
        return self._coefficients.copy()

