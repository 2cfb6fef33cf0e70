"""The CPU mirror of the GPU's level bound, :func:`geometry.tessellate.net_segment_counts`, equals the GLSL.

A small compute kernel runs the control stages' own level code
(``lib/curve_levels.glsl`` ``curve_segment_count`` for curve pieces;
``lib/tess_levels.glsl`` ``second_derivative_bounds``,
``patch_inner_counts`` and ``patch_edge_count`` for patches, on nets
gathered through ``lib/tess_uniforms.glsl`` ``level_net_homogeneous``, as
``tess/patch.tesc`` does) over random polynomial and rational nets, in
object and screen space, and the GPU's counts are compared with the
mirror's ``max(1, ceil(count))``. The GPU computes in float32 and the mirror
in float64 from the same float32 control points and matrix, so a count is
compared exactly wherever the mirror's real value is not within a float32
rounding margin of an integer (nearly all of them; the test checks that).
"""

from __future__ import annotations

import numpy as np
import pytest

from curvepatch import geometry, shaders
from curvepatch.geometry.tessellate import (homogeneous_net, net_curve_count, net_denominator_bounds, net_patch_counts,
                                            net_segment_counts, whole_counts)
from curvepatch.renderer.gpu.packing import as_float32_below, denominator_bounds
from curvepatch.renderer.scene.camera import Camera

KERNEL = """#version 430
#include "lib/tess_levels.glsl"
#include "lib/curve_levels.glsl"

layout(local_size_x = 64) in;
layout(std430, binding = CURVEPATCH_BINDING_OUTPUT) writeonly buffer Levels { float levels[]; };

uniform int u_primitive_count;

void main() {
    int k = int(gl_GlobalInvocationID.x);
    if (k >= u_primitive_count) return;
    bool bounded = true;
#ifdef MIRROR_CURVES
    float count = curve_segment_count(k, bounded);
    levels[k] = bounded ? count : -1.0;
#else
    PatchRecord p = patch_record(k);
    int m = p.degree_u;
    int n = p.degree_v;
    vec4 net[CURVEPATCH_TESS_NET_POINTS];
    float denominator = level_net(p.first_point, 1, (m + 1) * (n + 1), p.rational, denominator_bounds[5 * k], net,
                                  bounded);
    if (!bounded) {
        for (int c = 0; c < 6; ++c) levels[6 * k + c] = -1.0;
        return;
    }
    bool rational = p.rational || u_level_mode == CURVEPATCH_LEVELS_SCREEN;
    float tolerance = level_tolerance();
    vec2 inner = patch_inner_counts(second_derivative_bounds(net, m, n, rational, denominator), tolerance);
    levels[6 * k] = inner.x;
    levels[6 * k + 1] = inner.y;
    for (int e = 0; e < 4; ++e) {
        // u_max_level = -1, u_subdivisions = 1: an edge with no bound gives -1.
        levels[6 * k + 2 + e] = denominator > 0.0
            ? patch_edge_level_count(p, e, denominator_bounds[5 * k + 1 + e], tolerance)
            : patch_edge_count(net, m, n, e, rational, tolerance);
    }
#endif
}
"""
#: Defines of the two kernels: a curve program sized like ``compute/curve_counts.comp`` (32 points, one
#: column), a patch program like ``tess/patch.tesc`` (up to 8 x 8 points).
CURVES = {"MIRROR_CURVES": 1, "CURVEPATCH_TESS_NET_POINTS": 32, "CURVEPATCH_TESS_ROWS": 32,
          "CURVEPATCH_TESS_COLUMNS": 1}
PATCHES = {"CURVEPATCH_TESS_NET_POINTS": 64}
#: Curve shapes (degree + 1, 1) and patch shapes (m + 1, n + 1) of the random nets.
CURVE_SHAPES = [(2, 1), (3, 1), (4, 1), (8, 1), (17, 1), (32, 1)]
PATCH_SHAPES = [(2, 2), (3, 4), (4, 4), (6, 3), (8, 8)]
VIEWPORT = (800, 600)
#: A count within this relative distance of an integer may round either way in float32.
MARGIN = 1e-4


def random_nets(rng, shape, count: int, rational: bool, spread: float) -> np.ndarray:
    """Homogeneous nets ``(count, *shape, 4)`` near the origin, float32-exact (the GPU's input)."""
    centres = rng.uniform(-1.5, 1.5, (count, 1, 1, 3))
    points = centres + rng.normal(0.0, spread, (count, *shape, 3))
    weights = rng.uniform(0.3, 3.0, (count, *shape, 1)) if rational else np.ones((count, *shape, 1))
    if rational:
        inner = (1, min(1, shape[1] - 1))  # an inner point where the net has one (else an edge or a corner)
        weights[:: 7, 0, 0] = -0.5  # a corner weight < 0: the denominator vanishes, no bound
        weights[3:: 7, inner[0], inner[1]] = -0.2  # an inner weight < 0 (mostly w > 0 throughout)
        weights[5:: 7, inner[0], inner[1]] = 0.0
        weights[6:: 7] *= -1.0  # w < 0 throughout
    return np.concatenate([points * weights, weights], axis=-1).astype(np.float32).astype(np.float64)


def gpu_levels(ctx, groups, patches: bool, tolerance: float, mvp) -> np.ndarray:
    """The kernel's levels of all nets of ``groups`` (each ``(k, m + 1, n + 1, 4)``), in order; -1: no bound."""
    rows, points, first = [], [], 0
    for nets in groups:
        rational = int(np.any(nets[..., 3] != 1.0))
        m, n = nets.shape[1] - 1, nets.shape[2] - 1
        for net in nets:
            rows.append((first, m, n if patches else 3, rational))
            points.append(net.reshape(-1, 4))
            first += net.shape[0] * net.shape[1]
    table = np.asarray(rows, dtype=np.int32)
    points = np.concatenate(points).astype(np.float32)
    kernel = shaders.compile_compute(ctx, shaders.preprocess(KERNEL, name="<level mirror>",
                                                             defines=PATCHES if patches else CURVES))
    buffers = [ctx.buffer(table.tobytes()), ctx.buffer(points.tobytes()),
               ctx.buffer(reserve=table.shape[0] * (6 if patches else 1) * 4),
               ctx.buffer(denominator_bounds(table, points, patches).tobytes())]
    for binding, buffer in zip(("PRIMITIVES", "CONTROL_POINTS", "OUTPUT", "DENOMINATORS"), buffers):
        buffer.bind_to_storage_buffer(shaders.binding(binding))
    screen = mvp is not None
    matrix = np.eye(4) if mvp is None else mvp
    uniforms = {"u_model": np.eye(4), "u_view": np.eye(4), "u_projection": matrix, "u_viewport": VIEWPORT,
                "u_level_mode": 2 if screen else 1, "u_tolerance": tolerance, "u_tolerance_px": tolerance,
                "u_primitive_count": table.shape[0], "u_max_level": -1.0, "u_subdivisions": 1}
    for name, value in uniforms.items():
        uniform = kernel.get(name, None)  # the compiler drops the uniforms a mode does not read
        if uniform is not None and np.ndim(value) == 2:
            uniform.write(np.asarray(value, dtype=np.float32).T.tobytes())  # GLSL matrices are column-major
        elif uniform is not None:
            uniform.value = value
    kernel.run(-(-table.shape[0] // 64))
    levels = np.frombuffer(buffers[2].read(), dtype=np.float32).astype(np.float64)
    for buffer in buffers:
        buffer.release()
    return levels.reshape(table.shape[0], -1) if patches else levels


def mirror_counts(groups, patches: bool, tolerance: float, mvp) -> np.ndarray:
    counts = [net_segment_counts(nets, tolerance, patches, mvp, None if mvp is None else VIEWPORT,
                                 rational=bool(np.any(nets[..., 3] != 1.0)),
                                 denominators=as_float32_below(net_denominator_bounds(nets, patches)))
              for nets in groups]
    return np.concatenate([c.reshape(len(c), -1) for c in counts]).reshape(-1, 6) if patches else np.concatenate(counts)


def camera_matrix(rng, distance: float) -> np.ndarray:
    direction = rng.normal(size=3)
    camera = Camera.look_at(direction / np.linalg.norm(direction) * distance, rng.uniform(-0.5, 0.5, 3),
                            projection="perspective", fov_deg=40.0)
    matrix = camera.projection_matrix(VIEWPORT[0] / VIEWPORT[1]) @ camera.view_matrix()
    return matrix.astype(np.float32).astype(np.float64)


@pytest.mark.parametrize("patches", [False, True], ids=["curves", "patches"])
@pytest.mark.parametrize("space", ["object", "screen", "screen, eye among the nets"])
def test_the_cpu_mirror_gives_the_gpu_control_stages_counts(gl_context, patches, space):
    rng = np.random.default_rng(13 + 2 * patches + 7 * len(space))
    shapes = PATCH_SHAPES if patches else CURVE_SHAPES
    groups = [random_nets(rng, shape, 40, rational, spread) for shape in shapes for rational in (False, True)
              for spread in (0.05, 0.6)]
    mvp = None if space == "object" else camera_matrix(rng, 1.5 if "eye" in space else 6.0)
    tolerance = {"object": 2e-2, "screen": 5.0, "screen, eye among the nets": 5.0}[space]
    gpu = gpu_levels(gl_context, groups, patches, tolerance, mvp)
    mirror = mirror_counts(groups, patches, tolerance, mvp)

    unbounded = np.isnan(mirror)
    np.testing.assert_array_equal(gpu < 0, unbounded)  # the same nets have no bound
    rows = unbounded.all(axis=1) if patches else unbounded
    weights_at_or_below_zero = np.concatenate([np.any(nets[..., 3] <= 0, axis=(1, 2)) for nets in groups])
    vanishing = np.concatenate([net_denominator_bounds(nets, patches).reshape(len(nets), -1)[:, 0] == 0.0
                                for nets in groups])
    assert vanishing.any() and np.all(rows[vanishing])  # a denominator that vanishes has no bound
    assert np.all(weights_at_or_below_zero[vanishing])
    centred = weights_at_or_below_zero & ~vanishing  # weights <= 0, w away from 0: bounded in front of the eye
    assert centred.sum() >= 20 and (~rows[centred]).mean() > (0.3 if "eye" in space else 0.7)
    if space == "object":
        assert not unbounded[centred].any()
    assert (rows & ~weights_at_or_below_zero).any() == ("eye" in space)  # control points behind the eye
    bounded = ~unbounded
    real = mirror[bounded]
    expected = whole_counts(real)
    decided = (real < 1.0 - MARGIN) | (np.abs(real - np.round(real)) > MARGIN * real)  # below 1 it is 1
    assert decided.mean() > 0.9, "too few counts away from an integer to compare"
    np.testing.assert_array_equal(gpu[bounded][decided], expected[decided])
    assert np.all(np.abs(gpu[bounded] - expected) <= 1.0 + MARGIN * real)
    assert expected.min() == 1 and np.median(expected) >= 5 and expected.max() >= 500  # few to many segments


def test_one_nets_counts_come_from_the_same_mirror():
    """The per-object forms (the GPU evaluator's planning) are the mirror rounded up, and refuse nets with no
    bound, naming the cause."""
    rng = np.random.default_rng(5)
    patch = geometry.BezierPatch(rng.normal(size=(4, 3, 3)), rng.uniform(0.5, 2.0, (4, 3)))
    mvp = camera_matrix(rng, 8.0)
    inner, outer = net_patch_counts(patch, 0.25, mvp, VIEWPORT)
    np.testing.assert_array_equal(
        np.concatenate([inner, outer]),
        whole_counts(net_segment_counts(homogeneous_net(patch)[None], 0.25, True, mvp, VIEWPORT)[0]))
    # w = 1 - 3 t + 3 t^2 >= 1/4: a count from the centred bound, above the true need (the sampled curvature).
    curve = geometry.BezierCurve([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]], [1.0, -0.5, 1.0])
    count = net_curve_count(curve, 0.1)
    sampled = np.linalg.norm(curve.derivative(np.linspace(0.0, 1.0, 1001), 2), axis=-1).max()
    assert count >= np.sqrt(sampled / 0.8) and count == whole_counts(
        net_segment_counts(homogeneous_net(curve)[None], 0.1, False))[0]
    # w(1/2) = -1/2: the denominator vanishes (a curve refuses such weights; a raw net has no bound).
    vanishing = homogeneous_net(curve)[None] * np.array([1.0, 4.0, 1.0])[None, :, None, None]
    assert net_denominator_bounds(vanishing, False)[0] == 0.0
    assert np.isnan(net_segment_counts(vanishing, 0.1, False)).all()
    with pytest.raises(geometry.GeometryError, match="^projection: .*behind the eye"):
        net_curve_count(geometry.BezierCurve([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]), 0.1,
                        np.diag([1.0, 1.0, 1.0, -1.0]), VIEWPORT)
