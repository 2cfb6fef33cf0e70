"""The realtime viewer window: a GLFW window drawing a scene with the renderer's own pipelines.

:class:`Viewer` opens a resizable GL 4.3 core window (the GPU core's
``"window"`` context backend, made visible), draws each frame with
:class:`~renderer.pipelines.SceneRenderer` into a multisampled framebuffer
the size of the window's *framebuffer* (pixels, which differ from window
coordinates on HiDPI screens), resolves it and copies it to the window. So
the pixels on screen, and a screenshot of them, are the pixels
``curvepatch render`` makes with the same camera, size, samples, pipeline
and tolerance (while the view moves, with fewer samples and a coarser
tolerance: see :mod:`renderer.viewer.quality`).

The window wires GLFW to plain parts that need no window:
:mod:`~renderer.viewer.controls` (which key or button does what, and the
help), :mod:`~renderer.viewer.animator` (the camera over time: transitions,
the turntable, preset and stored views), :mod:`~renderer.viewer.watcher`
(live reload of the scene file), :mod:`~renderer.viewer.quality` (motion
frames and the full-quality redraw) and :mod:`~renderer.viewer.editing`
(control-point edits). Input arrives through handler methods
(:meth:`Viewer.on_mouse_button`, :meth:`~Viewer.on_cursor_pos`,
:meth:`~Viewer.on_scroll`, :meth:`~Viewer.on_key`, :meth:`~Viewer.on_resize`,
:meth:`~Viewer.on_window_size`) that GLFW calls, and that tests call
directly with synthetic events (:mod:`renderer.viewer.synthetic`).
Handlers only change state and mark the view dirty; :meth:`Viewer.step`
advances the camera, applies a pending control-point drag once per frame,
polls the scene file and draws only when something changed.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections import deque
from pathlib import Path

import glfw
import numpy as np

from curvepatch.renderer.gpu.context import create_context, make_current
from curvepatch.renderer.output.images import save_png, unpremultiply
from curvepatch.renderer.output.offscreen import RenderTarget
from curvepatch.renderer.pipelines import PIPELINE_CLASSES, SceneRenderer
from curvepatch.renderer.scene.scene import PIPELINES, Scene, SceneError
from curvepatch.renderer.viewer.animator import PRESET_VIEWS, CameraAnimator, preset_orbit
from curvepatch.renderer.viewer.arcball import Orbit
from curvepatch.renderer.viewer.controls import HELP, CameraDrag, Command, KeyMap, MouseMap
from curvepatch.renderer.viewer.editing import EditError, Editor
from curvepatch.renderer.viewer.picking import CurvePick, pick_curve, show_pick
from curvepatch.renderer.viewer.quality import MOTION_SAMPLES, MotionQuality, motion_tolerance
from curvepatch.renderer.viewer.watcher import FileWatcher

#: Zoom factor per scroll step (< 1: scrolling up moves closer).
ZOOM_STEP = 0.85
#: Control points within this many window units of the cursor can be grabbed.
PICK_RADIUS = 10.0
#: Curve points within this many window units of the cursor can be picked (ctrl+click).
CURVE_PICK_RADIUS = 20.0
#: Seconds between window-title refreshes.
TITLE_INTERVAL = 0.25
#: Frames averaged for the title's fps.
FPS_WINDOW = 10


def available_pipelines() -> list[str]:
    """The scene format's pipelines that the renderer provides, in the scene format's order."""
    return [name for name in PIPELINES if name in PIPELINE_CLASSES]


class Viewer:
    """A window showing ``scene``; see the module docstring.

    ``width`` x ``height``: the window size (window units). ``source``: the
    scene file, watched for live reload and written by Ctrl+S (a scene
    without one saves to ``save_path``). ``pipeline`` defaults to the
    scene's. ``screenshot_path``: where ``S`` writes (default: numbered
    ``<name>-N.png`` files in the current directory). ``clock`` returns
    seconds (tests pass a fake one); ``out`` receives the terminal messages.
    ``motion_quality``: while the view moves, draw motion frames, then
    redraw at the scene's quality once it stops
    (:mod:`renderer.viewer.quality`; False: every frame at full quality).
    Raises :class:`renderer.gpu.context.ContextError` when no window can be opened.
    """

    def __init__(self, scene: Scene, width: int = 800, height: int = 600, pipeline: str | None = None,
                 source: str | os.PathLike | None = None, save_path: str | os.PathLike | None = None,
                 name: str | None = None, screenshot_path: str | os.PathLike | None = None, vsync: bool = True,
                 motion_quality: bool = True, clock=time.perf_counter, out=None):
        self.out = out if out is not None else sys.stdout
        self.quality = MotionQuality(motion_quality)
        self.clock = clock
        self.name = name or (Path(source).stem if source else (scene.title or "scene"))
        self.save_path = Path(save_path) if save_path is not None else (Path(source) if source else None)
        self.screenshot_path = Path(screenshot_path) if screenshot_path is not None else None
        self.pipeline = pipeline or scene.settings.pipeline
        if self.pipeline not in PIPELINE_CLASSES:
            raise SceneError(f"pipeline: {self.pipeline!r} is not available here; choose one of "
                             f"{', '.join(available_pipelines())}")
        # The "window" backend makes a hidden GLFW window with a 4.3 core context and leaves it current;
        # the viewer takes that window, sizes it, makes it resizable and shows it.
        self.ctx = create_context("window")
        self.window = glfw.get_current_context()
        self._closed = False
        try:
            self._open_window(width, height, vsync)
            self.scene = scene
            self.renderer = SceneRenderer(self.ctx, scene, self.pipeline)
        except BaseException:
            self.ctx.release()
            self._closed = True
            raise
        self._targets: dict[int, RenderTarget] = {}  # by sample count
        self._moved = False
        self.keys = KeyMap()
        self.mouse = MouseMap()
        self.editor = Editor(scene)
        self.home = self._home_orbit()
        self.animator = CameraAnimator(self.home)
        self.watcher = FileWatcher(source, Scene.load, self._reload_failed, errors=(SceneError, ValueError, OSError),
                                   now=self.clock())
        self._button: int | None = None  # the button held, from its press to its release
        self._camera_drag: CameraDrag | None = None  # while the held button orbits or pans
        self._point_drag = False  # while the held button drags a control point
        self._drag_pending = False
        self.cursor = (0.0, 0.0)  # window units
        self.dirty = True
        self.frames = 0
        self.frame_seconds = 0.0
        self._drawn = False
        self._frame_seconds: deque = deque(maxlen=FPS_WINDOW)
        self._last_title = -math.inf
        self._screenshots = 0
        self._last_edit_error: str | None = None
        self.picked: CurvePick | None = None  # the last ctrl+click pick on a curve

    # -- window ------------------------------------------------------------------------------------
    def _open_window(self, width: int, height: int, vsync: bool) -> None:
        window = self.window
        glfw.set_window_title(window, f"curvepatch view — {self.name}")
        glfw.set_window_size(window, int(width), int(height))
        glfw.set_window_attrib(window, glfw.RESIZABLE, glfw.TRUE)
        glfw.show_window(window)
        deadline = time.monotonic() + 2.0
        while glfw.get_window_size(window) != (width, height) and time.monotonic() < deadline:
            glfw.wait_events_timeout(0.01)  # the X server applies the new size asynchronously
        glfw.swap_interval(1 if vsync else 0)
        self.window_size = glfw.get_window_size(window)
        self.framebuffer_size = glfw.get_framebuffer_size(window)
        glfw.set_mouse_button_callback(window, lambda w, button, action, mods: self.on_mouse_button(button, action,
                                                                                                    mods))
        glfw.set_cursor_pos_callback(window, lambda w, x, y: self.on_cursor_pos(x, y))
        glfw.set_scroll_callback(window, lambda w, dx, dy: self.on_scroll(dx, dy))
        glfw.set_key_callback(window, lambda w, key, scancode, action, mods: self.on_key(key, scancode, action,
                                                                                         mods))
        glfw.set_framebuffer_size_callback(window, lambda w, fw, fh: self.on_resize(fw, fh))
        glfw.set_window_size_callback(window, lambda w, ww, wh: self.on_window_size(ww, wh))

    def make_current(self) -> None:
        """Make the window's GL context current (after another context was used in this thread)."""
        make_current(self.ctx)

    @property
    def should_close(self) -> bool:
        return self._closed or bool(glfw.window_should_close(self.window))

    def say(self, message: str) -> None:
        print(message, file=self.out, flush=True)

    # -- coordinates ---------------------------------------------------------------------------------
    @property
    def pixel_ratio(self) -> tuple[float, float]:
        """Framebuffer pixels per window unit, per axis (2 on a typical HiDPI screen)."""
        (fw, fh), (ww, wh) = self.framebuffer_size, self.window_size
        return (fw / ww if ww else 1.0, fh / wh if wh else 1.0)

    def to_pixels(self, x: float, y: float) -> tuple[float, float]:
        """Window coordinates (cursor) -> framebuffer pixel coordinates (origin top-left)."""
        sx, sy = self.pixel_ratio
        return x * sx, y * sy

    @property
    def cursor_pixel(self) -> tuple[float, float]:
        return self.to_pixels(*self.cursor)

    def camera(self):
        """The camera of the next frame."""
        return self.orbit.camera()

    @property
    def orbit(self) -> Orbit:
        """The camera as an orbit (the animator's)."""
        return self.animator.orbit

    @orbit.setter
    def orbit(self, orbit: Orbit) -> None:
        self.animator.orbit = orbit

    @property
    def turntable(self) -> bool:
        """Whether the turntable plays."""
        return self.animator.turntable

    @turntable.setter
    def turntable(self, playing: bool) -> None:
        self.animator.turntable = bool(playing)

    @property
    def views(self) -> dict[int, Orbit]:
        """The views stored by number key."""
        return self.animator.views

    @property
    def source(self) -> Path | None:
        """The scene file watched for live reload (None: none)."""
        return self.watcher.path

    # -- scene -----------------------------------------------------------------------------------------
    def _is_2d(self) -> bool:
        return self.scene.is_2d

    def _scene_up(self) -> np.ndarray:
        """The scene camera's up vector (default +y)."""
        return np.asarray(self.scene.camera.data.get("up", (0.0, 1.0, 0.0)), dtype=np.float64)

    def _up(self) -> np.ndarray:
        """The turntable axis: the scene's up vector (3D), the view axis of a 2D figure."""
        if self._is_2d():
            return np.array([0.0, 0.0, 1.0])
        return self._scene_up()

    def _aspect(self) -> float:
        w, h = self.framebuffer_size
        return w / h if w > 0 and h > 0 else 1.0

    def _home_orbit(self) -> Orbit:
        w, h = self.framebuffer_size
        return Orbit.from_camera(self.scene.resolve_camera(max(w, 1), max(h, 1)))

    def _fitted(self, orbit: Orbit) -> Orbit:
        return orbit.fitted(self.scene.sample_points(), self._aspect())

    def preset_view(self, number: int) -> Orbit | None:
        """The default view of number key ``number`` (1: home, 2-7: see
        :data:`~renderer.viewer.animator.PRESET_VIEWS`), fitted; None for the others."""
        if number == 1:
            return self._home_orbit()
        if number not in PRESET_VIEWS:
            return None
        _, (azimuth, elevation) = PRESET_VIEWS[number]
        return self._fitted(preset_orbit(self.orbit, self._scene_up(), azimuth, elevation))

    def _replace_renderer(self, scene: Scene, pipeline: str) -> None:
        """Draw ``scene`` with ``pipeline`` from the next frame (its GPU resources built before the old ones go)."""
        renderer = SceneRenderer(self.ctx, scene, pipeline)
        self.renderer.release()
        self.renderer = renderer
        self._drawn = False
        self.dirty = True

    def load_scene(self, scene: Scene) -> None:
        """Show ``scene`` instead (live reload), keeping the camera, the pipeline and the stored views."""
        self._replace_renderer(scene, self.pipeline)
        self.scene = scene
        self.editor = Editor(scene)
        self.picked = None
        self._point_drag = self._drag_pending = False
        self._camera_drag = None

    def check_reload(self) -> bool:
        """Reload the scene file if it changed on disk; True when a new scene is shown.

        A file that fails to load (bad JSON, a validation error, a missing
        file mid-save) prints the error and leaves the last good scene on
        screen; the same file state is not retried until it changes again.
        """
        return self._show_reloaded(self.watcher.check())

    def _reload_failed(self, error: Exception) -> None:
        self.say(f"reload failed, keeping the last good scene: {error}")

    def _show_reloaded(self, scene: Scene | None) -> bool:
        if scene is None:
            return False
        if self.editor.unsaved:
            self.say("the scene file changed on disk: unsaved edits are replaced by the file")
        self.load_scene(scene)
        self.say(f"reloaded {self.source}")
        return True

    def set_pipeline(self, name: str) -> None:
        """Draw with pipeline ``name`` from now on (the scene's GPU resources are rebuilt for it)."""
        self._replace_renderer(self.scene, name)
        self.pipeline = name

    def next_pipeline(self) -> str:
        names = available_pipelines()
        following = names[(names.index(self.pipeline) + 1) % len(names)] if self.pipeline in names else names[0]
        self.set_pipeline(following)
        return following

    # -- views -------------------------------------------------------------------------------------------
    def go_to(self, orbit: Orbit) -> None:
        """Move the camera to ``orbit`` with a slerp transition of
        :data:`~renderer.viewer.animator.TRANSITION_SECONDS`."""
        self.animator.go_to(orbit, self.clock())
        self.dirty = True

    def fit(self) -> None:
        self.go_to(self._fitted(self.orbit))

    def reset(self) -> None:
        self.home = self._home_orbit()
        self.animator.jump(self.home)
        self.dirty = True

    @property
    def animating(self) -> bool:
        return self.animator.moving or self._drag_pending

    # -- input handlers --------------------------------------------------------------------------------
    def on_window_size(self, width: int, height: int) -> None:
        """The window's size in window units changed (cursor coordinates use these units)."""
        self.window_size = (int(width), int(height))
        self.dirty = True

    def on_resize(self, width: int, height: int) -> None:
        """The window's framebuffer size in pixels changed: frames are drawn at this size from now on."""
        self.framebuffer_size = (int(width), int(height))
        self.dirty = True

    def on_cursor_pos(self, x: float, y: float) -> None:
        self.cursor = (float(x), float(y))
        if self._camera_drag is not None:
            self.orbit = self._camera_drag.at(*self.cursor_pixel, *self.framebuffer_size)
        elif self._point_drag:
            self._drag_pending = True
        else:
            return
        self._moved = self.dirty = True

    def on_mouse_button(self, button: int, action: int, mods: int) -> None:
        if action == glfw.PRESS and self._camera_drag is None and not self._point_drag:
            self._button = button
            self.animator.stop()
            gesture = self.mouse.command(button, mods)
            if gesture == "add_point":
                self._add_point()
            elif gesture == "grab":
                self._grab()
            elif gesture == "pick_curve":
                self.pick()
            elif gesture == "pan":
                self._camera_drag = CameraDrag("pan", self.cursor_pixel, self.orbit)
        elif action == glfw.RELEASE and button == self._button:
            if self._point_drag:
                self._apply_drag()
                self.editor.end_drag()
            self._button = self._camera_drag = None
            self._point_drag = False

    def _grab(self) -> None:
        """Left press: drag the shown control point under the cursor, else orbit (3D) or pan (2D)."""
        camera, size, pixel = self.camera(), self.framebuffer_size, self.cursor_pixel
        ref = self.editor.pick(camera, size, *pixel, PICK_RADIUS * max(self.pixel_ratio))
        if ref is None:
            self._camera_drag = CameraDrag("pan" if self._is_2d() else "orbit", pixel, self.orbit)
            return
        self.editor.begin_drag(ref, camera, size, *pixel)
        self._point_drag = True
        self._last_edit_error = None
        obj = self.scene.objects[ref.object_index]
        self.say(f"selected point {ref.index} of {obj.path} ({obj.kind})")

    def pick(self) -> CurvePick | None:
        """Ctrl+click: mark the curve point nearest the cursor on screen (within :data:`CURVE_PICK_RADIUS`)
        and its tangent (:mod:`renderer.viewer.picking`); away from every curve, clear the mark."""
        self.picked = pick_curve(self.scene, self.camera(), self.framebuffer_size, *self.cursor_pixel,
                                 CURVE_PICK_RADIUS * max(self.pixel_ratio))
        show_pick(self.scene, self.picked)
        self.say(self._pick_text() if self.picked is not None else "pick: no curve near the cursor")
        self._last_title = -math.inf  # the title shows the pick from the next frame
        self.dirty = True
        return self.picked

    def _pick_text(self) -> str:
        pick = self.picked
        obj = self.scene.objects[pick.object_index]
        where = f" curve {pick.curve_index}" if len(obj.curves()) > 1 else ""
        return f"picked {obj.path}{where} ({obj.kind}) t = {pick.t:.6g}"

    def on_scroll(self, dx: float, dy: float) -> None:
        """Scroll ``dy`` steps (positive: away from the user) zooms toward the cursor by :data:`ZOOM_STEP` each."""
        if dy == 0:
            return
        self.animator.stop()
        width, height = self.framebuffer_size
        self.orbit = self.orbit.zoomed(ZOOM_STEP ** dy, *self.cursor_pixel, width, height)
        self._moved = self.dirty = True

    def on_key(self, key: int, scancode: int, action: int, mods: int) -> None:
        command = self.keys.command(key, action, mods)
        if command is not None:
            self.run_command(command)

    # -- commands -----------------------------------------------------------------------------------------
    def run_command(self, command: Command) -> None:
        """Do what a key asks (the command names of :data:`~renderer.viewer.controls.KEYS`)."""
        self.COMMANDS[command.name](self, command.argument)

    def _restyle(self, toggle) -> None:
        self.say(toggle(self.scene))
        self.dirty = True

    def _go_to_view(self, number: int) -> None:
        orbit = self.views.get(number) or self.preset_view(number)
        if orbit is None:
            self.say(f"view {number} is empty; Ctrl+{number} stores the current view there")
            return
        name = "stored" if number in self.views else ("home" if number == 1 else PRESET_VIEWS[number][0])
        self.say(f"view {number}: {name}")
        self.go_to(orbit)

    def _store_view(self, number: int) -> None:
        self.animator.store(number)
        self.say(f"view {number} stored")

    def _screenshot_key(self) -> None:
        try:
            self.say(f"screenshot -> {self.save_screenshot()}")
        except (OSError, ValueError) as exc:
            self.say(f"screenshot failed: {exc}")

    def _toggle_turntable(self) -> None:
        self.say(f"turntable {'playing' if self.animator.toggle_turntable() else 'paused'}")

    #: Command name -> handler(viewer, argument).
    COMMANDS = {
        "restyle": _restyle,
        "view": _go_to_view,
        "store_view": _store_view,
        "screenshot": lambda viewer, _: viewer._screenshot_key(),
        "turntable": lambda viewer, _: viewer._toggle_turntable(),
        "next_pipeline": lambda viewer, _: viewer.say(f"pipeline: {viewer.next_pipeline()}"),
        "remove": lambda viewer, _: viewer._edit(viewer._remove),
        "undo": lambda viewer, _: viewer._edit(viewer._undo),
        "save": lambda viewer, _: viewer.save(),
        "fit": lambda viewer, _: viewer.fit(),
        "reset": lambda viewer, _: viewer.reset(),
        "help": lambda viewer, _: viewer.say(HELP.rstrip()),
        "quit": lambda viewer, _: glfw.set_window_should_close(viewer.window, True),
    }

    def _edit(self, action) -> None:
        try:
            message = action()
        except EditError as exc:
            self.say(f"edit: {exc}")
            return
        self.say(message)
        self.dirty = True

    def _add_point(self) -> None:
        def add():
            ref = self.editor.add_point(self.camera(), self.framebuffer_size, *self.cursor_pixel)
            return f"added point {ref.index} to {self.scene.objects[ref.object_index].path}"

        self._edit(add)

    def _remove(self) -> str:
        ref = self.editor.remove_selected()
        return f"removed point {ref.index} of {self.scene.objects[ref.object_index].path}"

    def _undo(self) -> str:
        return f"undid the last edit of {self.scene.objects[self.editor.undo()].path}"

    def _apply_drag(self) -> None:
        if not self._drag_pending:
            return
        self._drag_pending = False
        try:
            self.editor.drag_to(self.camera(), self.framebuffer_size, *self.cursor_pixel)
        except EditError as exc:
            message = str(exc)
            if message != self._last_edit_error:  # once per drag, not once per frame
                self.say(f"edit: {message}")
                self._last_edit_error = message
            return
        self.dirty = True

    def save(self) -> Path | None:
        """Write the scene with its edits (Ctrl+S) to the scene file, or to ``<name>.json`` for a built-in
        example or patch file; the written file is then the one watched for reload."""
        path = self.save_path or Path.cwd() / f"{self.name}.json"
        try:
            self.editor.save(path)
        except (OSError, ValueError) as exc:
            self.say(f"save failed: {exc}")
            return None
        self.save_path = path
        self.watcher.watch(path)
        self.say(f"saved {path}")
        return path

    # -- frames --------------------------------------------------------------------------------------------
    def step(self) -> bool:
        """Advance one frame: reload check, animations, pending drag; draw if anything changed.

        Returns True when a frame was drawn (False when idle: nothing to redraw).
        """
        if self._closed:
            return False
        now = self.clock()
        self._show_reloaded(self.watcher.poll(now))
        if self.animator.advance(now, self._up()):
            self.dirty = True
        moving = self._moved or self._drag_pending or self.animator.moving
        self._moved = False
        self._apply_drag()
        if self.quality.refine_due(moving, now):
            self.dirty = True  # the motion stopped: draw the frame again at full quality
        if not self.dirty:
            return False
        return self.draw(motion=self.quality.is_motion(moving))

    @property
    def motion_quality(self) -> bool:
        """Whether frames of a moving view are motion frames (:mod:`renderer.viewer.quality`)."""
        return self.quality.enabled

    @property
    def _last_frame_motion(self) -> bool:
        return self.quality.last_motion

    def _frame_quality(self, motion: bool):
        """Samples (the scene's, clamped to the driver's maximum as ``renderer.render`` clamps them) and
        tolerance of a frame."""
        settings = self.scene.settings
        return self.quality.quality(settings.samples, settings.tolerance_px, self.ctx.max_samples, motion)

    def _target_for(self, size: tuple[int, int], samples: int) -> RenderTarget:
        target = self._targets.get(samples)
        if target is None or target.size != size:
            for old in self._targets.values():
                if old.size != size:
                    old.release()
            self._targets = {k: t for k, t in self._targets.items() if t.size == size}
            target = self._targets[samples] = RenderTarget(self.ctx, size, samples)
        return target

    def draw(self, motion: bool = False) -> bool:
        """Draw the scene into the window now (and refresh the title); False when minimized (no pixels).

        ``motion``: a motion frame of a moving view (:mod:`renderer.viewer.quality`).
        """
        size = tuple(self.framebuffer_size)
        self.dirty = False
        if size[0] <= 0 or size[1] <= 0:
            return False
        start = time.perf_counter()
        quality = self._frame_quality(motion)
        target = self._target_for(size, quality.samples)
        self.renderer.draw(self.camera(), target.fbo, size, tolerance_px=quality.tolerance_px, wait_for_counts=False)
        self._drawn = True
        self.quality.drawn(motion, self.clock())
        self.ctx.copy_framebuffer(self.ctx.screen, target.resolved())
        glfw.swap_buffers(self.window)
        end = time.perf_counter()
        self.frame_seconds = end - start
        self.frames += 1
        self._frame_seconds.append(self.frame_seconds)
        if end - self._last_title >= TITLE_INTERVAL:
            self._last_title = end
            glfw.set_window_title(self.window, self.title())
        return True

    @property
    def fps(self) -> float:
        """Frames per second the last frames took to draw: ``1 / mean(frame seconds)`` over up to
        :data:`FPS_WINDOW` frames (0 before the first). Frames are drawn only on change, so this is the
        rate while something moves, not a count of idle redraws."""
        if not self._frame_seconds:
            return 0.0
        return len(self._frame_seconds) / sum(self._frame_seconds)

    @property
    def stats(self):
        """What the last frame drew (:class:`~renderer.pipelines.counters.DrawStats`), ``None`` before the first.
        Frames do not wait for their GPU counts; asking for them here does (the title asks every
        :data:`TITLE_INTERVAL` seconds)."""
        return self.renderer.counted_stats() if self._drawn else None

    def title(self) -> str:
        counts = self.stats.summary() if self.stats is not None else "nothing drawn yet"
        settings = self.scene.settings
        moving = ""
        if self.motion_quality:
            coarser = "" if settings.uniform_level_in_use is not None else \
                f"{motion_tolerance(settings.tolerance_px):g} px, "
            moving = f" ({coarser}{MOTION_SAMPLES} sample while moving)"
        picked = f" — {self._pick_text()}" if self.picked is not None else ""
        return (f"curvepatch view — {self.name} — {self.fps:.1f} fps ({self.frame_seconds * 1e3:.1f} ms/frame) — "
                f"{counts} — {self.pipeline} — {settings.describe_tessellation()}{moving}{picked}")

    def last_frame(self) -> np.ndarray:
        """The pixels of the last frame drawn, as shown (a motion frame while the view moved),
        ``(H, W, 4)`` uint8 top row first."""
        target = self._targets.get(self._frame_quality(self.quality.last_motion).samples)
        if target is None:
            raise ValueError("last_frame: no frame has been drawn yet")
        return self._pixels(target)

    def _pixels(self, target: RenderTarget) -> np.ndarray:
        image = target.read(target.size)[::-1].copy()
        if self.scene.background.transparent:
            image = unpremultiply(image)
        return image

    def screenshot(self) -> np.ndarray:
        """The pixels on screen at full quality, ``(H, W, 4)`` uint8 top row first (as
        :func:`renderer.render` returns them); a frame of a moving view is redrawn at full quality first."""
        size = tuple(self.framebuffer_size)
        samples = self._frame_quality(False).samples
        target = self._targets.get(samples)
        if self.dirty or self.quality.last_motion or target is None or target.size != size:
            if not self.draw():
                raise ValueError("screenshot: the window is minimized (0 pixels); restore it first")
            target = self._targets[samples]
        return self._pixels(target)

    def save_screenshot(self, path: str | os.PathLike | None = None) -> Path:
        """Write :meth:`screenshot` as a PNG to ``path`` (default: the viewer's screenshot path, else
        ``<name>-N.png`` numbered in the current directory)."""
        if path is None:
            path = self.screenshot_path
        if path is None:
            self._screenshots += 1
            path = Path.cwd() / f"{self.name}-{self._screenshots}.png"
            while path.exists():
                self._screenshots += 1
                path = Path.cwd() / f"{self.name}-{self._screenshots}.png"
        return save_png(self.screenshot(), path)

    # -- loops ------------------------------------------------------------------------------------------------
    def run(self) -> None:
        """The interactive loop until the window closes: wait for events when idle (at most until the next
        reload check or full-quality redraw), poll while animating."""
        while not self.should_close:
            self.step()
            if self.animating or self.dirty:
                glfw.poll_events()
            else:
                wait = self.watcher.interval
                refine = self.quality.seconds_to_refine(self.clock())
                if refine is not None:
                    wait = min(wait, refine)
                glfw.wait_events_timeout(max(wait, 1e-3))

    def run_frames(self, count: int, progress=None) -> list[float]:
        """Draw ``count`` frames, each one redrawn (scripted use, benchmarks); returns their seconds.
        ``progress`` (a :class:`~renderer.output.progress.ProgressBar`) counts the frames drawn."""
        seconds = []
        for done in range(1, count + 1):
            glfw.poll_events()
            if self.should_close:
                break
            self.dirty = True
            self.step()
            seconds.append(self.frame_seconds)
            if progress is not None:
                progress.update(done, count)
        return seconds

    def close(self) -> None:
        """Release the scene's GPU resources, the framebuffers, the GL context and the window."""
        if self._closed:
            return
        self._closed = True
        self.make_current()
        self.renderer.release()
        for target in self._targets.values():
            target.release()
        self._targets = {}
        self.ctx.release()  # destroys the window with its context

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
