"""Exact and bounded editing of B-spline coefficient arrays: clamping, splitting, degree elevation,
knot removal, degree reduction and the deviation bound that certifies the approximate ones.

Like :mod:`geometry.knots`, everything here works on validated arrays whose
axis 0 runs over the coefficients (curve points, homogeneous NURBS rows,
or a surface net taken along one axis, trailing axes flattened to ``D``), so
curves and both directions of surfaces share one implementation.

Degree elevation is exact by blossoming: the degree ``p + t`` blossom of a
degree ``p`` polynomial is the average of its blossom over the
``C(p + t, p)`` choices of ``p`` of the ``p + t`` arguments, and the
control point ``i`` of a spline is its span's blossom at the knots
``v_(i+1) .. v_(i+p+t)`` (the dual functional property). The elevated knot
vector repeats every knot ``t`` more times, which keeps the continuity
``C^(p-m)`` at a knot of multiplicity ``m`` and is the smallest space that
holds the elevated curve.

Approximations (knot removal, degree reduction) are certified by
:func:`deviation_bound`, a proof rather than a sample: two splines written
in one non-negative partition-of-unity basis differ by at most the largest
difference of their coefficients.
"""

from __future__ import annotations

import itertools
from math import comb

import numpy as np

from .knots import _blossom, _find_span, _insert_once


def deviation_bound(original: np.ndarray, approximation: np.ndarray, rational: bool) -> float:
    """Upper bound on ``max |A(t) - O(t)|`` for coefficient arrays ``(..., D)`` in one basis.

    Both arrays hold coefficients of the same non-negative partition-of-unity
    basis (B-spline or Bernstein). Polynomial: the difference is a spline
    with the coefficient differences, so it lies in their convex hull and its
    norm is at most the largest of theirs. Rational (rows ``(w P, w)``):
    with ``c`` the centre of the original points and ``R`` their largest
    distance from it (the original curve lies within ``R`` of ``c``),
    ``A - O = (dH_x - dw (O - c)) / w_A`` in coordinates about ``c``, so the
    bound is ``(max |dH_x| + R max |dw|) / min w_A``; infinite when the
    approximation has a weight <= 0 (no positive lower bound on ``w_A``).
    """
    if not rational:
        return float(np.max(np.linalg.norm(approximation - original, axis=-1), initial=0.0))
    w_original = original[..., -1]
    w_approx = approximation[..., -1]
    if np.any(w_approx <= 0) or np.any(w_original < 0):
        return float("inf")
    used = w_original > 0
    points = original[used][:, :-1] / w_original[used][:, None]
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    radius = float(np.max(np.linalg.norm(points - centre, axis=-1)))
    # Homogeneous rows about the centre: (w (P - c), w).
    d_points = np.linalg.norm(
        (approximation[..., :-1] - w_approx[..., None] * centre) - (original[..., :-1] - w_original[..., None] * centre),
        axis=-1,
    ).max()
    d_weights = np.abs(w_approx - w_original).max()
    return float((d_points + radius * d_weights) / w_approx.min())


#: Sub-intervals per Bezier piece in :func:`piece_deviation_bound` (the hull bound tightens as their width squared).
BOUND_PARTS = 16


def _subinterval_matrices(degree: int, parts: int) -> np.ndarray:
    """``M[k] (n + 1, n + 1)``: Bezier points on ``[k / parts, (k + 1) / parts]`` from those on [0, 1].

    Row ``i`` is the blossom ``f(a^(n-i), b^i)`` of each basis polynomial,
    by de Casteljau with parameter ``b`` in the first ``i`` levels and ``a``
    in the rest.
    """
    n = degree
    index = np.arange(n + 1)
    result = np.empty((parts, n + 1, n + 1))
    for k in range(parts):
        a, b = k / parts, (k + 1) / parts
        work = np.broadcast_to(np.eye(n + 1), (n + 1, n + 1, n + 1)).copy()
        for level in range(1, n + 1):
            s = np.where(level <= index, b, a)[:, None, None]
            work = (1.0 - s) * work[:, :-1] + s * work[:, 1:]
        result[k] = work[:, 0]
    return result


def piece_deviation_bound(original: np.ndarray, approximation: np.ndarray, rational: bool) -> float:
    """:func:`deviation_bound` of Bezier pieces ``(s, n + 1, D)``, each first cut into ``BOUND_PARTS`` pieces.

    The hull bound of a piece exceeds its true deviation by ``O(h^2)`` in the
    piece width ``h``, so cutting makes the bound close to the true maximum
    while staying a proof.
    """
    matrices = _subinterval_matrices(original.shape[1] - 1, BOUND_PARTS)
    cut_original = np.einsum("kij,sjd->skid", matrices, original)  # (s, parts, n + 1, D)
    cut_approximation = np.einsum("kij,sjd->skid", matrices, approximation)
    return deviation_bound(cut_original, cut_approximation, rational)


# -- clamping and splitting -----------------------------------------------------------------
def _clamp_start(knots: np.ndarray, p: int, coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same spline with ``p + 1`` knots at the domain start and the unused leading coefficients dropped."""
    lo = knots[p]
    for _ in range(max(0, p - int(np.count_nonzero(knots == lo)))):
        knots, coefficients = _insert_once(knots, p, coefficients, float(lo))
    last = int(np.flatnonzero(knots == lo)[-1])
    first = last - p
    return np.concatenate([np.full(p + 1, lo), knots[last + 1 :]]), coefficients[first:]


def clamp(knots: np.ndarray, p: int, coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clamped form of a spline on its domain: ``p + 1`` knots at each end, end coefficients on the curve.

    Unclamped ends get their domain knot inserted up to multiplicity ``p``
    (Boehm), then the coefficients of the basis functions that vanish on
    the domain are dropped. Exact: the spline on its domain is unchanged.
    """
    trailing = coefficients.shape[1:]
    knots, flat = _clamp_start(knots, p, coefficients.reshape(coefficients.shape[0], -1))
    reversed_knots, reversed_flat = _clamp_start(-knots[::-1], p, np.ascontiguousarray(flat[::-1]))
    result = np.ascontiguousarray(reversed_flat[::-1])
    # Adding 0.0 turns the -0.0 that negating a zero knot gives back into 0.0.
    return -reversed_knots[::-1] + 0.0, result.reshape((result.shape[0],) + trailing)


def split(knots: np.ndarray, p: int, coefficients: np.ndarray, t: float):
    """Two clamped splines, on ``[lo, t]`` and ``[t, hi]``, of a clamped spline and ``lo < t < hi``.

    ``t`` is inserted up to multiplicity ``p``; the coefficient on the curve
    at ``t`` ends the left piece and starts the right one (both exact).
    """
    trailing = coefficients.shape[1:]
    flat = coefficients.reshape(coefficients.shape[0], -1)
    for _ in range(p - int(np.count_nonzero(knots == t))):
        knots, flat = _insert_once(knots, p, flat, t)
    run = np.flatnonzero(knots == t)
    first, last = int(run[0]), int(run[-1])
    left = (np.concatenate([knots[: last + 1], [t]]), flat[:first].reshape((first,) + trailing))
    right_flat = flat[first - 1 :]
    right = (np.concatenate([[t], knots[first:]]), right_flat.reshape((right_flat.shape[0],) + trailing))
    return left, right


# -- degree elevation -------------------------------------------------------------------------
def elevate(knots: np.ndarray, p: int, coefficients: np.ndarray, times: int) -> tuple[np.ndarray, np.ndarray]:
    """The same spline as degree ``p + times`` with the fewest coefficients: ``(knots, coefficients)``.

    Every distinct knot gets ``times`` more copies (knots outside the domain
    are trimmed to the ``p + times`` an end needs), so a clamped spline with
    ``s`` spans and ``n + 1`` coefficients gets ``n + 1 + times s``. Control
    point ``i`` is the average of the span blossom over the ``p``-subsets
    of its ``p + times`` knots, evaluated on the domain span inside its
    support nearest the middle of those knots (see the module notes).
    """
    if times == 0:
        return knots, coefficients
    n_control = coefficients.shape[0]
    lo, hi = knots[p], knots[n_control]
    q = p + times
    values, counts = np.unique(knots, return_counts=True)
    full = np.repeat(values, counts + times)
    head = int(np.count_nonzero(full <= lo)) - (q + 1)
    tail = int(np.count_nonzero(full >= hi)) - (q + 1)
    new = full[head : full.size - tail]
    n_new = new.size - q - 1
    # Domain spans of the new knot vector and, per control point, the one used for its blossom.
    spans = np.arange(q, n_new)
    spans = spans[new[spans] < new[spans + 1]]
    i = np.arange(n_new)
    inside = (spans[None, :] >= i[:, None]) & (spans[None, :] <= i[:, None] + q)
    # A coefficient whose support holds no domain span is never used; it takes the nearest span's blossom.
    distance = np.abs(spans[None, :] - (i[:, None] + 0.5 * q)) + np.where(inside, 0.0, 1e9)
    chosen = spans[np.argmin(distance, axis=1)]
    middle = 0.5 * (new[chosen] + new[chosen + 1])
    original_span = _find_span(knots, p, n_control, middle)
    subsets = np.array(list(itertools.combinations(range(q), p)), dtype=np.int64).reshape(-1, p)
    arguments = new[i[:, None, None] + 1 + subsets[None, :, :]]  # (n_new, subsets, p)
    count = subsets.shape[0]
    flat = coefficients.reshape(n_control, -1)
    blossoms = _blossom(knots, p, flat, np.repeat(original_span, count), arguments.reshape(-1, p))
    result = blossoms.reshape(n_new, count, -1).mean(axis=1)
    return new, result.reshape((n_new,) + coefficients.shape[1:])


# -- knot removal (Tiller) ----------------------------------------------------------------------
def _remove_once(knots: np.ndarray, p: int, coefficients: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray]:
    """Tiller's removal of one copy of the interior knot ``u`` (multiplicity ``s >= 1``): ``(knots, coefficients)``.

    With ``r`` the last index of ``u``, the ``p - s + 1`` coefficients
    ``first = r - p .. last = r - s`` are the knot insertion of ``p - s``
    unknown ones: ``P_i = a_i Q_i + (1 - a_i) Q_(i-1)``,
    ``a_i = (u - u_i) / (u_(i+p+1) - u_i)`` in ``(0, 1)``. Half of them are
    solved from the left, half from the right (the stable order); the one
    unused equation is where an inexact removal shows, which the caller
    measures with :func:`deviation_bound`.
    """
    run = np.flatnonzero(knots == u)
    r, s = int(run[-1]), run.size
    first, last = r - p, r - s
    unknown = last - first
    alpha = (u - knots[first : last + 1]) / (knots[first + p + 1 : last + p + 2] - knots[first : last + 1])
    q = np.empty((unknown + 2,) + coefficients.shape[1:])  # q[k] = Q_(first - 1 + k)
    q[0] = coefficients[first - 1]
    q[-1] = coefficients[last + 1]
    from_left = (unknown + 1) // 2
    for k in range(1, from_left + 1):
        a = alpha[k - 1]
        q[k] = (coefficients[first + k - 1] - (1.0 - a) * q[k - 1]) / a
    for k in range(unknown, from_left, -1):
        a = alpha[k]
        q[k] = (coefficients[first + k] - a * q[k + 1]) / (1.0 - a)
    new = np.concatenate([coefficients[: first], q[1:-1], coefficients[last + 1 :]])
    return np.delete(knots, r), new


def remove_knot(knots: np.ndarray, p: int, coefficients: np.ndarray, u: float, times: int, tolerance: float, rational: bool):
    """Remove ``u`` up to ``times`` times while the spline stays within ``tolerance``: ``(count, knots, coefficients, bound)``.

    Each removal is checked against the spline before any removal: the
    candidate gets its removed copies of ``u`` back (Boehm, exact), and
    :func:`deviation_bound` of the two coefficient arrays must not exceed
    ``tolerance``. The first removal that fails ends the loop; ``bound``
    certifies the accepted result (0 when nothing is removed).
    """
    flat = coefficients.reshape(coefficients.shape[0], -1)
    current_knots, current = knots, flat
    count, bound = 0, 0.0
    while count < times and np.any(current_knots == u):
        candidate_knots, candidate = _remove_once(current_knots, p, current, u)
        if not np.all(np.isfinite(candidate)):
            break
        back_knots, back = candidate_knots, candidate
        for _ in range(count + 1):
            back_knots, back = _insert_once(back_knots, p, back, u)
        error = deviation_bound(coefficients, back.reshape(coefficients.shape), rational)
        if not error <= tolerance:
            break
        current_knots, current, count, bound = candidate_knots, candidate, count + 1, error
    return count, current_knots, current.reshape((current.shape[0],) + coefficients.shape[1:]), bound


# -- degree reduction -----------------------------------------------------------------------------
def _gram(a: int, b: int) -> np.ndarray:
    """``G[i, j] = integral_0^1 b_i^a(t) b_j^b(t) dt = C(a, i) C(b, j) / (C(a + b, i + j) (a + b + 1))``."""
    return np.array(
        [[comb(a, i) * comb(b, j) / (comb(a + b, i + j) * (a + b + 1)) for j in range(b + 1)] for i in range(a + 1)]
    )


def end_points(pieces: np.ndarray, target: int, order: int, at_end: bool) -> np.ndarray:
    """The first (or last) ``order + 1`` degree-``target`` Bezier points matching derivatives ``0..order``.

    ``pieces (s, n + 1, D)``: the ``j``-th derivative at ``t = 0`` is
    ``n! / (n - j)! Delta^j B_0``, so the reduced piece needs
    ``Delta^j C_0 = (n! / (n - j)!) / (m! / (m - j)!) Delta^j B_0``, solved
    for ``C_j`` in turn. ``at_end`` works on the reversed pieces.
    """
    work = pieces[:, ::-1] if at_end else pieces
    n = work.shape[1] - 1
    result = np.empty((work.shape[0], order + 1, work.shape[2]))
    for j in range(order + 1):
        ratio = 1.0
        for k in range(j):
            ratio *= (n - k) / (target - k)
        difference = sum((-1) ** (j - i) * comb(j, i) * work[:, i] for i in range(j + 1)) * ratio
        # Delta^j C_0 = sum_i (-1)^(j-i) C(j, i) C_i, solved for C_j.
        known = sum((-1) ** (j - i) * comb(j, i) * result[:, i] for i in range(j))
        result[:, j] = difference - known
    return result[:, ::-1] if at_end else result


def reduce_pieces(pieces: np.ndarray, target: int, start_order: int, end_order: int) -> np.ndarray:
    """Least-squares degree reduction of Bezier pieces ``(s, n + 1, D)`` to degree ``target``: ``(s, target + 1, D)``.

    Minimizes ``integral_0^1 |B(t) - C(t)|^2 dt`` over the reduced points
    (normal equations with Bernstein Gram matrices), with the first
    ``start_order + 1`` and last ``end_order + 1`` of them fixed so that the
    derivatives up to those orders match at the ends (``-1``: free).
    """
    n = pieces.shape[1] - 1
    lhs = _gram(target, target)
    rhs = np.einsum("ij,sjd->sid", _gram(target, n), pieces)
    result = np.empty((pieces.shape[0], target + 1, pieces.shape[2]))
    fixed = np.zeros(target + 1, dtype=bool)
    if start_order >= 0:
        result[:, : start_order + 1] = end_points(pieces, target, start_order, False)
        fixed[: start_order + 1] = True
    if end_order >= 0:
        result[:, target - end_order :] = end_points(pieces, target, end_order, True)
        fixed[target - end_order :] = True
    free = ~fixed
    if np.any(free):
        reduced_rhs = rhs[:, free] - np.einsum("ij,sjd->sid", lhs[np.ix_(free, fixed)], result[:, fixed])
        solution = np.linalg.solve(lhs[np.ix_(free, free)], reduced_rhs.transpose(1, 0, 2).reshape(int(free.sum()), -1))
        result[:, free] = solution.reshape(int(free.sum()), pieces.shape[0], -1).transpose(1, 0, 2)
    return result
