"""What the frame's bookkeeping costs: the primitives queries behind the draw stats, and the captions.

For each scene and pipeline, frames of two variants alternate on one GL
context, so load from other processes hits both alike; the table gives the
median of each and their ratio (the numbers quoted in docs/rendering.md):

* ``queries``: the normal frame (a ``GL_PRIMITIVES_GENERATED`` query around
  each object's draw, read once the frame is drawn) against the same frame
  with :meth:`PrimitiveCounter.count` replaced by a plain draw;
* ``captions``: the scene with its labels against a copy whose labels are
  removed (two renderers, one per scene).

    .venv/bin/python -m curvepatch.benchmarks.render_overheads [--frames 8 --width 1280 --height 800]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

SCENES = ("demo", "curves")
PIPELINES = ("tessellation", "compute", "cpu")


def _alternate(render_a, render_b, frames: int) -> tuple[float, float]:
    """Median seconds of ``render_a`` and ``render_b``, called alternately ``frames`` times each."""
    render_a(), render_b()  # warm-up
    times_a, times_b = [], []
    for _ in range(frames):
        for render, times in ((render_a, times_a), (render_b, times_b)):
            start = time.perf_counter()
            render()
            times.append(time.perf_counter() - start)
    return statistics.median(times_a), statistics.median(times_b)


def _queries(ctx, scene, pipeline: str, size, frames: int) -> tuple[float, float]:
    from curvepatch.renderer.output.offscreen import OffscreenRenderer
    from curvepatch.renderer.pipelines.counters import PrimitiveCounter

    counted = PrimitiveCounter.count

    def plain(self, draw, strokes):
        draw()

    with OffscreenRenderer(scene, *size, samples=4, pipeline=pipeline, ctx=ctx) as offscreen:
        camera = offscreen.camera()

        def with_queries():
            PrimitiveCounter.count = counted
            offscreen.render(camera)

        def without():
            PrimitiveCounter.count = plain
            try:
                offscreen.render(camera)
            finally:
                PrimitiveCounter.count = counted

        return _alternate(with_queries, without, frames)


def _captions(ctx, name: str, pipeline: str, size, frames: int) -> tuple[float, float]:
    from curvepatch.renderer.output.offscreen import OffscreenRenderer
    from curvepatch.renderer.scene.builtin import load_example

    labelled, bare = load_example(name), load_example(name)
    for obj in bare.objects:
        obj.label = obj.label_json = None
    with OffscreenRenderer(labelled, *size, samples=4, pipeline=pipeline, ctx=ctx) as a, \
            OffscreenRenderer(bare, *size, samples=4, pipeline=pipeline, ctx=ctx) as b:
        camera = a.camera()
        return _alternate(lambda: a.render(camera), lambda: b.render(camera), frames)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=800)
    parser.add_argument("--frames", type=int, default=8)
    args = parser.parse_args(argv)
    from curvepatch.renderer.output.offscreen import get_context
    from curvepatch.renderer.scene.builtin import load_example

    ctx = get_context("egl")
    size = (args.width, args.height)
    print(f"{ctx.info['GL_RENDERER']}, {os.cpu_count()} cores, {args.width}x{args.height}, 4x MSAA, "
          f"median of {args.frames} alternating frames\n")
    print("| scene | pipeline | with queries ms | without ms | ratio | with captions ms | without ms | ratio |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for name in SCENES:
        for pipeline in PIPELINES:
            q_on, q_off = _queries(ctx, load_example(name), pipeline, size, args.frames)
            c_on, c_off = _captions(ctx, name, pipeline, size, args.frames)
            print(f"| {name} | {pipeline} | {q_on * 1e3:.0f} | {q_off * 1e3:.0f} | {q_on / q_off:.2f} | "
                  f"{c_on * 1e3:.0f} | {c_off * 1e3:.0f} | {c_on / c_off:.2f} |", flush=True)
    print(f"\n1-minute load average at the end: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
