"""Mesh: validation, merge, OBJ / binary STL / PLY writers and readers, atomic writes, malformed files."""

from __future__ import annotations

import os
import struct

import numpy as np
import pytest

from curvepatch.geometry import GeometryError, Mesh, load_mesh, load_obj, load_ply, load_stl


def tetrahedron(with_attributes: bool = True) -> Mesh:
    positions = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]) + 0.1
    triangles = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    if not with_attributes:
        return Mesh(positions, triangles)
    normals = positions - positions.mean(axis=0)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    uvs = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1 / 3, 2 / 3]])
    return Mesh(positions, triangles, normals, uvs)


def test_validation_names_the_argument():
    with pytest.raises(GeometryError, match="positions"):
        Mesh(np.zeros((3, 2)), [[0, 1, 2]])
    with pytest.raises(GeometryError, match="out of range"):
        Mesh(np.zeros((3, 3)), [[0, 1, 3]])
    with pytest.raises(GeometryError, match="triangles"):
        Mesh(np.zeros((3, 3)), [[0, 1]])
    with pytest.raises(GeometryError, match="integers"):
        Mesh(np.zeros((3, 3)), [[0, 1, 1.5]])
    with pytest.raises(GeometryError, match="normals"):
        Mesh(np.zeros((3, 3)), [[0, 1, 2]], normals=np.zeros((2, 3)))
    with pytest.raises(GeometryError, match="uvs"):
        Mesh(np.zeros((3, 3)), [[0, 1, 2]], uvs=np.full((3, 2), np.nan))


def test_merge_offsets_indices_and_keeps_common_attributes():
    a = tetrahedron()
    b = Mesh(a.positions + 5.0, a.triangles)
    merged = Mesh.merge([a, b])
    assert merged.vertex_count == 8 and merged.triangle_count == 8
    np.testing.assert_array_equal(merged.triangles[4:], a.triangles + 4)
    np.testing.assert_array_equal(merged.positions[merged.triangles[5]], b.positions[b.triangles[1]])
    assert merged.normals is None  # b has none
    assert Mesh.merge([a, a]).normals.shape == (8, 3)
    lo, hi = merged.bounding_box()
    np.testing.assert_array_equal(lo, [0.1, 0.1, 0.1])
    np.testing.assert_array_equal(hi, [6.1, 6.1, 6.1])
    with pytest.raises(GeometryError, match="at least one"):
        Mesh.merge([])


def test_face_normals_follow_the_winding():
    mesh = tetrahedron()
    centre = mesh.positions.mean(axis=0)
    outward = mesh.positions[mesh.triangles].mean(axis=1) - centre
    assert np.all(np.einsum("ij,ij->i", mesh.face_normals(), outward) > 0)
    np.testing.assert_allclose(np.linalg.norm(mesh.face_normals(), axis=1), 1.0)


@pytest.mark.parametrize("with_attributes", [True, False])
def test_obj_round_trip_is_exact(tmp_path, with_attributes):
    mesh = tetrahedron(with_attributes)
    path = tmp_path / "t.obj"
    mesh.save_obj(path)
    back = load_obj(path)
    np.testing.assert_array_equal(back.positions, mesh.positions)
    np.testing.assert_array_equal(back.positions[back.triangles], mesh.positions[mesh.triangles])
    if with_attributes:
        np.testing.assert_array_equal(back.normals[back.triangles], mesh.normals[mesh.triangles])
        np.testing.assert_array_equal(back.uvs[back.triangles], mesh.uvs[mesh.triangles])
    else:
        assert back.normals is None and back.uvs is None
    text = path.read_text()
    assert text.count("\nf ") == 4
    assert ("f 1/1/1 3/3/3 2/2/2" if with_attributes else "f 1 3 2") in text
    assert "v 0.1 0.1 0.1" in text  # shortest round-trip decimal form


def test_stl_is_binary_float32_with_facet_normals(tmp_path):
    mesh = tetrahedron()
    path = tmp_path / "t.stl"
    mesh.save_stl(path)
    data = path.read_bytes()
    assert len(data) == 84 + 50 * 4
    assert struct.unpack("<I", data[80:84])[0] == 4
    first = struct.unpack("<12f", data[84 : 84 + 48])
    np.testing.assert_allclose(first[:3], mesh.face_normals()[0], atol=1e-7)
    np.testing.assert_array_equal(first[3:6], mesh.positions[0].astype(np.float32))
    back = load_stl(path)
    assert back.vertex_count == 4  # corners welded
    np.testing.assert_array_equal(back.positions[back.triangles], mesh.positions[mesh.triangles].astype(np.float32))


@pytest.mark.parametrize("binary", [True, False])
def test_ply_round_trip_is_exact(tmp_path, binary):
    mesh = tetrahedron()
    path = tmp_path / "t.ply"
    mesh.save_ply(path, binary=binary)
    head = path.read_bytes()[:200]
    assert (b"binary_little_endian" in head) == binary
    back = load_ply(path)
    np.testing.assert_array_equal(back.positions, mesh.positions)
    np.testing.assert_array_equal(back.normals, mesh.normals)
    np.testing.assert_array_equal(back.uvs, mesh.uvs)
    np.testing.assert_array_equal(back.triangles, mesh.triangles)


@pytest.mark.parametrize("suffix", [".obj", ".ply"])
def test_writers_leave_out_unreferenced_vertices(tmp_path, suffix):
    full = tetrahedron()
    # Two vertices no triangle uses, one before and one after the used ones: the others are renumbered.
    positions = np.concatenate([[[9.0, 9.0, 9.0]], full.positions, [[7.0, 7.0, 7.0]]])
    normals = np.concatenate([[[1.0, 0.0, 0.0]], full.normals, [[0.0, 1.0, 0.0]]])
    uvs = np.concatenate([[[0.5, 0.5]], full.uvs, [[0.25, 0.25]]])
    mesh = Mesh(positions, full.triangles + 1, normals, uvs)
    mesh.save(tmp_path / f"t{suffix}")
    back = load_mesh(tmp_path / f"t{suffix}")
    assert back.vertex_count == 4 == np.unique(back.triangles).size
    np.testing.assert_array_equal(back.positions, full.positions)
    np.testing.assert_array_equal(back.triangles, full.triangles)
    np.testing.assert_array_equal(back.normals, full.normals)
    np.testing.assert_array_equal(back.uvs, full.uvs)
    assert mesh.compacted().vertex_count == 4 and full.compacted() is full


def test_signed_volume_of_the_tetrahedron_and_its_mirror():
    mesh = tetrahedron(False)  # wound outward: face normals point away from the centroid
    assert mesh.signed_volume() == pytest.approx(1 / 6)
    assert Mesh(mesh.positions, mesh.triangles[:, ::-1]).signed_volume() == pytest.approx(-1 / 6)
    # Without one face the hole is closed by a fan from its corners' mean: the same volume.
    assert Mesh(mesh.positions, mesh.triangles[1:]).signed_volume() == pytest.approx(1 / 6)


def test_ply_reader_handles_polygons_big_endian_and_extra_elements(tmp_path):
    header = (
        "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "element edge 1\nproperty int a\nproperty int b\nend_header\n"
    ).encode()
    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=">f4").tobytes()
    face = struct.pack(">B4i", 4, 0, 1, 2, 3)
    edge = struct.pack(">2i", 0, 1)
    path = tmp_path / "quad.ply"
    path.write_bytes(header + vertices + face + edge)
    back = load_ply(path)
    np.testing.assert_array_equal(back.triangles, [[0, 1, 2], [0, 2, 3]])
    assert back.normals is None


def test_save_by_extension_and_unknown_formats(tmp_path):
    mesh = tetrahedron()
    for suffix in (".obj", ".stl", ".ply"):
        mesh.save(tmp_path / f"m{suffix}")
        assert load_mesh(tmp_path / f"m{suffix}").triangle_count == 4
    with pytest.raises(GeometryError, match="unknown mesh format"):
        mesh.save(tmp_path / "m.fbx")
    with pytest.raises(GeometryError, match="unknown mesh format"):
        load_mesh(tmp_path / "m.fbx")


def test_writes_are_atomic(tmp_path, monkeypatch):
    mesh = tetrahedron()
    path = tmp_path / "keep.obj"
    path.write_text("previous contents\n")

    def failing_replace(src, dst):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(OSError, match="simulated"):
        mesh.save_obj(path)
    monkeypatch.undo()
    assert path.read_text() == "previous contents\n"  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.obj"]  # no temporary left behind
    mesh.save_obj(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.obj"]
    assert load_obj(path).vertex_count == 4
    with pytest.raises(GeometryError, match="does not exist"):
        mesh.save_stl(tmp_path / "missing" / "m.stl")


@pytest.mark.parametrize(
    "text, match",
    [
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", r"t\.obj:4: v index 4 is out of range"),
        ("v 0 0 x\n", r"t\.obj:1: non-numeric"),
        ("v 0 0\n", r"t\.obj:1: expected 3"),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", r"t\.obj:3: a face needs at least 3"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 a\n", r"t\.obj:4: non-integer"),
        ("v 0 0 0\n", "no faces"),
        ("# nothing\n", "no vertices"),
    ],
)
def test_malformed_obj_files(tmp_path, text, match):
    path = tmp_path / "t.obj"
    path.write_text(text)
    with pytest.raises(GeometryError, match=match):
        load_obj(path)


def test_obj_negative_indices_and_polygons(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n")
    np.testing.assert_array_equal(load_obj(path).positions[load_obj(path).triangles[1]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]])


def test_malformed_stl_and_ply_files(tmp_path):
    mesh = tetrahedron()
    stl = tmp_path / "t.stl"
    mesh.save_stl(stl)
    stl.write_bytes(stl.read_bytes()[:-10])
    with pytest.raises(GeometryError, match="announces 4 triangles"):
        load_stl(stl)
    stl.write_bytes(b"solid x\nendsolid x\n" + b" " * 70)
    with pytest.raises(GeometryError, match="ASCII STL"):
        load_stl(stl)
    stl.write_bytes(b"short")
    with pytest.raises(GeometryError, match="too short"):
        load_stl(stl)
    ply = tmp_path / "t.ply"
    mesh.save_ply(ply)
    ply.write_bytes(ply.read_bytes()[:-7])
    with pytest.raises(GeometryError, match="truncated"):
        load_ply(ply)
    mesh.save_ply(ply, binary=False)
    lines = ply.read_text().splitlines()
    ply.write_text("\n".join(lines[:-2]) + "\n")
    with pytest.raises(GeometryError, match="truncated"):
        load_ply(ply)
    ply.write_text("\n".join(lines[:-1] + ["3 0 1 x"]) + "\n")
    with pytest.raises(GeometryError, match=r"t\.ply:\d+: malformed 'face'"):
        load_ply(ply)
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n")
    with pytest.raises(GeometryError, match=r"t\.ply:4: unsupported"):
        load_ply(ply)
    ply.write_text("not a ply\n")
    with pytest.raises(GeometryError, match="not a PLY"):
        load_ply(ply)
    with pytest.raises(GeometryError, match="cannot read"):
        load_ply(tmp_path / "absent.ply")


def test_atomic_writes_get_ordinary_permissions(tmp_path):
    """Files written atomically are as readable as a plain open() would make them (mkstemp alone gives 0600)."""
    import os
    import stat

    from curvepatch.geometry.files import write_atomic

    target = write_atomic(tmp_path / "out.bin", b"data")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask
    assert target.read_bytes() == b"data"
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"]
