"""Control-point editing and display toggles of the viewer, without a window (no GL needed)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from curvepatch import geometry

from curvepatch.renderer.scene.scene import Scene
from curvepatch.renderer.viewer import display
from curvepatch.renderer.viewer.editing import EditError, Editor, PointRef, world_points

W, H = 640, 480

SCENE_2D = {
    "version": 1,
    "title": "edit me",
    "objects": [
        {"type": "bezier", "control_points": [[0, 0], [1, 2], [3, 2], [4, 0]],
         "style": {"color": "blue", "control_points": True, "control_polygon": True}},
        {"type": "bezier", "control_points": [[0, -2], [2, -1], [4, -2]], "weights": [1, 3, 1],
         "style": {"control_points": True}},
        {"type": "catmull_rom", "points": [[0, -3], [2, -3.5], [4, -3]]},
    ],
}

SCENE_3D = {
    "version": 1,
    "objects": [
        {"type": "bezier_patch", "style": {"control_net": True},
         "control_net": [[[0, 0, 0], [1, 0, 0.5], [2, 0, 0]],
                         [[0, 1, 0.5], [1, 1, 1.5], [2, 1, 0.5]],
                         [[0, 2, 0], [1, 2, 0.5], [2, 2, 0]]]},
    ],
}


def load(data) -> Scene:
    return Scene.loads(json.dumps(data))


def pixel_of(scene, camera, ref: PointRef) -> np.ndarray:
    return camera.project(world_points(scene.objects[ref.object_index])[ref.index][None], W, H)[0]


def test_pick_finds_the_nearest_shown_point_within_the_radius():
    scene = load(SCENE_2D)
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    target = pixel_of(scene, camera, PointRef(0, 1))
    assert editor.pick(camera, (W, H), target[0] + 3, target[1] - 2, 10.0) == PointRef(0, 1)
    assert editor.pick(camera, (W, H), target[0] + 30, target[1], 10.0) is None
    # The Catmull-Rom spline does not show its points: they cannot be grabbed.
    hidden = camera.project(np.array([[2.0, -3.5, 0.0]]), W, H)[0]
    assert editor.pick(camera, (W, H), hidden[0], hidden[1], 10.0) is None


def test_drag_in_2d_puts_the_point_under_the_cursor_and_refreshes_the_geometry():
    scene = load(SCENE_2D)
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    obj = scene.objects[0]
    revision = obj.revision
    start = pixel_of(scene, camera, PointRef(0, 2))
    editor.begin_drag(PointRef(0, 2), camera, (W, H), start[0], start[1])
    editor.drag_to(camera, (W, H), start[0] - 80.0, start[1] + 55.0)
    editor.end_drag()
    moved = pixel_of(scene, camera, PointRef(0, 2))
    np.testing.assert_allclose(moved[:2], [start[0] - 80.0, start[1] + 55.0], atol=1e-9)
    assert obj.revision > revision
    np.testing.assert_allclose(obj.geometry.control_points, np.asarray(obj.params["control_points"]))
    assert np.asarray(obj.params["control_points"]).shape == (4, 2)  # still a 2D curve
    assert obj.style.control_points is not None and obj.style.color == scene.objects[0].style.color
    assert editor.unsaved


def test_an_edit_keeps_the_display_toggles_and_the_palette_colour():
    """Object 2 (Catmull-Rom, no colour: the palette's third, teal #13A38B) gets its control points from
    the C toggle; dragging one keeps them shown and keeps the colour."""
    scene = load(SCENE_2D)
    display.toggle_control(scene)  # off: objects 0 and 1 show theirs
    display.toggle_control(scene)  # on everywhere
    obj = scene.objects[2]
    teal = (0x13 / 255, 0xA3 / 255, 0x8B / 255, 1.0)
    assert obj.style.control_points is not None and obj.style.color == pytest.approx(teal)
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    start = pixel_of(scene, camera, PointRef(2, 1))
    editor.begin_drag(PointRef(2, 1), camera, (W, H), *start[:2])
    editor.drag_to(camera, (W, H), start[0] + 20.0, start[1] - 30.0)
    editor.end_drag()
    assert obj.revision == 1
    assert obj.style.control_points is not None and obj.style.control_polygon is not None
    assert obj.style.color == pytest.approx(teal)


def test_view_plane_drag_of_a_3d_control_point_keeps_its_depth():
    scene = load(SCENE_3D)
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    ref = PointRef(0, 4)  # the net's centre
    start = pixel_of(scene, camera, ref)
    assert editor.pick(camera, (W, H), start[0], start[1], 5.0) == ref
    editor.begin_drag(ref, camera, (W, H), start[0], start[1])
    editor.drag_to(camera, (W, H), start[0] + 40.0, start[1] - 30.0)
    after = pixel_of(scene, camera, ref)
    np.testing.assert_allclose(after[:2], [start[0] + 40.0, start[1] - 30.0], atol=1e-7)
    assert after[2] == pytest.approx(start[2], rel=1e-12)  # camera depth unchanged: a view-plane drag
    net = np.asarray(scene.objects[0].params["control_net"])
    assert net.shape == (3, 3, 3)
    np.testing.assert_allclose(scene.objects[0].patches()[0].control_net, net)


def test_kappa_edits_re_solve_warm_started():
    x = np.linspace(0.0, 9.0, 10)
    points = np.c_[x, np.sin(1.3 * x)]
    scene = load({"version": 1, "objects": [{"type": "kappa", "points": points.tolist(),
                                             "style": {"control_points": True}}]})
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    obj = scene.objects[0]
    solved = obj.geometry
    start = pixel_of(scene, camera, PointRef(0, 4))
    editor.begin_drag(PointRef(0, 4), camera, (W, H), *start[:2])
    editor.drag_to(camera, (W, H), start[0] + 6.0, start[1] - 4.0)
    moved = np.asarray(obj.params["points"])
    np.testing.assert_allclose(camera.project(np.append(moved[4], 0.0)[None], W, H)[0, :2],
                               [start[0] + 6.0, start[1] - 4.0], atol=1e-9)
    cold = geometry.KappaCurve(moved)
    s = np.linspace(*cold.domain, 400)
    # Warm-started from the previous solution (KappaCurve.moved), and the same curve as a cold solve.
    np.testing.assert_array_equal(obj.geometry.evaluate(s), solved.moved(4, moved[4]).evaluate(s))
    assert obj.geometry.converged
    np.testing.assert_allclose(obj.geometry.evaluate(s), cold.evaluate(s), atol=1e-9)
    editor.end_drag()
    a, b = pixel_of(scene, camera, PointRef(0, 6)), pixel_of(scene, camera, PointRef(0, 7))
    assert editor.add_point(camera, (W, H), *(0.5 * (a + b))[:2]) == PointRef(0, 7)
    assert np.asarray(obj.params["points"]).shape == (11, 2)
    np.testing.assert_allclose(obj.geometry.evaluate(s), geometry.KappaCurve(obj.params["points"]).evaluate(s),
                               atol=1e-9)
    editor.remove_selected()
    np.testing.assert_allclose(obj.params["points"], moved)
    editor.undo()
    editor.undo()
    editor.undo()
    np.testing.assert_allclose(obj.params["points"], points)
    np.testing.assert_allclose(obj.geometry.evaluate(s), geometry.KappaCurve(points).evaluate(s), atol=1e-12)


def test_add_point_between_neighbours_and_beyond_the_ends():
    scene = load(SCENE_2D)
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    a, b = pixel_of(scene, camera, PointRef(0, 1)), pixel_of(scene, camera, PointRef(0, 2))
    mid = 0.5 * (a + b)
    ref = editor.add_point(camera, (W, H), mid[0], mid[1] - 4.0)
    assert ref == PointRef(0, 2)
    points = np.asarray(scene.objects[0].params["control_points"])
    assert points.shape == (5, 2)
    np.testing.assert_allclose(camera.project(np.append(points[2], 0.0)[None], W, H)[0, :2], [mid[0], mid[1] - 4.0],
                               atol=1e-9)
    assert scene.objects[0].geometry.degree == 4
    # Beyond the last point of the rational curve: appended, with weight 1.
    last = pixel_of(scene, camera, PointRef(1, 2))
    ref = editor.add_point(camera, (W, H), last[0] + 40.0, last[1] + 10.0)
    assert ref == PointRef(1, 3)
    np.testing.assert_allclose(scene.objects[1].params["weights"], [1, 3, 1, 1])


def test_remove_point_and_its_limits():
    scene = load(SCENE_2D)
    editor = Editor(scene)
    with pytest.raises(EditError, match="no point is selected"):
        editor.remove_selected()
    editor.selected = PointRef(1, 1)
    editor.remove_selected()
    np.testing.assert_allclose(scene.objects[1].params["control_points"], [[0, -2], [4, -2]])
    np.testing.assert_allclose(scene.objects[1].params["weights"], [1, 1])
    editor.selected = PointRef(1, 0)
    with pytest.raises(EditError, match="control_points"):  # a Bezier curve needs two points
        editor.remove_selected()
    np.testing.assert_allclose(scene.objects[1].params["control_points"], [[0, -2], [4, -2]])


def test_adding_to_a_bspline_with_explicit_knots_explains_and_changes_nothing():
    scene = load({"version": 1, "objects": [
        {"type": "bspline", "degree": 2, "control_points": [[0, 0], [1, 1], [2, 0], [3, 1]],
         "knots": [0, 0, 0, 0.5, 1, 1, 1], "style": {"control_points": True}}]})
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    before = scene.objects[0].params["control_points"]
    a, b = pixel_of(scene, camera, PointRef(0, 1)), pixel_of(scene, camera, PointRef(0, 2))
    with pytest.raises(EditError, match="knots"):
        editor.add_point(camera, (W, H), *(0.5 * (a + b))[:2])
    assert scene.objects[0].params["control_points"] is before and not editor.unsaved


def test_undo_restores_each_edit_in_turn():
    scene = load(SCENE_2D)
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    original = [np.array(o.params[k]) for o, k in ((scene.objects[0], "control_points"),
                                                    (scene.objects[1], "control_points"))]
    start = pixel_of(scene, camera, PointRef(0, 0))
    editor.begin_drag(PointRef(0, 0), camera, (W, H), *start[:2])
    for step in range(1, 6):  # one drag of many moves is one undo step
        editor.drag_to(camera, (W, H), start[0] + 10 * step, start[1])
    editor.end_drag()
    editor.selected = PointRef(1, 1)
    editor.remove_selected()
    assert editor.undo() == 1
    np.testing.assert_array_equal(scene.objects[1].params["control_points"], original[1])
    assert editor.undo() == 0
    np.testing.assert_array_equal(scene.objects[0].params["control_points"], original[0])
    np.testing.assert_allclose(scene.objects[0].geometry.control_points, original[0])
    assert not editor.unsaved
    with pytest.raises(EditError, match="nothing to undo"):
        editor.undo()


def test_save_after_edit_round_trips(tmp_path):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(SCENE_2D))
    scene = Scene.load(path)
    camera = scene.resolve_camera(W, H)
    editor = Editor(scene)
    display.toggle_normals(scene)  # display state: not saved
    start = pixel_of(scene, camera, PointRef(0, 1))
    editor.begin_drag(PointRef(0, 1), camera, (W, H), *start[:2])
    editor.drag_to(camera, (W, H), start[0] + 25.0, start[1] + 15.0)
    editor.end_drag()
    edited = np.asarray(scene.objects[0].params["control_points"]).copy()
    editor.save(path)
    assert not editor.unsaved
    saved = json.loads(path.read_text())
    expected = json.loads(json.dumps(SCENE_2D))
    expected["objects"][0]["control_points"] = edited.tolist()
    assert saved == expected
    np.testing.assert_allclose(Scene.load(path).objects[0].geometry.control_points, edited)


def test_toggles_restyle_copies_and_leave_the_file_styles_alone():
    scene = load({"version": 1, "objects": [SCENE_2D["objects"][2], SCENE_3D["objects"][0]]})
    curve, surface = scene.objects
    assert curve.style.control_polygon is None and surface.style.control_net is not None
    # One object already shows its control points, so the first C turns them off everywhere.
    assert "off" in display.toggle_control(scene)
    assert scene.objects[1] is not surface  # a new object: the renderer rebuilds it
    assert scene.objects[1].style.control_net is None and scene.objects[1].params is surface.params
    assert "on" in display.toggle_control(scene)
    assert scene.objects[0].style.control_polygon is not None and scene.objects[0].style.control_points is not None
    assert scene.objects[0].style_json == curve.style_json == {}
    assert scene.objects[1].style.control_net is not None

    assert display.toggle_wireframe(scene).startswith("wireframe on")
    assert scene.objects[1].style.wireframe is not None
    assert display.toggle_wireframe(scene).startswith("wireframe off")
    shadings = [display.cycle_shading(scene) and scene.objects[1].style.shading for _ in range(3)]
    assert shadings == ["zebra", "curvature", "phong"]
    display.toggle_normals(scene)
    assert scene.objects[0].style.curvature_comb is not None and scene.objects[1].style.shading == "normals"
    display.toggle_normals(scene)
    assert scene.objects[0].style.curvature_comb is None and scene.objects[1].style.shading == "phong"
    assert scene.to_json()["objects"][1]["style"] == {"control_net": True}


def test_tolerance_steps_stay_in_the_scene_format_range():
    scene = load(SCENE_2D)
    start = scene.settings.tolerance_px
    display.refine(scene, finer=True)
    assert scene.settings.tolerance_px == start / 2
    for _ in range(20):
        display.refine(scene, finer=True)
    assert scene.settings.tolerance_px == display.TOLERANCE_RANGE[0]
    for _ in range(20):
        display.refine(scene, finer=False)
    assert scene.settings.tolerance_px == display.TOLERANCE_RANGE[1]
    assert "settings" not in scene.to_json()  # a view setting, not saved


def test_a_flips_adaptive_and_uniform_and_plus_minus_step_the_level_in_uniform_mode():
    scene = load(SCENE_2D)
    tolerance, level = scene.settings.tolerance_px, scene.settings.uniform_level
    assert scene.settings.tessellation == "adaptive" and scene.settings.uniform_level_in_use is None
    assert display.toggle_tessellation(scene) == f"uniform tessellation, level {level}"
    assert scene.settings.uniform_level_in_use == level
    display.refine(scene, finer=True)
    assert (scene.settings.uniform_level, scene.settings.tolerance_px) == (2 * level, tolerance)
    for _ in range(10):
        display.refine(scene, finer=True)
    assert scene.settings.uniform_level == display.LEVEL_RANGE[1]
    for _ in range(10):
        display.refine(scene, finer=False)
    assert scene.settings.uniform_level == display.LEVEL_RANGE[0] == 1
    assert display.toggle_tessellation(scene) == f"adaptive tessellation, {tolerance:g} px"
    assert (scene.settings.uniform_level_in_use, scene.settings.tolerance_px) == (None, tolerance)
    assert "settings" not in scene.to_json()
