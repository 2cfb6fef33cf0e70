"""The contracts every surface kind shares: :class:`Surfaces` (what a renderer draws) and :class:`Surface`.

:class:`Surfaces` is one or more surfaces given exactly as Bezier patches:

* ``dimension``       -- ``d`` of every point;
* ``to_bezier()``     -- a flat tuple of :class:`~geometry.patch.BezierPatch`, in a stable order;
* ``bounding_box()``  -- ``(lo, hi)``, each ``(d,)``, containing the surfaces.

A :class:`~geometry.patchset.PatchSet` (a collection of patches with shared
edges) is one. :class:`Surface` adds the map of one parameter rectangle,
``S: [u0, u1] x [v0, v1] -> R^d``:

* ``domain``               -- ``((u0, u1), (v0, v1))``;
* ``evaluate(u, v)``       -- points ``S + (d,)`` for parameters broadcast to shape ``S``;
* ``derivative(u, v, du, dv)`` -- exact partial derivatives, same shape;
* ``normal(u, v)``         -- unit normals ``S + (3,)`` (3D surfaces);
* ``breakpoints()``        -- ``(bu, bv)``: ``to_bezier()`` holds the patch on
  ``[bu_i, bu_(i+1)] x [bv_j, bv_(j+1)]`` at index ``i * (bv.size - 1) + j``
  (row-major), reparameterized to [0, 1]^2.

Tensor-product kinds (Bezier patches, B-spline/NURBS surfaces) get all of it
from :class:`geometry._surface.TensorSurface`.
"""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .patch import BezierPatch


class Surfaces(abc.ABC):
    """One or more surfaces in exact Bezier form: :meth:`to_bezier`, :meth:`bounding_box`, :attr:`dimension`."""

    @property
    @abc.abstractmethod
    def dimension(self) -> int:
        """Number of coordinates ``d`` of each point."""

    @abc.abstractmethod
    def to_bezier(self) -> tuple["BezierPatch", ...]:
        """The exact Bezier patches, flat and in a stable order."""

    @abc.abstractmethod
    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned box ``(lo, hi)`` (each ``(d,)``) that contains the surfaces."""

    def area(self, tolerance: float = 1e-10) -> float:
        """Surface area (``d >= 2``) to relative ``tolerance`` (``>= 1e-14``).

        Adaptive tensor Gauss-Legendre on the :meth:`to_bezier` patches with
        an error estimate held below ``tolerance * area``
        (:func:`geometry.area.surface_area`, which also returns the estimate).
        """
        from .area import surface_area

        return surface_area(self.to_bezier(), tolerance)[0]


class Surface(Surfaces):
    """One parametric surface ``S(u, v)`` on the rectangle :attr:`domain`, values in ``R^d``."""

    @property
    @abc.abstractmethod
    def domain(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((u0, u1), (v0, v1))``."""

    @abc.abstractmethod
    def evaluate(self, u, v):
        """Points ``S(u, v)``: ``u``, ``v`` broadcast to one shape ``S`` -> ``S + (d,)``."""

    @abc.abstractmethod
    def derivative(self, u, v, du: int = 1, dv: int = 0):
        """``d^(du+dv) S / du^du dv^dv`` at ``(u, v)``: ``S + (d,)``."""

    @abc.abstractmethod
    def normal(self, u, v):
        """Unit normals at ``(u, v)``: ``S + (3,)`` (3D surfaces)."""

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Closest point (point inversion) of each query point: the global nearest ``(u, v)``.

        ``points``: ``S + (d,)``. Returns ``(uv, distance)``: ``S + (2,)``
        parameters in :attr:`domain` and ``S`` distances ``|S(u, v) - q|``.
        Subdivision of the :meth:`to_bezier` nets discards every sub-patch
        whose net box is farther than a point already found, then projected
        Newton runs from each survivor, clamped to its patch
        (:func:`geometry.closest.project_to_patches`), so edges, corners and
        degenerate corners (poles) are candidates like interior points.
        """
        from .closest import project_to_surface

        return project_to_surface(self, points)

    def breakpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """``(bu, bv)``: parameters between which :meth:`to_bezier`'s patches lie (ends included)."""
        (u0, u1), (v0, v1) = self.domain
        return np.array([u0, u1], dtype=np.float64), np.array([v0, v1], dtype=np.float64)

    def __call__(self, u, v):
        return self.evaluate(u, v)
