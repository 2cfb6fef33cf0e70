"""The contracts every curve kind shares, and the algorithms built on them.

A curve is a map ``C: [a, b] -> R^d``. Each kind implements only

* ``domain``      -- the parameter interval ``(a, b)``;
* ``dimension``   -- ``d``;
* ``evaluate(t)`` -- points, shape ``S + (d,)`` for parameters of shape ``S``;
* ``derivative(t, order)`` -- exact derivatives, same shape;
* ``to_bezier()`` -- the exact piecewise (rational) Bezier form the GPU draws;

and inherits curvature, arc length, arc-length reparameterization, uniform
sampling and adaptive flattening from :class:`Curve`. Kinds with natural
breakpoints (splines) override :meth:`Curve.breakpoints` so that quadrature
never straddles a join where the curve is only C^k.

Two further contracts cover what has no place in one Bezier list:

* :class:`NativeCurve` -- a curve with no exact (rational) polynomial form
  (:attr:`Curve.has_bezier_form` is False). It owns its segment bound
  (:meth:`NativeCurve.segment_bound`) and its GLSL (:meth:`NativeCurve.glsl`),
  so a renderer evaluates it natively without knowing its kind.
* :class:`CurveFamily` -- many curves in one object (hair strands), whose
  exact Bezier form is one array of equal-degree pieces plus the curve each
  piece belongs to (:class:`BezierNets`), built in one vectorized pass.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .validation import MAX_POINTS, GeometryError, as_int, as_parameter, as_scalar, positive_scalar

if TYPE_CHECKING:  # pragma: no cover
    from .bezier import BezierCurve

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)
#: Bisection depth cap of the adaptive quadrature (2^-40 of a piece).
_MAX_QUADRATURE_DEPTH = 40
#: Most intervals the adaptive quadrature refines at once (bounds time and memory).
_MAX_QUADRATURE_INTERVALS = 1 << 15
#: Smallest relative length tolerance: a 16-point sum carries ~1e-16 relative round-off.
MIN_LENGTH_TOLERANCE = 1e-15


class Curve(abc.ABC):
    """Abstract parametric curve ``C(t)``, ``t`` in :attr:`domain`, values in ``R^d``."""

    #: True when :meth:`to_bezier` gives the curve exactly; a kind without an exact (rational)
    #: polynomial form derives from :class:`NativeCurve` instead, which sets it False.
    has_bezier_form: ClassVar[bool] = True

    # -- what each kind provides ---------------------------------------------------
    @property
    @abc.abstractmethod
    def domain(self) -> tuple[float, float]:
        """Parameter interval ``(a, b)``."""

    @property
    @abc.abstractmethod
    def dimension(self) -> int:
        """Number of coordinates ``d`` of each point."""

    @abc.abstractmethod
    def evaluate(self, t):
        """Points ``C(t)``: shape ``S + (d,)`` for ``t`` of shape ``S``."""

    @abc.abstractmethod
    def derivative(self, t, order: int = 1):
        """``d^order C / dt^order`` at ``t``: shape ``S + (d,)``."""

    @abc.abstractmethod
    def to_bezier(self) -> list["BezierCurve"]:
        """Exact piecewise Bezier form (rational where needed), in parameter order."""

    def breakpoints(self) -> np.ndarray:
        """Sorted parameters (ends included) between which the curve is C-infinity."""
        return np.array(self.domain, dtype=np.float64)

    # -- shared algorithms ----------------------------------------------------------
    def __call__(self, t):
        return self.evaluate(t)

    def _check_t(self, t, name: str = "t") -> np.ndarray:
        return as_parameter(t, self.domain, name)

    def curvature(self, t):
        """Curvature ``kappa(t)``, shape ``S``.

        2D: signed, ``(x'y'' - y'x'') / |C'|^3`` (positive turning left).
        Other dimensions: unsigned, ``sqrt(|C'|^2 |C''|^2 - (C'.C'')^2) / |C'|^3``
        (``|C' x C''| / |C'|^3`` in 3D). Where the speed ``|C'|`` is zero
        (a cusp, or everywhere on a curve whose control points coincide) the
        curvature is reported as ``inf``: the limit of ``kappa`` towards a cusp,
        and no finite value exists there.
        """
        d1 = np.asarray(self.derivative(t, 1))
        d2 = np.asarray(self.derivative(t, 2))
        speed2 = np.einsum("...i,...i->...", d1, d1)
        if self.dimension == 2:
            numerator = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
        else:
            cross2 = speed2 * np.einsum("...i,...i->...", d2, d2) - np.einsum("...i,...i->...", d1, d2) ** 2
            numerator = np.sqrt(np.maximum(cross2, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            kappa = numerator / speed2**1.5
        return np.where(speed2 > 0, kappa, np.inf)

    def speed(self, t):
        """``|C'(t)|``, shape ``S``."""
        return np.linalg.norm(self.derivative(t, 1), axis=-1)

    def length(self, t0: float | None = None, t1: float | None = None, tolerance: float = 1e-12) -> float:
        """Arc length ``int_{t0}^{t1} |C'(t)| dt`` (defaults: the whole domain).

        Adaptive Gauss-Legendre: each piece between :meth:`breakpoints` is
        bisected until a 16-point rule and its two halves agree to within
        the interval's share (by parameter width) of ``tolerance`` times the
        total; the sum of the halves is returned. Contract: the result is
        within ``tolerance`` relative (``>= 1e-15``, float64 round-off) of
        the true length, the summed disagreements being an estimate of the
        coarse rule's error that the refined sum improves on (tested against
        closed forms for circles, parabolas and lines, and at cusps, where
        ``|C'|`` has a kink). Capped at 40 halvings and 2^15 intervals in
        refinement (or 4 per input interval, if more), so it always
        terminates; past the caps the tolerance is no longer promised.
        ``t1 < t0`` gives a negative length.
        """
        tolerance = positive_scalar(tolerance, "tolerance")
        if tolerance < MIN_LENGTH_TOLERANCE:
            raise GeometryError(
                f"tolerance: {tolerance!r} is below float64 round-off for a length; use >= {MIN_LENGTH_TOLERANCE}"
            )
        lo, hi = self.domain
        a = lo if t0 is None else float(self._check_t(as_scalar(t0, "t0"), "t0"))
        b = hi if t1 is None else float(self._check_t(as_scalar(t1, "t1"), "t1"))
        if a == b:
            return 0.0
        sign = 1.0
        if b < a:
            a, b, sign = b, a, -1.0
        cuts = self.breakpoints()
        edges = np.concatenate([[a], cuts[(cuts > a) & (cuts < b)], [b]])
        return sign * float(np.sum(self._adaptive_lengths(edges[:-1], edges[1:], tolerance)))

    def _gauss_length(self, a: np.ndarray, b: np.ndarray, nodes=_GL_NODES, weights=_GL_WEIGHTS) -> np.ndarray:
        """Fixed-order Gauss-Legendre length of each interval ``[a_k, b_k]``."""
        half = 0.5 * (b - a)
        t = (0.5 * (a + b))[:, None] + half[:, None] * nodes[None, :]
        return half * (self.speed(t) @ weights)

    def _adaptive_lengths(self, a: np.ndarray, b: np.ndarray, tolerance: float) -> np.ndarray:
        """Lengths of intervals ``[a_k, b_k]`` to relative ``tolerance`` (vectorized bisection)."""
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        result = np.zeros(a.shape)
        owner = np.arange(a.size)
        whole = self._gauss_length(a, b)
        interval_limit = max(_MAX_QUADRATURE_INTERVALS, 4 * a.size)
        # Each interval may contribute error in proportion to its width, so
        # the summed error stays below tolerance * (total length).
        budget_per_width = tolerance * max(float(np.abs(whole).sum()), np.finfo(float).tiny) / max(
            float(np.sum(b - a)), np.finfo(float).tiny
        )
        for depth in range(_MAX_QUADRATURE_DEPTH + 1):
            mid = 0.5 * (a + b)
            left = self._gauss_length(a, mid)
            right = self._gauss_length(mid, b)
            refined = left + right
            last = depth == _MAX_QUADRATURE_DEPTH or 2 * a.size > interval_limit
            done = (np.abs(refined - whole) <= budget_per_width * (b - a)) | last
            np.add.at(result, owner[done], refined[done])
            keep = ~done
            if not keep.any():
                break
            a = np.concatenate([a[keep], mid[keep]])
            b = np.concatenate([mid[keep], b[keep]])
            whole = np.concatenate([left[keep], right[keep]])
            owner = np.concatenate([owner[keep], owner[keep]])
        return result

    def _length_table(self, pieces_per_span: int = 32) -> tuple[np.ndarray, np.ndarray]:
        """Parameter grid and cumulative arc length on it (for arc-length inversion)."""
        cuts = self.breakpoints()
        grid = np.unique(
            np.concatenate([np.linspace(cuts[k], cuts[k + 1], pieces_per_span + 1) for k in range(cuts.size - 1)])
        )
        lengths = self._adaptive_lengths(grid[:-1], grid[1:], 1e-13)
        return grid, np.concatenate([[0.0], np.cumsum(lengths)])

    def parameter_at_length(self, s):
        """Parameter ``t`` where the arc length from the domain start equals ``s``.

        ``s`` (any shape ``S``) must lie in ``[0, length()]``. A cumulative
        length table brackets each ``s``; safeguarded Newton steps
        (``dt = (s - L(t)) / |C'(t)|``, kept inside the bracket, with ``L(t)``
        from the adaptive quadrature so cusps inside a table cell cost no
        accuracy) converge to about 1e-12 relative. At a zero-speed point the
        bisection fallback keeps the step finite.
        """
        grid, cumulative = self._length_table()
        total = cumulative[-1]
        s = as_parameter(s, (0.0, float(total)), "s")
        flat = s.reshape(-1)
        k = np.clip(np.searchsorted(cumulative, flat, side="right") - 1, 0, grid.size - 2)
        lo, hi = grid[k].copy(), grid[k + 1].copy()
        base = cumulative[k]
        span = np.maximum(cumulative[k + 1] - base, np.finfo(float).tiny)
        t = lo + (hi - lo) * np.clip((flat - base) / span, 0.0, 1.0)
        # Only unconverged entries iterate: converged means the length residual
        # is at round-off level or the Newton step no longer moves t.
        active = np.flatnonzero((flat > 0.0) & (flat < total))
        for _ in range(50):
            if not active.size:
                break
            ta, ka = t[active], k[active]
            error = base[active] + self._adaptive_lengths(grid[ka], ta, 1e-13) - flat[active]
            lo[active] = np.where(error < 0, ta, lo[active])
            hi[active] = np.where(error > 0, ta, hi[active])
            speed = self.speed(ta)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(speed > 0, error / speed, np.inf)
            candidate = ta - step
            inside = (candidate > lo[active]) & (candidate < hi[active])
            new_t = np.where(inside, candidate, 0.5 * (lo[active] + hi[active]))
            exact = np.abs(error) <= 1e-14 * total
            t[active] = np.where(exact, ta, new_t)
            settled = exact | (np.abs(new_t - ta) <= 4e-16 * np.maximum(1.0, np.abs(ta)))
            active = active[~settled]
        lo_end, hi_end = self.domain
        t = np.where(flat <= 0.0, lo_end, np.where(flat >= total, hi_end, t))
        return t.reshape(s.shape)

    def spaced_points(self, n: int):
        """``n`` points at equal arc-length spacing, ends included: shape ``(n, d)``, ``n`` at most
        :data:`geometry.validation.MAX_POINTS`."""
        n = as_int(n, "n", minimum=2, maximum=MAX_POINTS)
        total = self.length()
        return self.evaluate(self.parameter_at_length(np.linspace(0.0, total, n)))

    def sample(self, n: int):
        """``n`` points at uniformly spaced parameters, ends included: shape ``(n, d)``, ``n`` at most
        :data:`geometry.validation.MAX_POINTS`."""
        n = as_int(n, "n", minimum=2, maximum=MAX_POINTS)
        lo, hi = self.domain
        return self.evaluate(np.linspace(lo, hi, n))

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Closest point (point inversion): the global nearest parameter of each query point.

        ``points``: shape ``S + (d,)`` (one point: ``(d,)``). Returns
        ``(t, distance)``, each of shape ``S``: the parameter in :attr:`domain`
        of the nearest curve point and ``|C(t) - q|``. Global, not a local
        Newton result: every critical point of the squared distance on every
        Bezier piece is isolated by subdivision of its Bernstein form and
        refined by safeguarded Newton, and piece ends are candidates too
        (:mod:`geometry.closest`), so cusps, corners and queries on the
        evolute (several equidistant nearest points; one is returned) are
        handled. Vectorized over the query points.
        """
        from .closest import project_to_curve

        return project_to_curve(self, points)

    def intersections(self, other: "Curve", tolerance: float | None = None):
        """Every intersection of this 2D curve with ``other`` (2D): a :class:`geometry.intersect.CurveIntersections`.

        Points carry their parameters on both curves; tangential ones are
        flagged, overlapping stretches reported as parameter ranges. See
        :func:`geometry.intersect.intersect_curves` for ``tolerance``.
        """
        from .intersect import intersect_curves

        return intersect_curves(self, other, tolerance)

    def self_intersections(self, tolerance: float | None = None):
        """Where this 2D curve crosses itself: :func:`geometry.intersect.self_intersections`."""
        from .intersect import self_intersections

        return self_intersections(self, tolerance)

    def flatten(self, tolerance: float) -> np.ndarray:
        """Polyline ``(m, d)`` within ``tolerance`` of the curve (max distance).

        Flattens each piece of :meth:`to_bezier` adaptively (see
        :meth:`BezierCurve.flatten`) and joins them without duplicate vertices.
        """
        tolerance = positive_scalar(tolerance, "tolerance")
        pieces = [piece.flatten(tolerance) for piece in self.to_bezier()]
        if not pieces:
            raise GeometryError(
                f"to_bezier: {type(self).__name__}.to_bezier() returned no pieces; every curve kind must give at least one"
            )
        return np.concatenate([pieces[0]] + [p[1:] for p in pieces[1:]], axis=0)


#: Parameters at which :meth:`NativeCurve.segment_bound` samples ``|C''|``.
_BOUND_SAMPLES = 512
#: Allowance of :meth:`NativeCurve.segment_bound` for what falls between its samples.
_BOUND_MARGIN = 1.25


class NativeCurve(Curve):
    """A curve with no exact (rational) polynomial form, evaluated natively everywhere.

    Such a kind implements the :class:`Curve` contract less :meth:`to_bezier`
    (which refuses here), overrides :meth:`Curve.flatten` (which otherwise
    flattens the Bezier pieces), and provides :meth:`glsl`: GLSL 4.30 source
    defining ``<name>_domain``, ``<name>_position(float t)``,
    ``<name>_derivative(float t)`` and ``<name>_second_derivative(float t)``
    (``vec3`` results, ``z = 0`` for 2D curves). A renderer draws it at the
    uniform count of :meth:`segment_bound`.
    """

    has_bezier_form: ClassVar[bool] = False

    def to_bezier(self) -> list["BezierCurve"]:
        """Refused: the curve has no exact Bezier form (see :meth:`flatten`, :meth:`glsl`)."""
        raise GeometryError(
            f"to_bezier: {self!r} is not polynomial, so it has no exact Bezier form; "
            "it is evaluated natively (evaluate()/flatten() on the CPU, glsl() for the GPU)"
        )

    @abc.abstractmethod
    def flatten(self, tolerance: float) -> np.ndarray:
        """Polyline ``(m, d)`` within ``tolerance`` of the curve, from the curve itself."""

    @abc.abstractmethod
    def glsl(self, name: str = "parametric") -> str:
        """GLSL 4.30 source of the curve's position and first two derivatives, prefixed ``name``."""

    def project(self, points, tolerance: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Closest point of each query point, from the curve itself (no Bezier form to subdivide).

        ``points``: ``S + (d,)``; returns ``(t, distance)``, each ``S``.
        Guarantee: the distance is at most ``d* + 2 tolerance`` (``d*`` the
        true distance): chords of :meth:`segment_bound` ``(tolerance)``
        uniform segments bracket the nearest point, and Newton from every
        chord within ``2 tolerance`` of the nearest one refines it to
        round-off at an interior minimum (:func:`geometry.closest.project_to_native_curve`).
        ``tolerance`` (object units) defaults to ``1e-6`` times the diagonal
        of the box of 512 samples.
        """
        from .closest import project_to_native_curve

        if tolerance is None:
            samples = self.sample(_BOUND_SAMPLES)
            diagonal = float(np.linalg.norm(samples.max(axis=0) - samples.min(axis=0)))
            tolerance = 1e-6 * diagonal if diagonal > 0 else 1e-6
        tolerance = positive_scalar(tolerance, "tolerance")
        return project_to_native_curve(self, points, tolerance)

    def segment_bound(self, tolerance: float) -> int:
        """Uniform segments in ``t`` that keep the chords within ``tolerance`` (object units) of the curve.

        The chord of a piece of parameter length ``h`` deviates from the curve
        by at most ``h^2 / 8 max|C''|``; with ``max|C''|`` from 512 samples
        (times 1.25 for what falls between them),
        ``N = ceil((b - a) sqrt(max|C''| / (8 tolerance)))``, at least 1.
        """
        tolerance = positive_scalar(tolerance, "tolerance")
        lo, hi = self.domain
        t = np.linspace(lo, hi, _BOUND_SAMPLES)
        second = float(np.linalg.norm(self.derivative(t, 2), axis=-1).max()) * _BOUND_MARGIN
        return max(1, math.ceil((hi - lo) * math.sqrt(second / (8.0 * tolerance)))) if second > 0 else 1


@dataclass(frozen=True)
class BezierNets:
    """Polynomial Bezier pieces of one degree ``n``, many curves at once.

    ``control_points``: ``(P, n + 1, d)``, piece ``p`` on its own ``u`` in
    [0, 1]; ``curve_of_piece``: ``(P,)`` int64, the curve each piece belongs
    to. A curve's pieces are consecutive and in parameter order, and the
    curves are numbered ``0 .. curve_count - 1`` in order.
    """

    control_points: np.ndarray
    curve_of_piece: np.ndarray
    curve_count: int

    @property
    def count(self) -> int:
        """Number of pieces ``P``."""
        return self.control_points.shape[0]

    @property
    def degree(self) -> int:
        return self.control_points.shape[1] - 1

    @property
    def dimension(self) -> int:
        return self.control_points.shape[2]

    def first_pieces(self) -> np.ndarray:
        """``(P,)`` bool: True where a piece starts its curve."""
        first = np.ones(self.count, dtype=bool)
        first[1:] = self.curve_of_piece[1:] != self.curve_of_piece[:-1]
        return first


class CurveFamily(abc.ABC):
    """Many curves of one kind held as one object (e.g. hair strands), drawn without a per-curve loop.

    A family provides :attr:`dimension`, ``len()``, :meth:`curve` (one
    member as a :class:`Curve`) and :meth:`to_bezier` (every member's exact
    Bezier pieces as one :class:`BezierNets`); it inherits iteration and
    :meth:`frame_points`.
    """

    @property
    @abc.abstractmethod
    def dimension(self) -> int:
        """Number of coordinates ``d`` of each point."""

    @abc.abstractmethod
    def __len__(self) -> int:
        """Number of curves."""

    @abc.abstractmethod
    def curve(self, index: int) -> Curve:
        """Member ``index`` (negative counts from the end) as a :class:`Curve`."""

    @abc.abstractmethod
    def to_bezier(self) -> BezierNets:
        """Exact Bezier pieces of every member, grouped by curve (:class:`BezierNets`)."""

    @property
    def piece_count(self) -> int:
        """Number of pieces :meth:`to_bezier` gives (a kind that knows it without converting overrides this)."""
        return self.to_bezier().count

    def __iter__(self):
        return (self.curve(i) for i in range(len(self)))

    def __getitem__(self, index: int) -> Curve:
        return self.curve(index)

    def frame_points(self) -> np.ndarray:
        """Points ``(N, d)`` whose box holds the family (for framing): the pieces' control points.

        A kind whose curves pass through known points (interpolating splines) may give those.
        """
        return self.to_bezier().control_points.reshape(-1, self.dimension)
