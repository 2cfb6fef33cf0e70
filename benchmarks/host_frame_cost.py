"""Host (CPU) cost of one frame at the viewer's real-GPU goal scale: 1,024 patches and 100,000 hair strands.

A frame's time on a real GPU is at least the time the host spends preparing
and submitting it, whatever the GPU: Python, numpy planning (split bounds,
uniforms, matrices) and the GL calls themselves. This measures that host
part on any machine, llvmpipe included, so the 60 fps goal of the viewer
issue (16.7 ms a frame) can be checked on the host side without a GPU.

Each frame is one :meth:`OffscreenRenderer.render` of an orbiting camera
(the camera moves every frame, as in an orbit, so every per-frame bound is
recomputed) under :mod:`cProfile`. Host time = the frame's wall time minus
the time inside moderngl's calls (draws, query reads, read-back: on
llvmpipe those include the software GPU's own work, on a real GPU they
return in microseconds). The profiler slows Python down, so host times are
upper bounds. The "per-net split" rows force the tessellation pipeline's
sub-domain decision through the per-net bound (what it did before
:class:`renderer.pipelines.gpu_objects.NetExtent`), for comparison.

    .venv/bin/python -m benchmarks.host_frame_cost [--frames 5] [--size 800x600]

Needs the Utah teapot (``benchmarks.surfaces.teapot_path``: ``CURVEPATCH_TEAPOT`` or ``../shared/data``).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import platform
import pstats
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: The 60 fps frame budget of the viewer issue, milliseconds.
BUDGET_MS = 1000.0 / 60.0


def _patch_scene(directory: Path, copies: int = 32):
    """One patch_set object of ``copies`` teapots (32 patches each) on a grid, from a saved patch file."""
    import geometry
    from renderer.scene import Scene

    from .surfaces import teapot_path

    teapot = geometry.PatchSet.load(teapot_path())
    patches = []
    for k in range(copies):
        row, column = divmod(k, 8)
        offset = np.array([8.0 * column, 6.0 * row, 0.0])
        patches += [geometry.BezierPatch(p.control_net + offset) for p in teapot.patches]
    path = directory / f"teapots-{copies}.txt"
    geometry.PatchSet(patches).save(path)
    scene = Scene()
    scene.add({"type": "patch_set", "path": str(path)})
    return scene


def _hair_scene(strands: int = 100_000):
    from renderer.scene import Scene

    scene = Scene()
    scene.add({"type": "hair", "count": strands})
    return scene


def _is_gl(key) -> bool:
    filename, _, name = key
    return "moderngl" in filename or "glcontext" in filename or "mgl." in name


def measure(scene, pipeline: str, size: tuple[int, int], frames: int, per_net: bool) -> dict:
    """Median frame wall time, host time and GL time (seconds) over ``frames`` orbiting frames."""
    from geometry import Quaternion
    from renderer.offscreen import OffscreenRenderer
    from renderer.pipelines.gpu_objects import GpuPrimitives

    original = GpuPrimitives.screen_subdivisions
    if per_net:
        GpuPrimitives.screen_subdivisions = (
            lambda self, mvp, viewport, tol, cap: -(-self.screen_segments(mvp, viewport, tol) // cap))
    try:
        with OffscreenRenderer(scene, *size, 1, pipeline) as offscreen:
            camera = offscreen.camera()
            offscreen.render(camera)  # build, JIT
            step = np.asarray(Quaternion.from_axis_angle((0.0, 0.0, 1.0), np.radians(2.0)).to_matrix())
            walls, hosts, gls = [], [], []
            for _ in range(frames):
                camera = camera.orbited(step)
                profile = cProfile.Profile()
                start = time.perf_counter()
                profile.enable()
                offscreen.render(camera)
                profile.disable()
                wall = time.perf_counter() - start
                stats = pstats.Stats(profile).stats
                host = sum(tottime for key, (_, _, tottime, _, _) in stats.items() if not _is_gl(key))
                walls.append(wall)
                hosts.append(host)
                gls.append(wall - host)
            drawn = offscreen.last_stats.summary()
    finally:
        GpuPrimitives.screen_subdivisions = original
    return {"wall": statistics.median(walls), "host": statistics.median(hosts), "gl": statistics.median(gls),
            "drawn": drawn}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--size", default="800x600")
    parser.add_argument("--pipelines", nargs="*", default=["tessellation", "compute", "cpu"])
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.lower().split("x"))
    from renderer.offscreen import get_context

    renderer = get_context(None).info["GL_RENDERER"]
    rows = []
    with tempfile.TemporaryDirectory() as directory:
        scenes = [("1,024 patches (one patch set: 32 teapots)", lambda: _patch_scene(Path(directory))),
                  ("100,000 hair strands (700,000 spans)", _hair_scene)]
        for label, make in scenes:
            for pipeline in args.pipelines:
                for per_net in ((False, True) if pipeline == "tessellation" else (False,)):
                    result = measure(make(), pipeline, (width, height), args.frames, per_net)
                    rows.append((label, pipeline + (", per-net split (before)" if per_net else ""), result))
                    print(f"done: {label}, {pipeline}{' per-net' if per_net else ''}", file=sys.stderr, flush=True)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"host cost per frame, {width}x{height}, 1 sample, camera orbiting 2 degrees a frame; median of "
          f"{args.frames} frames; GL: {renderer}; {platform.machine()} with {os.cpu_count()} cores, load average "
          f"{load:.1f} at the end\n")
    print("| scene | pipeline | drawn | host ms (profiled, upper bound) | 60 fps budget ms | host-bound fps ceiling "
          "| in GL calls ms (this GL) | frame ms (this GL) |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for label, pipeline, r in rows:
        host_ms = r["host"] * 1e3
        print(f"| {label} | {pipeline} | {r['drawn']} | {host_ms:.2f} | {BUDGET_MS:.1f} | {1e3 / host_ms:.0f} | "
              f"{r['gl'] * 1e3:.0f} | {r['wall'] * 1e3:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
