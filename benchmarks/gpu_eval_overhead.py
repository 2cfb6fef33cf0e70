"""Host-side overhead of GpuEvaluator, on this tree or another (``--tree``): the numbers in docs/gpu.md.

Times ``evaluate_patches`` on 1, 100 and 10,000 random bicubic patches at a
64 x 64 grid (the ``gpu_eval`` workload's data: ``default_rng(6)``, nets in
[-1, 1]) and ``evaluate_curves`` on 100,000 random cubics at 16 parameters,
float32, warm programs, split with ``benchmarks.gpu.PhaseTimers`` into
upload / compute / read-back / host prep (the rest of the call).

``--tree DIR`` imports ``geometry``, ``renderer`` and ``shaders`` from
another source tree, e.g. an earlier commit's::

    mkdir /tmp/before && git archive <commit> geometry renderer shaders | tar -x -C /tmp/before
    .venv/bin/python -m curvepatch.benchmarks.gpu_eval_overhead --tree /tmp/before
    .venv/bin/python -m curvepatch.benchmarks.gpu_eval_overhead
"""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", help="source tree to import geometry/renderer/shaders from")
    parser.add_argument("--repeats", type=int, default=3, help="timed calls per small case (median; 10,000 patches: 1)")
    args = parser.parse_args(argv)
    from curvepatch.benchmarks.gpu import PhaseTimers

    if args.tree:
        sys.path.insert(0, args.tree)
    import numpy as np

    from curvepatch import renderer
    from curvepatch.geometry import BezierCurve
    from curvepatch.geometry.patch import BezierPatch
    from curvepatch.renderer.gpu.context import create_context
    from curvepatch.renderer.gpu.evaluator import GpuEvaluator

    print(f"tree: {renderer.__file__}")
    gl = create_context()
    evaluator = GpuEvaluator(gl)
    timers = PhaseTimers(gl)
    grid = np.linspace(0.0, 1.0, 64)
    uu, vv = np.meshgrid(grid, grid, indexing="ij")
    u, v = uu.ravel(), vv.ravel()
    rng = np.random.default_rng(6)
    print("| case | total s | host prep s | upload s | compute s | read-back s |")
    print("|---|---|---|---|---|---|")

    def report(name, call, repeats):
        call()  # warm: programs compiled, caches filled
        timers.records.clear()
        with timers.active():
            for _ in range(repeats):
                timers.call(call)()
        phases = timers.medians(skip=0)
        host = max(0.0, phases["total"] - phases["upload"] - phases["compute"] - phases["readback"])
        print(f"| {name} | {phases['total']:.3g} | {host:.3g} | {phases['upload']:.3g} | {phases['compute']:.3g} "
              f"| {phases['readback']:.3g} |", flush=True)

    for count in (1, 100, 10_000):
        patches = [BezierPatch(net) for net in rng.uniform(-1.0, 1.0, (count, 4, 4, 3))]
        report(f"{count} patches x 64x64", lambda: evaluator.evaluate_patches(patches, u, v),
               1 if count >= 10_000 else args.repeats)
        del patches
    curves = [BezierCurve(points) for points in rng.uniform(-1.0, 1.0, (100_000, 4, 3))]
    t = np.linspace(0.0, 1.0, 16)
    report("100,000 cubics x 16", lambda: evaluator.evaluate_curves(curves, t), args.repeats)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
