"""The shared-parameter dispatch (one (u, v) or t array for every model) against the per-sample one.

Lists of single-piece models over one breakpoint array (Bezier patches,
Bezier curves) upload the parameters once and index them by sample in the
shader (``u_shared_parameters``, ``shaders/lib/samples.glsl``); everything
else, and the public ``patch_sample_values`` / ``segment_values``, uploads
one parameter per sample. Both must give the same bits, batched or not,
and both must catch a thread that does not write (the NaN poison is now
written on the GPU by ``compute/poison.comp``).
"""

from __future__ import annotations

import numpy as np
import pytest

from curvepatch.geometry import BezierCurve
from curvepatch.geometry.patch import BezierPatch
from curvepatch.renderer.gpu.evaluator import GpuEvaluator
from curvepatch.renderer.gpu.packing import pack_pieces


@pytest.fixture(params=["float32", "float64"])
def evaluator(request, gl_context):
    return GpuEvaluator(gl_context, request.param)


def _patches(rng, count):
    shapes = [(4, 4), (2, 4), (3, 3), (4, 2)]
    return [BezierPatch(rng.uniform(-2, 2, shapes[k % 4] + (3,)),
                        rng.uniform(0.5, 2, shapes[k % 4]) if k % 3 == 0 else None) for k in range(count)]


def test_shared_patch_dispatch_gives_the_per_sample_bits(evaluator):
    rng = np.random.default_rng(40)
    patches = _patches(rng, 37)
    u = np.concatenate([[0.0, 1.0, 0.0, 1.0], rng.uniform(0, 1, 70)])
    v = np.concatenate([[0.0, 0.0, 1.0, 1.0], rng.uniform(0, 1, 70)])
    packed, piece, local, _ = evaluator.patch_samples(patches, u, v)
    per_sample = evaluator.patch_sample_values(packed, piece.reshape(-1), local.reshape(-1, 2)).reshape(37, u.size, 4, 3)
    points = evaluator.evaluate_patches(patches, u, v)
    du, dv = evaluator.patch_derivatives(patches, u, v)
    normals = evaluator.patch_normals(patches, u, v)
    for k, got in enumerate((points, du, dv, normals)):
        assert got.dtype == np.float64 and got.shape == (37, u.size, 3)
        np.testing.assert_array_equal(got, per_sample[:, :, k])



def test_the_patch_kernel_writes_only_the_records_asked_for(evaluator):
    """Each consecutive run of records (S, dS/du, dS/dv, normal) is what the full four-record dispatch
    gives for it; the output holds only those (a quarter of the writes for positions)."""
    rng = np.random.default_rng(42)
    packed, piece, local, _ = evaluator.patch_samples(_patches(rng, 9), rng.uniform(0, 1, 20), rng.uniform(0, 1, 20))
    args = (packed, piece.reshape(-1), local.reshape(-1, 2))
    full = evaluator.patch_sample_values(*args)
    for records in ((0,), (1, 2), (3,), (2, 3), (0, 1, 2)):
        got = evaluator.patch_sample_values(*args, records=records)
        assert got.shape == (full.shape[0], len(records), 3)
        np.testing.assert_array_equal(got, full[:, records[0]:records[-1] + 1])
    with pytest.raises(ValueError, match="records: expected consecutive"):
        evaluator.patch_sample_values(*args, records=(0, 2))

def test_shared_curve_dispatch_gives_the_per_sample_bits(evaluator):
    rng = np.random.default_rng(41)
    curves = [BezierCurve(rng.uniform(-1, 1, (k % 6 + 2, 2))) for k in range(50)]
    t = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 30)])
    packed, piece, local, _ = evaluator.curve_samples(curves, t)
    for order in (0, 1, 3):
        per_sample = evaluator.segment_values(packed, piece.reshape(-1), local.reshape(-1), order).reshape(50, t.size, 2)
        got = evaluator.curve_derivatives(curves, t, order) if order else evaluator.evaluate_curves(curves, t)
        assert got.dtype == np.float64
        np.testing.assert_array_equal(got, per_sample)


def test_shared_dispatch_batches_rows_and_columns(gl_context):
    """1 KiB buffers: a patch's 64 samples of 64-byte records do not fit one buffer, so the parameters
    are split into column runs as well as the patches into row runs; the bits do not change."""
    rng = np.random.default_rng(42)
    patches = _patches(rng, 9)
    u, v = rng.uniform(0, 1, 64), rng.uniform(0, 1, 64)
    small = GpuEvaluator(gl_context, "float32", max_buffer_bytes=1024)
    whole = GpuEvaluator(gl_context, "float32")
    np.testing.assert_array_equal(small.patch_normals(patches, u, v), whole.patch_normals(patches, u, v))
    curves = [BezierCurve(rng.uniform(-1, 1, (4, 3))) for _ in range(100)]
    t = rng.uniform(0, 1, 40)
    np.testing.assert_array_equal(small.evaluate_curves(curves, t), whole.evaluate_curves(curves, t))


def test_shared_dispatch_catches_unwritten_outputs(gl_context):
    from curvepatch.shaders import compile_compute, preprocess

    evaluator = GpuEvaluator(gl_context, "float32")
    # Skips column 1 of every row: 3 rows x 1 column of 4 left as the GPU's NaN poison.
    lazy = compile_compute(gl_context, preprocess(
        "#version 430\nlayout(local_size_x = 64) in;\n"
        "layout(std430, binding = 2) buffer Out { vec4 outputs[]; };\n"
        "uniform int u_sample_count;\nuniform int u_shared_parameters;\n"
        "void main() { int i = int(gl_GlobalInvocationID.x);"
        " if (i >= u_sample_count || i % u_shared_parameters == 1) return; outputs[i] = vec4(1.0); }\n",
        name="<lazy shared kernel>"))
    packed = pack_pieces([BezierCurve([[0.0, 0.0], [1.0, 1.0]])] * 3)
    with pytest.raises(RuntimeError, match="left 3 of 12 outputs unwritten"):
        evaluator._run_shared_kernel(lazy, packed, np.arange(3), np.zeros(4, np.float32), 1, {})
    # A kernel that writes everything passes, and the poison does not leak into the next dispatch.
    out = evaluator.evaluate_curves([BezierCurve([[0.0, 0.0], [1.0, 1.0]])] * 3, np.linspace(0, 1, 4))
    assert np.isfinite(out).all()


def test_batched_packing_matches_each_models_homogeneous_rows():
    """Polynomial lists are packed with one concatenation; the rows must be each model's own
    homogeneous() rows (zero-padded to (x, y, z, w)), for mixed degrees, with rational lists unchanged."""
    from curvepatch.renderer.gpu.packing import curve_layout, pack_patches

    rng = np.random.default_rng(43)
    curves = [BezierCurve(rng.uniform(-1, 1, (k % 5 + 1, 2))) for k in range(20)]
    patches = _patches(rng, 8)
    polynomial = [p for p in patches if not p.is_rational]
    for packed, items in ((pack_pieces(curves, "float64"), curves), (pack_patches(polynomial, "float64"), polynomial),
                          (pack_patches(patches, "float64"), patches)):
        expected = []
        for item in items:
            rows = item.homogeneous().reshape(-1, item.dimension + 1)
            padded = np.zeros((rows.shape[0], 4))
            padded[:, : item.dimension], padded[:, 3] = rows[:, :-1], rows[:, -1]
            expected.append(padded)
        np.testing.assert_array_equal(packed.control_points, np.concatenate(expected))
        counts = [e.shape[0] for e in expected]
        np.testing.assert_array_equal(packed.table[:, 0], np.concatenate([[0], np.cumsum(counts)[:-1]]))
    layout = curve_layout(curves)
    assert layout.single_pieces and layout.pieces == curves
    np.testing.assert_array_equal(layout.first_piece, np.arange(20))
    assert all(np.array_equal(b, c.breakpoints()) for b, c in zip(layout.breakpoints, curves))
