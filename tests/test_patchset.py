"""PatchSet: the Utah teapot (real data), file errors, topology, continuity, crack-free and adaptive tessellation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from curvepatch.geometry import BezierPatch, GeometryError, PatchSet, load_obj, load_ply, load_stl, models
from curvepatch.geometry.tessellate import EDGES, chordal_error_bound, patch_segment_counts


@pytest.fixture(scope="module")
def teapot_path() -> Path:
    """The packaged teapot file (``geometry/data/teapot.txt``)."""
    return models.tea_set_path("teapot")


@pytest.fixture(scope="module")
def teapot_file(teapot_path) -> PatchSet:
    """The teapot as the file orders it (``orient=None``)."""
    return PatchSet.load(teapot_path, orient=None)


@pytest.fixture(scope="module")
def teapot(teapot_path) -> PatchSet:
    """The teapot as the loader gives it by default: oriented outward."""
    return PatchSet.load(teapot_path)


def raw_teapot(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The one-based index table ``(32, 4, 4)`` and vertex table ``(306, 3)``, parsed here independently of PatchSet."""
    lines = path.read_text().split("\n")
    count = int(lines[0])
    indices = np.array([[int(x) for x in lines[1 + k].split(",")] for k in range(count)]).reshape(count, 4, 4)
    vertex_count = int(lines[1 + count])
    vertices = np.array([[float(x) for x in lines[2 + count + k].split(",")] for k in range(vertex_count)])
    return indices, vertices


def edge_lines(indices: np.ndarray) -> dict:
    """(patch, edge) -> the one-based vertex indices along that patch edge."""
    edges = {}
    for p, grid in enumerate(indices):
        for name, line in (("u0", grid[0]), ("u1", grid[-1]), ("v0", grid[:, 0]), ("v1", grid[:, -1])):
            edges[(p, name)] = tuple(int(i) for i in line)
    return edges


def coordinate_edge_pairs(indices: np.ndarray, vertices: np.ndarray) -> tuple[set, int]:
    """Pairs of patch edges whose control points coincide (either direction), and the collapsed-edge count."""
    by_points: dict = {}
    collapsed = 0
    for key, line in edge_lines(indices).items():
        points = tuple(tuple(vertices[i - 1]) for i in line)
        if len(set(points)) == 1:
            collapsed += 1
            continue
        by_points.setdefault(min(points, points[::-1]), []).append(key)
    return {frozenset(keys) for keys in by_points.values() if len(keys) == 2}, collapsed


def block_edge(mesh_positions, offsets, counts, patch, edge):
    """Mesh positions on one patch edge (in the patch's own edge direction), from the documented layout."""
    cu, cv = counts[patch]
    if edge == "u0":
        local = np.arange(cv + 1)
    elif edge == "u1":
        local = cu * (cv + 1) + np.arange(cv + 1)
    elif edge == "v0":
        local = np.arange(cu + 1) * (cv + 1)
    else:
        local = np.arange(cu + 1) * (cv + 1) + cv
    return mesh_positions[offsets[patch] + local]


def block_offsets(counts) -> np.ndarray:
    return np.concatenate([[0], np.cumsum((counts[:, 0] + 1) * (counts[:, 1] + 1))[:-1]])


def welded_edge_use(mesh):
    """How often each (position-welded) mesh edge is used by a triangle."""
    _, inverse = np.unique(mesh.positions, axis=0, return_inverse=True)
    triangles = inverse.reshape(-1)[mesh.triangles]
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    return uses


def assert_shared_edges_bit_identical(patchset: PatchSet, **kwargs):
    """Tessellate with ``kwargs``; both sides of every shared edge must hold the same vertices bit for bit."""
    counts = patchset.segment_counts(**kwargs)
    mesh = patchset.tessellate(**kwargs)
    offsets = block_offsets(counts)
    for shared in patchset.shared_edges():
        a = block_edge(mesh.positions, offsets, counts, shared.patch_a, shared.edge_a)
        b = block_edge(mesh.positions, offsets, counts, shared.patch_b, shared.edge_b)
        np.testing.assert_array_equal(a, b[::-1] if shared.reversed else b)
    return counts, mesh


def dense_chordal_error(patch, mesh_block_positions, uvs, triangles, samples: int = 6) -> float:
    """Max |S(uv) - flat triangle| over barycentric samples of every triangle (the bound's own measure)."""
    corner_uv, corner_xyz = uvs[triangles], mesh_block_positions[triangles]
    worst = 0.0
    for a in range(samples + 1):
        for b in range(samples + 1 - a):
            weights = np.array([a, b, samples - a - b]) / samples
            uv = np.einsum("k,tkc->tc", weights, corner_uv)
            flat = np.einsum("k,tkc->tc", weights, corner_xyz)
            worst = max(worst, float(np.linalg.norm(patch.evaluate(uv[:, 0], uv[:, 1]) - flat, axis=1).max()))
    return worst


# -- the teapot ---------------------------------------------------------------------------------------
def test_teapot_loads_with_its_documented_shape(teapot_file, teapot_path):
    teapot = teapot_file
    assert len(teapot) == 32
    assert teapot.vertices.shape == (306, 3)
    assert all(p.degree == (3, 3) and not p.is_rational for p in teapot)
    indices, vertices = raw_teapot(teapot_path)
    np.testing.assert_array_equal(teapot.indices + 1, indices)
    np.testing.assert_array_equal(teapot.vertices, vertices)
    np.testing.assert_array_equal(teapot[20].control_net[0, 0], [0.0, 0.0, 3.15])  # lid apex
    lo, hi = teapot.bounding_box()
    # geometry/data/README.md: x -3 .. 3.434 (control points reach 3.525), y -2 .. 2, z 0 .. 3.15.
    np.testing.assert_allclose(lo, [-3.0, -2.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(hi[1:], [2.0, 3.15], atol=1e-9)
    assert abs(hi[0] - 3.434) < 5e-4 and teapot.vertices[:, 0].max() == pytest.approx(3.525)


def test_teapot_topology_matches_the_data(teapot_file, teapot_path):
    indices, vertices = raw_teapot(teapot_path)
    expected, collapsed = coordinate_edge_pairs(indices, vertices)
    found = {frozenset([(s.patch_a, s.edge_a), (s.patch_b, s.edge_b)]) for s in teapot_file.shared_edges()}
    assert found == expected and len(found) == 52 and collapsed == 8
    # 48 of them share vertex indices; the body's bottom ring and the bottom's rim repeat the same
    # coordinates under other indices, so 4 are shared by position only.
    lines = edge_lines(indices)
    by_index = [pair for pair in found if len({min(lines[k], lines[k][::-1]) for k in pair}) == 1]
    assert len(by_index) == 48


def test_teapot_edges_are_c0_and_g1(teapot):
    report = teapot.edge_continuity()
    assert len(report) == 52
    assert all(entry.gap == 0.0 and entry.is_c0 for entry in report)
    # Newell's patches meet tangent-continuously along every shared edge.
    assert max(entry.angle for entry in report) < 1e-12


@pytest.mark.parametrize("segments", [8, 16, 64])
def test_teapot_uniform_tessellation(teapot, teapot_path, segments):
    mesh = teapot.tessellate(segments)
    assert mesh.vertex_count == 32 * (segments + 1) ** 2
    pairs, collapsed = coordinate_edge_pairs(*raw_teapot(teapot_path))
    assert collapsed == 8  # lid apex and bottom centre, four patches each
    assert mesh.triangle_count == 32 * 2 * segments**2 - collapsed * segments  # one sliver per cell dropped
    assert np.all(np.isfinite(mesh.normals))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)
    # Crack-free: the welded mesh is a manifold whose only open edges are the open patch edges.
    uses = welded_edge_use(mesh)
    assert uses.max() == 2
    open_edges = 32 * 4 - 2 * len(pairs) - collapsed
    assert open_edges == 16  # rim top, lid bottom, handle and spout ends
    assert np.count_nonzero(uses == 1) == open_edges * segments


def test_teapot_poles_have_finite_unit_limit_normals(teapot):
    mesh = teapot.tessellate(16)
    for pole, patches in (([0.0, 0.0, 3.15], range(20, 24)), ([0.0, 0.0, 0.0], range(28, 32))):
        at_pole = np.all(mesh.positions == pole, axis=1)
        assert np.count_nonzero(at_pole) == 4 * 17  # the collapsed edge of four patches
        normals = mesh.normals[at_pole]
        np.testing.assert_allclose(np.abs(normals[:, 2]), 1.0, atol=1e-14)  # both poles are flat spots
        assert len(np.unique(np.sign(normals[:, 2]))) == 1  # one orientation
        for k in patches:  # the limit of the neighbouring normals
            v = np.linspace(0.0, 1.0, 5)
            np.testing.assert_allclose(teapot[k].normal(np.full(5, 1e-7), v), teapot[k].normal(np.zeros(5), v), atol=1e-6)


def test_teapot_file_normals_point_inward_until_flipped(teapot_file):
    teapot = teapot_file
    u, v = np.meshgrid(np.linspace(0.1, 0.9, 5), np.linspace(0.1, 0.9, 5))
    for k in range(4, 12):  # the body: outward is away from the z axis
        radial = teapot[k].evaluate(u, v)[..., :2]
        assert np.all(np.einsum("...i,...i", teapot[k].normal(u, v)[..., :2], radial) < 0)
        flipped = teapot.flipped()[k]
        assert np.all(np.einsum("...i,...i", flipped.normal(v, u)[..., :2], radial) > 0)
    flipped = teapot.flipped()
    np.testing.assert_array_equal(flipped.indices, teapot.indices.transpose(0, 2, 1))
    assert len(flipped.shared_edges()) == 52
    assert flipped.tessellate(4).normals[flipped.tessellate(4).positions[:, 2] == 3.15][:, 2].min() > 0.999  # apex up


def test_loaded_teapot_is_oriented_outward_by_reversing_u(teapot, teapot_file):
    # The file's patches all face inward and agree with each other, so every patch is reversed in u.
    np.testing.assert_array_equal(teapot.indices, teapot_file.indices[:, ::-1, :])
    np.testing.assert_array_equal(teapot.vertices, teapot_file.vertices)
    for oriented, stored in zip(teapot, teapot_file):
        np.testing.assert_array_equal(oriented.control_net, stored.control_net[::-1])
    u, v = np.meshgrid(np.linspace(0.1, 0.9, 5), np.linspace(0.1, 0.9, 5))
    for k in range(4, 12):  # the body: outward is away from the z axis
        radial = teapot[k].evaluate(u, v)[..., :2]
        assert np.all(np.einsum("...i,...i", teapot[k].normal(u, v)[..., :2], radial) > 0)
    mesh = teapot.tessellate(4)
    assert mesh.normals[mesh.positions[:, 2] == 3.15][:, 2].min() > 0.999  # the lid apex looks up
    assert mesh.normals[np.all(mesh.positions == 0.0, axis=1)][:, 2].max() < -0.999  # the bottom centre down
    # Neighbours agree: G1 (angle 0, not pi) across every shared edge; a second pass changes nothing.
    assert max(entry.angle for entry in teapot.edge_continuity()) < 1e-12
    assert teapot.oriented() is teapot
    assert teapot_file.tessellate(16).signed_volume() < 0 < teapot.tessellate(16).signed_volume()
    assert models.teapot() is models.teapot() and models.teapot().indices.tolist() == teapot.indices.tolist()
    assert models.teapot(orient=None).indices.tolist() == teapot_file.indices.tolist()


def test_orientation_makes_neighbours_agree_then_faces_out():
    """A closed 1 x 2 x 3 box of six planar bicubic patches facing inward, two neighbouring faces transposed."""
    corners = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 2.0) for z in (0.0, 3.0)])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    s = np.linspace(0.0, 1.0, 4)[:, None, None]
    t = np.linspace(0.0, 1.0, 4)[None, :, None]
    patches = []
    for k, (a, b, c, d) in enumerate(faces):
        p = corners[[a, b, c, d]]
        net = (1 - s) * (1 - t) * p[0] + (1 - s) * t * p[1] + s * t * p[2] + s * (1 - t) * p[3]
        patches.append(BezierPatch(net.transpose(1, 0, 2) if k in (1, 4) else net))
    box = PatchSet(patches)
    assert len(box.shared_edges()) == 12
    # Faces 1 and 4 share one edge: their other 3 + 3 edges disagree with the untransposed faces.
    assert sorted(e.edge.orientations_agree for e in box.edge_continuity()) == [False] * 6 + [True] * 6
    oriented = box.oriented()
    assert all(e.edge.orientations_agree for e in oriented.edge_continuity())
    assert max(e.angle for e in oriented.edge_continuity()) == pytest.approx(np.pi / 2)  # the box's edges
    assert oriented.tessellate(2).signed_volume() == pytest.approx(6.0)  # 1 x 2 x 3, outward
    centre = np.array([0.5, 1.0, 1.5])
    for patch in oriented:  # every normal points away from the centre
        assert np.dot(patch.normal(0.5, 0.5), patch.evaluate(0.5, 0.5) - centre) > 0
    assert PatchSet(list(oriented.flipped())).oriented().tessellate(2).signed_volume() == pytest.approx(6.0)
    with pytest.raises(GeometryError, match="orient: expected 'outward' or None"):
        PatchSet.load("unused.txt", orient="inward")
    with pytest.raises(GeometryError, match="oriented: needs 3D patches"):
        PatchSet([BezierPatch(np.zeros((2, 2, 2)))]).oriented()


def test_shared_edges_between_u_and_v_sides_are_crack_free():
    # Four patches around a saddle, two of them transposed, so u-edges meet v-edges.
    s = np.linspace(0.0, 1.0, 4)
    patches = []
    for ox, oy in ((0, 0), (1, 0), (0, 1), (1, 1)):
        xx, yy = np.meshgrid(ox + s, oy + s, indexing="ij")
        patch = BezierPatch(np.stack([xx, yy, 0.3 * (xx - 1) * (yy - 1) + 0.1 * np.sin(3 * xx)], axis=-1))
        patches.append(patch.transposed() if (ox + oy) % 2 else patch)
    patchset = PatchSet(patches)
    kinds = {(s.edge_a[0], s.edge_b[0]) for s in patchset.shared_edges()}
    assert len(patchset.shared_edges()) == 4 and kinds & {("u", "v"), ("v", "u")}
    for kwargs in ({"nu": 3, "nv": 7}, {"tolerance": 1e-3}):
        counts, mesh = assert_shared_edges_bit_identical(patchset, **kwargs)
        uses = welded_edge_use(mesh)
        assert uses.max() == 2 and np.count_nonzero(uses == 1) == 2 * (counts[0].sum() + counts[3].sum())


def test_teapot_shared_edge_vertices_are_bit_identical(teapot):
    for kwargs in ({"nu": 5, "nv": 9}, {"tolerance": 5e-3}):
        assert_shared_edges_bit_identical(teapot, **kwargs)


def test_teapot_exports_round_trip(teapot, tmp_path):
    mesh = teapot.tessellate(16)
    used = np.unique(mesh.triangles)
    assert mesh.vertex_count - used.size == 8  # the pole corners only collapsed triangles used
    lo, hi = mesh.positions[used].min(axis=0), mesh.positions[used].max(axis=0)
    for name, reader in (("teapot.obj", load_obj), ("teapot.ply", load_ply)):
        mesh.save(tmp_path / name)
        back = reader(tmp_path / name)
        assert back.vertex_count == used.size  # the writers leave out unreferenced vertices
        assert np.unique(back.triangles).size == back.vertex_count
        np.testing.assert_array_equal(back.positions, mesh.positions[used])
        np.testing.assert_array_equal(back.positions[back.triangles], mesh.positions[mesh.triangles])
        np.testing.assert_array_equal(back.normals[back.triangles], mesh.normals[mesh.triangles])
        np.testing.assert_array_equal(back.uvs[back.triangles], mesh.uvs[mesh.triangles])
        np.testing.assert_array_equal(back.bounding_box()[0], lo)
        np.testing.assert_array_equal(back.bounding_box()[1], hi)
        assert back.triangle_count == mesh.triangle_count
        assert back.signed_volume() == pytest.approx(mesh.signed_volume(), rel=1e-12) and mesh.signed_volume() > 0
    mesh.save_stl(tmp_path / "teapot.stl")
    back = load_stl(tmp_path / "teapot.stl")
    single = mesh.positions[used].astype(np.float32)
    assert back.vertex_count == np.unique(single, axis=0).shape[0]  # STL welds corners by position
    np.testing.assert_array_equal(back.bounding_box()[0], lo.astype(np.float32))
    np.testing.assert_array_equal(back.bounding_box()[1], hi.astype(np.float32))
    assert back.triangle_count == mesh.triangle_count
    assert back.signed_volume() == pytest.approx(mesh.signed_volume(), rel=1e-5)


def test_teapot_adaptive_tessellation_meets_its_tolerance(teapot):
    tolerance = 2e-2
    counts = teapot.segment_counts(tolerance=tolerance)
    mesh = teapot.tessellate(tolerance=tolerance)
    offsets = block_offsets(counts)
    worst = 0.0
    for k, patch in enumerate(teapot):
        own = patch_segment_counts(patch, tolerance)
        assert counts[k, 0] >= own[0] and counts[k, 1] >= own[1]  # unification only raises counts
        size = (counts[k, 0] + 1) * (counts[k, 1] + 1)
        inside = np.all((mesh.triangles >= offsets[k]) & (mesh.triangles < offsets[k] + size), axis=1)
        worst = max(worst, dense_chordal_error(patch, mesh.positions, mesh.uvs, mesh.triangles[inside]))
    assert worst <= tolerance
    assert worst > tolerance / 20  # and not wastefully fine


def test_bound_formula_is_an_upper_bound_and_counts_meet_it():
    rng = np.random.default_rng(4)
    for rational in (False, True):
        net = rng.uniform(-1, 1, (4, 3, 3))
        patch = BezierPatch(net, rng.uniform(0.5, 2.0, (4, 3)) if rational else None)
        for tolerance in (1e-1, 1e-2):
            nu, nv = patch_segment_counts(patch, tolerance)
            assert chordal_error_bound(patch, nu, nv) <= tolerance
            mesh = PatchSet([patch]).tessellate(tolerance=tolerance)
            assert dense_chordal_error(patch, mesh.positions, mesh.uvs, mesh.triangles) <= tolerance


def test_gpu_levels_agree_across_shared_edges(teapot_file):
    teapot = teapot_file
    inner, outer = teapot.tessellation_levels(1e-2)
    assert inner.shape == (32, 2) and outer.shape == (32, 4) and inner.min() >= 1
    for shared in teapot.shared_edges():
        assert outer[shared.patch_a, EDGES.index(shared.edge_a)] == outer[shared.patch_b, EDGES.index(shared.edge_b)]
    assert outer[20, EDGES.index("u0")] == 1  # the collapsed apex edge needs no segments
    # An edge level meets the tolerance on its own curve (chords of the edge polyline).
    patch = teapot[8]
    count = outer[8, EDGES.index("v0")]
    t = np.linspace(0, 1, count + 1)
    dense = np.linspace(0, 1, 2001)
    curve = patch.evaluate(dense, 0.0)
    chords = np.interp(dense, t, np.arange(count + 1))  # position along the polyline
    k = np.minimum(chords.astype(int), count - 1)
    f = (chords - k)[:, None]
    polyline = (1 - f) * patch.evaluate(t[k], 0.0) + f * patch.evaluate(t[k + 1], 0.0)
    assert np.linalg.norm(curve - polyline, axis=1).max() <= 1e-2


# -- synthetic sets ----------------------------------------------------------------------------------------
def two_patches(crease_angle: float = 0.0, crack: float = 0.0) -> PatchSet:
    """Two bicubic patches on either side of the edge x = 0 (z = 0 plane, folded by ``crease_angle``)."""
    s = np.linspace(0.0, 1.0, 4)
    xx, yy = np.meshgrid(s, s, indexing="ij")
    right = np.stack([xx, yy, np.zeros_like(xx)], axis=-1)  # u along +x from the edge x = 0
    left = np.stack([-xx * np.cos(crease_angle), yy, xx * np.sin(crease_angle)], axis=-1)[:, ::-1]
    left = left.copy()
    left[0, 1:3, 2] += crack  # move the edge's interior control points off the shared edge
    return PatchSet([BezierPatch(right), BezierPatch(left)])


def test_continuity_report_measures_creases_and_cracks():
    smooth = two_patches().edge_continuity()
    assert len(smooth) == 1 and smooth[0].gap == 0.0
    # `left` runs u away from the edge in -x with v reversed, so its normals point the same way (+z).
    assert smooth[0].angle < 1e-12 and smooth[0].edge.reversed
    creased = two_patches(crease_angle=0.3).edge_continuity()
    assert creased[0].angle == pytest.approx(0.3, abs=1e-12)
    cracked = two_patches(crack=0.01).edge_continuity()[0]
    # The edge curve bulges by 3/4 of the control-point offset at its middle (b_1 + b_2 at t = 1/2).
    assert cracked.gap == pytest.approx(0.0075, rel=1e-9) and not cracked.is_c0


def test_lens_edges_with_shared_corners_are_not_neighbours():
    # Two strips over the same two straight sides (x = 0 and x = 1 lines along y), one bulging up, one down:
    # their u0 edges (and u1 edges) share both corners but are the two halves of a closed loop, not a seam.
    bulge = np.array([0.0, 0.3, 0.3, 0.0])
    x = np.linspace(0.0, 1.0, 4)
    up = np.stack([np.stack([x, np.full(4, y), bulge], axis=-1) for y in (0.0, 1.0)])  # (2, 4, 3)
    down = up * [1.0, 1.0, -1.0]
    patches = PatchSet([BezierPatch(up), BezierPatch(down)])
    shared = {(s.edge_a, s.edge_b) for s in patches.shared_edges()}
    assert shared == {("v0", "v0"), ("v1", "v1")}  # the straight sides are identical, so shared


def test_crack_free_counts_propagate_along_chains():
    strip = []
    for k in range(3):
        xx, yy = np.meshgrid(np.linspace(k, k + 1, 4), np.linspace(0, 1, 4), indexing="ij")
        strip.append(BezierPatch(np.stack([xx, yy, np.zeros((4, 4))], axis=-1)))
    patches = PatchSet(strip)  # three patches in a row along u, sharing u-edges
    counts = patches.unify_counts(np.array([[2, 3], [5, 7], [1, 1]]))
    np.testing.assert_array_equal(counts, [[2, 7], [5, 7], [1, 7]])
    with pytest.raises(GeometryError, match="unify_counts"):
        patches.tessellate_counts(np.array([[2, 3], [5, 7], [1, 1]]))
    with pytest.raises(GeometryError, match="counts"):
        patches.unify_counts(np.array([[2, 0], [5, 7], [1, 1]]))


# -- files -------------------------------------------------------------------------------------------------
def test_save_load_round_trip_and_space_separated_input(teapot, tmp_path):
    path = tmp_path / "copy.txt"
    teapot.save(path)
    again = PatchSet.load(path)
    np.testing.assert_array_equal(again.vertices, teapot.vertices)
    np.testing.assert_array_equal(again.indices, teapot.indices)
    spaced = tmp_path / "spaced.txt"
    spaced.write_text(path.read_text().replace(",", " ").replace("\n", "\n\n", 3))
    np.testing.assert_array_equal(PatchSet.load(spaced).vertices, teapot.vertices)
    # A set built from patches gets a deduplicated vertex table.
    built = PatchSet(list(teapot))
    built.save(tmp_path / "built.txt")
    reloaded = PatchSet.load(tmp_path / "built.txt")
    assert reloaded.vertices.shape == (np.unique(teapot.vertices[np.unique(teapot.indices)], axis=0).shape[0], 3)
    for a, b in zip(reloaded, teapot):
        np.testing.assert_array_equal(a.control_net, b.control_net)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["built.txt", "copy.txt", "spaced.txt"]


def test_only_bicubic_polynomial_sets_can_be_saved(tmp_path):
    with pytest.raises(GeometryError, match=r"patches\[0\].*bicubic"):
        PatchSet([BezierPatch(np.zeros((3, 4, 3)))]).save(tmp_path / "x.txt")
    assert not (tmp_path / "x.txt").exists()


GOOD = "1\n" + ",".join(str(i) for i in range(1, 17)) + "\n16\n" + "".join(f"{i},{i % 4},{i // 4}\n" for i in range(16))


@pytest.mark.parametrize(
    "text, match",
    [
        ("", r"p\.txt: the file is empty"),
        ("   \n\n", r"the file is empty"),
        ("two\n", r"p\.txt:1: the patch count: expected an integer, got 'two'"),
        ("0\n", r"p\.txt:1: the patch count: must be >= 1"),
        ("2\n" + GOOD[2:], r"p\.txt:3: patch 2: expected 16 vertex indices, got 1"),
        (GOOD.replace(",16\n16", ",x\n16"), r"p\.txt:2: patch 1, field 16: expected an integer vertex index, got 'x'"),
        (GOOD.replace(",16\n16", ",17\n16"), r"p\.txt:2: patch 1, field 16: vertex index 17 is out of range 1..16"),
        (GOOD.replace("1,2,3", "0,2,3", 1), r"p\.txt:2: patch 1, field 1: vertex index 0 is out of range"),
        (GOOD.replace("1,2,3", "1,,3", 1), r"p\.txt:2: empty field"),
        (GOOD.rsplit("\n", 3)[0] + "\n", r"p\.txt:18: unexpected end of file; expected vertex line 15 of 16"),
        (GOOD.replace("\n16\n", "\n16.5\n"), r"p\.txt:3: the vertex count: expected an integer, got '16.5'"),
        (GOOD.replace("0,0,0", "0,zero,0"), r"p\.txt:4: vertex 1, y: expected a number, got 'zero'"),
        (GOOD.replace("0,0,0", "0,0,nan"), r"p\.txt:4: vertex 1, z: non-finite"),
        (GOOD.replace("0,0,0", "0,0"), r"p\.txt:4: vertex 1: expected 3 coordinates, got 2"),
        (GOOD + "1,2,3\n", r"p\.txt:20: unexpected content '1,2,3' after the last vertex"),
        ("1\n1,2,3\n", r"p\.txt:2: patch 1: expected 16 vertex indices, got 3"),
        ("1\n", r"p\.txt:2: unexpected end of file; expected patch line 1 of 1"),
    ],
)
def test_malformed_patch_files_raise_naming_the_line(tmp_path, text, match):
    path = tmp_path / "p.txt"
    path.write_text(text)
    with pytest.raises(GeometryError, match=match):
        PatchSet.load(path)


def test_the_good_file_of_the_error_cases_loads(tmp_path):
    path = tmp_path / "p.txt"
    path.write_text(GOOD)
    patches = PatchSet.load(path)
    assert len(patches) == 1 and patches.vertices.shape == (16, 3)
    with pytest.raises(GeometryError, match="cannot read"):
        PatchSet.load(tmp_path / "absent.txt")


def test_from_indexed_copies_the_callers_vertex_table():
    vertices = np.random.default_rng(8).uniform(-1.0, 1.0, (16, 3))
    patches = PatchSet.from_indexed(vertices, np.arange(16).reshape(1, 4, 4))
    assert vertices.flags.writeable and not patches.vertices.flags.writeable
    vertices[0] = 9.0
    assert patches.vertices[0, 0] != 9.0 and patches[0].control_net[0, 0, 0] != 9.0


def test_patchset_construction_errors():
    with pytest.raises(GeometryError, match="at least one"):
        PatchSet([])
    with pytest.raises(GeometryError, match=r"patches\[1\]: expected a BezierPatch"):
        PatchSet([BezierPatch(np.zeros((2, 2, 3))), "patch"])
    with pytest.raises(GeometryError, match="one dimension"):
        PatchSet([BezierPatch(np.zeros((2, 2, 3))), BezierPatch(np.zeros((2, 2, 2)))])
    with pytest.raises(GeometryError, match="out of range"):
        PatchSet.from_indexed(np.zeros((4, 3)), np.arange(16).reshape(1, 4, 4))
    with pytest.raises(GeometryError, match="tolerance"):
        PatchSet([BezierPatch(np.zeros((2, 2, 3)))]).tessellate(tolerance=-1.0)
    with pytest.raises(GeometryError, match="either"):
        PatchSet([BezierPatch(np.zeros((2, 2, 3)))]).tessellate(4, tolerance=1.0)


def test_tolerance_counts_are_planned_from_bounds_kept_across_tolerances(monkeypatch):
    """segment_counts(tolerance=...) equals each patch's own patch_segment_counts, unified, at any
    tolerance; the tolerance-independent bounds and edge chains are computed once (a re-plan at a new
    tolerance, as the compute and cpu render pipelines do while zooming, evaluates no bound again)."""
    import curvepatch.geometry.patchset as patchset_module

    rng = np.random.default_rng(8)
    base = rng.uniform(-1, 1, (4, 4, 3))
    # Two patches sharing the edge u = 1 / u = 0 (a C0 seam), and a third on its own.
    right = base.copy()
    right[:, :, 0] += 2.0
    right[0] = base[-1]
    patches = PatchSet([BezierPatch(base), BezierPatch(right), BezierPatch(rng.uniform(2, 3, (3, 4, 3)))])
    for tolerance in (0.1, 0.01, 0.003):
        independent = patches.unify_counts(np.array([patch_segment_counts(p, tolerance) for p in patches.patches]))
        np.testing.assert_array_equal(patches.segment_counts(tolerance=tolerance), independent)

    def no_bounds(patch):
        raise AssertionError("a re-plan evaluated the bounds again")

    monkeypatch.setattr(patchset_module, "patch_count_numerators", no_bounds)
    monkeypatch.setattr(PatchSet, "shared_edges", lambda self: pytest.fail("a re-plan searched the edges again"))
    counts = patches.segment_counts(tolerance=0.0005)
    assert counts[0, 1] == counts[1, 1]  # the seam (an edge along v) ties the v counts of both sides
    with pytest.raises(GeometryError, match="tolerance: 1e-12 would need .* segments along"):
        patches.segment_counts(tolerance=1e-12)
