"""Closest points (point inversion) on curves and surfaces: the global nearest parameter.

Curves in Bezier form: for a query ``q`` and a (rational) Bezier piece
``P = A / w``, the squared distance ``f = |P - q|^2`` has the derivative
``f' = 2 g / w^3`` with ``g = (A - q w) . (A' w - A w')`` (polynomial pieces:
``g = (P - q) . P'``), a polynomial in Bernstein form whose coefficients are
linear in ``q``. Subdivision isolates every root of ``g`` (Descartes' rule for
Bernstein coefficients: one sign change means exactly one root), with the
lower bound ``min(f) >= max(0, min N) / max W`` of ``f = N / W`` on each
sub-interval (``N = |A - q w|^2``, ``W = w^2``, both in Bernstein form)
discarding intervals that cannot beat the best distance found so far. Each
isolated root is refined by safeguarded Newton (bisection fallback); piece
ends are candidates too. Every candidate is kept until the per-query minimum
is taken, so cusps (``P' = 0``, a root of ``g``), equidistant points (a query
on the evolute: a double root) and end points are all handled by the same
rule. Everything is vectorized over queries and pieces. At most 256 live
intervals per query are kept at a level (those with the smallest lower
bounds); more survive only where many points are equidistant to round-off
(a query at a circle's centre), where any of them is a nearest point.

Surfaces (Bezier patches and everything that converts to them): subdivision
of the control nets with the box of the net as a lower bound (the patch lies
in the convex hull of its control points for positive weights) and the net's
corners (points on the patch) as upper bounds, then projected Newton on the
squared distance from the centre of every surviving sub-patch, clamped to
the patch and keeping every candidate.
"""

from __future__ import annotations

from math import comb
from typing import TYPE_CHECKING

import numpy as np

from .bernstein import bernstein_derivative, bernstein_product, elevate_degree, split_polygons
from .patch import split_nets
from .validation import GeometryError, as_float_array, require_finite

if TYPE_CHECKING:  # pragma: no cover
    from .bezier import BezierCurve
    from .curve import Curve
    from .patch import BezierPatch
    from .surface import Surface

#: Deepest subdivision of one curve piece (2^-52 of its parameter range: float64 resolution).
_MAX_CURVE_DEPTH = 52
#: Most candidate intervals kept per query and level (those with the smallest lower bounds).
_MAX_ITEMS_PER_QUERY = 256
#: Relative margin a sub-interval's lower bound must clear the best distance by to be discarded.
_PRUNE_MARGIN = 1e-12
#: Newton iterations on an isolated root (each halves the bracket at worst).
_ROOT_ITERATIONS = 80
#: Subdivision levels of a patch before Newton (4^k sub-patches at most, pruned by their boxes).
_MAX_PATCH_DEPTH = 8
#: Most sub-patches kept per query and level.
_MAX_PATCHES_PER_QUERY = 64
#: Newton iterations on a patch.
_SURFACE_ITERATIONS = 40
#: Step halvings of one Newton iteration before the entry stops.
_LINE_SEARCH_HALVINGS = 12


def as_query_points(points, dimension: int, name: str = "points") -> np.ndarray:
    """Validated finite query points of shape ``S + (dimension,)`` (a single point is ``S = ()``)."""
    array = require_finite(as_float_array(points, name), name)
    if array.ndim == 0 or array.shape[-1] != dimension:
        raise GeometryError(
            f"{name}: expected points of shape (..., {dimension}) for a {dimension}D model, got shape {array.shape}"
        )
    return array


# -- shared: stacked (homogeneous) Bezier pieces -------------------------------------------------
def homogeneous_stack(pieces) -> np.ndarray:
    """Homogeneous control points of curve pieces, elevated to one degree: ``(K, n + 1, d + 1)``."""
    arrays = [piece.homogeneous() for piece in pieces]
    degree = max(a.shape[0] for a in arrays) - 1
    lifted = []
    for a in arrays:
        while a.shape[0] - 1 < degree:
            a = elevate_degree(a)
        lifted.append(a)
    return np.stack(lifted)


def batch_jet(coefficients: np.ndarray, u: np.ndarray, order: int) -> list[np.ndarray]:
    """``[H(u), H'(u), ...]`` up to ``order`` of per-row Bezier coefficients ``(N, n + 1, c)`` at ``u (N,)``."""
    result = []
    current = coefficients
    for _ in range(order + 1):
        work = current
        s = u[:, None, None]
        while work.shape[1] > 1:
            work = (1.0 - s) * work[:, :-1] + s * work[:, 1:]
        result.append(work[:, 0])
        if current.shape[1] > 1:
            current = (current.shape[1] - 1) * np.diff(current, axis=1)
        else:
            current = np.zeros_like(current)
    return result


def projected_jet(homogeneous: np.ndarray, u: np.ndarray, order: int) -> list[np.ndarray]:
    """Points and derivatives ``[P, P', ...]`` of rational pieces (rows ``(N, n + 1, d + 1)``) at ``u (N,)``."""
    h = batch_jet(homogeneous, u, order)
    w = [x[:, -1:] for x in h]
    a = [x[:, :-1] for x in h]
    out = []
    for k in range(order + 1):
        value = a[k].copy()
        for j in range(1, k + 1):
            value -= comb(k, j) * w[j] * out[k - j]
        out.append(value / w[0])
    return out


def _sign_changes(coefficients: np.ndarray) -> np.ndarray:
    """Sign changes along the last axis, zeros skipped: ``(N,)`` int."""
    signs = np.sign(coefficients)
    # Carry the last non-zero sign forward over zeros.
    nonzero = signs != 0
    index = np.where(nonzero, np.arange(signs.shape[1])[None, :], 0)
    np.maximum.accumulate(index, axis=1, out=index)
    carried = np.take_along_axis(signs, index, axis=1)
    changes = (carried[:, 1:] * carried[:, :-1]) < 0
    return changes.sum(axis=1)


def _split_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Halves of scalar Bernstein coefficient rows ``(N, L)`` at 0.5."""
    left, right = split_polygons(rows[:, :, None], 0.5)
    return left[:, :, 0], right[:, :, 0]


def _keep_best(query: np.ndarray, score: np.ndarray, limit: int) -> np.ndarray:
    """Boolean mask keeping, per query, the ``limit`` entries of smallest ``score``."""
    order = np.lexsort((score, query))
    sorted_query = query[order]
    starts = np.searchsorted(sorted_query, sorted_query, side="left")
    rank = np.arange(order.size) - starts
    keep = np.zeros(order.size, dtype=bool)
    keep[order[rank < limit]] = True
    return keep


class _Best:
    """Per-query best candidate: squared distance, piece and local parameter(s)."""

    def __init__(self, count: int, parameters: int):
        self.value = np.full(count, np.inf)
        self.piece = np.zeros(count, dtype=np.intp)
        self.local = np.zeros((count, parameters))

    def offer(self, query: np.ndarray, value: np.ndarray, piece: np.ndarray, local: np.ndarray) -> None:
        if not query.size:
            return
        order = np.lexsort((value, query))
        first = order[np.r_[True, query[order][1:] != query[order][:-1]]]
        q = query[first]
        better = value[first] < self.value[q]
        q, first = q[better], first[better]
        self.value[q] = value[first]
        self.piece[q] = piece[first]
        self.local[q] = local[first].reshape(first.size, self.local.shape[1])


# -- curves -----------------------------------------------------------------------------------------
def _distance_polynomials(h: np.ndarray):
    """Bernstein forms, linear in ``q``, of ``g`` (critical points) and ``N``, ``W`` (``f = N / W``).

    ``h``: ``(K, n + 1, d + 1)`` homogeneous pieces. Returns ``(g0, gq, n0, nq, w2)`` with
    ``g(q) = g0 - gq @ q`` ``(K, Lg)``, ``N(q) = n0 - 2 nq @ q + |q|^2 w2`` ``(K, Ln)``, ``W = w2``.
    """
    n = h.shape[1] - 1
    a = np.moveaxis(h[:, :, :-1], 1, 0)  # (n + 1, K, d)
    w = np.moveaxis(h[:, :, -1], 1, 0)  # (n + 1, K)
    polynomial = bool(np.all(w == 1.0))
    if n == 0:
        point = h[:, :, :-1] / h[:, :, -1:]  # (K, 1, d): a one-point piece
        k, d = point.shape[0], point.shape[2]
        return np.zeros((k, 1)), np.zeros((k, 1, d)), np.sum(point**2, axis=-1), point, np.ones((k, 1))
    da = n * np.diff(a, axis=0)
    if polynomial:
        g0 = bernstein_product(a, da).sum(axis=-1)
        gq = bernstein_product(np.ones((n + 1, 1, 1)), da)
        w2 = np.ones((2 * n + 1, a.shape[1]))
        nq = bernstein_product(np.ones((n + 1, 1, 1)), a)
    else:
        dw = n * np.diff(w, axis=0)
        direction = bernstein_product(da, w[:, :, None]) - bernstein_product(a, dw[:, :, None])  # A' w - A w'
        g0 = bernstein_product(a, direction).sum(axis=-1)
        gq = bernstein_product(w[:, :, None], direction)
        w2 = bernstein_product(w, w)
        nq = bernstein_product(a, w[:, :, None])
    n0 = bernstein_product(a, a).sum(axis=-1)
    return (np.moveaxis(g0, 0, 1), np.moveaxis(gq, 0, 1), np.moveaxis(n0, 0, 1), np.moveaxis(nq, 0, 1),
            np.moveaxis(w2, 0, 1))


def _isolated_roots(rows: np.ndarray) -> np.ndarray:
    """The one root in [0, 1] of each Bernstein row ``(N, L)`` whose ends have opposite signs (safeguarded Newton)."""
    lo = np.zeros(rows.shape[0])
    hi = np.ones(rows.shape[0])
    rising = rows[:, -1] > 0
    s = np.full(rows.shape[0], 0.5)
    derivative = (rows.shape[1] - 1) * np.diff(rows, axis=1)
    active = np.arange(rows.shape[0])
    for _ in range(_ROOT_ITERATIONS):
        if not active.size:
            break
        sa = s[active]
        value = batch_jet(rows[active, :, None], sa, 0)[0][:, 0]
        slope = batch_jet(derivative[active, :, None], sa, 0)[0][:, 0] if derivative.shape[1] else np.zeros_like(sa)
        above = (value > 0) == rising[active]
        hi[active] = np.where(above, sa, hi[active])
        lo[active] = np.where(above, lo[active], sa)
        with np.errstate(divide="ignore", invalid="ignore"):
            candidate = sa - value / slope
        inside = np.isfinite(candidate) & (candidate > lo[active]) & (candidate < hi[active])
        new = np.where(inside, candidate, 0.5 * (lo[active] + hi[active]))
        new = np.where(value == 0, sa, new)
        s[active] = new
        settled = (value == 0) | (np.abs(new - sa) <= 1e-16) | (hi[active] - lo[active] <= 2e-16)
        active = active[~settled]
    return s


def project_to_pieces(pieces, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Global closest point of each query on a list of Bezier pieces.

    ``pieces``: (rational) :class:`BezierCurve` s of one dimension ``d``;
    ``points``: ``(Q, d)`` validated. Returns ``(piece, u, distance)``, each
    ``(Q,)``: the piece index, the parameter in [0, 1] on it and the
    distance ``|P(u) - q|``. Ties between equidistant points go to the first
    piece and the smallest parameter found.
    """
    h = homogeneous_stack(pieces)
    k_count = h.shape[0]
    q_count = points.shape[0]
    g0, gq, n0, nq, w2 = _distance_polynomials(h)
    qq = np.einsum("qd,qd->q", points, points)
    best = _Best(q_count, 1)
    # Items: every (query, piece) pair on the whole piece.
    query = np.repeat(np.arange(q_count), k_count)
    piece = np.tile(np.arange(k_count), q_count)
    lo = np.zeros(query.size)
    hi = np.ones(query.size)
    g_rows = g0[piece] - np.einsum("ild,id->il", gq[piece], points[query])
    n_rows = n0[piece] - 2.0 * np.einsum("ild,id->il", nq[piece], points[query]) + qq[query, None] * w2[piece]
    w_rows = w2[piece]
    roots_query, roots_piece, roots_u = [], [], []
    for depth in range(_MAX_CURVE_DEPTH + 1):
        # End values of each interval are exact squared distances (upper bounds).
        for column, where in ((0, lo), (-1, hi)):
            best.offer(query, np.maximum(n_rows[:, column], 0.0) / w_rows[:, column], piece, where)
        lower = np.maximum(n_rows.min(axis=1), 0.0) / w_rows.max(axis=1)
        alive = lower <= best.value[query] * (1.0 + _PRUNE_MARGIN)
        changes = _sign_changes(g_rows)
        alive &= changes > 0
        # Flat: the squared distance varies by round-off over the interval (|f'| = 2 |g| / |w|^3).
        w_min = w_rows.min(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            variation = 2.0 * (hi - lo) * np.abs(g_rows).max(axis=1) / np.where(w_min > 0, w_min, np.nan) ** 1.5
        flat = alive & (variation <= 1e-15 * np.maximum(best.value[query], np.finfo(float).tiny))
        isolated = alive & ~flat & (changes == 1) & (g_rows[:, 0] * g_rows[:, -1] < 0)
        last = depth == _MAX_CURVE_DEPTH
        settle = flat | (alive & last & ~isolated)
        roots_query.append(query[settle])
        roots_piece.append(piece[settle])
        roots_u.append(0.5 * (lo[settle] + hi[settle]))
        if isolated.any():
            s = _isolated_roots(g_rows[isolated])
            roots_query.append(query[isolated])
            roots_piece.append(piece[isolated])
            roots_u.append(lo[isolated] + (hi[isolated] - lo[isolated]) * s)
        split = alive & ~flat & ~isolated
        if last or not split.any():
            break
        if np.count_nonzero(split) > _MAX_ITEMS_PER_QUERY:
            split &= _keep_best(query, np.where(split, lower, np.inf), _MAX_ITEMS_PER_QUERY)
        query, piece, lo, hi = query[split], piece[split], lo[split], hi[split]
        mid = 0.5 * (lo + hi)
        g_left, g_right = _split_rows(g_rows[split])
        n_left, n_right = _split_rows(n_rows[split])
        w_left, w_right = _split_rows(w_rows[split])
        query = np.concatenate([query, query])
        piece = np.concatenate([piece, piece])
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
        g_rows = np.concatenate([g_left, g_right])
        n_rows = np.concatenate([n_left, n_right])
        w_rows = np.concatenate([w_left, w_right])
    rq = np.concatenate(roots_query)
    if rq.size:
        rp = np.concatenate(roots_piece)
        ru = np.concatenate(roots_u)
        where = projected_jet(h[rp], ru, 0)[0]
        best.offer(rq, np.sum((where - points[rq]) ** 2, axis=-1), rp, ru)
    u = _polish(h[best.piece], points, best.local[:, 0])
    where = projected_jet(h[best.piece], u, 0)[0]
    return best.piece, u, np.linalg.norm(where - points, axis=-1)


#: Half-width of the bracket in which :func:`_polish` minimizes the distance itself.
_POLISH_WIDTH = 1e-3
_GOLDEN = 0.5 * (3.0 - 5.0**0.5)


def _polish(h: np.ndarray, points: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Golden-section search of ``|P(u) - q|^2`` itself around each ``u``, kept only where it gets closer.

    A root of ``g`` is only as accurate as ``g`` is well conditioned: at a
    cusp touched by the query (a triple root) that is round-off^(1/3).
    The distance evaluated directly resolves the point to round-off.
    """
    def value(x):
        return np.sum((projected_jet(h, x, 0)[0] - points) ** 2, axis=-1)

    lo = np.maximum(u - _POLISH_WIDTH, 0.0)
    hi = np.minimum(u + _POLISH_WIDTH, 1.0)
    x1 = lo + _GOLDEN * (hi - lo)
    x2 = hi - _GOLDEN * (hi - lo)
    f1, f2 = value(x1), value(x2)
    for _ in range(45):
        left = f1 <= f2
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        new_x = np.where(left, lo + _GOLDEN * (hi - lo), hi - _GOLDEN * (hi - lo))
        new_f = value(new_x)
        x1, x2, f1, f2 = (
            np.where(left, new_x, x2), np.where(left, x1, new_x), np.where(left, new_f, f2), np.where(left, f1, new_f),
        )
    candidate = np.where(f1 <= f2, x1, x2)
    better = value(candidate) < value(u)
    return np.where(better, candidate, u)


#: Most (query, piece) pairs one subdivision pass starts with (bounds memory; queries go in chunks).
_MAX_PAIRS = 1 << 17


def _chunked(project, pieces, points: np.ndarray):
    """``project(pieces, chunk)`` over chunks of the queries: the concatenated ``(piece, parameters)``."""
    size = max(1, _MAX_PAIRS // len(pieces))
    results = [project(pieces, points[k : k + size])[:2] for k in range(0, points.shape[0], size)]
    return np.concatenate([r[0] for r in results]), np.concatenate([r[1] for r in results])


def bezier_pieces_and_breakpoints(curve: "Curve") -> tuple[list, np.ndarray]:
    """A curve's exact Bezier pieces and its breakpoints ``(len(pieces) + 1,)``: piece ``i`` is the curve on
    ``[breakpoints[i], breakpoints[i + 1]]``, its own parameter mapped affinely onto ``[0, 1]``."""
    pieces = curve.to_bezier()
    cuts = np.asarray(curve.breakpoints(), dtype=np.float64)
    if cuts.size != len(pieces) + 1:
        raise GeometryError(
            f"to_bezier: {type(curve).__name__} gives {len(pieces)} pieces but {cuts.size} breakpoints; "
            "a kind's pieces must map affinely onto the intervals of breakpoints()"
        )
    return pieces, cuts


def project_to_curve(curve: "Curve", points) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Curve.project` for curves with an exact Bezier form (see the module docstring)."""
    query = as_query_points(points, curve.dimension)
    flat = query.reshape(-1, curve.dimension)
    pieces, cuts = bezier_pieces_and_breakpoints(curve)
    if not flat.shape[0]:
        return np.zeros(query.shape[:-1]), np.zeros(query.shape[:-1])
    piece, u = _chunked(project_to_pieces, pieces, flat)
    t = cuts[piece] + u * (cuts[piece + 1] - cuts[piece])
    t = np.clip(t, *curve.domain)
    distance = np.linalg.norm(curve.evaluate(t) - flat, axis=-1)
    return t.reshape(query.shape[:-1]), distance.reshape(query.shape[:-1])


def project_to_native_curve(curve: "Curve", points, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`NativeCurve.project`: chords of ``segment_bound(tolerance)`` uniform segments, then Newton.

    The chord polyline ``L`` lies within ``tolerance`` of the curve in both
    directions (``|C(t) - L(t)| <= h^2 / 8 max|C''|``), so the nearest chord
    point is at most ``d* + tolerance`` away, ``d*`` the true distance. Every
    segment whose chord distance is within ``2 tolerance`` of the nearest one
    (these include the segment holding the true minimizer) starts a
    safeguarded Newton iteration on ``(C - q) . C' = 0`` inside it; the curve
    point is kept only where it improves on the start. Result: a distance at
    most ``d* + 2 tolerance`` (with ``max|C''|`` sampled as in
    :meth:`NativeCurve.segment_bound`), exact to round-off at an interior
    local minimum.
    """
    query = as_query_points(points, curve.dimension)
    flat = query.reshape(-1, curve.dimension)
    if not flat.shape[0]:
        return np.zeros(query.shape[:-1]), np.zeros(query.shape[:-1])
    lo, hi = curve.domain
    segments = curve.segment_bound(tolerance)
    grid = np.linspace(lo, hi, segments + 1)
    vertices = curve.evaluate(grid)
    starts, edges = vertices[:-1], np.diff(vertices, axis=0)
    lengths2 = np.einsum("sd,sd->s", edges, edges)
    chunk = max(1, 4_000_000 // max(segments, 1))
    found_t, found_d = [], []
    for begin in range(0, flat.shape[0], chunk):
        q = flat[begin : begin + chunk]
        rel = q[:, None, :] - starts[None, :, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.clip(np.einsum("qsd,sd->qs", rel, edges) / lengths2, 0.0, 1.0)
        s = np.where(lengths2 > 0, s, 0.0)
        gap = np.linalg.norm(rel - s[..., None] * edges[None], axis=-1)
        nearest = gap.min(axis=1)
        qi, si = np.nonzero(gap <= nearest[:, None] + 2.0 * tolerance)
        a, b = grid[si], grid[si + 1]
        t = a + s[qi, si] * (b - a)
        t = _native_newton(curve, q[qi], t, a, b)
        d = np.linalg.norm(curve.evaluate(t) - q[qi], axis=-1)
        order = np.lexsort((d, qi))
        first = order[np.r_[True, qi[order][1:] != qi[order][:-1]]]
        found_t.append(t[first])
        found_d.append(d[first])
    t = np.concatenate(found_t)
    d = np.concatenate(found_d)
    return t.reshape(query.shape[:-1]), d.reshape(query.shape[:-1])


def _native_newton(curve: "Curve", q: np.ndarray, t: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Safeguarded Newton on ``(C(t) - q) . C'(t) = 0`` in ``[a, b]``, accepting only steps that get closer."""
    best_d = np.sum((curve.evaluate(t) - q) ** 2, axis=-1)
    for _ in range(30):
        r = curve.evaluate(t) - q
        d1 = curve.derivative(t, 1)
        d2 = curve.derivative(t, 2)
        g = np.einsum("nd,nd->n", r, d1)
        slope = np.einsum("nd,nd->n", d1, d1) + np.einsum("nd,nd->n", r, d2)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(slope > 0, g / slope, 0.0)
        candidate = np.clip(t - step, a, b)
        dc = np.sum((curve.evaluate(candidate) - q) ** 2, axis=-1)
        better = dc < best_d
        if not better.any():
            break
        t = np.where(better, candidate, t)
        best_d = np.where(better, dc, best_d)
    return t


# -- surfaces -------------------------------------------------------------------------------------
def patch_stack(patches) -> np.ndarray:
    """Homogeneous nets of patches, elevated to one degree: ``(K, m + 1, n + 1, d + 1)``."""
    arrays = [patch.homogeneous() for patch in patches]
    m = max(a.shape[0] for a in arrays) - 1
    n = max(a.shape[1] for a in arrays) - 1
    lifted = []
    for a in arrays:
        while a.shape[0] - 1 < m:
            a = elevate_degree(a, axis=0)
        while a.shape[1] - 1 < n:
            a = elevate_degree(a, axis=1)
        lifted.append(a)
    return np.stack(lifted)


def patch_jet(nets: np.ndarray, u: np.ndarray, v: np.ndarray, order: int = 2) -> dict[tuple[int, int], np.ndarray]:
    """``S`` and its partial derivatives to total ``order`` (0, 1 or 2) of rational nets at ``(u, v)``.

    ``nets``: ``(N, m + 1, n + 1, d + 1)`` homogeneous; ``u``, ``v``: ``(N,)``.
    Returns ``{(a, b): (N, d)}`` for ``a + b <= order`` (quotient rule on the homogeneous table).
    """
    m, n = nets.shape[1] - 1, nets.shape[2] - 1
    bu = [bernstein_derivative(m, u, a) for a in range(order + 1)]
    bv = [bernstein_derivative(n, v, b) for b in range(order + 1)]
    table = {}
    for a in range(order + 1):
        rows = np.einsum("ni,nijc->njc", bu[a], nets)
        for b in range(order + 1 - a):
            table[a, b] = np.einsum("nj,njc->nc", bv[b], rows)
    w = {key: value[:, -1:] for key, value in table.items()}
    h = {key: value[:, :-1] for key, value in table.items()}
    s = {(0, 0): h[0, 0] / w[0, 0]}
    if order >= 1:
        s[1, 0] = (h[1, 0] - w[1, 0] * s[0, 0]) / w[0, 0]
        s[0, 1] = (h[0, 1] - w[0, 1] * s[0, 0]) / w[0, 0]
    if order >= 2:
        s[2, 0] = (h[2, 0] - 2.0 * w[1, 0] * s[1, 0] - w[2, 0] * s[0, 0]) / w[0, 0]
        s[0, 2] = (h[0, 2] - 2.0 * w[0, 1] * s[0, 1] - w[0, 2] * s[0, 0]) / w[0, 0]
        s[1, 1] = (h[1, 1] - w[1, 0] * s[0, 1] - w[0, 1] * s[1, 0] - w[1, 1] * s[0, 0]) / w[0, 0]
    return s


def _net_boxes(nets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boxes ``(N, d)`` of the projected control points of nets with positive weights."""
    points = nets[..., :-1] / nets[..., -1:]
    flat = points.reshape(points.shape[0], -1, points.shape[-1])
    return flat.min(axis=1), flat.max(axis=1)


def project_to_patches(patches, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest point of each query on a list of Bezier patches.

    ``patches``: :class:`BezierPatch` es of one dimension ``d`` (positive
    weights); ``points``: ``(Q, d)`` validated. Returns ``(patch, uv,
    distance)``: ``(Q,)`` indices, ``(Q, 2)`` parameters in [0, 1]^2 and
    ``(Q,)`` distances. Sub-patches whose control-net box is farther than the
    best corner found so far are discarded (the patch lies in the hull of its
    net), so the sub-patch holding the true minimizer survives to Newton.
    """
    nets0 = patch_stack(patches)
    k_count = nets0.shape[0]
    q_count = points.shape[0]
    best = _Best(q_count, 2)
    query = np.repeat(np.arange(q_count), k_count)
    piece = np.tile(np.arange(k_count), q_count)
    u0 = np.zeros(query.size)
    v0 = np.zeros(query.size)
    size = np.ones(query.size)
    nets = nets0[piece]
    corner_uv = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    for depth in range(_MAX_PATCH_DEPTH + 1):
        corners = nets[:, [0, -1, 0, -1], [0, 0, -1, -1]]  # (N, 4, d + 1)
        corner_points = corners[..., :-1] / corners[..., -1:]
        for c in range(4):
            gap = np.sum((corner_points[:, c] - points[query]) ** 2, axis=-1)
            local = np.stack([u0 + size * corner_uv[c, 0], v0 + size * corner_uv[c, 1]], axis=-1)
            best.offer(query, gap, piece, local)
        box_lo, box_hi = _net_boxes(nets)
        q = points[query]
        lower = np.sum((q - np.clip(q, box_lo, box_hi)) ** 2, axis=-1)
        alive = lower <= best.value[query] * (1.0 + _PRUNE_MARGIN)
        if np.count_nonzero(alive) > _MAX_PATCHES_PER_QUERY:
            alive &= _keep_best(query, np.where(alive, lower, np.inf), _MAX_PATCHES_PER_QUERY)
        query, piece, u0, v0, size, nets = query[alive], piece[alive], u0[alive], v0[alive], size[alive], nets[alive]
        if depth == _MAX_PATCH_DEPTH or not query.size:
            break
        left, right = split_nets(nets, 1, 0.5)
        quads = [split_nets(half, 2, 0.5) for half in (left, right)]
        half = 0.5 * size
        nets = np.concatenate([quads[0][0], quads[0][1], quads[1][0], quads[1][1]])
        u0 = np.concatenate([u0, u0, u0 + half, u0 + half])
        v0 = np.concatenate([v0, v0 + half, v0, v0 + half])
        query = np.tile(query, 4)
        piece = np.tile(piece, 4)
        size = np.tile(half, 4)
    if query.size:
        uv = np.stack([u0 + 0.5 * size, v0 + 0.5 * size], axis=-1)
        uv, gap = _patch_newton(nets0[piece], points[query], uv)
        best.offer(query, gap, piece, uv)
    where = patch_jet(nets0[best.piece], best.local[:, 0], best.local[:, 1])[0, 0]
    return best.piece, best.local, np.linalg.norm(where - points, axis=-1)


def _patch_newton(nets: np.ndarray, q: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Projected Newton on ``|S(u, v) - q|^2`` over [0, 1]^2; returns the parameters and squared distances.

    Coordinates at a bound whose gradient points outwards are held there;
    the Hessian falls back to Gauss-Newton ``J^T J`` where it is not positive
    definite; a step is taken only if it decreases the distance (halving up
    to 12 times), so the result is never worse than the start. An entry
    stops once its step no longer decreases the distance or moves it by
    more than 1e-15.
    """
    uv = uv.copy()
    value = np.sum((patch_jet(nets, uv[:, 0], uv[:, 1], 0)[0, 0] - q) ** 2, axis=-1)
    active = np.arange(uv.shape[0])
    for _ in range(_SURFACE_ITERATIONS):
        if not active.size:
            break
        x, target, net = uv[active], q[active], nets[active]
        jet = patch_jet(net, x[:, 0], x[:, 1], 2)
        r = jet[0, 0] - target
        su, sv = jet[1, 0], jet[0, 1]
        grad = np.stack([np.einsum("nd,nd->n", r, su), np.einsum("nd,nd->n", r, sv)], axis=-1)
        guu = np.einsum("nd,nd->n", su, su)
        guv = np.einsum("nd,nd->n", su, sv)
        gvv = np.einsum("nd,nd->n", sv, sv)
        huu = guu + np.einsum("nd,nd->n", r, jet[2, 0])
        huv = guv + np.einsum("nd,nd->n", r, jet[1, 1])
        hvv = gvv + np.einsum("nd,nd->n", r, jet[0, 2])
        definite = (huu > 0) & (huu * hvv - huv**2 > 0)
        huu, huv, hvv = np.where(definite, huu, guu), np.where(definite, huv, guv), np.where(definite, hvv, gvv)
        scale = np.maximum(huu + hvv, np.finfo(float).tiny)
        huu, hvv = huu + 1e-14 * scale, hvv + 1e-14 * scale
        held = ((x <= 0.0) & (grad > 0)) | ((x >= 1.0) & (grad < 0))
        step = np.zeros_like(x)
        both = ~held[:, 0] & ~held[:, 1]
        only_u = ~held[:, 0] & held[:, 1]
        only_v = held[:, 0] & ~held[:, 1]
        det = huu * hvv - huv**2
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            step[both, 0] = (hvv * grad[:, 0] - huv * grad[:, 1])[both] / det[both]
            step[both, 1] = (huu * grad[:, 1] - huv * grad[:, 0])[both] / det[both]
            step[only_u, 0] = grad[only_u, 0] / huu[only_u]
            step[only_v, 1] = grad[only_v, 1] / hvv[only_v]
        step = np.where(np.isfinite(step), step, 0.0)
        factor = np.ones(active.size)
        pending = np.any(step != 0, axis=1)
        improved = np.zeros(active.size, dtype=bool)
        for _ in range(_LINE_SEARCH_HALVINGS):
            if not pending.any():
                break
            index = np.flatnonzero(pending)
            trial = np.clip(x[index] - factor[index, None] * step[index], 0.0, 1.0)
            point = patch_jet(net[index], trial[:, 0], trial[:, 1], 0)[0, 0]
            trial_value = np.sum((point - target[index]) ** 2, axis=-1)
            ok = trial_value < value[active[index]]
            moved = np.any(np.abs(trial[ok] - x[index[ok]]) > 1e-15, axis=1)
            uv[active[index[ok]]] = trial[ok]
            value[active[index[ok]]] = trial_value[ok]
            improved[index[ok][moved]] = True
            pending[index[ok]] = False
            factor[pending] *= 0.5
        active = active[improved]
    return uv, value


def project_to_surface(surface: "Surface", points) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Surface.project`: :func:`project_to_patches` on ``to_bezier()``, mapped by ``breakpoints()``."""
    query = as_query_points(points, surface.dimension)
    flat = query.reshape(-1, surface.dimension)
    if not flat.shape[0]:
        return np.zeros(query.shape[:-1] + (2,)), np.zeros(query.shape[:-1])
    patches = surface.to_bezier()
    bu, bv = (np.asarray(b, dtype=np.float64) for b in surface.breakpoints())
    if (bu.size - 1) * (bv.size - 1) != len(patches):
        raise GeometryError(
            f"to_bezier: {type(surface).__name__} gives {len(patches)} patches for a "
            f"{bu.size - 1} x {bv.size - 1} breakpoint grid; they must match row-major"
        )
    patch, uv = _chunked(project_to_patches, patches, flat)
    i, j = np.divmod(patch, bv.size - 1)
    u = bu[i] + uv[:, 0] * (bu[i + 1] - bu[i])
    v = bv[j] + uv[:, 1] * (bv[j + 1] - bv[j])
    (ulo, uhi), (vlo, vhi) = surface.domain
    u, v = np.clip(u, ulo, uhi), np.clip(v, vlo, vhi)
    distance = np.linalg.norm(surface.evaluate(u, v) - flat, axis=-1)
    parameters = np.stack([u, v], axis=-1)
    return parameters.reshape(query.shape[:-1] + (2,)), distance.reshape(query.shape[:-1])
