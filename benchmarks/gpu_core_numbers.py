"""The measured numbers quoted in docs/gpu.md (GPU evaluation core).

Run: ``MESA_SHADER_CACHE_DISABLE=true .venv/bin/python -m curvepatch.benchmarks.gpu_core_numbers``
(the variable makes the first-use JIT times cold; without it Mesa's disk
cache hides them after the first run). ``--compile-only`` stops after item
1; ``--shader-root DIR`` loads the GLSL from another tree, e.g. an older
commit's (``git archive REV shaders | tar -x -C /tmp/rev`` then
``--shader-root /tmp/rev/shaders``), to compare compile times between trees.
Prints:

1. the driver, and first-use (compile + JIT) time of each evaluator program
   and of the tessellation pipeline's surface program, wall and CPU seconds
   (the JIT is single-threaded: on an idle machine the two agree; the CPU
   time is what other load on the shared machine does not stretch);
2. the llvmpipe miscompilation of a descending in-place loop (the textbook
   Bernstein triangle) that lib/bernstein.glsl avoids;
3. the worst consistency rows per precision, in eps32 * scale units;
4. wall and CPU times of a few evaluations with warm programs (single runs:
   indicative, not a benchmark);
5. the tessellator's edge coordinates (equal sets on all four quad edges,
   closed under an exact 1 - c) for every level up to the cap; how many
   vertices on shared teapot edges differ in any bit between the two patches,
   and on how many edges the normals are bitwise equal up to orientation.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

_DESCENDING_LOOP = """#version 430
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer Out { float o[]; };
uniform float t;
uniform int n;
void main() {
    float s = 1.0 - t;
    float basis[8];
    basis[0] = 1.0;
    for (int r = 1; r <= n; ++r) {
        basis[r] = t * basis[r - 1];
        for (int i = r - 1; i >= 1; --i) { basis[i] = s * basis[i] + t * basis[i - 1]; }
        basis[0] = s * basis[0];
    }
    for (int i = 0; i <= n; ++i) { o[i] = basis[i]; }
}
"""


def _timed(function):
    start = time.perf_counter()
    result = function()
    return time.perf_counter() - start, result


def _wall_and_cpu(function) -> str:
    """``"wall / CPU"`` seconds of one call (CPU: this process, every thread). The first call of a
    program includes its compile and JIT; later calls time the work alone."""
    cpu = time.process_time()
    wall, _ = _timed(function)
    return f"{wall:5.2f} / {time.process_time() - cpu:5.2f}"


def _draw_surface_program(ctx, defines: dict) -> None:
    """Link the tessellation pipeline's surface program and draw one (zero) patch with it: first use."""
    import moderngl

    from curvepatch import shaders

    program = shaders.compile_program(ctx, vertex="tess/patch.vert", tess_control="tess/patch.tesc",
                                      tess_evaluation="tess/patch.tese", geometry="render/surface.geom",
                                      fragment="render/surface.frag", defines=defines)
    framebuffer = ctx.simple_framebuffer((2, 2))
    buffers = [ctx.buffer(np.zeros(64, np.float32).tobytes()) for _ in range(3)]
    vao = ctx.vertex_array(program, [])
    try:
        framebuffer.use()
        for binding, buffer in enumerate(buffers):
            buffer.bind_to_storage_buffer(binding)
        ctx.patch_vertices = 1
        vao.render(moderngl.PATCHES, vertices=1)
        ctx.finish()
    finally:
        for item in [vao, framebuffer, *buffers]:
            item.release()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--compile-only", action="store_true", help="stop after the first-use times")
    parser.add_argument("--shader-root", type=Path, help="load the GLSL from this folder instead of shaders/")
    args = parser.parse_args(argv)
    if args.shader_root is not None:
        from curvepatch import shaders

        shaders.SHADER_ROOT = args.shader_root.resolve()

    from curvepatch.geometry import BezierCurve, tea_set_path, teapot as built_in_teapot
    from curvepatch.geometry.patch import BezierPatch
    from curvepatch.renderer.gpu.consistency import run_checks
    from curvepatch.renderer.gpu.context import create_context, gl_info
    from curvepatch.renderer.gpu.evaluator import GpuEvaluator
    from curvepatch.renderer.gpu.packing import patch_program_defines

    ctx = create_context("egl")
    info = gl_info(ctx)
    print(f"{info.renderer} | {info.version} | max tess level {info.max_tess_gen_level}")

    print("\n1. first use (compile + JIT) of each program: wall s / CPU s")
    rng = np.random.default_rng(0)
    curve = [BezierCurve(rng.uniform(-1, 1, (4, 3)))]
    patch = [BezierPatch(rng.uniform(-1, 1, (4, 4, 3)))]
    general = [BezierPatch(rng.uniform(-1, 1, (6, 4, 3)))]
    for precision in ("float32", "float64"):
        ev = GpuEvaluator(ctx, precision)
        for label, call in (
            ("compute/curves.comp", lambda: ev.evaluate_curves(curve, [0.5])),
            ("compute/patches.comp bicubic", lambda: ev.evaluate_patches(patch, [0.5], [0.5])),
            ("compute/patches.comp general", lambda: ev.evaluate_patches(general, [0.5], [0.5])),
            ("tess/curve.* capture", lambda: ev.tessellate_curves(curve, 4)),
            ("tess/patch.* capture bicubic", lambda: ev.tessellate_patches(patch, 4)),
            ("tess/patch.* capture general", lambda: ev.tessellate_patches(general, 4)),
        ):
            print(f"   {precision}  {label:30s} {_wall_and_cpu(call)}")
    for label, defines in (("general", {}), ("bicubic", patch_program_defines(3))):
        print(f"   render program tess/patch.* + render/surface.* {label:8s} "
              f"{_wall_and_cpu(lambda: _draw_surface_program(ctx, defines))}")
    if args.compile_only:
        return

    print("\n2. descending in-place Bernstein triangle at t = 0.3, n = 2 (expected 0.49 0.42 0.09)")
    shader = ctx.compute_shader(_DESCENDING_LOOP)
    buffer = ctx.buffer(reserve=32)
    buffer.bind_to_storage_buffer(0)
    shader["t"].value = 0.3
    shader["n"].value = 2
    shader.run(1)
    ctx.memory_barrier()
    print("   llvmpipe gives", np.round(np.frombuffer(buffer.read(), dtype=np.float32)[:3], 4))

    print("\n3. consistency: worst row per precision and quantity (units of eps32 * scale)")
    for precision in ("float32", "float64"):
        rows = run_checks(ctx, precision, tea_set_path("teapot"))
        for quantity in ("position", "derivative"):
            chosen = [r for r in rows if r.quantity.startswith(quantity)]
            worst = max(chosen, key=lambda r: r.units)
            print(f"   {precision} {quantity:10s} {worst.units:.3g} ({worst.model}, {worst.method})")
        angles = [r for r in rows if r.quantity == "normal angle"]
        worst = max(angles, key=lambda r: r.max_error)
        print(f"   {precision} normal     {worst.max_error:.3g} rad ({worst.model}, {worst.method})")
        print(f"   {precision} all pass: {all(r.passed for r in rows)} ({len(rows)} rows)")

    print("\n4. wall times of warm programs: wall s / CPU s (every thread: llvmpipe draws on several)")
    ev = GpuEvaluator(ctx, "float32")
    curves = [BezierCurve(p) for p in rng.uniform(-1, 1, (100_000, 4, 3))]
    t = np.linspace(0, 1, 16)
    ev.evaluate_curves(curves[:10], t)
    print(f"   100,000 cubic curves x 16 parameters (compute, packing included): "
          f"{_wall_and_cpu(lambda: ev.evaluate_curves(curves, t))}")
    teapot = built_in_teapot()
    ev.tessellate_patches(teapot, 2)
    for level in (32, 256):
        print(f"   teapot capture at {level} segments per edge (S = {-(-level // ev.level_cap)}): "
              f"{_wall_and_cpu(lambda: ev.tessellate_patches(teapot, level))}")

    print("\n5. tessellator edge coordinates and shared teapot edges")
    levels_ok = []
    for level in range(1, ev.level_cap + 1):
        coord = ev.tessellate_patches(patch, level).tess_coord.astype(np.float32)
        sides = [np.unique(coord[coord[:, axis] == value, 1 - axis]) for axis in (0, 1) for value in (0.0, 1.0)]
        complement = np.float32(1.0) - sides[0]
        exact = np.array_equal(complement.astype(np.float64) + sides[0].astype(np.float64), np.ones(sides[0].size))
        levels_ok.append(all(np.array_equal(sides[0], s) for s in sides) and exact
                         and np.array_equal(np.sort(complement), sides[0]))
    print(f"   levels 1..{ev.level_cap}: equal on all edges and exact complements: {all(levels_ok)}")
    capture = ev.tessellate_patches(teapot, tolerance=0.002)
    seams = [s for s in teapot.shared_edges() if s.gap == 0.0]
    vertices = differing = equal_normals = 0
    worst_other = 0.0
    for shared in seams:
        mine = _edge_vertices(capture, shared.patch_a, shared.edge_a)
        theirs = _edge_vertices(capture, shared.patch_b, shared.edge_b)
        vertices += len(mine)
        differing += len(mine.keys() ^ theirs.keys())
        common = [key for key in mine if key in theirs and mine[key][1]]  # corners left out
        a = np.array([mine[key][0] for key in common])
        b = np.array([theirs[key][0] for key in common])
        if np.array_equal(a, b) or np.array_equal(a, -b):
            equal_normals += 1
        else:
            worst_other = max(worst_other, float(np.linalg.norm(np.cross(a, b), axis=1).max()))
    print(f"   tolerance 0.002 (S = {capture.subdivisions}): {differing} of {vertices} vertices on {len(seams)} "
          f"shared edges differ in a bit; normals bitwise equal up to orientation on {equal_normals} of them, "
          f"the others within {worst_other:.2g} rad")


def _edge_vertices(capture, k: int, edge: str) -> dict:
    """Position bits -> (normal, not a corner) of patch ``k``'s captured vertices on ``edge``."""
    rows = capture.edge_rows(k, edge)
    bits = np.ascontiguousarray(capture.positions[rows], dtype=np.float32).view(np.uint32)
    corner = np.isin(capture.parameters[rows], (0.0, 1.0)).all(axis=1)
    return {b.tobytes(): (n, not c) for b, n, c in zip(bits, capture.vectors[rows], corner)}


if __name__ == "__main__":
    main()
