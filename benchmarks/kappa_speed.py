"""Time closed kappa-curve solves to convergence; report iterations and the plain iteration's rate.

    python -m curvepatch.benchmarks.kappa_speed [--repeats 15] [--seed 2024]

Inputs: ``n`` points on the unit circle at angles ``2 pi (k + 0.1 u_k) / n``,
``u_k`` uniform in [-1, 1] (well spread, no inflections), for n = 10, 100,
1000, plus the same counts evenly spaced in angle on ``r = 1 + 0.1 cos 3 theta``
(curvature varying monotonically over many points: the kind of input the
reference warns converges slowly). Each case is solved with Newton
polishing (the default) and with the reference's plain iteration alone
(``accelerate=False``), at tolerances 1e-12 and 1e-8, under the default
iteration cap; the table gives the median wall time of the whole
``KappaCurve`` constructor over the repetitions (after one warm-up),
iterations, whether it converged and the final step.

The second table measures the plain iteration's contraction: the geometric
mean of ``step_(k+1) / step_k`` over iterations 50..150 on the jittered
circles (the rate quoted in geometry/kappa.py).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from curvepatch.geometry.kappa import KappaCurve, plain_iteration_steps

SIZES = (10, 100, 1000)
TOLERANCES = (1e-12, 1e-8)


def jittered_circle(n: int, rng: np.random.Generator) -> np.ndarray:
    angles = 2.0 * np.pi * (np.arange(n) + 0.1 * rng.uniform(-1.0, 1.0, n)) / n
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def trefoil_blob(n: int) -> np.ndarray:
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    radius = 1.0 + 0.1 * np.cos(3.0 * theta)
    return np.stack([radius * np.cos(theta), radius * np.sin(theta)], axis=-1)


def timed_solve(points: np.ndarray, tolerance: float, accelerate: bool, repeats: int):
    """Median seconds of ``KappaCurve(points, closed=True, ...)`` and the curve."""
    curve = KappaCurve(points, closed=True, tolerance=tolerance, accelerate=accelerate)
    seconds = []
    for _ in range(repeats):
        started = time.perf_counter()
        curve = KappaCurve(points, closed=True, tolerance=tolerance, accelerate=accelerate)
        seconds.append(time.perf_counter() - started)
    return statistics.median(seconds), curve


def plain_rate(points: np.ndarray, first: int = 50, last: int = 150) -> float:
    """Geometric-mean ratio of consecutive plain-iteration steps over iterations ``first..last``."""
    steps = plain_iteration_steps(points, closed=True, iterations=last + 1)
    if steps.size <= last:
        return 0.0
    if steps[last] == 0.0 or steps[first] == 0.0:
        return 0.0
    return (steps[last] / steps[first]) ** (1.0 / (last - first))


def format_ms(seconds: float) -> str:
    return f"{seconds * 1e3:.2f} ms" if seconds < 1.0 else f"{seconds:.2f} s"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m curvepatch.benchmarks.kappa_speed", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="timed repetitions per case (fewer for 1000 points)")
    parser.add_argument("--seed", type=int, default=2024, help="seed of the angle jitter")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    circles = {n: jittered_circle(n, rng) for n in SIZES}

    print("| input | points | solver | tolerance | median time | iterations | converged | final step |")
    print("|---|---:|---|---:|---:|---:|---|---:|")
    for label, inputs in (("jittered circle", circles), ("r = 1 + 0.1 cos 3t", {n: trefoil_blob(n) for n in SIZES})):
        for n, points in inputs.items():
            for accelerate in (True, False):
                for tolerance in TOLERANCES:
                    repeats = args.repeats if n < 1000 else max(1, args.repeats // 5)
                    seconds, curve = timed_solve(points, tolerance, accelerate, repeats)
                    solver = "Newton-polished" if accelerate else "plain (reference)"
                    print(
                        f"| {label} | {n} | {solver} | {tolerance:.0e} | {format_ms(seconds)} | "
                        f"{curve.iterations} | {'yes' if curve.converged else 'no'} | {curve.final_step:.1e} |"
                    )
            sys.stdout.flush()
    print()
    print("| jittered circle, points | plain-iteration step ratio (iterations 50..150) |")
    print("|---:|---:|")
    for n in (10, 30, 100):
        print(f"| {n} | {plain_rate(jittered_circle(n, np.random.default_rng(args.seed))):.4f} |")
    print()
    print(f"cap {KappaCurve(circles[10], closed=True).max_iterations} iterations; numpy {np.__version__}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
