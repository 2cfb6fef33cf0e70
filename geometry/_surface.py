"""What every tensor-product surface kind shares (Bezier patches, B-spline/NURBS surfaces).

A surface is a map ``S: [u0, u1] x [v0, v1] -> R^d``,
``S(u, v) = sum_i sum_j f_i(u) g_j(v) H_ij`` for basis functions ``f_i``,
``g_j`` (Bernstein or B-spline) and coefficients ``H_ij`` (homogeneous for a
rational surface, see :mod:`geometry._rational`). Its evaluators produce a
*derivative table* ``T[a, b] = d^(a+b) S / du^a dv^b`` (shape
``(A + 1, B + 1) + K + (d,)`` for ``K`` points). :class:`TensorSurface`
turns the kinds' homogeneous tables into evaluation, partial derivatives,
tensor grids and unit normals, including the limit normal where the
tangent plane degenerates (collapsed edges and poles): everything of the
:class:`~geometry.surface.Surface` contract but the Bezier conversion.
"""

from __future__ import annotations

import abc
from math import comb, factorial
from typing import Callable

import numpy as np

from ._rational import Rational, surface_derivatives
from .surface import Surface
from .validation import MAX_POINTS, GeometryError, as_float_array, as_int, as_parameter, require_finite

#: ``|Su x Sv| <= DEGENERATE * (|Su|^2 + |Sv|^2)`` marks a point without a numerically usable tangent plane.
DEGENERATE = 1e-12

#: ``table_fn(u, v, order) -> T`` with ``T[a, b]`` of shape ``(k, 3)`` for ``a, b <= order``.
TableFunction = Callable[[np.ndarray, np.ndarray, int], np.ndarray]


def as_control_net(value, name: str = "control_net") -> np.ndarray:
    """Validate a control net of shape ``(m + 1, n + 1, d)`` (finite, every axis non-empty); returns float64."""
    array = as_float_array(value, name)
    if array.ndim != 3:
        raise GeometryError(
            f"{name}: expected shape (m + 1, n + 1, d) (rows of control points), got an array of shape "
            f"{array.shape}"
        )
    if min(array.shape) < 1:
        raise GeometryError(f"{name}: every axis needs at least one entry, got shape {array.shape}")
    return require_finite(array, name)


def surface_parameters(u, v, domain_u: tuple[float, float], domain_v: tuple[float, float]):
    """Validate ``u``, ``v`` against their domains and broadcast them to one shape ``S``."""
    u = as_parameter(u, domain_u, "u")
    v = as_parameter(v, domain_v, "v")
    try:
        u, v = np.broadcast_arrays(u, v)
    except ValueError:
        raise GeometryError(
            f"u, v: shapes {u.shape} and {v.shape} do not broadcast; pass arrays of one shape "
            "(or use grid() for a tensor grid)"
        ) from None
    return u, v


def sample_axis(count, name: str, domain: tuple[float, float]) -> np.ndarray:
    """Grid parameters: ``count`` (an int >= 2: uniform samples, ends included) or a 1-D parameter array."""
    if isinstance(count, (int, np.integer)) and not isinstance(count, bool):
        return np.linspace(domain[0], domain[1], as_int(count, name, minimum=2, maximum=MAX_POINTS))
    values = as_parameter(count, domain, name)
    if values.ndim != 1 or values.size < 1:
        raise GeometryError(f"{name}: expected a sample count >= 2 or a 1-D array of parameters")
    return values


def grid_axes(nu, nv, domain_u: tuple[float, float], domain_v: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The parameters of a tensor grid (:func:`sample_axis` along u and v), at most
    :data:`~geometry.validation.MAX_POINTS` points in all."""
    us, vs = sample_axis(nu, "nu", domain_u), sample_axis(nv, "nv", domain_v)
    if us.size * vs.size > MAX_POINTS:
        raise GeometryError(f"nu, nv: a {us.size} x {vs.size} grid exceeds the limit of {MAX_POINTS} points; "
                            "ask for fewer samples")
    return us, vs


def _line_taylor(table: np.ndarray, a: np.ndarray, b: np.ndarray, du: int, dv: int, order: int) -> np.ndarray:
    """Taylor coefficient ``s^order`` of ``d^(du+dv) S / du^du dv^dv`` along ``(u + s a, v + s b)``.

    ``(1 / k!) (a d/du + b d/dv)^k S^(du,dv) = (1 / k!) sum_r C(k, r) a^r b^(k-r) S^(du+r, dv+k-r)``.
    """
    acc = np.zeros(table.shape[2:])
    for r in range(order + 1):
        acc += (comb(order, r) * a**r * b ** (order - r))[:, None] * table[du + r, dv + order - r]
    return acc / factorial(order)


def limit_normals(
    table_fn: TableFunction,
    u: np.ndarray,
    v: np.ndarray,
    domain_u: tuple[float, float],
    domain_v: tuple[float, float],
    max_order: int,
) -> np.ndarray:
    """Unit limit normals at points ``(u, v)`` (flat, ``k``) where ``Su x Sv`` vanishes.

    Approach the point along the line ``(u + s a, v + s b)``, ``s -> 0+``,
    with ``(a, b)`` pointing into the domain (towards its centre, scaled by
    the domain widths). There ``Su x Sv = sum_k s^k C_k`` with
    ``C_k = sum_(i+j=k) Su_i x Sv_j`` (Taylor coefficients of ``Su`` and
    ``Sv`` along the line), so the normal tends to ``C_k / |C_k|`` for the
    first ``C_k`` that is not zero. At a collapsed edge ``u = 0``
    (``Sv = Svv = 0`` there) this is ``C_1 = a Su x Suv``: the classic
    limit normal of the teapot's lid apex. Coefficients up to ``max_order``
    are tried; if all vanish the surface has no tangent plane there (the
    patch is degenerate) and a :class:`GeometryError` says where.
    """
    (u_lo, u_hi), (v_lo, v_hi) = domain_u, domain_v
    a = np.where(u < 0.5 * (u_lo + u_hi), 1.0, -1.0) * (u_hi - u_lo)
    b = np.where(v < 0.5 * (v_lo + v_hi), 1.0, -1.0) * (v_hi - v_lo)
    result = np.zeros((u.size, 3))
    pending = np.arange(u.size)
    # Cheap first pass (first-order term, second derivatives), then everything.
    for table_order in (2, max_order + 1):
        if pending.size == 0:
            break
        table = table_fn(u[pending], v[pending], table_order)
        pa, pb = a[pending], b[pending]
        su = [_line_taylor(table, pa, pb, 1, 0, k) for k in range(table_order)]
        sv = [_line_taylor(table, pa, pb, 0, 1, k) for k in range(table_order)]
        unresolved = np.ones(pending.size, dtype=bool)
        for k in range(1, table_order):
            coefficient = np.zeros((pending.size, 3))
            size = np.zeros(pending.size)
            for i in range(k + 1):
                coefficient += np.cross(su[i], sv[k - i])
                size += np.linalg.norm(su[i], axis=-1) * np.linalg.norm(sv[k - i], axis=-1)
            length = np.linalg.norm(coefficient, axis=-1)
            found = unresolved & (length > DEGENERATE * size)
            result[pending[found]] = coefficient[found] / length[found, None]
            unresolved &= ~found
        pending = pending[unresolved]
    if pending.size:
        i = int(pending[0])
        raise GeometryError(
            f"normal: the surface has no tangent plane at (u, v) = ({float(u[i])!r}, {float(v[i])!r}): Su x Sv and "
            f"its Taylor terms up to order {max_order} vanish (the patch is degenerate there, e.g. "
            "its control net is collinear)"
        )
    return result


def unit_normals(
    su: np.ndarray,
    sv: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    table_fn: TableFunction,
    domain_u: tuple[float, float],
    domain_v: tuple[float, float],
    max_order: int,
) -> np.ndarray:
    """``(Su x Sv) / |Su x Sv|`` for flat ``(k, 3)`` partials; limit normals where it degenerates."""
    cross = np.cross(su, sv)
    length = np.linalg.norm(cross, axis=-1)
    size = np.einsum("ij,ij->i", su, su) + np.einsum("ij,ij->i", sv, sv)
    degenerate = length <= DEGENERATE * size
    normals = np.empty_like(cross)
    regular = ~degenerate
    normals[regular] = cross[regular] / length[regular, None]
    if degenerate.any():
        normals[degenerate] = limit_normals(
            table_fn, u[degenerate], v[degenerate], domain_u, domain_v, max_order
        )
    return normals


class TensorSurface(Rational, Surface):
    """Evaluation, derivatives, grids and normals of a tensor-product surface (Bezier or B-spline).

    A kind provides :attr:`domain`, :attr:`degree` ``(p, q)``,
    :meth:`_homogeneous_table` (pointwise derivative table of its
    coefficients) and :meth:`_basis_matrices` (basis derivatives on a
    grid), and stores its net with :meth:`Rational._set_control`;
    everything here projects the homogeneous tables of rational surfaces
    (two-variable Leibniz rule, :func:`geometry._rational.surface_derivatives`).
    """

    # -- what each kind provides ---------------------------------------------------------
    @property
    @abc.abstractmethod
    def domain(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((u0, u1), (v0, v1))``."""

    @property
    @abc.abstractmethod
    def degree(self) -> tuple[int, int]:
        """Degrees ``(p, q)`` in ``u`` and ``v``."""

    @abc.abstractmethod
    def _homogeneous_table(self, u: np.ndarray, v: np.ndarray, max_du: int, max_dv: int) -> np.ndarray:
        """Derivative table ``(max_du + 1, max_dv + 1) + S + (c,)`` of the coefficients at validated ``u, v``."""

    @abc.abstractmethod
    def _basis_matrices(
        self, us: np.ndarray, vs: np.ndarray, max_du: int, max_dv: int
    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Dense basis derivatives on a grid: ``bu[a]`` ``(nu, rows)``, ``bv[b]`` ``(nv, columns)``."""

    # -- shared --------------------------------------------------------------------------------
    @property
    def control_net(self) -> np.ndarray:
        """Control points ``(rows, columns, d)`` (read-only float64)."""
        return self._control

    def _table(self, u: np.ndarray, v: np.ndarray, max_du: int, max_dv: int) -> np.ndarray:
        """Derivative table ``T[a, b] = S^(a, b)(u, v)`` of the surface itself: ``(max_du + 1, max_dv + 1) + S + (d,)``."""
        table = self._homogeneous_table(u, v, max_du, max_dv)
        return surface_derivatives(table) if self.is_rational else table

    def _grid_table(self, us: np.ndarray, vs: np.ndarray, max_du: int, max_dv: int) -> np.ndarray:
        """Derivative table on the tensor grid ``us x vs``: ``(max_du + 1, max_dv + 1, nu, nv, d)``.

        Separable: with basis matrices ``Bu (nu, rows)`` and ``Bv (nv, columns)``,
        ``T = Bu (Bv H_i)_i``: one small batched product over the net's rows,
        then one matrix product that writes the result.
        """
        bu, bv = self._basis_matrices(us, vs, max_du, max_dv)
        coefficients = self._coefficients
        c = coefficients.shape[2]
        table = np.empty((max_du + 1, max_dv + 1, us.size, vs.size, c))
        for b in range(max_dv + 1):
            inner = np.matmul(bv[b], coefficients).reshape(coefficients.shape[0], vs.size * c)
            for a in range(max_du + 1):
                table[a, b] = (bu[a] @ inner).reshape(us.size, vs.size, c)
        return surface_derivatives(table) if self.is_rational else table

    def evaluate(self, u, v):
        """Points ``S(u, v)``: ``u``, ``v`` in the domain, broadcast to one shape ``S`` -> ``S + (d,)``."""
        u, v = surface_parameters(u, v, *self.domain)
        return self._table(u, v, 0, 0)[0, 0]

    def derivative(self, u, v, du: int = 1, dv: int = 0):
        """Exact partial derivative ``d^(du+dv) S / du^du dv^dv`` at ``(u, v)``: ``S + (d,)``.

        Polynomial: the basis derivatives applied to the net. Rational: the
        homogeneous derivatives through the two-variable Leibniz rule.
        Orders above the degree give zeros.
        """
        du = as_int(du, "du", minimum=0)
        dv = as_int(dv, "dv", minimum=0)
        u, v = surface_parameters(u, v, *self.domain)
        return self._table(u, v, du, dv)[du, dv]

    def grid(self, nu, nv) -> np.ndarray:
        """Points on a tensor grid: ``(nu, nv, d)``, ``grid[i, j] = S(u_i, v_j)``.

        ``nu`` / ``nv``: a sample count (an int >= 2: uniform over the
        domain, ends included) or a 1-D array of parameters in the domain.
        Polynomial surfaces cost two matrix products (as :meth:`_grid_table`,
        without the table); rational ones add the projection.
        """
        us, vs = grid_axes(nu, nv, *self.domain)
        if self.is_rational:
            return self._grid_table(us, vs, 0, 0)[0, 0]
        (bu,), (bv,) = self._basis_matrices(us, vs, 0, 0)
        inner = np.matmul(bv, self._control).reshape(self._control.shape[0], -1)
        return (bu @ inner).reshape(us.size, vs.size, self.dimension)

    def _require_3d(self, what: str) -> None:
        if self.dimension != 3:
            raise GeometryError(f"{what}: needs a 3D surface, this one has dimension {self.dimension}")

    def _normal_table(self, u: np.ndarray, v: np.ndarray, order: int) -> np.ndarray:
        return self._table(u, v, order, order)

    def _max_normal_order(self) -> int:
        # Su x Sv of a polynomial piece has degree <= 2(p + q) - 2 along any line.
        p, q = self.degree
        return max(2 * (p + q) - 2, 2)

    def _unit_normals(self, su: np.ndarray, sv: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return unit_normals(su, sv, u, v, self._normal_table, *self.domain, self._max_normal_order())

    def normal(self, u, v):
        """Unit normal ``(Su x Sv) / |Su x Sv|`` at ``(u, v)``: ``S + (3,)`` (3D surfaces).

        Where ``Su x Sv`` vanishes (a collapsed edge or pole, e.g. the
        teapot's lid apex or a sphere's poles) the limit normal from the next
        Taylor terms is returned (:func:`limit_normals`): finite and unit,
        equal to the limit of the normals of nearby points.
        """
        self._require_3d("normal")
        u, v = surface_parameters(u, v, *self.domain)
        flat_u, flat_v = u.reshape(-1), v.reshape(-1)
        table = self._table(flat_u, flat_v, 1, 1)
        return self._unit_normals(table[1, 0], table[0, 1], flat_u, flat_v).reshape(u.shape + (3,))

    def grid_with_normals(self, nu, nv) -> tuple[np.ndarray, np.ndarray]:
        """Points and unit normals on a tensor grid: two ``(nu, nv, 3)`` arrays (see :meth:`grid`, :meth:`normal`)."""
        self._require_3d("grid_with_normals")
        us, vs = grid_axes(nu, nv, *self.domain)
        table = self._grid_table(us, vs, 1, 1)
        uu, vv = np.meshgrid(us, vs, indexing="ij")
        normals = self._unit_normals(
            table[1, 0].reshape(-1, 3), table[0, 1].reshape(-1, 3), uu.reshape(-1), vv.reshape(-1)
        )
        return table[0, 0], normals.reshape(us.size, vs.size, 3)
