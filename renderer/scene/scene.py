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

Object kinds live in one table, :data:`OBJECT_KINDS`: kind name -> the keys
it takes (each with its reader) and the constructor that builds the geometry
from the validated values. A scene keeps each object's validated JSON
parameters, so :meth:`Scene.save` writes back exactly what was loaded (patch
file paths re-expressed relative to the new file's directory).
"""

from __future__ import annotations

import functools
import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from curvepatch import geometry
from curvepatch.geometry.files import write_atomic

from curvepatch.renderer.scene import fields
from curvepatch.renderer.scene.camera import CameraSpec
from curvepatch.renderer.scene.fields import SceneError
from curvepatch.renderer.scene.styles import (AUTO_COLORS, DEFAULT_LIGHTS, PAPER, PALETTE, Background, CurveStyle, DirectionalLight, Label,
                     SurfaceStyle, parse_color, parse_lights)

#: Version of the scene format this code reads and writes.
FORMAT_VERSION = 1

#: What an object draws as: one curve, a family of curves (strands), or a surface (Bezier patches).
CURVE, CURVES, SURFACE = "curve", "curves", "surface"

PIPELINES = ("tessellation", "compute", "cpu")
#: ``settings.tessellation``: levels from the pixel tolerance, or one fixed level everywhere.
TESSELLATION_MODES = ("adaptive", "uniform")
#: Largest ``settings.uniform_level`` (segments per curve piece or patch edge).
MAX_UNIFORM_LEVEL = 256
SAMPLE_COUNTS = (1, 2, 4, 8)
#: Largest image side accepted (pixels); larger sides are refused naming this limit.
MAX_IMAGE_SIDE = 32768


# -- object kinds --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Key:
    """One key of an object kind: ``read(value, path, context) -> value`` and whether it is required."""

    read: Callable[[Any, str, "LoadContext"], Any]
    required: bool = False
    doc: str = ""


@dataclass(frozen=True)
class ObjectKind:
    """An object type of the scene format: its keys, its category and its geometry constructor.

    ``build(params, context)`` receives the validated values (numpy arrays
    for point data) of the keys present and returns the geometry: a
    :class:`geometry.Curve` (category ``"curve"``), a list of curves
    (``"curves"``) or a surface (``"surface"``: anything with ``to_bezier()``
    patches, or a :class:`geometry.PatchSet`, or a list of patches).
    """

    name: str
    category: str
    keys: Mapping[str, Key]
    build: Callable[[dict[str, Any], "LoadContext"], Any]
    doc: str


@dataclass
class LoadContext:
    """Where a scene is being read from: relative paths resolve against ``base_dir``."""

    base_dir: Path


def _points(min_count=1, dimensions=(2, 3)):
    return lambda v, p, c: fields.points(v, p, min_count, dimensions)


def _point(dimensions=(2, 3)):
    return lambda v, p, c: fields.point(v, p, dimensions)


def _numbers(min_length=0):
    return lambda v, p, c: fields.numbers_list(v, p, min_length=min_length)


def _number(**bounds):
    return lambda v, p, c: fields.number(v, p, **bounds)


def _integer(**bounds):
    return lambda v, p, c: fields.integer(v, p, **bounds)


def _boolean(v, p, c):
    return fields.boolean(v, p)


def _string(choices=None):
    return lambda v, p, c: fields.string(v, p, choices)


def _net(dimensions=(3,)):
    return lambda v, p, c: fields.point_grid(v, p, 1, 1, dimensions)


def _bezier(params, context):
    return geometry.BezierCurve(params["control_points"], params.get("weights"))


def _hermite(params, context):
    return geometry.HermiteCurve(params["p0"], params["p1"], params["m0"], params["m1"])


def _hermite_spline(params, context):
    return geometry.HermiteSpline(params["points"], params["tangents"], params.get("knots"))


def _parameterization(value, path, context):
    """``"uniform"``, ``"chordal"``, ``"centripetal"`` or a number alpha in [0, 1]."""
    if isinstance(value, str):
        return fields.string(value, path, ("uniform", "centripetal", "chordal"))
    return fields.number(value, path, minimum=0.0, maximum=1.0)


def _catmull_rom(params, context):
    return geometry.CatmullRomSpline(params["points"], params.get("parameterization", "centripetal"),
                                     closed=params.get("closed", False),
                                     endpoints=params.get("endpoints", "extrapolate"))


def _bspline(params, context):
    degree = params.get("degree", 3)
    if params.get("closed", False):
        if "knots" in params:
            raise SceneError("knots: a closed B-spline uses uniform periodic knots; remove 'knots' or 'closed'")
        return geometry.periodic_bspline(params["control_points"], degree, params.get("weights"))
    return geometry.BSplineCurve(params["control_points"], params.get("knots"), degree, params.get("weights"))


def _interpolating_spline(params, context):
    return geometry.interpolating_bspline(params["points"], params.get("end_conditions", "natural"),
                                          params.get("parameterization", "chordal"), params.get("tangents"))


def _circle(params, context):
    if params.get("form", "bezier") == "nurbs":
        return geometry.nurbs_circle(params["center"], params["radius"], params.get("normal"))
    return geometry.circle(params["center"], params["radius"], params.get("normal"))


def _arc(params, context):
    start, end = math.radians(params["start_deg"]), math.radians(params["end_deg"])
    if params.get("form", "bezier") == "nurbs":
        return geometry.nurbs_arc(params["center"], params["radius"], start, end, params.get("normal"))
    return geometry.circular_arc(params["center"], params["radius"], start, end, params.get("normal"))


def _constant(value, path, context):
    """A number or a constant expression string such as ``"2*pi"``."""
    if isinstance(value, str):
        return value
    return fields.number(value, path)


def _domain(value, path, context):
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise SceneError(f'{path}: expected [lo, hi] (numbers or constant expressions like "2*pi")')
    return [_constant(v, fields.join(path, i), context) for i, v in enumerate(value)]


def _expression(value, path, context):
    return fields.string(value, path)


def _parameters(value, path, context):
    data = fields.mapping(value, path, value.keys() if isinstance(value, Mapping) else ())
    return {key: _constant(v, fields.join(path, key), context) for key, v in data.items()}


def _parametric(params, context):
    if "preset" in params:
        for key in ("x", "y", "z", "domain"):
            if key in params:
                raise SceneError(f"{key}: a preset defines its own expressions; remove '{key}' or 'preset'")
        return geometry.ParametricCurve.preset(params["preset"], **params.get("parameters", {}))
    if "parameters" in params:
        raise SceneError("parameters: only with 'preset'")
    for key in ("x", "y"):
        if key not in params:
            raise SceneError(f"missing required key {key!r} (or give a 'preset')")
    return geometry.ParametricCurve(params["x"], params["y"], params.get("z"),
                                    params.get("domain", [0.0, 2.0 * math.pi]))


def _choice(*choices):
    return lambda v, p, c: fields.string(v, p, choices)


OBJECT_KINDS: dict[str, ObjectKind] = {}


def register(kind: ObjectKind) -> ObjectKind:
    """Add an object kind to the scene format."""
    OBJECT_KINDS[kind.name] = kind
    return kind


_FORM = Key(_choice("bezier", "nurbs"), doc='"bezier" (rational quadratic pieces, default) or "nurbs"')

register(ObjectKind(
    "bezier", CURVE,
    {"control_points": Key(_points(2), True, "control points [[x, y(, z)], ...]; degree = count - 1"),
     "weights": Key(_numbers(), doc="one weight per control point: a rational Bezier curve")},
    _bezier, "A Bezier curve of any degree, rational when weights are given."))
register(ObjectKind(
    "hermite", CURVE,
    {"p0": Key(_point(), True, "start point"), "p1": Key(_point(), True, "end point"),
     "m0": Key(_point(), True, "start tangent"), "m1": Key(_point(), True, "end tangent")},
    _hermite, "A cubic Hermite curve from end points and end tangents."))
register(ObjectKind(
    "hermite_spline", CURVE,
    {"points": Key(_points(2), True, "points the spline passes through"),
     "tangents": Key(_points(2), True, "one tangent per point"),
     "knots": Key(_numbers(2), doc="increasing parameter per point (default 0, 1, 2, ...)")},
    _hermite_spline, "A C1 piecewise cubic Hermite spline."))
register(ObjectKind(
    "catmull_rom", CURVE,
    {"points": Key(_points(2), True, "points the spline passes through"),
     "parameterization": Key(_parameterization, doc='"centripetal" (default), "chordal", "uniform" or alpha'),
     "closed": Key(_boolean, doc="wrap around to the first point"),
     "endpoints": Key(_choice("extrapolate", "guide"), doc='"extrapolate" (default) or "guide"')},
    _catmull_rom, "A Catmull-Rom spline (Barry-Goldman pyramid) on uniform/chordal/centripetal knots."))
register(ObjectKind(
    "bspline", CURVE,
    {"control_points": Key(_points(2), True, "control points"),
     "degree": Key(_integer(minimum=1, maximum=15), doc="polynomial degree (default 3)"),
     "knots": Key(_numbers(2), doc="non-decreasing knot vector of length n + degree + 2 (default clamped uniform)"),
     "weights": Key(_numbers(), doc="one positive weight per control point: NURBS"),
     "closed": Key(_boolean, doc="periodic: the control polygon is a closed loop")},
    _bspline, "A B-spline or NURBS curve of any degree."))
register(ObjectKind(
    "interpolating_spline", CURVE,
    {"points": Key(_points(2), True, "points the C2 cubic passes through"),
     "end_conditions": Key(_choice("natural", "clamped", "not-a-knot"),
                           doc='"natural" (default), "clamped" or "not-a-knot"'),
     "parameterization": Key(_parameterization, doc='"chordal" (default), "centripetal", "uniform" or alpha'),
     "tangents": Key(_points(2), doc="clamped ends: [start tangent, end tangent]")},
    _interpolating_spline, "The C2 cubic B-spline through points (natural, clamped or not-a-knot ends)."))
register(ObjectKind(
    "circle", CURVE,
    {"center": Key(_point(), True, "centre"), "radius": Key(_number(positive=True), True, "radius"),
     "normal": Key(_point((3,)), doc="plane normal for a 3D centre (default +z)"), "form": _FORM},
    _circle, "An exact circle: four rational quadratic quarter arcs, or the 9-point NURBS circle."))
register(ObjectKind(
    "arc", CURVE,
    {"center": Key(_point(), True, "centre"), "radius": Key(_number(positive=True), True, "radius"),
     "start_deg": Key(_number(), True, "start angle in degrees"),
     "end_deg": Key(_number(), True, "end angle in degrees (smaller than the start: clockwise)"),
     "normal": Key(_point((3,)), doc="plane normal for a 3D centre (default +z)"), "form": _FORM},
    _arc, "An exact circular arc, in rational quadratic pieces of at most 90 degrees."))
register(ObjectKind(
    "parametric", CURVE,
    {"x": Key(_expression, doc='expression in t, e.g. "t - sin(t)"'), "y": Key(_expression, doc="expression in t"),
     "z": Key(_expression, doc="expression in t (a 3D curve)"),
     "domain": Key(_domain, doc='[lo, hi], numbers or constants like "2*pi" (default [0, 2*pi])'),
     "preset": Key(_choice("cycloid", "circle", "ellipse", "lissajous", "helix", "epicycloid"),
                   doc="a named curve instead of x/y/z"),
     "parameters": Key(_parameters, doc='the preset\'s parameters, e.g. {"a": 2}')},
    _parametric, "A curve (x(t), y(t)[, z(t)]) from expressions, or a named preset."))

def _kappa(params, context):
    return geometry.KappaCurve(params["points"], closed=params.get("closed", False))


def _net_weights(v, p, c):
    return fields.number_rows(v, p)


def _bezier_patch(params, context):
    return geometry.BezierPatch(params["control_net"], params.get("weights"))


def _bspline_surface(params, context):
    return geometry.BSplineSurface(params["control_net"], params["knots_u"], params["knots_v"],
                                   params.get("degree_u", 3), params.get("degree_v", 3), params.get("weights"))


def _patch_set(params, context):
    return geometry.PatchSet.load(context.base_dir / params["path"])


def _file_path(value, path, context):
    text = fields.string(value, path)
    if not text:
        raise SceneError(f"{path}: expected a file path, got an empty string")
    return text


def _model(params, context):
    return geometry.demo_model(params["model"])


def _sphere(params, context):
    return geometry.nurbs_sphere(params.get("center", (0.0, 0.0, 0.0)), params.get("radius", 1.0))


def _torus(params, context):
    return geometry.nurbs_torus(params.get("center", (0.0, 0.0, 0.0)), params.get("major_radius", 1.0),
                                params.get("minor_radius", 0.25))


def _cylinder(params, context):
    return geometry.nurbs_cylinder(params.get("base_center", (0.0, 0.0, 0.0)), params.get("radius", 1.0),
                                   params.get("height", 1.0), params.get("axis", (0.0, 0.0, 1.0)))


register(ObjectKind(
    "kappa", CURVE,
    {"points": Key(_points(3, (2,)), True, "2D points; the curve's curvature maxima sit on them"),
     "closed": Key(_boolean, doc="a closed loop")},
    _kappa, "A kappa-curve (Yan et al. 2017): quadratic pieces with curvature maxima at the points."))
register(ObjectKind(
    "bezier_patch", SURFACE,
    {"control_net": Key(_net(), True, "(m+1) rows of (n+1) 3D points; [i][j] goes with b_i(u) b_j(v)"),
     "weights": Key(_net_weights, doc="(m+1) x (n+1) positive weights: a rational patch")},
    _bezier_patch, "A tensor-product Bezier patch of any degree, rational with weights."))
register(ObjectKind(
    "bspline_surface", SURFACE,
    {"control_net": Key(_net(), True, "grid of 3D control points"),
     "knots_u": Key(_numbers(2), True, "knot vector along u (rows)"),
     "knots_v": Key(_numbers(2), True, "knot vector along v (columns)"),
     "degree_u": Key(_integer(minimum=1, maximum=7), doc="degree along u (default 3)"),
     "degree_v": Key(_integer(minimum=1, maximum=7), doc="degree along v (default 3)"),
     "weights": Key(_net_weights, doc="positive weights, one per control point: NURBS")},
    _bspline_surface, "A B-spline or NURBS surface."))
register(ObjectKind(
    "patch_set", SURFACE,
    {"path": Key(_file_path, True, "patch file in the teapot text format, relative to the scene file")},
    _patch_set, "Bicubic patches from a file in the classic teapot text format."))
register(ObjectKind(
    "model", SURFACE,
    {"model": Key(_choice("sphere", "torus", "vase", "wave"), True, "which procedural demo model")},
    _model, "A procedural demo model: exact NURBS sphere and torus, a revolved vase, a bicubic wave sheet."))
register(ObjectKind(
    "sphere", SURFACE,
    {"center": Key(_point((3,)), doc="centre (default origin)"),
     "radius": Key(_number(positive=True), doc="radius (default 1)")},
    _sphere, "An exact NURBS sphere."))
register(ObjectKind(
    "torus", SURFACE,
    {"center": Key(_point((3,)), doc="centre (default origin)"),
     "major_radius": Key(_number(positive=True), doc="distance from the centre to the tube's axis (default 1)"),
     "minor_radius": Key(_number(positive=True), doc="tube radius (default 0.25)")},
    _torus, "An exact NURBS torus about z."))
register(ObjectKind(
    "cylinder", SURFACE,
    {"base_center": Key(_point((3,)), doc="centre of the base circle (default origin)"),
     "radius": Key(_number(positive=True), doc="radius (default 1)"),
     "height": Key(_number(positive=True), doc="height along the axis (default 1)"),
     "axis": Key(_point((3,)), doc="axis direction (default +z)")},
    _cylinder, "An exact NURBS cylinder (open ends)."))

def _hair(params, context):
    options = {key: params[key] for key in ("points_per_strand", "surface", "radius", "cap_angle", "length",
                                            "length_variation", "gravity", "curl", "curl_turns", "wander",
                                            "parameterization", "seed") if key in params}
    return geometry.hair_strands(params["count"], **options)


register(ObjectKind(
    "hair", CURVES,
    {"count": Key(_integer(minimum=1, maximum=200000), True, "number of strands"),
     "points_per_strand": Key(_integer(minimum=2, maximum=64), doc="Catmull-Rom control points per strand (8)"),
     "surface": Key(_choice("scalp", "sphere"), doc='"scalp" (a cap around +z, default) or "sphere"'),
     "radius": Key(_number(positive=True), doc="radius of the sphere the strands grow from (1)"),
     "cap_angle": Key(_number(positive=True, maximum=math.pi), doc="scalp: cap half-angle in radians (1.9)"),
     "length": Key(_number(positive=True), doc="mean strand length (0.8)"),
     "length_variation": Key(_number(minimum=0.0, maximum=0.99), doc="relative length spread (0.2)"),
     "gravity": Key(_number(minimum=0.0), doc="droop per unit length (1.2)"),
     "curl": Key(_number(minimum=0.0), doc="helix radius of the curl at the tip (0.04)"),
     "curl_turns": Key(_number(), doc="curl turns along a strand (2)"),
     "wander": Key(_number(minimum=0.0), doc="random direction change per step (0.05)"),
     "parameterization": Key(_parameterization, doc='Catmull-Rom knots, "centripetal" by default'),
     "seed": Key(_integer(minimum=0), doc="random seed: the same seed grows the same strands (0)")},
    _hair, "Hair: 3D Catmull-Rom strands grown from a sphere (geometry.hair_strands), drawn as lit strokes."))

COMMON_KEYS = ("type", "name", "label", "style", "transform", "visible")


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
    _patch_cache: tuple | None = field(default=None, repr=False, compare=False)

    @property
    def category(self) -> str:
        return OBJECT_KINDS[self.kind].category

    @property
    def is_curve(self) -> bool:
        return self.category in (CURVE, CURVES)

    def curves(self) -> list:
        """The curves this object draws (one for a curve, many for strands)."""
        if self.category in (CURVE, CURVES):
            if isinstance(self.geometry, (list, tuple, geometry.HairStrands)):
                return list(self.geometry)
            return [self.geometry]
        raise TypeError(f"{self.path}: a {self.kind} is a surface, not curves")

    def patches(self) -> list:
        """The surface as Bezier patches (exact conversion, computed once per revision), in a stable order."""
        if self.category != SURFACE:
            raise TypeError(f"{self.path}: a {self.kind} is not a surface")
        cached = self._patch_cache
        if cached is None or cached[0] != self.revision:
            cached = (self.revision, surface_patches(self.geometry))
            self._patch_cache = cached
        return cached[1]

    @property
    def dimension(self) -> int:
        """2 for a planar curve object (drawn in the z = 0 plane), else 3."""
        if isinstance(self.geometry, geometry.HairStrands):
            return 3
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
        kind = OBJECT_KINDS[self.kind]
        merged = {**{k: fields.to_json(v) for k, v in self.params.items()}, **{k: fields.to_json(v) for k, v in params.items()}}
        data = fields.mapping(merged, self.path, kind.keys, required=_required(kind))
        self.params, self.geometry = _kind_geometry(kind, data, self.path, self.context or LoadContext(Path.cwd()))
        self.revision += 1

    def sample_points(self, count: int = 64) -> np.ndarray:
        """World-space points on the object ``(N, 3)`` (for framing and bounds)."""
        if isinstance(self.geometry, geometry.HairStrands):
            # Catmull-Rom strands pass through their control points: those frame them.
            return self.transform.apply(self.geometry.control_points.reshape(-1, 3))
        if self.is_curve:
            curves = self.curves()
            per_curve = max(4, count if len(curves) < 64 else 8)
            pts = [c.sample(per_curve) for c in curves]
            style = self.style
            if style.control_polygon is not None or style.control_points is not None:
                from curvepatch.renderer.scene.overlays import control_polygon

                polygon = control_polygon(self)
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
        out: dict[str, Any] = {"type": self.kind}
        if self.name is not None:
            out["name"] = self.name
        if self.label_json is not None:
            out["label"] = self.label_json
        for key, value in self.params.items():
            if key == "path" and base_dir is not None and self.context is not None:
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


def surface_patches(surface) -> list:
    """Bezier patches of a surface: a :class:`geometry.BezierPatch`, a :class:`geometry.PatchSet`,
    a :class:`geometry.BSplineSurface` (its exact ``to_bezier()`` pieces, row-major) or a list of them."""
    if isinstance(surface, geometry.BezierPatch):
        return [surface]
    if isinstance(surface, geometry.PatchSet):
        return list(surface.patches)
    if isinstance(surface, geometry.BSplineSurface):
        return list(surface.to_patchset().patches)
    if isinstance(surface, (list, tuple)):
        return [patch for item in surface for patch in surface_patches(item)]
    raise TypeError(f"not a surface: {surface!r}")


def _color_index(index: int):
    return parse_color(AUTO_COLORS[index % len(AUTO_COLORS)], "palette")


def _kind_geometry(kind: ObjectKind, data: Mapping, path: str, context: LoadContext) -> tuple[dict[str, Any], Any]:
    """The validated values of ``kind``'s keys present in ``data`` and the geometry built from them."""
    params: dict[str, Any] = {}
    for key, spec in kind.keys.items():
        if key in data:
            params[key] = spec.read(data[key], fields.join(path, key), context)
    try:
        return params, kind.build(params, context)
    except SceneError:
        raise
    except (ValueError, OSError) as exc:  # geometry errors name the argument = the JSON key
        raise SceneError(f"{path}: {exc}") from None


def _required(kind: ObjectKind) -> list[str]:
    return [k for k, key in kind.keys.items() if key.required]


def build_object(value: Any, path: str, context: LoadContext, index: int) -> SceneObject:
    """Validate one object of a scene file and build its geometry; ``index`` (its place in the scene)
    picks the palette colour of an object without an explicit one."""
    if not isinstance(value, Mapping):
        raise SceneError(f"{path}: expected an object with a 'type', got {fields._kind(value)}")
    if "type" not in value:
        raise SceneError(f"{path}: missing 'type' (one of: {', '.join(OBJECT_KINDS)})")
    kind_name = fields.string(value["type"], fields.join(path, "type"), OBJECT_KINDS)
    kind = OBJECT_KINDS[kind_name]
    data = fields.mapping(value, path, (*COMMON_KEYS, *kind.keys), required=_required(kind))
    params, built = _kind_geometry(kind, data, path, context)
    style_value = data.get("style", {})
    if isinstance(style_value, Mapping) and style_value.get("construction") not in (None, False) \
            and kind_name != "bezier":
        raise SceneError(f"{path}.style.construction: de Casteljau's construction is drawn for 'bezier' "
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
    return SceneObject(kind=kind_name, params=params, geometry=built, style=style,
                       style_json=fields.to_json(dict(style_value)) if style_value else {}, name=name, label=label,
                       label_json=fields.to_json(data["label"]) if "label" in data else None,
                       transform=transform, visible=visible, path=path, context=context)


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
    :func:`renderer.gpu.levels.fixed_split`).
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
    def fixed_level(self) -> int | None:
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

SCENE_KEYS = ("version", "title", "camera", "lights", "background", "settings", "objects")


class Scene:
    """Objects, camera, lights, background and render settings.

    Build one with :meth:`load` / :meth:`from_json`, or empty and fill it
    with :meth:`add` (which takes the same object dictionaries as the file
    format, so programmatic scenes are validated the same way).
    """

    def __init__(self, objects=(), camera: CameraSpec | None = None,
                 lights: tuple[DirectionalLight, ...] | None = None, background: Background | None = None,
                 settings: RenderSettings | None = None, title: str | None = None,
                 base_dir: Path | str | None = None):
        self.objects: list[SceneObject] = list(objects)
        self.camera = camera if camera is not None else CameraSpec({})
        self._lights_json: list | None = None
        self._background_json: Any = None
        self._settings_json: dict[str, Any] = {}
        self.lights = tuple(lights) if lights is not None else DEFAULT_LIGHTS
        self._background = background
        self.settings = settings if settings is not None else RenderSettings()
        self.title = title
        self.context = LoadContext(Path(base_dir) if base_dir is not None else Path.cwd())
        self.source: Path | None = None

    # -- building -----------------------------------------------------------------------------
    def add(self, spec: Mapping[str, Any]) -> SceneObject:
        """Append an object given as a scene-file dictionary; returns it."""
        index = len(self.objects)
        obj = build_object(fields.to_json(dict(spec)), f"objects[{index}]", self.context, index)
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
        return np.concatenate([o.sample_points() for o in objects])

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned box ``(lo, hi)`` of the sampled visible geometry."""
        pts = self.sample_points()
        if pts.size == 0:
            raise SceneError("scene: has no visible objects")
        return pts.min(axis=0), pts.max(axis=0)

    def resolve_camera(self, width: int, height: int):
        """The concrete :class:`Camera` for an image of ``width`` x ``height``."""
        return self.camera.resolve(self.sample_points(), width / height, self.is_2d)

    # -- JSON ---------------------------------------------------------------------------------
    @classmethod
    def from_json(cls, data: Any, base_dir: Path | str | None = None, source: str = "scene") -> "Scene":
        """Build a scene from parsed JSON; relative paths resolve against ``base_dir``."""
        top = fields.mapping(data, "", SCENE_KEYS, required=("objects",))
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
        objects = top["objects"]
        if not isinstance(objects, (list, tuple)):
            raise SceneError(f"objects: expected a list of objects, got {fields._kind(objects)}")
        for i, item in enumerate(objects):
            scene.objects.append(build_object(item, f"objects[{i}]", scene.context, i))
        return scene

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Scene":
        """Read a scene file; errors start with the file name and the JSON path."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise SceneError(f"{path}: no such scene file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise SceneError(f"{path}: cannot read the scene file ({exc})") from None
        return cls.loads(text, base_dir=path.parent, source=str(path))

    @classmethod
    def loads(cls, text: str, base_dir: Path | str | None = None, source: str = "scene") -> "Scene":
        """Parse scene JSON text (``source`` names it in errors)."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SceneError(f"{source}: line {exc.lineno} column {exc.colno}: invalid JSON ({exc.msg})") from None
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
        out["objects"] = [o.to_json(base) for o in self.objects]
        return out

    def save(self, path: str | os.PathLike) -> None:
        """Write the scene as JSON, atomically (temp file + rename)."""
        path = Path(path)
        text = json.dumps(self.to_json(path.parent), indent=2) + "\n"
        write_atomic(path, text.encode("utf-8"))


__all__ = ["Scene", "SceneObject", "SceneError", "ObjectKind", "Key", "OBJECT_KINDS", "Transform", "RenderSettings",
           "MAX_IMAGE_SIDE", "MAX_UNIFORM_LEVEL", "TESSELLATION_MODES", "PALETTE", "register", "build_object"]
