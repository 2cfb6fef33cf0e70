"""Scenes: objects with styles, a camera, lights, a background and render settings; JSON load/save.

A scene file is one JSON object (documented with an example per object kind
in ``docs/scene-format.md``)::

    {"version": 1,
     "camera": {...}, "lights": [...], "background": {...}, "settings": {...},
     "objects": [{"type": "bezier", "control_points": [[0, 0], [1, 2], [2, 0]],
                  "style": {"color": "blue", "width": 3}}, ...]}

Loading is strict: every value is validated where it is read, and an error
names the JSON path and what was expected
(``objects[3].control_points[2]: expected 3 numbers, got 2``); unknown keys
are errors with a did-you-mean; NaN and infinities are refused. Errors raised
by a geometry constructor are re-raised with the object's path in front.

Object kinds live in one table, :data:`renderer.scene.kinds.OBJECT_KINDS`:
kind name -> the keys it takes (each with its reader), the constructor that
builds the geometry from the validated values, what it draws as and what
the overlays and the viewer may do with it. A scene keeps each object's validated JSON
parameters, so :meth:`Scene.save` writes back exactly what was loaded (file
paths, the keys marked :attr:`Key.file_path`, re-expressed relative to the new file's directory).
"""

from __future__ import annotations

import functools
import json
import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from curvepatch import geometry
from curvepatch.geometry.files import read_text, write_atomic
from curvepatch.geometry.validation import GeometryError

from curvepatch.renderer.scene import fields
from curvepatch.renderer.scene.camera import CameraSpec
from curvepatch.renderer.scene.fields import SceneError
from curvepatch.renderer.scene.legend import Legend
from curvepatch.renderer.scene.kinds import (CURVE, CURVES, OBJECT_KINDS, SURFACE, Key, LoadContext, ObjectKind,
                                             register)
from curvepatch.renderer.scene.styles import (AUTO_COLORS, DEFAULT_LIGHTS, PAPER, PALETTE, Background, CurveStyle, DirectionalLight, Label,
                     SurfaceStyle, parse_color, parse_lights)

#: Version of the scene format this code reads and writes.
FORMAT_VERSION = 1

PIPELINES = ("tessellation", "compute", "cpu")
#: ``settings.tessellation``: levels from the pixel tolerance, or one uniform level everywhere.
TESSELLATION_MODES = ("adaptive", "uniform")
#: Largest ``settings.uniform_level`` (segments per curve piece or patch edge).
MAX_UNIFORM_LEVEL = 256
SAMPLE_COUNTS = (1, 2, 4, 8)
#: Largest image side accepted (pixels); larger sides are refused naming this limit.
MAX_IMAGE_SIDE = 32768
#: Most objects one scene may hold: each is validated and drawn on its own.
MAX_OBJECTS = 10_000
#: Largest magnitude of a world coordinate (:data:`fields.MAX_COORDINATE`: objects after their transform,
#: and the camera's points).
MAX_COORDINATE = fields.MAX_COORDINATE
#: Smallest non-zero extent (longest side of its box) of an object in the world: float32 squares of smaller
#: differences underflow (a single point, extent 0, is drawn as a dot).
MIN_EXTENT = 1e-18


COMMON_KEYS = ("type", "name", "label", "style", "transform", "visible")
#: The keys of a kind's point list (its control polygon), read from a geometry object given in Python.
POINT_KEYS = ("control_points", "points")


# -- transforms ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Transform:
    """``model = T(translate) . Rz . Ry . Rx . S(scale)`` (Euler angles in degrees, applied x, y, z)."""

    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotate_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    @classmethod
    def from_json(cls, value: Any, path: str) -> "Transform":
        data = fields.mapping(value, path, ("translate", "rotate_deg", "scale"))
        translate = (0.0, 0.0, 0.0)
        if "translate" in data:
            t = fields.point(data["translate"], fields.join(path, "translate"), (2, 3))
            translate = (float(t[0]), float(t[1]), float(t[2]) if t.size == 3 else 0.0)
        rotate = (0.0, 0.0, 0.0)
        if "rotate_deg" in data:
            rotate = tuple(fields.numbers_list(data["rotate_deg"], fields.join(path, "rotate_deg"), length=3,
                                          what="angles [x, y, z] in degrees").tolist())
        scale = (1.0, 1.0, 1.0)
        if "scale" in data:
            value = data["scale"]
            if isinstance(value, (list, tuple)):
                s = fields.numbers_list(value, fields.join(path, "scale"), length=3)
                if np.any(s == 0):
                    raise SceneError(f"{path}.scale: factors must be non-zero, got {s.tolist()}")
                scale = tuple(s.tolist())
            else:
                s = fields.number(value, fields.join(path, "scale"))
                if s == 0:
                    raise SceneError(f"{path}.scale: must be non-zero")
                scale = (s, s, s)
        return cls(translate, rotate, scale)  # type: ignore[arg-type]

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if any(self.translate):
            out["translate"] = list(self.translate)
        if any(self.rotate_deg):
            out["rotate_deg"] = list(self.rotate_deg)
        if self.scale != (1.0, 1.0, 1.0):
            s = self.scale
            out["scale"] = s[0] if s[0] == s[1] == s[2] else list(s)
        return out

    def matrix(self) -> np.ndarray:
        """The 4x4 model matrix (float64, read-only: computed once per transform, which is immutable)."""
        return self._matrix

    @functools.cached_property
    def _matrix(self) -> np.ndarray:
        rx, ry, rz = (math.radians(a) for a in self.rotate_deg)
        cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
        rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        m = np.eye(4)
        m[:3, :3] = rot_z @ rot_y @ rot_x @ np.diag(self.scale)
        m[:3, 3] = self.translate
        m.flags.writeable = False
        return m

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Transform points ``(N, 2 or 3)`` -> ``(N, 3)`` (2D points get z = 0)."""
        points = np.asarray(points, dtype=np.float64)
        if points.shape[-1] == 2:
            points = np.concatenate([points, np.zeros(points.shape[:-1] + (1,))], axis=-1)
        m = self.matrix()
        return points @ m[:3, :3].T + m[:3, 3]


# -- scene objects -------------------------------------------------------------------------------

@dataclass
class SceneObject:
    """One drawable: its kind, validated JSON parameters, geometry, style and placement.

    ``params`` holds the kind's keys exactly as validated (JSON-compatible);
    ``geometry`` is what the kind's constructor built from them. Change a
    parameter with :meth:`update` (the viewer's control-point edits), which
    rebuilds the geometry and bumps :attr:`revision` so GPU resources know
    to refresh their buffers.
    """

    kind: str
    params: dict[str, Any]
    geometry: Any
    style: CurveStyle | SurfaceStyle
    style_json: dict[str, Any] = field(default_factory=dict)
    name: str | None = None
    #: The caption drawn under the object (``label`` in the file, kept as written in ``label_json``).
    label: Label | None = None
    label_json: Any = None
    transform: Transform = field(default_factory=Transform)
    visible: bool = True
    revision: int = 0
    path: str = "objects[?]"
    context: LoadContext | None = None
    #: Built from a geometry object given in Python (:func:`geometry_object`): no scene-file parameters.
    python_object: bool = False
    _patch_cache: tuple | None = field(default=None, repr=False, compare=False)

    def __repr__(self) -> str:
        name = f" {self.name!r}" if self.name is not None else ""
        given = f", a Python {type(self.geometry).__name__}" if self.python_object else ""
        hidden = ", hidden" if not self.visible else ""
        return f"<SceneObject {self.path}: {self.kind}{name} ({self.category}{given}{hidden})>"

    def _refuse_python_object(self, action: str) -> None:
        if self.python_object:
            raise SceneError(f"{self.path}: this {self.kind} was given as a Python {type(self.geometry).__name__}, "
                             f"which has no scene-file parameters to {action}; add it as a dictionary "
                             f"({{'type': '{self.kind}', ...}}) instead")

    @property
    def object_kind(self) -> ObjectKind:
        """This object's row of the kinds table (:data:`renderer.scene.kinds.OBJECT_KINDS`)."""
        return OBJECT_KINDS[self.kind]

    @property
    def category(self) -> str:
        """What the object draws as: ``"curve"``, ``"curves"`` (a curve family) or ``"surface"``."""
        return self.object_kind.category

    @property
    def is_curve(self) -> bool:
        return self.category in (CURVE, CURVES)

    @property
    def family(self) -> geometry.CurveFamily | None:
        """The :class:`geometry.CurveFamily` this object draws (category ``"curves"``), else None."""
        return self.geometry if self.category == CURVES else None

    def curves(self) -> list:
        """The curves this object draws (one or a few for a curve kind, every member of a family)."""
        if not self.is_curve:
            raise TypeError(f"{self.path}: a {self.kind} is a surface, not curves")
        return self.object_kind.curves(self.geometry)

    def control_polygon(self) -> np.ndarray | None:
        """The points ``(N, d)`` its control polygon joins (:attr:`ObjectKind.polygon`), or None."""
        return self.object_kind.polygon(self.params, self.geometry)

    def patches(self) -> list:
        """The surface as Bezier patches (exact ``to_bezier()``, computed once per revision), in a stable order."""
        if self.category != SURFACE:
            raise TypeError(f"{self.path}: a {self.kind} is not a surface")
        cached = self._patch_cache
        if cached is None or cached[0] != self.revision:
            cached = (self.revision, list(self.geometry.to_bezier()))
            self._patch_cache = cached
        return cached[1]

    @property
    def dimension(self) -> int:
        """2 for a planar curve object (drawn in the z = 0 plane), else 3."""
        if self.family is not None:
            return int(self.family.dimension)
        if self.is_curve:
            return max(int(c.dimension) for c in self.curves())
        return 3

    def update(self, **params) -> None:
        """Replace some of the kind's parameters (raw JSON values, e.g. ``control_points``), revalidate them
        like a loaded file and rebuild the geometry; bumps :attr:`revision`.

        Only the geometry changes: the style as resolved (its automatic
        palette colour, and display changes such as a viewer's toggles), the
        name, the transform and the visibility stay as they are.
        """
        self._refuse_python_object("update")
        kind = self.object_kind
        merged = {**{k: fields.to_json(v) for k, v in self.params.items()}, **{k: fields.to_json(v) for k, v in params.items()}}
        data = fields.mapping(merged, self.path, kind.keys, required=kind.required)
        params, built = read_reporting(kind, data, self.path, self.context or LoadContext(Path.cwd()))
        previous = self.params, self.geometry
        self.params, self.geometry = params, built
        try:
            self.sample_points()  # the coordinate limit, before anything draws the new geometry
        except SceneError:
            self.params, self.geometry = previous
            raise
        self.revision += 1

    def sample_points(self, count: int = 64) -> np.ndarray:
        """World-space points on the object ``(N, 3)`` (for framing and bounds); a SceneError naming the
        object when one is not finite or exceeds :data:`MAX_COORDINATE` in magnitude."""
        with np.errstate(over="ignore", invalid="ignore"):
            points = self._sample_points(count)
        largest = float(np.max(np.abs(points))) if points.size else 0.0
        if not largest <= MAX_COORDINATE:
            reason = "are not finite" if not math.isfinite(largest) else f"reach {largest:.3g}"
            raise SceneError(f"{self.path}: its world coordinates (after the transform) {reason}, beyond the "
                             f"limit of {MAX_COORDINATE:g}; scale the scene down")
        extent = float(np.max(points.max(axis=0) - points.min(axis=0))) if points.size else 0.0
        if 0.0 < extent < MIN_EXTENT:  # the longest side of its box
            raise SceneError(f"{self.path}: its world extent (after the transform) is {extent:.3g}, below the "
                             f"limit of {MIN_EXTENT:g} that float32 resolves; scale the scene up")
        return points

    def _sample_points(self, count: int) -> np.ndarray:
        if self.family is not None:
            return self.transform.apply(self.family.frame_points())
        if self.is_curve:
            curves = self.curves()
            per_curve = max(4, count if len(curves) < 64 else 8)
            pts = [c.sample(per_curve) for c in curves]
            style = self.style
            if style.control_polygon is not None or style.control_points is not None:
                polygon = self.control_polygon()
                if polygon is not None:
                    pts.append(polygon)
            return np.concatenate([self.transform.apply(p) for p in pts])
        patches = self.patches()
        per_patch = max(3, int(math.sqrt(max(count * 8 // max(len(patches), 1), 9))))
        grids = [np.asarray(p.grid(per_patch, per_patch)).reshape(-1, 3) for p in patches]
        if self.style.control_net is not None or self.style.control_points is not None:
            grids.extend(np.asarray(p.control_net, dtype=np.float64).reshape(-1, 3) for p in patches)
        return self.transform.apply(np.concatenate(grids))

    def to_json(self, base_dir: Path | None = None) -> dict[str, Any]:
        """The object as it appears in a scene file (file paths relative to ``base_dir``)."""
        self._refuse_python_object("save")
        out: dict[str, Any] = {"type": self.kind}
        if self.name is not None:
            out["name"] = self.name
        if self.label_json is not None:
            out["label"] = self.label_json
        keys = self.object_kind.keys
        for key, value in self.params.items():
            if keys[key].file_path and base_dir is not None and self.context is not None:
                value = _relative_path(self.context.base_dir / value, base_dir)
            out[key] = fields.to_json(value)
        transform = self.transform.to_json()
        if transform:
            out["transform"] = transform
        if self.style_json:
            out["style"] = self.style_json
        if not self.visible:
            out["visible"] = False
        return out


def _relative_path(target: Path, base_dir: Path) -> str:
    try:
        return os.path.relpath(os.path.abspath(target), os.path.abspath(base_dir))
    except ValueError:  # different drives (Windows)
        return str(os.path.abspath(target))


def _color_index(index: int):
    return parse_color(AUTO_COLORS[index % len(AUTO_COLORS)], "palette")


def build_object(value: Any, path: str, context: LoadContext, index: int) -> SceneObject:
    """Validate one object of a scene file and build its geometry; ``index`` (its place in the scene)
    picks the palette colour of an object without an explicit one."""
    if not isinstance(value, Mapping):
        raise SceneError(f"{path}: expected an object with a 'type', got {fields._kind(value)}")
    if "type" not in value:
        raise SceneError(f"{path}: missing 'type' (one of: {', '.join(OBJECT_KINDS)})")
    kind_name = fields.string(value["type"], fields.join(path, "type"), OBJECT_KINDS)
    kind = OBJECT_KINDS[kind_name]
    data = fields.mapping(value, path, (*COMMON_KEYS, *kind.keys), required=kind.required)
    params, built = read_reporting(kind, data, path, context)
    return _dressed(kind_name, params, built, data, path, context, index)


def geometry_object(value: Any, path: str, context: LoadContext, index: int,
                    options: Mapping[str, Any] | None = None) -> SceneObject:
    """A scene object drawing the geometry object ``value`` itself (a curve, patch, surface, patch set or
    hair strands), as the first kind of :data:`OBJECT_KINDS` made of its class; ``options`` holds the
    common keys (``name``, ``label``, ``style``, ``transform``, ``visible``) as in a scene file. Such an
    object has no scene-file form: :meth:`SceneObject.to_json` and :meth:`SceneObject.update` refuse it."""
    kind_name = kind_of(value, path)
    data = fields.mapping(fields.to_json(dict(options or {})), path, COMMON_KEYS[1:])
    # The point list of a kind that takes one is the same-named property of its geometry (the control
    # polygon the overlays draw).
    params = {key: np.asarray(getattr(value, key), dtype=np.float64) for key in POINT_KEYS
              if key in OBJECT_KINDS[kind_name].keys}
    return _dressed(kind_name, params, value, data, path, context, index, python_object=True)


def kind_of(value: Any, path: str = "object") -> str:
    """The name of the first kind of :data:`OBJECT_KINDS` whose geometry classes (:attr:`ObjectKind.geometry`)
    include ``value``'s class; SceneError naming ``path`` and the classes a scene takes when none does."""
    for name, kind in OBJECT_KINDS.items():
        if isinstance(value, kind.geometry):
            return name
    raise SceneError(f"{path}: expected a scene-object dictionary (with a 'type') or a geometry object "
                     f"({', '.join(geometry_class_names())}), got {type(value).__name__}")


def geometry_class_names() -> list[str]:
    """Names of the geometry classes the kinds table is made of, in table order, each once."""
    names: dict[str, None] = {}
    for kind in OBJECT_KINDS.values():
        classes = kind.geometry if isinstance(kind.geometry, tuple) else (kind.geometry,)
        names.update(dict.fromkeys(c.__name__ for c in classes))
    return list(names)


def read_reporting(kind: ObjectKind, data: Mapping, path: str, context: LoadContext) -> tuple[dict[str, Any], Any]:
    """:meth:`ObjectKind.read`, re-issuing each :class:`geometry.ConvergenceWarning` of the constructor with
    the object's JSON ``path`` in front (``objects[2]: KappaCurve: stopped unconverged ...``)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", geometry.ConvergenceWarning)
        result = kind.read(data, path, context)
    for warning in caught:
        if issubclass(warning.category, geometry.ConvergenceWarning):
            warnings.warn(f"{path}: {warning.message}", geometry.ConvergenceWarning, stacklevel=3)
        else:
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
    return result


def _dressed(kind_name: str, params: dict[str, Any], built: Any, data: Mapping, path: str, context: LoadContext,
             index: int, python_object: bool = False) -> SceneObject:
    """The scene object of ``built`` with the common keys of ``data`` (style, transform, name, label,
    visible) validated; ``index`` picks the palette colour of an object without an explicit one."""
    kind = OBJECT_KINDS[kind_name]
    style_value = data.get("style", {})
    if isinstance(style_value, Mapping) and style_value.get("construction") not in (None, False) \
            and not kind.construction:
        drawn_for = ", ".join(f"'{name}'" for name, row in OBJECT_KINDS.items() if row.construction)
        raise SceneError(f"{path}.style.construction: de Casteljau's construction is drawn for {drawn_for} "
                         f"objects only, not '{kind_name}'")
    auto = _color_index(index)
    if kind.category == SURFACE:
        style = SurfaceStyle.from_json(style_value, fields.join(path, "style"), _surface_auto_color(index))
    else:
        strands = kind.category == CURVES  # many thin lit strands by default
        style = CurveStyle.from_json(style_value, fields.join(path, "style"),
                                     parse_color("#6B4A32", "palette") if strands else auto,
                                     "hair" if strands else "flat", 1.5 if strands else 3.0, 0.35 if strands else 0.0)
    transform = Transform.from_json(data["transform"], fields.join(path, "transform")) if "transform" in data \
        else Transform()
    name = fields.string(data["name"], fields.join(path, "name")) if "name" in data else None
    label = Label.from_json(data["label"], fields.join(path, "label")) if "label" in data else None
    visible = fields.boolean(data["visible"], fields.join(path, "visible")) if "visible" in data else True
    obj = SceneObject(kind=kind_name, params=params, geometry=built, style=style,
                      style_json=fields.to_json(dict(style_value)) if style_value else {}, name=name, label=label,
                      label_json=fields.to_json(data["label"]) if "label" in data else None,
                      transform=transform, visible=visible, path=path, context=context,
                      python_object=python_object)
    obj.sample_points()  # refuses coordinates beyond MAX_COORDINATE before anything is drawn
    return obj


def _surface_auto_color(index: int):
    """Surfaces default to softer, slightly desaturated palette tones (they are large areas)."""
    from curvepatch.renderer.scene.styles import mix

    return mix(_color_index(index), parse_color("porcelain", "palette"), 0.25)


# -- settings -------------------------------------------------------------------------------

@dataclass(frozen=True)
class RenderSettings:
    """Defaults for :func:`renderer.render`; arguments given to ``render`` win over these.

    ``tessellation``: ``"adaptive"`` (default) chooses each primitive's
    levels from ``tolerance_px``, the maximum distance in pixels between the
    drawn polyline/mesh and the exact curve/surface. ``"uniform"`` gives
    every curve piece (Bezier piece, hair span, expression curve) and every
    patch edge ``uniform_level`` segments, whatever its size on screen (the
    same counts in every pipeline; levels above the driver's cap split into
    ``S`` sub-domains that share the count exactly, see
    :func:`renderer.gpu.levels.uniform_starts`).
    """

    width: int = 1280
    height: int = 800
    samples: int = 4
    pipeline: str = "tessellation"
    tolerance_px: float = 0.5
    tessellation: str = "adaptive"
    uniform_level: int = 16

    KEYS = ("width", "height", "samples", "pipeline", "tolerance_px", "tessellation", "uniform_level")

    @property
    def uniform_level_in_use(self) -> int | None:
        """``uniform_level`` in uniform mode, ``None`` in adaptive mode."""
        return self.uniform_level if self.tessellation == "uniform" else None

    def describe_tessellation(self) -> str:
        """``"adaptive tessellation, 0.5 px"`` or ``"uniform tessellation, level 16"`` (messages, the viewer's title)."""
        if self.tessellation == "uniform":
            return f"uniform tessellation, level {self.uniform_level}"
        return f"adaptive tessellation, {self.tolerance_px:g} px"

    @classmethod
    def from_json(cls, value: Any, path: str = "settings") -> tuple["RenderSettings", dict[str, Any]]:
        data = fields.mapping(value, path, cls.KEYS)
        clean: dict[str, Any] = {}
        for key in ("width", "height"):
            if key in data:
                clean[key] = image_side(data[key], fields.join(path, key))
        if "samples" in data:
            clean["samples"] = sample_count(data["samples"], fields.join(path, "samples"))
        if "pipeline" in data:
            clean["pipeline"] = fields.string(data["pipeline"], fields.join(path, "pipeline"), PIPELINES)
        if "tolerance_px" in data:
            clean["tolerance_px"] = fields.number(data["tolerance_px"], fields.join(path, "tolerance_px"),
                                             minimum=0.01, maximum=16.0)
        if "tessellation" in data:
            clean["tessellation"] = fields.string(data["tessellation"], fields.join(path, "tessellation"), TESSELLATION_MODES)
        if "uniform_level" in data:
            clean["uniform_level"] = uniform_level(data["uniform_level"], fields.join(path, "uniform_level"))
        return cls(**clean), clean


def require_scene(scene: Any, name: str = "scene") -> "Scene":
    """``scene`` when it is a :class:`Scene`, else a TypeError naming ``name``."""
    if not isinstance(scene, Scene):
        raise TypeError(f"{name}: expected a Scene (Scene.load, Scene.from_json or Scene().add), "
                        f"got {type(scene).__name__}")
    return scene


def uniform_level(value: Any, name: str) -> int:
    """Segments per curve piece / patch edge in uniform mode: an integer in ``[1, MAX_UNIFORM_LEVEL]``."""
    return fields.integer(value, name, minimum=1, maximum=MAX_UNIFORM_LEVEL)


def image_side(value: Any, name: str) -> int:
    """An image width or height: an integer in ``[1, MAX_IMAGE_SIDE]``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (
            isinstance(value, float) and not (math.isfinite(value) and value.is_integer())):
        raise SceneError(f"{name}: expected a whole number of pixels, got {value!r}")
    side = int(value)
    if side <= 0:
        raise SceneError(f"{name}: must be at least 1 pixel, got {side}")
    if side > MAX_IMAGE_SIDE:
        raise SceneError(f"{name}: {side} px exceeds the limit of {MAX_IMAGE_SIDE} px per side")
    return side


def sample_count(value: Any, name: str) -> int:
    """MSAA samples per pixel: one of 1, 2, 4, 8."""
    if isinstance(value, bool) or not isinstance(value, int) or value not in SAMPLE_COUNTS:
        raise SceneError(f"{name}: expected one of {', '.join(map(str, SAMPLE_COUNTS))} samples, got {value!r}")
    return value


# -- the scene ---------------------------------------------------------------------------------

SCENE_KEYS = ("version", "title", "camera", "lights", "background", "settings", "legend", "objects")


class Scene:
    """Objects, camera, lights, background and render settings.

    Build one with :meth:`load` / :meth:`from_json`, or from Python:
    ``Scene([curve, teapot])`` and :meth:`add` take geometry objects (curves,
    patches, surfaces, patch sets, hair strands) as well as the file format's
    object dictionaries, validated the same way, with styles as keyword
    arguments: ``scene.add(curve, color="crimson", width=3)``.

    ``objects``: geometry objects, object dictionaries or :class:`SceneObject`;
    ``camera``, ``lights``, ``background``, ``settings`` and ``legend`` take
    the file format's JSON values (``settings={"width": 800}``, ``legend=True``)
    or the parsed objects. ``legend``: a colour bar with the value range for
    every surface shaded ``"curvature"`` or ``"zebra"`` (:mod:`renderer.scene.legend`).
    """

    def __init__(self, objects=(), camera: CameraSpec | Mapping | None = None,
                 lights: tuple[DirectionalLight, ...] | list | None = None, background: Background | Any = None,
                 settings: RenderSettings | Mapping | None = None, title: str | None = None,
                 base_dir: Path | str | None = None, legend: Legend | bool | Mapping | None = None):
        self.context = LoadContext(Path(base_dir) if base_dir is not None else Path.cwd())
        self.objects: list[SceneObject] = []
        self._lights_json: list | None = None
        self._background_json: Any = None
        self._settings_json: dict[str, Any] = {}
        self._legend_json: Any = None
        if legend is not None and not isinstance(legend, Legend):
            self._legend_json = fields.to_json(legend)
            legend = Legend.from_json(self._legend_json, "legend")
        #: The legend drawn with the image (:class:`renderer.scene.legend.Legend`), or None (the default).
        self.legend: Legend | None = legend
        if camera is not None and not isinstance(camera, CameraSpec):
            camera = CameraSpec.from_json(fields.to_json(camera), "camera")
        if lights is not None and not all(isinstance(light, DirectionalLight) for light in lights):
            self._lights_json = fields.to_json(list(lights))
            lights = parse_lights(self._lights_json, "lights")
        if background is not None and not isinstance(background, Background):
            self._background_json = fields.to_json(background)
            background = Background.from_json(self._background_json, "background")
        if settings is not None and not isinstance(settings, RenderSettings):
            settings, self._settings_json = RenderSettings.from_json(fields.to_json(settings), "settings")
        self.camera = camera if camera is not None else CameraSpec({})
        self.lights = tuple(lights) if lights is not None else DEFAULT_LIGHTS
        self._background = background
        self.settings = settings if settings is not None else RenderSettings()
        self.title = title
        self.source: Path | None = None
        for item in objects:
            if isinstance(item, SceneObject):
                self.objects.append(item)
            else:
                self.add(item)

    def __repr__(self) -> str:
        title = f"{self.title!r}, " if self.title is not None else ""
        shown = ", ".join(f"{o.kind} {o.name!r}" if o.name is not None else o.kind for o in self.objects[:6])
        more = f", ... {len(self.objects) - 6} more" if len(self.objects) > 6 else ""
        settings = self.settings
        dimension = "2D" if self.is_2d else "3D"
        source = f", from {str(self.source)!r}" if self.source is not None else ""
        return (f"<Scene {title}{fields.plural(len(self.objects), 'object')} [{shown}{more}], {dimension}, "
                f"{settings.width}x{settings.height}, {settings.pipeline} pipeline, "
                f"{settings.describe_tessellation()}{source}>")

    # -- building -----------------------------------------------------------------------------
    def add(self, spec: Any, **options) -> SceneObject:
        """Append an object; returns it.

        ``spec``: a scene-file object dictionary (``{"type": "bezier", ...}``)
        or a geometry object (a curve, patch, surface, patch set or hair
        strands; its kind is the first row of the kinds table made of its
        class). ``options``: ``name``, ``label``, ``transform``, ``visible``
        and ``style`` as in a scene file; every other keyword is a style key
        (``color="crimson", width=3``, over ``style``'s), validated like the
        file's.
        """
        index = len(self.objects)
        path = f"objects[{index}]"
        if not isinstance(spec, Mapping):
            try:
                kind_of(spec, path)
            except SceneError as exc:
                raise TypeError(f"spec: {exc}") from None
        if index >= MAX_OBJECTS:
            raise SceneError(f"objects: a scene holds at most {MAX_OBJECTS} objects")
        if "type" in options:
            raise TypeError("type: give the kind in the object dictionary (or pass a geometry object), "
                            "not as a keyword")
        common = {key: value for key, value in options.items() if key in COMMON_KEYS}
        style = {key: value for key, value in options.items() if key not in COMMON_KEYS}
        if isinstance(spec, Mapping):
            fields.check_nesting(spec, path)
            common = {**spec, **common}
        if style:
            given = common.get("style") or {}
            common["style"] = {**given, **style} if isinstance(given, Mapping) else given
        if isinstance(spec, Mapping):
            obj = build_object(fields.to_json(common), path, self.context, index)
        else:
            obj = geometry_object(spec, path, self.context, index, common)
        self.objects.append(obj)
        return obj

    @property
    def background(self) -> Background:
        """The background; scenes of only 2D curves default to plain paper, others to a gradient."""
        if self._background is not None:
            return self._background
        return PAPER if self.is_2d else Background()

    @background.setter
    def background(self, value: Background) -> None:
        self._background = value

    @property
    def is_2d(self) -> bool:
        """True when every object is a planar (2D) curve: the camera is then orthographic, top down."""
        return bool(self.objects) and all(o.is_curve and o.dimension == 2 and not any(o.transform.rotate_deg)
                                          for o in self.objects)

    def visible_objects(self) -> list[SceneObject]:
        return [o for o in self.objects if o.visible]

    def sample_points(self) -> np.ndarray:
        """World points spread over every visible object ``(N, 3)`` (framing, bounds)."""
        objects = self.visible_objects()
        if not objects:
            return np.zeros((0, 3))
        try:
            return np.concatenate([o.sample_points() for o in objects])
        except SceneError as exc:
            raise SceneError(f"{self.source}: {exc}" if self.source is not None else str(exc)) from None

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned box ``(lo, hi)`` of the sampled visible geometry."""
        pts = self.sample_points()
        if pts.size == 0:
            raise SceneError("scene: has no visible objects")
        return pts.min(axis=0), pts.max(axis=0)

    def resolve_camera(self, width: int, height: int):
        """The concrete :class:`Camera` for an image of ``width`` x ``height``; a SceneError starts with the
        scene file when there is one."""
        points = self.sample_points()
        try:
            return self.camera.resolve(points, width / height, self.is_2d)
        except SceneError as exc:
            raise SceneError(f"{self.source}: {exc}" if self.source is not None else str(exc)) from None

    # -- JSON ---------------------------------------------------------------------------------
    @classmethod
    def from_json(cls, data: Any, base_dir: Path | str | None = None, source: str = "scene") -> "Scene":
        """Build a scene from parsed JSON; relative paths resolve against ``base_dir``."""
        top = fields.mapping(data, "", SCENE_KEYS, required=("objects",))
        # The limits first, before anything is read (checking the nesting walks every list).
        if isinstance(top["objects"], (list, tuple)) and len(top["objects"]) > MAX_OBJECTS:
            raise SceneError(f"objects: {len(top['objects'])} objects exceed the limit of {MAX_OBJECTS} per scene")
        fields.check_nesting(top)
        if "version" in top:
            version = fields.integer(top["version"], "version")
            if version != FORMAT_VERSION:
                raise SceneError(f"version: this curvepatch reads scene format {FORMAT_VERSION}, got {version}")
        scene = cls(base_dir=base_dir)
        if "title" in top:
            scene.title = fields.string(top["title"], "title")
        if "camera" in top:
            scene.camera = CameraSpec.from_json(top["camera"], "camera")
        if "lights" in top:
            scene.lights = parse_lights(top["lights"], "lights")
            scene._lights_json = fields.to_json(top["lights"])
        if "background" in top:
            scene._background = Background.from_json(top["background"], "background")
            scene._background_json = fields.to_json(top["background"])
        if "settings" in top:
            scene.settings, scene._settings_json = RenderSettings.from_json(top["settings"], "settings")
        if "legend" in top:
            scene.legend = Legend.from_json(top["legend"], "legend")
            scene._legend_json = fields.to_json(top["legend"])
        objects = top["objects"]
        if not isinstance(objects, (list, tuple)):
            raise SceneError(f"objects: expected a list of objects, got {fields._kind(objects)}")
        for i, item in enumerate(objects):
            scene.objects.append(build_object(item, f"objects[{i}]", scene.context, i))
        return scene

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Scene":
        """Read a scene file; errors start with the file name and the JSON path."""
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"path: expected a scene file path (str or os.PathLike), got {type(path).__name__}")
        path = Path(path)
        try:
            text = read_text(path, "scene")
        except GeometryError as exc:
            raise SceneError(str(exc)) from None
        return cls.loads(text, base_dir=path.parent, source=str(path))

    @classmethod
    def loads(cls, text: str, base_dir: Path | str | None = None, source: str = "scene") -> "Scene":
        """Parse scene JSON text (``source`` names it in errors)."""
        if not isinstance(text, str):
            raise TypeError(f"text: expected the scene's JSON text (str), got {type(text).__name__}")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SceneError(f"{source}: line {exc.lineno} column {exc.colno}: invalid JSON ({exc.msg})") from None
        except ValueError as exc:  # a number of more digits than Python converts
            raise SceneError(f"{source}: invalid JSON ({str(exc).split(';')[0]})") from None
        except RecursionError:  # the parser recurses per level: far deeper than the format's limit
            raise SceneError(f"{source}: lists and objects nest deeper than {fields.MAX_NESTING_DEPTH} levels "
                             "(the limit of the scene format)") from None
        try:
            scene = cls.from_json(data, base_dir=base_dir, source=source)
        except SceneError as exc:
            raise SceneError(f"{source}: {exc}") from None
        scene.source = Path(source) if source != "scene" else None
        return scene

    def to_json(self, base_dir: Path | str | None = None) -> dict[str, Any]:
        """The scene as a JSON-compatible dict (paths relative to ``base_dir``)."""
        base = Path(base_dir) if base_dir is not None else None
        out: dict[str, Any] = {"version": FORMAT_VERSION}
        if self.title is not None:
            out["title"] = self.title
        camera = self.camera.to_json()
        if camera:
            out["camera"] = camera
        if self._lights_json is not None:
            out["lights"] = self._lights_json
        if self._background_json is not None:
            out["background"] = self._background_json
        if self._settings_json:
            out["settings"] = self._settings_json
        if self.legend is not None or self._legend_json is not None:
            kept = self._legend_json is not None and Legend.from_json(self._legend_json) == self.legend
            out["legend"] = self._legend_json if kept else (self.legend.to_json() or True) if self.legend else False
        out["objects"] = [o.to_json(base) for o in self.objects]
        return out

    def save(self, path: str | os.PathLike) -> None:
        """Write the scene as JSON, atomically (temp file + rename)."""
        path = Path(path)
        text = json.dumps(self.to_json(path.parent), indent=2) + "\n"
        write_atomic(path, text.encode("utf-8"))


__all__ = ["Scene", "SceneObject", "SceneError", "ObjectKind", "Key", "OBJECT_KINDS", "LoadContext", "CURVE", "CURVES",
           "SURFACE", "Transform", "RenderSettings",
           "MAX_IMAGE_SIDE", "MAX_UNIFORM_LEVEL", "TESSELLATION_MODES", "PALETTE", "register", "build_object"]
