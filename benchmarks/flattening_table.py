"""Segments needed to draw test curves within a tolerance: uniform sampling, adaptive flattening, the greedy fewest, Wang's formula.

Run: ``.venv/bin/python -m curvepatch.benchmarks.flattening_table`` (or ``python benchmarks/flattening_table.py``).
Prints a markdown table. For each curve and tolerance:

* uniform: the smallest ``n`` whose uniform polyline ``curve.sample(n + 1)``
  meets the tolerance, found by scanning ``n = 1, 2, ...`` (the error is not
  monotone in ``n``, so no bisection);
* adaptive: ``curve.flatten(tolerance)``;
* greedy (fewest): furthest-reach chords with vertices on the curve
  (``benchmarks.curves.greedy_flatten_parameters``, the bench's reference for
  the fewest segments), and adaptive / greedy, the goal being <= 1.2;
* Wang: ``segments_for_tolerance(curve, tolerance)`` (for rational curves the
  quotient-rule bound documented in geometry/flatten.py, marked *).

The same columns' ratio is then summarized over ``RANDOM_CURVES`` random
curves (polynomial, positive and mixed weights), the worst cases listed.

Every error is measured the same way: ``polyline_deviation`` with the
vertices' parameters (the distance from ``C(t)`` to the segment that spans
``t``), sampled at 20,001 uniform parameters plus 8 per segment. All curves
span about one to two units.
"""

from __future__ import annotations


import numpy as np

from curvepatch.benchmarks.curves import greedy_flatten_parameters
from curvepatch.geometry import BezierCurve, GeometryError, circle, polyline_deviation, segments_for_tolerance

SAMPLES = 20001
TOLERANCES = (1e-2, 1e-3, 1e-4)
#: Random curves beside the named ones: how many, their seed, and their tolerances.
RANDOM_CURVES = 30
RANDOM_SEED = 7
RANDOM_TOLERANCES = (1e-2, 1e-3)

QUADRATIC = [[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]]
CURVES = {
    "quadratic arch": BezierCurve(QUADRATIC),
    "cubic S (inflection)": BezierCurve([[0, 0], [1, 1], [1, -1], [2, 0]]),
    "cubic cusp": BezierCurve([[0, 0], [1, 1], [0, 1], [1, 0]]),
    "cubic loop": BezierCurve([[0, 0], [2, 1], [-1, 1], [1, 0]]),
    "cubic, coincident P0 = P1": BezierCurve([[0, 0], [0, 0], [1, 1], [2, 0]]),
    "degree 7, straight run then a curl": BezierCurve(
        [[0, 0], [0.4, 0], [0.8, 0], [1.2, 0], [1.6, 0], [2, 0], [2, 0.5], [1.5, 0.5]]
    ),
    "quintic": BezierCurve([[0, 0], [0.5, 1], [1, -1], [1.5, 1], [2, -1], [2.5, 0]]),
    "quarter circle (rational)": circle([0.0, 0.0], 1.0)[0],
    "rational w1 = -0.5": BezierCurve(QUADRATIC, [1.0, -0.5, 1.0]),
}


def uniform_error(curve, n: int) -> float:
    t = np.linspace(0.0, 1.0, n + 1)
    return polyline_deviation(curve, curve.evaluate(t), t, samples=SAMPLES)


def smallest_uniform(curve, tolerance: float) -> tuple[int, float]:
    n = 1
    while True:
        error = uniform_error(curve, n)
        if error <= tolerance:
            return n, error
        n += 1


def measure() -> list[dict]:
    rows = []
    for name, curve in CURVES.items():
        for tolerance in TOLERANCES:
            uniform_n, uniform_err = smallest_uniform(curve, tolerance)
            t = curve.flatten_parameters(tolerance)
            adaptive_err = polyline_deviation(curve, curve.evaluate(t), t, samples=SAMPLES)
            greedy_t = greedy_flatten_parameters(curve, tolerance)
            greedy_err = polyline_deviation(curve, curve.evaluate(greedy_t), greedy_t, samples=SAMPLES)
            wang_n = segments_for_tolerance(curve, tolerance)
            rows.append(
                {
                    "curve": name,
                    "rational": curve.is_rational,
                    "tolerance": tolerance,
                    "uniform": (uniform_n, uniform_err),
                    "adaptive": (t.size - 1, adaptive_err),
                    "greedy": (greedy_t.size - 1, greedy_err),
                    "wang": (wang_n, uniform_error(curve, wang_n)),
                }
            )
    return rows


def random_curves() -> list[tuple[str, BezierCurve]]:
    """Degree 2-7 curves with control points in [-1, 1]^2; every third polynomial, positive or mixed weights."""
    rng = np.random.default_rng(RANDOM_SEED)
    curves = []
    for index in range(RANDOM_CURVES):
        degree = int(rng.integers(2, 8))
        points = rng.uniform(-1.0, 1.0, (degree + 1, 2))
        kind = ("polynomial", "positive weights", "mixed weights")[index % 3]
        weights = None
        if kind == "positive weights":
            weights = rng.uniform(0.2, 3.0, degree + 1)
        elif kind == "mixed weights":
            weights = np.concatenate([[1.0], rng.uniform(-0.4, 2.0, degree - 1), [1.0]])
        try:
            curve = BezierCurve(points, weights)
        except GeometryError:  # a mixed denominator with a root on [0, 1]: keep the points
            curve, kind = BezierCurve(points), "polynomial"
        curves.append((f"random {index}: degree {degree}, {kind}", curve))
    return curves


def random_ratios() -> list[tuple[float, str, float, int, int, float]]:
    """``(adaptive / greedy, curve, tolerance, adaptive, greedy, adaptive error / tolerance)`` per random case."""
    cases = []
    for name, curve in random_curves():
        for tolerance in RANDOM_TOLERANCES:
            t = curve.flatten_parameters(tolerance)
            greedy = greedy_flatten_parameters(curve, tolerance).size - 1
            error = polyline_deviation(curve, curve.evaluate(t), t, samples=SAMPLES) / tolerance
            cases.append(((t.size - 1) / greedy, name, tolerance, t.size - 1, greedy, error))
    return cases


def markdown(rows: list[dict]) -> str:
    lines = [
        "| curve | tolerance | uniform (smallest n) | adaptive flatten | greedy (fewest) | adaptive / greedy "
        "| Wang's formula |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]

    def cell(entry, tolerance):
        n, error = entry
        return f"{n} ({error / tolerance:.2f})"

    for row in rows:
        tol = row["tolerance"]
        mark = "*" if row["rational"] else ""
        lines.append(
            f"| {row['curve']} | {tol:g} | {cell(row['uniform'], tol)} | {cell(row['adaptive'], tol)} "
            f"| {cell(row['greedy'], tol)} | {row['adaptive'][0] / row['greedy'][0]:.2f} "
            f"| {cell(row['wang'], tol)}{mark} |"
        )
    return "\n".join(lines)


def main() -> None:
    print(
        "Segments to stay within the tolerance; in parentheses the measured max error as a fraction of the "
        "tolerance.\n* rational curve: the quotient-rule bound of geometry/flatten.py, not Wang's formula.\n"
    )
    rows = measure()
    print(markdown(rows))
    ratios = [row["adaptive"][0] / row["greedy"][0] for row in rows]
    worst = max(row["adaptive"][1] / row["tolerance"] for row in rows)
    print(
        f"\nadaptive / greedy over {len(rows)} rows: median {float(np.median(ratios)):.2f}, "
        f"max {max(ratios):.2f}; adaptive's largest measured error {worst:.3f} of the tolerance"
    )
    cases = random_ratios()
    ratios = np.array([case[0] for case in cases])
    print(
        f"\n{RANDOM_CURVES} random curves (seed {RANDOM_SEED}) at tolerances {', '.join(map(str, RANDOM_TOLERANCES))}: "
        f"adaptive / greedy median {np.median(ratios):.2f}, 90th percentile {np.percentile(ratios, 90):.2f}, "
        f"max {ratios.max():.2f}; largest measured error {max(case[5] for case in cases):.3f} of the tolerance. "
        "Worst cases:"
    )
    for ratio, name, tolerance, adaptive, greedy, _ in sorted(cases, reverse=True)[:5]:
        print(f"- {name}, tolerance {tolerance:g}: {adaptive} against {greedy} ({ratio:.2f})")


if __name__ == "__main__":
    main()
