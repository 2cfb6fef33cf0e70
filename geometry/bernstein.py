"""Bernstein basis and de Casteljau's algorithm: the kernel of every Bezier model.

``b_i^n(t) = C(n, i) t^i (1 - t)^(n - i)``, ``i = 0..n``, ``t`` in [0, 1].
A Bezier curve is ``P(t) = sum_i b_i^n(t) P_i``; de Casteljau evaluates the
same sum by repeated linear interpolation ("interpolate the interpolation"),
``P_i^(r) = (1 - t) P_i^(r-1) + t P_(i+1)^(r-1)``, which uses only convex
combinations and is the numerically stable choice.

Scalar Bernstein polynomials ``f(t) = sum_i c_i b_i^n(t)`` also get a small
toolkit built on two facts: ``f`` lies between ``min c_i`` and ``max c_i`` on
[0, 1] (convex hull), and de Casteljau subdivision at ``1/2`` gives the
coefficients on each half, which converge to the values of ``f`` as the
interval shrinks. Bisecting until the hull excludes zero isolates the real
roots (:func:`bernstein_roots`) and bounds ``|f|`` from below
(:func:`bernstein_min_abs`), with no conversion to the unstable power basis.
"""

from __future__ import annotations

from math import comb

import numpy as np

from .validation import GeometryError, as_float_array, as_int, as_parameter, as_scalar, require_finite

#: Floats of de Casteljau work space per block (~1 MiB, so a block stays in cache; docs/benchmarks.md
#: compares blocked and whole-array evaluation).
_BLOCK_FLOATS = 1 << 17
#: Highest degree of the direct Bernstein formula: C(n, i) overflows float64 past n = 1029.
MAX_BERNSTEIN_DEGREE = 1000
#: Bisection depth of the root isolation: intervals of width 2^-52 (float64 resolution of t).
_ROOT_DEPTH = 52


def binomials(n: int) -> np.ndarray:
    """Row ``n`` of Pascal's triangle as float64, shape ``(n + 1,)``."""
    return np.array([comb(n, i) for i in range(n + 1)], dtype=np.float64)


def bernstein(n: int, t) -> np.ndarray:
    """Bernstein basis of degree ``n`` at ``t``: shape ``S + (n + 1,)``.

    Direct formula ``C(n, i) t^i (1 - t)^(n - i)``, ``0 <= n <= 1000`` (past
    that the binomials overflow float64; use :func:`de_casteljau`). ``t`` may
    be any finite real: outside [0, 1] the basis extrapolates (it still sums
    to 1, but no longer as a convex combination).
    """
    n = as_int(n, "n", minimum=0, maximum=MAX_BERNSTEIN_DEGREE)
    t = require_finite(as_float_array(t, "t"), "t")
    i = np.arange(n + 1, dtype=np.float64)
    tt = t[..., None]
    return binomials(n) * tt**i * (1.0 - tt) ** (n - i)


def bernstein_derivative(n: int, t, order: int = 1) -> np.ndarray:
    """``d^order/dt^order`` of the degree-``n`` Bernstein basis: shape ``S + (n + 1,)``.

    Uses ``d/dt b_i^n = n (b_(i-1)^(n-1) - b_i^(n-1))`` repeatedly; orders
    above ``n`` give zeros.
    """
    n = as_int(n, "n", minimum=0, maximum=MAX_BERNSTEIN_DEGREE)
    order = as_int(order, "order", minimum=0)
    if order > n:
        t = require_finite(as_float_array(t, "t"), "t")
        return np.zeros(t.shape + (n + 1,))
    basis = bernstein(n - order, t)
    for level in range(n - order + 1, n + 1):
        padded = np.zeros(basis.shape[:-1] + (level + 1,))
        padded[..., 1:] += basis
        padded[..., :-1] -= basis
        basis = level * padded
    return basis


def _as_control_points(points) -> np.ndarray:
    points = require_finite(as_float_array(points, "points"), "points")
    if points.ndim != 2 or points.shape[0] < 1 or points.shape[1] < 1:
        raise GeometryError(f"points: expected shape (n + 1, d) with n >= 0, d >= 1, got {points.shape}")
    return points


def de_casteljau(points, t) -> np.ndarray:
    """Evaluate the Bezier curve with control ``points`` ``(n + 1, d)`` at ``t``.

    Returns shape ``S + (d,)``. Works on any trailing dimension, so
    homogeneous ``(n + 1, d + 1)`` points evaluate rational curves. ``t`` may
    be any finite real (outside [0, 1] it extrapolates).
    """
    points = _as_control_points(points)
    t = require_finite(as_float_array(t, "t"), "t")
    flat = t.reshape(-1)
    out = np.empty((flat.size, points.shape[1]))
    block = max(64, _BLOCK_FLOATS // points.size)
    for start in range(0, flat.size, block):
        out[start : start + block] = de_casteljau_block(points, flat[start : start + block])
    return out.reshape(t.shape + (points.shape[1],))


def de_casteljau_block(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """de Casteljau on validated ``points (n + 1, d)`` and flat ``t (k,)`` -> ``(k, d)``.

    Work space is laid out ``(n + 1, d, k)`` so every level is one contiguous
    in-place update ``P_i <- (1 - t) P_i + t P_(i+1)`` over all parameters.
    """
    work = np.repeat(points[:, :, None], t.size, axis=2)
    scratch = np.empty_like(work)
    complement = 1.0 - t
    for r in range(points.shape[0] - 1, 0, -1):
        np.multiply(work[1 : r + 1], t, out=scratch[:r])
        work[:r] *= complement
        work[:r] += scratch[:r]
    return work[0].T.copy()


def bernstein_sum(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Direct sum ``sum_i C(n, i) t^i (1 - t)^(n - i) P_i`` on validated ``points (n + 1, d)``, finite ``t`` (shape ``S``).

    Returns ``S + (d,)``; ``n <= 1000`` (the binomials overflow past 1029).
    The products ``t^i (1 - t)^(n - i)`` are built one cache-sized block of
    parameters at a time (like :func:`de_casteljau`) in an ``(n + 1, k)``
    work space of contiguous rows, and one matrix product with the points
    sums each block; each basis value is rounded as in :func:`bernstein`.
    The powers use ``pow``, not cumulative products ``t^i = t^(i-1) t``:
    those are cheaper but round worse at high degrees (docs/curves.md has
    the measured errors of both).
    """
    n = points.shape[0] - 1
    flat = t.reshape(-1)
    out = np.empty((flat.size, points.shape[1]))
    block = max(64, _BLOCK_FLOATS // (n + 1))
    coefficients = binomials(n)[:, None]
    exponents = np.arange(n + 1, dtype=np.float64)[:, None]
    for start in range(0, flat.size, block):
        chunk = flat[start : start + block]
        basis = coefficients * np.power(chunk, exponents)
        basis *= np.power(1.0 - chunk, exponents[::-1])
        out[start : start + block] = np.ascontiguousarray(basis.T) @ points
    return out.reshape(t.shape + (points.shape[1],))


def de_casteljau_split(points, t=0.5) -> tuple[np.ndarray, np.ndarray]:
    """Split Bezier control polygons at ``t``: ``points (..., n + 1, m)`` -> ``(left, right)``, same shape.

    Batched over leading axes (``t`` in [0, 1], a scalar or an array
    broadcastable to them). ``left`` holds the first points of each de
    Casteljau level, ``left_r = P_0^(r)``, and ``right`` the last ones,
    ``right_(n-r) = P_(n-r)^(r)``: the control polygons of the curve on
    ``[0, t]`` and ``[t, 1]``, each reparameterized to [0, 1].
    """
    array = require_finite(as_float_array(points, "points"), "points")
    if array.ndim < 2 or min(array.shape[-2:]) < 1:
        raise GeometryError(
            f"points: expected shape (..., n + 1, m) (control polygons, n >= 0, m >= 1), got {array.shape}"
        )
    s = as_parameter(t, (0.0, 1.0), "t")
    try:
        np.broadcast_shapes(s.shape, array.shape[:-2])
    except ValueError:
        raise GeometryError(
            f"t: shape {s.shape} does not broadcast to the leading axes {array.shape[:-2]} of points"
        ) from None
    return split_polygons(array, s)


def split_polygons(points: np.ndarray, t=0.5) -> tuple[np.ndarray, np.ndarray]:
    """:func:`de_casteljau_split` on trusted input (validated float64 ``points``, ``t`` in [0, 1]); hot loops use it."""
    s = np.asarray(t, dtype=np.float64)[..., None, None]
    n = points.shape[-2] - 1
    left = np.empty_like(points)
    right = np.empty_like(points)
    current = points
    for r in range(n + 1):
        left[..., r, :] = current[..., 0, :]
        right[..., n - r, :] = current[..., -1, :]
        if r < n:
            current = (1.0 - s) * current[..., :-1, :] + s * current[..., 1:, :]
    return left, right


def elevate_degree(coefficients: np.ndarray, axis: int = 0) -> np.ndarray:
    """One degree elevation of Bezier coefficients along ``axis`` (trusted float64 input): ``n + 1 -> n + 2`` rows.

    The same polynomial of degree ``n + 1``: ``Q_0 = P_0``, ``Q_(n+1) = P_n`` and
    ``Q_i = (i P_(i-1) + (n + 1 - i) P_i) / (n + 1)`` for ``0 < i <= n``.
    Other axes ride along, so it serves curves (axis 0 of ``(n + 1, d)``),
    homogeneous points and either direction of a patch net.
    """
    work = np.moveaxis(coefficients, axis, 0)
    n = work.shape[0] - 1
    i = np.arange(1, n + 1, dtype=np.float64).reshape((-1,) + (1,) * (work.ndim - 1))
    inner = (i * work[:-1] + (n + 1 - i) * work[1:]) / (n + 1)
    return np.moveaxis(np.concatenate([work[:1], inner, work[-1:]], axis=0), 0, axis)


def de_casteljau_pyramid(points, t: float) -> list[np.ndarray]:
    """All levels of de Casteljau at one ``t``: ``levels[r]`` has ``n + 1 - r`` points.

    ``levels[0]`` is the control polygon and ``levels[n][0]`` the curve point;
    the left half of a split is ``[levels[r][0]]`` and the right half
    ``[levels[n - r][-1]]`` (the construction drawn in teaching figures).
    """
    current = _as_control_points(points)
    t_array = require_finite(as_float_array(t, "t"), "t")
    if t_array.ndim != 0:
        raise GeometryError(f"t: expected one parameter (a number), got an array of shape {t_array.shape}")
    t = float(t_array)
    levels = [current]
    while current.shape[0] > 1:
        current = (1.0 - t) * current[:-1] + t * current[1:]
        levels.append(current)
    return levels


def _as_coefficients(coefficients) -> np.ndarray:
    c = require_finite(as_float_array(coefficients, "coefficients"), "coefficients")
    if c.ndim != 1 or c.size < 1:
        raise GeometryError(f"coefficients: expected shape (n + 1,) with n >= 0, got {c.shape}")
    return c


def _as_coefficient_rows(value, name: str) -> np.ndarray:
    """Bernstein coefficients ``(n + 1, ...)``: axis 0 runs over ``i``, any trailing shape; finite."""
    array = require_finite(as_float_array(value, name), name)
    if array.ndim < 1 or array.shape[0] < 1:
        raise GeometryError(f"{name}: expected coefficients of shape (n + 1, ...) with n >= 0, got {array.shape}")
    return array


def bernstein_roots(coefficients) -> np.ndarray:
    """Real roots on [0, 1] of ``f(t) = sum_i c_i b_i^n(t)``, sorted, shape ``(k,)``.

    Bisection with the convex hull test: a half whose coefficients are all
    ``> 0`` or all ``< 0`` holds no root and is dropped; a half whose
    coefficients are all zero has ``f == 0`` there and is dropped too (the
    identically zero polynomial has no isolated roots: it returns none). What
    survives 52 halvings is a cluster of intervals of width 2^-52 around each
    root (double roots included, where sign tests fail); each cluster gives
    one root, the point of smallest ``|f|`` among its ends and midpoint.
    Roots closer than about 1e-15 merge.
    """
    c = _as_coefficients(coefficients)
    if not np.any(c):
        return np.empty(0)
    live = c[None, :]
    position = np.zeros(1, dtype=np.int64)
    for _ in range(_ROOT_DEPTH):
        keep = ~(np.all(live > 0, axis=1) | np.all(live < 0, axis=1) | np.all(live == 0, axis=1))
        live, position = live[keep], position[keep]
        if not live.size:
            return np.empty(0)
        left, right = split_polygons(live[:, :, None])
        live = np.stack([left[:, :, 0], right[:, :, 0]], axis=1).reshape(-1, c.size)
        position = np.stack([2 * position, 2 * position + 1], axis=1).reshape(-1)
    keep = ~(np.all(live > 0, axis=1) | np.all(live < 0, axis=1) | np.all(live == 0, axis=1))
    live, position = live[keep], position[keep]
    if not live.size:
        return np.empty(0)
    width = 2.0**-_ROOT_DEPTH
    roots = []
    # Consecutive interval positions form one cluster around one root.
    cluster_starts = np.flatnonzero(np.diff(position, prepend=position[0] - 2) != 1)
    for first, last in zip(cluster_starts, np.append(cluster_starts[1:], position.size) - 1):
        lo, hi = position[first] * width, (position[last] + 1) * width
        mid = 0.5 * (lo + hi)
        candidates = np.array([lo, mid, hi])
        values = np.abs(
            np.array([live[first, 0], de_casteljau_block(c[:, None], np.array([mid]))[0, 0], live[last, -1]])
        )
        roots.append(candidates[int(np.argmin(values))])
    return np.asarray(roots)


def bernstein_min_abs(coefficients, relative: float = 0.5) -> float:
    """A lower bound ``m`` of ``min |f(t)|`` on [0, 1], ``f = sum_i c_i b_i^n``.

    Branch and bound: on a piece whose coefficients share one strict sign,
    ``min |c_i|`` bounds ``|f|`` from below (convex hull); the values at the
    piece ends, ``|c_0|`` and ``|c_n|``, bound the true minimum from above.
    Pieces are bisected until every piece's bound is within the factor
    ``relative`` of the best upper bound, so ``relative * min|f| <= m <= min|f|``
    up to round-off (or the 52-halving cap). Returns 0.0 where ``f`` has a
    root on [0, 1].
    """
    c = _as_coefficients(coefficients)
    relative = as_scalar(relative, "relative")
    if not 0.0 < relative < 1.0:
        raise GeometryError(f"relative: must lie strictly between 0 and 1, got {relative!r}")
    if bernstein_roots(c).size or not np.any(c):
        return 0.0
    live = c[None, :]
    lower = upper = np.inf
    for depth in range(_ROOT_DEPTH + 1):
        upper = min(upper, float(np.min(np.abs(live[:, [0, -1]]))))
        signed = np.all(live > 0, axis=1) | np.all(live < 0, axis=1)
        bound = np.where(signed, np.min(np.abs(live), axis=1), 0.0)
        settled = bound >= relative * upper
        if depth == _ROOT_DEPTH:
            settled[:] = True
        if settled.any():
            lower = min(lower, float(np.min(bound[settled])))
        live = live[~settled]
        if not live.size:
            break
        left, right = split_polygons(live[:, :, None])
        live = np.concatenate([left[:, :, 0], right[:, :, 0]], axis=0)
    return lower


def bernstein_product(f, g) -> np.ndarray:
    """Coefficients of ``f * g`` for Bernstein coefficient arrays ``f (p + 1, ...)``, ``g (q + 1, ...)``.

    ``h_k = sum_(i+j=k) C(p, i) C(q, j) / C(p + q, k) f_i g_j``, degree ``p + q``;
    trailing axes multiply elementwise (broadcast).
    """
    f = _as_coefficient_rows(f, "f")
    g = _as_coefficient_rows(g, "g")
    p, q = f.shape[0] - 1, g.shape[0] - 1
    try:
        trailing = np.broadcast_shapes(f.shape[1:], g.shape[1:])
    except ValueError:
        raise GeometryError(
            f"f, g: trailing shapes {f.shape[1:]} and {g.shape[1:]} do not broadcast; "
            "give coefficient arrays (p + 1, ...) and (q + 1, ...) with matching trailing axes"
        ) from None
    out = np.zeros((p + q + 1,) + trailing)
    for i in range(p + 1):
        for j in range(q + 1):
            out[i + j] += (comb(p, i) * comb(q, j) / comb(p + q, i + j)) * f[i] * g[j]
    return out
