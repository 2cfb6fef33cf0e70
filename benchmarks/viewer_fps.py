"""Frame rate of ``curvepatch view``: the built-in examples and the Utah teapot, per pipeline.

Each configuration (scene x pipeline) opens a viewer window of the given
size and, after warm-up frames, times ``--frames`` frames of each kind
(:meth:`Viewer.run_frames`, the viewer's ``--frames N`` mode):

* moving: the turntable plays, so the camera moves every frame as during an
  orbit, and the viewer draws its motion frames (1 MSAA sample, 4 x the
  tolerance);
* still: the same view redrawn at full quality (the scene's samples and
  tolerance: the frame shown once the motion stops, and the screenshots);
* dragging a point: the first shown control point (``C`` turns them on) is
  dragged a little further each frame: the edit (geometry rebuilt, or a
  warm-started kappa re-solve), the buffer refresh and a motion frame;
* idle redraws: frames drawn by 20 ``step()`` calls with nothing changed
  (the viewer redraws only on change, so 0).

Vsync is off, so a frame takes what drawing, resolving and presenting it
takes. Rounds interleave the configurations, so load on a shared machine
hits them alike; the table gives medians over all rounds (and the 90th
percentile of the moving frames).

Needs a display: run it under Xvfb::

    xvfb-run -a -s "-screen 0 1280x1024x24" .venv/bin/python -m curvepatch.benchmarks.viewer_fps

Options: ``--width/--height`` (default 800 x 600), ``--frames`` per round
(default 12), ``--rounds`` (default 3), ``--scenes`` (names of built-in
examples and ``teapot``; default all), ``--pipelines`` (default all).
"""

from __future__ import annotations

import argparse
import io
import os
import platform
import statistics
import sys
import time


def _scenes(names):
    from curvepatch.geometry import TEA_SET
    from curvepatch.renderer.scene.builtin import builtin_examples, load_example, tea_set_scene

    # "teapot" is the bare teapot scene (no patch boundaries), not the tea set's example scenes.
    available = [*(name for name in builtin_examples() if name not in TEA_SET), "teapot"]
    for name in names or available:
        if name not in available:
            raise SystemExit(f"--scenes: unknown scene {name!r}; choose from {', '.join(available)}")
        yield name, (lambda: tea_set_scene("teapot")) if name == "teapot" else (lambda n=name: load_example(n))


def measure(make_scene, pipeline: str, width: int, height: int, frames: int):
    """Seconds of ``frames`` turntable frames (a moving view) and of ``frames`` redraws of a still view
    (full quality), frames drawn while idle, the last draw's stats, the GL renderer."""
    from curvepatch.renderer.viewer import Viewer
    from curvepatch.renderer.viewer.quality import REFINE_DELAY

    with Viewer(make_scene(), width, height, pipeline=pipeline, vsync=False, out=io.StringIO()) as viewer:
        viewer.run_frames(3)  # warm-up: shader compilation, first tessellation
        viewer.turntable = True
        viewer.run_frames(2)
        moving = viewer.run_frames(frames)
        viewer.turntable = False
        still = viewer.run_frames(frames)
        time.sleep(REFINE_DELAY)
        viewer.step()
        before = viewer.frames
        for _ in range(20):
            viewer.step()
        return moving, still, viewer.frames - before, viewer.stats, str(viewer.ctx.info["GL_RENDERER"])


def measure_drag(make_scene, pipeline: str, width: int, height: int, frames: int) -> list[float] | None:
    """Seconds per frame while a control point is dragged (each frame applies the edit and redraws);
    None when the scene has no editable points. Control points are turned on with the ``C`` toggle."""
    import glfw

    from curvepatch.renderer.viewer import SyntheticInput, Viewer
    from curvepatch.renderer.viewer.editing import world_points

    with Viewer(make_scene(), width, height, pipeline=pipeline, vsync=False, out=io.StringIO()) as viewer:
        events = SyntheticInput(viewer, step=False)
        if not viewer.editor.editable():
            events.key(glfw.KEY_C)
        editable = viewer.editor.editable()
        if not editable:
            return None
        viewer.run_frames(3)
        obj = viewer.scene.objects[editable[0]]
        x, y = viewer.camera().project(world_points(obj)[:1], *viewer.framebuffer_size)[0, :2]
        events.move(x, y)
        events.press()
        seconds = []
        for k in range(frames):
            events.move(x + 2.0 * (k + 1), y + 1.0 * (k + 1))
            start = time.perf_counter()
            viewer.step()
            seconds.append(time.perf_counter() - start)
        events.release()
        return seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=800)
    parser.add_argument("--height", type=int, default=600)
    parser.add_argument("--frames", type=int, default=12)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--scenes", nargs="*")
    parser.add_argument("--pipelines", nargs="*")
    args = parser.parse_args(argv)
    if not os.environ.get("DISPLAY"):
        print("viewer_fps: no display; run under Xvfb: xvfb-run -a .venv/bin/python -m curvepatch.benchmarks.viewer_fps",
              file=sys.stderr)
        return 2
    from curvepatch.renderer.viewer import available_pipelines

    pipelines = args.pipelines or available_pipelines()
    scenes = list(_scenes(args.scenes))
    results: dict = {}
    renderer_name = "?"
    for round_index in range(args.rounds):
        for name, make_scene in scenes:
            for pipeline in pipelines:
                moving, still, idle, stats, renderer_name = measure(make_scene, pipeline, args.width, args.height, args.frames)
                entry = results.setdefault((name, pipeline), {"moving": [], "still": [], "idle": 0, "stats": stats,
                                                              "drag": []})
                entry["moving"].extend(moving)
                entry["still"].extend(still)
                entry["idle"] = max(entry["idle"], idle)
                drag = measure_drag(make_scene, pipeline, args.width, args.height, args.frames)
                if drag is not None:
                    entry["drag"].extend(drag)
        print(f"round {round_index + 1}/{args.rounds} done", file=sys.stderr, flush=True)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"viewer frame rate, {args.width}x{args.height} window, vsync off; "
          f"{args.rounds} rounds x {args.frames} frames; {renderer_name}; {platform.machine()} with "
          f"{os.cpu_count()} cores, load average {load:.1f} at the end\n")
    print("| scene | pipeline | drawn per frame | moving: median ms (fps) | moving: p90 ms | still, full quality: "
          "median ms (fps) | dragging a point: median ms | idle redraws |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for (name, pipeline), entry in results.items():
        moving = sorted(entry["moving"])
        median = statistics.median(moving)
        p90 = moving[min(len(moving) - 1, int(round(0.9 * (len(moving) - 1))))]
        still = statistics.median(entry["still"])
        drawn = entry["stats"].summary()
        drag = f"{statistics.median(entry['drag']) * 1e3:.0f}" if entry["drag"] else "no editable points"
        print(f"| {name} | {pipeline} | {drawn} | {median * 1e3:.0f} ({1.0 / median:.1f}) | {p90 * 1e3:.0f} | "
              f"{still * 1e3:.0f} ({1.0 / still:.1f}) | {drag} | {entry['idle']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
