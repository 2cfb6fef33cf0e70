"""Bad input to the public geometry API: every exported constructor and evaluator, table driven.

Each row calls one public callable with one defect (NaN, inf, a wrong shape,
empty input, a parameter outside the domain, a wrong type) and expects a
:class:`GeometryError` (a ``ValueError``; :class:`DomainError` for
parameters outside the domain) whose message starts with the name of the
argument at fault (or the file path), never a numpy or Python internal error
and never a RuntimeWarning (warnings are errors here). A coverage test makes
sure every public callable of the modules audited here, and every public
method of their classes that takes arguments, has at least one row, so a new
export cannot skip the audit. (Catmull-Rom, kappa-curve and hair modules are
audited by their own tests.)
"""

from __future__ import annotations

import inspect
import math
from types import SimpleNamespace

import numpy as np
import pytest

from curvepatch import geometry as G
from curvepatch.geometry import DomainError, GeometryError

NAN, INF = math.nan, math.inf

#: Modules whose public names this file audits.
AUDITED_MODULES = {
    "bernstein", "bezier", "curve", "conics", "hermite", "flatten", "knots", "bspline", "spline_interpolation",
    "patch", "_surface", "bspline_surface", "patchset", "tessellate", "mesh", "models", "quaternion",
    "expression", "parametric", "validation", "_rational", "closest", "area", "intersect",
}  # fmt: skip
#: Public names with no input to validate: exception types, the result records of PatchSet and of curve
#: families, and the abstract contracts (their kinds' rows test what each kind implements).
NOT_CALLED = {"GeometryError", "DomainError", "ExpressionError", "SharedEdge", "EdgeContinuity", "BezierNets", "Curve",
              "NativeCurve", "CurveFamily", "CurveIntersections"}


def models():
    """One valid instance of each model (small, built fresh for the table)."""
    net = np.random.default_rng(0).uniform(-1.0, 1.0, (3, 4, 3))
    return SimpleNamespace(
        bezier=G.BezierCurve([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]]),
        rational=G.BezierCurve([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]], [1.0, 2.0, 1.0]),
        bspline=G.BSplineCurve([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [4.0, 0.0]], degree=2),
        hermite=G.HermiteCurve([0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, -1.0]),
        spline=G.HermiteSpline([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]], [[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
        parametric=G.ParametricCurve("t", "t^2", domain=(0.0, 1.0)),
        patch=G.BezierPatch(net),
        sphere=G.nurbs_sphere(),
        patchset=G.PatchSet([G.BezierPatch(net)]),
        mesh=G.Mesh([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0, 1, 2]]),
        quaternion=G.Quaternion(1.0, 0.0, 0.0, 0.0),
    )


M = models()
LINE2 = [[0.0, 0.0], [1.0, 1.0]]
NET = np.zeros((2, 2, 3))
KNOTS = [0.0, 0.0, 1.0, 1.0]
SEGMENT3 = G.BezierCurve([[1.0, 0.0, 0.0], [1.0, 0.0, 1.0]])


def case(target, *args, name: str, error: type = GeometryError, **kwargs):
    """One row: ``target(*args, **kwargs)`` must raise ``error`` with a message starting with ``name``."""
    return pytest.param(target, args, kwargs, name, error, id=f"{_qualname(target)}[{name}]")


def _qualname(target) -> str:
    """``Class.method`` (of the class that defines it) or the function name; an instance means its ``__call__``."""
    if inspect.isclass(target):
        return f"{target.__name__}.__init__"
    function = getattr(target, "__func__", target)
    if not hasattr(function, "__qualname__"):  # a model instance: the row calls it
        function = type(target).__call__
    return function.__qualname__


CURVES = [M.bezier, M.rational, M.bspline, M.hermite, M.spline, M.parametric]

ROWS = [
    # -- Bernstein / de Casteljau -------------------------------------------------------------
    case(G.bernstein, -1, 0.5, name="n"),
    case(G.bernstein, 2.5, 0.5, name="n"),
    case(G.bernstein, True, 0.5, name="n"),
    case(G.bernstein, 3, NAN, name="t"),
    case(G.bernstein, 3, "half", name="t"),
    case(G.bernstein, 1001, 0.5, name="n"),
    case(G.bernstein_derivative, 3, 0.5, -1, name="order"),
    case(G.bernstein_derivative, 3, [0.5, INF], name="t"),
    case(G.de_casteljau, [], 0.5, name="points"),
    case(G.de_casteljau, [1.0, 2.0], 0.5, name="points"),
    case(G.de_casteljau, [[0.0, 0.0], [1.0]], 0.5, name="points"),
    case(G.de_casteljau, [[0.0, NAN]], 0.5, name="points"),
    case(G.de_casteljau, LINE2, INF, name="t"),
    case(G.de_casteljau, LINE2, None, name="t"),
    case(G.de_casteljau_pyramid, LINE2, [0.1, 0.2], name="t"),
    case(G.de_casteljau_pyramid, [[INF, 0.0]], 0.5, name="points"),
    case(G.de_casteljau_split, np.zeros((0, 2)), name="points"),
    case(G.de_casteljau_split, [1.0, 2.0], name="points"),
    case(G.de_casteljau_split, LINE2, NAN, name="t"),
    case(G.de_casteljau_split, LINE2, 2.0, name="t", error=DomainError),
    case(G.de_casteljau_split, np.zeros((3, 2, 2)), [0.5, 0.5], name="t"),
    case(G.bernstein_roots, [], name="coefficients"),
    case(G.bernstein_roots, [1.0, NAN], name="coefficients"),
    case(G.bernstein_roots, [[1.0, 2.0]], name="coefficients"),
    case(G.bernstein_min_abs, [1.0, 2.0], 2.0, name="relative"),
    case(G.bernstein_min_abs, [1.0, 2.0], NAN, name="relative"),
    case(G.bernstein_min_abs, [1.0, 2.0], 0.0, name="relative"),
    case(G.bernstein_min_abs, "12", name="coefficients"),
    case(G.bernstein_product, [], [1.0], name="f"),
    case(G.bernstein_product, [1.0], [NAN], name="g"),
    case(G.bernstein_product, "ab", [1.0], name="f"),
    case(G.bernstein_product, 1.0, [1.0], name="f"),
    case(G.bernstein_product, np.ones((2, 3)), np.ones((2, 4)), name="f, g"),
    # -- Bezier curves ------------------------------------------------------------------------
    case(G.BezierCurve, [], name="control_points"),
    case(G.BezierCurve, [[0.0, NAN]], name="control_points"),
    case(G.BezierCurve, [[0.0, 1.0], [1.0]], name="control_points"),
    case(G.BezierCurve, "abc", name="control_points"),
    case(G.BezierCurve, None, name="control_points"),
    case(G.BezierCurve, [[1.0 + 2.0j, 0.0]], name="control_points"),
    case(G.BezierCurve, LINE2, [1.0], name="weights"),
    case(G.BezierCurve, LINE2, [0.0, 0.0], name="weights"),
    case(G.BezierCurve, LINE2, [1.0, -1.0], name="weights"),
    case(G.BezierCurve, LINE2, [1.0, INF], name="weights"),
    case(G.BezierCurve, [[1e308, 0.0], [0.0, 0.0]], [10.0, 1.0], name="weights"),
    case(G.BezierCurve.from_homogeneous, [[1.0], [2.0]], name="homogeneous"),
    case(G.BezierCurve.from_homogeneous, [[1.0, NAN]], name="homogeneous"),
    case(G.BezierCurve.from_homogeneous, [[1.0, 0.0], [1.0, 1.0]], name="homogeneous"),
    case(M.bezier.evaluate, 2.0, name="t", error=DomainError),
    case(M.bezier.evaluate, NAN, name="t"),
    case(M.bezier.evaluate, "x", name="t"),
    case(M.bezier.evaluate, 0.5, method="power", name="method"),
    case(M.rational, -0.5, name="t", error=DomainError),
    case(M.bezier.derivative, 0.5, -1, name="order"),
    case(M.bezier.derivative, 0.5, 1.5, name="order"),
    case(M.rational.derivative, [0.5, 1.5], name="t", error=DomainError),
    case(M.bezier.split, 1.5, name="t", error=DomainError),
    case(M.bezier.split, [0.5], name="t"),
    case(M.bezier.segment, 0.2, NAN, name="t1"),
    case(M.bezier.segment, -1.0, 0.5, name="t0", error=DomainError),
    case(M.bezier.elevate, -1, name="times"),
    case(M.bezier.elevate, "2", name="times"),
    case(M.bezier.flatten, 0.0, name="tolerance"),
    case(M.rational.flatten, NAN, name="tolerance"),
    case(M.bezier.flatten, 1e-300, name="tolerance"),
    case(M.bezier.flatten_parameters, None, name="tolerance"),
    # -- the shared curve contract (Curve), each kind once ------------------------------------
    *[case(curve.length, NAN, name="t0") for curve in CURVES],
    *[case(curve.length, None, 9.0, name="t1", error=DomainError) for curve in CURVES],
    case(M.bezier.length, tolerance=0.0, name="tolerance"),
    case(M.bezier.length, tolerance=1e-20, name="tolerance"),
    case(M.bezier.parameter_at_length, -1.0, name="s", error=DomainError),
    case(M.bspline.parameter_at_length, NAN, name="s"),
    case(M.bezier.spaced_points, 1, name="n"),
    case(M.hermite.sample, 1.5, name="n"),
    case(M.spline.curvature, INF, name="t"),
    case(M.bspline.speed, 3.0, name="t", error=DomainError),
    case(M.hermite.flatten, -1.0, name="tolerance"),
    *[case(curve.evaluate, 2.5, name="t", error=DomainError) for curve in CURVES],
    case(M.hermite, [[0.5, -0.1]], name="t", error=DomainError),
    *[case(curve.derivative, 0.5, -2, name="order") for curve in CURVES],
    # -- conics -------------------------------------------------------------------------------
    case(G.circle, [0.0, 0.0], 0.0, name="radius"),
    case(G.circle, [0.0, 0.0], NAN, name="radius"),
    case(G.circle, [0.0, 0.0, 0.0, 0.0], 1.0, name="center"),
    case(G.circle, [0.0, NAN], 1.0, name="center"),
    case(G.circle, [0.0, 0.0], 1.0, normal=[0.0, 0.0, 1.0], name="normal"),
    case(G.circle, [0.0, 0.0, 0.0], 1.0, normal=[0.0, 0.0, 0.0], name="normal"),
    case(G.circular_arc, [0.0, 0.0], 1.0, 0.0, INF, name="end_angle"),
    case(G.circular_arc, [0.0, 0.0], 1.0, "zero", 1.0, name="start_angle"),
    case(G.circular_arc, [0.0, 0.0], 1.0, 0.0, 1e300, name="end_angle"),
    case(G.circular_arc, [0.0, 0.0], 1.0, 1.0, 1.0, name="end_angle"),
    # -- flattening bounds --------------------------------------------------------------------
    case(G.polyline_deviation, "curve", [[0.0, 0.0]], name="curve"),
    case(G.polyline_deviation, M.bezier, [[0.0, 0.0, 0.0]], name="polyline"),
    case(G.polyline_deviation, M.bezier, [], name="polyline"),
    case(G.polyline_deviation, M.bezier, [[0.0, 0.0], [3.0, 1.0]], [0.0, NAN], name="parameters"),
    case(G.polyline_deviation, M.bezier, [[0.0, 0.0], [3.0, 1.0]], ["a", "b"], name="parameters"),
    case(G.polyline_deviation, M.bezier, [[0.0, 0.0], [3.0, 1.0]], samples=1, name="samples"),
    case(G.second_derivative_bound, M.bspline, name="curve"),
    case(G.chord_distance_bound, M.bspline, name="curve"),
    case(G.chord_distance_bound, M.bezier, 0, name="samples"),
    case(G.chord_distance_bound, M.bezier, 2.5, name="samples"),
    case(G.segments_for_tolerance, M.bezier, 0.0, name="tolerance"),
    case(G.segments_for_tolerance, M.bezier, 1e-320, name="tolerance"),
    case(G.segments_for_tolerance, "curve", 0.1, name="curve"),
    # -- Hermite --------------------------------------------------------------------------------
    case(G.HermiteCurve, [0.0, NAN], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0], name="p0"),
    case(G.HermiteCurve, [0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0], [1.0, 1.0], name="p1"),
    case(G.HermiteCurve, None, [1.0, 0.0], [1.0, 1.0], [1.0, 1.0], name="p0"),
    case(G.HermiteSpline, [[0.0, 0.0]], [[1.0, 0.0]], name="points"),
    case(G.HermiteSpline, LINE2, [[1.0, 0.0]], name="tangents"),
    case(G.HermiteSpline, LINE2, [[1.0, 0.0]] * 2, [1.0, 0.0], name="knots"),
    case(G.HermiteSpline, LINE2, [[1.0, 0.0]] * 2, [0.0, NAN], name="knots"),
    case(G.hermite_coefficients, [NAN], [0.0], [0.0], [0.0], name="p0"),
    case(G.hermite_coefficients, [0.0], "a", [0.0], [0.0], name="p1"),
    case(G.hermite_coefficients, [0.0, 0.0], [0.0, 0.0, 0.0], [0.0], [0.0], name="p0, p1, m0, m1"),
    case(G.hermite_coefficients, [0.0], [0.0], [0.0], 1.0, name="m1"),
    # -- expressions and parametric curves ------------------------------------------------------
    case(G.parse_expression, 3, name="expression"),
    case(G.parse_expression, "t +", name="expression"),
    case(G.parse_expression, "foo(t)", "x", name="x"),
    case(G.parse_expression, "(" * 100 + "t" + ")" * 100, name="expression"),
    case(G.ParametricCurve, "t", "t", domain=(1.0, 0.0), name="domain"),
    case(G.ParametricCurve, "t", "t", domain=(0.0, NAN), name="domain[1]"),
    case(G.ParametricCurve, "t", "t", domain=5, name="domain"),
    case(G.ParametricCurve, None, "t", name="x"),
    case(G.ParametricCurve, "t", "t", "t^", name="z"),
    case(G.ParametricCurve("log(t)", "t", domain=(-1.0, 1.0)).evaluate, -0.5, name="x"),
    case(G.ParametricCurve("1/t", "t", domain=(-1.0, 1.0)).flatten, 0.1, name="x"),
    case(M.parametric.flatten, 0.0, name="tolerance"),
    case(M.parametric.segment_bound, 0.0, name="tolerance"),
    case(M.parametric.derivative_expressions, -1, name="order"),
    case(M.parametric.glsl, "2bad", name="name"),
    case(M.parametric.glsl_expressions, 0, "gl_x", name="name"),
    case(M.parametric.glsl_expressions, -1, name="order"),
    case(G.ParametricCurve.preset, "spiral", name="name"),
    case(G.ParametricCurve.preset, "circle", radius="x", name="radius"),
    case(G.ParametricCurve.preset, "circle", radius=NAN, name="radius"),
    case(G.ParametricCurve.preset, "circle", size=1.0, name="size"),
    case(G.ParametricCurve.preset, "epicycloid", R=0.0, name="R"),
    # -- quaternions -----------------------------------------------------------------------------
    case(G.Quaternion, NAN, name="w"),
    case(G.Quaternion, 1.0, "0", name="x"),
    case(G.Quaternion, 1.0, 0.0, 0.0, None, name="z"),
    case(G.Quaternion.from_array, [1.0, 2.0, 3.0], name="components"),
    case(G.Quaternion.from_array, [1.0, 0.0, 0.0, INF], name="components"),
    case(G.Quaternion.from_scalar_vector, 1.0, [0.0, 1.0], name="vector"),
    case(G.Quaternion.from_axis_angle, [0.0, 0.0, 0.0], 1.0, name="axis"),
    case(G.Quaternion.from_axis_angle, [0.0, 0.0, 1.0], NAN, name="angle"),
    case(G.Quaternion.from_matrix, np.eye(4), name="m"),
    case(G.Quaternion.from_matrix, -np.eye(3), name="m"),
    case(G.Quaternion.from_two_vectors, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], name="a"),
    case(G.Quaternion.from_two_vectors, [1.0, 0.0, 0.0], [NAN, 0.0, 0.0], name="b"),
    case(G.Quaternion.look_at, [0.0, 1.0, 0.0], [0.0, 2.0, 0.0], name="up"),
    case(G.Quaternion.look_at, [0.0, 0.0], name="forward"),
    case(M.quaternion.rotate, [1.0, 2.0], name="v"),
    case(M.quaternion.rotate, [1.0, 2.0, NAN], name="v"),
    case(G.Quaternion(0.0).rotate, [1.0, 0.0, 0.0], name="quaternion"),
    case(M.quaternion.rotate_sandwich, [[1.0, 2.0, 3.0, 4.0]], name="v"),
    case(G.Quaternion(0.0).rotate_sandwich, [1.0, 0.0, 0.0], name="quaternion"),
    case(M.quaternion.dot, 3, name="other"),
    case(G.Quaternion(1e300).__mul__, 1e300, name="q * scalar"),
    case(G.Quaternion(1e-310).inverse, name="inverse()"),  # 1 / |q| overflows
    case(G.hamilton_product, [1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 4.0], name="p"),
    case(G.hamilton_product, [1.0, 0.0, 0.0, 0.0], "abcd", name="q"),
    case(G.hamilton_product, [NAN, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], name="p"),
    case(G.hamilton_product, np.ones((2, 4)), np.ones((3, 4)), name="p, q"),
    case(G.hamilton_product, [1e300, 0.0, 0.0, 0.0], [1e300, 0.0, 0.0, 0.0], name="p * q"),
    case(G.slerp, M.quaternion, M.quaternion, 2.0, name="t", error=DomainError),
    case(G.slerp, [0.0, 0.0, 0.0, 0.0], M.quaternion, 0.5, name="q0"),
    case(G.slerp, M.quaternion, [0.0, 0.0, 1.0], 0.5, name="q1"),
    case(G.reflect, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], name="f"),
    case(G.reflect, G.Quaternion(1.0, 1.0, 0.0, 0.0), [1.0, 0.0, 0.0], name="f"),
    case(G.reflect, [0.0, 0.0, 1.0], [1.0, 0.0], name="x"),
    # -- knots and B-spline curves ----------------------------------------------------------------
    case(G.BSplineCurve, LINE2, degree=0, name="degree"),
    case(G.BSplineCurve, LINE2, degree=3, name="degree"),
    case(G.BSplineCurve, LINE2, degree="1", name="degree"),
    case(G.BSplineCurve, [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], [0.0, 0.0, 1.0, 1.0], 2, name="knots"),
    case(G.BSplineCurve, [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], [0, 0, 0, NAN, 1, 1], 2, name="knots"),
    case(G.BSplineCurve, [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], "abcdef", 2, name="knots"),
    case(G.BSplineCurve, [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], degree=2, weights=[1, -1, 1], name="weights"),
    case(G.BSplineCurve, [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], degree=2, weights=[1, 1], name="weights"),
    case(M.bspline.evaluate, 0.5, method="power", name="method"),
    case(M.bspline.basis_functions, 1.5, name="t", error=DomainError),
    case(M.bspline.insert_knot, 2.0, name="t", error=DomainError),
    case(M.bspline.insert_knot, NAN, name="t"),
    case(M.bspline.insert_knot, 0.5, 5, name="times"),
    case(M.bspline.insert_knot, 0.5, 0, name="times"),
    case(M.bspline.elevate, -1, name="times"),
    case(M.bezier.reduce_degree, 3, name="times"),
    case(M.bezier.reduce_degree, 2, method="constrained", name="times"),
    case(M.bezier.reduce_degree, method="minimax", name="method"),
    case(M.bezier.reduce_degree, tolerance=1e-9, name="tolerance"),
    case(M.bspline.reduce_degree, 2, name="times"),
    case(M.bspline.reduce_degree, tolerance=1e-9, name="tolerance"),
    case(M.bspline.remove_knot, 0.25, name="t"),
    case(M.bspline.remove_knot, 0.0, name="t"),
    case(M.bspline.split, 0.0, name="t", error=DomainError),
    case(M.bspline.split, 1.5, name="t", error=DomainError),
    case(M.bspline.segment, 0.6, 0.2, name="t1"),
    case(M.bspline.segment, 0.2, 1.6, name="t1", error=DomainError),
    case(G.BSplineCurve.from_bezier, [], name="pieces"),
    case(G.BSplineCurve.from_bezier, None, name="pieces"),
    case(G.BSplineCurve.from_bezier, "ab", name="pieces"),
    case(G.BSplineCurve.from_bezier, [M.bezier, "piece"], name="pieces[1]"),
    case(G.BSplineCurve.from_bezier, [M.bezier, M.bezier], name="pieces[1]"),
    case(G.BSplineCurve.from_bezier, [M.bezier], [0.0, NAN], name="breaks"),
    case(G.BSplineCurve.from_bezier, [M.bezier], [1.0, 0.0], name="breaks"),
    case(G.periodic_bspline, LINE2, name="points"),
    case(G.periodic_bspline, [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], 2, domain=(1.0, 0.0), name="domain"),
    case(G.periodic_bspline, [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], 2, weights=[1.0, 1.0], name="weights"),
    case(G.nurbs_arc, [0.0, 0.0], -1.0, 0.0, 1.0, name="radius"),
    case(G.nurbs_circle, [0.0], 1.0, name="center"),
    case(G.clamped_knots, 2, 3, name="n_control"),
    case(G.clamped_knots, 4, 3, (1.0, 1.0), name="domain"),
    case(G.clamped_knots, 4, 3, "ab", name="domain"),
    case(G.uniform_knots, 4, 0, name="degree"),
    case(G.de_boor, KNOTS, 1, [NAN, 1.0], 0.5, name="coefficients"),
    case(G.de_boor, KNOTS, 1, 1.0, 0.5, name="coefficients"),
    case(G.de_boor, KNOTS, 1, [0.0, 1.0], 1.5, name="t", error=DomainError),
    case(G.de_boor, [0.0, 0.0, 1.0], 1, [0.0, 1.0], 0.5, name="knots"),
    case(G.de_boor, KNOTS, -1, [0.0, 1.0], 0.5, name="degree"),
    case(G.knot_domain, [], 1, name="knots"),
    case(G.knot_domain, [[0.0, 1.0]], 1, name="knots"),
    case(G.validate_knots, [0.0, 1.0], 1, 0, name="n_control"),
    case(G.validate_knots, [0.0, 0.0, 1.0, 0.5], 1, 2, name="knots"),
    case(G.interpolating_bspline, [[0.0, 0.0]], name="points"),
    case(G.interpolating_bspline, LINE2, "free", name="end_conditions"),
    case(G.interpolating_bspline, [[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]], name="points"),
    case(G.interpolating_bspline, LINE2, parameterization="arc", name="parameterization"),
    case(G.interpolating_bspline, LINE2, parameterization=NAN, name="parameterization"),
    case(G.interpolating_bspline, LINE2, "clamped", tangents=[1.0, 0.0], name="tangents"),
    case(G.interpolating_bspline, LINE2, "clamped", name="tangents"),
    case(G.solve_banded, (0, 0), [[0.0, 1.0]], [1.0, 1.0], name="band"),
    case(G.solve_banded, (1,), [[1.0]], [1.0], name="bandwidths"),
    case(G.solve_banded, None, [[1.0]], [1.0], name="bandwidths"),
    case(G.solve_banded, (0, 0), [[1.0, 1.0]], [1.0], name="rhs"),
    case(G.solve_banded, (0, 0), np.zeros((1, 0)), np.zeros(0), name="band"),
    # -- surfaces -----------------------------------------------------------------------------------
    case(G.BezierPatch, [[0.0, 0.0, 0.0]], name="control_net"),
    case(G.BezierPatch, np.zeros((0, 2, 3)), name="control_net"),
    case(G.BezierPatch, [[[0.0, 0.0, NAN]]], name="control_net"),
    case(G.BezierPatch, NET, np.zeros((2, 2)), name="weights"),
    case(G.BezierPatch, NET, np.ones(4), name="weights"),
    case(G.BezierPatch.from_homogeneous, np.zeros((2, 2, 1)), name="homogeneous"),
    case(G.BezierPatch.from_homogeneous, np.zeros((2, 2, 4)), name="homogeneous"),
    case(M.patch.evaluate, 1.5, 0.5, name="u", error=DomainError),
    case(M.patch, 0.5, NAN, name="v"),
    case(M.patch.evaluate, "a", 0.5, name="u"),
    case(M.patch.evaluate, [0.1, 0.2], [0.1, 0.2, 0.3], name="u, v"),
    case(M.sphere.evaluate, 0.5, 1.5, name="v", error=DomainError),
    case(M.patch.derivative, 0.5, 0.5, 1.5, name="du"),
    case(M.sphere.derivative, 0.5, 0.5, 0, -1, name="dv"),
    case(M.patch.grid, 1, 3, name="nu"),
    case(M.sphere.grid, 3, [], name="nv"),
    case(M.sphere.grid, [[0.1]], 3, name="nu"),
    case(M.patch.grid_with_normals, 3, [0.5, 2.0], name="nv", error=DomainError),
    case(G.BezierPatch(np.zeros((2, 2, 2))).normal, 0.5, 0.5, name="normal"),
    case(G.BezierPatch(NET).normal, 0.5, 0.5, name="normal"),
    case(G.BezierPatch(NET).grid_with_normals, 3, 3, name="normal"),
    case(M.patch.split_u, 0.0, name="u", error=DomainError),
    case(M.patch.split_v, NAN, name="v"),
    case(M.patch.subpatch, 0.5, 0.2, 0.0, 1.0, name="u0, u1", error=DomainError),
    case(M.patch.isocurve, 0.5, 0.5, name="isocurve"),
    case(M.patch.isocurve, u=2.0, name="u", error=DomainError),
    case(M.patch.elevate, -1, name="du"),
    case(M.patch.bounding_box, 0.0, name="tolerance"),
    case(M.patch.tessellate, 0, name="nu"),
    case(M.patch.tessellate, 4, tolerance=0.1, name="tessellate"),
    case(M.patch.tessellate, tolerance=1e-15, name="tolerance"),
    case(G.BSplineSurface, [[0.0, 0.0, 0.0]], KNOTS, KNOTS, 1, 1, name="control_net"),
    case(G.BSplineSurface, NET, [0.0, 1.0], KNOTS, 1, 1, name="knots_u"),
    case(G.BSplineSurface, NET, KNOTS, [0.0, 0.0, NAN, 1.0], 1, 1, name="knots_v"),
    case(G.BSplineSurface, NET, KNOTS, KNOTS, 0, 1, name="degree_u"),
    case(G.BSplineSurface, NET, KNOTS, KNOTS, 1, 1, [1.0, 1.0], name="weights"),
    case(M.sphere.normal, 0.5, -1.0, name="v", error=DomainError),
    case(M.sphere.insert_knot_u, 5.0, name="u", error=DomainError),
    case(M.sphere.insert_knot_v, 0.5, 3, name="times"),
    case(M.sphere.tessellate, name="tessellate"),
    case(M.sphere.tessellate, tolerance=0.1, nv=3, name="nv"),
    case(M.sphere.tessellate, tolerance=1e-12, name="tolerance"),
    case(G.extrude, M.bezier, [0.0, 0.0, 1.0], name="curve"),
    case(G.extrude, SEGMENT3, [0.0, 0.0, 0.0], name="vector"),
    case(G.extrude, "curve", [0.0, 0.0, 1.0], name="curve"),
    case(G.surface_of_revolution, SEGMENT3, [0.0, 0.0, 0.0], name="axis"),
    case(G.surface_of_revolution, SEGMENT3, [0.0, 0.0, NAN], name="axis"),
    case(G.surface_of_revolution, SEGMENT3, origin=[0.0, 0.0], name="origin"),
    case(G.surface_of_revolution, G.BezierCurve([[1.0, 0.0, 0.0]]), name="profile"),
    case(M.sphere.elevate, 1.5, name="du"),
    case(M.sphere.elevate, 0, -1, name="dv"),
    case(M.sphere.isocurve, name="isocurve"),
    case(M.sphere.isocurve, 0.5, 0.5, name="isocurve"),
    case(M.sphere.isocurve, u=1.5, name="u", error=DomainError),
    case(M.sphere.split_u, 1.0, name="u", error=DomainError),
    case(M.sphere.split_v, -0.5, name="v", error=DomainError),
    case(M.sphere.remove_knot_u, 0.3, name="u"),
    case(M.sphere.remove_knot_v, 0.3, name="v"),
    case(G.surface_of_revolution, SEGMENT3, angle=0.0, name="angle"),
    case(G.surface_of_revolution, SEGMENT3, angle=7.0, name="angle"),
    case(G.surface_of_revolution, SEGMENT3, angle=NAN, name="angle"),
    case(G.interpolating_bspline, LINE2 + [[0.0, 1.0]], periodic="yes", name="periodic"),
    case(G.interpolating_bspline, LINE2 + [[0.0, 1.0]], "clamped", periodic=True, name="periodic"),
    case(G.interpolating_bspline, [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], periodic=True, name="points"),
    case(G.BSplineCurve(LINE2 + [[0.0, 1.0]], degree=2, weights=[0.0, 1.0, 1.0]).evaluate, 0.0, name="t", error=DomainError),
    case(G.BSplineCurve(LINE2 + [[0.0, 1.0]], degree=2, weights=[0.0, 1.0, 1.0]).derivative, [0.5, 0.0], name="t", error=DomainError),
    case(G.BSplineSurface(np.zeros((2, 2, 3)), [0, 0, 1, 1], [0, 0, 1, 1], 1, 1, [[0.0, 1.0], [1.0, 1.0]]).evaluate,
         0.0, 0.0, name="u, v", error=DomainError),
    case(G.BSplineSurface(np.zeros((2, 2, 3)), [0, 0, 1, 1], [0, 0, 1, 1], 1, 1, [[0.0, 1.0], [1.0, 1.0]]).grid,
         3, 3, name="u, v", error=DomainError),
    case(G.nurbs_sphere, radius=0.0, name="radius"),
    case(G.nurbs_sphere, [0.0, 0.0], name="center"),
    case(G.nurbs_torus, major_radius=1.0, minor_radius=2.0, name="minor_radius"),
    case(G.nurbs_cylinder, height=-1.0, name="height"),
    case(G.nurbs_cylinder, axis=[0.0, 0.0, 0.0], name="axis"),
    case(G.ruled, M.bezier, M.bezier, name="curve_a"),
    case(G.ruled, SEGMENT3, 5, name="curve_b"),
    # -- patch sets and tessellation -----------------------------------------------------------------
    case(G.PatchSet, [], name="patches"),
    case(G.PatchSet, None, name="patches"),
    case(G.PatchSet, "ab", name="patches"),
    case(G.PatchSet, [M.patch, G.BezierPatch(np.zeros((2, 2, 2)))], name="patches"),
    case(G.PatchSet.from_indexed, np.zeros((16, 3)), np.full((1, 16), 0.5), name="indices"),
    case(G.PatchSet.from_indexed, np.zeros((16, 3)), np.full((1, 16), 16), name="indices"),
    case(G.PatchSet.from_indexed, np.full((16, 3), NAN), np.zeros((1, 16), dtype=int), name="vertices"),
    case(G.PatchSet.from_indexed, np.zeros((16, 2)), np.zeros((1, 16), dtype=int), name="vertices"),
    case(G.PatchSet.load, "/nonexistent/teapot.txt", name="/nonexistent/teapot.txt"),
    case(G.PatchSet.load, "/nonexistent/teapot.txt", orient="inward", name="orient"),
    case(G.PatchSet.loads, "", "empty.txt", name="empty.txt"),
    case(G.PatchSet.loads, "1\n", orient="in", name="orient"),
    case(G.tea_set, "mug", name="name"),
    case(G.tea_set, "teapot", "inward", name="orient"),
    case(G.tea_set_path, ["teapot"], name="name"),
    case(G.teapot, "inward", name="orient"),
    case(G.teacup, orient=1, name="orient"),
    case(G.teaspoon, orient="outwards", name="orient"),
    case(M.patchset.save, "/nonexistent/teapot.txt", name="patches[0]"),
    case(M.patchset.segment_counts, 0, name="nu"),
    case(M.patchset.unify_counts, [[1]], name="counts"),
    case(M.patchset.tessellate_counts, [[1.5, 2.0]], name="counts"),
    case(M.patchset.tessellate, tolerance=-1.0, name="tolerance"),
    case(M.patchset.edge_continuity, 1, name="samples"),
    case(M.patchset.tessellation_levels, 0.0, name="tolerance"),
    case(G.chordal_error_bound, M.patch, 0, 1, name="nu"),
    case(G.chordal_error_bound, "patch", 1, 1, name="patch"),
    case(G.patch_segment_counts, M.patch, -1.0, name="tolerance"),
    case(G.patch_segment_counts, M.sphere, 0.1, name="patch"),
    case(G.patch_segment_counts, M.patch, 1e-300, name="tolerance"),
    case(G.edge_segment_count, M.patch, "w0", 0.1, name="edge"),
    case(G.edge_segment_count, M.patch, "u0", 1e-300, name="tolerance"),
    case(G.edge_segment_count, None, "u0", 0.1, name="patch"),
    case(G.tessellation_levels, "ab", 0.1, name="patches"),
    case(G.tessellation_levels, 3, 0.1, name="patches"),
    case(G.tessellation_levels, [], 0.1, name="patches"),
    case(G.tessellation_levels, [M.patch], INF, name="tolerance"),
    # -- meshes and files --------------------------------------------------------------------------
    case(G.Mesh, [], [], name="positions"),
    case(G.Mesh, [[0.0, 0.0, 0.0]], [[0, 1, 2]], name="triangles"),
    case(G.Mesh, [[0.0, 0.0, 0.0]] * 3, [[0, 1.5, 2]], name="triangles"),
    case(G.Mesh, [[0.0, 0.0, 0.0]] * 3, [[0, NAN, 2]], name="triangles"),
    case(G.Mesh, [[0.0, 0.0, 0.0]] * 3, "abc", name="triangles"),
    case(G.Mesh, [[0.0, 0.0, 0.0]] * 3, [0, 1, 2], name="triangles"),
    case(G.Mesh, [[0.0, 0.0]] * 3, [[0, 1, 2]], name="positions"),
    case(G.Mesh, [[0.0, 0.0, 0.0]] * 3, [[0, 1, 2]], normals=[[0.0, 0.0, 1.0]], name="normals"),
    case(G.Mesh, [[0.0, 0.0, 0.0]] * 3, [[0, 1, 2]], uvs=[[0.0, INF]] * 3, name="uvs"),
    case(M.mesh.save, "/tmp/mesh.xyz", name="path"),
    case(M.mesh.save_obj, "/nonexistent/mesh.obj", name="path"),
    case(M.mesh.save_stl, "/nonexistent/mesh.stl", name="path"),
    case(M.mesh.save_ply, "/nonexistent/mesh.ply", name="path"),
    case(G.Mesh.merge, [], name="meshes"),
    case(G.Mesh.merge, ["mesh"], name="meshes[0]"),
    case(G.load_mesh, "/tmp/mesh.xyz", name="path"),
    case(G.load_obj, "/nonexistent.obj", name="/nonexistent.obj"),
    case(G.load_stl, "/nonexistent.stl", name="/nonexistent.stl"),
    case(G.load_ply, "/nonexistent.ply", name="/nonexistent.ply"),
    case(G.demo_model, "teapot", name="name"),
    case(G.demo_model, [], name="name"),
    # -- closest points, intersections, areas --------------------------------------------------------
    case(M.bezier.project, [0.5, 0.5, 0.5], name="points"),
    case(M.parametric.project, [[0.5, NAN]], name="points"),
    case(M.sphere.project, [[0.5, 0.5]], name="points"),
    case(M.bezier.intersections, "curve", name="other"),
    case(M.bezier.intersections, SEGMENT3, name="other"),
    case(M.bezier.intersections, M.parametric, name="other"),
    case(SEGMENT3.self_intersections, name="curve"),
    case(G.intersect_curves, M.bezier, None, name="other"),
    case(G.self_intersections, "curve", name="curve"),
    case(M.sphere.area, 1e-16, name="tolerance"),
    case(G.surface_area, [SEGMENT3], name="patches[0]"),
]


# -- one defect at a time: every argument of the main constructors and evaluators, each kind of bad value --
def _with_first(value, replacement: float):
    array = np.array(value, dtype=np.float64)
    array.flat[0] = replacement
    return array


#: Defects by argument kind; each is ``good value -> bad value``.
_COMMON = {"NaN": lambda g: _with_first(g, NAN), "inf": lambda g: _with_first(g, INF), "a string": lambda g: "abc"}
DEFECTS = {
    # an array of fixed rank (points, nets, knot vectors, weights)
    "array": {
        **_COMMON,
        "empty": lambda g: [],
        "a scalar": lambda g: 1.0,
        "an extra axis": lambda g: np.asarray(g, dtype=np.float64)[None],
        "ragged": lambda g: [[0.0], [0.0, 1.0]],
        "None": lambda g: None,
        "complex": lambda g: np.asarray(g, dtype=np.float64) * 1j,
    },
    # parameters: any shape is fine, but values must be finite numbers inside the domain
    "parameter": {**_COMMON, "None": lambda g: None, "outside the domain": lambda g: np.asarray(g) + 1e6},
    "scalar": {**_COMMON, "None": lambda g: None, "a list": lambda g: [g, g], "complex": lambda g: 1j},
    "positive": {**_COMMON, "None": lambda g: None, "zero": lambda g: 0.0, "negative": lambda g: -1.0},
    "integer": {"a float": lambda g: 1.5, "a string": lambda g: "2", "None": lambda g: None, "a bool": lambda g: True},
}


def spec(target, defects: dict[str, str], /, *args, **kwargs):
    """Rows for ``target(*args, **kwargs)`` (a valid call) with each argument in ``defects`` broken each way.

    ``defects`` maps a keyword argument to its kind in :data:`DEFECTS`; a kind
    followed by ``-`` and defect names drops those (values that are valid there).
    """
    good = target(*args, **kwargs)  # the unbroken call must work
    assert good is not None or target is not None
    rows = []
    for argument, kind in defects.items():
        kind, _, allowed = kind.partition("-")
        for defect, make in DEFECTS[kind].items():
            if defect in allowed.split(","):
                continue
            broken = dict(kwargs, **{argument: make(kwargs[argument])})
            error = DomainError if defect == "outside the domain" else GeometryError
            rows.append(
                pytest.param(
                    target, args, broken, argument, error, id=f"{_qualname(target)}[{argument}: {defect}]"
                )
            )
    return rows


P3 = [[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]]
P4 = [[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [4.0, 0.0]]
NET3 = np.random.default_rng(1).uniform(-1.0, 1.0, (3, 3, 3))
T = [0.2, 0.7]
OPTIONAL = "array-None"
GENERATED = [
    *spec(G.bernstein, {"n": "integer", "t": "parameter-outside the domain"}, n=3, t=T),
    *spec(G.bernstein_derivative, {"n": "integer", "order": "integer"}, n=3, t=T, order=1),
    *spec(G.de_casteljau, {"points": "array", "t": "parameter-outside the domain"}, points=P3, t=T),
    *spec(G.de_casteljau_pyramid, {"points": "array", "t": "scalar-complex"}, points=P3, t=0.3),
    *spec(G.de_casteljau_split, {"points": "array-an extra axis", "t": "parameter"}, points=P3, t=0.3),
    *spec(G.bernstein_roots, {"coefficients": "array"}, coefficients=[1.0, -1.0, 2.0]),
    *spec(G.bernstein_min_abs, {"coefficients": "array", "relative": "positive"}, coefficients=[1.0, 2.0], relative=0.5),
    *spec(G.bernstein_product, {"f": "array-an extra axis", "g": "array-an extra axis"}, f=[1.0, 2.0], g=[3.0, 1.0]),
    *spec(G.BezierCurve, {"control_points": "array", "weights": OPTIONAL}, control_points=P3, weights=[1.0, 2.0, 1.0]),
    *spec(G.BezierCurve.from_homogeneous, {"homogeneous": "array"}, homogeneous=[[0.0, 0.0, 1.0], [2.0, 4.0, 2.0]]),
    *spec(M.bezier.evaluate, {"t": "parameter"}, t=T),
    *spec(M.rational.derivative, {"t": "parameter", "order": "integer"}, t=T, order=2),
    *spec(M.bezier.split, {"t": "scalar"}, t=0.4),
    *spec(M.bezier.segment, {"t0": "scalar", "t1": "scalar"}, t0=0.2, t1=0.6),
    *spec(M.bezier.elevate, {"times": "integer"}, times=1),
    *spec(M.rational.flatten, {"tolerance": "positive"}, tolerance=1e-3),
    *spec(M.bspline.length, {"t0": "scalar-None", "t1": "scalar-None", "tolerance": "positive"}, t0=0.1, t1=0.9, tolerance=1e-10),
    *spec(M.spline.parameter_at_length, {"s": "parameter"}, s=[0.5, 1.0]),
    *spec(M.hermite.spaced_points, {"n": "integer"}, n=5),
    *spec(M.parametric.sample, {"n": "integer"}, n=5),
    *spec(M.bspline.curvature, {"t": "parameter"}, t=T),
    *spec(M.spline.speed, {"t": "parameter"}, t=T),
    *spec(M.hermite.flatten, {"tolerance": "positive"}, tolerance=1e-3),
    *spec(G.BSplineCurve, {"control_points": "array", "knots": OPTIONAL, "degree": "integer", "weights": OPTIONAL},
          control_points=P4, knots=[0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0], degree=2, weights=[1.0, 2.0, 1.0, 1.0]),
    *spec(M.bspline.insert_knot, {"t": "scalar", "times": "integer"}, t=0.3, times=1),
    *spec(M.bspline.basis_functions, {"t": "parameter"}, t=T),
    *spec(M.bspline.elevate, {"times": "integer"}, times=1),
    *spec(M.bspline.reduce_degree, {"times": "integer", "tolerance": "positive-None"}, times=1, tolerance=10.0),
    *spec(M.bspline.remove_knot, {"t": "scalar", "times": "integer-None", "tolerance": "positive-None"},
          t=0.5, times=1, tolerance=1e-3),
    *spec(M.bspline.split, {"t": "scalar"}, t=0.3),
    *spec(M.bspline.segment, {"t0": "scalar", "t1": "scalar"}, t0=0.2, t1=0.6),
    *spec(M.bezier.reduce_degree, {"times": "integer", "tolerance": "positive-None"}, times=1, tolerance=10.0),
    *spec(G.periodic_bspline, {"points": "array", "degree": "integer", "weights": OPTIONAL, "domain": "array-complex"},
          points=P4, degree=2, weights=[1.0, 2.0, 1.0, 1.0], domain=[0.0, 1.0]),
    *spec(G.HermiteCurve, {name: "array-an extra axis" for name in ("p0", "p1", "m0", "m1")},
          p0=[0.0, 0.0], p1=[1.0, 0.0], m0=[1.0, 1.0], m1=[1.0, -1.0]),
    *spec(G.HermiteSpline, {"points": "array", "tangents": "array", "knots": OPTIONAL},
          points=P3, tangents=P3, knots=[0.0, 1.0, 3.0]),
    *spec(G.circular_arc, {"center": "array", "radius": "positive", "start_angle": "scalar", "end_angle": "scalar",
                           "normal": OPTIONAL}, center=[0.0, 0.0, 0.0], radius=1.0, start_angle=0.0, end_angle=2.0,
          normal=[0.0, 0.0, 1.0]),
    *spec(G.nurbs_circle, {"center": "array", "radius": "positive"}, center=[0.0, 0.0], radius=1.0),
    *spec(G.interpolating_bspline, {"points": "array", "tangents": "array"}, points=P3, end_conditions="clamped",
          tangents=[[1.0, 0.0], [0.0, 1.0]]),
    *spec(G.clamped_knots, {"n_control": "integer", "degree": "integer", "domain": "array-complex"},
          n_control=5, degree=2, domain=[0.0, 2.0]),
    *spec(G.uniform_knots, {"n_control": "integer", "degree": "integer", "domain": "array-complex"},
          n_control=5, degree=2, domain=[0.0, 2.0]),
    *spec(G.de_boor, {"knots": "array", "degree": "integer", "coefficients": "array-an extra axis",
                      "t": "parameter"}, knots=KNOTS, degree=1, coefficients=[0.0, 2.0], t=T),
    *spec(G.knot_domain, {"knots": "array", "degree": "integer"}, knots=KNOTS, degree=1),
    *spec(G.validate_knots, {"knots": "array", "degree": "integer", "n_control": "integer"},
          knots=KNOTS, degree=1, n_control=2),
    *spec(G.solve_banded, {"band": "array", "rhs": "array-an extra axis"}, bandwidths=(1, 1),
          band=[[0.0, 1.0, 1.0], [4.0, 4.0, 4.0], [1.0, 1.0, 0.0]], rhs=[1.0, 2.0, 3.0]),
    *spec(G.hermite_coefficients, {name: "array-an extra axis" for name in ("p0", "p1", "m0", "m1")},
          p0=[0.0], p1=[1.0], m0=[1.0], m1=[1.0]),
    *spec(G.polyline_deviation, {"polyline": "array", "parameters": OPTIONAL, "samples": "integer"},
          curve=M.bezier, polyline=[[0.0, 0.0], [3.0, 1.0]], parameters=[0.0, 1.0], samples=64),
    *spec(G.segments_for_tolerance, {"tolerance": "positive"}, curve=M.rational, tolerance=1e-3),
    *spec(G.Quaternion, {name: "scalar" for name in "wxyz"}, w=1.0, x=0.0, y=0.0, z=0.0),
    *spec(G.Quaternion.from_array, {"components": "array"}, components=[1.0, 0.0, 0.0, 0.0]),
    *spec(G.Quaternion.from_axis_angle, {"axis": "array", "angle": "scalar"}, axis=[0.0, 0.0, 1.0], angle=0.5),
    *spec(G.Quaternion.from_matrix, {"m": "array"}, m=np.eye(3)),
    *spec(G.Quaternion.from_two_vectors, {"a": "array", "b": "array"}, a=[1.0, 0.0, 0.0], b=[0.0, 1.0, 0.0]),
    *spec(G.Quaternion.look_at, {"forward": "array", "up": "array"}, forward=[0.0, 0.0, -1.0], up=[0.0, 1.0, 0.0]),
    *spec(M.quaternion.rotate, {"v": "array-an extra axis"}, v=[[1.0, 0.0, 0.0]]),
    *spec(G.slerp, {"q0": "array", "q1": "array", "t": "parameter"}, q0=[1.0, 0.0, 0.0, 0.0], q1=[0.0, 1.0, 0.0, 0.0], t=T),
    *spec(G.reflect, {"f": "array", "x": "array-an extra axis"}, f=[0.0, 0.0, 1.0], x=[[1.0, 2.0, 3.0]]),
    *spec(G.hamilton_product, {"p": "array-an extra axis", "q": "array-an extra axis"},
          p=[1.0, 0.0, 0.0, 0.0], q=[0.0, 1.0, 0.0, 0.0]),
    *spec(G.BezierPatch, {"control_net": "array", "weights": OPTIONAL}, control_net=NET3, weights=np.ones((3, 3))),
    *spec(M.patch.evaluate, {"u": "parameter", "v": "parameter"}, u=T, v=T),
    *spec(M.sphere.derivative, {"u": "parameter", "v": "parameter", "du": "integer", "dv": "integer"},
          u=T, v=T, du=1, dv=1),
    *spec(M.sphere.normal, {"u": "parameter", "v": "parameter"}, u=T, v=T),
    *spec(M.patch.grid, {"nu": "parameter-None", "nv": "integer-a float"}, nu=[0.1, 0.5], nv=3),
    *spec(M.sphere.grid_with_normals, {"nu": "parameter-None", "nv": "integer-a float"}, nu=[0.1, 0.5], nv=3),
    *spec(M.patch.subpatch, {name: "scalar" for name in ("u0", "u1", "v0", "v1")}, u0=0.1, u1=0.6, v0=0.2, v1=0.9),
    *spec(M.patch.isocurve, {"u": "scalar-None"}, u=0.3),
    *spec(M.patch.tessellate, {"nu": "integer-None", "nv": "integer-None"}, nu=2, nv=3),
    *spec(M.sphere.tessellate, {"tolerance": "positive-None"}, tolerance=0.05),
    *spec(M.sphere.elevate, {"du": "integer", "dv": "integer"}, du=1, dv=1),
    *spec(M.sphere.split_u, {"u": "scalar"}, u=0.3),
    *spec(M.sphere.split_v, {"v": "scalar"}, v=0.3),
    *spec(M.sphere.isocurve, {"u": "scalar-None"}, u=0.3),
    *spec(M.sphere.isocurve, {"v": "scalar-None"}, v=0.3),
    *spec(M.sphere.remove_knot_u, {"u": "scalar", "times": "integer-None", "tolerance": "positive-None"},
          u=0.25, times=1, tolerance=1e-3),
    *spec(M.sphere.remove_knot_v, {"v": "scalar", "times": "integer-None", "tolerance": "positive-None"},
          v=0.5, times=1, tolerance=1e-3),
    *spec(G.BSplineSurface, {"control_net": "array", "knots_u": "array", "knots_v": "array", "degree_u": "integer",
                             "degree_v": "integer", "weights": OPTIONAL},
          control_net=NET3, knots_u=[0, 0, 0, 1, 1, 1], knots_v=[0, 0, 0.5, 1, 1], degree_u=2, degree_v=1,
          weights=np.ones((3, 3))),
    *spec(G.nurbs_torus, {"center": "array", "major_radius": "positive", "minor_radius": "positive"},
          center=[0.0, 0.0, 0.0], major_radius=2.0, minor_radius=0.5),
    *spec(G.nurbs_cylinder, {"base_center": "array", "radius": "positive", "height": "positive", "axis": "array"},
          base_center=[0.0, 0.0, 0.0], radius=1.0, height=2.0, axis=[0.0, 1.0, 0.0]),
    *spec(G.extrude, {"vector": "array"}, curve=SEGMENT3, vector=[1.0, 0.0, 0.0]),
    *spec(G.surface_of_revolution, {"axis": "array", "origin": "array"}, profile=SEGMENT3, axis=[0.0, 0.0, 1.0],
          origin=[0.0, 0.0, 0.0]),
    *spec(G.PatchSet.from_indexed, {"vertices": "array", "indices": "array"},
          vertices=np.random.default_rng(2).random((16, 3)), indices=np.arange(16).reshape(1, 16)),
    *spec(M.patchset.unify_counts, {"counts": "array"}, counts=[[2, 3]]),
    *spec(M.patchset.tessellate_counts, {"counts": "array"}, counts=[[2, 3]]),
    *spec(M.patchset.edge_continuity, {"samples": "integer"}, samples=5),
    *spec(M.patchset.segment_counts, {"nu": "integer-None"}, nu=2),
    *spec(G.chordal_error_bound, {"nu": "integer", "nv": "integer"}, patch=M.patch, nu=2, nv=3),
    *spec(G.patch_segment_counts, {"tolerance": "positive"}, patch=M.patch, tolerance=0.05),
    *spec(G.edge_segment_count, {"tolerance": "positive"}, patch=M.patch, edge="v1", tolerance=0.05),
    *spec(G.tessellation_levels, {"tolerance": "positive"}, patches=[M.patch], tolerance=0.05),
    *spec(M.bezier.project, {"points": "array-an extra axis"}, points=[[0.5, 0.5]]),
    *spec(M.parametric.project, {"points": "array-an extra axis", "tolerance": "positive-None"},
          points=[[0.5, 0.5]], tolerance=1e-6),
    *spec(M.patch.project, {"points": "array-an extra axis"}, points=[[0.0, 0.0, 0.0]]),
    *spec(M.bezier.intersections, {"tolerance": "positive-None"}, other=M.bspline, tolerance=1e-9),
    *spec(M.bezier.self_intersections, {"tolerance": "positive-None"}, tolerance=1e-9),
    *spec(G.intersect_curves, {"tolerance": "positive-None"}, curve=M.bezier, other=M.bspline, tolerance=1e-9),
    *spec(G.self_intersections, {"tolerance": "positive-None"}, curve=M.bezier, tolerance=1e-9),
    *spec(M.sphere.area, {"tolerance": "positive"}, tolerance=1e-6),
    *spec(G.surface_area, {"tolerance": "positive"}, patches=[M.patch], tolerance=1e-6),
    *spec(G.Mesh, {"positions": "array", "triangles": "array", "normals": OPTIONAL, "uvs": OPTIONAL},
          positions=np.eye(3), triangles=[[0, 1, 2]], normals=np.eye(3), uvs=np.eye(3)[:, :2]),
]


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("target, args, kwargs, name, error", ROWS + GENERATED)
def test_bad_input_raises_a_geometry_error_naming_the_argument(target, args, kwargs, name, error):
    with pytest.raises(error) as caught:
        target(*args, **kwargs)
    message = str(caught.value)
    assert isinstance(caught.value, ValueError)
    assert message.startswith(name), f"message does not start with {name!r}: {message!r}"
    assert len(message) > len(name) + 8, "the message should also say what is wrong"
    assert "np.float64(" not in message and "np.int64(" not in message, "numbers should print plainly"


def _public_callables() -> set[str]:
    """``Class.method`` / function names (defining class) of every audited public callable with arguments."""
    names = set()
    for export in dir(G):
        obj = getattr(G, export)
        module = (getattr(obj, "__module__", None) or "").split(".")
        if export.startswith("_") or export in NOT_CALLED or module[:2] != ["curvepatch", "geometry"] or module[-1] not in AUDITED_MODULES:
            continue
        if not inspect.isclass(obj):
            if callable(obj) and inspect.signature(obj).parameters:
                names.add(obj.__qualname__)
            continue
        for attribute, member in inspect.getmembers(obj):
            if attribute.startswith("_") and attribute not in ("__init__", "__call__", "__mul__"):
                continue
            if isinstance(inspect.getattr_static(obj, attribute), property) or not callable(member):
                continue
            function = getattr(member, "__func__", member)
            owner = function.__qualname__.split(".")[0]
            if not hasattr(function, "__code__") or owner in ("object", "ABC"):
                continue
            parameters = [p for p in inspect.signature(function).parameters if p not in ("self", "cls")]
            if parameters:
                names.add(function.__qualname__)
    return names


def test_every_public_callable_has_a_bad_input_row():
    covered = {_qualname(row.values[0]) for row in ROWS}
    missing = sorted(_public_callables() - covered)
    assert not missing, f"public callables without a bad-input row: {missing}"
