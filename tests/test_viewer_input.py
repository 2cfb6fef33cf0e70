"""The viewer's plain parts, without a window or GL: the key and mouse tables (renderer.viewer.controls), the
camera animator (renderer.viewer.animator), the file watcher (renderer.viewer.watcher), and the one lens type
that Camera and Orbit share (renderer.scene.camera.Lens).

Oracles: scipy rotations and slerp, Camera.project, the display toggles' own effect on a scene, the file system.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os

import glfw
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from curvepatch.geometry import Quaternion
from curvepatch.renderer.scene.camera import Camera, Lens, log_lerp
from curvepatch.renderer.scene.fields import SceneError
from curvepatch.renderer.scene.scene import Scene
from curvepatch.renderer.viewer import display
from curvepatch.renderer.viewer.animator import (PRESET_VIEWS, TRANSITION_SECONDS, TURNTABLE_SPEED, CameraAnimator,
                                                 preset_orbit)
from curvepatch.renderer.viewer.arcball import Orbit
from curvepatch.renderer.viewer.controls import (HELP, KEYS, MOUSE, CameraDrag, Command, KeyBinding, KeyMap, MouseMap,
                                                 help_text)
from curvepatch.renderer.viewer.quality import (MOTION_SAMPLES, MOTION_TOLERANCE_FACTOR, REFINE_DELAY, FrameQuality,
                                                MotionQuality)
from curvepatch.renderer.viewer.watcher import RELOAD_INTERVAL, FileWatcher
from curvepatch.renderer.viewer.window import Viewer

W, H = 640, 480

SCENE = {"version": 1, "objects": [{"type": "bezier", "control_points": [[0, 0], [1, 2], [3, 2], [4, 0]]},
                                   {"type": "bezier_patch", "control_net": [[[0, 0, 0], [1, 0, 1]],
                                                                            [[0, 1, 1], [1, 1, 0]]]}]}


def as_quaternion(rotation: Rotation) -> Quaternion:
    x, y, z, w = rotation.as_quat()
    return Quaternion(w, x, y, z)


def same_rotation(a: Quaternion, b: Quaternion, tol: float = 1e-9) -> bool:
    x, y = a.normalized().as_array(), b.normalized().as_array()
    return min(np.abs(x - y).max(), np.abs(x + y).max()) < tol


def orbit(up=(0.0, 1.0, 0.0)) -> Orbit:
    return Orbit.from_camera(Camera.look_at((3.0, 2.0, 5.0), (0.5, -0.25, 0.0), up, fov_deg=35.0, near=0.5,
                                            far=50.0))


# -- keys ----------------------------------------------------------------------------------------------------
def press(keymap: KeyMap, key: int, mods: int = 0, action: int = glfw.PRESS) -> Command | None:
    return keymap.command(key, action, mods)


def test_keys_run_their_commands_and_ctrl_claims_only_its_own_keys():
    keys = KeyMap()
    assert press(keys, glfw.KEY_W) == Command("restyle", display.toggle_wireframe)
    assert press(keys, glfw.KEY_W, glfw.MOD_CONTROL) == Command("restyle", display.toggle_wireframe)
    assert press(keys, glfw.KEY_S) == Command("screenshot")
    assert press(keys, glfw.KEY_S, glfw.MOD_CONTROL) == Command("save")
    assert press(keys, glfw.KEY_S, glfw.MOD_SUPER) == Command("save")  # Cmd on macOS
    assert press(keys, glfw.KEY_Z) == Command("restyle", display.cycle_shading)
    assert press(keys, glfw.KEY_Z, glfw.MOD_CONTROL | glfw.MOD_SHIFT) == Command("undo")
    assert press(keys, glfw.KEY_Q, glfw.MOD_CONTROL) == press(keys, glfw.KEY_ESCAPE) == Command("quit")
    for number in range(1, 10):
        assert press(keys, glfw.KEY_0 + number) == Command("view", number)
        assert press(keys, glfw.KEY_0 + number, glfw.MOD_CONTROL) == Command("store_view", number)
    assert press(keys, glfw.KEY_0) is None and press(keys, glfw.KEY_X) is None
    assert press(keys, glfw.KEY_W, action=glfw.RELEASE) is None


def test_only_the_step_keys_repeat():
    keys = KeyMap()
    assert press(keys, glfw.KEY_W, action=glfw.REPEAT) is None
    assert press(keys, glfw.KEY_Z, glfw.MOD_CONTROL, action=glfw.REPEAT) is None  # one undo per press
    finer = press(keys, glfw.KEY_EQUAL, action=glfw.REPEAT)
    assert finer == press(keys, glfw.KEY_KP_ADD) and finer.name == "restyle"
    coarser = press(keys, glfw.KEY_MINUS, glfw.MOD_CONTROL, action=glfw.REPEAT)
    assert coarser == press(keys, glfw.KEY_KP_SUBTRACT) and coarser.name == "restyle"
    # The arguments are the display steps: + halves the tolerance, - doubles it.
    scene = Scene.loads(json.dumps(SCENE))
    tolerance = scene.settings.tolerance_px
    finer.argument(scene)
    assert scene.settings.tolerance_px == tolerance / 2
    coarser.argument(scene)
    coarser.argument(scene)
    assert scene.settings.tolerance_px == tolerance * 2


def test_every_command_of_the_tables_has_a_handler_in_the_window():
    assert {binding.command for binding in KEYS} == set(Viewer.COMMANDS)
    assert {binding.command for binding in MOUSE} == {"grab", "pan", "zoom", "add_point", "pick_curve"}


def test_a_key_bound_twice_is_refused():
    twice = (KeyBinding("X", "one thing", "a", {glfw.KEY_X: None}), KeyBinding("X", "another", "b", {glfw.KEY_X: None}))
    with pytest.raises(ValueError, match="bound twice"):
        KeyMap(twice)
    # The same key with and without Ctrl is two bindings, not a clash.
    ctrl = dataclasses.replace(twice[1], control=True)
    assert press(KeyMap((twice[0], ctrl)), glfw.KEY_X, glfw.MOD_CONTROL) == Command("b")


def test_the_help_is_made_from_the_tables():
    lines = HELP.splitlines()
    assert lines[0] == "curvepatch view: mouse and keys"
    rows = lines[1:]
    assert len(rows) == len(KEYS) + len(MOUSE)
    for binding, row in zip((*MOUSE, *KEYS), rows):
        label, text = row.strip().split("  ", 1)
        assert (label, text.strip()) == (binding.label, binding.help)
    assert len({row.index(row.strip().split("  ", 1)[1].strip()) for row in rows}) == 1  # one column
    for number, (name, _) in PRESET_VIEWS.items():
        assert f"{number} {name}" in HELP
    custom = (KeyBinding("K", "do the thing", "thing", {glfw.KEY_K: None}),)
    assert help_text(custom, ()).splitlines()[1:] == ["  K  do the thing"]


# -- mouse ----------------------------------------------------------------------------------------------------
def test_mouse_buttons_start_their_gestures():
    mouse = MouseMap()
    assert mouse.command(glfw.MOUSE_BUTTON_LEFT, 0) == "grab"
    assert mouse.command(glfw.MOUSE_BUTTON_LEFT, glfw.MOD_SHIFT) == "add_point"
    for mods in (0, glfw.MOD_SHIFT):
        assert mouse.command(glfw.MOUSE_BUTTON_RIGHT, mods) == mouse.command(glfw.MOUSE_BUTTON_MIDDLE, mods) == "pan"
    assert mouse.command(glfw.MOUSE_BUTTON_4, 0) is None


@pytest.mark.parametrize("direction, rotvec", [((1, 0), (0.0, 1.0, 0.0)), ((0, -1), (-1.0, 0.0, 0.0))])
def test_an_orbit_drag_turns_the_camera_by_the_arcball_rotation(direction, rotvec):
    start_orbit = orbit()
    angle = 0.4
    centre = np.array([W / 2, H / 2])
    end = centre + min(W, H) / 2 * math.sin(angle) * np.asarray(direction, dtype=float)
    drag = CameraDrag("orbit", tuple(centre), start_orbit)
    R = Rotation.from_rotvec(np.asarray(rotvec) * angle).as_matrix()
    after = drag.at(*end, W, H)
    np.testing.assert_allclose(after.rotation(), start_orbit.rotation() @ R.T, atol=1e-9)
    np.testing.assert_allclose(after.target, start_orbit.target)
    assert same_rotation(drag.at(*centre, W, H).orientation, start_orbit.orientation)  # back at the press: no turn


def test_a_pan_drag_keeps_the_grabbed_point_under_the_cursor():
    start_orbit = orbit()
    press_at, cursor = (200.0, 150.0), (263.0, 121.0)
    grabbed = start_orbit.focal_point(*press_at, W, H)
    after = CameraDrag("pan", press_at, start_orbit).at(*cursor, W, H)
    np.testing.assert_allclose(after.camera().project(grabbed[None], W, H)[0, :2], cursor, atol=1e-9)
    assert after.lens is start_orbit.lens and same_rotation(after.orientation, start_orbit.orientation)
    with pytest.raises(ValueError, match="mode"):
        CameraDrag("spin", press_at, start_orbit)


# -- the camera animator -----------------------------------------------------------------------------------------
def test_the_turntable_turns_about_up_by_the_time_passed():
    animator = CameraAnimator(orbit())
    start = animator.orbit
    up = np.array([0.0, 1.0, 0.0])
    assert animator.toggle_turntable() and animator.moving
    assert not animator.advance(10.0, up)  # the first call has no time before it
    assert animator.advance(10.5, up)
    expected = as_quaternion(Rotation.from_rotvec(up * TURNTABLE_SPEED * 0.5)) * start.orientation
    assert same_rotation(animator.orbit.orientation, expected)
    np.testing.assert_allclose(animator.orbit.target, start.target)
    assert not animator.toggle_turntable() and not animator.moving
    assert not animator.advance(11.0, up)


def test_a_transition_eases_along_the_slerp_and_ends_on_the_view():
    home, other = orbit(), orbit()
    other = dataclasses.replace(other.turned((0.2, 1.0, 0.1), 1.3), target=np.array([1.0, 1.0, -1.0]),
                                distance=other.distance * 4.0, fov_deg=50.0)
    animator = CameraAnimator(home)
    up = (0.0, 1.0, 0.0)
    animator.advance(100.0, up)
    animator.go_to(other, 100.0)
    assert animator.transitioning and animator.moving
    assert animator.advance(100.0 + TRANSITION_SECONDS / 2, up)  # smoothstep(1/2) = 1/2
    oracle = Slerp([0, 1], Rotation.from_matrix([home.rotation(), other.rotation()]))(0.5)
    middle = animator.orbit
    assert same_rotation(middle.orientation, as_quaternion(oracle))
    assert middle.distance == pytest.approx(math.sqrt(home.distance * other.distance))
    assert middle.fov_deg == pytest.approx((home.fov_deg + other.fov_deg) / 2)
    np.testing.assert_allclose(middle.target, (home.target + other.target) / 2)
    assert animator.advance(100.0 + TRANSITION_SECONDS, up)
    assert animator.orbit is other and not animator.transitioning
    assert not animator.advance(101.0, up)


def test_input_stops_a_transition_and_a_jump_shows_the_view_at_once():
    home, other = orbit(), orbit().turned((0.0, 1.0, 0.0), 1.0)
    animator = CameraAnimator(home)
    animator.go_to(other, 0.0)
    animator.advance(TRANSITION_SECONDS / 4, (0, 1, 0))
    partway = animator.orbit
    animator.stop()
    assert not animator.moving and not animator.advance(TRANSITION_SECONDS, (0, 1, 0))
    assert animator.orbit is partway
    animator.go_to(home, 1.0)
    assert animator.toggle_turntable() and not animator.transitioning  # the turntable ends the transition
    animator.toggle_turntable()
    animator.jump(other)
    assert animator.orbit is other and not animator.transitioning
    animator.store(4)
    assert animator.views == {4: other}


@pytest.mark.parametrize("up, number, back, right", [
    ((0, 1, 0), 2, (0, 0, 1), (1, 0, 0)),  # front: from +z
    ((0, 1, 0), 3, (1, 0, 0), (0, 0, -1)),  # right: from +x
    ((0, 1, 0), 4, (0, 1, 0), (1, 0, 0)),  # top: from +y, +x to the right, the front (+z) down the screen
    ((0, 1, 0), 5, (0, 0, -1), (-1, 0, 0)),  # back
    ((0, 1, 0), 6, (-1, 0, 0), (0, 0, 1)),  # left
    ((0, 1, 0), 7, (0, -1, 0), (1, 0, 0)),  # bottom
    ((0, 0, 1), 2, (0, -1, 0), (1, 0, 0)),  # a z-up scene's front: from -y
    ((0, 0, 1), 4, (0, 0, 1), (1, 0, 0)),
])
def test_preset_views_look_from_their_side_about_up(up, number, back, right):
    start = orbit(up)
    _, (azimuth, elevation) = PRESET_VIEWS[number]
    view = preset_orbit(start, up, azimuth, elevation)
    camera = view.camera()
    np.testing.assert_allclose(camera.back, back, atol=1e-12)
    np.testing.assert_allclose(camera.right, right, atol=1e-12)
    np.testing.assert_allclose(view.target, start.target)
    assert view.distance == start.distance and view.lens is start.lens


# -- motion frames ---------------------------------------------------------------------------------------------
def test_motion_frames_are_coarser_and_the_full_frame_follows_the_delay():
    quality = MotionQuality()
    assert quality.quality(8, 0.5, 4, motion=False) == FrameQuality(4, 0.5)  # clamped to the driver's maximum
    assert quality.quality(8, 0.5, 16, motion=True) == FrameQuality(MOTION_SAMPLES, 0.5 * MOTION_TOLERANCE_FACTOR)
    assert quality.quality(8, 10.0, 16, motion=True).tolerance_px == display.TOLERANCE_RANGE[1]
    assert quality.is_motion(True) and not quality.is_motion(False)
    assert quality.seconds_to_refine(0.0) is None and not quality.refine_due(False, 100.0)
    quality.drawn(True, 10.0)
    assert quality.last_motion
    assert quality.seconds_to_refine(10.0) == pytest.approx(REFINE_DELAY)
    assert not quality.refine_due(False, 10.0 + REFINE_DELAY / 2)
    assert not quality.refine_due(True, 10.0 + 2 * REFINE_DELAY)  # still moving
    assert quality.refine_due(False, 10.0 + REFINE_DELAY) and quality.seconds_to_refine(11.0) == 0.0
    quality.drawn(False, 10.2)
    assert not quality.last_motion and quality.seconds_to_refine(10.2) is None
    assert not quality.refine_due(False, 20.0)
    assert not MotionQuality(enabled=False).is_motion(True)


# -- the file watcher ----------------------------------------------------------------------------------------
class Recorder:
    def __init__(self):
        self.errors = []

    def __call__(self, exc):
        self.errors.append(exc)


def write(path, text: str, bump: int) -> None:
    """Write ``text`` and move the modification time ``bump`` seconds on (file systems with coarse times)."""
    path.write_text(text)
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + bump * 1_000_000_000))


def load_json(path):
    return json.loads(path.read_text())


def test_the_watcher_loads_each_new_state_once_at_most_every_interval(tmp_path):
    path = tmp_path / "scene.json"
    write(path, '{"a": 1}', 0)
    errors = Recorder()
    watcher = FileWatcher(path, load_json, errors, now=10.0)
    assert watcher.interval == RELOAD_INTERVAL and watcher.path == path
    assert watcher.check() is None  # the state at the start counts as handled
    write(path, '{"a": 2}', 1)
    assert watcher.poll(10.0 + RELOAD_INTERVAL / 2) is None  # not due yet
    assert watcher.poll(10.0 + RELOAD_INTERVAL) == {"a": 2}
    assert watcher.poll(10.0 + 2 * RELOAD_INTERVAL) is None and watcher.check() is None
    write(path, '{"a": 333}', 2)  # a different size alone is a change too
    assert watcher.check() == {"a": 333}
    assert errors.errors == []


def test_a_failed_load_is_reported_once_and_the_next_change_loads(tmp_path):
    path = tmp_path / "scene.json"
    write(path, '{"a": 1}', 0)
    errors = Recorder()
    watcher = FileWatcher(path, load_json, errors)
    write(path, "{ half written", 1)
    assert watcher.check() is None
    assert len(errors.errors) == 1 and isinstance(errors.errors[0], json.JSONDecodeError)
    assert watcher.check() is None and len(errors.errors) == 1  # the same state is not retried
    write(path, '{"a": 2}', 2)
    assert watcher.check() == {"a": 2}
    path.unlink()
    assert watcher.check() is None and isinstance(errors.errors[-1], FileNotFoundError)
    write(path, '{"a": 3}', 3)
    assert watcher.check() == {"a": 3}


def test_other_errors_propagate_and_a_watch_after_writing_is_not_a_change(tmp_path):
    path = tmp_path / "scene.json"
    write(path, "[]", 0)

    def broken(_path):
        raise KeyError("a bug, not a bad file")

    watcher = FileWatcher(path, broken, Recorder())
    write(path, "[1]", 1)
    with pytest.raises(KeyError):
        watcher.check()
    other = tmp_path / "saved.json"
    watcher = FileWatcher(None, load_json, Recorder())
    assert watcher.check() is None and watcher.path is None
    write(other, "[2]", 0)
    watcher.watch(other)  # the viewer saved it itself
    assert watcher.path == other and watcher.check() is None
    write(other, "[3]", 1)
    assert watcher.check() == [3]
    with pytest.raises(ValueError, match="interval"):
        FileWatcher(path, load_json, Recorder(), interval=-1.0)


# -- one lens for Camera and Orbit -----------------------------------------------------------------------------
def test_camera_and_orbit_share_one_lens():
    camera = Camera.look_at((0.0, 0.0, 10.0), (0.0, 0.0, 0.0), fov_deg=40.0, near=1.0, far=30.0)
    assert camera.lens == Lens(fov_deg=40.0, near=1.0, far=30.0)
    assert (camera.projection, camera.fov_deg, camera.height, camera.near, camera.far) == \
        ("perspective", 40.0, 2.0, 1.0, 30.0)
    moved = dataclasses.replace(camera, near=2.0)  # a lens keyword keeps the rest of the lens
    assert moved.lens == Lens(fov_deg=40.0, near=2.0, far=30.0) and camera.near == 1.0
    same = Camera(eye=camera.eye, orientation=camera.orientation, focus_distance=10.0, lens=camera.lens)
    np.testing.assert_array_equal(same.projection_matrix(1.5), camera.projection_matrix(1.5))
    round_trip = Orbit.from_camera(camera)
    assert round_trip.lens is camera.lens and round_trip.camera().lens is camera.lens
    assert Orbit(target=np.zeros(3), orientation=Quaternion.identity(), distance=1.0, height=3.0,
                 projection="orthographic").lens == Lens(projection="orthographic", height=3.0)
    with pytest.raises(SceneError, match="projection"):
        Lens(projection="fisheye")
    with pytest.raises(TypeError, match="lens"):
        Camera(camera.eye, camera.orientation, 10.0, "perspective")


@pytest.mark.parametrize("lens", [Lens(fov_deg=50.0, near=0.5), Lens(projection="orthographic", height=3.0)])
def test_the_lens_visible_height_is_what_project_draws(lens):
    camera = Camera(eye=np.array([0.0, 0.0, 8.0]), orientation=np.eye(3), focus_distance=8.0, lens=lens)
    depth = 5.0
    points = np.array([[0.0, 0.0, 8.0 - depth], [0.0, 1.0, 8.0 - depth]])
    pixels = camera.project(points, W, H)
    assert abs(pixels[0, 1] - pixels[1, 1]) == pytest.approx(camera.pixels_per_unit(depth, H), rel=1e-12)
    assert camera.pixels_per_unit(depth, H) == pytest.approx(H / lens.visible_height(depth), rel=1e-15)


def test_the_lens_blend_ends_on_each_lens():
    a = Lens(fov_deg=20.0, height=1.0, near=0.1, far=10.0)
    b = Lens(projection="orthographic", fov_deg=60.0, height=4.0, near=0.4, far=1000.0)
    assert a.toward(b, 0.0) == a and a.toward(b, 1.0) == b
    middle = a.toward(b, 0.5)
    assert middle.projection == a.projection and middle.fov_deg == pytest.approx(40.0)
    assert (middle.height, middle.near, middle.far) == pytest.approx((2.0, 0.2, 100.0))
    assert log_lerp(2.0, 32.0, 0.25) == pytest.approx(4.0)


# -- what an edit may do comes from the kinds table -----------------------------------------------------------
def test_editing_asks_the_kind_row_whether_points_can_be_added():
    from curvepatch.renderer.scene import kinds
    from curvepatch.renderer.viewer.editing import EditError, insert_point, remove_point

    rigid = kinds.register(dataclasses.replace(kinds.OBJECT_KINDS["bezier"], name="rigid_bezier_test",
                                               resizable=False))
    try:
        scene = Scene.loads(json.dumps({"version": 1, "objects": [
            {"type": "rigid_bezier_test", "control_points": [[0, 0], [1, 2], [3, 0]]},
            {"type": "bezier", "control_points": [[0, 0], [1, 2], [3, 0]]}]}))
        fixed, free = scene.objects
        for edit in (lambda obj: insert_point(obj, 1, [0.5, 1.0]), lambda obj: remove_point(obj, 1)):
            with pytest.raises(EditError, match="rigid_bezier_test keeps its number of points"):
                edit(fixed)
        assert rigid.name not in kinds.resizable_kinds() and "bezier" in kinds.resizable_kinds()
        insert_point(free, 1, [0.5, 1.0])
        np.testing.assert_allclose(free.params["control_points"], [[0, 0], [0.5, 1.0], [1, 2], [3, 0]])
        assert fixed.params["control_points"].shape == (3, 2)
    finally:
        kinds.unregister(rigid.name)
