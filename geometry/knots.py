"""Knot vectors and the B-spline algorithms that act on coefficient arrays.

A spline of degree ``p`` with ``n + 1`` coefficients ``c_0 .. c_n`` over the
knot vector ``U = (u_0 <= u_1 <= ... <= u_(n+p+1))`` is

    S(t) = sum_i N_(i,p)(t) c_i,      t in [u_p, u_(n+1)]   (the domain),

with the Cox-de Boor basis

    N_(i,0)(t) = 1 if u_i <= t < u_(i+1) else 0,
    N_(i,p)(t) = (t - u_i) / (u_(i+p) - u_i) N_(i,p-1)(t)
               + (u_(i+p+1) - t) / (u_(i+p+1) - u_(i+1)) N_(i+1,p-1)(t).

On a span ``[u_k, u_(k+1))`` only ``N_(k-p,p) .. N_(k,p)`` are non-zero, so
every algorithm here works on the ``p + 1`` coefficients of one span.

Everything in this module is array-level and independent of curves: the
coefficients are an array whose axis 0 runs over ``i`` and whose trailing
shape ``T`` is arbitrary, so the same functions serve curve points
``(n + 1, d)``, homogeneous NURBS coefficients ``(w P, w)`` of shape
``(n + 1, d + 1)``, and surface control nets taken along either axis.
Parameters of shape ``S`` give values of shape ``S + T``.

Spans are right-continuous (``u_k <= t < u_(k+1)``, like scipy's ``BSpline``)
except at the domain end ``t = u_(n+1)``, which belongs to the last non-empty
span, so the whole closed domain evaluates.

Knot-vector rules (see :func:`validate_knots`): non-decreasing, finite,
length ``n + p + 2``, ``u_p < u_(n+1)`` and no knot repeated more than
``p + 1`` times. An end knot repeated past index ``p`` (``u_(p+1) = u_p``,
or likewise at ``u_(n+1)``), which is what inserting an unclamped end knot
produces, leaves the end coefficient with a basis function that vanishes on
the domain: it is accepted and that coefficient is never used. A curve (or surface)
additionally needs every knot strictly inside the domain repeated at most
``p`` times: multiplicity ``m`` gives continuity ``C^(p-m)`` there, and
``m = p + 1`` would cut the curve into two disconnected pieces. The
array-level evaluators accept that case (derivative splines of a ``C^0``
curve have it), evaluating right-continuously.
"""

from __future__ import annotations

from math import comb
from typing import Any

import numpy as np

from .validation import GeometryError, as_float_array, as_int, as_parameter, as_scalar, require_finite

#: Parameters processed per block by the evaluators (bounds temporary memory).
_BLOCK = 1 << 15


# -- knot vectors ---------------------------------------------------------------------
def _runs(knots: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct values of a sorted vector with the first index and length of each run."""
    starts = np.flatnonzero(np.concatenate([[True], knots[1:] != knots[:-1]]))
    counts = np.diff(np.concatenate([starts, [knots.size]]))
    return knots[starts], starts, counts


def _check_knots(knots: Any, degree: int, n_control: int, name: str, *, curve: bool) -> np.ndarray:
    """Shared knot-vector validation; ``curve`` demands interior multiplicity <= degree."""
    array = require_finite(as_float_array(knots, name), name)
    p = degree
    if array.ndim != 1:
        raise GeometryError(f"{name}: expected a 1-D knot vector, got an array of shape {array.shape}")
    if n_control < p + 1:
        raise GeometryError(
            f"{name}: a degree-{p} spline needs at least {p + 1} control points, got {n_control}; "
            "lower the degree or add control points"
        )
    expected = n_control + p + 1
    if array.size != expected:
        raise GeometryError(
            f"{name}: expected {expected} knots (control points {n_control} + degree {p} + 1), "
            f"got {array.size}"
        )
    drops = np.flatnonzero(np.diff(array) < 0)
    if drops.size:
        i = int(drops[0])
        raise GeometryError(
            f"{name}: knots must be non-decreasing, but knots[{i + 1}] = {float(array[i + 1])!r} "
            f"< knots[{i}] = {float(array[i])!r}"
        )
    lo, hi = float(array[p]), float(array[n_control])
    if not lo < hi:
        raise GeometryError(
            f"{name}: empty domain: knots[{p}] = knots[{n_control}] = {lo!r}; "
            "the domain [knots[degree], knots[n_control]] must have positive length"
        )
    values, starts, counts = _runs(array)
    too_many = np.flatnonzero(counts > p + 1)
    if too_many.size:
        j = int(too_many[0])
        raise GeometryError(
            f"{name}: knot {float(values[j])!r} at index {int(starts[j])} is repeated {int(counts[j])} times; "
            f"a degree-{p} spline allows at most degree + 1 = {p + 1}"
        )
    if curve:
        inside = np.flatnonzero((values > lo) & (values < hi) & (counts > p))
        if inside.size:
            j = int(inside[0])
            raise GeometryError(
                f"{name}: interior knot {float(values[j])!r} at index {int(starts[j])} is repeated "
                f"{int(counts[j])} times; inside the domain at most degree = {p} repeats are allowed "
                "(degree repeats give a C0 corner, degree + 1 would split the curve into two "
                "disconnected pieces)"
            )
    return array


def validate_knots(knots, degree: int, n_control: int, name: str = "knots") -> np.ndarray:
    """Validate a curve/surface knot vector; returns it as float64 ``(n_control + degree + 1,)``.

    Rules (each violation is a :class:`GeometryError` naming ``name`` and the
    offending index): ``degree >= 1``; ``n_control >= degree + 1``; length
    ``n_control + degree + 1``; finite; non-decreasing; a non-empty domain
    ``[knots[degree], knots[n_control]]``; no knot repeated more than
    ``degree + 1`` times; a knot strictly inside the domain repeated at most
    ``degree`` times (``degree + 1`` would disconnect the curve).
    """
    degree = as_int(degree, "degree", minimum=1)
    n_control = as_int(n_control, "n_control", minimum=1)
    return _check_knots(knots, degree, n_control, name, curve=True)


def _spline_knots(knots, degree, name: str = "knots", n_control: int | None = None) -> tuple[np.ndarray, int, int]:
    """Array-level validation: ``(knots, degree, n_control)``; allows degree 0 and C^-1 joins."""
    degree = as_int(degree, "degree", minimum=0)
    array = as_float_array(knots, name)
    if n_control is None:
        if array.ndim != 1:
            raise GeometryError(f"{name}: expected a 1-D knot vector, got an array of shape {array.shape}")
        n_control = array.size - degree - 1
    return _check_knots(array, degree, n_control, name, curve=False), degree, n_control


def _coefficients(coefficients, name: str = "coefficients") -> np.ndarray:
    array = require_finite(as_float_array(coefficients, name), name)
    if array.ndim < 1 or array.shape[0] < 1:
        raise GeometryError(f"{name}: expected an array with one row per control point, got shape {array.shape}")
    return array


def clamped_knots(n_control: int, degree: int, domain=(0.0, 1.0)) -> np.ndarray:
    """Clamped uniform knots: each end repeated ``degree + 1`` times, interior equally spaced.

    The curve interpolates its first and last control points. Shape
    ``(n_control + degree + 1,)``, domain exactly ``domain``.
    """
    degree = as_int(degree, "degree", minimum=1)
    n_control = as_int(n_control, "n_control", minimum=degree + 1)
    lo, hi = _domain_pair(domain)
    inner = np.linspace(lo, hi, n_control - degree + 1)
    return np.concatenate([np.full(degree, lo), inner, np.full(degree, hi)])


def uniform_knots(n_control: int, degree: int, domain=(0.0, 1.0)) -> np.ndarray:
    """Unclamped uniform knots, equally spaced, placed so the domain is ``domain``.

    ``knots[degree] = lo`` and ``knots[n_control] = hi``; the ``degree``
    knots at each end continue the spacing outside the domain. The curve
    does not pass through its end control points (use for periodic curves).
    """
    degree = as_int(degree, "degree", minimum=1)
    n_control = as_int(n_control, "n_control", minimum=degree + 1)
    lo, hi = _domain_pair(domain)
    inner = np.linspace(lo, hi, n_control - degree + 1)
    step = (hi - lo) / (n_control - degree)
    outside = step * np.arange(1, degree + 1)
    return np.concatenate([lo - outside[::-1], inner, hi + outside])


def _domain_pair(domain) -> tuple[float, float]:
    pair = require_finite(as_float_array(domain, "domain"), "domain")
    if pair.shape != (2,) or not pair[0] < pair[1]:
        raise GeometryError(f"domain: expected (lo, hi) with lo < hi, got {domain!r}")
    return float(pair[0]), float(pair[1])


def knot_domain(knots, degree: int) -> tuple[float, float]:
    """Parameter domain ``(knots[degree], knots[n_control])``, ``n_control = len - degree - 1``."""
    array, p, n_control = _spline_knots(knots, degree)
    return float(array[p]), float(array[n_control])


# -- spans and basis functions ---------------------------------------------------------
def _find_span(knots: np.ndarray, p: int, n_control: int, t: np.ndarray) -> np.ndarray:
    """Span ``k`` with ``u_k <= t < u_(k+1)`` (``t = hi``: the last non-empty span)."""
    last = int(np.searchsorted(knots, knots[n_control], side="left")) - 1
    return np.minimum(np.searchsorted(knots, t, side="right") - 1, last)


def find_span(knots, degree: int, t):
    """Knot span index of each parameter: ``k`` with ``knots[k] <= t < knots[k + 1]``.

    ``t`` (shape ``S``) must lie in the domain; ``t = hi`` maps to the last
    non-empty span. Returns an int array of shape ``S``, values in
    ``[degree, n_control - 1]``.
    """
    knots, p, n_control = _spline_knots(knots, degree)
    t = as_parameter(t, (float(knots[p]), float(knots[n_control])))
    return _find_span(knots, p, n_control, t)


def _basis_table(knots: np.ndarray, p: int, span: np.ndarray, t: np.ndarray) -> list[np.ndarray]:
    """Non-zero basis of every degree ``q = 0..p`` at flat ``t``: ``table[q]`` is ``(m, q + 1)``.

    ``table[q][:, i] = N_(k-q+i, q)(t)``. One Cox-de Boor step raises the
    degree: with ``L_j = t - u_(k+1-j)``, ``R_j = u_(k+j) - t`` and
    ``T_r = N_r / (R_(r+1) + L_(j-r))``, the new values are
    ``R_(r+1) T_r + L_(j-r+1) T_(r-1)`` (all terms >= 0, so it is stable).
    """
    m = t.size
    left = np.empty((m, p + 1))
    right = np.empty((m, p + 1))
    basis = np.ones((m, 1))
    table = [basis]
    for j in range(1, p + 1):
        left[:, j] = t - knots[span + 1 - j]
        right[:, j] = knots[span + j] - t
        r_part = right[:, 1 : j + 1]
        l_part = left[:, j:0:-1]
        temp = basis / (r_part + l_part)
        basis = np.zeros((m, j + 1))
        basis[:, :j] = r_part * temp
        basis[:, 1:] += l_part * temp
        table.append(basis)
    return table


def basis_functions(knots, degree: int, t):
    """Non-zero B-spline basis at ``t``: ``(span, values)``.

    ``span`` has shape ``S`` and ``values`` shape ``S + (degree + 1,)`` with
    ``values[..., i] = N_(span - degree + i, degree)(t)``. The values are
    non-negative and sum to 1 (partition of unity).
    """
    knots, p, n_control = _spline_knots(knots, degree)
    t = as_parameter(t, (float(knots[p]), float(knots[n_control])))
    flat = t.reshape(-1)
    span = _find_span(knots, p, n_control, flat)
    values = _basis_table(knots, p, span, flat)[p]
    return span.reshape(t.shape), values.reshape(t.shape + (p + 1,))


def _derivative_matrices(knots: np.ndarray, p: int, span: np.ndarray, order: int) -> list[np.ndarray]:
    """Per-parameter maps from the span's ``p + 1`` coefficients to derivative coefficients.

    ``mats[r]`` has shape ``(m, p + 1 - r, p + 1)``: row ``i`` gives the
    ``r``-th derivative spline's coefficient ``k - p + i`` (see
    :func:`derivative_coefficients`) as a combination of ``c_(k-p) .. c_k``.
    """
    m = span.size
    mats = [np.broadcast_to(np.eye(p + 1), (m, p + 1, p + 1))]
    for r in range(1, order + 1):
        i = np.arange(p + 1 - r)
        # Q^(r)_g = (p - r + 1) (Q^(r-1)_(g+1) - Q^(r-1)_g) / (u_(g+p+1) - u_(g+r)), g = k - p + i.
        width = knots[span[:, None] + 1 + i] - knots[span[:, None] - p + i + r]
        previous = mats[-1]
        mats.append((p - r + 1) * (previous[:, 1:] - previous[:, :-1]) / width[:, :, None])
    return mats


def basis_function_derivatives(knots, degree: int, t, order: int):
    """Derivatives of the non-zero basis: ``(span, values)``, values ``S + (order + 1, degree + 1)``.

    ``values[..., r, i] = d^r/dt^r N_(span - degree + i, degree)(t)``; orders
    above ``degree`` are zero. The ``r``-th derivative of the spline is the
    degree ``p - r`` spline of :func:`derivative_coefficients`, so row ``r``
    is the degree ``p - r`` basis times the matrix taking the span's
    coefficients to those derivative coefficients.
    """
    knots, p, n_control = _spline_knots(knots, degree)
    order = as_int(order, "order", minimum=0)
    t = as_parameter(t, (float(knots[p]), float(knots[n_control])))
    flat = t.reshape(-1)
    span = _find_span(knots, p, n_control, flat)
    table = _basis_table(knots, p, span, flat)
    values = np.zeros((flat.size, order + 1, p + 1))
    top = min(order, p)
    mats = _derivative_matrices(knots, p, span, top)
    for r in range(top + 1):
        values[:, r] = np.einsum("mi,mij->mj", table[p - r], mats[r])
    return span.reshape(t.shape), values.reshape(t.shape + (order + 1, p + 1))


def basis_functions_full(knots, degree: int, t):
    """All basis functions ``N_(i,degree)(t)``, ``i = 0..n_control-1``: shape ``S + (n_control,)``.

    The teaching view (most entries are zero); the spline is
    ``basis_functions_full(knots, p, t) @ coefficients``.
    """
    knots, p, n_control = _spline_knots(knots, degree)
    t = as_parameter(t, (float(knots[p]), float(knots[n_control])))
    flat = t.reshape(-1)
    span = _find_span(knots, p, n_control, flat)
    values = _basis_table(knots, p, span, flat)[p]
    full = np.zeros((flat.size, n_control))
    columns = span[:, None] - p + np.arange(p + 1)
    full[np.arange(flat.size)[:, None], columns] = values
    return full.reshape(t.shape + (n_control,))


# -- evaluation: de Boor and the blossom ------------------------------------------------
def _blossom(knots: np.ndarray, p: int, coefficients: np.ndarray, span: np.ndarray, arguments: np.ndarray) -> np.ndarray:
    """Blossom of the span-``k`` polynomial piece at ``(a_1, .., a_p)``; flat arrays.

    ``coefficients`` is ``(n_control, D)``, ``span`` ``(m,)`` and
    ``arguments`` ``(m, p)``, or ``(m,)`` for the same argument at every
    level. de Boor's triangle, level ``r`` using argument ``a_r``:
    ``d_j <- (1 - alpha) d_(j-1) + alpha d_j``,
    ``alpha = (a_r - u_(k-p+j)) / (u_(k+1+j-r) - u_(k-p+j))``, ``j = r..p``.
    All arguments equal to ``t`` gives the curve point ``S(t)`` (de Boor's
    algorithm); arguments from ``{u_k, u_(k+1)}`` give the span's Bezier
    points (the blossoming principle). Returns ``(m, D)``.

    Each ``d_j`` is stored as a ``(D, m)`` array so every update runs over
    the long parameter axis rather than a short trailing one.
    """
    columns = np.ascontiguousarray(coefficients.T)
    first = span - p
    work = [np.take(columns, first + j, axis=1) for j in range(p + 1)]
    for r in range(1, p + 1):
        argument = arguments if arguments.ndim == 1 else arguments[:, r - 1]
        # Descending j reads d_(j-1) before it is overwritten at this level.
        for j in range(p, r - 1, -1):
            low = knots[first + j]
            alpha = (argument - low) / (knots[span + 1 + j - r] - low)
            previous = work[j - 1]
            # d_j <- d_(j-1) + alpha (d_j - d_(j-1)), in place (no temporaries of shape (D, m)).
            current = work[j]
            current -= previous
            current *= alpha
            current += previous
    return np.ascontiguousarray(work[p].T)


def _evaluate(knots: np.ndarray, p: int, coefficients: np.ndarray, t: np.ndarray) -> np.ndarray:
    """de Boor on validated ``knots``, ``coefficients (n_control, D)`` and flat clamped ``t``."""
    n_control = coefficients.shape[0]
    out = np.empty((t.size, coefficients.shape[1]))
    for start in range(0, t.size, _BLOCK):
        block = t[start : start + _BLOCK]
        span = _find_span(knots, p, n_control, block)
        out[start : start + _BLOCK] = _blossom(knots, p, coefficients, span, block)
    return out


def bezier_taylor_table(breaks: np.ndarray, pieces: np.ndarray) -> np.ndarray:
    """Per-span Taylor coefficients of a piecewise polynomial given by its Bezier pieces: ``(p + 1, D, s)``.

    ``breaks (s + 1,)`` strictly increasing, ``pieces (s, p + 1, D)`` the
    exact Bezier points ``B_0..B_p`` of span ``j`` on ``[b_j, b_(j+1)]``
    (width ``h``). On span ``j`` the polynomial is
    ``sum_i table[i, :, j] (t - b_j)^i`` with
    ``table[i] = C(p, i) Delta^i B_0 / h^i`` (forward differences). Shared by
    B-splines (pieces from knot insertion) and Catmull-Rom splines (pieces
    from the Hermite tangents); :func:`evaluate_taylor` evaluates it.
    """
    p = pieces.shape[1] - 1
    widths = np.diff(breaks)[:, None]
    rows = []
    differences = pieces
    for i in range(p + 1):
        rows.append((comb(p, i) * differences[:, 0] / widths**i).T)
        differences = np.diff(differences, axis=1)
    return np.ascontiguousarray(np.stack(rows))


def evaluate_taylor(breaks: np.ndarray, table: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Horner on the Taylor table of :func:`bezier_taylor_table` at flat ``t`` in ``[b_0, b_s]``: ``(m, D)``.

    ``S(t) = (..((c_p u + c_(p-1)) u + ..) u + c_0``, ``u = t - b_j``: ``p``
    multiply-adds per coordinate after one table lookup, with the span from
    the breaks (right-continuous, ``t = b_s`` in the last span).
    """
    degree = table.shape[0] - 1
    out = np.empty((t.size, table.shape[1]))
    for start in range(0, t.size, _BLOCK):
        block = t[start : start + _BLOCK]
        j = np.minimum(np.searchsorted(breaks, block, side="right") - 1, breaks.size - 2)
        u = block - breaks[j]
        acc = np.take(table[degree], j, axis=1)
        for i in range(degree - 1, -1, -1):
            acc *= u
            acc += np.take(table[i], j, axis=1)
        out[start : start + _BLOCK] = acc.T
    return out


def de_boor(knots, degree: int, coefficients, t):
    """Evaluate the spline ``sum_i N_(i,p)(t) c_i`` by de Boor's algorithm.

    ``coefficients``: shape ``(n_control,) + T``; ``t``: shape ``S`` inside
    the domain. Returns ``S + T``. Each parameter runs the ``p``-level de
    Boor triangle on its span's ``p + 1`` coefficients (only convex
    combinations inside the domain), vectorized over ``t``.
    """
    coefficients = _coefficients(coefficients)
    knots, p, n_control = _spline_knots(knots, degree, n_control=coefficients.shape[0])
    t = as_parameter(t, (float(knots[p]), float(knots[n_control])))
    trailing = coefficients.shape[1:]
    flat = coefficients.reshape(n_control, -1)
    values = _evaluate(knots, p, flat, t.reshape(-1))
    return values.reshape(t.shape + trailing)


# -- knot insertion, Bezier extraction, derivatives --------------------------------------
def _insert_once(knots: np.ndarray, p: int, coefficients: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray]:
    """Boehm: insert ``u`` once into validated data; ``coefficients`` is ``(n_control, D)``.

    With ``k`` the span of ``u``: ``Q_i = P_i`` for ``i <= k - p``,
    ``Q_i = (1 - a_i) P_(i-1) + a_i P_i`` with ``a_i = (u - u_i) / (u_(i+p) - u_i)``
    for ``k - p < i <= k``, and ``Q_i = P_(i-1)`` for ``i > k``.
    """
    n_control = coefficients.shape[0]
    k = int(_find_span(knots, p, n_control, np.array([u]))[0])
    i = np.arange(k - p + 1, k + 1)
    a = ((u - knots[i]) / (knots[i + p] - knots[i]))[:, None]
    new = np.empty((n_control + 1, coefficients.shape[1]))
    new[: k - p + 1] = coefficients[: k - p + 1]
    new[k - p + 1 : k + 1] = (1.0 - a) * coefficients[k - p : k] + a * coefficients[k - p + 1 : k + 1]
    new[k + 1 :] = coefficients[k:]
    return np.insert(knots, k + 1, u), new


def insert_knot(knots, degree: int, coefficients, t: float, times: int = 1):
    """Insert the knot ``t`` ``times`` times (Boehm's algorithm): ``(new_knots, new_coefficients)``.

    The spline is unchanged; ``times`` coefficients are added. ``t`` must lie
    in the domain and its multiplicity after insertion must not exceed
    ``degree`` (a clamped end already has ``degree + 1``; an unclamped end
    may be raised to ``degree``, which makes the end control point lie on
    the curve).
    """
    coefficients = _coefficients(coefficients)
    knots, p, n_control = _spline_knots(knots, degree, n_control=coefficients.shape[0])
    times = as_int(times, "times", minimum=1)
    u = float(as_parameter(as_scalar(t, "t"), (float(knots[p]), float(knots[n_control]))))
    existing = int(np.count_nonzero(knots == u))
    if existing + times > p:
        raise GeometryError(
            f"times: knot {u!r} already has multiplicity {existing}; inserting it {times} more time(s) "
            f"would exceed degree = {p} (at most {max(p - existing, 0)} more allowed)"
        )
    trailing = coefficients.shape[1:]
    flat = coefficients.reshape(n_control, -1)
    for _ in range(times):
        knots, flat = _insert_once(knots, p, flat, u)
    return knots, flat.reshape((flat.shape[0],) + trailing)


def _bezier_pieces(knots: np.ndarray, p: int, coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Breaks ``(s + 1,)`` and Bezier coefficients ``(s, p + 1, D)`` of the non-empty spans."""
    n_control = coefficients.shape[0]
    breaks = np.unique(knots[p : n_control + 1])
    spans = _find_span(knots, p, n_control, breaks[:-1])
    # Bezier point i of span [a, b] is the blossom f(a^(p-i), b^i).
    i = np.arange(p + 1)
    slot = np.arange(p)
    start = knots[spans][:, None, None]
    end = knots[spans + 1][:, None, None]
    arguments = np.where(slot[None, None, :] < (p - i)[None, :, None], start, end)
    count = spans.size
    flat_args = arguments.reshape(count * (p + 1), p)
    flat_spans = np.repeat(spans, p + 1)
    points = _blossom(knots, p, coefficients, flat_spans, flat_args)
    return breaks, points.reshape(count, p + 1, coefficients.shape[1])


def decompose_to_bezier(knots, degree: int, coefficients):
    """Exact Bezier form of the spline: ``(breaks, pieces)``.

    ``breaks`` ``(s + 1,)`` are the distinct knots of the domain and
    ``pieces`` ``(s, degree + 1) + T`` the Bezier coefficients of the
    polynomial on each span ``[breaks[j], breaks[j + 1]]`` (reparameterized
    to ``[0, 1]``). These are exactly the coefficients that inserting every
    domain knot to multiplicity ``degree`` produces (unclamped ends clamped
    first); each is computed directly as a blossom value
    ``f(a, .., a, b, .., b)`` of its span, the multi-knot-insertion identity,
    so the cost is ``O(s p^3)`` and vectorized over spans.
    """
    coefficients = _coefficients(coefficients)
    knots, p, n_control = _spline_knots(knots, degree, n_control=coefficients.shape[0])
    trailing = coefficients.shape[1:]
    breaks, pieces = _bezier_pieces(knots, p, coefficients.reshape(n_control, -1))
    return breaks, pieces.reshape(pieces.shape[:2] + trailing)


def _derivative_spline(knots: np.ndarray, p: int, coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Derivative of validated data (degree ``p >= 1``): knots ``u_1..u_(n+p)``, degree ``p - 1``.

    A coefficient whose basis function has empty support (``p + 1`` equal
    knots, only in repeated derivatives of a curve with multiple knots) is
    set to 0: no non-empty span uses it, so every span keeps its exact
    polynomial derivative.
    """
    n_control = coefficients.shape[0]
    width = knots[p + 1 : p + n_control] - knots[1:n_control]
    width = width.reshape((-1,) + (1,) * (coefficients.ndim - 1))
    difference = p * np.diff(coefficients, axis=0)
    derivative = np.divide(difference, width, out=np.zeros_like(difference), where=width > 0)
    return knots[1:-1], derivative


def derivative_coefficients(knots, degree: int, coefficients):
    """The derivative spline: ``(knots', coefficients')`` of degree ``degree - 1``.

    ``S'(t) = sum_(i=0..n-1) N_(i+1,p-1)(t) Q_i`` with
    ``Q_i = p (c_(i+1) - c_i) / (u_(i+p+1) - u_(i+1))`` over the knots
    ``u_1 .. u_(n+p)`` (the first and last knot dropped); same domain.
    Where the spline is only ``C^0`` the derivative spline has a knot of
    multiplicity ``degree`` = its degree + 1 and jumps there.
    """
    coefficients = _coefficients(coefficients)
    knots, p, n_control = _spline_knots(knots, degree, n_control=coefficients.shape[0])
    if p < 1:
        raise GeometryError("degree: a degree-0 spline is piecewise constant; its derivative spline is not defined")
    values, starts, counts = _runs(knots)
    lo, hi = knots[p], knots[n_control]
    broken = np.flatnonzero((values > lo) & (values < hi) & (counts > p))
    if broken.size:
        j = int(broken[0])
        raise GeometryError(
            f"knots: knot {float(values[j])!r} at index {int(starts[j])} has multiplicity {p + 1} = degree + 1, "
            "so the spline jumps there and its derivative is not a spline"
        )
    return _derivative_spline(knots, p, coefficients)
