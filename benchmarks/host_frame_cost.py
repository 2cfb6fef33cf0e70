"""Host (CPU) cost of one frame at the viewer's real-GPU goal scale: 1,024 patches and 100,000 hair strands.

A frame's time on a real GPU is at least the time the host spends preparing
and submitting it, whatever the GPU: Python, numpy planning (split bounds,
uniforms, matrices) and the GL calls themselves. This measures that host
part on any machine, llvmpipe included, so the viewer's 60 fps goal
(16.7 ms a frame) can be checked on the host side without a GPU.

Each frame is one :meth:`OffscreenRenderer.render` of an orbiting camera
(the camera moves every frame, as in an orbit, so every per-frame bound is
recomputed) under :mod:`cProfile`. Host time = the frame's wall time minus
the time inside moderngl's calls (draws, query reads, read-back: on
llvmpipe those include the software GPU's own work, on a real GPU they
return in microseconds). The profiler slows Python down, so host times are
upper bounds. A second set of frames runs with moderngl's draws, dispatches,
blits, read-backs and query reads stubbed out (:func:`_gpu_work_stubbed`):
their wall time is the host's work alone, without the profiler (but also
without the driver's own CPU cost per draw call, microseconds on a real
GPU); the fps ceiling column is 1000 / that. The last column is one frame
whose CPU-planned meshes (compute and cpu pipelines) are all re-planned, as
when the view comes closer than their margin. The "per-net split" rows force the tessellation pipeline's
sub-domain decision through the per-net bound instead of
:class:`renderer.pipelines.control_buffers.NetExtent`'s, for comparison.

    .venv/bin/python -m curvepatch.benchmarks.host_frame_cost [--frames 5] [--size 800x600]
"""

from __future__ import annotations

import argparse
import contextlib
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

#: The viewer's 60 fps frame budget, milliseconds.
BUDGET_MS = 1000.0 / 60.0


def _patch_scene(directory: Path, copies: int = 32):
    """One patch_set object of ``copies`` teapots (32 patches each), laid out as :func:`benchmarks.gpu._teapot_scene`
    lays out its ``copies`` objects, from a saved patch file."""
    from curvepatch import geometry
    from curvepatch.renderer.scene.builtin import patch_file_scene

    teapot = geometry.teapot()
    per_row = int(np.ceil(np.sqrt(copies)))
    patches = []
    for k in range(copies):
        row, column = divmod(k, per_row)
        offset = np.array([8.0 * column, 6.0 * row, 0.0])
        patches += [geometry.BezierPatch(p.control_net + offset) for p in teapot.patches]
    path = directory / f"teapots-{copies}.txt"
    geometry.PatchSet(patches).save(path)
    return patch_file_scene(path)


def _hair_scene(strands: int = 100_000):
    from curvepatch.renderer.scene.scene import Scene

    scene = Scene()
    scene.add({"type": "hair", "count": strands})
    return scene


def _is_gl(key) -> bool:
    filename, _, name = key
    return "moderngl" in filename or "glcontext" in filename or "mgl." in name


def _zero_pixels(framebuffer, viewport=None, components=3, attachment=0, alignment=1, dtype="f1", **_):
    """A stand-in for ``Framebuffer.read``: zero bytes of the size it would return."""
    width, height = (viewport[2], viewport[3]) if viewport is not None else framebuffer.size
    row = width * components * int(dtype[1:])
    return bytes((row + alignment - 1) // alignment * alignment * height)


@contextlib.contextmanager
def _gpu_work_stubbed():
    """moderngl's draws, dispatches, blits, read-backs and query reads turned into no-ops: what a frame
    costs then is the host's work alone (Python, numpy, moderngl's wrappers, uniform and buffer writes;
    not the driver's own cost per draw call)."""
    import moderngl

    stubs = [(moderngl.VertexArray, "render", lambda self, *a, **k: None),
             (moderngl.ComputeShader, "run", lambda self, *a, **k: None),
             (moderngl.Context, "copy_framebuffer", lambda self, *a, **k: None),
             (moderngl.Framebuffer, "read_into", lambda self, *a, **k: None),
             (moderngl.Framebuffer, "read", _zero_pixels),
             (moderngl.Query, "primitives", property(lambda self: 0))]
    saved = [(cls, name, cls.__dict__[name]) for cls, name, _ in stubs]
    try:
        for cls, name, stub in stubs:
            setattr(cls, name, stub)
        yield
    finally:
        for cls, name, original in saved:
            setattr(cls, name, original)


def _replan_seconds(offscreen, camera) -> float | None:
    """Wall seconds of one frame whose CPU-planned meshes (compute and cpu pipelines) are all re-planned, as
    when the view comes closer than their margin; ``None`` for the tessellation pipeline (nothing planned)."""
    from curvepatch.renderer.pipelines.planning import PlannedDrawable

    planned = [drawable for drawable in offscreen.renderer.drawables() if isinstance(drawable, PlannedDrawable)]
    if not planned:
        return None
    for drawable in planned:
        drawable.built = None
    start = time.perf_counter()
    offscreen.render(camera)
    return time.perf_counter() - start


def measure(scene, pipeline: str, size: tuple[int, int], frames: int, per_net: bool) -> dict:
    """Median frame wall time, host time and GL time (seconds) over ``frames`` orbiting frames."""
    from curvepatch.geometry import Quaternion
    from curvepatch.renderer.output.offscreen import OffscreenRenderer
    from curvepatch.renderer.pipelines.control_buffers import GpuPrimitives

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
            replan = _replan_seconds(offscreen, camera)
            stubbed = []
            with _gpu_work_stubbed():
                for _ in range(frames):
                    camera = camera.orbited(step)
                    start = time.perf_counter()
                    offscreen.render(camera)
                    stubbed.append(time.perf_counter() - start)
    finally:
        GpuPrimitives.screen_subdivisions = original
    return {"wall": statistics.median(walls), "host": statistics.median(hosts), "gl": statistics.median(gls),
            "stubbed": statistics.median(stubbed), "drawn": drawn, "replan": replan}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--size", default="800x600")
    parser.add_argument("--pipelines", nargs="*", default=["tessellation", "compute", "cpu"])
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.lower().split("x"))
    from curvepatch.renderer.output.offscreen import get_context

    from .gpu import _teapot_scene

    renderer = get_context(None).info["GL_RENDERER"]
    print(f"host cost per frame, {width}x{height}, 1 sample, camera orbiting 2 degrees a frame; median of "
          f"{args.frames} frames; GL: {renderer}; {platform.machine()} with {os.cpu_count()} cores\n")
    print("| scene | pipeline | drawn | host ms, GPU work stubbed | host ms, profiled | 60 fps budget ms "
          "| host-bound fps ceiling | in GL calls ms (this GL) | frame ms (this GL) | re-planned frame ms (this GL) |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|", flush=True)
    with tempfile.TemporaryDirectory() as directory:
        scenes = [("1,024 patches (one patch set: 32 teapots)", lambda: _patch_scene(Path(directory))),
                  ("1,024 patches as 32 objects (one per teapot)", lambda: _teapot_scene(32)),
                  ("100,000 hair strands (700,000 spans)", _hair_scene)]
        for label, make in scenes:
            for pipeline in args.pipelines:
                compare = pipeline == "tessellation" and "objects" not in label
                for per_net in ((False, True) if compare else (False,)):
                    r = measure(make(), pipeline, (width, height), args.frames, per_net)
                    host_ms = r["host"] * 1e3
                    name = pipeline + (", per-net split (before)" if per_net else "")
                    # Rows print as they finish, so a run stopped by a timeout keeps what it measured.
                    stubbed_ms = r["stubbed"] * 1e3
                    replan = "-" if r["replan"] is None else f"{r['replan'] * 1e3:.0f}"
                    print(f"| {label} | {name} | {r['drawn']} | {stubbed_ms:.2f} | {host_ms:.2f} | {BUDGET_MS:.1f} | "
                          f"{1e3 / stubbed_ms:.0f} | {r['gl'] * 1e3:.0f} | {r['wall'] * 1e3:.0f} | {replan} |", flush=True)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"\n_load average at the end: {load:.1f}_")
    return 0


if __name__ == "__main__":
    sys.exit(main())
