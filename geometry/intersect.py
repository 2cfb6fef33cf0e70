"""Intersections of 2D curves in Bezier form: curve-curve and a curve with itself.

Subdivision with interval bounds: every pair of (rational) Bezier pieces
whose control-point boxes overlap (a piece with weights of one sign lies in
the hull of its control points) is split in halves, both at once, and pairs
whose boxes are apart are discarded, so no intersection is lost. A pair
stops when both halves are flat (every control point within the tolerance
of the chord); the closest points of the two chords then start a damped
Gauss-Newton (Levenberg-Marquardt) iteration on ``A(s) - B(t) = 0`` on the
whole pieces, quadratic at a transversal crossing and still convergent at a
tangential one, where the Jacobian is singular. Candidates are accepted
within the tolerance and merged when they meet the same point.

Overlaps (the two curves coincide on a stretch) would keep every pair
alive; once a pair of pieces has more than a few live sub-pairs, it is
checked for one: from the piece ends that lie on the other piece
and confirmed by ``m n + 1`` interior samples (two distinct curves of
degrees ``m`` and ``n`` meet at most ``m n`` times, Bezout), then reported
as parameter ranges, and pairs inside them are not subdivided.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .bernstein import split_polygons
from .closest import bezier_pieces_and_breakpoints, homogeneous_stack, project_to_pieces, projected_jet
from .validation import GeometryError, positive_scalar

if TYPE_CHECKING:  # pragma: no cover
    from .curve import Curve

#: Deepest subdivision of a pair of pieces.
_MAX_DEPTH = 60
#: Default tolerance relative to the size of the curves' control-point box.
_RELATIVE_TOLERANCE = 1e-10
#: Live sub-pairs of one pair of pieces past which it is checked for an overlap.
_CROWDED = 16
#: Subdivision depth of a piece when cutting it into pieces whose tangent turns less than 180 degrees.
_MONOTONE_DEPTH = 12


@dataclass(frozen=True)
class CurveIntersections:
    """Intersections of two 2D curves (or of a curve with itself).

    ``parameters``: ``(K, 2)``, the parameter on the first curve (``curve``)
    and on the second (``other``); for a self-intersection the two
    parameters, smaller first. Sorted by the first. ``points``: ``(K, 2)``, the points on the first
    curve. ``tangential``: ``(K,)`` bool, True where the tangents are
    parallel (to about ``sqrt(tolerance / size)``). ``overlaps``: ``(M, 2, 2)``,
    stretches where the curves coincide, ``[[s0, s1], [t0, t1]]`` (first
    curve from ``s0`` to ``s1``, second from ``t0`` to ``t1``, which may run
    backwards); their points are not repeated in ``parameters``.
    """

    parameters: np.ndarray
    points: np.ndarray
    tangential: np.ndarray
    overlaps: np.ndarray

    def __len__(self) -> int:
        return self.parameters.shape[0]


@dataclass
class _Pieces:
    """Homogeneous 2D pieces ``(K, n + 1, 3)`` and the curve-parameter range ``(K, 2)`` each maps onto."""

    coefficients: np.ndarray
    ranges: np.ndarray

    def parameter(self, index: np.ndarray, local: np.ndarray) -> np.ndarray:
        start, end = self.ranges[index, 0], self.ranges[index, 1]
        return start + local * (end - start)


def _check_curve(curve, name: str) -> None:
    from .curve import Curve

    if not isinstance(curve, Curve):
        raise GeometryError(f"{name}: expected a Curve, got {type(curve).__name__}")
    if curve.dimension != 2:
        raise GeometryError(f"{name}: intersections are for 2D curves, this one has dimension {curve.dimension}")
    if not curve.has_bezier_form:
        raise GeometryError(
            f"{name}: {curve!r} has no exact Bezier form to subdivide; intersect a Bezier-form curve "
            "(for example a BSplineCurve fitted to it)"
        )


def _curve_pieces(curve: "Curve") -> _Pieces:
    pieces, cuts = bezier_pieces_and_breakpoints(curve)
    return _Pieces(homogeneous_stack(pieces), np.stack([cuts[:-1], cuts[1:]], axis=-1))


def _boxes(coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boxes ``(N, 2)`` of projected control points; unbounded where the weights change sign."""
    w = coefficients[..., -1]
    same = np.all(w > 0, axis=1) | np.all(w < 0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        points = coefficients[..., :-1] / w[..., None]
    lo = np.where(same[:, None], points.min(axis=1), -np.inf)
    hi = np.where(same[:, None], points.max(axis=1), np.inf)
    return lo, hi


def _flat(coefficients: np.ndarray, tolerance: float) -> np.ndarray:
    """``(N,)``: every projected control point within ``tolerance`` of the chord line (weights of one sign)."""
    w = coefficients[..., -1]
    same = np.all(w > 0, axis=1) | np.all(w < 0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        points = coefficients[..., :-1] / w[..., None]
    start, end = points[:, :1], points[:, -1:]
    chord = end - start
    length = np.linalg.norm(chord, axis=-1)
    rel = points - start
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.abs(rel[..., 0] * chord[..., 1] - rel[..., 1] * chord[..., 0]) / length
    off = np.where(length > 0, off, np.linalg.norm(rel, axis=-1))
    return same & np.all(np.nan_to_num(off, nan=np.inf) <= tolerance, axis=1)


def _chord_closest(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameters ``(s, t)`` in [0, 1] of the closest points of segments ``a (N, 2, 2)`` and ``b (N, 2, 2)``."""
    d1 = a[:, 1] - a[:, 0]
    d2 = b[:, 1] - b[:, 0]
    r = a[:, 0] - b[:, 0]
    aa = np.einsum("nd,nd->n", d1, d1)
    ee = np.einsum("nd,nd->n", d2, d2)
    f = np.einsum("nd,nd->n", d2, r)
    c = np.einsum("nd,nd->n", d1, r)
    bb = np.einsum("nd,nd->n", d1, d2)
    denom = aa * ee - bb * bb
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-300, np.clip((bb * f - c * ee) / denom, 0.0, 1.0), 0.5)
        t = np.where(ee > 0, (bb * s + f) / ee, 0.0)
        t = np.clip(t, 0.0, 1.0)
        s = np.where(aa > 0, np.clip((bb * t - c) / aa, 0.0, 1.0), 0.0)
    return s, t


def _refine(ha: np.ndarray, hb: np.ndarray, s: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Damped Gauss-Newton on ``A(s) - B(t) = 0`` in [0, 1]^2; returns ``(s, t, |A(s) - B(t)|)``."""
    a = projected_jet(ha, s, 1)
    b = projected_jet(hb, t, 1)
    residual = np.linalg.norm(a[0] - b[0], axis=-1)
    active = np.arange(s.size)
    for _ in range(60):
        if not active.size:
            break
        f = a[0][active] - b[0][active]
        ja, jb = a[1][active], -b[1][active]
        m11 = np.einsum("nd,nd->n", ja, ja)
        m12 = np.einsum("nd,nd->n", ja, jb)
        m22 = np.einsum("nd,nd->n", jb, jb)
        g1 = np.einsum("nd,nd->n", ja, f)
        g2 = np.einsum("nd,nd->n", jb, f)
        damping = 1e-12 * (m11 + m22) + np.finfo(float).tiny
        m11, m22 = m11 + damping, m22 + damping
        det = m11 * m22 - m12 * m12
        with np.errstate(divide="ignore", invalid="ignore"):
            ds = np.where(det > 0, (m22 * g1 - m12 * g2) / det, 0.0)
            dt = np.where(det > 0, (m11 * g2 - m12 * g1) / det, 0.0)
        new_s = np.clip(s[active] - ds, 0.0, 1.0)
        new_t = np.clip(t[active] - dt, 0.0, 1.0)
        na = projected_jet(ha[active], new_s, 1)
        nb = projected_jet(hb[active], new_t, 1)
        new_residual = np.linalg.norm(na[0] - nb[0], axis=-1)
        better = new_residual < residual[active]
        index = active[better]
        s[index], t[index], residual[index] = new_s[better], new_t[better], new_residual[better]
        for k in range(2):
            a[k][index] = na[k][better]
            b[k][index] = nb[k][better]
        progress = better & (new_residual > 0) & (np.abs(ds) + np.abs(dt) > 1e-17)
        active = active[progress]
    return s, t, residual


def _refine_tangential(ha: np.ndarray, hb: np.ndarray, s: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Newton on the tangency system ``(A - B) . B' = 0``, ``A' x B' = 0`` (regular where the curvatures differ).

    Where the curves touch, ``A(s) - B(t) = 0`` has a singular Jacobian and
    Gauss-Newton only reaches about the square root of round-off; this system
    pins the touching point to round-off. Steps stay in [0, 1]^2.
    """
    s, t = s.copy(), t.copy()
    for _ in range(30):
        a = projected_jet(ha, s, 2)
        b = projected_jet(hb, t, 2)
        r = a[0] - b[0]
        f1 = np.einsum("nd,nd->n", r, b[1])
        f2 = a[1][:, 0] * b[1][:, 1] - a[1][:, 1] * b[1][:, 0]
        j11 = np.einsum("nd,nd->n", a[1], b[1])
        j12 = np.einsum("nd,nd->n", r, b[2]) - np.einsum("nd,nd->n", b[1], b[1])
        j21 = a[2][:, 0] * b[1][:, 1] - a[2][:, 1] * b[1][:, 0]
        j22 = a[1][:, 0] * b[2][:, 1] - a[1][:, 1] * b[2][:, 0]
        det = j11 * j22 - j12 * j21
        with np.errstate(divide="ignore", invalid="ignore"):
            ds = np.where(det != 0, (j22 * f1 - j12 * f2) / det, 0.0)
            dt = np.where(det != 0, (j11 * f2 - j21 * f1) / det, 0.0)
        ds, dt = np.nan_to_num(ds), np.nan_to_num(dt)
        s, t = np.clip(s - ds, 0.0, 1.0), np.clip(t - dt, 0.0, 1.0)
        if np.all(np.abs(ds) + np.abs(dt) <= 1e-16):
            break
    return s, t


def _overlaps(pa: _Pieces, pb: _Pieces, pairs: np.ndarray, tolerance: float) -> list[tuple]:
    """Stretches where piece ``i`` of ``pa`` and piece ``j`` of ``pb`` coincide: ``(i, j, s0, s1, t0, t1)`` (local)."""
    found = []
    for i, j in pairs:
        ca, cb = pa.coefficients[i], pb.coefficients[j]
        ends_a = np.stack([ca[0, :-1] / ca[0, -1], ca[-1, :-1] / ca[-1, -1]])
        ends_b = np.stack([cb[0, :-1] / cb[0, -1], cb[-1, :-1] / cb[-1, -1]])
        piece_a, piece_b = _piece(ca), _piece(cb)
        _, u_b, d_b = project_to_pieces([piece_b], ends_a)
        _, u_a, d_a = project_to_pieces([piece_a], ends_b)
        hits = [(float(e), float(u_b[k])) for k, e in enumerate((0.0, 1.0)) if d_b[k] <= tolerance]
        hits += [(float(u_a[k]), float(e)) for k, e in enumerate((0.0, 1.0)) if d_a[k] <= tolerance]
        if len(hits) < 2:
            continue
        hits.sort()
        (s0, t0), (s1, t1) = hits[0], hits[-1]
        if s1 - s0 <= 1e-9:
            continue
        samples = (ca.shape[0] - 1) * (cb.shape[0] - 1) + 1
        s = np.linspace(s0, s1, samples + 2)[1:-1]
        inside = projected_jet(np.broadcast_to(ca, (s.size,) + ca.shape).copy(), s, 0)[0]
        _, _, gap = project_to_pieces([piece_b], inside)
        if np.all(gap <= tolerance):
            found.append((int(i), int(j), s0, s1, t0, t1))
    return found


def _inside_overlaps(overlap_list, ia, ib, s0, s1, t0, t1) -> np.ndarray:
    """``(N,)``: the sub-pair lies inside a found overlap of its pair of pieces."""
    inside = np.zeros(ia.size, dtype=bool)
    for i, j, os0, os1, ot0, ot1 in overlap_list:
        tlo, thi = min(ot0, ot1), max(ot0, ot1)
        here = (ia == i) & (ib == j) & (s0 >= os0 - 1e-12) & (s1 <= os1 + 1e-12)
        inside |= here & (t0 >= tlo - 1e-12) & (t1 <= thi + 1e-12)
    return inside


def _chords(coefficients: np.ndarray) -> np.ndarray:
    """End points ``(N, 2, 2)`` of homogeneous pieces ``(N, n + 1, 3)``."""
    return np.stack([coefficients[:, 0, :-1] / coefficients[:, 0, -1:],
                     coefficients[:, -1, :-1] / coefficients[:, -1, -1:]], axis=1)


def _piece(coefficients: np.ndarray):
    """The :class:`BezierCurve` of homogeneous coefficients ``(n + 1, 3)``."""
    from .bezier import BezierCurve

    return BezierCurve.from_homogeneous(coefficients)


def _intersect(pa: _Pieces, pb: _Pieces, pairs: np.ndarray, tolerance: float, self_pairs: bool):
    """Points and overlaps of the piece pairs ``pairs (P, 2)``; see the module docstring."""
    overlap_list: list = []
    checked: set[tuple[int, int]] = set()
    ia, ib = pairs[:, 0].copy(), pairs[:, 1].copy()
    s0, s1 = np.zeros(ia.size), np.ones(ia.size)
    t0, t1 = np.zeros(ia.size), np.ones(ia.size)
    ca, cb = pa.coefficients[ia], pb.coefficients[ib]
    starts_i, starts_j, starts_s, starts_t = [], [], [], []
    for depth in range(_MAX_DEPTH + 1):
        lo_a, hi_a = _boxes(ca)
        lo_b, hi_b = _boxes(cb)
        keep = np.all((lo_a <= hi_b + tolerance) & (lo_b <= hi_a + tolerance), axis=1)
        # A pair of pieces whose sub-pairs multiply is checked for an overlap (transversal pairs keep a few).
        keys, counts = np.unique(np.stack([ia[keep], ib[keep]], axis=-1), axis=0, return_counts=True)
        crowded = [(int(i), int(j)) for (i, j), n in zip(keys.reshape(-1, 2), counts) if n > _CROWDED]
        crowded = [key for key in crowded if key not in checked]
        if crowded:
            checked.update(crowded)
            overlap_list += _overlaps(pa, pb, np.array(crowded), tolerance)
        keep &= ~_inside_overlaps(overlap_list, ia, ib, s0, s1, t0, t1)
        ia, ib, s0, s1, t0, t1, ca, cb = (x[keep] for x in (ia, ib, s0, s1, t0, t1, ca, cb))
        if not ia.size:
            break
        done = (_flat(ca, tolerance) & _flat(cb, tolerance)) | (depth == _MAX_DEPTH)
        # Flat halves with parallel chords may be one stretch of both curves (collinear segments).
        fresh = {(int(i), int(j)) for i, j in zip(ia[done], ib[done])} - checked
        if fresh:
            chord_a, chord_b = _chords(ca[done]), _chords(cb[done])
            da, db = chord_a[:, 1] - chord_a[:, 0], chord_b[:, 1] - chord_b[:, 0]
            sine = np.abs(da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0])
            parallel = sine <= 1e-9 * np.linalg.norm(da, axis=1) * np.linalg.norm(db, axis=1)
            fresh &= {(int(i), int(j)) for i, j in zip(ia[done][parallel], ib[done][parallel])}
        if fresh:
            checked.update(fresh)
            added = _overlaps(pa, pb, np.array(sorted(fresh)), tolerance)
            if added:
                overlap_list += added
                outside = ~_inside_overlaps(added, ia, ib, s0, s1, t0, t1)
                ia, ib, s0, s1, t0, t1, ca, cb, done = (
                    x[outside] for x in (ia, ib, s0, s1, t0, t1, ca, cb, done)
                )
        if done.any():
            chord_a, chord_b = _chords(ca[done]), _chords(cb[done])
            ls, lt = _chord_closest(chord_a, chord_b)
            starts_i.append(ia[done])
            starts_j.append(ib[done])
            starts_s.append(s0[done] + ls * (s1[done] - s0[done]))
            starts_t.append(t0[done] + lt * (t1[done] - t0[done]))
        more = ~done
        if not more.any():
            break
        ia, ib, s0, s1, t0, t1, ca, cb = (x[more] for x in (ia, ib, s0, s1, t0, t1, ca, cb))
        al, ar = split_polygons(ca, 0.5)
        bl, br = split_polygons(cb, 0.5)
        sm, tm = 0.5 * (s0 + s1), 0.5 * (t0 + t1)
        ca = np.concatenate([al, al, ar, ar])
        cb = np.concatenate([bl, br, bl, br])
        s0, s1 = np.concatenate([s0, s0, sm, sm]), np.concatenate([sm, sm, s1, s1])
        t0, t1 = np.concatenate([t0, tm, t0, tm]), np.concatenate([tm, t1, tm, t1])
        ia, ib = np.tile(ia, 4), np.tile(ib, 4)
    return _collect(pa, pb, starts_i, starts_j, starts_s, starts_t, overlap_list, tolerance, self_pairs)


def _collect(pa, pb, starts_i, starts_j, starts_s, starts_t, overlap_list, tolerance, self_pairs):
    """Refine the starts, keep those within ``tolerance``, merge duplicates, drop overlap points."""
    empty = np.zeros((0, 2))
    overlaps = _merge_overlaps(pa, pb, overlap_list)
    if not starts_i:
        return CurveIntersections(empty, empty, np.zeros(0, dtype=bool), overlaps)
    ia, ib = np.concatenate(starts_i), np.concatenate(starts_j)
    s, t = np.concatenate(starts_s), np.concatenate(starts_t)
    s, t, residual = _refine(pa.coefficients[ia], pb.coefficients[ib], s, t)
    ok = residual <= tolerance
    ia, ib, s, t, residual = ia[ok], ib[ok], s[ok], t[ok], residual[ok]
    # Where the tangents are nearly parallel, the tangency system pins the point if it keeps the curves together.
    ha, hb = pa.coefficients[ia], pb.coefficients[ib]
    a1, b1 = projected_jet(ha, s, 1)[1], projected_jet(hb, t, 1)[1]
    sine = np.abs(a1[:, 0] * b1[:, 1] - a1[:, 1] * b1[:, 0]) / np.maximum(
        np.linalg.norm(a1, axis=-1) * np.linalg.norm(b1, axis=-1), np.finfo(float).tiny
    )
    near = np.flatnonzero(sine < 1e-3)
    if near.size:
        ns, nt = _refine_tangential(ha[near], hb[near], s[near], t[near])
        gap = np.linalg.norm(projected_jet(ha[near], ns, 0)[0] - projected_jet(hb[near], nt, 0)[0], axis=-1)
        better = gap <= np.maximum(residual[near], tolerance)
        s[near[better]], t[near[better]] = ns[better], nt[better]
    ts, tt = pa.parameter(ia, s), pb.parameter(ib, t)
    da = projected_jet(pa.coefficients[ia], s, 1)
    db = projected_jet(pb.coefficients[ib], t, 1)
    point = da[0]
    cross = da[1][:, 0] * db[1][:, 1] - da[1][:, 1] * db[1][:, 0]
    norms = np.linalg.norm(da[1], axis=-1) * np.linalg.norm(db[1], axis=-1)
    size = max(_extent(pa), _extent(pb), np.finfo(float).tiny)
    angle = 10.0 * np.sqrt(tolerance / size)
    with np.errstate(divide="ignore", invalid="ignore"):
        tangential = ~(np.abs(cross) > angle * norms)
        # Speeds in each curve's own parameter: how far a parameter error moves the point.
        speed_a = np.linalg.norm(da[1], axis=-1) / np.abs(pa.ranges[ia, 1] - pa.ranges[ia, 0])
        speed_b = np.linalg.norm(db[1], axis=-1) / np.abs(pb.ranges[ib, 1] - pb.ranges[ib, 0])
    if self_pairs:
        swap = ts > tt
        ts, tt = np.where(swap, tt, ts), np.where(swap, ts, tt)
        speed_a, speed_b = np.where(swap, speed_b, speed_a), np.where(swap, speed_a, speed_b)
        width = max(float(pa.ranges[-1, 1] - pa.ranges[0, 0]), np.finfo(float).tiny)
        distinct = tt - ts > 1e-9 * width
        ends = (ts <= pa.ranges[0, 0] + 1e-12 * width) & (tt >= pa.ranges[-1, 1] - 1e-12 * width)
        keep = distinct & ~ends
        ts, tt, point, tangential = ts[keep], tt[keep], point[keep], tangential[keep]
        speed_a, speed_b = speed_a[keep], speed_b[keep]
    # Drop the points that lie on an overlap.
    keep = np.ones(ts.size, dtype=bool)
    width_a = max(float(pa.ranges[-1, 1] - pa.ranges[0, 0]), np.finfo(float).tiny)
    for (a0, a1), (b0, b1) in overlaps:
        keep &= ~((ts >= min(a0, a1) - 1e-9 * width_a) & (ts <= max(a0, a1) + 1e-9 * width_a))
    ts, tt, point, tangential = ts[keep], tt[keep], point[keep], tangential[keep]
    speed_a, speed_b = speed_a[keep], speed_b[keep]
    # Merge candidates that reach the same point at nearby parameters on both curves (a joint of two
    # pieces, neighbouring sub-pairs); the same point at distant parameters is a separate intersection.
    radius = np.where(tangential, np.sqrt(tolerance * size), 100.0 * tolerance)
    period_a, period_b = _period(pa, tolerance), _period(pb, tolerance)
    taken = np.zeros(ts.size, dtype=bool)
    chosen = []
    for k in np.argsort(ts, kind="stable"):
        if taken[k]:
            continue
        r = np.maximum(radius, radius[k])
        close = ~taken & (np.linalg.norm(point - point[k], axis=-1) <= r)
        with np.errstate(invalid="ignore"):
            close &= ~(_gap(ts, ts[k], period_a) * np.minimum(speed_a, speed_a[k]) > 10.0 * r)
            close &= ~(_gap(tt, tt[k], period_b) * np.minimum(speed_b, speed_b[k]) > 10.0 * r)
        close[k] = True
        group = np.flatnonzero(close)
        taken[group] = True
        chosen.append(k)
    chosen = np.array(chosen, dtype=np.intp)
    chosen = chosen[np.lexsort((tt[chosen], ts[chosen]))]
    return CurveIntersections(
        np.stack([ts[chosen], tt[chosen]], axis=-1).reshape(-1, 2), point[chosen].reshape(-1, 2),
        tangential[chosen], overlaps,
    )


def _period(pieces: _Pieces, tolerance: float) -> float:
    """The parameter width of a closed curve (its ends meet within ``tolerance``), else ``inf``."""
    c = pieces.coefficients
    start, end = c[0, 0, :-1] / c[0, 0, -1], c[-1, -1, :-1] / c[-1, -1, -1]
    closed = np.linalg.norm(start - end) <= tolerance and pieces.ranges[0, 0] < pieces.ranges[-1, 1]
    return float(pieces.ranges[-1, 1] - pieces.ranges[0, 0]) if closed else np.inf


def _gap(values: np.ndarray, value: float, period: float) -> np.ndarray:
    """Parameter distances, measured around the closed curve when ``period`` is finite."""
    gap = np.abs(values - value)
    return np.minimum(gap, period - gap) if np.isfinite(period) else gap


def _extent(pieces: _Pieces) -> float:
    w = pieces.coefficients[..., -1:]
    points = (pieces.coefficients[..., :-1] / w).reshape(-1, 2)
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def _merge_overlaps(pa: _Pieces, pb: _Pieces, overlap_list) -> np.ndarray:
    """Overlap stretches in curve parameters ``(M, 2, 2)``, joined across piece boundaries."""
    spans = []
    for i, j, s0, s1, t0, t1 in overlap_list:
        a = pa.parameter(np.array([i, i]), np.array([s0, s1]))
        b = pb.parameter(np.array([j, j]), np.array([t0, t1]))
        spans.append([[a[0], a[1]], [b[0], b[1]]])
    spans.sort(key=lambda span: span[0][0])
    merged: list[list[list[float]]] = []
    for span in spans:
        if merged:
            last = merged[-1]
            if abs(span[0][0] - last[0][1]) <= 1e-9 and abs(span[1][0] - last[1][1]) <= 1e-9:
                last[0][1], last[1][1] = span[0][1], span[1][1]
                continue
        merged.append(span)
    return np.array(merged, dtype=np.float64).reshape(-1, 2, 2)


def _tolerance(tolerance, *pieces: _Pieces) -> float:
    if tolerance is not None:
        return positive_scalar(tolerance, "tolerance")
    size = max(_extent(p) for p in pieces)
    return _RELATIVE_TOLERANCE * size if size > 0 else _RELATIVE_TOLERANCE


def _candidate_pairs(pa: _Pieces, pb: _Pieces, tolerance: float) -> np.ndarray:
    lo_a, hi_a = _boxes(pa.coefficients)
    lo_b, hi_b = _boxes(pb.coefficients)
    touch = np.all((lo_a[:, None] <= hi_b[None] + tolerance) & (lo_b[None] <= hi_a[:, None] + tolerance), axis=-1)
    return np.argwhere(touch)


def intersect_curves(curve: "Curve", other: "Curve", tolerance: float | None = None) -> CurveIntersections:
    """Every intersection of two 2D curves in Bezier form (see the module docstring).

    ``tolerance`` (object units, default ``1e-10`` times the size of the
    curves' control-point box): points where the curves come within it are
    intersections, and it is the flatness at which subdivision stops.
    Returns a :class:`CurveIntersections` with parameters in each curve's
    own domain.
    """
    _check_curve(curve, "curve")
    _check_curve(other, "other")
    pa, pb = _curve_pieces(curve), _curve_pieces(other)
    tolerance = _tolerance(tolerance, pa, pb)
    return _intersect(pa, pb, _candidate_pairs(pa, pb, tolerance), tolerance, self_pairs=False)


def _turning_pieces(pieces: _Pieces) -> _Pieces:
    """Cut pieces until each one's tangent stays in an open half-plane (so it cannot cross itself)."""
    coefficients, ranges = pieces.coefficients, pieces.ranges
    out_c, out_r = [], []
    for _ in range(_MONOTONE_DEPTH):
        good = _half_plane_hodograph(coefficients)
        out_c.append(coefficients[good])
        out_r.append(ranges[good])
        if good.all():
            coefficients, ranges = coefficients[:0], ranges[:0]
            break
        rest = coefficients[~good]
        r = ranges[~good]
        left, right = split_polygons(rest, 0.5)
        mid = 0.5 * (r[:, 0] + r[:, 1])
        coefficients = np.concatenate([left, right])
        ranges = np.concatenate([np.stack([r[:, 0], mid], -1), np.stack([mid, r[:, 1]], -1)])
    out_c.append(coefficients)
    out_r.append(ranges)
    c, r = np.concatenate(out_c), np.concatenate(out_r)
    order = np.argsort(r[:, 0])
    return _Pieces(c[order], r[order])


def _half_plane_hodograph(coefficients: np.ndarray) -> np.ndarray:
    """``(N,)``: the Bernstein coefficients of ``A' w - A w'`` (the tangent direction) lie in an open half-plane."""
    a, w = coefficients[..., :-1], coefficients[..., -1:]
    n = coefficients.shape[1] - 1
    if n == 0:
        return np.ones(coefficients.shape[0], dtype=bool)
    da, dw = n * np.diff(a, axis=1), n * np.diff(w, axis=1)
    # Tangent directions on the control polygon level: pairs (A'_i w_j - A_j w'_i) span the hull of the
    # coefficient vectors of the product; it suffices that every such vector is in one open half-plane.
    vectors = (da[:, :, None, :] * w[:, None, :, :] - a[:, None, :, :] * dw[:, :, None, :]).reshape(
        coefficients.shape[0], -1, 2
    )
    angles = np.sort(np.arctan2(vectors[..., 1], vectors[..., 0]), axis=1)
    gaps = np.diff(np.concatenate([angles, angles[:, :1] + 2 * np.pi], axis=1), axis=1)
    nonzero = np.all(np.linalg.norm(vectors, axis=-1) > 0, axis=1)
    return nonzero & (gaps.max(axis=1) > np.pi + 1e-12)


def self_intersections(curve: "Curve", tolerance: float | None = None) -> CurveIntersections:
    """Where a 2D curve in Bezier form crosses or touches itself.

    Each piece is cut until its tangent turns by less than 180 degrees (a
    piece whose tangent stays in an open half-plane is monotone along a
    direction and cannot cross itself); every pair of such sub-pieces is
    intersected as in :func:`intersect_curves`. A point reached at the same
    parameter from two neighbouring sub-pieces, and the start and end of a
    closed curve, are not crossings. ``parameters[k]`` is ``(t0, t1)``,
    ``t0 < t1``, with ``C(t0) = C(t1)``.
    """
    _check_curve(curve, "curve")
    pieces = _turning_pieces(_curve_pieces(curve))
    tolerance = _tolerance(tolerance, pieces)
    pairs = _candidate_pairs(pieces, pieces, tolerance)
    pairs = pairs[pairs[:, 0] < pairs[:, 1]]
    return _intersect(pieces, pieces, pairs, tolerance, self_pairs=True)
