"""GpuEvaluator against the float64 CPU reference (llvmpipe here), limits, batching, empty input.

References are evaluated from exactly what the GPU sees: control data
rounded to the working precision and the rounded parameters. Independent
oracles where possible: the explicit Bernstein sum (scipy's comb), the
sphere's radius, the curves' own evaluate().
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.special import comb

from curvepatch import geometry
from curvepatch.geometry import BezierCurve, GeometryError
from curvepatch.geometry.patch import BezierPatch
from curvepatch.renderer.gpu.consistency import EPS32
from curvepatch.renderer.gpu.evaluator import GpuEvaluator
from curvepatch.renderer.gpu.packing import GpuLimitError, pack_patches, pack_pieces, patch_program_defines, unpack_pieces

BOUND = 8 * EPS32  # relative to the data's scale, as in renderer/gpu/consistency.py


@pytest.fixture()
def ev32(gl_context):
    return GpuEvaluator(gl_context, "float32")


@pytest.fixture()
def ev64(gl_context):
    return GpuEvaluator(gl_context, "float64")


def rounded(array, dtype=np.float32) -> np.ndarray:
    return np.asarray(array, dtype=np.float64).astype(dtype).astype(np.float64)


def angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between unit vectors along the last axis (atan2 form: accurate near 0)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.einsum("...d,...d->...", a, b))


def bernstein_sum(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Explicit sum_i C(n, i) t^i (1 - t)^(n - i) P_i: an oracle independent of de Casteljau."""
    n = points.shape[0] - 1
    i = np.arange(n + 1)
    basis = comb(n, i) * t[:, None] ** i * (1 - t[:, None]) ** (n - i)
    return basis @ points


def test_mixed_degrees_1_to_15_in_one_buffer(ev32, ev64):
    rng = np.random.default_rng(11)
    curves = [BezierCurve(rng.uniform(-3, 3, (n + 1, 3))) for n in range(1, 16)]
    t = np.linspace(0.0, 1.0, 67)  # 15 * 67 samples: not a multiple of the work-group size (64)
    for ev, dtype in ((ev32, np.float32), (ev64, np.float64)):
        gpu = ev.evaluate_curves(curves, t)
        assert gpu.shape == (15, 67, 3)
        tt = rounded(t, dtype)
        for k, curve in enumerate(curves):
            expected = bernstein_sum(rounded(curve.control_points, dtype), tt)
            scale = np.abs(curve.control_points).max() * np.sqrt(3)
            bound = BOUND if dtype is np.float32 else 1e-12
            assert np.abs(gpu[k] - expected).max() <= bound * scale, curve.degree


# The context fixture is safely shared by every example (it only makes the session context current).
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    degree=st.integers(min_value=1, max_value=15),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    rational=st.booleans(),
    order=st.integers(min_value=0, max_value=3),
)
def test_curve_derivatives_match_reference(gl_context, degree, seed, rational, order):
    ev = GpuEvaluator(gl_context, "float32")
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0.5, 2.0, degree + 1) if rational else None
    curve = BezierCurve(rng.uniform(-2, 2, (degree + 1, 2)), weights)
    t = rng.uniform(0, 1, 33)
    gpu = ev.evaluate_curves([curve], t)[0] if order == 0 else ev.curve_derivatives([curve], t, order)[0]
    reference = unpack_pieces(pack_pieces([curve]))[0]
    expected = reference.derivative(rounded(t), order)
    scale = np.linalg.norm(curve.control_points, axis=1).max()
    if rational:
        # Leibniz's quotient recursion: each order adds a factor n * (w_max / w_min) and k terms.
        scale *= (weights.max() / weights.min()) ** (order + 1) * degree**order * np.prod(np.arange(1, order + 1))
    else:
        # The k-th derivative is n! / (n - k)! times de Casteljau on k-th differences of the control points,
        # which are up to 2^k times the points' size, and so is their float32 rounding.
        scale *= 2.0**order * max(1.0, float(np.prod(np.arange(degree - order + 1, degree + 1))))
    assert np.abs(gpu - expected).max() <= BOUND * scale


def test_piecewise_curves_follow_their_domains(ev32):
    rng = np.random.default_rng(5)
    spline = geometry.BSplineCurve(rng.uniform(-1, 1, (9, 3)), degree=3)
    catmull = geometry.CatmullRomSpline(rng.uniform(-1, 1, (7, 3)))
    circle = geometry.nurbs_circle((0.0, 0.0, 0.0), 2.0)
    for curve in (spline, catmull, circle):
        lo, hi = curve.domain
        t = np.concatenate([np.linspace(lo, hi, 41), curve.breakpoints()])
        gpu = ev32.evaluate_curves([curve], t)[0]
        expected = curve.evaluate(t)
        scale = max(np.abs(expected).max(), 1.0)
        # Rounding the local parameter moves the point by up to eps32 * |C'| on a piece.
        speed = np.linalg.norm(curve.derivative(t, 1), axis=1).max() * (hi - lo)
        assert np.abs(gpu - expected).max() <= BOUND * (scale + speed), type(curve).__name__
    radius = np.linalg.norm(ev32.evaluate_curves([circle], np.linspace(0, 1, 50), normalized=True)[0], axis=1)
    np.testing.assert_allclose(radius, 2.0, rtol=8 * EPS32)


def test_parametric_curve_compiles_its_glsl(ev32, ev64):
    cycloid = geometry.parametric_presets()["cycloid"]
    lo, hi = cycloid.domain
    t = np.linspace(lo, hi, 50)
    tt = np.clip(rounded(t), lo, hi)
    gpu = ev32.evaluate_curves([cycloid], t)[0]
    # Closed form of the cycloid: (t - sin t, 1 - cos t).
    expected = np.stack([tt - np.sin(tt), 1 - np.cos(tt)], axis=1)
    assert np.abs(gpu - expected).max() <= 16 * EPS32 * hi
    with pytest.raises(GpuLimitError, match="float32"):
        ev64.evaluate_curves([cycloid], t)


def test_one_and_100000_curves_in_one_dispatch(ev32):
    rng = np.random.default_rng(3)
    points = rng.uniform(-1, 1, (100_000, 4, 3))
    curves = [BezierCurve(p) for p in points]
    t = np.array([0.0, 0.3, 0.71, 1.0])
    gpu = ev32.evaluate_curves(curves, t)
    assert gpu.shape == (100_000, 4, 3)
    p = rounded(points)
    tt = rounded(t)[:, None]
    basis = np.concatenate([(1 - tt) ** 3, 3 * tt * (1 - tt) ** 2, 3 * tt**2 * (1 - tt), tt**3], axis=1)
    expected = np.einsum("ki,cid->ckd", basis, p)
    assert np.abs(gpu - expected).max() <= BOUND * np.sqrt(3)
    single = ev32.evaluate_curves(curves[:1], t)
    np.testing.assert_array_equal(single[0], gpu[0])


def test_every_thread_writes_and_unwritten_outputs_are_caught(gl_context, ev32):
    from curvepatch.shaders import compile_compute, preprocess

    curve = BezierCurve([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]])
    for count in (1, 63, 64, 65, 129):
        values = ev32.evaluate_curves([curve], np.linspace(0, 1, count))
        assert np.isfinite(values).all()
    # A kernel that skips odd threads leaves the NaN poison in place: the evaluator must refuse it.
    lazy = compile_compute(gl_context, preprocess(
        "#version 430\nlayout(local_size_x = 64) in;\n"
        "layout(std430, binding = 2) buffer Out { vec4 outputs[]; };\n"
        "uniform int u_sample_count;\n"
        "void main() { int i = int(gl_GlobalInvocationID.x); if (i >= u_sample_count || i % 2 == 1) return;"
        " outputs[i] = vec4(1.0); }\n", name="<lazy kernel>"))
    packed = pack_pieces([curve])
    with pytest.raises(RuntimeError, match="left 50 of 100 outputs unwritten"):
        ev32._run_kernel(lazy, packed, np.zeros(100, dtype=np.int64), np.zeros(100, np.float32), 1, {})


def test_batches_when_buffers_exceed_the_limit(gl_context, ev32):
    rng = np.random.default_rng(8)
    curves = [BezierCurve(rng.uniform(-1, 1, (n % 7 + 2, 3))) for n in range(200)]
    t = np.linspace(0, 1, 9)
    small = GpuEvaluator(gl_context, "float32", max_buffer_bytes=1024)
    np.testing.assert_array_equal(small.evaluate_curves(curves, t), ev32.evaluate_curves(curves, t))
    patches = [BezierPatch(rng.uniform(-1, 1, (4, 4, 3))) for _ in range(30)]
    u = rng.uniform(0, 1, 20)
    np.testing.assert_array_equal(small.evaluate_patches(patches, u, u[::-1]), ev32.evaluate_patches(patches, u, u[::-1]))


def test_empty_inputs_give_empty_results(ev32):
    curve = BezierCurve([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    assert ev32.evaluate_curves([], np.linspace(0, 1, 5)).shape == (0, 5, 0)
    assert ev32.evaluate_curves([curve], np.array([])).shape == (1, 0, 3)
    assert ev32.evaluate_patches([], np.array([]), np.array([])).shape[:2] == (0, 0)
    patch = BezierPatch(np.zeros((2, 2, 3)) + np.arange(2)[:, None, None])
    assert ev32.patch_normals([patch], np.array([]), np.array([])).shape == (1, 0, 3)


def test_limits_are_named(ev32):
    with pytest.raises(GpuLimitError, match="limit of 31"):
        ev32.evaluate_curves([BezierCurve(np.random.default_rng(0).uniform(size=(33, 2)))], [0.5])
    with pytest.raises(GpuLimitError, match="limit of 7 per direction"):
        ev32.evaluate_patches([BezierPatch(np.zeros((9, 2, 3)))], [0.5], [0.5])
    with pytest.raises(GpuLimitError, match="at most 3 coordinates"):
        ev32.evaluate_curves([BezierCurve(np.zeros((3, 4)))], [0.5])
    with pytest.raises(GeometryError, match="method"):
        ev32.evaluate_curves([BezierCurve(np.zeros((3, 2)))], [0.5], method="raytrace")
    with pytest.raises(geometry.DomainError, match="t"):
        ev32.evaluate_curves([BezierCurve(np.zeros((3, 2)))], [1.5])


def test_bicubic_program_gives_the_general_programs_bits(ev32, ev64):
    """Bicubic-or-lower data gets the 4-point patch programs, data with a higher degree the general
    8-point ones; on the patches both take, every output is bitwise equal (compute and capture)."""
    assert patch_program_defines(3) == {"CURVEPATCH_BASIS_POINTS": 4}
    assert patch_program_defines(4) == patch_program_defines(7) == {"CURVEPATCH_BASIS_POINTS": 8}
    rng = np.random.default_rng(31)
    small = [BezierPatch(rng.uniform(-2, 2, (m + 1, n + 1, 3)), rng.uniform(0.5, 2, (m + 1, n + 1)) if rational else None)
             for m, n, rational in ((3, 3, False), (3, 3, True), (1, 3, False), (2, 2, True))]
    mixed = small + [BezierPatch(rng.uniform(-2, 2, (5, 3, 3)))]
    u = np.concatenate([[0.0, 1.0, 0.0, 1.0, 0.25], rng.uniform(0, 1, 20)])
    v = np.concatenate([[0.0, 0.0, 1.0, 0.5, 1.0], rng.uniform(0, 1, 20)])
    for ev in (ev32, ev64):
        for query in (ev.evaluate_patches, ev.patch_normals):
            np.testing.assert_array_equal(query(small, u, v), query(mixed, u, v)[: len(small)])
        for alone, together in zip(ev.patch_derivatives(small, u, v), ev.patch_derivatives(mixed, u, v)):
            np.testing.assert_array_equal(alone, together[: len(small)])
        alone, together = ev.tessellate_patches(small, 5), ev.tessellate_patches(mixed, 5)
        keep = together.primitive < len(small)
        np.testing.assert_array_equal(alone.primitive, together.primitive[keep])
        np.testing.assert_array_equal(alone.tess_coord, together.tess_coord[keep])
        np.testing.assert_array_equal(alone.positions, together.positions[keep])
        np.testing.assert_array_equal(alone.vectors, together.vectors[keep])


def test_patch_above_the_programs_capacity_gives_nan(gl_context):
    """A bicubic-sized program (CURVEPATCH_BASIS_POINTS 4) meeting a degree-5 patch writes NaN, not a
    truncated sum (the evaluator never makes that pairing; a pipeline could)."""
    from curvepatch.shaders import compile_compute

    shader = compile_compute(gl_context, "compute/patches.comp", {"CURVEPATCH_BASIS_POINTS": 4})
    packed = pack_patches([BezierPatch(np.random.default_rng(2).uniform(-1, 1, (6, 4, 3)))])
    inputs = [packed.table.astype(np.int32), packed.control_points, np.zeros((1, 4, 4), np.float32),
              np.zeros(1, np.int32), np.array([[0.25, 0.5]], np.float32)]
    buffers = [gl_context.buffer(np.ascontiguousarray(a).tobytes()) for a in inputs]
    try:
        for binding, buffer in enumerate(buffers):
            buffer.bind_to_storage_buffer(binding)
        shader["u_sample_count"].value = 1
        shader["u_normals"].value = 1
        shader["u_first_record"].value = 0
        shader["u_record_count"].value = 4
        shader.run(1)
        gl_context.memory_barrier()
        assert np.isnan(np.frombuffer(buffers[2].read(), np.float32).reshape(4, 4)[:, :3]).all()
    finally:
        for buffer in buffers:
            buffer.release()


def test_patches_general_degrees_rational_and_normals(ev32, ev64):
    rng = np.random.default_rng(21)
    patches = [
        BezierPatch(rng.uniform(-2, 2, (m + 1, n + 1, 3)), rng.uniform(0.5, 2, (m + 1, n + 1)) if rational else None)
        for m, n, rational in ((3, 3, False), (3, 3, True), (1, 6, False), (7, 7, True), (2, 4, False))
    ]
    u = rng.uniform(0, 1, 45)
    v = rng.uniform(0, 1, 45)
    for ev, dtype, bound in ((ev32, np.float32, BOUND), (ev64, np.float64, 1e-12)):
        points = ev.evaluate_patches(patches, u, v)
        du, dv = ev.patch_derivatives(patches, u, v)
        normals = ev.patch_normals(patches, u, v)
        uu, vv = rounded(u, dtype), rounded(v, dtype)
        for k, patch in enumerate(patches):
            m, n = patch.degree
            net = rounded(patch.control_net, dtype)
            w = np.ones((m + 1, n + 1)) if patch.weights is None else rounded(patch.weights * 1.0, dtype)
            # Oracle: the direct double sum with scipy binomials.
            bu = comb(m, np.arange(m + 1)) * uu[:, None] ** np.arange(m + 1) * (1 - uu[:, None]) ** (m - np.arange(m + 1))
            bv = comb(n, np.arange(n + 1)) * vv[:, None] ** np.arange(n + 1) * (1 - vv[:, None]) ** (n - np.arange(n + 1))
            numerator = np.einsum("ki,kj,ijd->kd", bu, bv, net * w[..., None])
            denominator = np.einsum("ki,kj,ij->k", bu, bv, w)
            expected = numerator / denominator[:, None]
            scale = np.linalg.norm(net, axis=2).max() * w.max() / w.min()
            assert np.abs(points[k] - expected).max() <= bound * scale * 2, (k, dtype)
            reference = BezierPatch(net, None if patch.weights is None else w)
            np.testing.assert_allclose(du[k], reference.derivative(uu, vv, 1, 0), atol=bound * scale * 16 * m)
            np.testing.assert_allclose(dv[k], reference.derivative(uu, vv, 0, 1), atol=bound * scale * 16 * n)
            assert angle(normals[k], reference.normal(uu, vv)).max() <= 1e-4, (k, dtype)


def test_teapot_normals_finite_unit_and_limit_at_degenerate_corners(ev32, ev64, teapot):
    grid = np.linspace(0.0, 1.0, 9)
    u, v = (a.reshape(-1) for a in np.meshgrid(grid, grid, indexing="ij"))
    for ev, slack in ((ev32, 1e-5), (ev64, 1e-12)):
        normals = ev.patch_normals(teapot, u, v)
        assert np.isfinite(normals).all()
        np.testing.assert_allclose(np.linalg.norm(normals, axis=-1), 1.0, atol=slack)
    # The lid apex: patches with a collapsed edge; float64 GPU and CPU both take the limit normal there.
    normals = ev64.patch_normals(teapot, u, v)
    expected = np.stack([p.normal(u, v) for p in teapot.patches])
    assert angle(normals, expected).max() <= 1e-6


@pytest.fixture(scope="module")
def teapot():
    return geometry.teapot()


def test_nurbs_sphere_points_on_sphere_and_radial_normals(ev32):
    centre = np.array([0.5, -0.25, 1.0])
    sphere = geometry.nurbs_sphere(tuple(centre), 2.0)
    (u0, u1), (v0, v1) = sphere.domain
    rng = np.random.default_rng(4)
    u = rng.uniform(u0, u1, 60)
    v = rng.uniform(v0, v1, 60)
    points = ev32.evaluate_patches([sphere], u, v)[0]
    np.testing.assert_allclose(np.linalg.norm(points - centre, axis=1), 2.0, rtol=16 * EPS32 * 2)
    normals = ev32.patch_normals([sphere], u, v)[0]
    radial = (points - centre) / 2.0
    side = np.sign(np.einsum("kd,kd->k", normals, radial))
    assert np.all(side == side[0])  # one consistent orientation
    assert angle(normals, side[0] * radial).max() <= 1e-4


def test_tessellation_method_matches_compute_on_its_grid(ev32):
    rng = np.random.default_rng(9)
    curves = [BezierCurve(rng.uniform(-1, 1, (n + 2, 3))) for n in range(5)]
    t = np.linspace(0, 1, 17)
    np.testing.assert_allclose(ev32.evaluate_curves(curves, t, method="tessellation"),
                               ev32.evaluate_curves(curves, t), atol=BOUND * 4)
    np.testing.assert_allclose(ev32.curve_derivatives(curves, t, method="tessellation"),
                               ev32.curve_derivatives(curves, t), atol=BOUND * 40)
    patches = [BezierPatch(rng.uniform(-1, 1, (4, 4, 3))), BezierPatch(rng.uniform(-1, 1, (3, 6, 3)))]
    u = np.array([0.0, 0.25, 0.5, 1.0, 0.75])
    v = np.array([1.0, 0.5, 0.0, 0.25, 0.75])
    np.testing.assert_allclose(ev32.evaluate_patches(patches, u, v, method="tessellation"),
                               ev32.evaluate_patches(patches, u, v), atol=BOUND * 4)
    with pytest.raises(GeometryError, match="grid"):
        ev32.evaluate_patches(patches, np.array([1 / np.pi]), np.array([0.5]), method="tessellation")


def test_dispatch_grid_covers_every_item_within_the_axis_limit():
    """One grid rule for every kernel (renderer/gpu/dispatch.py): at least one group, x within GL's
    65535 guaranteed groups, rows of x groups covering the items with less than one row to spare."""
    from curvepatch.renderer.gpu.dispatch import MAX_GROUPS, dispatch_grid

    for items, size in ((0, 64), (1, 64), (64, 64), (65, 64), (65535 * 64, 64), (65535 * 64 + 1, 64),
                        (10**9, 256), (123_456_789, 7)):
        x, y, z = dispatch_grid(items, size)
        assert z == 1 and 1 <= x <= MAX_GROUPS and y >= 1
        assert x * y * size >= items
        assert (y - 1) * x * size < max(items, 1)
    assert dispatch_grid(65535 * 64 + 1, 64) == (65535, 2, 1)
