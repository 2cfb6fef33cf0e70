"""Time ``BSplineCurve.evaluate`` against ``scipy.interpolate.BSpline`` in the same run.

    python -m curvepatch.benchmarks.bspline_eval [--points 100000] [--control 100] [--repeats 15]

For each case (cubic with 100 control points by default; also a NURBS
cubic, against scipy's two splines ``sum N w P`` and ``sum N w`` and their
quotient, and a degree-7 curve) both implementations evaluate the same
sorted random parameters; the results are checked equal (max difference
over max |value| <= 1e-12, else the script exits 1) and the table reports
the median of the repetitions after one warm-up call. The repetitions of
one case are interleaved (ours, ours, scipy, ours, ours, scipy, ...) so
that load from other processes on a shared machine hits all three alike.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from typing import Any, Callable

import numpy as np
from scipy.interpolate import BSpline

from curvepatch.geometry.bspline import BSplineCurve

from .harness import relative_error

#: Agreement required between ours and scipy.
TOLERANCE = 1e-12


def cases(n_control: int, rng: np.random.Generator):
    """``(name, curve, scipy_call_factory)`` for each benchmarked curve."""
    points = rng.uniform(-1.0, 1.0, (n_control, 3))
    cubic = BSplineCurve(points, degree=3)
    yield "cubic, clamped uniform", cubic, lambda t: BSpline(cubic.knots, points, 3)(t)
    weights = rng.uniform(0.5, 2.0, n_control)
    nurbs = BSplineCurve(points, degree=3, weights=weights)
    numerator = BSpline(nurbs.knots, points * weights[:, None], 3)
    denominator = BSpline(nurbs.knots, weights, 3)
    yield "NURBS cubic", nurbs, lambda t: numerator(t) / denominator(t)[:, None]
    septic = BSplineCurve(points, degree=7)
    yield "degree 7, clamped uniform", septic, lambda t: BSpline(septic.knots, points, 7)(t)


def interleaved_medians(calls: list[Callable[[], Any]], repeats: int) -> tuple[list[float], list[Any]]:
    """Median seconds of each call over ``repeats`` interleaved rounds (after one warm-up round), and results."""
    results = [call() for call in calls]
    times: list[list[float]] = [[] for _ in calls]
    for _ in range(repeats):
        for index, call in enumerate(calls):
            started = time.perf_counter()
            results[index] = call()
            times[index].append(time.perf_counter() - started)
    return [statistics.median(entry) for entry in times], results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=100_000, help="parameters per call (default 1e5)")
    parser.add_argument("--control", type=int, default=100, help="control points (default 100)")
    parser.add_argument("--repeats", type=int, default=15, help="timed repetitions per entry (default 15)")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, 1.0, args.points))
    lines = [
        f"B-spline evaluation, {args.control} control points (3D), {args.points} sorted random parameters, "
        f"median of {args.repeats}",
        "",
        "| curve | implementation | median ms | points/s | max rel. diff vs scipy | time / scipy |",
        "|---|---|---:|---:|---:|---:|",
    ]
    failed = False
    for name, curve, scipy_call in cases(args.control, rng):
        labels = ["ours, horner (default)", "ours, de_boor", "scipy BSpline"]
        seconds, results = interleaved_medians(
            [lambda: curve.evaluate(t), lambda: curve.evaluate(t, method="de_boor"), lambda: scipy_call(t)],
            args.repeats,
        )
        for label, elapsed, result in zip(labels, seconds, results):
            error = relative_error(result, results[-1])
            failed |= not error <= TOLERANCE
            lines.append(
                f"| {name} | {label} | {elapsed * 1e3:.2f} | {args.points / elapsed:.3g} | "
                f"{error:.1e} | {elapsed / seconds[-1]:.2f} |"
            )
    print("\n".join(lines))
    if failed:
        print(f"results disagree with scipy by more than {TOLERANCE:g}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
