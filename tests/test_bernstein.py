"""Bernstein basis, de Casteljau and the scalar Bernstein toolkit (roots, bounds, products)."""

from __future__ import annotations

from fractions import Fraction
from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curvepatch.geometry import (
    GeometryError,
    bernstein,
    bernstein_derivative,
    bernstein_min_abs,
    bernstein_product,
    bernstein_roots,
    de_casteljau,
    de_casteljau_pyramid,
    de_casteljau_split,
)

from ._bezier_exact import exact_basis

PARAMS = [0.0, 0.125, 1 / 3, 0.5, 0.7, 0.9999, 1.0]


@pytest.mark.parametrize("n", range(0, 9))
def test_basis_matches_exact_fractions(n):
    values = bernstein(n, np.array(PARAMS))
    assert values.shape == (len(PARAMS), n + 1)
    for row, t in zip(values, PARAMS):
        exact = [float(x) for x in exact_basis(n, t)]
        np.testing.assert_allclose(row, exact, rtol=1e-14, atol=1e-16)


@settings(max_examples=50, deadline=None)
@given(n=st.integers(0, 40), t=st.lists(st.floats(0, 1), min_size=1, max_size=20))
def test_partition_of_unity_and_nonnegative(n, t):
    values = bernstein(n, np.array(t))
    assert np.all(values >= 0)
    np.testing.assert_allclose(values.sum(axis=-1), 1.0, rtol=0, atol=1e-13)


def test_basis_shapes_follow_parameter_shape():
    assert bernstein(3, 0.5).shape == (4,)
    assert bernstein(3, np.zeros((2, 5))).shape == (2, 5, 4)


@pytest.mark.parametrize("n", [1, 2, 5, 8])
@pytest.mark.parametrize("order", [1, 2, 3])
def test_basis_derivative_matches_exact_polynomial_derivative(n, order):
    t = np.array([0.1, 0.45, 0.8])
    got = bernstein_derivative(n, t, order)
    for i in range(n + 1):
        # b_i^n as a power series sum_k c_k t^k, differentiated exactly.
        coefficients = [Fraction(0)] * (n + 1)
        for j in range(n - i + 1):
            coefficients[i + j] += comb(n, i) * comb(n - i, j) * (-1) ** j
        for _ in range(order):
            coefficients = [k * coefficients[k] for k in range(1, len(coefficients))] or [Fraction(0)]
        for row, tt in zip(got, t):
            exact = sum(c * Fraction(float(tt)) ** k for k, c in enumerate(coefficients))
            assert row[i] == pytest.approx(float(exact), rel=1e-12, abs=1e-12)


def test_basis_derivative_above_degree_is_zero():
    assert np.all(bernstein_derivative(2, [0.3, 0.6], order=3) == 0)


@settings(max_examples=50, deadline=None)
@given(
    n=st.integers(0, 12),
    d=st.integers(1, 4),
    seed=st.integers(0, 2**31),
)
def test_de_casteljau_equals_bernstein_sum(n, d, seed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(-1, 1, (n + 1, d))
    t = rng.uniform(0, 1, 7)
    np.testing.assert_allclose(de_casteljau(points, t), bernstein(n, t) @ points, atol=1e-13)


def test_de_casteljau_pyramid_levels():
    points = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [4.0, 0.0]])
    levels = de_casteljau_pyramid(points, 0.25)
    assert [level.shape[0] for level in levels] == [4, 3, 2, 1]
    np.testing.assert_allclose(levels[1][0], 0.75 * points[0] + 0.25 * points[1])
    np.testing.assert_allclose(levels[-1][0], de_casteljau(points, 0.25), atol=1e-15)


def test_split_halves_are_the_reparameterized_curve():
    rng = np.random.default_rng(3)
    batch = rng.uniform(-1, 1, (5, 6, 3))  # five quintics in 3D
    t = 0.3
    left, right = de_casteljau_split(batch, t)
    u = np.linspace(0, 1, 11)
    for k in range(5):
        np.testing.assert_allclose(de_casteljau(left[k], u), de_casteljau(batch[k], t * u), atol=1e-14)
        np.testing.assert_allclose(de_casteljau(right[k], u), de_casteljau(batch[k], t + (1 - t) * u), atol=1e-14)


def _bernstein_from_power(power: list[float], n: int) -> np.ndarray:
    """Bernstein coefficients of ``sum_k a_k t^k`` at degree ``n``: ``c_i = sum_(k<=i) C(i,k)/C(n,k) a_k`` (exact)."""
    a = [Fraction(x) for x in power] + [Fraction(0)] * (n + 1 - len(power))
    return np.array([float(sum(Fraction(comb(i, k), comb(n, k)) * a[k] for k in range(i + 1))) for i in range(n + 1)])


def _power_from_roots(roots: list[float]) -> list[Fraction]:
    coefficients = [Fraction(1)]
    for r in roots:
        r = Fraction(r)
        shifted = [Fraction(0)] + coefficients
        scaled = [-r * c for c in coefficients] + [Fraction(0)]
        coefficients = [x + y for x, y in zip(shifted, scaled)]
    return coefficients


@pytest.mark.parametrize(
    "roots",
    [[0.3], [0.25, 0.75], [0.5, 0.5], [0.0, 0.6], [1.0], [0.1, 0.2, 0.9], [-0.5, 0.4, 1.5]],
)
def test_roots_of_polynomials_with_known_roots(roots):
    coefficients = _bernstein_from_power(_power_from_roots(roots), len(roots))
    expected = sorted({r for r in roots if 0 <= r <= 1})
    got = bernstein_roots(coefficients)
    assert got.shape == (len(expected),)
    np.testing.assert_allclose(got, expected, atol=1e-7)  # a double root is only resolved to ~sqrt(eps)


def test_roots_absent_and_identically_zero():
    assert bernstein_roots([1.0, 0.2, 3.0]).size == 0
    assert bernstein_roots([0.0, 0.0, 0.0]).size == 0
    assert bernstein_roots([2.0]).size == 0


@settings(max_examples=40, deadline=None)
@given(roots=st.lists(st.floats(0.02, 0.98), min_size=1, max_size=5, unique=True))
def test_roots_random_simple(roots):
    roots = sorted(roots)
    if np.min(np.diff(roots), initial=1.0) < 1e-3:
        roots = roots[:1]
    coefficients = _bernstein_from_power(_power_from_roots(roots), len(roots))
    np.testing.assert_allclose(bernstein_roots(coefficients), roots, atol=1e-9)


@pytest.mark.parametrize("coefficients", [[1.0, 0.001, 1.0], [1.0, -0.5, 1.0], [-2.0, -1.0, -3.0, -0.5], [3.0]])
def test_min_abs_is_a_valid_tight_lower_bound(coefficients):
    n = len(coefficients) - 1
    sampled = float(np.min(np.abs(bernstein(n, np.linspace(0, 1, 100001)) @ coefficients)))
    bound = bernstein_min_abs(coefficients, relative=0.9)
    assert bound <= sampled * (1 + 1e-12)
    assert bound >= 0.9 * sampled * (1 - 1e-6)


def test_min_abs_is_zero_with_a_root():
    assert bernstein_min_abs([1.0, -1.0, 1.0]) == 0.0
    assert bernstein_min_abs([0.0, 1.0]) == 0.0


@settings(max_examples=30, deadline=None)
@given(p=st.integers(0, 6), q=st.integers(0, 6), seed=st.integers(0, 2**31))
def test_product_evaluates_to_product(p, q, seed):
    rng = np.random.default_rng(seed)
    f, g = rng.uniform(-1, 1, p + 1), rng.uniform(-1, 1, q + 1)
    t = np.linspace(0, 1, 9)
    h = bernstein_product(f, g)
    assert h.shape == (p + q + 1,)
    np.testing.assert_allclose(bernstein(p + q, t) @ h, (bernstein(p, t) @ f) * (bernstein(q, t) @ g), atol=1e-13)


# -- bad input -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: bernstein(-1, 0.5), "n"),
        (lambda: bernstein(2.5, 0.5), "n"),
        (lambda: bernstein(1001, 0.5), "n"),
        (lambda: bernstein(3, np.nan), "t"),
        (lambda: bernstein(3, [[0.1], [0.2, 0.3]]), "t"),
        (lambda: bernstein_derivative(3, 0.5, order=-1), "order"),
        (lambda: bernstein_derivative(1, np.inf, order=4), "t"),
        (lambda: de_casteljau([[0, 0], [1]], 0.5), "points"),
        (lambda: de_casteljau(np.zeros((0, 2)), 0.5), "points"),
        (lambda: de_casteljau([[0.0, np.inf]], 0.5), "points"),
        (lambda: de_casteljau([[0.0, 1.0]], np.nan), "t"),
        (lambda: bernstein_roots([]), "coefficients"),
        (lambda: bernstein_roots([1.0, np.nan]), "coefficients"),
        (lambda: de_casteljau_pyramid([[0, 0], [1, 1]], np.nan), "t"),
    ],
)
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(GeometryError, match=rf"^{name}:"):
        call()


def test_high_degree_de_casteljau_stays_finite():
    points = np.random.default_rng(0).uniform(-1, 1, (1500, 2))
    value = de_casteljau(points, np.array([0.0, 0.3, 1.0]))
    assert np.all(np.isfinite(value))
    np.testing.assert_allclose(value[0], points[0])
    np.testing.assert_allclose(value[-1], points[-1])


def test_basis_and_de_casteljau_extrapolate_outside_the_unit_interval():
    t = np.array([-0.5, 1.5])
    np.testing.assert_allclose(bernstein(4, t).sum(axis=-1), 1.0, atol=1e-14)
    points = np.array([[0.0, 1.0], [2.0, -1.0], [3.0, 4.0]])
    # the quadratic in power form: P0 + 2 t (P1 - P0) + t^2 (P0 - 2 P1 + P2)
    power = points[0] + 2 * t[:, None] * (points[1] - points[0]) + t[:, None] ** 2 * (points[0] - 2 * points[1] + points[2])
    np.testing.assert_allclose(de_casteljau(points, t), power, atol=1e-14)
    np.testing.assert_allclose(bernstein(2, t) @ points, power, atol=1e-14)
