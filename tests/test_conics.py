"""Circular arcs and circles as exact rational quadratics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from curvepatch.geometry import GeometryError, circle, circular_arc


def dense(pieces, count=401):
    t = np.linspace(0, 1, count)
    return np.concatenate([piece.evaluate(t) for piece in pieces])


@pytest.mark.parametrize(
    "start, end, pieces",
    [(0.0, math.pi / 2, 1), (0.0, math.radians(91), 2), (0.3, 0.3 + 2 * math.pi, 4), (1.0, 1.0 - 1.5 * math.pi, 3),
     (0.0, 0.01, 1), (0.0, 5 * math.pi, 10)],
)
def test_arc_is_exact_and_split_into_quarter_pieces(start, end, pieces):
    center, radius = np.array([0.5, -1.5]), 2.5
    arcs = circular_arc(center, radius, start, end)
    assert len(arcs) == pieces
    half = (end - start) / pieces / 2
    for arc in arcs:
        assert arc.is_rational and arc.degree == 2
        np.testing.assert_allclose(arc.weights, [1.0, math.cos(half), 1.0], rtol=1e-15)
        assert abs(2 * half) <= math.pi / 2 * (1 + 1e-12)
    points = dense(arcs)
    np.testing.assert_allclose(np.linalg.norm(points - center, axis=1), radius, rtol=1e-15)
    np.testing.assert_allclose(arcs[0].evaluate(0.0), center + radius * np.array([math.cos(start), math.sin(start)]),
                               atol=1e-15)
    np.testing.assert_allclose(arcs[-1].evaluate(1.0), center + radius * np.array([math.cos(end), math.sin(end)]),
                               atol=1e-14)
    for first, second in zip(arcs, arcs[1:]):
        np.testing.assert_array_equal(first.control_points[-1], second.control_points[0])


@pytest.mark.parametrize("radius", [0.01, 1.0, 7.0])
def test_curvature_is_one_over_radius_with_the_turning_sign(radius):
    t = np.linspace(0, 1, 9)
    for arc in circular_arc([3.0, 4.0], radius, 0.0, 2.0):
        np.testing.assert_allclose(arc.curvature(t), 1 / radius, rtol=1e-12)
    for arc in circular_arc([3.0, 4.0], radius, 2.0, 0.0):
        np.testing.assert_allclose(arc.curvature(t), -1 / radius, rtol=1e-12)


def test_arc_sweeps_counter_clockwise_for_increasing_angles():
    arc = circular_arc([0.0, 0.0], 1.0, 0.0, 1.0)[0]
    angles = np.unwrap(np.arctan2(*arc.evaluate(np.linspace(0, 1, 50))[:, ::-1].T))
    assert np.all(np.diff(angles) > 0)


@pytest.mark.parametrize("radius", [0.5, 1.0, 3.0])
def test_full_circle_length_is_two_pi_r(radius):
    pieces = circle([1.0, 2.0], radius)
    assert len(pieces) == 4
    assert sum(piece.length() for piece in pieces) == pytest.approx(2 * math.pi * radius, rel=1e-12)


def test_full_circle_in_3d_with_a_normal():
    center = np.array([1.0, 2.0, 3.0])
    normal = np.array([1.0, 1.0, 1.0])
    pieces = circle(center, 2.0, normal=normal)
    points = dense(pieces)
    np.testing.assert_allclose(np.linalg.norm(points - center, axis=1), 2.0, rtol=1e-15)
    np.testing.assert_allclose((points - center) @ normal, 0.0, atol=1e-14)
    t = np.linspace(0, 1, 5)
    for piece in pieces:
        np.testing.assert_allclose(piece.curvature(t), 0.5, rtol=1e-12)
    assert sum(piece.length() for piece in pieces) == pytest.approx(4 * math.pi, rel=1e-12)
    # Counter-clockwise seen from the normal's tip: (P - c) x P' points along the normal.
    tangent_turn = np.cross(pieces[0].evaluate(0.5) - center, pieces[0].derivative(0.5))
    assert tangent_turn @ normal > 0


def test_3d_default_normal_is_z_and_a_normal_along_x_works():
    xy = circular_arc([0.0, 0.0, 5.0], 1.0, 0.0, math.pi)
    np.testing.assert_allclose(dense(xy)[:, 2], 5.0)
    np.testing.assert_allclose(xy[0].evaluate(0.0), [1.0, 0.0, 5.0], atol=1e-15)
    yz = circle([0.0, 0.0, 0.0], 1.0, normal=[3.0, 0.0, 0.0])
    np.testing.assert_allclose(dense(yz)[:, 0], 0.0, atol=1e-15)


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(center=[0, 0], radius=0.0, start_angle=0, end_angle=1), "^radius: must be > 0"),
        (dict(center=[0, 0], radius=-1.0, start_angle=0, end_angle=1), "^radius: must be > 0"),
        (dict(center=[0, 0], radius=np.nan, start_angle=0, end_angle=1), "^radius: expected a finite"),
        (dict(center=[0, 0], radius=np.inf, start_angle=0, end_angle=1), "^radius: expected a finite"),
        (dict(center=[0, np.nan], radius=1.0, start_angle=0, end_angle=1), "^center: non-finite"),
        (dict(center=[0, 0], radius=1.0, start_angle=0, end_angle=np.inf), "^end_angle: expected a finite"),
        (dict(center=[0, 0], radius=1.0, start_angle=2.0, end_angle=2.0), "^end_angle: equals start_angle"),
        (dict(center=[0, 0, 0, 0], radius=1.0, start_angle=0, end_angle=1), "^center: expected a 2D or 3D"),
        (dict(center=[0, 0], radius=1.0, start_angle=0, end_angle=1, normal=[0, 0, 1]), "^normal: only for a 3D"),
        (dict(center=[0, 0, 0], radius=1.0, start_angle=0, end_angle=1, normal=[0, 0, 0]), "^normal: has zero length"),
        (dict(center=[0, 0, 0], radius=1.0, start_angle=0, end_angle=1, normal=[0, 1]), "^normal: expected 3"),
    ],
)
def test_bad_input(kwargs, pattern):
    with pytest.raises(GeometryError, match=pattern):
        circular_arc(**kwargs)


def test_circle_bad_radius():
    with pytest.raises(GeometryError, match="^radius:"):
        circle([0.0, 0.0], 0.0)
