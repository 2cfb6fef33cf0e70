"""Hair strands: reproducibility, growth geometry, and the batched Bezier form against single strands."""

from __future__ import annotations

import numpy as np
import pytest

from curvepatch.geometry import CatmullRomSpline, GeometryError, HairStrands, hair_strands


def test_same_seed_same_strands_and_generator_seeds():
    a = hair_strands(200, 6, seed=7)
    b = hair_strands(200, 6, seed=7)
    np.testing.assert_array_equal(a.control_points, b.control_points)
    np.testing.assert_array_equal(a.roots, b.roots)
    assert not np.array_equal(a.control_points, hair_strands(200, 6, seed=8).control_points)
    from_generator = hair_strands(200, 6, seed=np.random.default_rng(7))
    np.testing.assert_array_equal(from_generator.control_points, a.control_points)


@pytest.mark.parametrize("surface", ["scalp", "sphere"])
def test_roots_normals_and_growth(surface):
    radius = 2.5
    strands = hair_strands(3000, 9, surface=surface, radius=radius, cap_angle=1.2, seed=1)
    points = strands.control_points
    assert points.shape == (3000, 9, 3) and len(strands) == 3000
    assert strands.segments_per_strand == 8
    np.testing.assert_allclose(np.linalg.norm(strands.roots, axis=1), radius, rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(strands.normals, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(strands.roots, radius * strands.normals, rtol=1e-14)
    np.testing.assert_array_equal(points[:, 0], strands.roots)
    # Every strand leaves the surface outward and stays outside the (solid) head.
    first_step = points[:, 1] - points[:, 0]
    assert np.all(np.einsum("ij,ij->i", first_step, strands.normals) > 0)
    assert np.linalg.norm(points[:, 1:], axis=-1).min() >= radius * (1 - 1e-12)
    z = strands.normals[:, 2]
    if surface == "scalp":
        assert z.min() >= np.cos(1.2) - 1e-12
        # Uniform in area on the cap: z is uniform on [cos(cap), 1] (Archimedes' hat-box theorem).
        assert np.mean(z) == pytest.approx((1 + np.cos(1.2)) / 2, abs=0.02)
    else:
        assert z.min() < -0.9 and z.max() > 0.9
        assert np.mean(z) == pytest.approx(0.0, abs=0.03)


def test_gravity_droops_and_zero_curl_is_planar():
    straight = hair_strands(500, 8, gravity=0.0, curl=0.0, wander=0.0, length_variation=0.0, length=0.5, seed=3)
    # Straight out along the normal, evenly spaced.
    expected = straight.roots[:, None, :] + np.linspace(0, 0.5, 8)[None, :, None] * straight.normals[:, None, :]
    outside = np.linalg.norm(expected[:, 1:], axis=-1).min() >= 1.001
    assert outside
    np.testing.assert_allclose(straight.control_points, expected, atol=1e-14)
    heavy = hair_strands(500, 8, gravity=3.0, curl=0.0, wander=0.0, seed=3)
    light = hair_strands(500, 8, gravity=0.5, curl=0.0, wander=0.0, seed=3)
    assert heavy.control_points[:, -1, 2].mean() < light.control_points[:, -1, 2].mean()
    # Without curl and wander each strand stays in the plane of its normal and -z (before the head pushes it out).
    free = light.control_points
    plane_normal = np.cross(light.normals, [0.0, 0.0, -1.0])
    lifted = np.linalg.norm(free[:, 1:], axis=-1).min(axis=1) > 1.001
    offsets = np.einsum("skj,sj->sk", free - free[:, :1], plane_normal)[lifted]
    assert lifted.sum() > 100
    np.testing.assert_allclose(offsets, 0.0, atol=1e-12)


def test_batched_bezier_matches_each_strand_exactly():
    strands = hair_strands(40, 7, seed=5)
    bezier = strands.to_bezier_control_points()
    assert bezier.shape == (40 * 6, 4, 3)
    rng = np.random.default_rng(0)
    for i in (0, 17, 39, -1):
        spline = strands.strand(i)
        assert isinstance(spline, CatmullRomSpline)
        np.testing.assert_array_equal(spline.points, strands.control_points[i])
        np.testing.assert_allclose(spline.knots, strands.knots[i], rtol=1e-15)
        rows = bezier[(i % 40) * 6 : (i % 40 + 1) * 6]
        np.testing.assert_allclose(rows, spline.bezier_control_points, atol=1e-15)
        # The rows reproduce the strand's evaluation (the default Horner path).
        t = rng.uniform(*spline.domain, 200)
        k = np.clip(np.searchsorted(spline.knots, t, side="right") - 1, 0, 5)
        u = ((t - spline.knots[k]) / (spline.knots[k + 1] - spline.knots[k]))[:, None]
        b = rows[k]
        via_bezier = (1 - u) ** 3 * b[:, 0] + 3 * u * (1 - u) ** 2 * b[:, 1] + 3 * u**2 * (1 - u) * b[:, 2] + u**3 * b[:, 3]
        np.testing.assert_allclose(via_bezier, spline.evaluate(t), atol=1e-13)
    # Strand joins are continuous inside the batch: span j ends where span j + 1 starts.
    per_strand = bezier.reshape(40, 6, 4, 3)
    np.testing.assert_allclose(per_strand[:, :-1, 3], per_strand[:, 1:, 0], atol=0)
    np.testing.assert_array_equal(per_strand[:, 0, 0], strands.control_points[:, 0])
    assert [type(s) for s in strands][:2] == [CatmullRomSpline, CatmullRomSpline]
    assert strands[3].points.shape == (7, 3)


def test_uniform_and_chordal_batches():
    for parameterization, alpha in (("uniform", 0.0), ("chordal", 1.0), (0.3, 0.3)):
        strands = hair_strands(30, 5, parameterization=parameterization, seed=2)
        chords = np.linalg.norm(np.diff(strands.control_points, axis=1), axis=2)
        np.testing.assert_allclose(np.diff(strands.knots, axis=1), chords**alpha, rtol=1e-14)
        np.testing.assert_allclose(
            strands.to_bezier_control_points()[:4], strands.strand(0).bezier_control_points, atol=1e-15
        )


def test_wrapping_existing_control_points():
    points = np.cumsum(np.random.default_rng(1).normal(size=(3, 5, 3)), axis=1)
    strands = HairStrands(points, parameterization="chordal")
    assert strands.roots is None and strands.normals is None
    np.testing.assert_allclose(strands.to_bezier_control_points()[4:8], CatmullRomSpline(points[1], "chordal").bezier_control_points, atol=1e-14)


def test_bad_input_names_the_argument():
    with pytest.raises(GeometryError, match="n: must be >= 1"):
        hair_strands(0)
    with pytest.raises(GeometryError, match="points_per_strand"):
        hair_strands(10, 1)
    with pytest.raises(GeometryError, match="surface: unknown value 'torus'.*'scalp', 'sphere'"):
        hair_strands(10, surface="torus")
    with pytest.raises(GeometryError, match="radius"):
        hair_strands(10, radius=-1.0)
    with pytest.raises(GeometryError, match="length"):
        hair_strands(10, length=float("nan"))
    with pytest.raises(GeometryError, match="cap_angle"):
        hair_strands(10, cap_angle=4.0)
    with pytest.raises(GeometryError, match="gravity"):
        hair_strands(10, gravity=-1.0)
    with pytest.raises(GeometryError, match="length_variation"):
        hair_strands(10, length_variation=1.5)
    with pytest.raises(GeometryError, match="seed"):
        hair_strands(10, seed=-3)
    with pytest.raises(GeometryError, match="parameterization"):
        hair_strands(10, parameterization="centripital")
    with pytest.raises(GeometryError, match="control_points: expected shape"):
        HairStrands(np.zeros((4, 3)))
    with pytest.raises(GeometryError, match="control_points: non-finite"):
        HairStrands(np.full((1, 3, 3), np.nan))
    with pytest.raises(GeometryError, match="strand 0 repeats a point at 1 -> 2"):
        HairStrands([[[0, 0, 0], [1, 0, 0], [1, 0, 0]]])
    with pytest.raises(GeometryError, match="roots"):
        HairStrands(np.cumsum(np.ones((2, 3, 3)), axis=1), roots=np.zeros((3, 3)))
    strands = hair_strands(5, seed=1)
    with pytest.raises(GeometryError, match="index"):
        strands.strand(5)
