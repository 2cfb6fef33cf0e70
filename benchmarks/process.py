"""Whole-process workloads: GPU memory and peak RSS (8), start-up phases of ``curvepatch render`` (9)."""

from __future__ import annotations

import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .harness import BenchContext, Section, TableRow, sized, workload
from .report import format_seconds

#: Bytes of the teapot's control points as the tessellation pipeline needs them: 32 patches x 16 x vec3 float32.
TEAPOT_CONTROL_POINT_BYTES = 32 * 16 * 3 * 4


class UploadCounter:
    """Bytes passed to ``Context.buffer`` (data or reserve) and ``Buffer.write`` while active."""

    def __init__(self):
        self.bytes = 0
        self.buffers = 0
        self.largest = 0

    @contextlib.contextmanager
    def active(self):
        import moderngl

        original_buffer, original_write = moderngl.Context.buffer, moderngl.Buffer.write
        counter = self

        def buffer(ctx, data=None, *, reserve=0, dynamic=False):
            size = memoryview(data).nbytes if data is not None else int(reserve)
            counter.bytes += size
            counter.buffers += 1
            counter.largest = max(counter.largest, size)
            return original_buffer(ctx, data, reserve=reserve, dynamic=dynamic)

        def write(buf, data, offset=0):
            size = memoryview(data).nbytes
            counter.bytes += size
            counter.largest = max(counter.largest, size)
            return original_write(buf, data, offset)

        moderngl.Context.buffer, moderngl.Buffer.write = buffer, write
        try:
            yield self
        finally:
            moderngl.Context.buffer, moderngl.Buffer.write = original_buffer, original_write


def _not_blank(image: np.ndarray) -> bool:
    """Some pixel differs from the top-left one (the background)."""
    return bool(np.any(image.reshape(-1, image.shape[-1]) != image[0, 0]))


#: Runs ``argv[1:]`` and prints its peak RSS (KiB). Linux copies a parent's memory high-water mark
#: into a child at fork and keeps it across exec, so a child of this (large) benchmark process would
#: report the benchmark's own peak; the grandchild of this small wrapper reports its own.
_PEAK_RSS_WRAPPER = (
    "import os, sys\n"
    "pid = os.spawnv(os.P_NOWAIT, sys.argv[1], sys.argv[1:])\n"
    "_, status, usage = os.wait4(pid, 0)\n"
    "print(usage.ru_maxrss)\n"
    "sys.exit(os.waitstatus_to_exitcode(status))\n"
)


def _run_render_process(
    arguments: list[str], cwd: str, env: dict | None = None, peak_rss: bool = False
) -> tuple[int, float, int, str]:
    """Run ``curvepatch render ARGS`` in a fresh process: (exit status, wall seconds, peak RSS bytes, stderr).

    With ``peak_rss`` it runs under :data:`_PEAK_RSS_WRAPPER` (then the wall time includes the
    wrapper's own Python start-up); without, the peak is reported as 0.
    """
    command = [sys.executable, "-m", "curvepatch.renderer.cli", "render", *arguments]
    if peak_rss:
        command = [sys.executable, "-c", _PEAK_RSS_WRAPPER, *command]
    t0 = time.perf_counter()
    completed = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    lines = completed.stdout.split()
    peak = int(lines[-1]) * 1024 if peak_rss and lines and lines[-1].isdigit() else 0
    return completed.returncode, wall, peak, completed.stderr


@workload("memory", 8, "Memory: GPU upload for the teapot, peak RSS of curvepatch render")
def memory(ctx: BenchContext) -> Section:
    from curvepatch.renderer.output.offscreen import render
    from curvepatch.renderer.scene.builtin import tea_set_scene
    from curvepatch.renderer.scene.scene import PIPELINES

    section = Section("memory", "Memory: GPU upload for the teapot, peak RSS of curvepatch render")
    side = sized(ctx, 256, 1024)
    scene = tea_set_scene("teapot")
    for pipeline in PIPELINES:
        render(scene, side, side, 1, pipeline)  # context, programs and caches exist before counting
        counter = UploadCounter()
        with counter.active():
            image = render(scene, side, side, 1, pipeline)
        section.rows.append(
            TableRow(
                {
                    "what": f"teapot, {pipeline} pipeline, {side}x{side}",
                    "bytes uploaded": counter.bytes,
                    "buffers created": counter.buffers,
                    "largest upload": counter.largest,
                    "vs control points": f"{counter.bytes / TEAPOT_CONTROL_POINT_BYTES:.1f}x",
                },
                {"rendered a non-blank image": _not_blank(image)},
            )
        )
    with tempfile.TemporaryDirectory(prefix="curvepatch-bench-") as folder:
        output = str(Path(folder) / "demo.png")
        arguments = ["-o", output] + (["--width", "640", "--height", "400"] if ctx.quick else [])
        status, _, peak, stderr = _run_render_process(arguments, os.getcwd(), peak_rss=True)
        values = {
            "what": "curvepatch render (demo)" + (" at 640x400" if ctx.quick else ""),
            "peak RSS": f"{peak / 2**20:.0f} MiB",
        }
        if status:
            values["error"] = stderr.strip().splitlines()[-1] if stderr.strip() else f"exit status {status}"
        section.rows.append(
            TableRow(
                values,
                {"exit status 0": status == 0, "PNG written": Path(output).is_file(), "peak RSS reported": peak > 0},
            )
        )
    section.notes += [
        f"Bytes uploaded: everything passed to Context.buffer / Buffer.write during one render (after a warm-up "
        f"render), uniform blocks and screen quads included. The teapot's control points alone are "
        f"{TEAPOT_CONTROL_POINT_BYTES} B (32 x 16 x vec3 float32). Same scene settings (tolerance_px) for every "
        "pipeline, so the cpu pipeline's mesh is at the density the tessellation pipeline draws.",
        "Peak RSS: ru_maxrss (os.wait4) of a fresh `curvepatch render` of the built-in demo, started from a "
        "small wrapper process (a direct child would inherit this benchmark process's own high-water mark).",
    ]
    return section


#: Environment that turns Mesa's on-disk shader cache off (a cold compile in every process).
MESA_CACHE_OFF = {"MESA_SHADER_CACHE_DISABLE": "true"}
#: Phases of benchmarks/startup_probe.py, in order, with the interpreter start measured from outside.
PHASES = ("interpreter", "import", "scene", "context", "compile", "render", "write")


def _startup_row(folder: str, label: str, pipeline: str, runs: int, size: list[str], env_extra: dict) -> TableRow:
    env = {**os.environ, **env_extra}
    walls, probes, succeeded = [], [], []
    for run in range(runs):
        output = str(Path(folder) / f"demo-{label}-{run}.png")
        status, wall, _, _ = _run_render_process(["-o", output, "--pipeline", pipeline, *size], os.getcwd(), env)
        walls.append(wall)
        succeeded.append(status == 0 and Path(output).is_file())
        probe_out = str(Path(folder) / f"probe-{label}-{run}.json")
        probe = [sys.executable, "-m", "curvepatch.benchmarks.startup_probe", probe_out, "--pipeline", pipeline, *size]
        t0 = time.perf_counter()
        completed = subprocess.run(probe, cwd=os.getcwd(), env=env, capture_output=True, text=True)
        probe_wall = time.perf_counter() - t0
        succeeded.append(completed.returncode == 0)
        if completed.returncode == 0:
            result = json.loads(Path(probe_out).read_text())
            result["phases"]["interpreter"] = probe_wall - result["since_probe_start"] - result["second_render"]
            probes.append(result)
    values = {"run": label, "process wall": format_seconds(statistics.median(walls))}
    if probes:
        phases = {name: statistics.median(p["phases"][name] for p in probes) for name in PHASES}
        total = sum(phases.values())
        for name, seconds in phases.items():
            values[name] = f"{format_seconds(seconds)} ({100 * seconds / total:.0f}%)"
        values["2nd render"] = format_seconds(statistics.median(p["second_render"] for p in probes))
    return TableRow(values, {"render and probe processes succeeded (PNGs written)": all(succeeded)})


@workload("startup", 9, "Start-up: curvepatch render as a whole process, by phase")
def startup(ctx: BenchContext) -> Section:
    from curvepatch.renderer.scene.scene import PIPELINES

    section = Section("startup", "Start-up: curvepatch render as a whole process, by phase")
    runs = sized(ctx, 1, 3)
    size = ["--width", "640", "--height", "400"] if ctx.quick else []
    with tempfile.TemporaryDirectory(prefix="curvepatch-bench-") as folder:
        for pipeline in sized(ctx, PIPELINES[:1], PIPELINES):
            section.rows.append(_startup_row(folder, pipeline, pipeline, runs, size, {}))
        if not ctx.quick:
            default = PIPELINES[0]
            section.rows.append(
                _startup_row(folder, f"{default}, Mesa shader cache off", default, runs, size, MESA_CACHE_OFF)
            )
    section.notes += [
        "process wall: a fresh `python -m curvepatch.renderer.cli render -o demo.png --pipeline P` of the built-in demo"
        f"{' at 640x400' if ctx.quick else ''}, median of {runs}. Phases: benchmarks/startup_probe.py doing the "
        "same steps in its own fresh process: interpreter (Python start-up, measured from outside), import "
        "(numpy, moderngl, renderer), scene (building the demo), context (EGL), compile (time inside "
        "Context.program / compute_shader), render (the rest: GPU data, draw, read-back) and write (PNG "
        "encoding and the atomic write); percentages of their sum.",
        "2nd render: the same render again in the probe's process (programs compiled, caches warm); render "
        "minus 2nd render is one-time cost, which on llvmpipe includes the shader variants Mesa compiles "
        "lazily at the first draw.",
        "Mesa shader cache off (full runs): MESA_SHADER_CACHE_DISABLE=true, so every process compiles from "
        "source; the other rows run with Mesa's on-disk cache as a user gets it (warm after the first run).",
    ]
    return section
