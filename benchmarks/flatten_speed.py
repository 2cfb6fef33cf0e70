"""Time of one ``BezierCurve.flatten_parameters`` call, this tree against another, same run.

Curves are ``benchmarks.flattening_table.CURVES`` at tolerances 1e-2, 1e-3
and 1e-4. ``--tree DIR`` names an older source tree whose ``geometry``
package is loaded beside this one (under another module name, so both are
timed in one process), e.g. an earlier commit's (docs/curves.md names the
one its numbers compare against)::

    mkdir /tmp/old && git archive <commit> geometry | tar -x -C /tmp/old
    .venv/bin/python -m curvepatch.benchmarks.flatten_speed --tree /tmp/old

Rounds interleave the two trees (old then new on each case, the order
alternating each round) so load on the machine hits both alike; each time
is the median over ``--rounds`` rounds of the mean of ``--calls`` calls.
Prints a markdown table: curve, tolerance, old ms, new ms, new / old and
the segment counts. Without ``--tree`` only this tree is timed.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import time

from curvepatch.benchmarks.flattening_table import CURVES

TOLERANCES = (1e-2, 1e-3, 1e-4)


def load_tree_geometry(tree: str):
    """The ``geometry`` package of source tree ``tree``, imported as module ``old_geometry``."""
    package = os.path.join(tree, "geometry")
    spec = importlib.util.spec_from_file_location(
        "old_geometry", os.path.join(package, "__init__.py"), submodule_search_locations=[package]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules["old_geometry"] = module
    spec.loader.exec_module(module)
    return module


def mean_call_seconds(call, calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        call()
    return (time.perf_counter() - start) / calls


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", help="older source tree holding a geometry/ package to compare against")
    parser.add_argument("--rounds", type=int, default=7, help="interleaved rounds per case (median)")
    parser.add_argument("--calls", type=int, default=20, help="calls per round (mean)")
    args = parser.parse_args(argv)
    old = load_tree_geometry(args.tree) if args.tree else None
    cases = []
    for name, curve in CURVES.items():
        weights = curve.weights if curve.is_rational else None
        old_curve = old.BezierCurve(curve.control_points, weights) if old else None
        for tolerance in TOLERANCES:
            cases.append((name, tolerance, curve, old_curve))
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    print("| curve | tolerance | old ms | new ms | new / old | segments old / new |")
    print("|---|---:|---:|---:|---:|---:|")
    ratios = []
    for name, tolerance, curve, old_curve in cases:
        new_call = lambda: curve.flatten_parameters(tolerance)  # noqa: E731
        old_call = (lambda: old_curve.flatten_parameters(tolerance)) if old_curve is not None else None
        new_call()
        if old_call:
            old_call()
        new_times, old_times = [], []
        for round_index in range(args.rounds):
            order = [("new", new_call), ("old", old_call)]
            if round_index % 2:
                order.reverse()
            for which, call in order:
                if call is None:
                    continue
                (new_times if which == "new" else old_times).append(mean_call_seconds(call, args.calls))
        new_ms = 1e3 * statistics.median(new_times)
        new_segments = curve.flatten_parameters(tolerance).size - 1
        if old_call:
            old_ms = 1e3 * statistics.median(old_times)
            old_segments = old_curve.flatten_parameters(tolerance).size - 1
            ratios.append(new_ms / old_ms)
            print(f"| {name} | {tolerance:g} | {old_ms:.3f} | {new_ms:.3f} | {new_ms / old_ms:.2f} "
                  f"| {old_segments} / {new_segments} |", flush=True)
        else:
            print(f"| {name} | {tolerance:g} | - | {new_ms:.3f} | - | - / {new_segments} |", flush=True)
    if ratios:
        print(f"\nnew / old: median {statistics.median(ratios):.2f}, min {min(ratios):.2f}, max {max(ratios):.2f}; "
              f"load average at end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
