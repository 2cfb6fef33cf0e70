"""Curve-curve and self-intersections (geometry.intersect) against the bezier package and exact cases.

The bezier package's own functional fixtures (tests/data/bezier, copied from
its repository) give 53 curve pairs with their intersection parameters as
exact fractions or hex floats: every one must be found, none added.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curvepatch import geometry as G

DATA = Path(__file__).parent / "data" / "bezier"


def _number(value) -> float:
    if isinstance(value, str):
        return float.fromhex(value) if value.startswith(("0x", "-0x")) else float(Fraction(value))
    return float(value)


def _fixture_curves() -> dict[str, G.BezierCurve]:
    raw = json.loads((DATA / "curves.json").read_text())
    return {
        key: G.BezierCurve(np.array([[_number(x) for x in row] for row in entry["control_points"]]).T)
        for key, entry in raw.items()
    }


CURVES = _fixture_curves()
CASES = json.loads((DATA / "curve_intersections.json").read_text())


def _overlap_case(case) -> bool:
    """A fixture whose curves share a stretch (not only extensions that meet at the ends)."""
    s = [_number(x) for x in case["curve1_params"]]
    return case["type"] == "coincident" and len(s) == 2 and _coincide(case, s)


def _coincide(case, s) -> bool:
    first, second = CURVES[case["curve1"]], CURVES[case["curve2"]]
    middle = first.evaluate(np.linspace(s[0], s[1], 7))
    return bool(np.all(second.project(middle)[1] < 1e-12))


@pytest.mark.parametrize("case", CASES, ids=[f"bezier-{c['id']}-{c['type']}" for c in CASES])
def test_bezier_package_fixture(case):
    first, second = CURVES[case["curve1"]], CURVES[case["curve2"]]
    found = first.intersections(second)
    s = np.array([_number(x) for x in case["curve1_params"]])
    t = np.array([_number(x) for x in case["curve2_params"]])
    if _overlap_case(case):
        assert len(found) == 0
        assert found.overlaps.shape == (1, 2, 2)
        np.testing.assert_allclose(np.sort(found.overlaps[0, 0]), np.sort(s), atol=1e-12)
        np.testing.assert_allclose(np.sort(found.overlaps[0, 1]), np.sort(t), atol=1e-12)
        return
    assert found.overlaps.shape == (0, 2, 2)
    assert len(found) == s.size, f"expected {s.size} intersections, found {found.parameters}"
    order = np.argsort(s)
    # Tangential intersections are double roots: their parameters are determined to ~sqrt(round-off) by the
    # distance alone; the tangency system pins them much tighter, which this tolerance still leaves room for.
    atol = 1e-7 if case["type"] == "tangent" else 1e-12
    if "same curvature" in case.get("note", ""):
        atol = 1e-5  # a triple root: the tangency system is singular as well; round-off^(1/3)
    np.testing.assert_allclose(found.parameters[:, 0], s[order], atol=atol)
    np.testing.assert_allclose(found.parameters[:, 1], t[order], atol=atol)
    np.testing.assert_allclose(found.points, first.evaluate(found.parameters[:, 0]), atol=1e-14)
    np.testing.assert_allclose(second.evaluate(found.parameters[:, 1]), found.points, atol=1e-9)
    if case["type"] == "tangent":
        assert found.tangential.any()
    if case["type"] == "standard":
        d1 = first.derivative(found.parameters[:, 0])
        d2 = second.derivative(found.parameters[:, 1])
        sine = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        crossing = sine > 1e-3 * np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)
        assert not found.tangential[crossing].any()


def _bezier_package_parameters(first: G.BezierCurve, second: G.BezierCurve) -> np.ndarray:
    import bezier  # a test dependency (the "test" extra)

    a = bezier.Curve(np.asfortranarray(first.control_points.T), degree=first.degree)
    b = bezier.Curve(np.asfortranarray(second.control_points.T), degree=second.degree)
    return a.intersect(b).T


STANDARD = [c for c in CASES if c["type"] == "standard"]


@pytest.mark.parametrize("case", STANDARD, ids=[f"bezier-{c['id']}" for c in STANDARD])
def test_agrees_with_the_bezier_package(case):
    """Transversal fixtures: the package's own answer (computed now) and ours agree."""
    first, second = CURVES[case["curve1"]], CURVES[case["curve2"]]
    theirs = _bezier_package_parameters(first, second)
    theirs = theirs[np.lexsort((theirs[:, 1], theirs[:, 0]))]
    ours = first.intersections(second).parameters
    # The package may report a crossing at a shared end once per side; compare the distinct ones.
    theirs = theirs[np.r_[True, np.any(np.abs(np.diff(theirs, axis=0)) > 1e-9, axis=1)]]
    assert ours.shape == theirs.shape
    np.testing.assert_allclose(ours, theirs, atol=1e-9)


def test_two_circles_meet_at_the_exact_points():
    first, second = G.nurbs_circle([0.0, 0.0], 1.0), G.nurbs_circle([1.0, 0.0], 1.0)
    found = first.intersections(second)
    expected = np.array([[0.5, math.sqrt(3) / 2], [0.5, -math.sqrt(3) / 2]])
    assert len(found) == 2 and not found.tangential.any()
    for point in expected:
        assert np.min(np.linalg.norm(found.points - point, axis=1)) < 1e-14
    np.testing.assert_allclose(second.evaluate(found.parameters[:, 1]), found.points, atol=1e-14)


@pytest.mark.parametrize("gap", [0.0, 1e-3])
def test_circles_touching_outside_and_apart(gap):
    first, second = G.nurbs_circle([0.0, 0.0], 1.0), G.nurbs_circle([2.0 + gap, 0.0], 1.0)
    found = first.intersections(second)
    if gap:
        assert len(found) == 0
        return
    assert len(found) == 1 and found.tangential.all()
    np.testing.assert_allclose(found.points[0], [1.0, 0.0], atol=1e-12)


def test_a_line_through_a_cubic_loop():
    """y(t) = 9 t (1 - t) on this cubic: the line y = 1 meets it where t (1 - t) = 1/9."""
    loop = G.BezierCurve([[0.0, 0.0], [3.0, 3.0], [-2.0, 3.0], [1.0, 0.0]])
    line = G.BezierCurve([[-1.0, 1.0], [2.0, 1.0]])
    found = loop.intersections(line)
    root = math.sqrt(1.0 - 4.0 / 9.0)
    np.testing.assert_allclose(found.parameters[:, 0], [(1 - root) / 2, (1 + root) / 2], atol=1e-14)
    x = loop.evaluate(found.parameters[:, 0])[:, 0]
    np.testing.assert_allclose(found.parameters[:, 1], (x + 1.0) / 3.0, atol=1e-14)


def test_the_loop_crosses_itself_once():
    """Its y = 9 t (1 - t) is symmetric about t = 1/2, so the crossing has t0 + t1 = 1."""
    loop = G.BezierCurve([[0.0, 0.0], [3.0, 3.0], [-2.0, 3.0], [1.0, 0.0]])
    found = loop.self_intersections()
    assert len(found) == 1
    t0, t1 = found.parameters[0]
    assert t0 < t1
    np.testing.assert_allclose(loop.evaluate(t0), loop.evaluate(t1), atol=1e-14)
    np.testing.assert_allclose(t0 + t1, 1.0, atol=1e-14)


def test_overlapping_stretch_is_a_range():
    curve = G.BSplineCurve([[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 1.0], [4.0, 0.0]], degree=3)
    piece = G.BezierCurve(curve.to_bezier()[0].segment(0.25, 0.75).control_points)
    found = curve.intersections(piece)
    assert len(found) == 0 and found.overlaps.shape == (1, 2, 2)
    lo, hi = curve.breakpoints()[:2]
    np.testing.assert_allclose(found.overlaps[0, 0], [lo + 0.25 * (hi - lo), lo + 0.75 * (hi - lo)], atol=1e-12)
    np.testing.assert_allclose(found.overlaps[0, 1], [0.0, 1.0], atol=1e-12)


def test_closed_curve_start_is_not_a_self_crossing_and_a_figure_eight_is():
    assert len(G.nurbs_circle([0.0, 0.0], 1.0).self_intersections()) == 0
    t = np.linspace(0.0, 2.0 * math.pi, 17)[:-1]
    eight = G.interpolating_bspline(np.stack([np.sin(t), np.sin(2 * t) / 2], axis=-1))
    found = eight.self_intersections()
    assert len(found) == 1
    np.testing.assert_allclose(eight.evaluate(found.parameters[0, 0]), eight.evaluate(found.parameters[0, 1]), atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=4, max_size=4),
       st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=3, max_size=3))
def test_every_sign_change_of_a_sampled_crossing_is_found(first_points, second_points):
    """Each crossing of dense polylines (a sign change of the side) is near a reported intersection."""
    first, second = G.BezierCurve(first_points), G.BezierCurve(second_points)
    found = first.intersections(second)
    for point in found.points:
        assert second.project(point)[1] < 1e-8 and first.project(point)[1] < 1e-12
    a = first.sample(400)
    b = second.sample(400)
    for i in range(a.shape[0] - 1):
        p, r = a[i], a[i + 1] - a[i]
        q, s = b[:-1], np.diff(b, axis=0)
        denom = r[0] * s[:, 1] - r[1] * s[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = ((q[:, 0] - p[0]) * s[:, 1] - (q[:, 1] - p[1]) * s[:, 0]) / denom
            v = ((q[:, 0] - p[0]) * r[1] - (q[:, 1] - p[1]) * r[0]) / denom
        hits = np.flatnonzero((u > 0.01) & (u < 0.99) & (v > 0.01) & (v < 0.99))
        for k in hits:
            point = p + u[k] * r
            s_here = (i + u[k]) / (a.shape[0] - 1)
            if any(min(o[0]) - 0.01 <= s_here <= max(o[0]) + 0.01 for o in found.overlaps):
                continue  # a crossing of the polylines inside a stretch the curves share
            assert len(found) and np.min(np.linalg.norm(found.points - point, axis=1)) < 0.05


def _kinds_2d() -> dict[str, G.Curve]:
    points = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 1.5], [4.0, 0.0], [3.0, -2.0]])
    return {
        "bspline": G.BSplineCurve(points, degree=3),
        "nurbs": G.BSplineCurve(points, degree=2, weights=[1.0, 2.0, 0.5, 1.0, 3.0, 1.0]),
        "catmull-rom": G.CatmullRomSpline(points),
        "hermite-spline": G.HermiteSpline(points[:3], [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]], knots=[0.0, 2.0, 3.0]),
        "kappa": G.KappaCurve(points),
        "hermite": G.HermiteCurve([0.0, 0.0], [4.0, 0.0], [6.0, 9.0], [6.0, -9.0]),
    }


@pytest.mark.parametrize("name", sorted(_kinds_2d()))
def test_every_kind_meets_a_circle_where_its_samples_cross_it(name):
    """Parameters are in each curve's own domain, and the count is the sign changes of |C - c| - r."""
    curve = _kinds_2d()[name]
    ring = G.nurbs_circle([2.0, 0.25], 1.3)
    found = curve.intersections(ring)
    np.testing.assert_allclose(curve.evaluate(found.parameters[:, 0]), found.points, atol=1e-13)
    np.testing.assert_allclose(ring.evaluate(found.parameters[:, 1]), found.points, atol=1e-9)
    side = np.linalg.norm(curve.evaluate(np.linspace(*curve.domain, 20001)) - [2.0, 0.25], axis=1) - 1.3
    assert len(found) == np.count_nonzero(np.sign(side[1:]) != np.sign(side[:-1]))


def test_collinear_segments_overlap_and_crossing_segments_do_not():
    diagonal = G.BezierCurve([[0.0, 0.0], [1.0, 1.0]])
    longer = G.BezierCurve([[-1.0, -1.0], [3.0, 3.0]])
    found = diagonal.intersections(longer)
    assert len(found) == 0
    np.testing.assert_allclose(found.overlaps, [[[0.0, 1.0], [0.25, 0.5]]], atol=1e-12)
    found = diagonal.intersections(G.BezierCurve([[0.0, 1.0], [1.0, 0.0]]))
    assert found.overlaps.shape == (0, 2, 2)
    np.testing.assert_allclose(found.parameters, [[0.5, 0.5]], atol=1e-15)
