"""Curve workloads: B-splines (1), Bezier curves (3), Catmull-Rom and kappa-curves (4), flattening (5)."""

from __future__ import annotations

import numpy as np

from curvepatch.geometry import BezierCurve

from .harness import BenchContext, Peer, Section, TableRow, compare, count_label, measure, sized, workload
from .report import format_seconds


# -- 1. B-splines --------------------------------------------------------------------
# The curves (and their scipy calls) are the B-spline engineer's benchmarks/bspline_eval.py
# cases; this workload adds splipy and geomdl and both of our evaluation methods.
def _scipy_call_peer(scipy_call, t: np.ndarray) -> Peer:
    def prepare():
        import scipy.interpolate  # noqa: F401  (the case's call builds scipy splines)

        return lambda: scipy_call(t)

    return Peer("scipy", prepare, tolerance=1e-12, points=t.size)


def _splipy_curve_peer(curve, t: np.ndarray, subset: int) -> Peer:
    """splipy ``Curve(t)`` (builds a sparse basis matrix per call) on the first ``subset`` parameters."""
    params = t[:subset]

    def prepare():
        import splipy

        basis = splipy.BSplineBasis(order=curve.degree + 1, knots=curve.knots)
        peer = splipy.Curve(basis, curve.control_points)
        return lambda: peer(params)

    return Peer(
        "splipy",
        prepare,
        tolerance=1e-12,
        points=params.size,
        reference=lambda: curve.evaluate(params),
        note="" if params.size == t.size else f"first {params.size} t",
    )


def _geomdl_curve_peer(curve, t: np.ndarray, subset: int) -> Peer:
    """geomdl ``BSpline.Curve.evaluate_list`` (pure Python) on the first ``subset`` parameters."""
    params = t[:subset].tolist()

    def prepare():
        from geomdl import BSpline

        peer = BSpline.Curve()
        peer.degree = curve.degree
        peer.ctrlpts = curve.control_points.tolist()
        peer.knotvector = curve.knots.tolist()
        return lambda: peer.evaluate_list(params)

    return Peer(
        "geomdl",
        prepare,
        tolerance=1e-12,
        points=subset,
        reference=lambda: curve.evaluate(t[:subset]),
        note=f"first {subset} t",
    )


@workload("bspline", 1, "B-splines, 100 control points")
def bspline(ctx: BenchContext) -> Section:
    from .bspline_eval import cases

    count = sized(ctx, 10_000, 100_000)
    subset = sized(ctx, 1_000, 5_000)
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, 1.0, count))
    section = Section("bspline", "B-splines, 100 control points")
    for name, curve, scipy_call in cases(100, rng):
        if ctx.quick and curve.degree != 3:
            continue
        peers = [_scipy_call_peer(scipy_call, t)]
        if not curve.is_rational:
            peers += [_splipy_curve_peer(curve, t, 4 * subset), _geomdl_curve_peer(curve, t, subset)]
        for method in ("horner", "de_boor"):
            section.rows.append(
                compare(
                    ctx,
                    f"{name}, {method}",
                    f"100 cp, {count_label(count)} t",
                    lambda method=method: curve.evaluate(t, method=method),
                    count,
                    peers,
                )
            )
    section.notes.append(
        "Curves from benchmarks/bspline_eval.py (3D control points uniform in [-1, 1]; NURBS weights in "
        "[0.5, 2], against scipy's sum N w P / sum N w); sorted uniform random parameters. Peers that "
        "cannot express a NURBS (splipy's and geomdl's plain B-spline curves) are left out of those rows."
    )
    return section


# -- 3. Bezier curves ---------------------------------------------------------------
def _bezier_peer(control_points: np.ndarray, t: np.ndarray) -> Peer:
    """The ``bezier`` package (Fortran speedups): ``Curve.evaluate_multi``, nodes ``(d, n + 1)``."""

    def prepare():
        import bezier

        curve = bezier.Curve(np.asfortranarray(control_points.T), degree=control_points.shape[0] - 1)
        return lambda: curve.evaluate_multi(t)

    return Peer("bezier", prepare, tolerance=1e-12, points=t.size, convert=lambda result: result.T)


@workload("bezier", 3, "Bezier curves of degree 3 and 10")
def bezier_curves(ctx: BenchContext) -> Section:
    count = sized(ctx, 100_000, 1_000_000)
    t = np.linspace(0.0, 1.0, count)
    rng = np.random.default_rng(3)
    section = Section("bezier", "Bezier curves of degree 3 and 10")
    for degree in (3, 10):
        control_points = rng.uniform(-1.0, 1.0, (degree + 1, 3))
        curve = BezierCurve(control_points)
        for method in ("de_casteljau", "bernstein"):
            section.rows.append(
                compare(
                    ctx,
                    f"degree {degree}, {method}",
                    f"{count_label(count)} t",
                    lambda method=method: curve.evaluate(t, method=method),
                    count,
                    [_bezier_peer(control_points, t)],
                )
            )
    section.notes.append(
        "3D control points uniform in [-1, 1]; parameters linspace(0, 1); each call evaluates every parameter "
        "(curve objects built outside the timing)."
    )
    return section


# -- 4. Catmull-Rom and kappa-curves ------------------------------------------------
def _centripetal_hermite_data(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knots ``t_k = t_(k-1) + |P_k - P_(k-1)|^(1/2)`` and the Catmull-Rom tangents, computed here.

    Interior tangents ``m_k = (P_k - P_(k-1)) / h_(k-1) - (P_(k+1) - P_(k-1)) / (h_(k-1) + h_k)
    + (P_(k+1) - P_k) / h_k`` (the derivative of the quadratic through three
    neighbours); the ends take the chord direction, which is what reflected
    phantom points give. A peer for the same curve is then any cubic Hermite
    interpolant on these knots.
    """
    chords = np.diff(points, axis=0)
    gaps = np.linalg.norm(chords, axis=1) ** 0.5
    knots = np.concatenate([[0.0], np.cumsum(gaps)])
    slopes = chords / gaps[:, None]
    tangents = np.empty_like(points)
    tangents[1:-1] = slopes[:-1] + slopes[1:] - (points[2:] - points[:-2]) / (gaps[:-1] + gaps[1:])[:, None]
    tangents[0] = slopes[0]
    tangents[-1] = slopes[-1]
    return knots, tangents


def _hermite_peer(points: np.ndarray, t: np.ndarray) -> Peer:
    """scipy ``CubicHermiteSpline`` (compiled piecewise-polynomial evaluation) on the same knots and tangents."""

    def prepare():
        from scipy.interpolate import CubicHermiteSpline

        knots, tangents = _centripetal_hermite_data(points)
        spline = CubicHermiteSpline(knots, points, tangents, axis=0)
        return lambda: spline(t)

    return Peer("scipy", prepare, tolerance=1e-9, points=t.size)


def _catmull_rom_rows(ctx: BenchContext, section: Section) -> None:
    from curvepatch.geometry.catmull_rom import CatmullRomSpline

    count = sized(ctx, 100_000, 1_000_000)
    n_points = sized(ctx, 1_000, 10_000)
    rng = np.random.default_rng(4)
    # A random walk: uneven chord lengths, so centripetal knots differ from uniform ones.
    points = np.cumsum(rng.normal(size=(n_points, 3)), axis=0)
    spline = CatmullRomSpline(points, "centripetal")
    lo, hi = spline.domain
    t = np.linspace(lo, hi, count)
    for method in ("horner", "pyramid", "bezier"):
        section.rows.append(
            compare(
                ctx,
                f"Catmull-Rom centripetal, {method}",
                f"{count_label(n_points)} pts, {count_label(count)} t",
                lambda method=method: spline.evaluate(t, method=method),
                count,
                [_hermite_peer(points, t)],
            )
        )


def _kappa_rows(ctx: BenchContext, section: Section) -> None:
    """Closed kappa-curves solved to convergence, on the inputs of benchmarks/kappa_speed.py."""
    from curvepatch.geometry.kappa import KappaCurve

    from .kappa_speed import jittered_circle, trefoil_blob

    inputs = {
        "jittered circle": lambda n: jittered_circle(n, np.random.default_rng(2024)),
        "r = 1 + 0.1 cos 3 theta": trefoil_blob,
    }
    for name, make_points in inputs.items():
        for count in sized(ctx, (10,), (10, 100, 1000)):
            points = make_points(count)
            timing = measure(lambda: KappaCurve(points, closed=True), ctx.timing)
            curve = timing.result
            # Each point p_i is hit by segment i at its own parameter t_i: s = i + t_i.
            interpolation = float(np.max(np.abs(curve.evaluate(np.arange(count) + curve.t) - points)))
            section.rows.append(
                TableRow(
                    {
                        "case": f"kappa-curve, closed, {name}",
                        "points": count,
                        "time to convergence": format_seconds(timing.seconds),
                        "iterations": curve.iterations,
                        "converged": curve.converged,
                        "final step": f"{curve.final_step:.1e}",
                        "tolerance": f"{curve.tolerance:.0e}",
                        "max interpolation error": f"{interpolation:.1e}",
                    },
                    {"interpolates every point to 1e-12": interpolation <= 1e-12},
                )
            )


@workload("catmull_kappa", 4, "Catmull-Rom (centripetal) and kappa-curves")
def catmull_kappa(ctx: BenchContext) -> Section:
    section = Section("catmull_kappa", "Catmull-Rom (centripetal) and kappa-curves")
    _catmull_rom_rows(ctx, section)
    _kappa_rows(ctx, section)
    section.notes.append(
        "Catmull-Rom: a 3D random walk; the scipy peer is CubicHermiteSpline on centripetal knots and "
        "Catmull-Rom tangents computed independently in benchmarks/curves.py."
    )
    section.notes.append(
        "kappa-curves: the inputs of benchmarks/kappa_speed.py (a jittered unit circle, seed 2024, and points "
        "evenly spaced in angle on r = 1 + 0.1 cos 3 theta); time of the whole solve (KappaCurve constructor, "
        "default tolerance, cap and acceleration)."
    )
    return section


# -- 5. Flattening ------------------------------------------------------------------
# The curve set, tolerances, error measure and the smallest-uniform scan are the
# flattening engineer's (benchmarks/flattening_table.py); this workload adds the
# greedy fewest-segment reference and the timings.

#: Samples per candidate chord in the greedy search: near its maximum the deviation is quadratic in t,
#: so sampling underestimates it by about (1/128)^2 relative (measured: up to 7.5e-5), and the greedy
#: search aims below the tolerance by ``_GREEDY_MARGIN`` to stay within it when verified.
_CHORD_SAMPLES = 129
_GREEDY_MARGIN = 2.5e-4
#: Candidate end parameters tried per refinement level, and refinement levels per greedy step.
_CANDIDATES = 64
_LEVELS = 3


def _chord_deviation(curve, start: float, ends: np.ndarray) -> np.ndarray:
    """Max distance of ``C(t)``, ``t`` in ``[start, end_j]``, to the chord ``C(start) C(end_j)``, per ``j``."""
    s = np.linspace(0.0, 1.0, _CHORD_SAMPLES)
    t = start + (ends[:, None] - start) * s[None, :]
    points = curve.evaluate(t)
    first, last = points[:, :1], points[:, -1:]
    chord = last - first
    offset = points - first
    chord2 = np.maximum(np.sum(chord * chord, axis=-1), np.finfo(float).tiny)
    along = np.clip(np.sum(offset * chord, axis=-1) / chord2, 0.0, 1.0)
    rest = offset - along[..., None] * chord
    return np.sqrt(np.max(np.sum(rest * rest, axis=-1), axis=1))


def greedy_flatten_parameters(curve, tolerance: float) -> np.ndarray:
    """Vertex parameters of a polyline with vertices on the curve and (close to) the fewest segments.

    Greedy furthest reach: from each vertex take the furthest end whose chord
    stays within ``tolerance`` (searched on a candidate grid refined
    ``_LEVELS`` times, keeping only candidates below the first failing one).
    For interval-covering problems whose feasible chords nest, furthest
    reach is optimal, so its count is the reference "fewest segments".
    """
    start = 0.0
    vertices = [0.0]
    while start < 1.0:
        lo, hi = start, 1.0
        for _ in range(_LEVELS):
            ends = lo + (hi - lo) * np.arange(1, _CANDIDATES + 1) / _CANDIDATES
            fits = _chord_deviation(curve, start, ends) <= tolerance * (1.0 - _GREEDY_MARGIN)
            failing = np.flatnonzero(~fits)
            if failing.size == 0:
                lo = hi
                break
            first_fail = failing[0]
            lo, hi = (ends[first_fail - 1] if first_fail > 0 else lo), ends[first_fail]
        if lo <= start:  # not even the smallest candidate fits: take it anyway to make progress
            lo = hi
        start = lo
        vertices.append(start)
    return np.asarray(vertices)


#: Curves of flattening_table.CURVES run in quick mode (one per kind: polynomial, cusp, rational).
_QUICK_FLATTEN_CURVES = ("cubic S (inflection)", "cubic cusp", "quarter circle (rational)")


@workload("flatten", 5, "Flattening: segment counts at a verified tolerance")
def flattening(ctx: BenchContext) -> Section:
    from curvepatch.geometry.flatten import polyline_deviation, segments_for_tolerance

    from .flattening_table import CURVES, SAMPLES, TOLERANCES, smallest_uniform, uniform_error

    section = Section("flatten", "Flattening: segment counts at a verified tolerance")
    names = sized(ctx, _QUICK_FLATTEN_CURVES, tuple(CURVES))
    tolerances = sized(ctx, TOLERANCES[:2], TOLERANCES)
    for name in names:
        curve = CURVES[name]
        for tolerance in tolerances:
            wang = segments_for_tolerance(curve, tolerance)
            wang_error = uniform_error(curve, wang)
            fewest_uniform, uniform_err = smallest_uniform(curve, tolerance)
            adaptive_t = curve.flatten_parameters(tolerance)
            adaptive_error = polyline_deviation(curve, curve.evaluate(adaptive_t), adaptive_t, samples=SAMPLES)
            greedy_t = greedy_flatten_parameters(curve, tolerance)
            greedy_error = polyline_deviation(curve, curve.evaluate(greedy_t), greedy_t, samples=SAMPLES)
            adaptive = adaptive_t.size - 1
            greedy = greedy_t.size - 1
            adaptive_time = measure(lambda: curve.flatten(tolerance), ctx.timing).seconds
            wang_time = measure(
                lambda: curve.evaluate(np.linspace(0.0, 1.0, segments_for_tolerance(curve, tolerance) + 1)),
                ctx.timing,
            ).seconds
            section.rows.append(
                TableRow(
                    {
                        "curve": name,
                        "tolerance": f"{tolerance:.0e}",
                        "uniform (fewest)": fewest_uniform,
                        "Wang": f"{wang}{'*' if curve.is_rational else ''}",
                        "adaptive": adaptive,
                        "greedy (fewest)": greedy,
                        "adaptive/greedy": round(adaptive / greedy, 2),
                        "max verified error / tol": (
                            f"{max(wang_error, uniform_err, adaptive_error, greedy_error) / tolerance:.4f}"
                        ),
                        "adaptive time": format_seconds(adaptive_time),
                        "Wang time": format_seconds(wang_time),
                    },
                    {
                        "Wang within tolerance": wang_error <= tolerance,
                        "fewest uniform within tolerance": uniform_err <= tolerance,
                        "adaptive within tolerance": adaptive_error <= tolerance,
                        "greedy within tolerance": greedy_error <= tolerance,
                        "fewest uniform <= Wang": fewest_uniform <= wang,
                    },
                )
            )
    section.notes += [
        "Curves, tolerances and the error measure are benchmarks/flattening_table.py's: polyline_deviation "
        f"with the vertices' parameters ({SAMPLES} uniform samples plus 8 per segment), so every count is at "
        "a verified max error <= the tolerance.",
        "uniform (fewest): the smallest uniform n that meets the tolerance (scan n = 1, 2, ...); Wang: "
        "segments_for_tolerance (* rational: the quotient-rule bound); adaptive: BezierCurve.flatten; "
        "greedy (fewest): furthest-reach chords with vertices on the curve, the reference for the fewest "
        "segments (goal: adaptive/greedy <= 1.2).",
        "Times: one flatten() call (adaptive), and Wang's count plus the uniform evaluation (median of repeats).",
    ]
    return section
