"""How many segments a polyline needs, and how far a polyline is from a curve.

Uniform sampling's error bound: on a parameter interval of width ``h`` the
chord ``L`` through ``C(t_k)``, ``C(t_k + h)`` satisfies
``|C(t) - L(t)| <= h^2 / 8 * max |C''|`` (the linear interpolation error; its
Green's function is >= 0 and integrates to ``s (h - s) / 2 <= h^2 / 8``, so it
holds for the Euclidean norm of a vector curve too). Hence ``n`` uniform
segments meet ``tolerance`` once ``n >= sqrt(max |C''| / (8 tolerance))``.

* Polynomial Bezier (Wang's formula): ``C''`` is the Bezier curve with points
  ``n (n - 1) (P_(i+2) - 2 P_(i+1) + P_i)``, so by the convex hull
  ``max |C''| <= n (n - 1) max_i |P_(i+2) - 2 P_(i+1) + P_i|``.
* Rational Bezier (not Wang's formula, which does not apply: the curve is no
  polynomial): a bound from the quotient rule. Write ``C = Q + A / w`` with
  homogeneous numerator coefficients ``a_i = w_i (P_i - Q)`` (``Q`` the centre
  of the control points' box). Then ``C' = (A' - w' (C - Q)) / w`` and
  ``C'' = (A'' - 2 w' C' - w'' (C - Q)) / w``. With ``m <= min |w|`` on
  [0, 1] (Bernstein branch and bound), ``alpha_k``, ``beta_k`` the hodograph
  hull bounds of ``|A^(k)|``, ``|w^(k)|`` (``n!/(n-k)! max |Delta^k|``) and
  ``R >= max |C - Q|`` (``alpha_0 / m``, or the control points' radius when
  all weights are >= 0):
  ``|C'| <= V = (alpha_1 + beta_1 R) / m`` and
  ``|C''| <= (alpha_2 + 2 beta_1 V + beta_2 R) / m``. It is valid for every
  rational curve the constructor accepts (negative weights included) but can
  be far from tight; :meth:`BezierCurve.flatten` adapts instead.

Adaptive flattening (:meth:`BezierCurve.flatten`) accepts a piece on
:func:`chord_distance_bound`, the same interpolation error applied to the
piece's samples: no farther from its chord segment than its farthest sample
plus ``h^2 / 8 * max |C''|``. Its split points are placed where the samples
say segments are needed, so counts stay close to the fewest possible.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .validation import GeometryError, as_float_array, as_int, as_points, positive_scalar
from .bernstein import bernstein_min_abs
from .bezier import BezierCurve
from .curve import Curve

#: Floats of point-to-segment work space per block in :func:`polyline_deviation`.
_BLOCK_FLOATS = 1 << 22


def _hull_bound(coefficients: np.ndarray, order: int) -> float:
    """``max_t |f^(order)(t)|`` bound for a Bezier ``f`` with ``coefficients (n + 1, ...)``."""
    n = coefficients.shape[0] - 1
    if order > n:
        return 0.0
    differences = np.diff(coefficients, n=order, axis=0).reshape(n + 1 - order, -1)
    return math.perm(n, order) * float(np.max(np.linalg.norm(differences, axis=1)))


def second_derivative_bound(curve: BezierCurve) -> float:
    """An upper bound of ``max_t |C''(t)|`` on [0, 1] (see the module notes)."""
    if not isinstance(curve, BezierCurve):
        raise GeometryError(
            f"curve: expected a BezierCurve, got {type(curve).__name__}; "
            "for a piecewise curve use each piece of curve.to_bezier()"
        )
    points = curve.control_points
    if not curve.is_rational:
        return _hull_bound(points, 2)
    w = curve.weights
    carried = w != 0
    centre = 0.5 * (points[carried].min(axis=0) + points[carried].max(axis=0))
    numerator = w[:, None] * (points - centre)
    m = bernstein_min_abs(w, relative=0.9)
    alpha0, alpha1, alpha2 = (_hull_bound(numerator, k) for k in range(3))
    beta1, beta2 = _hull_bound(w, 1), _hull_bound(w, 2)
    radius = alpha0 / m
    if np.all(w >= 0):
        radius = min(radius, float(np.max(np.linalg.norm(points[carried] - centre, axis=1))))
    speed = (alpha1 + beta1 * radius) / m
    return (alpha2 + 2.0 * beta1 * speed + beta2 * radius) / m


def segments_for_tolerance(curve: BezierCurve, tolerance: float) -> int:
    """Uniform segments ``N`` (``>= 1``) that keep ``curve`` within ``tolerance`` of its chords.

    Polynomial: Wang's formula ``N = ceil(sqrt(n (n - 1) / 8 * max_i |P_(i+2) - 2 P_(i+1) + P_i| / tolerance))``.
    Rational: ``N = ceil(sqrt(K / (8 tolerance)))`` with ``K`` the quotient-rule
    bound of ``max |C''|`` from the module notes (Wang's formula itself is
    not valid for rational curves). The polyline is ``curve.sample(N + 1)``;
    every ``C(t)`` is within ``tolerance`` of the chord of its own interval.
    """
    tolerance = positive_scalar(tolerance, "tolerance")
    bound = second_derivative_bound(curve)
    if not math.isfinite(bound):
        raise GeometryError(
            "curve: the bound of |C''| overflows float64 (control points or weights too large); scale the curve down"
        )
    squared = bound / (8.0 * tolerance)
    if not math.isfinite(squared):
        raise GeometryError(f"tolerance: {tolerance!r} is too small for this curve (the segment count overflows)")
    return max(1, math.ceil(math.sqrt(squared)))


def _segment_distances(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Distance from ``points (k, d)`` to segments ``starts/ends (k, d)`` pairwise, or ``(k, s)`` all pairs."""
    return np.sqrt(_squared_segment_distances(points, starts, ends))


def _squared_segment_distances(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Squares of :func:`_segment_distances` (same broadcasting)."""
    chord = ends - starts
    offset = points - starts
    chord2 = np.einsum("...d,...d->...", chord, chord)
    dot = np.einsum("...d,...d->...", offset, chord)
    # Projection parameter along the chord, 0 for a degenerate (zero-length) chord.
    along = np.divide(dot, chord2, out=np.zeros_like(dot), where=chord2 > 0)
    np.clip(along, 0.0, 1.0, out=along)
    rest = offset - along[..., None] * chord
    return np.einsum("...d,...d->...", rest, rest)


def polyline_deviation(curve: Curve, polyline, parameters=None, samples: int = 4097) -> float:
    """Measured max distance from ``curve`` to ``polyline`` ``(m, d)`` by dense sampling.

    Without ``parameters``: the distance from each sample ``C(t)`` to the
    nearest point of the whole polyline (``samples`` uniform parameters plus
    the curve's breakpoints; cost ``samples * m``). With ``parameters``
    ``(m,)`` (the vertices' parameters, increasing, as from
    :meth:`BezierCurve.flatten_parameters` or uniform sampling): the distance
    from ``C(t)`` to the segment whose parameters bracket ``t``, the stronger
    per-segment measure, sampled at the ``samples`` uniform parameters plus 8
    interior points of every segment (cost ``samples + 8 m``).
    A lower estimate of the true maximum that converges as ``samples`` grows.
    """
    if not isinstance(curve, Curve):
        raise GeometryError(f"curve: expected a Curve (BezierCurve, BSplineCurve, ...), got {type(curve).__name__}")
    samples = as_int(samples, "samples", minimum=2)
    vertices = as_points(polyline, "polyline", min_count=1, dimension=curve.dimension)
    lo, hi = curve.domain
    if parameters is None:
        t = np.union1d(np.linspace(lo, hi, samples), curve.breakpoints())
        points = curve.evaluate(t)
        if vertices.shape[0] == 1:
            return float(np.max(np.linalg.norm(points - vertices[0], axis=1)))
        starts, ends = vertices[:-1], vertices[1:]
        block = max(1, _BLOCK_FLOATS // (starts.size + 1))
        worst = 0.0
        for first in range(0, points.shape[0], block):
            chunk = points[first : first + block, None, :]
            worst = max(worst, float(np.max(np.min(_segment_distances(chunk, starts, ends), axis=1))))
        return worst
    knots = as_float_array(parameters, "parameters")
    if knots.shape != (vertices.shape[0],) or vertices.shape[0] < 2:
        raise GeometryError(
            f"parameters: expected one parameter per polyline vertex ({vertices.shape[0]}, at least 2), "
            f"got shape {knots.shape}"
        )
    if not np.all(np.isfinite(knots)) or np.any(np.diff(knots) < 0) or knots[0] != lo or knots[-1] != hi:
        raise GeometryError(
            f"parameters: must be finite, non-decreasing and run from {lo!r} to {hi!r} (the curve's domain)"
        )
    interior = knots[:-1, None] + np.diff(knots)[:, None] * (np.arange(1, 9) / 9.0)
    t = np.union1d(np.linspace(lo, hi, samples), interior.reshape(-1))
    segment = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, knots.size - 2)
    return float(np.max(_segment_distances(curve.evaluate(t), vertices[segment], vertices[segment + 1])))


# -- adaptive flattening --------------------------------------------------------------------
#: Most times :meth:`BezierCurve.flatten` splits a failing piece's failing children on their own.
MAX_FLATTEN_DEPTH = 48
#: Most segments :meth:`BezierCurve.flatten` emits before it refuses the tolerance as too small.
MAX_FLATTEN_SEGMENTS = 1 << 22
#: Uniform samples per piece in :func:`chord_distance_bound`: the remainder term is
#: ``h^2 / 8 = 1/2048`` of the piece's ``max |C''|``.
_PIECE_SAMPLES = 16
#: Samples of the whole curve before its first split: 64 cells of the split density.
_CURVE_SAMPLES = 128
#: Cells of every piece's split density (the whole curve's; a child's 8 cells are refined onto it).
_DENSITY_CELLS = _CURVE_SAMPLES // 2
#: Share of the tolerance the split points aim at (what the bound's remainder and the density model leave).
_TARGET_SHARE = 0.95
#: Times a piece re-places all its children with their measured needs before failing children split alone.
_REPLACEMENTS = 2
#: Second looks, each with 4x the samples, at pieces whose samples pass but whose bound fails.
_SHARPER_LOOKS = 2
#: Floats of blossom work space per block of pieces.
_PIECE_BLOCK_FLOATS = 1 << 20


def flatten_resolution(degree: int, magnitude: float) -> float:
    """Round-off allowance of the flatness test for coordinates of size ``magnitude``.

    A piece's control polygon (``n`` levels of blossoming), its samples
    (``n + 1`` polygon points weighted by a basis of ``n`` convex levels) and
    their distances to the chord each lose
    about an ulp of ``magnitude`` per step; ``64 eps (n + 1 + 48) * magnitude``
    is a wide margin over that sum, and twice it is the smallest tolerance
    :meth:`BezierCurve.flatten` accepts.
    """
    return 64.0 * np.finfo(np.float64).eps * (degree + 1 + 48) * magnitude


@functools.lru_cache(maxsize=64)
def _blossom_choices(degree: int) -> np.ndarray:
    """``(degree, degree + 1)`` booleans: level ``l`` of blossom ``Q_i`` takes ``t1`` where ``l <= i``, else ``t0``."""
    return np.arange(1, degree + 1)[:, None] <= np.arange(degree + 1)[None, :]


def _piece_polygons(coefficients: np.ndarray, starts: np.ndarray, stops: np.ndarray) -> np.ndarray:
    """Control polygons ``(k, n + 1, m)`` of the curve on ``[starts_j, stops_j]``, each reparameterized to [0, 1].

    Blossom values ``Q_i = B(t0 [n - i times], t1 [i times])`` from the
    curve's own coefficients (as :meth:`BezierCurve.segment`), so their
    accuracy does not depend on how often the range was split. ``Q_0`` and
    ``Q_n`` are the de Casteljau values ``C(t0)``, ``C(t1)`` bit for bit.
    """
    n = coefficients.shape[0] - 1
    out = np.empty((starts.size, n + 1, coefficients.shape[1]))
    choices = _blossom_choices(n)
    block = max(1, _PIECE_BLOCK_FLOATS // coefficients.size // (n + 1))
    for first in range(0, starts.size, block):
        t0, t1 = starts[first : first + block, None, None], stops[first : first + block, None, None]
        # s[j, l - 1, i]: the parameter level l of Q_i uses on piece j, all levels chosen at once.
        s = np.where(choices, t1, t0)[..., None, None]
        complement = 1.0 - s
        work = np.broadcast_to(coefficients, (t0.shape[0], n + 1) + coefficients.shape)
        for level in range(n):
            work = complement[:, level] * work[:, :, :-1] + s[:, level] * work[:, :, 1:]
        out[first : first + block] = work[:, :, 0]
    return out


@functools.lru_cache(maxsize=64)
def _sample_basis(degree: int, samples: int) -> np.ndarray:
    """Bernstein basis ``(samples + 1, degree + 1)`` at the uniform parameters ``u_j = j / samples`` (read-only).

    By the degree-raising recurrence ``b_i^(k+1) = (1 - u) b_i^k + u b_(i-1)^k``
    from ``b_0^0 = 1``: convex combinations only, so no binomial overflows at
    any degree, in ``O(degree)`` rows of work space.
    """
    u = (np.arange(samples + 1) / samples)[:, None]
    basis = np.ones((samples + 1, 1))
    for _ in range(degree):
        raised = np.zeros((samples + 1, basis.shape[1] + 1))
        raised[:, :-1] = (1.0 - u) * basis
        raised[:, 1:] += u * basis
        basis = raised
    basis.setflags(write=False)
    return basis


def _chord_bounds(coefficients: np.ndarray, rational: bool, starts: np.ndarray, stops: np.ndarray, samples: int):
    """:func:`chord_distance_bound` of the pieces ``[starts_j, stops_j]`` of the curve with ``coefficients``.

    Returns ``(bounds (k,), sample points (k, samples + 1, d), magnitude (k,),
    sampled (k,))``: ``magnitude`` sizes the round-off allowance, ``sampled``
    is the samples' largest distance (a lower estimate of the true maximum). A rational piece whose
    denominator is not proven positive gets the bound ``inf``.

    The samples are the pieces' own Bezier polynomials (control polygons
    ``Q``) at ``u_j = j / samples``: ``f(u_j) = sum_i b_i(u_j) Q_i``, one
    product with a cached basis matrix for all pieces; the end samples are
    ``Q_0 = C(t0)`` and ``Q_n = C(t1)`` exactly, so neighbouring chords share
    their end points.
    """
    n = coefficients.shape[0] - 1
    # Remainder: |f(u) - L(u)| <= h^2 / 8 * max |f''| for the polyline L through the samples, with
    # h = 1 / samples the sample step in the piece's own parameter and max |f''| <= n (n - 1) max_i |Delta^2 Q_i|.
    remainder = n * (n - 1) / (8.0 * samples * samples)
    whole = starts.size == 1 and starts[0] == 0.0 and stops[0] == 1.0
    polygons = coefficients[None] if whole else _piece_polygons(coefficients, starts, stops)
    values = np.matmul(_sample_basis(n, samples), polygons)
    values[:, 0], values[:, -1] = polygons[:, 0], polygons[:, -1]
    if not rational:
        points = values
        reach = 0.0
        if n >= 2:
            reach = remainder * _largest_norms(np.diff(polygons, n=2, axis=1))
        magnitude = np.max(np.abs(points), axis=(1, 2))
        sampled = _sampled_distance(points)
        return sampled + reach, points, magnitude, sampled
    # Rational: A(t) = w(t) (C(t) - C(t0)) and w(t) are polynomials. With L_A, L_w their
    # polylines through the samples, Y = C(t0) + L_A / L_w lies on the chord between two
    # sample points, so dist(Y, S) <= the sampled maximum and |Y - C(t0)| <= R; and
    # C - Y = ((A - L_A) - (Y - C(t0)) (w - L_w)) / w with w >= min_j w_j - E_w, hence
    # dist(C(t), S) <= max_j dist(C(t_j), S) + (E_A + R E_w) / (min_j w_j - E_w).
    weights = values[..., -1]
    lowest = np.min(weights, axis=1)
    points = values[..., :-1] / np.where(weights > 0, weights, 1.0)[..., None]
    start = points[:, :1]
    radius = _largest_norms(points - start)
    reach_a = reach_w = np.zeros(starts.size)
    if n >= 2:
        relative = polygons[..., :-1] - polygons[..., -1:] * start
        reach_a = remainder * _largest_norms(np.diff(relative, n=2, axis=1))
        reach_w = remainder * np.max(np.abs(np.diff(polygons[..., -1], n=2, axis=1)), axis=1)
    margin = lowest - reach_w
    sampled = _sampled_distance(points)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        bounds = np.where(margin > 0, sampled + (reach_a + radius * reach_w) / margin, np.inf)
        magnitude = np.maximum(
            np.max(np.abs(points), axis=(1, 2)),
            np.max(np.abs(values[..., :-1]), axis=(1, 2)) / np.where(lowest > 0, lowest, np.inf),
        )
    return bounds, points, magnitude, sampled


def _largest_norms(vectors: np.ndarray) -> np.ndarray:
    """``max_j |vectors_(k, j)|`` for ``vectors (k, s, d)`` -> ``(k,)``, one square root per row."""
    return np.sqrt(np.max(np.add.reduce(vectors * vectors, axis=2), axis=1))


def _sampled_distance(points: np.ndarray) -> np.ndarray:
    """``max_j dist(points_j, segment points_0 points_last)`` for ``points (k, s, d)`` -> ``(k,)``."""
    return np.sqrt(np.max(_squared_segment_distances(points, points[:, :1], points[:, -1:]), axis=1))


def chord_distance_bound(curve: BezierCurve, samples: int = _PIECE_SAMPLES) -> float:
    """An upper bound of ``max_t dist(C(t), S)``, ``S`` the chord segment ``C(0) C(1)``, in exact arithmetic.

    The flatness test of :meth:`BezierCurve.flatten`. With ``C(t_j)`` at
    ``samples + 1`` uniform parameters (step ``h = 1 / samples``) and ``L``
    the polyline through them, ``|C(t) - L(t)| <= h^2 / 8 * max |C''|``
    (module notes), and distance to a segment is convex, so ``L`` is no
    farther from ``S`` than its vertices:

    ``max_t dist(C(t), S) <= max_j dist(C(t_j), S) + h^2 / 8 * n (n - 1) max_i |P_(i+2) - 2 P_(i+1) + P_i|``.

    It measures the distance to the segment, ends included (a curve that
    overshoots its end point counts), and exceeds the true maximum by at most
    the remainder term. Rational curves use the homogeneous polynomials
    ``A(t) = w(t) (C(t) - C(0))`` and ``w(t)``: with ``E_A``, ``E_w`` their
    remainder terms, ``R = max_j |C(t_j) - C(0)|`` and ``w_min`` the smallest
    sampled denominator (after a sign flip making ``w > 0``), the bound is
    ``max_j dist(C(t_j), S) + (E_A + R E_w) / (w_min - E_w)``; it is ``inf``
    where ``w_min <= E_w`` (the samples do not prove the denominator positive).
    Zero and negative weights need no special case.
    """
    if not isinstance(curve, BezierCurve):
        raise GeometryError(
            f"curve: expected a BezierCurve, got {type(curve).__name__}; "
            "for a piecewise curve use each piece of curve.to_bezier()"
        )
    samples = as_int(samples, "samples", minimum=1)
    coefficients = _positive_coefficients(curve)
    bounds = _chord_bounds(coefficients, curve.is_rational, np.zeros(1), np.ones(1), samples)[0]
    return float(bounds[0])


def _positive_coefficients(curve: BezierCurve) -> np.ndarray:
    """The curve's coefficients, homogeneous ones with their signs flipped where ``w(0) < 0`` (same curve)."""
    coefficients = np.array(curve._coefficients)
    if curve.is_rational and coefficients[0, -1] < 0:
        coefficients = -coefficients
    return coefficients


def _density(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Cumulative segment need ``(k, _DENSITY_CELLS + 1)`` of pieces sampled at ``points (k, 2 c + 1, d)``.

    A cell of parameter width ``h`` whose curve bends with ``|C''_perp|``
    has midpoint distance ``e ~ h^2 |C''_perp| / 8`` from its chord, and
    chords of width ``H`` in that stretch meet ``tau`` (the aimed-at share
    of the tolerance) for ``H <= h sqrt(tau / e)``: the cell needs
    ``sqrt(e / tau)`` segments, and these needs add along the curve. Every
    cell also gets 1% of the piece's mean need (1 each for a piece with
    none), so the cumulative need strictly increases.
    """
    cells = (points.shape[1] - 1) // 2
    middle = _segment_distances(points[:, 1::2], points[:, 0:-1:2], points[:, 2::2])
    with np.errstate(invalid="ignore", over="ignore"):
        need = np.sqrt(middle / (_TARGET_SHARE * tolerance))
    finite = np.isfinite(need)
    if not finite.all():
        need = np.where(finite, need, np.max(need, where=finite, initial=0.0) + 1.0)
    total = np.sum(need, axis=1)
    need += (0.01 * total + (total == 0))[:, None] / cells
    cumulative = np.concatenate([np.zeros((need.shape[0], 1)), np.cumsum(need, axis=1)], axis=1)
    if cells == _DENSITY_CELLS:
        return cumulative
    # The need is piecewise linear on the coarse cells; refine it onto the common grid.
    nodes = np.arange(_DENSITY_CELLS + 1) * (cells / _DENSITY_CELLS)
    left = np.minimum(nodes.astype(np.int64), cells - 1)
    share = nodes - left
    return cumulative[:, left] * (1.0 - share) + cumulative[:, left + 1] * share


def _flatten_bezier(curve: BezierCurve, tolerance) -> tuple[np.ndarray, np.ndarray]:
    """``(parameters (m,), vertices (m, d))`` of :meth:`BezierCurve.flatten` (algorithm there)."""
    tolerance = positive_scalar(tolerance, "tolerance")
    magnitude = float(np.max(np.abs(curve.control_points)))
    floor = 2.0 * flatten_resolution(curve.degree, magnitude)
    if tolerance < floor:
        raise GeometryError(
            f"tolerance: {tolerance!r} is below what float64 resolves for coordinates of magnitude "
            f"{magnitude:.3g}; use tolerance >= {floor:.3g}"
        )
    coefficients = _positive_coefficients(curve)
    rational, degree = curve.is_rational, curve.degree
    # Work at unit scale: a power of two scales coordinates and tolerance exactly, and keeps squared
    # distances of huge or tiny coordinates from overflowing or underflowing.
    scale = math.ldexp(1.0, -math.frexp(magnitude)[1]) if magnitude > 0 else 1.0
    coefficients[:, : curve.dimension] *= scale
    message_tolerance, tolerance = tolerance, tolerance * scale

    resolution = flatten_resolution(degree, 1.0)  # times a magnitude: the allowance for that magnitude

    def test(starts, stops, samples):
        bounds, points, size, sampled = _chord_bounds(coefficients, rational, starts, stops, samples)
        limit = tolerance - resolution * size
        for _ in range(_SHARPER_LOOKS):
            # Where the samples pass but the remainder term fails, 4x the samples cut that term 16x.
            samples *= 4
            closer = np.flatnonzero((bounds > limit) & (sampled <= limit))
            if closer.size == 0:
                break
            sharper = _chord_bounds(coefficients, rational, starts[closer], stops[closer], samples)
            bounds[closer] = np.minimum(bounds[closer], sharper[0])
            limit[closer] = np.minimum(limit[closer], tolerance - resolution * sharper[2])
        return bounds <= limit, bounds, points

    accepted_starts, accepted_stops, accepted_ends = [], [], []
    whole = np.zeros(1), np.ones(1)
    flat, _, points = test(*whole, _CURVE_SAMPLES)
    if flat[0]:
        return np.array([0.0, 1.0]), points[0, [0, -1]] / scale
    if MAX_FLATTEN_DEPTH < 1:
        _depth_error(message_tolerance, 0.0)
    # Pieces to place children in: range, cumulative need on the density grid, depth, re-placements so far.
    lo, hi = whole
    need = _density(points, tolerance)
    depth = np.ones(1, dtype=np.int64)
    tries = np.zeros(1, dtype=np.int64)
    grid = np.linspace(0.0, 1.0, _DENSITY_CELLS + 1)
    while lo.size:
        total = need[:, -1]
        counts = np.clip(np.ceil(np.where(np.isnan(total), 2.0, total)), 2, MAX_FLATTEN_SEGMENTS + 1).astype(np.int64)
        emitted = sum(part.size for part in accepted_starts)
        if emitted + int(counts.sum()) > MAX_FLATTEN_SEGMENTS:
            raise GeometryError(
                f"tolerance: {message_tolerance!r} needs more than {MAX_FLATTEN_SEGMENTS} segments for this curve; "
                "use a larger tolerance"
            )
        # Children at equal steps of the cumulative need (the need's inverse, by interpolation;
        # pieces are offset by 2 so that one np.interp serves them all).
        owner = np.repeat(np.arange(lo.size), counts)
        rank = np.arange(owner.size) - np.repeat(np.cumsum(counts) - counts, counts)
        level = rank / counts[owner]
        offset = 2.0 * np.arange(lo.size)[:, None]
        fraction = np.interp(level + 2.0 * owner, (need / total[:, None] + offset).ravel(), (grid + offset).ravel())
        fraction -= 2.0 * owner
        child_lo = np.where(rank == 0, lo[owner], lo[owner] + (hi - lo)[owner] * fraction)
        last = np.append(owner[1:] != owner[:-1], True)
        child_hi = np.where(last, hi[owner], np.concatenate((child_lo[1:], child_lo[:1])))
        keep = child_hi > child_lo  # float64 may merge split points of a tiny piece
        owner, level, child_lo, child_hi = owner[keep], level[keep], child_lo[keep], child_hi[keep]
        flat, bounds, points = test(child_lo, child_hi, _PIECE_SAMPLES)
        failures = np.bincount(owner[~flat], minlength=lo.size)
        replace = (failures > 0) & (tries < _REPLACEMENTS)
        split = (failures > 0) & ~replace
        take = (failures[owner] == 0) | (split[owner] & flat)
        accepted_starts.append(child_lo[take])
        accepted_stops.append(child_hi[take])
        accepted_ends.append(points[take, -1])
        next_pieces = []
        if replace.any():
            next_pieces.append(_replaced(lo, hi, need, depth, tries, replace, owner, level, bounds, tolerance))
        alone = split[owner] & ~flat
        if alone.any():
            if np.any(depth[owner[alone]] >= MAX_FLATTEN_DEPTH):
                _depth_error(message_tolerance, float(child_lo[alone][0]))
            next_pieces.append(
                (child_lo[alone], child_hi[alone], _density(points[alone], tolerance),
                 depth[owner[alone]] + 1, np.zeros(int(alone.sum()), dtype=np.int64))
            )
        if not next_pieces:
            break
        lo, hi, need, depth, tries = (np.concatenate(parts) for parts in zip(*next_pieces))
    order = np.argsort(np.concatenate(accepted_starts), kind="stable")
    t = np.concatenate([[0.0], np.concatenate(accepted_stops)[order]])
    first = coefficients[0, :-1] / coefficients[0, -1] if rational else coefficients[0]
    vertices = np.concatenate([first[None], np.concatenate(accepted_ends)[order]], axis=0)
    return t, vertices / scale


def _depth_error(tolerance: float, near: float):
    raise GeometryError(
        f"tolerance: {tolerance!r} not reached after {MAX_FLATTEN_DEPTH} subdivisions near t = {near:.6g}; "
        "the curve's coordinates there are too large for float64 to resolve it: use a larger tolerance"
    )


def _replaced(lo, hi, need, depth, tries, replace, owner, level, bounds, tolerance):
    """Pieces ``replace`` again, with the cumulative need corrected by what their children measured.

    Child ``c`` was placed to need ``1 / count`` of its piece's total; its
    bound ``b_c`` says it needs ``m_c = sqrt(b_c / tolerance)`` (a proven
    bound, not an estimate, so without the placement's margin). The corrected
    cumulative need maps each child's share of the old one linearly onto
    ``m_c`` (the old need's shape within a child is kept), and the piece is
    placed again with ``ceil(sum_c m_c)`` children.
    """
    pieces = np.flatnonzero(replace)
    rank = np.full(lo.size, -1)
    rank[pieces] = np.arange(pieces.size)
    mine = replace[owner]
    own, start_level = rank[owner[mine]], level[mine]
    end_level = np.append(start_level[1:], 1.0)
    end_level[np.append(own[1:] != own[:-1], True)] = 1.0
    with np.errstate(invalid="ignore", over="ignore"):
        measured = np.sqrt(bounds[mine] / (0.98 * tolerance))
    predicted = (end_level - start_level) * need[pieces[own], -1]
    measured = np.where(np.isfinite(measured), measured, 2.0 * predicted + 1.0)
    children = np.bincount(own, minlength=pieces.size)
    sums = np.bincount(own, weights=measured, minlength=pieces.size)
    measured += (0.01 * sums / children + (sums == 0))[own]
    sums = np.bincount(own, weights=measured, minlength=pieces.size)
    before = np.cumsum(measured) - measured
    first = np.cumsum(children) - children
    nodes = np.concatenate([start_level + 2.0 * own, 1.0 + 2.0 * np.arange(pieces.size)])
    values = np.concatenate([before - before[first][own], sums])
    order = np.argsort(nodes, kind="stable")
    old = need[pieces] / need[pieces, -1:] + 2.0 * np.arange(pieces.size)[:, None]
    corrected = np.interp(old.ravel(), nodes[order], values[order]).reshape(old.shape)
    return lo[pieces], hi[pieces], corrected, depth[pieces], tries[pieces] + 1
