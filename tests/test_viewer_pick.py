"""The viewer's closest-point pick (ctrl+click): the screen-space nearest curve parameter from Curve.project,
marked with its point and tangent. Plain classes first (no window), then the window under Xvfb."""

from __future__ import annotations

import io
import json

import glfw
import numpy as np
import pytest

from curvepatch.renderer.scene.camera import Camera
from curvepatch.renderer.scene.overlays import curve_overlays
from curvepatch.renderer.scene.scene import Scene
from curvepatch.renderer.viewer import SyntheticInput, Viewer
from curvepatch.renderer.viewer.arcball import cursor_ray, ray_plane
from curvepatch.renderer.viewer.controls import MouseMap
from curvepatch.renderer.viewer.editing import object_plane, to_object
from curvepatch.renderer.viewer.picking import pick_curve, screen_pieces, show_pick

W, H = 240, 180
SCENE_2D = {"objects": [
    {"type": "bezier", "control_points": [[0, 0], [1, 2], [3, 2], [4, 0]], "style": {"color": "#2F6FDF", "width": 5}},
    {"type": "circle", "center": [2, -1.5], "radius": 1, "transform": {"translate": [0.5, 0], "scale": 1.2},
     "style": {"color": "teal"}},
]}
SCENE_3D = {"camera": {"projection": "perspective", "eye": [5, -4, 3], "target": [0, 0, 0], "up": [0, 0, 1]},
            "objects": [{"type": "bspline", "degree": 3, "style": {"color": "orange"},
                         "control_points": [[-2, 0, 0], [-1, 2, 1], [0, -1, 2], [1, 2, -1], [2, 0, 1]],
                         "weights": [1, 2, 0.5, 1, 1]}]}


def load(data) -> Scene:
    return Scene.loads(json.dumps(data))


def pixel_of(scene, camera, object_index, t, curve_index=0) -> np.ndarray:
    obj = scene.objects[object_index]
    point = obj.curves()[curve_index].evaluate(np.array([t]))
    return camera.project(obj.transform.apply(point), W, H)[0, :2]


def test_ctrl_click_picks_and_the_other_gestures_keep_their_buttons():
    mouse = MouseMap()
    assert mouse.command(glfw.MOUSE_BUTTON_LEFT, glfw.MOD_CONTROL) == "pick_curve"
    assert mouse.command(glfw.MOUSE_BUTTON_LEFT, glfw.MOD_SUPER) == "pick_curve"
    assert mouse.command(glfw.MOUSE_BUTTON_LEFT, 0) == "grab"
    assert mouse.command(glfw.MOUSE_BUTTON_LEFT, glfw.MOD_SHIFT) == "add_point"
    assert mouse.command(glfw.MOUSE_BUTTON_RIGHT, glfw.MOD_CONTROL) == "pan"


@pytest.mark.parametrize(("object_index", "t", "offset"), [(0, 0.3, (3.0, -4.0)), (0, 0.9, (-2.0, 5.0)),
                                                           (1, 0.4, (4.0, 1.0))])
def test_a_2d_pick_is_projects_parameter_of_the_cursor_in_the_curves_plane(object_index, t, offset):
    """In a 2D scene the screen is a similarity of the object's plane, so the screen-space nearest point is
    Curve.project of the point where the cursor ray meets that plane."""
    scene = load(SCENE_2D)
    camera = scene.resolve_camera(W, H)
    x, y = pixel_of(scene, camera, object_index, t) + offset
    pick = pick_curve(scene, camera, (W, H), x, y, 20.0)
    assert pick is not None and pick.object_index == object_index
    obj = scene.objects[object_index]
    curve = obj.curves()[pick.curve_index]
    hit = ray_plane(*cursor_ray(camera, x, y, W, H), *object_plane(obj))
    expected, _ = curve.project(to_object(obj, hit, 2))
    # The same minimiser found in two coordinate systems (pixels, and the object's): equal to round-off.
    assert pick.t == pytest.approx(float(expected), abs=1e-8)
    np.testing.assert_allclose(pick.point[:2], curve.evaluate(np.array([pick.t]))[0], atol=1e-12)
    np.testing.assert_allclose(pick.tangent[:2], curve.derivative(np.array([pick.t]), 1)[0], atol=1e-12)
    picked = pixel_of(scene, camera, object_index, pick.t, pick.curve_index)
    assert pick.distance == pytest.approx(np.hypot(*(picked - (x, y))), abs=1e-9)
    assert pick.distance <= np.hypot(*offset) + 1e-9  # C(t) itself is that far from the cursor


def test_a_3d_pick_is_the_nearest_point_on_screen_under_perspective():
    scene = load(SCENE_3D)
    camera = scene.resolve_camera(W, H)
    assert isinstance(camera, Camera) and camera.projection == "perspective"
    obj = scene.objects[0]
    curve = obj.curves()[0]
    lo, hi = curve.domain
    dense = np.linspace(lo, hi, 20001)
    on_screen = camera.project(obj.transform.apply(curve.evaluate(dense)), W, H)[:, :2]
    # The screen pieces are the drawn curve: they pass through the projected samples.
    pieces = screen_pieces(obj, curve, camera, (W, H))
    cuts = curve.breakpoints()
    for k, piece in enumerate(pieces):
        u = np.linspace(0, 1, 7)
        expected = camera.project(obj.transform.apply(curve.evaluate(cuts[k] + u * (cuts[k + 1] - cuts[k]))), W, H)
        np.testing.assert_allclose(piece.evaluate(u), expected[:, :2], atol=1e-9)
    for x, y in [(100.0, 80.0), (150.0, 95.0), (60.0, 120.0)]:
        pick = pick_curve(scene, camera, (W, H), x, y, 1e9)
        distances = np.hypot(on_screen[:, 0] - x, on_screen[:, 1] - y)
        assert pick.distance <= distances.min() + 1e-9
        assert pick.distance >= distances.min() - 0.05  # the samples are dense: within a fraction of a pixel
        picked = camera.project(obj.transform.apply(curve.evaluate(np.array([pick.t]))), W, H)[0, :2]
        assert np.hypot(picked[0] - x, picked[1] - y) == pytest.approx(pick.distance, abs=1e-9)


def test_far_from_every_curve_nothing_is_picked_and_the_mark_follows_the_pick():
    scene = load(SCENE_2D)
    camera = scene.resolve_camera(W, H)
    x, y = pixel_of(scene, camera, 0, 0.5)
    assert pick_curve(scene, camera, (W, H), x, y - 40, 20.0) is None
    pick = pick_curve(scene, camera, (W, H), x, y, 20.0)
    show_pick(scene, pick)
    overlays = curve_overlays(scene.objects[0])
    np.testing.assert_allclose(overlays.points[-1].points, pick.point[None], atol=1e-12)
    shaft = overlays.above[-1].polylines[0]
    direction = (shaft[1] - shaft[0]) / np.linalg.norm(shaft[1] - shaft[0])
    np.testing.assert_allclose(direction, pick.tangent / np.linalg.norm(pick.tangent), atol=1e-12)
    show_pick(scene, None)
    assert curve_overlays(scene.objects[0]).empty()
    assert scene.objects[0].to_json() == load(SCENE_2D).objects[0].to_json()  # display state is not saved


# -- the window -------------------------------------------------------------------------------------------------
@pytest.fixture()
def viewer(xvfb_display):
    viewer = Viewer(load(SCENE_2D), W, H, out=io.StringIO())
    viewer.step()
    yield viewer
    viewer.close()


def _redness(image: np.ndarray, pixel) -> float:
    """Smallest colour distance to the pick marker's colour in the 3 x 3 pixels around ``pixel``."""
    x, y = int(round(pixel[0] - 0.5)), int(round(pixel[1] - 0.5))
    patch = image[y - 1:y + 2, x - 1:x + 2, :3].astype(float)
    return float(np.linalg.norm(patch - np.array([0.86, 0.08, 0.24]) * 255, axis=-1).min())


def test_ctrl_click_in_the_window_marks_the_picked_point(viewer):
    assert viewer.pixel_ratio == (1.0, 1.0)
    camera = viewer.camera()
    x, y = pixel_of(viewer.scene, camera, 0, 0.3) + (3.0, -4.0)
    before = viewer.screenshot()
    SyntheticInput(viewer).click(x, y, mods=glfw.MOD_CONTROL)
    pick = viewer.picked
    assert pick is not None and pick.object_index == 0
    expected = pick_curve(viewer.scene, camera, (W, H), x, y, 20.0)
    assert pick.t == expected.t
    marked = camera.project(pick.point[None], W, H)[0, :2]
    after = viewer.screenshot()
    assert _redness(before, marked) > 150 and _redness(after, marked) < 30
    assert f"t = {pick.t:.6g}" in viewer.title() and f"t = {pick.t:.6g}" in viewer.out.getvalue()
    assert viewer.editor.selected is None  # a pick is not a control-point grab
    # A ctrl+click away from the curves clears the mark.
    SyntheticInput(viewer).click(x, y - 60, mods=glfw.MOD_CONTROL)
    assert viewer.picked is None and "t = " not in viewer.title()
    assert _redness(viewer.screenshot(), marked) > 150
