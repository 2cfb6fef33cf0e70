"""Evaluation error of de Casteljau vs the direct Bernstein sum at high degree, against exact arithmetic.

Run: ``.venv/bin/python -m curvepatch.benchmarks.bezier_precision`` (or ``python benchmarks/bezier_precision.py``).
Prints a markdown table. For each degree, random control points in [-1, 1]^2
(``SETS`` sets, seeded) are evaluated at ``PARAMS`` random ``t`` in [0, 1] by
``BezierCurve.evaluate`` with ``method="de_casteljau"`` and ``"bernstein"``,
and, for reference, by the power basis (coefficients
``a_k = C(n, k) sum_i (-1)^(k-i) C(k, i) P_i`` computed in float64, then
Horner), the "direct evaluation of polynomials": simple and fast, but not numerically stable. The
reference is the exact Bernstein sum in ``fractions.Fraction`` of the same
float inputs. Errors are ``max |P_float - P_exact|`` (Euclidean) in units of
float64 epsilon (2.2e-16); every curve value has norm <= sqrt(2).
Timings: the fastest of 7 runs of evaluating 100,000 parameters (the
minimum is the least disturbed by other load on a shared machine).
"""

from __future__ import annotations

import time
from fractions import Fraction
from math import comb

import numpy as np

from curvepatch.geometry import BezierCurve

DEGREES = (3, 5, 10, 20, 30)
SETS = 4
PARAMS = 250
TIMED_POINTS = 100_000
EPS = float(np.finfo(np.float64).eps)


def exact_values(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Exact Bernstein sum at each ``t`` (Fractions), rounded once to float64 at the end."""
    n = points.shape[0] - 1
    coordinates = [[Fraction(float(x)) for x in column] for column in points.T]
    out = np.empty((t.size, points.shape[1]))
    for k, tk in enumerate(t):
        s = Fraction(float(tk))
        basis = [comb(n, i) * s**i * (1 - s) ** (n - i) for i in range(n + 1)]
        for j, column in enumerate(coordinates):
            out[k, j] = float(sum(b * c for b, c in zip(basis, column)))
    return out


def power_basis_values(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Float64 conversion to the power basis, then Horner's rule."""
    n = points.shape[0] - 1
    coefficients = np.array(
        [comb(n, k) * sum((-1) ** (k - i) * comb(k, i) * points[i] for i in range(k + 1)) for k in range(n + 1)]
    )
    result = np.broadcast_to(coefficients[-1], (t.size, points.shape[1])).copy()
    for k in range(n - 1, -1, -1):
        result = result * t[:, None] + coefficients[k]
    return result


def fastest_seconds(call, repeats: int = 7) -> float:
    call()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return min(times)


def measure() -> list[dict]:
    rng = np.random.default_rng(20261212)
    rows = []
    for degree in DEGREES:
        errors = {"de_casteljau": 0.0, "bernstein": 0.0, "power": 0.0}
        for _ in range(SETS):
            points = rng.uniform(-1, 1, (degree + 1, 2))
            t = rng.uniform(0, 1, PARAMS)
            curve = BezierCurve(points)
            exact = exact_values(points, t)
            got = {
                "de_casteljau": curve.evaluate(t, method="de_casteljau"),
                "bernstein": curve.evaluate(t, method="bernstein"),
                "power": power_basis_values(points, t),
            }
            for name, values in got.items():
                errors[name] = max(errors[name], float(np.max(np.linalg.norm(values - exact, axis=1))))
        curve = BezierCurve(rng.uniform(-1, 1, (degree + 1, 2)))
        t = rng.uniform(0, 1, TIMED_POINTS)
        rows.append(
            {
                "degree": degree,
                "errors": {name: value / EPS for name, value in errors.items()},
                "seconds": {
                    name: fastest_seconds(lambda name=name: curve.evaluate(t, method=name))
                    for name in ("de_casteljau", "bernstein")
                },
            }
        )
    return rows


def markdown(rows: list[dict]) -> str:
    lines = [
        "| degree | de Casteljau max error | Bernstein sum max error | power basis + Horner max error "
        "| de Casteljau time / 1e5 pts | Bernstein time / 1e5 pts |",
        "| ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for row in rows:
        e, s = row["errors"], row["seconds"]
        lines.append(
            f"| {row['degree']} | {e['de_casteljau']:.3g} eps | {e['bernstein']:.3g} eps | {e['power']:.3g} eps "
            f"| {s['de_casteljau'] * 1e3:.3g} ms | {s['bernstein'] * 1e3:.3g} ms |"
        )
    return "\n".join(lines)


def main() -> None:
    print(
        f"Bezier evaluation error vs exact Fraction arithmetic ({SETS} random 2D control polygons in [-1, 1] x "
        f"{PARAMS} random t per degree; eps = 2.2e-16)\n"
    )
    print(markdown(measure()))


if __name__ == "__main__":
    main()
