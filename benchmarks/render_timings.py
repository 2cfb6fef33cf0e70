"""Offscreen render times of ``renderer.render`` per scene and pipeline (the numbers in docs/rendering.md).

For each scene (the built-in ``demo``, ``curves`` and ``hair`` and the Utah teapot
``--patches`` scene) and each pipeline, it renders once to warm up (shader
compilation, first tessellation), then ``--repeats`` more times with the
same :class:`renderer.output.offscreen.OffscreenRenderer`. It reports the median
draw + resolve + readback time and the cold first frame. A cold frame needs
a fresh process, so it is measured in a child process per configuration.
A final row renders the demo at 6000 x 4000 (tiles of 2048) to time the
tiled path.

    .venv/bin/python -m curvepatch.benchmarks.render_timings [--width 1280 --height 800 --samples 4 --repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

PIPELINES = ("tessellation", "compute", "cpu")
SCENES = ("demo", "curves", "hair", "teapot")


def _scene(name: str):
    from curvepatch.renderer.scene.builtin import load_example, tea_set_scene

    return tea_set_scene("teapot") if name == "teapot" else load_example(name)


def _measure(scene_name: str, pipeline: str, width: int, height: int, samples: int, repeats: int) -> dict:
    from curvepatch.renderer.output.offscreen import OffscreenRenderer

    start = time.perf_counter()
    scene = _scene(scene_name)
    with OffscreenRenderer(scene, width, height, samples, pipeline, backend="egl") as offscreen:
        camera = offscreen.camera()
        offscreen.render(camera)
        cold = time.perf_counter() - start
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            offscreen.render(camera)
            times.append(time.perf_counter() - t)
        renderer_name = offscreen.info(0.0).renderer
    return {"cold": cold, "warm": statistics.median(times), "renderer": renderer_name}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=800)
    parser.add_argument("--samples", type=int, default=4)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--child", nargs=2, metavar=("SCENE", "PIPELINE"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(_measure(*args.child, args.width, args.height, args.samples, args.repeats)))
        return 0
    rows = []
    for scene_name in SCENES:
        for pipeline in PIPELINES:
            output = subprocess.run(
                [sys.executable, "-m", "curvepatch.benchmarks.render_timings", "--child", scene_name, pipeline,
                 "--width", str(args.width), "--height", str(args.height), "--samples", str(args.samples),
                 "--repeats", str(args.repeats)], check=True, capture_output=True, text=True).stdout
            rows.append((scene_name, pipeline, json.loads(output.strip().splitlines()[-1])))
    renderer_name = rows[0][2]["renderer"]
    load = os.getloadavg()[0]
    print(f"{platform.node()}: {renderer_name}, {os.cpu_count()} cores (1-minute load {load:.1f} when done), "
          f"{args.width}x{args.height}, {args.samples}x MSAA, median of {args.repeats}\n")
    print("| scene | pipeline | first frame (fresh process: compile + first tessellation) | later frames |")
    print("|---|---|---|---|")
    for scene_name, pipeline, result in rows:
        print(f"| {scene_name} | {pipeline} | {result['cold']:.2f} s | {result['warm'] * 1000:.0f} ms |")
    from curvepatch.renderer.output.offscreen import render_with_info

    start = time.perf_counter()
    _, info = render_with_info(_scene("demo"), 6000, 4000, samples=args.samples, backend="egl")
    print(f"\ndemo at 6000x4000 in {info.tiles} tiles: {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
