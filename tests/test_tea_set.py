"""Newell's tea set as package data: the model functions, outward orientation and clean mesh exports,
checked against an independent mesh reader (trimesh)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import trimesh

import curvepatch
from curvepatch.geometry import GeometryError, PatchSet, models
from curvepatch.geometry.patch_topology import orientation_flips

#: name -> (patches, control points, connected pieces of the shared-edge graph)
TEA_SET = {"teapot": (32, 306, 4), "teacup": (26, 251, 2), "teaspoon": (16, 256, 1)}


def test_the_tea_set_is_complete_and_reexported():
    assert models.TEA_SET == tuple(TEA_SET)
    assert curvepatch.teapot is models.teapot and curvepatch.geometry.teacup is models.teacup
    assert curvepatch.teaspoon is models.teaspoon and curvepatch.tea_set is models.tea_set


@pytest.mark.parametrize("name", TEA_SET)
def test_each_model_is_the_packaged_file_oriented_outward(name):
    patches, points, pieces = TEA_SET[name]
    model = getattr(models, name)()
    assert model is models.tea_set(name) and isinstance(model, PatchSet)
    assert len(model) == patches and model.vertices.shape == (points, 3)
    stored = PatchSet.load(models.tea_set_path(name), orient=None)
    np.testing.assert_array_equal(model.vertices, stored.vertices)
    assert PatchSet.load(models.tea_set_path(name)).indices.tolist() == model.indices.tolist()
    _, components = orientation_flips(len(model), model.shared_edges())
    assert components.max() + 1 == pieces
    # Consistent: every shared edge is walked in opposite directions by its two patches.
    assert all(edge.orientations_agree for edge in model.shared_edges())
    mesh = model.tessellate(12)
    block = 13 * 13
    for piece in range(pieces):  # and outward, piece by piece
        own = components[mesh.triangles[:, 0] // block] == piece
        assert curvepatch.Mesh(mesh.positions, mesh.triangles[own]).signed_volume() > 0


@pytest.mark.parametrize("name", TEA_SET)
@pytest.mark.parametrize("suffix", [".obj", ".stl", ".ply"])
def test_exports_have_positive_volume_and_only_referenced_vertices_for_trimesh(name, suffix, tmp_path):
    mesh = getattr(models, name)().tessellate(16)
    path = tmp_path / f"{name}{suffix}"
    mesh.save(path)
    welded = trimesh.load(path, force="mesh")  # trimesh merges coincident vertices
    assert welded.is_winding_consistent
    assert welded.volume > 0
    if suffix != ".stl":  # STL has no vertex table
        raw = trimesh.load(path, force="mesh", process=False)
        assert len(raw.vertices) == np.unique(raw.faces).size == np.unique(mesh.triangles).size
    if name == "teapot":
        assert welded.volume == pytest.approx(27.58, abs=0.05)  # about the value -27.5 of the file's inward order
        inward = tmp_path / f"inward{suffix}"
        models.teapot(orient=None).tessellate(16).save(inward)
        assert trimesh.load(inward, force="mesh").volume < 0


def test_signed_volume_closes_open_boundaries_and_measures_a_box():
    # A unit cube as 12 triangles, wound outward, then with its top face removed.
    positions = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    cube = curvepatch.Mesh(positions, triangles)
    assert cube.signed_volume() == pytest.approx(1.0)
    assert curvepatch.Mesh(positions, triangles[:, ::-1]).signed_volume() == pytest.approx(-1.0)
    open_top = curvepatch.Mesh(positions + 5.0, triangles[[k for k in range(12) if k not in (10, 11)]])
    assert open_top.signed_volume() == pytest.approx(1.0)  # the hole is closed by a fan, wherever the origin is


def test_compacted_drops_only_unreferenced_vertices():
    mesh = models.teapot().tessellate(8)
    compact = mesh.compacted()
    assert compact.vertex_count == np.unique(mesh.triangles).size == mesh.vertex_count - 8
    np.testing.assert_array_equal(compact.positions[compact.triangles], mesh.positions[mesh.triangles])
    np.testing.assert_array_equal(compact.normals[compact.triangles], mesh.normals[mesh.triangles])
    assert compact.compacted() is compact


def test_the_models_load_from_any_directory():
    code = "import curvepatch as cp; print(len(cp.teapot()), len(cp.teacup()), len(cp.teaspoon()))"
    result = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd="/")
    assert result.stdout.split() == ["32", "26", "16"]


def test_bad_model_arguments_name_the_argument():
    with pytest.raises(GeometryError, match="name: unknown tea set model 'mug'; choose one of teapot, teacup, tea"):
        models.tea_set("mug")
    with pytest.raises(GeometryError, match="orient: expected 'outward' or None"):
        models.teacup(orient="inward")


# -- scenes and the command line -----------------------------------------------------------------------
def test_scenes_name_the_tea_set_models():
    from curvepatch.renderer import Scene, SceneError

    for name, (patches, _, _) in TEA_SET.items():
        scene = Scene.from_json({"objects": [{"type": "patch_set", "model": name}]})
        assert len(scene.objects[0].patches()) == patches
        assert scene.to_json()["objects"][0] == {"type": "patch_set", "model": name}
    unknown = r"objects\[0\]\.model: expected one of 'teapot', 'teacup', 'teaspoon', got 'mug'"
    with pytest.raises(SceneError, match=unknown):
        Scene.from_json({"objects": [{"type": "patch_set", "model": "mug"}]})
    with pytest.raises(SceneError, match="give either 'path' .* or 'model' .*, not both"):
        Scene.from_json({"objects": [{"type": "patch_set", "model": "teapot", "path": "teapot.txt"}]})
    with pytest.raises(SceneError, match="give either 'path' .* or 'model' .*, not neither"):
        Scene.from_json({"objects": [{"type": "patch_set"}]})


def test_the_examples_render_from_any_directory(capsys, tmp_path, monkeypatch):
    from curvepatch.renderer.cli.main import main

    monkeypatch.chdir(tmp_path)
    assert main(["examples"]) == 0
    listed = {line.split()[0] for line in capsys.readouterr().out.splitlines() if line.strip()}
    assert set(TEA_SET) <= listed
    for name, (patches, _, _) in TEA_SET.items():
        status = main(["render", "--example", name, "-o", f"{name}.png", "--backend", "egl",
                       "--width", "64", "--height", "48", "--samples", "1"])
        out, err = capsys.readouterr()
        assert status == 0, err
        assert f"{patches} patches" in out and (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


def test_tea_set_scene_is_the_patch_file_scene_of_the_packaged_file():
    from curvepatch.renderer.scene.builtin import patch_file_scene, tea_set_scene

    by_model, by_file = tea_set_scene("teacup"), patch_file_scene(models.tea_set_path("teacup"))
    np.testing.assert_array_equal(by_model.objects[0].patches()[0].control_net,
                                  by_file.objects[0].patches()[0].control_net)
    assert by_model.objects[0].style == by_file.objects[0].style and by_model.camera == by_file.camera


def test_check_command_checks_the_built_in_teapot(capsys, gl_context):
    from curvepatch.renderer.cli.main import main

    assert main(["check", "--backend", "egl", "--teapot", "--models", "teapot", "--samples", "8"]) == 0
    out = capsys.readouterr().out
    assert "utah teapot" in out and "all rows pass" in out
