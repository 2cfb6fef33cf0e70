"""The viewer window under Xvfb, driven by synthetic events through its handlers (renderer.viewer.synthetic).

Expected cameras come from closed forms and scipy rotations; expected
pixels from ``renderer.render`` (a separate EGL context) compared with the
golden-image metric of tests/_render_images.py.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os

import glfw
import moderngl
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from curvepatch.geometry import Quaternion
from curvepatch.renderer.gpu.context import gl_info
from curvepatch.renderer.output.offscreen import render
from curvepatch.renderer.scene.scene import Scene
from curvepatch.renderer.gpu.levels import safe_level
from curvepatch.renderer.viewer import SyntheticInput, Viewer, available_pipelines
from curvepatch.renderer.viewer.animator import TRANSITION_SECONDS, TURNTABLE_SPEED
from curvepatch.renderer.viewer.watcher import RELOAD_INTERVAL
from curvepatch.renderer.viewer.quality import MOTION_SAMPLES, MOTION_TOLERANCE_FACTOR, REFINE_DELAY
from curvepatch.renderer.viewer.window import ZOOM_STEP

from . import _planned_counts as planned
from ._render_images import compare, read_png

W, H = 240, 180

PATCH_SCENE = {
    "version": 1,
    "settings": {"samples": 4},
    "objects": [
        {"type": "bezier_patch", "style": {"color": "teal"},
         "control_net": [[[0, 0, 0], [1, 0, 0.8], [2, 0, 0]],
                         [[0, 1, 0.8], [1, 1, -1.0], [2, 1, 0.8]],
                         [[0, 2, 0], [1, 2, 0.8], [2, 2, 0]]]},
        {"type": "bezier", "control_points": [[0, 0, 1], [1, 1, 2], [2, 2, 1]], "style": {"width": 4}},
    ],
}

CURVE_SCENE = {
    "version": 1,
    "objects": [
        {"type": "bezier", "control_points": [[0, 0], [1, 2], [3, 2], [4, 0]],
         "style": {"color": "#2F6FDF", "width": 5, "control_points": True}},
    ],
}
CURVE_RGB = np.array([0x2F, 0x6F, 0xDF])


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture()
def open_viewer(xvfb_display):
    viewers = []

    def make(data, width=W, height=H, **kwargs) -> Viewer:
        scene = data if isinstance(data, Scene) else Scene.loads(json.dumps(data))
        viewer = Viewer(scene, width, height, out=io.StringIO(), **kwargs)
        viewers.append(viewer)
        viewer.step()
        return viewer

    yield make
    for viewer in viewers:
        viewer.close()


def as_quaternion(rotation: Rotation) -> Quaternion:
    x, y, z, w = rotation.as_quat()
    return Quaternion(w, x, y, z)


def same_rotation(a: Quaternion, b: Quaternion, tol: float = 1e-9) -> bool:
    x, y = a.as_array(), b.as_array()
    return min(np.abs(x - y).max(), np.abs(x + y).max()) < tol


def reference(viewer: Viewer) -> np.ndarray:
    """``renderer.render`` of the viewer's scene with its camera, size and pipeline (own EGL context)."""
    width, height = viewer.framebuffer_size
    # No GLX context may be current while render() makes its EGL context: on Mesa 22.3 an EGL context
    # created under a current GLX context draws garbage once that GLX context is destroyed.
    glfw.make_context_current(None)
    image = render(viewer.scene, width, height, camera=viewer.camera(), pipeline=viewer.pipeline, backend="egl")
    viewer.make_current()
    return image


def assert_matches_render(viewer: Viewer) -> None:
    shot = viewer.screenshot()
    comparison = compare(shot, reference(viewer))
    assert comparison.ok, str(comparison)


# -- camera ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("direction, rotvec", [((1, 0), (0.0, 1.0, 0.0)), ((0, -1), (-1.0, 0.0, 0.0))])
def test_drag_rotates_the_camera_by_the_arcball_quaternion(open_viewer, direction, rotvec):
    viewer = open_viewer(PATCH_SCENE)
    width, height = viewer.framebuffer_size
    before = viewer.camera()
    angle = 0.4
    radius = min(width, height) / 2
    centre = np.array([width / 2, height / 2])
    end = centre + radius * math.sin(angle) * np.asarray(direction, dtype=float)
    SyntheticInput(viewer).drag(centre, end, steps=6)
    # The scene turns by R (camera space: about +y for a drag to the right, about -x for a drag upward);
    # the camera turns by R^T about the target.
    R = Rotation.from_rotvec(np.asarray(rotvec) * angle).as_matrix()
    after = viewer.camera()
    np.testing.assert_allclose(after.orientation, before.orientation @ R.T, atol=1e-9)
    assert same_rotation(Quaternion.from_matrix(after.orientation),
                         Quaternion.from_matrix(before.orientation) * as_quaternion(Rotation.from_matrix(R)).conjugate())
    np.testing.assert_allclose(after.target, before.target, atol=1e-9)
    assert np.linalg.norm(after.eye - after.target) == pytest.approx(before.focus_distance)


def test_pan_and_zoom_change_the_view_matrix_as_expected(open_viewer):
    viewer = open_viewer(PATCH_SCENE)
    width, height = viewer.framebuffer_size
    events = SyntheticInput(viewer)
    camera = viewer.camera()
    O, eye, d = camera.orientation, camera.eye, camera.focus_distance
    tan_half = math.tan(math.radians(camera.fov_deg) / 2)

    def view(rotation, eye_position):
        m = np.eye(4)
        m[:3, :3] = rotation.T
        m[:3, 3] = -rotation.T @ eye_position
        return m

    # Pan: a right drag of (dx, dy) pixels shifts the eye by -(dx right - dy up) * world pixel size.
    dx, dy = 30.0, -12.0
    pixel = 2 * d * tan_half / height
    start = np.array([100.0, 90.0])
    events.drag(start, start + (dx, dy), button=glfw.MOUSE_BUTTON_RIGHT)
    eye_panned = eye - pixel * (dx * O[:, 0] - dy * O[:, 1])
    np.testing.assert_allclose(viewer.camera().view_matrix(), view(O, eye_panned), atol=1e-9)

    # Zoom: one scroll step toward the cursor moves the eye to P + f (eye - P), P the focal-plane point
    # under the cursor: camera-space d (n_x tan aspect, n_y tan, -1).
    x, y = 50.0, 130.0
    nx, ny = 2 * x / width - 1, 1 - 2 * y / height
    anchor = eye_panned + O @ (d * np.array([nx * tan_half * width / height, ny * tan_half, -1.0]))
    events.scroll(1.0, at=(x, y))
    eye_zoomed = anchor + ZOOM_STEP * (eye_panned - anchor)
    np.testing.assert_allclose(viewer.camera().view_matrix(), view(O, eye_zoomed), atol=1e-9)
    assert viewer.camera().focus_distance == pytest.approx(d * ZOOM_STEP)


def test_stored_views_blend_by_slerp(open_viewer):
    clock = FakeClock()
    viewer = open_viewer(PATCH_SCENE, clock=clock)
    events = SyntheticInput(viewer)
    events.drag((120, 90), (170, 60))
    stored = viewer.orbit
    events.key(glfw.KEY_3, mods=glfw.MOD_CONTROL)
    events.key(glfw.KEY_R)
    home = viewer.orbit
    assert not same_rotation(home.orientation, stored.orientation, 1e-3)
    events.key(glfw.KEY_3)
    clock.now += TRANSITION_SECONDS / 2
    viewer.step()
    oracle = Slerp([0, 1], Rotation.from_matrix([home.rotation(), stored.rotation()]))(0.5)  # smoothstep(1/2) = 1/2
    assert same_rotation(viewer.orbit.orientation, as_quaternion(oracle))
    clock.now += TRANSITION_SECONDS
    assert viewer.step()
    assert same_rotation(viewer.orbit.orientation, stored.orientation)
    np.testing.assert_allclose(viewer.orbit.target, stored.target)
    assert not viewer.step()  # the transition is over: nothing left to draw


def test_fit_reset_and_preset_views(open_viewer):
    clock = FakeClock()
    viewer = open_viewer(PATCH_SCENE, clock=clock)
    width, height = viewer.framebuffer_size
    events = SyntheticInput(viewer)
    home = viewer.orbit
    for _ in range(8):
        events.scroll(1.0, at=(30, 40))  # zoomed in far, off to one corner
    points = viewer.scene.sample_points()
    projected = viewer.camera().project(points, width, height)
    assert not np.all((projected[:, 0] >= 0) & (projected[:, 0] <= width))
    events.key(glfw.KEY_F)
    clock.now += 2 * TRANSITION_SECONDS
    viewer.step()
    projected = viewer.camera().project(points, width, height)
    assert np.all((projected[:, 0] > 0) & (projected[:, 0] < width) & (projected[:, 1] > 0) & (projected[:, 1] < height))
    assert same_rotation(viewer.orbit.orientation, home.orientation)  # fitting keeps the direction
    # Number keys 2-4: front (looking along -z, from +z), right (from +x), top (from +y, with +x right).
    for key, back, right in ((glfw.KEY_2, (0, 0, 1), (1, 0, 0)), (glfw.KEY_3, (1, 0, 0), (0, 0, -1)),
                             (glfw.KEY_4, (0, 1, 0), (1, 0, 0))):
        events.key(key)
        clock.now += 2 * TRANSITION_SECONDS
        viewer.step()
        np.testing.assert_allclose(viewer.camera().back, back, atol=1e-9)
        np.testing.assert_allclose(viewer.camera().right, right, atol=1e-9)
    events.key(glfw.KEY_8)
    assert "view 8 is empty" in viewer.out.getvalue()
    events.key(glfw.KEY_R)
    assert same_rotation(viewer.orbit.orientation, home.orientation)
    np.testing.assert_allclose(viewer.orbit.target, home.target)


def test_idle_frames_draw_nothing_and_the_turntable_turns_about_up(open_viewer):
    clock = FakeClock()
    viewer = open_viewer(PATCH_SCENE, clock=clock)
    frames = viewer.frames
    assert not viewer.step() and not viewer.step()
    assert viewer.frames == frames
    events = SyntheticInput(viewer)
    events.key(glfw.KEY_SPACE)
    start = viewer.orbit
    clock.now += 0.5
    assert viewer.step()
    expected = Quaternion.from_axis_angle((0.0, 1.0, 0.0), TURNTABLE_SPEED * 0.5) * start.orientation
    assert same_rotation(viewer.orbit.orientation, expected)
    events.key(glfw.KEY_SPACE)
    # Paused: one more frame, at full quality once the motion has stopped for REFINE_DELAY, then nothing.
    assert not viewer.step()
    clock.now += REFINE_DELAY
    assert viewer.step() and not viewer._last_frame_motion
    assert_matches_render(viewer)
    frames = viewer.frames
    clock.now += 0.5
    assert not viewer.step() and viewer.frames == frames


# -- pixels ---------------------------------------------------------------------------------------------------------
def test_screenshot_equals_render_for_every_pipeline_and_after_toggles(open_viewer, tmp_path):
    viewer = open_viewer(PATCH_SCENE, screenshot_path=tmp_path / "shot.png")
    events = SyntheticInput(viewer)
    events.drag((120, 90), (150, 70))
    seen = set()
    for _ in available_pipelines():
        seen.add(viewer.pipeline)
        assert_matches_render(viewer)
        events.key(glfw.KEY_P)
    assert seen == set(available_pipelines()) and viewer.pipeline in seen
    plain = viewer.screenshot()
    events.key(glfw.KEY_W)
    assert viewer.scene.objects[0].style.wireframe is not None
    assert compare(viewer.screenshot(), plain).differing_fraction > 0.01
    assert_matches_render(viewer)  # the toggle changed the scene's styles: render agrees
    events.key(glfw.KEY_S)
    np.testing.assert_array_equal(read_png(tmp_path / "shot.png"), viewer.screenshot())


def test_the_title_shows_the_segments_and_triangles_drawn(open_viewer):
    viewer = open_viewer({**PATCH_SCENE, "settings": {"tolerance_px": 2.0}})  # levels within the cap
    camera, size = viewer.camera(), viewer.framebuffer_size
    cap, tolerance = safe_level(gl_info(viewer.ctx)), viewer.scene.settings.tolerance_px
    surface, curve = viewer.scene.objects
    triangles = planned.surface_triangles(surface, camera, size, tolerance, cap)
    segments = planned.curve_segments(curve, camera, size, tolerance, cap)
    title = glfw.get_window_title(viewer.window)
    assert title == viewer.title()
    assert f"{segments} segments, {triangles} triangles (1 curve piece, 1 patch)" in title
    assert " fps " in title and "tessellation" in title


def test_a_toggles_uniform_tessellation_and_plus_minus_step_its_level(open_viewer):
    viewer = open_viewer(PATCH_SCENE)
    events = SyntheticInput(viewer)
    adaptive = viewer.screenshot()
    events.key(glfw.KEY_A)
    assert viewer.scene.settings.tessellation == "uniform"
    level = viewer.scene.settings.uniform_level
    events.key(glfw.KEY_MINUS)
    events.key(glfw.KEY_MINUS)
    assert viewer.scene.settings.uniform_level == level // 4
    coarse = viewer.screenshot()
    # One biquadratic patch and one quadratic curve piece at N = level / 4 segments per edge.
    n = level // 4
    assert (viewer.stats.segments, viewer.stats.triangles) == (n, 2 * n * n)
    assert f"uniform tessellation, level {n}" in viewer.title()
    assert compare(coarse, adaptive).differing_fraction > 0.005
    assert_matches_render(viewer)
    events.key(glfw.KEY_A)
    assert viewer.scene.settings.tessellation == "adaptive" and "adaptive tessellation, 0.5 px" in viewer.title()


def test_a_moving_view_draws_faster_frames_then_refines(open_viewer):
    """While the camera moves, frames use MOTION_SAMPLES and MOTION_TOLERANCE_FACTOR x the tolerance (what
    render draws with those settings); REFINE_DELAY after the motion stops, the full-quality frame follows."""
    clock = FakeClock()
    viewer = open_viewer(PATCH_SCENE, clock=clock)
    events = SyntheticInput(viewer)
    events.move(120, 90)
    events.press()
    events.move(160, 70)
    assert viewer._last_frame_motion
    scene = viewer.scene
    full = scene.settings
    scene.settings = dataclasses.replace(full, samples=MOTION_SAMPLES, tolerance_px=full.tolerance_px * MOTION_TOLERANCE_FACTOR)
    try:
        comparison = compare(viewer.last_frame(), reference(viewer))
    finally:
        scene.settings = full
    assert comparison.ok, str(comparison)
    assert compare(viewer.last_frame(), reference(viewer)).differing_fraction > 0.001  # not the full frame
    assert not viewer.step()  # still holding the button, not moving: wait before refining
    clock.now += REFINE_DELAY
    assert viewer.step()
    comparison = compare(viewer.last_frame(), reference(viewer))
    assert comparison.ok, str(comparison)
    events.release()
    assert not viewer.step()


def _blueness(image: np.ndarray, pixel) -> float:
    """Smallest colour distance to the curve's colour in the 5 x 5 pixels around ``pixel``."""
    x, y = int(round(pixel[0])), int(round(pixel[1]))
    patch = image[y - 2:y + 3, x - 2:x + 3, :3].astype(float)
    return float(np.linalg.norm(patch - CURVE_RGB, axis=-1).min())


def test_dragging_a_control_point_moves_the_drawn_curve(open_viewer):
    viewer = open_viewer(CURVE_SCENE)
    width, height = viewer.framebuffer_size
    camera = viewer.camera()
    before = viewer.screenshot()
    p = np.array([[0, 0], [1, 2], [3, 2], [4, 0]], dtype=float)
    moved = p.copy()
    moved[1] = (1.0, -1.0)

    def midpoint(points):  # B(1/2) = (P0 + 3 P1 + 3 P2 + P3) / 8
        return np.append((points[0] + 3 * points[1] + 3 * points[2] + points[3]) / 8, 0.0)

    old_mid, new_mid = camera.project(np.stack([midpoint(p), midpoint(moved)]), width, height)[:, :2]
    grab, drop = camera.project(np.array([[1.0, 2.0, 0.0], [1.0, -1.0, 0.0]]), width, height)[:, :2]
    SyntheticInput(viewer).drag(grab, drop, steps=5)
    np.testing.assert_allclose(viewer.scene.objects[0].params["control_points"], moved, atol=1e-9)
    after = viewer.screenshot()
    assert _blueness(before, old_mid) < 40 and _blueness(before, new_mid) > 120
    assert _blueness(after, new_mid) < 40 and _blueness(after, old_mid) > 120
    assert_matches_render(viewer)
    # Ctrl+Z puts the curve back.
    SyntheticInput(viewer).key(glfw.KEY_Z, mods=glfw.MOD_CONTROL)
    assert compare(viewer.screenshot(), before).ok


def test_resizing_changes_the_framebuffer_size(open_viewer):
    viewer = open_viewer(CURVE_SCENE)
    glfw.set_window_size(viewer.window, 200, 150)
    for _ in range(200):
        glfw.wait_events_timeout(0.01)
        if viewer.framebuffer_size == (200, 150):
            break
    assert viewer.framebuffer_size == (200, 150) and viewer.window_size == (200, 150)
    assert viewer.step()
    assert viewer.screenshot().shape == (150, 200, 4)
    assert_matches_render(viewer)
    # HiDPI: 2 pixels per window unit. The cursor maps to pixels, so a control point drawn at pixel p
    # is grabbed at window position p / 2.
    events = SyntheticInput(viewer)
    events.resize(160, 120, pixel_ratio=2.0)
    assert viewer.framebuffer_size == (320, 240) and viewer.pixel_ratio == (2.0, 2.0)
    assert viewer.screenshot().shape == (240, 320, 4)
    point = viewer.camera().project(np.array([[3.0, 2.0, 0.0]]), 320, 240)[0, :2]
    events.move(*(point / 2))
    events.press()
    assert viewer.editor.selected is not None and viewer.editor.selected.index == 2
    events.release()
    frames = viewer.frames
    events.resize(160, 0)  # minimized: no frame, no error
    assert viewer.frames == frames and viewer.dirty is False
    events.resize(160, 120)
    assert viewer.frames == frames + 1


def test_closing_releases_gl_resources(xvfb_display, monkeypatch):
    created = []
    for name in ("buffer", "texture", "renderbuffer", "depth_renderbuffer", "framebuffer", "vertex_array"):
        original = getattr(moderngl.Context, name)

        def recording(self, *args, _original=original, **kwargs):
            obj = _original(self, *args, **kwargs)
            created.append(obj)
            return obj

        monkeypatch.setattr(moderngl.Context, name, recording)
    viewer = Viewer(Scene.loads(json.dumps(PATCH_SCENE)), W, H, out=io.StringIO())
    events = SyntheticInput(viewer)
    viewer.step()
    events.key(glfw.KEY_C)
    events.key(glfw.KEY_P)
    events.resize(200, 100)
    ctx = viewer.ctx
    viewer.close()
    assert created, "the viewer made no GL objects?"
    leaked = [obj for obj in created if not isinstance(obj.mglo, moderngl.mgl.InvalidObject)]
    assert leaked == []
    assert isinstance(ctx.mglo, moderngl.mgl.InvalidObject)
    assert not glfw.get_current_context()
    assert viewer.should_close and not viewer.step()
    viewer.close()  # twice is harmless


# -- files ------------------------------------------------------------------------------------------------------------
def _write(path, data, bump: int) -> None:
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + bump * 1_000_000_000))


def test_live_reload_keeps_the_camera_and_the_last_good_scene(open_viewer, tmp_path):
    path = tmp_path / "scene.json"
    _write(path, CURVE_SCENE, 0)
    clock = FakeClock()
    viewer = open_viewer(Scene.load(path), source=path, clock=clock)
    SyntheticInput(viewer).drag((100, 90), (140, 70), button=glfw.MOUSE_BUTTON_RIGHT)
    orbit = viewer.orbit
    assert not viewer.check_reload()  # unchanged on disk

    changed = json.loads(json.dumps(CURVE_SCENE))
    changed["objects"][0]["control_points"][1] = [1, 3]
    _write(path, changed, 1)
    assert viewer.check_reload()
    np.testing.assert_allclose(viewer.scene.objects[0].params["control_points"][1], [1, 3])
    assert viewer.orbit is orbit
    good = viewer.scene

    _write(path, '{"version": 1, "objects": [{"type": "bezier", "control_points": [[0, 0]]}]}', 2)
    assert not viewer.check_reload()
    assert viewer.scene is good
    assert "reload failed" in viewer.out.getvalue() and "objects[0].control_points" in viewer.out.getvalue()
    _write(path, "{ not json", 3)
    assert not viewer.check_reload() and viewer.scene is good
    assert "invalid JSON" in viewer.out.getvalue()

    _write(path, CURVE_SCENE, 4)
    clock.now += RELOAD_INTERVAL
    assert viewer.step()  # the frame loop polls the file
    assert viewer.scene is not good and viewer.orbit is orbit
    assert_matches_render(viewer)


def test_ctrl_s_saves_the_edit_and_the_file_round_trips(open_viewer, tmp_path):
    path = tmp_path / "scene.json"
    _write(path, CURVE_SCENE, 0)
    viewer = open_viewer(Scene.load(path), source=path)
    width, height = viewer.framebuffer_size
    grab, drop = viewer.camera().project(np.array([[3.0, 2.0, 0.0], [3.5, 0.5, 0.0]]), width, height)[:, :2]
    SyntheticInput(viewer).drag(grab, drop)
    SyntheticInput(viewer).key(glfw.KEY_S, mods=glfw.MOD_CONTROL)
    assert not viewer.check_reload()  # its own save is not a change to reload
    saved = json.loads(path.read_text())
    expected = json.loads(json.dumps(CURVE_SCENE))
    expected["objects"][0]["control_points"][2] = [3.5, 0.5]
    np.testing.assert_allclose(saved["objects"][0].pop("control_points"), expected["objects"][0].pop("control_points"),
                               atol=1e-9)
    assert saved == expected
    np.testing.assert_allclose(Scene.load(path).objects[0].geometry.control_points[2], [3.5, 0.5], atol=1e-9)


def test_quit_keys_close_the_window(open_viewer):
    viewer = open_viewer(CURVE_SCENE)
    assert not viewer.should_close
    SyntheticInput(viewer).key(glfw.KEY_Q)
    assert viewer.should_close


def test_ctrl_s_of_a_scene_without_a_file_writes_name_json_and_watches_it(open_viewer, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    viewer = open_viewer(CURVE_SCENE, name="gallery")
    SyntheticInput(viewer).key(glfw.KEY_S, mods=glfw.MOD_CONTROL)
    path = tmp_path / "gallery.json"
    assert json.loads(path.read_text()) == CURVE_SCENE
    assert viewer.source == path and not viewer.check_reload()
    changed = json.loads(json.dumps(CURVE_SCENE))
    changed["objects"][0]["style"]["width"] = 9
    _write(path, changed, 1)
    assert viewer.check_reload() and viewer.scene.objects[0].style.width == 9
