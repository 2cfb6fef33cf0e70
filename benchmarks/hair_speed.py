"""Time hair-strand generation and the batched Bezier conversion the renderer draws.

    python -m curvepatch.benchmarks.hair_speed [--repeats 5]

For 10k and 100k strands of 8 and 16 control points: the median wall time
of ``hair_strands(n, k)`` (growth, knots, validation) and of
``HairStrands.to_bezier_control_points()`` (every span of every strand as
cubic Bezier control points), after one warm-up call each.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from curvepatch.geometry.hair import hair_strands


def median_seconds(call, repeats: int) -> tuple[float, object]:
    result = call()
    seconds = []
    for _ in range(repeats):
        started = time.perf_counter()
        result = call()
        seconds.append(time.perf_counter() - started)
    return statistics.median(seconds), result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m curvepatch.benchmarks.hair_speed", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed repetitions per case")
    args = parser.parse_args(argv)
    print("| strands | points per strand | hair_strands | to_bezier_control_points | Bezier spans |")
    print("|---:|---:|---:|---:|---:|")
    for n in (10_000, 100_000):
        for k in (8, 16):
            grow, strands = median_seconds(lambda: hair_strands(n, k, seed=1), args.repeats)
            convert, spans = median_seconds(strands.to_bezier_control_points, args.repeats)
            print(f"| {n} | {k} | {grow * 1e3:.0f} ms | {convert * 1e3:.0f} ms | {spans.shape[0]} |")
            sys.stdout.flush()
    print()
    print(f"numpy {np.__version__}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
