"""Surface area (Surfaces.area, geometry.area.surface_area) and arc length (Curve.length) to a tolerance.

Oracles are closed forms: sphere 4 pi r^2, torus 4 pi^2 R r, open cylinder
2 pi r h, a flat quadrilateral, circles 2 pi r and the parabola's length.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from curvepatch import geometry as G

SURFACES = {
    "sphere": (lambda: G.nurbs_sphere([0.5, 0.0, 1.0], 2.0), 4.0 * math.pi * 4.0),
    "torus": (lambda: G.nurbs_torus([0.0, 0.0, 0.0], 3.0, 0.75), 4.0 * math.pi**2 * 3.0 * 0.75),
    "cylinder": (lambda: G.nurbs_cylinder([0.0, 0.0, 0.0], 1.25, 3.0, [1.0, 1.0, 0.0]), 2.0 * math.pi * 1.25 * 3.0),
    "flat": (lambda: G.BezierPatch([[[0, 0, 0], [0, 2, 0]], [[3, 0, 0], [3, 2, 0]]]), 6.0),
}


@pytest.mark.parametrize("name", sorted(SURFACES))
@pytest.mark.parametrize("tolerance", [1e-4, 1e-8, 1e-12])
def test_area_meets_its_tolerance_against_the_closed_form(name, tolerance):
    build, exact = SURFACES[name]
    surface = build()
    area, estimate = G.surface_area(surface.to_bezier(), tolerance)
    assert estimate <= tolerance * area
    assert abs(area - exact) <= max(tolerance, 1e-14) * exact
    assert surface.area(tolerance) == area


def test_area_of_a_patch_set_is_the_sum_of_its_patches():
    teapot = G.teapot()
    total = teapot.area(1e-10)
    parts = sum(G.surface_area([patch], 1e-10)[0] for patch in teapot.to_bezier())
    assert abs(total - parts) <= 1e-9 * total


def test_area_is_invariant_under_reparameterization_and_subdivision():
    rng = np.random.default_rng(5)
    patch = G.BezierPatch(rng.uniform(-1, 1, (4, 4, 3)), rng.uniform(0.5, 2.0, (4, 4)))
    whole = patch.area(1e-10)
    left, right = patch.split_u(0.3)
    pieces = [q for half in (left, right) for q in half.split_v(0.6)]
    assert abs(G.surface_area(pieces, 1e-10)[0] - whole) <= 3e-10 * whole
    assert abs(patch.transposed().area(1e-10) - whole) <= 3e-10 * whole


def test_a_2d_patch_has_the_area_of_its_region():
    """A planar bilinear map of the unit square onto a trapezoid: area (a + b) h / 2."""
    patch = G.BezierPatch([[[0, 0], [0, 2]], [[4, 0], [3, 2]]])
    assert abs(patch.area(1e-12) - (4 + 3) * 2 / 2) < 1e-12


# -- arc length: the tolerance contract of Curve.length -------------------------------------------
def _parabola_length(a: float) -> float:
    """Length of y = x^2 for x in [-a, a]."""
    return a * math.sqrt(1 + 4 * a * a) + 0.5 * math.asinh(2 * a)


CURVES = {
    "nurbs-circle": (lambda: G.nurbs_circle([0.0, 0.0], 2.5), 2.0 * math.pi * 2.5),
    "parabola": (lambda: G.BezierCurve([[-2.0, 4.0], [0.0, -4.0], [2.0, 4.0]]), _parabola_length(2.0)),
    "bspline-parabola": (
        lambda: G.BSplineCurve([[-2.0, 4.0], [-1.0, 0.0], [1.0, 0.0], [2.0, 4.0]], [0, 0, 0, 0.5, 1, 1, 1], degree=2),
        _parabola_length(2.0),
    ),
    "arc": (lambda: G.nurbs_arc([1.0, 1.0], 3.0, 0.25, 2.5), 3.0 * 2.25),
    "line-cubic": (lambda: G.BSplineCurve([[0.0, 0.0], [1.0, 0.5], [1.5, 0.75], [4.0, 2.0]], degree=3), math.hypot(4, 2)),
}


@pytest.mark.parametrize("name", sorted(CURVES))
@pytest.mark.parametrize("tolerance", [1e-4, 1e-8, 1e-12])
def test_length_meets_its_relative_tolerance(name, tolerance):
    build, exact = CURVES[name]
    assert abs(build().length(tolerance=tolerance) - exact) <= tolerance * exact


def test_length_of_a_cusp_curve_converges():
    """A cubic with a cusp (|C'| has a kink there): the length of both halves, to the tolerance."""
    cusp = G.BezierCurve([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]])
    fine = cusp.length(0.0, 0.5, tolerance=1e-14) + cusp.length(0.5, 1.0, tolerance=1e-14)
    for tolerance in (1e-6, 1e-10):
        assert abs(cusp.length(tolerance=tolerance) - fine) <= tolerance * fine
