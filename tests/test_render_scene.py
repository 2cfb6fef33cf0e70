"""Scenes without GL: every object kind loads, errors name the JSON path, round trips, cameras, turntable poses."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from curvepatch import geometry
from curvepatch.renderer.scene.camera import Camera, CameraSpec
from curvepatch.renderer.output.animation import turntable_cameras
from curvepatch.renderer.scene.scene import OBJECT_KINDS, Scene, SceneError

ROOT = Path(__file__).resolve().parent.parent
TEAPOT = geometry.tea_set_path("teapot")  # the packaged patch file

#: One small valid object per kind (the scene format's vocabulary).
KIND_EXAMPLES = {
    "bezier": {"control_points": [[0, 0], [1, 2], [2, 0]], "weights": [1, 0.5, 1]},
    "hermite": {"p0": [0, 0], "p1": [1, 0], "m0": [1, 1], "m1": [1, -1]},
    "hermite_spline": {"points": [[0, 0], [1, 1], [2, 0]], "tangents": [[1, 1], [1, 0], [1, -1]]},
    "catmull_rom": {"points": [[0, 0], [1, 1], [2, 0], [3, 1]], "parameterization": "chordal"},
    "bspline": {"control_points": [[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]], "degree": 3},
    "interpolating_spline": {"points": [[0, 0], [1, 1], [2, 0], [3, 1]]},
    "circle": {"center": [0, 0], "radius": 2, "form": "nurbs"},
    "arc": {"center": [0, 0, 0], "radius": 1, "start_deg": 0, "end_deg": 135},
    "parametric": {"x": "cos(t)", "y": "sin(2*t)", "domain": [0, "2*pi"]},
    "kappa": {"points": [[0, 0], [1, 1], [2, 0], [1, -1]], "closed": True},
    "bezier_patch": {"control_net": [[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 1]]]},
    "bspline_surface": {"control_net": [[[i, j, (i * j) % 2] for j in range(3)] for i in range(3)],
                        "knots_u": [0, 0, 0, 1, 1, 1], "knots_v": [0, 0, 0, 1, 1, 1], "degree_u": 2, "degree_v": 2},
    "patch_set": {"model": "teapot"},
    "model": {"model": "torus"},
    "sphere": {"center": [1, 2, 3], "radius": 0.5},
    "torus": {"major_radius": 2, "minor_radius": 0.5},
    "cylinder": {"radius": 1, "height": 2},
    "hair": {"count": 20, "points_per_strand": 5, "seed": 4},
}


def scene_of(*objects, **top) -> Scene:
    return Scene.from_json({"objects": list(objects), **top})


def test_every_kind_has_an_example_here():
    assert set(KIND_EXAMPLES) == set(OBJECT_KINDS)


@pytest.mark.parametrize("kind", sorted(KIND_EXAMPLES))
def test_every_kind_builds_its_geometry(kind):
    scene = scene_of({"type": kind, **KIND_EXAMPLES[kind]})
    obj = scene.objects[0]
    if obj.is_curve:
        for curve in obj.curves():
            points = curve.sample(5)
            assert np.all(np.isfinite(points))
    else:
        patches = obj.patches()
        assert patches and all(isinstance(p, geometry.BezierPatch) for p in patches)
    samples = obj.sample_points()
    assert samples.shape[1] == 3 and np.all(np.isfinite(samples))


def test_hair_kind_is_geometry_hair_strands():
    obj = scene_of({"type": "hair", "count": 30, "points_per_strand": 6, "length": 0.5, "seed": 9}).objects[0]
    reference = geometry.hair_strands(30, 6, length=0.5, seed=9)
    np.testing.assert_array_equal(obj.geometry.control_points, reference.control_points)
    assert obj.style.shading == "hair" and obj.style.width == 1.5 and obj.style.color_variation > 0
    assert obj.dimension == 3 and len(obj.curves()) == 30


def test_kind_geometry_matches_the_geometry_api():
    bezier = scene_of({"type": "bezier", **KIND_EXAMPLES["bezier"]}).objects[0].geometry
    reference = geometry.BezierCurve([[0, 0], [1, 2], [2, 0]], [1, 0.5, 1])
    t = np.linspace(0, 1, 17)
    np.testing.assert_array_equal(bezier.evaluate(t), reference.evaluate(t))
    arc = scene_of({"type": "arc", **KIND_EXAMPLES["arc"]}).objects[0].curves()
    # 135 degrees of a unit arc: pieces of at most 90 degrees, end point at angle 135.
    assert len(arc) == 2
    np.testing.assert_allclose(arc[-1].evaluate(1.0), [math.cos(math.radians(135)), math.sin(math.radians(135)), 0],
                               atol=1e-12)
    sphere = scene_of({"type": "sphere", **KIND_EXAMPLES["sphere"]}).objects[0]
    points = sphere.sample_points()
    np.testing.assert_allclose(np.linalg.norm(points - [1, 2, 3], axis=1), 0.5, rtol=1e-9)


@pytest.mark.parametrize(
    ("objects", "message"),
    [
        ([{"type": "bezier", "control_points": [[0, 0, 0], [1, 2, 0], [2, 0, 0], [3, 1]]}],
         "objects[0].control_points[3]: expected 3 numbers, got 2"),
        ([{"type": "bezier", "control_points": [[0, 0], [1, 2]]},
          {"type": "bezier", "control_points": [[0, 0], [1, "x"]]}],
         "objects[1].control_points[1][1]: expected a number, got a string"),
        ([{"type": "bezier", "control_points": [[0, 0], [1, float("nan")]]}],
         "objects[0].control_points[1][1]: expected a finite number, got nan"),
        ([{"type": "bezier", "control_point": [[0, 0], [1, 1]]}],
         "objects[0].control_point: unknown key 'control_point' (did you mean 'control_points'?)"),
        ([{"type": "bezeir", "control_points": [[0, 0], [1, 1]]}],
         "objects[0].type: expected one of"),
        ([{"type": "bezier", "control_points": [[0, 0], [1, 1]], "style": {"colour": "blue"}}],
         "objects[0].style.colour: unknown key 'colour' (did you mean 'color'?)"),
        ([{"type": "bezier", "control_points": [[0, 0], [1, 1]], "style": {"color": "#12345"}}],
         "objects[0].style.color: expected '#RRGGBB'"),
        ([{"type": "bezier"}], "objects[0]: missing required key 'control_points'"),
        ([{"type": "bezier", "control_points": [[0, 0], [1, 1]], "weights": [1, 1, 1]}],
         "objects[0]: weights:"),
        ([{"type": "catmull_rom", "points": [[0, 0], [1, 1]], "style": {"construction": 0.5}}],
         "objects[0].style.construction: de Casteljau's construction is drawn for 'bezier' objects only"),
        ([{"type": "patch_set", "path": "no-such-file.txt"}], "objects[0]:"),
        ([{"type": "parametric", "x": "t +* 2", "y": "t"}], "objects[0]:"),
        ([{"type": "bezier_patch", "control_net": [[[0, 0, 0], [0, 1, 0]], [[1, 0, 0]]]}],
         "objects[0].control_net[1]: expected 2 points (like row 0), got 1"),
        ([{"type": "bezier", "control_points": [[0, 0], [1, 1]], "style": {"width": 0}}],
         "objects[0].style.width: must be >= 0.25"),
    ],
)
def test_errors_name_the_json_path(objects, message):
    with pytest.raises(SceneError) as caught:
        scene_of(*objects)
    assert message in str(caught.value)


@pytest.mark.parametrize(
    ("top", "message"),
    [
        ({"version": 2}, "version: this curvepatch reads scene format 1, got 2"),
        ({"camera": {"eye": [0, 0, 1], "position": [0, 0, 1]}}, "camera: give either 'eye'"),
        ({"camera": {"fov": 30}}, "camera.fov: unknown key 'fov' (did you mean 'fov_deg'?)"),
        ({"lights": []}, "lights: expected 1 to 3 directional lights, got 0"),
        ({"lights": [{"direction": [0, 0, 0]}]}, "lights[0].direction: must be a non-zero vector"),
        ({"settings": {"width": 0}}, "settings.width: must be at least 1 pixel"),
        ({"settings": {"width": 40000}}, "settings.width: 40000 px exceeds the limit of 32768 px per side"),
        ({"settings": {"samples": 3}}, "settings.samples: expected one of 1, 2, 4, 8"),
        ({"settings": {"tessellation": "uniformly"}},
         "settings.tessellation: expected one of 'adaptive', 'uniform', got 'uniformly' (did you mean 'uniform'?)"),
        ({"settings": {"uniform_level": 0}}, "settings.uniform_level: must be >= 1, got 0"),
        ({"settings": {"uniform_level": 257}}, "settings.uniform_level: must be <= 256, got 257"),
        ({"settings": {"uniform_level": 2.5}}, "settings.uniform_level: expected an integer, got 2.5"),
        ({"background": {"type": "solid", "top": "white"}}, "background: a solid background takes 'color'"),
        ({"objetcs": []}, "objetcs: unknown key 'objetcs' (did you mean 'objects'?)"),
    ],
)
def test_top_level_errors(top, message):
    data = {"objects": [{"type": "bezier", "control_points": [[0, 0], [1, 1]]}], **top}
    if "objetcs" in top:
        data.pop("objects")
    with pytest.raises(SceneError) as caught:
        Scene.from_json(data)
    assert message in str(caught.value)


def test_nan_in_json_text_is_refused_with_the_file_name(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"objects": [{"type": "circle", "center": [0, NaN], "radius": 1}]}')
    with pytest.raises(SceneError, match=re.escape(f"{path}: objects[0].center[1]: expected a finite number")):
        Scene.load(path)


def test_invalid_json_names_line_and_column(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"objects": [\n  {"type": "circle",, }\n]}')
    with pytest.raises(SceneError, match=r"broken.json: line 2 column \d+: invalid JSON"):
        Scene.load(path)


def test_missing_scene_file():
    with pytest.raises(SceneError, match="no such scene file"):
        Scene.load("/nonexistent/scene.json")


def _all_kinds_scene_json() -> dict:
    objects = []
    for i, (kind, params) in enumerate(sorted(KIND_EXAMPLES.items())):
        obj = {"type": kind, **params, "name": f"{kind} #{i}", "transform": {"translate": [i, 0, 0]}}
        if OBJECT_KINDS[kind].category == "surface":
            obj["style"] = {"shading": "zebra", "isolines": {"u": 3}}
        else:
            obj["style"] = {"width": 2, "control_points": True, "color": [0.1, 0.2, 0.3]}
        objects.append(obj)
    return {"version": 1, "title": "all kinds", "camera": {"azimuth_deg": 10, "elevation_deg": 30},
            "lights": [{"direction": [0, 1, 1], "intensity": 0.8}], "background": {"top": "white", "bottom": "sky"},
            "settings": {"width": 320, "height": 200, "pipeline": "cpu", "tessellation": "uniform", "uniform_level": 5},
            "objects": objects}


def test_round_trip_save_load(tmp_path):
    original = Scene.from_json(_all_kinds_scene_json(), base_dir=tmp_path)
    first = tmp_path / "a" / "scene.json"
    first.parent.mkdir()
    original.save(first)
    loaded = Scene.load(first)
    assert loaded.to_json(first.parent) == original.to_json(first.parent)
    for a, b in zip(original.objects, loaded.objects):
        np.testing.assert_array_equal(a.sample_points(), b.sample_points())
        assert a.style == b.style and a.transform == b.transform and a.name == b.name
    assert loaded.lights == original.lights and loaded.background == original.background
    assert loaded.settings == original.settings
    assert (loaded.settings.tessellation, loaded.settings.uniform_level_in_use) == ("uniform", 5)


def test_saved_patch_paths_are_relative_to_the_new_file(tmp_path):
    scene_dir = tmp_path / "scenes"
    scene_dir.mkdir()
    (scene_dir / "data").mkdir()
    patch_file = scene_dir / "data" / "teapot.txt"
    patch_file.write_text(TEAPOT.read_text())
    source = scene_dir / "teapot.json"
    source.write_text(json.dumps({"objects": [{"type": "patch_set", "path": "data/teapot.txt"}]}))
    scene = Scene.load(source)
    elsewhere = tmp_path / "other" / "deeper"
    elsewhere.mkdir(parents=True)
    scene.save(elsewhere / "copy.json")
    saved = json.loads((elsewhere / "copy.json").read_text())
    assert saved["objects"][0]["path"] == "../../scenes/data/teapot.txt"
    reloaded = Scene.load(elsewhere / "copy.json")
    assert len(reloaded.objects[0].patches()) == 32


def test_save_is_atomic_and_leaves_no_temporary_files(tmp_path):
    scene = scene_of({"type": "circle", "center": [0, 0], "radius": 1})
    target = tmp_path / "circle.json"
    scene.save(target)
    assert [p.name for p in tmp_path.iterdir()] == ["circle.json"]
    assert json.loads(target.read_text())["objects"][0]["type"] == "circle"


def test_update_rebuilds_geometry_and_bumps_revision():
    scene = scene_of({"type": "bezier", "control_points": [[0, 0], [1, 2], [2, 0]]})
    obj = scene.objects[0]
    obj.update(control_points=[[0, 0], [1, -2], [2, 0]])
    assert obj.revision == 1
    np.testing.assert_allclose(obj.geometry.evaluate(0.5), [1.0, -1.0])
    with pytest.raises(SceneError, match=r"objects\[0\].control_points\[1\]: expected 2 numbers, got 3"):
        obj.update(control_points=[[0, 0], [1, 1, 1]])


def test_update_keeps_the_resolved_style_and_the_palette_colour():
    """An edit changes the geometry only: the second object keeps the palette's second colour (orange,
    #F08C2E) and a style changed after loading (a viewer's display toggle)."""
    scene = Scene.from_json({"objects": [{"type": "circle", "center": [0, 0], "radius": 1},
                                         {"type": "bezier", "control_points": [[0, 0], [1, 2], [2, 0]]}]})
    obj = scene.objects[1]
    orange = (0xF0 / 255, 0x8C / 255, 0x2E / 255, 1.0)
    assert obj.style.color == pytest.approx(orange)
    toggled = dataclasses.replace(obj.style, width=7.0)
    obj.style = toggled
    obj.update(control_points=[[0, 0], [1, -2], [2, 0]])
    assert obj.style is toggled and obj.style.color == pytest.approx(orange)
    assert obj.to_json() == {"type": "bezier", "control_points": [[0.0, 0.0], [1.0, -2.0], [2.0, 0.0]]}
    with pytest.raises(SceneError, match=r"objects\[1\].style: unknown key 'style'"):
        obj.update(style={"color": "blue"})


def test_two_d_detection_and_default_background():
    flat = scene_of({"type": "circle", "center": [0, 0], "radius": 1})
    assert flat.is_2d and flat.background.vignette == 0.0
    tilted = scene_of({"type": "circle", "center": [0, 0], "radius": 1, "transform": {"rotate_deg": [30, 0, 0]}})
    assert not tilted.is_2d
    spatial = scene_of({"type": "model", "model": "sphere"})
    assert not spatial.is_2d and spatial.background.type == "gradient"


# -- cameras ----------------------------------------------------------------------------------------

def _inside(camera: Camera, points: np.ndarray, width: int, height: int, margin_px: float) -> bool:
    projected = camera.project(points, width, height)
    x, y = projected[:, 0], projected[:, 1]
    return bool(x.min() >= margin_px - 1e-6 and x.max() <= width - margin_px + 1e-6
                and y.min() >= margin_px - 1e-6 and y.max() <= height - margin_px + 1e-6 and projected[:, 2].min() > 0)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_fit_frames_every_point_and_touches_the_margin(projection):
    rng = np.random.default_rng(4)
    points = rng.normal(size=(300, 3)) * [3.0, 1.0, 0.5] + [10, -2, 4]
    spec = CameraSpec.from_json({"projection": projection, "azimuth_deg": 40, "elevation_deg": 25, "margin": 0.1})
    camera = spec.resolve(points, 1.6, two_d=False)
    width, height = 320, 200
    assert _inside(camera, points, width, height, margin_px=0.1 * height - 0.5)
    projected = camera.project(points, width, height)
    # Tight and centred: on the limiting axis both gaps are the margin (10 % of that side).
    x_gaps = np.array([projected[:, 0].min(), width - projected[:, 0].max()])
    y_gaps = np.array([projected[:, 1].min(), height - projected[:, 1].max()])
    x_error = np.abs(x_gaps - 0.1 * width).max()
    y_error = np.abs(y_gaps - 0.1 * height).max()
    assert min(x_error, y_error) < 0.5
    depths = (camera.eye - points) @ camera.back
    assert camera.near < depths.min() and depths.max() < camera.far


def test_fit_accepts_a_scene():
    scene = scene_of({"type": "sphere", "center": [4, 0, 0], "radius": 1})
    camera = Camera.look_at([4, 0, 10], [4, 0, 0], (0, 1, 0), fov_deg=40).fit(scene, 1.0, margin=0.1)
    points = scene.sample_points()
    assert _inside(camera, points, 100, 100, margin_px=10 - 0.5)
    np.testing.assert_allclose(camera.target, [4, 0, 0], atol=1e-3)


def test_two_d_scene_camera_is_orthographic_in_curve_units():
    scene = scene_of({"type": "bezier", "control_points": [[0, 0], [4, 0], [4, 2]]})
    camera = scene.resolve_camera(400, 400)
    assert camera.projection == "orthographic"
    np.testing.assert_allclose(camera.back, [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(camera.up, [0, 1, 0], atol=1e-12)
    # Width 4 of the curve over 1 - 2 * 0.06 of the image: height = 4 / 0.88 units.
    assert camera.height == pytest.approx(4 / 0.88, rel=1e-9)


def test_look_at_and_pose_quaternion_agree():
    eye, target = np.array([3.0, 2.0, 5.0]), np.array([0.0, 0.5, 0.0])
    camera = Camera.look_at(eye, target, (0, 1, 0))
    r = camera.orientation
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(camera.target, target, atol=1e-12)
    view = camera.view_matrix()
    np.testing.assert_allclose((view @ np.append(target, 1))[:3], [0, 0, -np.linalg.norm(eye - target)], atol=1e-12)
    q = camera.quaternion
    posed = Camera.from_pose(eye, q, focus_distance=camera.focus_distance)
    np.testing.assert_allclose(posed.view_matrix(), view, atol=1e-12)
    spec = CameraSpec.from_json({"position": eye.tolist(), "orientation": [q.w, q.x, q.y, q.z],
                                 "focus_distance": camera.focus_distance})
    resolved = spec.resolve(np.array([target]), 1.0, two_d=False)
    np.testing.assert_allclose(resolved.view_matrix(), view, atol=1e-12)


def test_perspective_projection_matches_the_pinhole_formula():
    camera = Camera.look_at([0, 0, 10], [0, 0, 0], (0, 1, 0), fov_deg=60, near=1, far=100)
    point = np.array([[1.0, 2.0, 0.0]])
    x, y, depth = camera.project(point, 200, 100)[0]
    focal = 50 / math.tan(math.radians(30))  # pixels: half height / tan(fov / 2)
    assert depth == pytest.approx(10)
    assert x == pytest.approx(100 + focal * 1.0 / 10)
    assert y == pytest.approx(50 - focal * 2.0 / 10)


def test_turntable_poses_orbit_at_constant_distance_and_angle_steps():
    camera = Camera.look_at([0, -5, 2], [0, 0, 1], (0, 0, 1))
    frames = 12
    cameras = turntable_cameras(camera, frames, axis=(0, 0, 1))
    np.testing.assert_allclose(cameras[0].eye, camera.eye, atol=1e-12)
    target = camera.target
    offsets = np.array([c.eye - target for c in cameras])
    np.testing.assert_allclose(np.linalg.norm(offsets, axis=1), np.linalg.norm(camera.eye - target), rtol=1e-12)
    azimuth = np.unwrap(np.arctan2(offsets[:, 1], offsets[:, 0]))
    np.testing.assert_allclose(np.diff(azimuth), 2 * math.pi / frames, atol=1e-9)
    np.testing.assert_allclose(offsets[:, 2], offsets[0, 2], atol=1e-12)  # elevation kept
    for c in cameras:  # every pose still looks at the target
        np.testing.assert_allclose(c.target, target, atol=1e-9)


# -- docs and shipped scenes ----------------------------------------------------------------------------

def _doc_examples() -> list[str]:
    text = (ROOT / "docs" / "scene-format.md").read_text(encoding="utf-8")
    return re.findall(r"```json\n(.*?)```", text, flags=re.S)


def test_every_doc_example_loads():
    examples = _doc_examples()
    documented = set()
    for block in examples:
        scene = Scene.loads(block, base_dir=ROOT / "docs", source="docs/scene-format.md")
        documented.update(o.kind for o in scene.objects)
    assert documented == set(OBJECT_KINDS), f"kinds without a doc example: {set(OBJECT_KINDS) - documented}"


@pytest.mark.parametrize("path", sorted((ROOT / "renderer" / "scene" / "examples").glob("*.json"))
                         + sorted((ROOT / "examples").glob("*.json")), ids=lambda p: p.name)
def test_shipped_scenes_load(path):
    scene = Scene.load(path)
    assert scene.objects
    assert np.all(np.isfinite(scene.sample_points()))
