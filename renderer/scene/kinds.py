"""The scene format's object kinds, in one table: :data:`OBJECT_KINDS`.

Each row (:class:`ObjectKind`) says everything the rest of the renderer
needs to know about a kind, so nothing else tests a kind by name or by type:

* ``keys``      -- the JSON keys it takes, each with its reader (validation and errors by JSON path);
* ``build``     -- the constructor that makes the geometry from the validated values;
* ``category``  -- what it draws as: :data:`CURVE` (one or a few :class:`geometry.Curve`),
  :data:`CURVES` (a :class:`geometry.CurveFamily`, e.g. hair strands) or :data:`SURFACE`
  (:class:`geometry.Surfaces`: exact Bezier patches);
* ``geometry``  -- the geometry class(es) it is made of (each drawn curve, the family, or the surface);
* ``curves``    -- the curves a curve kind draws, from its geometry (:func:`one_curve` or :func:`each_curve`);
* ``polygon``   -- the points its control polygon joins (default: its ``control_points`` or ``points``);
* ``construction`` / ``resizable`` / ``incremental`` -- what the overlays and the viewer's editing
  may do with it (de Casteljau's construction, adding/removing points, warm re-solves).

The pipelines see only the category and the geometry contracts: a curve's
``to_bezier()`` (or, where :attr:`geometry.Curve.has_bezier_form` is False,
its ``segment_bound`` and ``glsl``), a family's ``to_bezier()`` nets, a
surface's ``to_bezier()`` patches. A new kind is one geometry module plus one
:func:`register` call here (``docs/architecture.md`` has a worked example).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from curvepatch import geometry

from curvepatch.renderer.scene import fields
from curvepatch.renderer.scene.fields import SceneError

#: What an object draws as: one curve (or a few), a family of curves (strands), or a surface (Bezier patches).
CURVE, CURVES, SURFACE = "curve", "curves", "surface"
CATEGORIES = (CURVE, CURVES, SURFACE)


@dataclass
class LoadContext:
    """Where a scene is being read from: relative paths resolve against ``base_dir``."""

    base_dir: Path


@dataclass(frozen=True)
class Key:
    """One key of an object kind: ``read(value, path, context) -> value`` and whether it is required.

    ``file_path``: the value is a file path relative to the scene file, so
    saving the scene elsewhere re-expresses it relative to the new file.
    """

    read: Callable[[Any, str, LoadContext], Any]
    required: bool = False
    doc: str = ""
    file_path: bool = False


def one_curve(built) -> list:
    """The curves of a kind whose geometry is one curve: ``[built]``."""
    return [built]


def each_curve(built) -> list:
    """The curves of a kind whose geometry is a sequence or a family of curves: ``list(built)``."""
    return list(built)


def listed_points(params: Mapping[str, Any], built) -> np.ndarray | None:
    """The control polygon of a kind with ``control_points`` (Bezier, B-spline) or data ``points``
    (interpolating kinds), ``(N, d)``; None for a kind with neither."""
    for key in ("control_points", "points"):
        if key in params:
            return np.asarray(params[key], dtype=np.float64)
    return None


@dataclass(frozen=True)
class ObjectKind:
    """An object type of the scene format: one row of :data:`OBJECT_KINDS` (see the module notes).

    ``build(params, context)`` receives the validated values (numpy arrays
    for point data) of the keys present and returns the geometry: for
    :data:`CURVE` whatever ``curves`` turns into a list of
    :class:`geometry.Curve`, for :data:`CURVES` a :class:`geometry.CurveFamily`,
    for :data:`SURFACE` a :class:`geometry.Surfaces`. ``geometry``: the class
    (or tuple of classes) of each drawn curve, of the family, or of the surface.
    ``polygon(params, built)``: the control polygon's points ``(N, d)`` or None.
    """

    name: str
    category: str
    keys: Mapping[str, Key]
    build: Callable[[dict[str, Any], LoadContext], Any]
    doc: str
    geometry: type | tuple[type, ...]
    curves: Callable[[Any], list] = one_curve
    polygon: Callable[[Mapping[str, Any], Any], np.ndarray | None] = listed_points
    #: De Casteljau's construction can be drawn (the geometry is one :class:`geometry.BezierCurve`).
    construction: bool = False
    #: Points can be added to and removed from its point list (every point stands alone: no per-point tangent).
    resizable: bool = False
    #: Its geometry re-solves warm after an edit: ``moved(i, p)``, ``inserted(i, p)``, ``removed(i)`` give the new one.
    incremental: bool = False

    def __post_init__(self):
        if self.category not in CATEGORIES:
            raise ValueError(f"category: expected one of {CATEGORIES}, got {self.category!r}")

    @property
    def required(self) -> list[str]:
        """The keys a file must give."""
        return [k for k, key in self.keys.items() if key.required]

    def read(self, data: Mapping, path: str, context: LoadContext) -> tuple[dict[str, Any], Any]:
        """The validated values of this kind's keys present in ``data`` and the geometry built from them."""
        params: dict[str, Any] = {}
        for key, spec in self.keys.items():
            if key in data:
                params[key] = spec.read(data[key], fields.join(path, key), context)
        try:
            # Overflow in a constructor's arithmetic shows as non-finite coordinates, which the scene
            # refuses by name (SceneObject.sample_points); numpy's warnings would only add noise.
            with np.errstate(over="ignore", invalid="ignore"):
                return params, self.build(params, context)
        except (ValueError, OSError, ArithmeticError) as exc:  # builder and geometry errors name the key
            if isinstance(exc, SceneError) and str(exc).startswith((f"{path}:", f"{path}.", f"{path}[")):
                raise
            raise SceneError(f"{path}: {exc}") from None


OBJECT_KINDS: dict[str, ObjectKind] = {}


def register(kind: ObjectKind) -> ObjectKind:
    """Add an object kind to the scene format (its name must be new)."""
    if kind.name in OBJECT_KINDS:
        raise ValueError(f"name: the object kind {kind.name!r} is already registered")
    OBJECT_KINDS[kind.name] = kind
    return kind


def unregister(name: str) -> ObjectKind:
    """Remove a registered object kind (a plug-in's or a test's); returns its row."""
    return OBJECT_KINDS.pop(name)


def resizable_kinds() -> tuple[str, ...]:
    """Names of the kinds whose point lists can grow and shrink (:attr:`ObjectKind.resizable`)."""
    return tuple(name for name, kind in OBJECT_KINDS.items() if kind.resizable)


# -- readers ---------------------------------------------------------------------------------------

def points_reader(min_count=1, dimensions=(2, 3)):
    """A key reader for a list of points ``[[x, y(, z)], ...]`` (at least ``min_count``)."""
    return lambda v, p, c: fields.points(v, p, min_count, dimensions)


def point_reader(dimensions=(2, 3)):
    """A key reader for one point."""
    return lambda v, p, c: fields.point(v, p, dimensions)


def numbers_reader(min_length=0):
    """A key reader for a list of numbers."""
    return lambda v, p, c: fields.numbers_list(v, p, min_length=min_length)


def number_reader(**bounds):
    """A key reader for one number (``minimum``, ``maximum``, ``positive`` as :func:`fields.number`)."""
    return lambda v, p, c: fields.number(v, p, **bounds)


def integer_reader(**bounds):
    """A key reader for one integer (``minimum``, ``maximum``)."""
    return lambda v, p, c: fields.integer(v, p, **bounds)


def boolean_reader(v, p, c):
    """A key reader for ``true`` / ``false``."""
    return fields.boolean(v, p)


def choice_reader(*choices):
    """A key reader for one of ``choices`` (strings)."""
    return lambda v, p, c: fields.string(v, p, choices)


def _net(dimensions=(3,)):
    return lambda v, p, c: fields.point_grid(v, p, 1, 1, dimensions)


def _net_weights(v, p, c):
    return fields.number_rows(v, p)


def _parameterization(value, path, context):
    """``"uniform"``, ``"chordal"``, ``"centripetal"`` or a number alpha in [0, 1]."""
    if isinstance(value, str):
        return fields.string(value, path, ("uniform", "centripetal", "chordal"))
    return fields.number(value, path, minimum=0.0, maximum=1.0)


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


def _file_path(value, path, context):
    text = fields.string(value, path)
    if not text:
        raise SceneError(f"{path}: expected a file path, got an empty string")
    return text


# -- builders --------------------------------------------------------------------------------------

def _bezier(params, context):
    return geometry.BezierCurve(params["control_points"], params.get("weights"))


def _hermite(params, context):
    return geometry.HermiteCurve(params["p0"], params["p1"], params["m0"], params["m1"])


def _hermite_polygon(params, built):
    """A Hermite curve's Bezier form ``P0, P0 + m0/3, P1 - m1/3, P1``."""
    return built.to_bezier()[0].control_points


def _hermite_spline(params, context):
    return geometry.HermiteSpline(params["points"], params["tangents"], params.get("knots"))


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
    """The circle's curves: four rational quadratic quarters, or the one 9-point NURBS circle."""
    if params.get("form", "bezier") == "nurbs":
        return [geometry.nurbs_circle(params["center"], params["radius"], params.get("normal"))]
    return geometry.circle(params["center"], params["radius"], params.get("normal"))


def _arc(params, context):
    """The arc's curves: rational quadratic pieces of at most 90 degrees, or one NURBS arc."""
    start, end = math.radians(params["start_deg"]), math.radians(params["end_deg"])
    if params.get("form", "bezier") == "nurbs":
        return [geometry.nurbs_arc(params["center"], params["radius"], start, end, params.get("normal"))]
    return geometry.circular_arc(params["center"], params["radius"], start, end, params.get("normal"))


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


def _kappa(params, context):
    return geometry.KappaCurve(params["points"], closed=params.get("closed", False))


def _bezier_patch(params, context):
    return geometry.BezierPatch(params["control_net"], params.get("weights"))


def _bspline_surface(params, context):
    return geometry.BSplineSurface(params["control_net"], params["knots_u"], params["knots_v"],
                                   params.get("degree_u", 3), params.get("degree_v", 3), params.get("weights"))


def _patch_set(params, context):
    if ("path" in params) == ("model" in params):
        raise SceneError("path, model: give either 'path' (a patch file) or 'model' (one of "
                         f"{', '.join(geometry.TEA_SET)}), not {'both' if 'path' in params else 'neither'}")
    if "model" in params:
        return geometry.tea_set(params["model"])
    return geometry.PatchSet.load(context.base_dir / params["path"])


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


def _hair(params, context):
    options = {key: params[key] for key in ("points_per_strand", "surface", "radius", "cap_angle", "length",
                                            "length_variation", "gravity", "curl", "curl_turns", "wander",
                                            "parameterization", "seed") if key in params}
    return geometry.hair_strands(params["count"], **options)


# -- the table -------------------------------------------------------------------------------------

_FORM = Key(choice_reader("bezier", "nurbs"), doc='"bezier" (rational quadratic pieces, default) or "nurbs"')

register(ObjectKind(
    "bezier", CURVE,
    {"control_points": Key(points_reader(2), True, "control points [[x, y(, z)], ...]; degree = count - 1"),
     "weights": Key(numbers_reader(), doc="one weight per control point: a rational Bezier curve")},
    _bezier, "A Bezier curve of any degree, rational when weights are given.",
    geometry.BezierCurve, construction=True, resizable=True))
register(ObjectKind(
    "hermite", CURVE,
    {"p0": Key(point_reader(), True, "start point"), "p1": Key(point_reader(), True, "end point"),
     "m0": Key(point_reader(), True, "start tangent"), "m1": Key(point_reader(), True, "end tangent")},
    _hermite, "A cubic Hermite curve from end points and end tangents.",
    geometry.HermiteCurve, polygon=_hermite_polygon))
register(ObjectKind(
    "hermite_spline", CURVE,
    {"points": Key(points_reader(2), True, "points the spline passes through"),
     "tangents": Key(points_reader(2), True, "one tangent per point"),
     "knots": Key(numbers_reader(2), doc="increasing parameter per point (default 0, 1, 2, ...)")},
    _hermite_spline, "A C1 piecewise cubic Hermite spline.",
    geometry.HermiteSpline))
register(ObjectKind(
    "catmull_rom", CURVE,
    {"points": Key(points_reader(2), True, "points the spline passes through"),
     "parameterization": Key(_parameterization, doc='"centripetal" (default), "chordal", "uniform" or alpha'),
     "closed": Key(boolean_reader, doc="wrap around to the first point"),
     "endpoints": Key(choice_reader("extrapolate", "guide"), doc='"extrapolate" (default) or "guide"')},
    _catmull_rom, "A Catmull-Rom spline (Barry-Goldman pyramid) on uniform/chordal/centripetal knots.",
    geometry.CatmullRomSpline, resizable=True))
register(ObjectKind(
    "bspline", CURVE,
    {"control_points": Key(points_reader(2), True, "control points"),
     "degree": Key(integer_reader(minimum=1, maximum=15), doc="polynomial degree (default 3)"),
     "knots": Key(numbers_reader(2),
                  doc="non-decreasing knot vector of length n + degree + 2 (default clamped uniform)"),
     "weights": Key(numbers_reader(), doc="one positive weight per control point: NURBS"),
     "closed": Key(boolean_reader, doc="periodic: the control polygon is a closed loop")},
    _bspline, "A B-spline or NURBS curve of any degree.",
    geometry.BSplineCurve, resizable=True))
register(ObjectKind(
    "interpolating_spline", CURVE,
    {"points": Key(points_reader(2), True, "points the C2 cubic passes through"),
     "end_conditions": Key(choice_reader("natural", "clamped", "not-a-knot"),
                           doc='"natural" (default), "clamped" or "not-a-knot"'),
     "parameterization": Key(_parameterization, doc='"chordal" (default), "centripetal", "uniform" or alpha'),
     "tangents": Key(points_reader(2), doc="clamped ends: [start tangent, end tangent]")},
    _interpolating_spline, "The C2 cubic B-spline through points (natural, clamped or not-a-knot ends).",
    geometry.BSplineCurve, resizable=True))
register(ObjectKind(
    "circle", CURVE,
    {"center": Key(point_reader(), True, "centre"), "radius": Key(number_reader(positive=True), True, "radius"),
     "normal": Key(point_reader((3,)), doc="plane normal for a 3D centre (default +z)"), "form": _FORM},
    _circle, "An exact circle: four rational quadratic quarter arcs, or the 9-point NURBS circle.",
    (geometry.BezierCurve, geometry.BSplineCurve), curves=each_curve))
register(ObjectKind(
    "arc", CURVE,
    {"center": Key(point_reader(), True, "centre"), "radius": Key(number_reader(positive=True), True, "radius"),
     "start_deg": Key(number_reader(), True, "start angle in degrees"),
     "end_deg": Key(number_reader(), True, "end angle in degrees (smaller than the start: clockwise)"),
     "normal": Key(point_reader((3,)), doc="plane normal for a 3D centre (default +z)"), "form": _FORM},
    _arc, "An exact circular arc, in rational quadratic pieces of at most 90 degrees.",
    (geometry.BezierCurve, geometry.BSplineCurve), curves=each_curve))
register(ObjectKind(
    "parametric", CURVE,
    {"x": Key(_expression, doc='expression in t, e.g. "t - sin(t)"'), "y": Key(_expression, doc="expression in t"),
     "z": Key(_expression, doc="expression in t (a 3D curve)"),
     "domain": Key(_domain, doc='[lo, hi], numbers or constants like "2*pi" (default [0, 2*pi])'),
     "preset": Key(choice_reader("cycloid", "circle", "ellipse", "lissajous", "helix", "epicycloid"),
                   doc="a named curve instead of x/y/z"),
     "parameters": Key(_parameters, doc='the preset\'s parameters, e.g. {"a": 2}')},
    _parametric, "A curve (x(t), y(t)[, z(t)]) from expressions, or a named preset.",
    geometry.ParametricCurve))
register(ObjectKind(
    "kappa", CURVE,
    {"points": Key(points_reader(3, (2,)), True, "2D points; the curve's curvature maxima sit on them"),
     "closed": Key(boolean_reader, doc="a closed loop")},
    _kappa, "A kappa-curve (Yan et al. 2017): quadratic pieces with curvature maxima at the points.",
    geometry.KappaCurve, resizable=True, incremental=True))
register(ObjectKind(
    "bezier_patch", SURFACE,
    {"control_net": Key(_net(), True, "(m+1) rows of (n+1) 3D points; [i][j] goes with b_i(u) b_j(v)"),
     "weights": Key(_net_weights, doc="(m+1) x (n+1) positive weights: a rational patch")},
    _bezier_patch, "A tensor-product Bezier patch of any degree, rational with weights.",
    geometry.BezierPatch))
register(ObjectKind(
    "bspline_surface", SURFACE,
    {"control_net": Key(_net(), True, "grid of 3D control points"),
     "knots_u": Key(numbers_reader(2), True, "knot vector along u (rows)"),
     "knots_v": Key(numbers_reader(2), True, "knot vector along v (columns)"),
     "degree_u": Key(integer_reader(minimum=1, maximum=7), doc="degree along u (default 3)"),
     "degree_v": Key(integer_reader(minimum=1, maximum=7), doc="degree along v (default 3)"),
     "weights": Key(_net_weights, doc="positive weights, one per control point: NURBS")},
    _bspline_surface, "A B-spline or NURBS surface.",
    geometry.BSplineSurface))
register(ObjectKind(
    "patch_set", SURFACE,
    {"path": Key(_file_path, doc="patch file in the teapot text format, relative to the scene file", file_path=True),
     "model": Key(choice_reader(*geometry.TEA_SET), doc="a built-in model of Newell's tea set instead of a file")},
    _patch_set, "Bicubic patches from a file in the classic teapot text format, or a built-in model of the "
                "tea set (teapot, teacup, teaspoon); either way oriented outward.",
    geometry.PatchSet))
register(ObjectKind(
    "model", SURFACE,
    {"model": Key(choice_reader("sphere", "torus", "vase", "wave"), True, "which procedural demo model")},
    _model, "A procedural demo model: exact NURBS sphere and torus, a revolved vase, a bicubic wave sheet.",
    (geometry.BSplineSurface, geometry.PatchSet)))
register(ObjectKind(
    "sphere", SURFACE,
    {"center": Key(point_reader((3,)), doc="centre (default origin)"),
     "radius": Key(number_reader(positive=True), doc="radius (default 1)")},
    _sphere, "An exact NURBS sphere.",
    geometry.BSplineSurface))
register(ObjectKind(
    "torus", SURFACE,
    {"center": Key(point_reader((3,)), doc="centre (default origin)"),
     "major_radius": Key(number_reader(positive=True), doc="distance from the centre to the tube's axis (default 1)"),
     "minor_radius": Key(number_reader(positive=True), doc="tube radius (default 0.25)")},
    _torus, "An exact NURBS torus about z.",
    geometry.BSplineSurface))
register(ObjectKind(
    "cylinder", SURFACE,
    {"base_center": Key(point_reader((3,)), doc="centre of the base circle (default origin)"),
     "radius": Key(number_reader(positive=True), doc="radius (default 1)"),
     "height": Key(number_reader(positive=True), doc="height along the axis (default 1)"),
     "axis": Key(point_reader((3,)), doc="axis direction (default +z)")},
    _cylinder, "An exact NURBS cylinder (open ends).",
    geometry.BSplineSurface))
register(ObjectKind(
    "hair", CURVES,
    {"count": Key(integer_reader(minimum=1, maximum=200000), True, "number of strands"),
     "points_per_strand": Key(integer_reader(minimum=2, maximum=64), doc="Catmull-Rom control points per strand (8)"),
     "surface": Key(choice_reader("scalp", "sphere"), doc='"scalp" (a cap around +z, default) or "sphere"'),
     "radius": Key(number_reader(positive=True), doc="radius of the sphere the strands grow from (1)"),
     "cap_angle": Key(number_reader(positive=True, maximum=math.pi), doc="scalp: cap half-angle in radians (1.9)"),
     "length": Key(number_reader(positive=True), doc="mean strand length (0.8)"),
     "length_variation": Key(number_reader(minimum=0.0, maximum=0.99), doc="relative length spread (0.2)"),
     "gravity": Key(number_reader(minimum=0.0), doc="droop per unit length (1.2)"),
     "curl": Key(number_reader(minimum=0.0), doc="helix radius of the curl at the tip (0.04)"),
     "curl_turns": Key(number_reader(), doc="curl turns along a strand (2)"),
     "wander": Key(number_reader(minimum=0.0), doc="random direction change per step (0.05)"),
     "parameterization": Key(_parameterization, doc='Catmull-Rom knots, "centripetal" by default'),
     "seed": Key(integer_reader(minimum=0), doc="random seed: the same seed grows the same strands (0)")},
    _hair, "Hair: 3D Catmull-Rom strands grown from a sphere (geometry.hair_strands), drawn as lit strokes.",
    geometry.HairStrands, curves=each_curve))


__all__ = ["OBJECT_KINDS", "ObjectKind", "Key", "LoadContext", "CURVE", "CURVES", "SURFACE", "CATEGORIES",
           "register", "unregister", "resizable_kinds", "one_curve", "each_curve", "listed_points",
           "points_reader", "point_reader", "numbers_reader", "number_reader", "integer_reader", "boolean_reader",
           "choice_reader"]
