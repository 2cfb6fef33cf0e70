"""Tessellation levels (CPU planning and the GPU control stage), sub-domain density, crack-free edges."""

from __future__ import annotations

import numpy as np
import pytest

from curvepatch import geometry
from curvepatch.geometry import BezierCurve
from curvepatch.geometry.patch import BezierPatch
from curvepatch.geometry.tessellate import edge_coefficients
from curvepatch.renderer.gpu.consistency import EPS32
from curvepatch.renderer.gpu.context import make_current
from curvepatch.renderer.gpu.evaluator import GpuEvaluator
from curvepatch.renderer.gpu.packing import unpack_patches, unpack_pieces
from curvepatch.geometry.tessellate import net_curve_count, net_patch_counts
from curvepatch.renderer.gpu.levels import (
    SOFTWARE_SAFE_LEVEL,
    uniform_starts,
    safe_level,
    split_counts,
)

@pytest.fixture(scope="module")
def teapot_patches():
    return list(geometry.teapot().patches)


@pytest.fixture()
def ev(gl_context):
    return GpuEvaluator(gl_context, "float32")


def test_safe_level_caps_llvmpipe(ev):
    assert ev.info.is_software  # the CI machines render with llvmpipe
    assert safe_level(ev.info) == SOFTWARE_SAFE_LEVEL == 32
    assert ev.level_cap == 32


def test_density_splits():
    np.testing.assert_array_equal(uniform_starts(256, 32), np.arange(9) * 32)  # 8 sub-domains of 32
    np.testing.assert_array_equal(uniform_starts(100, 32), [0, 25, 50, 75, 100])
    np.testing.assert_array_equal(uniform_starts(97, 32), [0, 24, 48, 72, 97])  # a prime: 24, 24, 24, 25
    np.testing.assert_array_equal(uniform_starts(32, 32), [0, 32])
    np.testing.assert_array_equal(uniform_starts(1, 32), [0, 1])
    subdivisions, levels = split_counts([1, 31, 32, 33, 200], 32)
    assert subdivisions == 7
    np.testing.assert_array_equal(levels, [1, 5, 5, 5, 29])
    assert np.all(levels * subdivisions >= [1, 31, 32, 33, 200])


def test_wang_count_for_a_parabola():
    # C(t) = (t, a t^2) on [0, 1] has |C''| = 2a; chords of n uniform segments deviate by 2a / (8 n^2).
    a = 3.0
    curve = BezierCurve([[0.0, 0.0], [0.5, 0.0], [1.0, a]])
    for tolerance in (0.1, 0.01, 1e-3):
        n = net_curve_count(curve, tolerance)
        assert 2 * a / (8 * n**2) <= tolerance < 2 * a / (8 * (n - 1) ** 2) if n > 1 else True


def test_screen_space_counts_scale_with_the_projection():
    rng = np.random.default_rng(1)
    net = rng.uniform(-1, 1, (4, 4, 3))
    net[..., 2] = 0.0  # planar in z = 0: the projection below only scales it
    patch = BezierPatch(net)
    # An orthographic map x_px = (x * s * 0.5 + 0.5) * W: pixels are object units times s W / 2.
    s, width = 0.5, 800.0
    projection = np.diag([s, s, s, 1.0])
    screen_inner, screen_outer = net_patch_counts(patch, 1.0, projection, (width, width))
    object_inner, object_outer = net_patch_counts(patch, 1.0 / (s * width / 2), None)
    np.testing.assert_array_equal(screen_inner, object_inner)
    np.testing.assert_array_equal(screen_outer, object_outer)
    with pytest.raises(geometry.GeometryError, match="behind the eye"):
        net_patch_counts(patch, 1.0, np.diag([1.0, 1.0, 1.0, -1.0]), (10, 10))


def _expected_vertices(levels: np.ndarray, subdivisions: int) -> int:
    """Distinct vertices of one patch drawn as S x S quads with equal_spacing (point mode).

    Per sub-domain: (i0 - 1)(i1 - 1) interior vertices plus one per outer
    segment; an inner level of 1 counts as 2 unless every level is 1 (GL 4.5, 11.2.2.2).
    """
    inner_u, inner_v, u0, v0, u1, v1 = (int(x) for x in levels)
    total = 0
    for y in range(subdivisions):
        for x in range(subdivisions):
            outer = [u0 if x == 0 else inner_v, v0 if y == 0 else inner_u,
                     u1 if x == subdivisions - 1 else inner_v, v1 if y == subdivisions - 1 else inner_u]
            if inner_u == inner_v == 1 and all(o == 1 for o in outer):
                total += 4
            else:
                total += (max(inner_u, 2) - 1) * (max(inner_v, 2) - 1) + sum(outer)
    return total


@pytest.mark.parametrize("tolerance", [0.02, 0.002])
def test_gpu_control_stage_levels_match_the_cpu_plan(ev, teapot_patches, tolerance):
    capture = ev.tessellate_patches(teapot_patches, tolerance=tolerance)
    counts = np.array([np.concatenate(net_patch_counts(p, tolerance)) for p in teapot_patches])
    subdivisions, levels = split_counts(counts, ev.level_cap)
    assert capture.subdivisions == subdivisions
    assert (subdivisions > 1) == (tolerance < 0.01)  # the finer tolerance needs sub-domains on llvmpipe
    per_patch = np.bincount(capture.primitive, minlength=len(teapot_patches))
    expected = [_expected_vertices(levels[k], subdivisions) for k in range(len(teapot_patches))]
    np.testing.assert_array_equal(per_patch, expected)


def _shared_edges(patches) -> list[tuple[int, str, int, str]]:
    """``(k, edge, k2, edge2)`` for the edges two patches share with identical control points."""
    shared = geometry.PatchSet(patches).shared_edges()
    return [(s.patch_a, s.edge_a, s.patch_b, s.edge_b) for s in shared if s.gap == 0.0]


def _bits(values: np.ndarray) -> np.ndarray:
    """float32 bit patterns of captured values (captured float32, carried as float64: exact)."""
    return np.ascontiguousarray(values, dtype=np.float32).view(np.uint32)


def _edge_vertices(capture, k: int, edge: str) -> np.ndarray:
    """Distinct float32 bit patterns of the positions patch ``k`` put on ``edge``, sorted."""
    return np.unique(_bits(capture.positions[capture.edge_rows(k, edge)]), axis=0)


def _assert_shared_edges_bit_identical(capture, patches) -> int:
    """Both patches of every shared edge put the very same float32 vertices on it; returns the edge count."""
    shared = _shared_edges(patches)
    for k, name, k2, name2 in shared:
        mine, theirs = _edge_vertices(capture, k, name), _edge_vertices(capture, k2, name2)
        assert mine.shape[0] > 2, (k, name)
        np.testing.assert_array_equal(mine, theirs, err_msg=f"patch {k} {name} vs patch {k2} {name2}")
    return len(shared)


@pytest.fixture(scope="module")
def teapot_capture(_session_gl_context, teapot_patches):
    """The teapot tessellated by the GPU's own levels at tolerance 0.002 (sub-domains on llvmpipe)."""
    make_current(_session_gl_context)
    return GpuEvaluator(_session_gl_context, "float32").tessellate_patches(teapot_patches, tolerance=0.002)


def test_shared_edges_are_bit_identical(teapot_capture, teapot_patches):
    """Every shared teapot edge: the same vertex count from both patches (no T-junction) at bitwise-equal
    float32 positions (no crack, not even one ulp), with sub-domain splits on the patch edges."""
    assert teapot_capture.subdivisions > 1  # sub-domain borders on the patch edges are exercised too
    assert _assert_shared_edges_bit_identical(teapot_capture, teapot_patches) >= 40


def _across(net: np.ndarray, edge: str) -> np.ndarray:
    """Differences from ``edge``'s control points to the adjacent row of the net, along the edge."""
    inner = {"u0": net[1:], "u1": net[:-1], "v0": net[:, 1:], "v1": net[:, :-1]}[edge]
    return edge_coefficients(inner, edge) - edge_coefficients(net, edge)


def _edge_normals(capture, k: int, edge: str) -> dict[bytes, np.ndarray]:
    """Unit normals at patch ``k``'s vertices on ``edge`` (corners left out), keyed by position bits."""
    rows = capture.edge_rows(k, edge)
    rows = rows[~np.isin(capture.parameters[rows], (0.0, 1.0)).all(axis=1)]
    return {position.tobytes(): normal for position, normal in zip(_bits(capture.positions[rows]), capture.vectors[rows])}


def test_normals_on_shared_edges_come_from_the_shared_data(teapot_capture, teapot_patches):
    """Edge normals are cross(S_a, S_b) with S_b from the shared edge and S_a from the row differences:
    where the stored nets mirror each other across the seam (C1 in float32, 32 teapot seams) both
    patches get the same normal up to orientation, bit for bit; elsewhere (G1 seams) within 1e-5 rad."""
    nets = [p.control_net for p in unpack_patches(teapot_capture.packed)]  # the float32 data drawn
    mirrored = 0
    for k, name, k2, name2 in _shared_edges(teapot_patches):
        mine, theirs = _edge_normals(teapot_capture, k, name), _edge_normals(teapot_capture, k2, name2)
        assert mine.keys() == theirs.keys() and len(mine) > 0
        a = np.array([mine[key] for key in mine])
        b = np.array([theirs[key] for key in mine])
        d, d2 = _across(nets[k], name), _across(nets[k2], name2)
        if np.array_equal(d, -d2) or np.array_equal(d, -d2[::-1]):
            assert np.array_equal(a, b) or np.array_equal(a, -b), (k, name, k2, name2)
            mirrored += 1
        else:
            sine = np.linalg.norm(np.cross(a, b), axis=1)
            assert sine.max() <= 1e-5, (k, name, k2, name2)
    assert mirrored == 32


@pytest.mark.parametrize("level", [3, 7, 10])
def test_c1_seam_normals_are_opposite_bit_for_bit(ev, level):
    """Two bicubic patches joined C1 exactly in float32 (B's first rows mirror A's last two; data on a
    1/1024 grid, so 2 P3 - P2 is exact), B run the other way along the seam: B's normals on the seam are
    exactly -1 times A's (its parameter frame is reflected). Levels 3, 7, 10 put the seam vertices at
    parameters whose basis values round."""
    rng = np.random.default_rng(5)
    a = rng.integers(-2048, 2048, (4, 4, 3)) / 1024.0
    b = rng.integers(-2048, 2048, (4, 4, 3)) / 1024.0
    b[0], b[1] = a[3], 2.0 * a[3] - a[2]
    capture = ev.tessellate_patches([BezierPatch(a), BezierPatch(b[:, ::-1])], level)
    mine, theirs = _edge_normals(capture, 0, "u1"), _edge_normals(capture, 1, "u0")
    assert len(mine) == level - 1 and mine.keys() == theirs.keys()  # positions bit-identical
    np.testing.assert_array_equal(np.array([mine[key] for key in mine]), -np.array([theirs[key] for key in mine]))


def test_subdomain_borders_and_shared_edges_bit_identical_at_256_per_edge(ev, teapot_patches):
    """The 8 x 8 split path: neighbouring instances of one patch put bitwise-equal vertices (positions and
    normals) on their common border, and neighbouring patches on their shared edges."""
    # Two body and two bottom patches: four shared edges, two of them run in opposite directions.
    patches = [teapot_patches[k] for k in (8, 9, 30, 31)]
    capture = ev.tessellate_patches(patches, 256)
    assert (capture.subdivisions, capture.level) == (8, 256)
    assert _assert_shared_edges_bit_identical(capture, patches) == 4
    for k in range(len(patches)):
        mine = capture.primitive == k
        keys = _bits(capture.parameters[mine])
        _, first, group = np.unique(keys, axis=0, return_index=True, return_inverse=True)
        assert first.size == 257 * 257  # border vertices from both sides have the same (u, v), bit for bit
        assert np.bincount(group.reshape(-1)).max() == 4  # inner cell corners come from four instances
        for values in (capture.positions[mine], capture.vectors[mine]):
            bits = _bits(values)
            np.testing.assert_array_equal(bits, bits[first][group.reshape(-1)])



def test_a_level_the_sub_domains_cannot_share_evenly_is_drawn_exactly(ev, teapot_patches):
    """37 segments per edge at llvmpipe's cap of 32: two sub-domains of 18 and 19, every vertex on the
    1/37 grid (the compute pipeline's uniform grid), 38 x 38 distinct (u, v) per patch, and shared edges
    still bit-identical although a neighbour that runs an edge the other way sees the 19 first."""
    capture = ev.tessellate_patches(teapot_patches, 37)
    assert (capture.subdivisions, capture.level) == (2, 37)
    for k in range(len(teapot_patches)):
        uv = capture.parameters[capture.primitive == k]
        np.testing.assert_allclose(uv * 37, np.round(uv * 37), atol=1e-5)  # k / 37 (a float32 division)
        assert np.unique(uv, axis=0).shape[0] == 38 * 38
    assert _assert_shared_edges_bit_identical(capture, teapot_patches) >= 40
    curves = ev.tessellate_curves([BezierCurve(np.array([[0.0, 0.0], [1.0, 2.0], [3.0, -1.0], [4.0, 0.5]]))], 97)
    assert (curves.subdivisions, curves.level) == (4, 97)
    t = np.unique(curves.parameters[:, 0])
    np.testing.assert_allclose(t, np.arange(98) / 97, atol=1e-6)

def test_256_segments_per_edge_is_correct_geometry(ev, teapot_patches):
    patches = [teapot_patches[0], teapot_patches[20]]  # a body patch and a lid patch with the apex
    capture = ev.tessellate_patches(patches, 256)
    assert (capture.subdivisions, capture.level) == (8, 256)  # 8 sub-domains of level 32, never above the cap
    references = unpack_patches(capture.packed)
    for k, reference in enumerate(references):
        mine = capture.primitive == k
        u, v = capture.parameters[mine, 0], capture.parameters[mine, 1]
        assert np.unique(np.round(u * 256)).size == 257 and np.unique(np.round(v * 256)).size == 257
        np.testing.assert_allclose(u * 256, np.round(u * 256), atol=1e-3)  # on the 1/256 grid
        expected = reference.evaluate(u, v)
        scale = np.linalg.norm(reference.control_net, axis=2).max()
        assert np.abs(capture.positions[mine] - expected).max() <= 8 * EPS32 * scale
        assert np.isfinite(capture.vectors[mine]).all()


def test_compute_pipeline_shared_edges_are_bit_identical(gl_context, teapot_patches):
    """The "compute" render pipeline (render/mesh_patches.comp, grids of PatchSet.segment_counts) evaluates
    its vertices with lib/patch.glsl from grid pairs: shared teapot edges coincide bit for bit there too."""
    from curvepatch.renderer.pipelines.planning import Density
    from curvepatch.renderer.pipelines.programs import Programs
    from curvepatch.renderer.pipelines.compute import ComputePipeline
    from curvepatch.renderer.scene.scene import Scene

    scene = Scene.from_json({"objects": [{"type": "patch_set", "model": "teapot"}]})
    surface = ComputePipeline(gl_context, Programs(gl_context)).surface(scene.objects[0])
    tolerance = 0.002
    surface.build(Density(tolerance), frame=None)  # the vertex buffer a draw at this object-space tolerance would use
    counts = surface.patch_set.segment_counts(tolerance=tolerance)
    sizes = (counts[:, 0] + 1) * (counts[:, 1] + 1)
    records = np.frombuffer(surface.batch.vbo.read(), dtype=np.float32).reshape(-1, 12)[: sizes.sum()]
    grids = np.split(records, np.cumsum(sizes)[:-1])

    def edge_vertices(k: int, edge: str) -> np.ndarray:
        grid = grids[k].reshape(counts[k, 0] + 1, counts[k, 1] + 1, 12)[..., :3]  # xyz of MeshVertex
        return np.unique(_bits(edge_coefficients(grid, edge)), axis=0)

    shared = _shared_edges(list(surface.patch_set.patches))
    assert len(shared) >= 40
    for k, name, k2, name2 in shared:
        np.testing.assert_array_equal(edge_vertices(k, name), edge_vertices(k2, name2), err_msg=f"{k} {name} {k2} {name2}")


def test_curve_isolines_capture_their_parameters(ev):
    rng = np.random.default_rng(12)
    curves = [BezierCurve(rng.uniform(-1, 1, (n + 1, 2))) for n in (1, 3, 9, 15)]
    capture = ev.tessellate_curves(curves, 100)
    assert (capture.subdivisions, capture.level) == (4, 100)
    references = unpack_pieces(capture.packed)
    for k, reference in enumerate(references):
        mine = capture.primitive == k
        t = capture.parameters[mine, 0]
        assert np.unique(np.round(t * 100)).size == 101
        np.testing.assert_allclose(capture.tess_coord[mine, 1], 0.0)  # isoline at gl_TessCoord.y = 0
        scale = np.linalg.norm(reference.control_points, axis=1).max()
        assert np.abs(capture.positions[mine] - reference.evaluate(t)).max() <= 8 * EPS32 * scale
        assert np.abs(capture.vectors[mine] - reference.derivative(t)).max() <= 8 * EPS32 * scale * 2 * reference.degree


def test_curve_piece_borders_and_segment_joints_are_bit_identical(ev):
    """Isolines split into S = 4 instances: a vertex on a border between two pieces is evaluated from
    both at the same t (bitwise equal position and tangent); consecutive Bezier pieces of a spline
    meet at bitwise-equal points (de Casteljau at t = 0, 1 returns the shared control point)."""
    rng = np.random.default_rng(3)
    spline = geometry.interpolating_bspline(rng.uniform(-1, 1, (7, 3)))
    capture = ev.tessellate_curves([spline], 100)
    assert capture.subdivisions == 4
    keys = np.stack([capture.primitive, _bits(capture.parameters[:, 0]).astype(np.int64)], axis=1)
    _, first, group = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    group = group.reshape(-1)
    assert np.bincount(group).max() == 2  # piece borders come from two instances
    for values in (capture.positions, capture.vectors):
        np.testing.assert_array_equal(_bits(values), _bits(values)[first][group])
    segments = capture.packed.count
    assert segments >= 4
    ends = [capture.positions[(capture.primitive == k) & (capture.parameters[:, 0] == t)] for k in range(segments)
            for t in (0.0, 1.0)]
    for k in range(segments - 1):
        np.testing.assert_array_equal(_bits(ends[2 * k + 1][:1]), _bits(ends[2 * k + 2][:1]))


def test_curve_levels_from_tolerance(ev):
    curves = [BezierCurve([[0.0, 0.0], [0.5, 0.0], [1.0, 3.0]]), BezierCurve([[0.0, 0.0], [1.0, 1.0]])]
    capture = ev.tessellate_curves(curves, tolerance=1e-3)
    counts = [net_curve_count(c, 1e-3) for c in curves]
    subdivisions, levels = split_counts(counts, ev.level_cap)
    per_curve = np.bincount(capture.primitive, minlength=2)
    np.testing.assert_array_equal(per_curve, subdivisions * (levels + 1))
