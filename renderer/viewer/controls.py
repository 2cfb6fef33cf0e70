"""The viewer's controls: which key and mouse button does what, and the help text made from the same tables.
No GL, no window (``glfw`` is imported for its key, button and modifier constants only).

:data:`KEYS` binds keys to :class:`Command` names (with an argument: the
display toggle to apply, the number of a view key) and :class:`KeyMap`
answers a GLFW key event with the command to run; the window runs it.
:data:`MOUSE` binds buttons to gestures the same way (:class:`MouseMap`).
:func:`help_text` (``H`` in the viewer) lists both tables, so the help
always says what the keys do. :class:`CameraDrag` turns a drag of the
cursor into the camera it leaves (arcball orbit or pan).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial
from typing import Any

import glfw

from curvepatch.renderer.scene.scene import PIPELINES
from curvepatch.renderer.viewer import display
from curvepatch.renderer.viewer.animator import PRESET_VIEWS
from curvepatch.renderer.viewer.arcball import Orbit, drag_rotation, sphere_point

#: Modifier bits that count as Ctrl (Cmd on macOS reports SUPER).
CONTROL_MODS = glfw.MOD_CONTROL | glfw.MOD_SUPER


@dataclass(frozen=True)
class Command:
    """What an input asks the viewer to do: the command ``name`` and its ``argument`` (None for most)."""

    name: str
    argument: Any = None


@dataclass(frozen=True)
class KeyBinding:
    """Keys that run one command.

    ``keys`` maps each GLFW key code to the command's argument for it.
    ``control``: the binding needs Ctrl (or Cmd) held; a binding without it
    answers whether or not Ctrl is held, unless a Ctrl binding claims the key.
    ``repeat``: it also runs on the key's auto-repeat while held. ``label``
    and ``help`` are its line of :func:`help_text`.
    """

    label: str
    help: str
    command: str
    keys: Mapping[int, Any]
    control: bool = False
    repeat: bool = False


def _keys(*codes: int, argument: Any = None) -> dict[int, Any]:
    return {code: argument for code in codes}


def _preset_names() -> str:
    return ", ".join(f"{number} {name}" for number, (name, _) in PRESET_VIEWS.items())


#: The viewer's keys, in the order of the help.
KEYS = (
    KeyBinding("W", "wireframe", "restyle", _keys(glfw.KEY_W, argument=display.toggle_wireframe)),
    KeyBinding("C", "control points/polygon/net", "restyle", _keys(glfw.KEY_C, argument=display.toggle_control)),
    KeyBinding("N", "curvature combs / normal shading", "restyle", _keys(glfw.KEY_N, argument=display.toggle_normals)),
    KeyBinding("Z", f"surface shading: {' -> '.join(display.SHADING_CYCLE)}", "restyle",
               _keys(glfw.KEY_Z, argument=display.cycle_shading)),
    KeyBinding("A", "adaptive (tolerance in pixels) / uniform (uniform level) tessellation", "restyle",
               _keys(glfw.KEY_A, argument=display.toggle_tessellation)),
    KeyBinding("+", "finer: halve the tolerance, or double the uniform level", "restyle",
               _keys(glfw.KEY_EQUAL, glfw.KEY_KP_ADD, argument=partial(display.refine, finer=True)), repeat=True),
    KeyBinding("-", "coarser: double the tolerance, or halve the uniform level", "restyle",
               _keys(glfw.KEY_MINUS, glfw.KEY_KP_SUBTRACT, argument=partial(display.refine, finer=False)),
               repeat=True),
    KeyBinding("P", f"next pipeline ({', '.join(PIPELINES)})", "next_pipeline", _keys(glfw.KEY_P)),
    KeyBinding("S", "screenshot PNG", "screenshot", _keys(glfw.KEY_S)),
    KeyBinding("Delete/Backspace", "remove the selected control point", "remove",
               _keys(glfw.KEY_DELETE, glfw.KEY_BACKSPACE)),
    KeyBinding("Ctrl+Z", "undo the last edit", "undo", _keys(glfw.KEY_Z), control=True),
    KeyBinding("Ctrl+S", "save the scene JSON", "save", _keys(glfw.KEY_S), control=True),
    KeyBinding("F", "fit the scene", "fit", _keys(glfw.KEY_F)),
    KeyBinding("R", "reset the view", "reset", _keys(glfw.KEY_R)),
    KeyBinding("1-9", f"go to the view stored in that key; defaults: 1 home, {_preset_names()}", "view",
               {glfw.KEY_0 + number: number for number in range(1, 10)}),
    KeyBinding("Ctrl+1-9", "store the current view in that number key", "store_view",
               {glfw.KEY_0 + number: number for number in range(1, 10)}, control=True),
    KeyBinding("Space", "play/pause the turntable", "turntable", _keys(glfw.KEY_SPACE)),
    KeyBinding("H", "this help", "help", _keys(glfw.KEY_H)),
    KeyBinding("Esc/Q", "quit", "quit", _keys(glfw.KEY_ESCAPE, glfw.KEY_Q)),
)


class KeyMap:
    """Key events -> :class:`Command`, by the table ``bindings`` (default :data:`KEYS`).

    Raises ValueError when two bindings of the same ``control`` claim one key.
    """

    def __init__(self, bindings=KEYS):
        self.bindings = tuple(bindings)
        self._plain: dict[int, tuple[KeyBinding, Any]] = {}
        self._control: dict[int, tuple[KeyBinding, Any]] = {}
        for binding in self.bindings:
            table = self._control if binding.control else self._plain
            for key, argument in binding.keys.items():
                if key in table:
                    raise ValueError(f"bindings: key {key} is bound twice, to {table[key][0].label!r} and "
                                     f"{binding.label!r}; give one of them another key")
                table[key] = (binding, argument)

    def command(self, key: int, action: int, mods: int) -> Command | None:
        """The command of GLFW key event ``(key, action, mods)``; None for a release, an unbound key or a
        repeat of a key that does not repeat."""
        if action not in (glfw.PRESS, glfw.REPEAT):
            return None
        found = (self._control.get(key) if mods & CONTROL_MODS else None) or self._plain.get(key)
        if found is None:
            return None
        binding, argument = found
        if action == glfw.REPEAT and not binding.repeat:
            return None
        return Command(binding.command, argument)


@dataclass(frozen=True)
class MouseBinding:
    """Mouse ``buttons`` (GLFW button codes; none: the scroll wheel) that start the gesture ``command``;
    ``shift`` / ``control``: only with Shift / Ctrl (or Cmd) held (it then takes precedence over the
    binding without)."""

    label: str
    help: str
    command: str
    buttons: tuple[int, ...] = ()
    shift: bool = False
    control: bool = False


#: The viewer's mouse gestures, in the order of the help. "grab" picks a shown control point under the
#: cursor to drag, else orbits (3D scenes) or pans (2D scenes).
MOUSE = (
    MouseBinding("left drag", "orbit (3D scenes) / pan (2D scenes); on a shown control point: move it", "grab",
                 (glfw.MOUSE_BUTTON_LEFT,)),
    MouseBinding("right/middle drag", "pan", "pan", (glfw.MOUSE_BUTTON_RIGHT, glfw.MOUSE_BUTTON_MIDDLE)),
    MouseBinding("scroll", "zoom toward the cursor", "zoom"),
    MouseBinding("shift+click", "add a control point to the nearest shown curve", "add_point",
                 (glfw.MOUSE_BUTTON_LEFT,), shift=True),
    MouseBinding("ctrl+click", "pick the nearest curve point: mark it and its tangent, t in the title "
                 "(away from curves: clear)", "pick_curve", (glfw.MOUSE_BUTTON_LEFT,), control=True),
)


class MouseMap:
    """Button presses -> gesture names, by the table ``bindings`` (default :data:`MOUSE`)."""

    def __init__(self, bindings=MOUSE):
        self.bindings = tuple(bindings)

    def command(self, button: int, mods: int) -> str | None:
        """The gesture a press of ``button`` with modifier bits ``mods`` starts, None for an unbound button."""
        shift, control = bool(mods & glfw.MOD_SHIFT), bool(mods & CONTROL_MODS)
        candidates = [b for b in self.bindings
                      if button in b.buttons and (shift or not b.shift) and (control or not b.control)]
        candidates.sort(key=lambda b: -(b.shift + b.control))  # the binding needing the most modifiers first
        return candidates[0].command if candidates else None


def help_text(keys=KEYS, mouse=MOUSE) -> str:
    """The help ``H`` prints: one line per mouse gesture and key binding, labels in one column."""
    rows = [(b.label, b.help) for b in mouse] + [(b.label, b.help) for b in keys]
    width = max(len(label) for label, _ in rows)
    return "curvepatch view: mouse and keys\n" + "".join(f"  {label:<{width}}  {text}\n" for label, text in rows)


HELP = help_text()


@dataclass(frozen=True)
class CameraDrag:
    """A camera drag in progress: ``mode`` ``"orbit"`` (arcball) or ``"pan"``, pressed at framebuffer pixel
    ``start`` ``(x, y)`` (origin top-left) when the camera was ``orbit``."""

    mode: str
    start: tuple[float, float]
    orbit: Orbit

    def __post_init__(self):
        if self.mode not in ("orbit", "pan"):
            raise ValueError(f"mode: expected 'orbit' or 'pan', got {self.mode!r}")

    def at(self, x: float, y: float, width: int, height: int) -> Orbit:
        """The camera with the cursor at pixel ``(x, y)`` of a ``width`` x ``height`` framebuffer: the press
        orbit turned by the arcball rotation from ``start`` to ``(x, y)``, or panned by their difference. It
        depends only on where the cursor is, not on the path it took."""
        x0, y0 = self.start
        if self.mode == "orbit":
            return self.orbit.rotated(drag_rotation(sphere_point(x0, y0, width, height),
                                                    sphere_point(x, y, width, height)))
        return self.orbit.panned(x - x0, y - y0, height)
