"""GPU workloads: compute-shader evaluation (6) and rendering (7).

They run on whatever GL 4.3 context ``renderer.gpu.context.create_context`` gives
(Mesa llvmpipe on the CI-class machines, a real GPU under
``benchmarks/gpu-run.sh``); the context's renderer string is printed with the
tables, so a software run is never mistaken for a GPU one.
"""

from __future__ import annotations

import contextlib
import statistics
import time

import numpy as np

from .harness import BenchContext, Section, TableRow, measure_interleaved, relative_error, sized, workload
from .report import format_rate, format_seconds

#: Agreement of float32 GPU positions with the float64 CPU grid, relative to max(1, max |value|):
#: about 80 float32 epsilons, well above the ~3 eps32 * max|cp| seen on llvmpipe (shared/reference/gpu-notes.md).
GPU_TOLERANCE = 1e-5


class PhaseTimers:
    """Time spent inside moderngl's upload, dispatch and read-back calls for one context.

    While active (``with timers.active():``), ``Context.buffer`` (buffer
    creation with its data: the upload), ``ComputeShader.run`` followed by
    ``ctx.finish()`` (so the dispatch includes the shader's execution) and
    ``Buffer.read`` / ``Buffer.read_into`` (the read-back) are wrapped with ``perf_counter``. Each
    call of the evaluator appends one ``{"upload", "compute", "readback"}``
    record to :attr:`records` via :meth:`call`.
    """

    def __init__(self, ctx):
        self.ctx = ctx
        self.current = {"upload": 0.0, "compute": 0.0, "readback": 0.0}
        self.records: list[dict[str, float]] = []

    @contextlib.contextmanager
    def active(self):
        import moderngl

        originals = (moderngl.Context.buffer, moderngl.ComputeShader.run, moderngl.Buffer.read, moderngl.Buffer.read_into)
        timers = self

        def timed(phase, function, finish=False):
            def wrapper(*args, **kwargs):
                t0 = time.perf_counter()
                result = function(*args, **kwargs)
                if finish:
                    timers.ctx.finish()
                timers.current[phase] += time.perf_counter() - t0
                return result

            return wrapper

        moderngl.Context.buffer = timed("upload", originals[0])
        moderngl.ComputeShader.run = timed("compute", originals[1], finish=True)
        moderngl.Buffer.read = timed("readback", originals[2])
        moderngl.Buffer.read_into = timed("readback", originals[3])
        try:
            yield self
        finally:
            (moderngl.Context.buffer, moderngl.ComputeShader.run, moderngl.Buffer.read,
             moderngl.Buffer.read_into) = originals

    def call(self, function):
        """``function`` wrapped so that each call records its phase times."""

        def recorded():
            self.current = {"upload": 0.0, "compute": 0.0, "readback": 0.0}
            t0 = time.perf_counter()
            result = function()
            self.current["total"] = time.perf_counter() - t0
            self.records.append(self.current)
            return result

        return recorded

    def medians(self, skip: int) -> dict[str, float]:
        kept = self.records[skip:]
        return {phase: statistics.median(record[phase] for record in kept) for phase in kept[0]}


def _random_nets(count: int, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, (count, 4, 4, 3))


@workload("gpu_eval", 6, "GPU compute-shader evaluation of bicubic patches vs the CPU grid")
def gpu_evaluation(ctx: BenchContext) -> Section:
    from curvepatch.geometry.patch import BezierPatch
    from curvepatch.renderer.gpu.context import create_context
    from curvepatch.renderer.gpu.evaluator import GpuEvaluator

    gl = create_context()
    renderer = str(gl.info["GL_RENDERER"])
    side = 64
    counts = sized(ctx, (1, 10), (1, 100, 10_000))
    grid = np.linspace(0.0, 1.0, side)
    uu, vv = np.meshgrid(grid, grid, indexing="ij")
    u, v = uu.ravel(), vv.ravel()
    rng = np.random.default_rng(6)
    section = Section("gpu_eval", "GPU compute-shader evaluation of bicubic patches vs the CPU grid")
    evaluator = GpuEvaluator(gl)
    timers = PhaseTimers(gl)
    for count in counts:
        patches = [BezierPatch(net) for net in _random_nets(count, rng)]
        points = count * side * side
        gpu_call = timers.call(lambda: evaluator.evaluate_patches(patches, u, v))
        cpu_call = lambda: [patch.grid(side, side) for patch in patches]  # noqa: E731
        timers.records.clear()
        with timers.active():
            gpu_timing, cpu_timing = measure_interleaved([gpu_call, cpu_call], ctx.timing)
        phases = timers.medians(skip=ctx.timing.warmup)
        error = relative_error(np.asarray(cpu_timing.result), gpu_timing.result.reshape(count, side, side, 3))
        host = max(0.0, phases["total"] - phases["upload"] - phases["compute"] - phases["readback"])
        section.rows.append(
            TableRow(
                {
                    "patches": count,
                    "points": points,
                    "GPU total": format_seconds(gpu_timing.seconds),
                    "GPU pts/s": format_rate(points / gpu_timing.seconds),
                    "host prep": format_seconds(host),
                    "upload": format_seconds(phases["upload"]),
                    "compute": format_seconds(phases["compute"]),
                    "read-back": format_seconds(phases["readback"]),
                    "CPU grid": format_seconds(cpu_timing.seconds),
                    "CPU pts/s": format_rate(points / cpu_timing.seconds),
                    "GPU/CPU time": f"{gpu_timing.seconds / cpu_timing.seconds:.3g}",
                    "max err (tol)": f"{error:.1e} ({GPU_TOLERANCE:.0e})",
                },
                {f"GPU positions agree with the CPU grid to {GPU_TOLERANCE:g}": error <= GPU_TOLERANCE},
            )
        )
        ctx.progress(section)
    section.notes += [
        f"GL: {renderer}. GPU path: GpuEvaluator(ctx).evaluate_patches(patches, u, v), float32, one 64x64 grid "
        "of (u, v) pairs per patch; the kernel evaluates S, dS/du, dS/dv and the normal per sample and writes "
        "the position only (1 of its 4 records), the CPU path BezierPatch.grid(64, 64) points only (float64).",
        "upload: time inside Context.buffer (buffer creation with its data); compute: ComputeShader.run "
        "followed by ctx.finish(); read-back: Buffer.read / read_into; host prep: the rest of the call (packing, "
        "layout, parameter mapping, the NaN check). Medians over the timed repetitions.",
    ]
    return section


# -- 7. rendering --------------------------------------------------------------------------------
def uniform_level(scene, level: int):
    """``scene`` drawn at a uniform ``level`` segments per patch edge (``settings.tessellation = "uniform"``).

    Above the driver's safe cap the pipeline splits every patch into
    ``S x S`` sub-domain instances, ``S = ceil(level / cap)`` (the split path;
    see :func:`renderer.gpu.levels.uniform_starts`).
    """
    import dataclasses

    scene.settings = dataclasses.replace(scene.settings, tessellation="uniform", uniform_level=level)
    return scene


def _frame_row(ctx: BenchContext, values: dict, scene, side, samples: int, pipeline: str) -> tuple[TableRow, float]:
    """Median frame time of an OffscreenRenderer kept across frames (draw + read-back): (row, seconds)."""
    from curvepatch.renderer.output.offscreen import OffscreenRenderer

    width, height = side if isinstance(side, tuple) else (side, side)
    with OffscreenRenderer(scene, width, height, samples, pipeline) as offscreen:
        camera = offscreen.camera()
        timing = measure_interleaved([lambda: offscreen.render(camera)], ctx.timing)[0]
        used_samples = offscreen.samples
        stats = offscreen.last_stats
    image = timing.result
    row = {
        **values,
        "pipeline": pipeline,
        "size": f"{width}x{height}",
        "MSAA": used_samples if used_samples > 1 else 0,
        "frame": format_seconds(timing.seconds),
        "fps": f"{1.0 / timing.seconds:.2g}",
        "segments": stats.segments,
        "triangles": stats.triangles,
    }
    checks = {"rendered a non-blank image": bool(np.any(image.reshape(-1, 4) != image[0, 0]))}
    return TableRow(row, checks), timing.seconds


def _teapot_scene(copies: int = 1):
    """``copies`` teapots on a square grid in the xy plane (z up), each a patch_set object."""
    from curvepatch.renderer.scene.builtin import tea_set_scene

    scene = tea_set_scene("teapot")
    if copies == 1:
        return scene
    spec = {"type": "patch_set", "model": "teapot", "style": {"color": "porcelain"}}
    per_row = int(np.ceil(np.sqrt(copies)))
    scene.objects.clear()
    for k in range(copies):
        row, column = divmod(k, per_row)
        scene.add({**spec, "transform": {"translate": [8.0 * column, 6.0 * row, 0.0]}})
    return scene


@workload("render", 7, "Rendering: frame times by pipeline, level, MSAA and object count")
def rendering(ctx: BenchContext) -> Section:
    from curvepatch.renderer.output.offscreen import get_context
    from curvepatch.renderer.scene.builtin import load_example
    from curvepatch.renderer.scene.scene import PIPELINES

    renderer = str(get_context(None).info["GL_RENDERER"])
    section = Section("render", "Rendering: frame times by pipeline, level, MSAA and object count")
    side = sized(ctx, 256, 1024)
    msaa = sized(ctx, (1,), (1, 4))
    teapot = _teapot_scene()
    for pipeline in PIPELINES:
        for samples in msaa:
            row, _ = _frame_row(ctx, {"scene": "teapot (tolerance 0.25 px)"}, teapot, side, samples, pipeline)
            section.rows.append(row)
            ctx.progress(section)
    for level in sized(ctx, (8, 128), (8, 16, 32, 128)):
        fixed = uniform_level(_teapot_scene(), level)
        for samples in msaa:
            row, _ = _frame_row(ctx, {"scene": f"teapot, level {level}"}, fixed, side, samples, "tessellation")
            row.checks["GPU drew 2 L^2 triangles per patch"] = row.values["triangles"] == 32 * level * level * 2
            section.rows.append(row)
            ctx.progress(section)
    demo_side = sized(ctx, (640, 400), (1280, 800))
    demo = load_example("demo")
    for pipeline in sized(ctx, PIPELINES[:1], PIPELINES):
        section.rows.append(_frame_row(ctx, {"scene": "demo gallery"}, demo, demo_side, 4, pipeline)[0])
        ctx.progress(section)
    from curvepatch.renderer.scene.scene import Scene

    for strands in sized(ctx, (1_000,), (10_000, 100_000)):
        hair = Scene()
        hair.add({"type": "hair", "count": strands})
        for pipeline in sized(ctx, PIPELINES[:1], PIPELINES):
            row, _ = _frame_row(ctx, {"scene": f"hair, {strands} strands"}, hair, side, 1, pipeline)
            section.rows.append(row)
            ctx.progress(section)
    growth_level = 8
    for copies in sized(ctx, (1, 10), (1, 10, 100, 1000)):
        row, seconds = _frame_row(
            ctx, {"scene": f"{copies} teapot{'s' if copies > 1 else ''}, level {growth_level}"},
            uniform_level(_teapot_scene(copies), growth_level), sized(ctx, 256, 512), 1, "tessellation",
        )
        row.checks["GPU drew 2 L^2 triangles per patch"] = \
            row.values["triangles"] == copies * 32 * growth_level * growth_level * 2
        row.values["frame / copy"] = format_seconds(seconds / copies)
        section.rows.append(row)
        ctx.progress(section)
    section.notes += [
        f"GL: {renderer}. Frame: one OffscreenRenderer.render() of an already built renderer (draw and "
        "read-back of the RGBA8 image), median of repetitions; building the scene and the GPU data is not "
        "included (see the start-up workload for that). segments, triangles: what the GPU generated in that "
        "frame (primitives queries, renderer DrawStats); uniform-level rows check them against 2 L^2 per patch.",
        "teapot (tolerance 0.25 px): every pipeline at its own screen-adaptive density; teapot, level L: the "
        "tessellation pipeline at settings.tessellation = 'uniform', uniform_level L (benchmarks/gpu.py uniform_level; "
        "above the driver's safe cap the patch is split into sub-domain instances: level 128 = 4 x 4 "
        "sub-domains at level 32 on llvmpipe).",
        "hair: one 'hair' object (geometry.hair_strands defaults: 8 Catmull-Rom points per strand on a "
        "scalp cap), drawn as lit strokes.",
        "Object count: copies of the teapot on a grid, each its own patch_set object (one draw each), "
        f"uniform level {growth_level}; linear growth means frame time / copies levels off.",
    ]
    return section
