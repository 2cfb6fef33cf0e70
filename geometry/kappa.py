"""kappa-curves: piecewise quadratic curves with their curvature maxima at the points.

Yan, Schiller, Wilensky, Carr, Schaefer, "kappa-Curves: Interpolation at
Local Maximum Curvature", ACM TOG 36(4), 2017 (implemented from the paper's
formulation as written up in ``reference/kappa-curves.md``, not from its code).

Segment ``i`` is the quadratic Bezier ``c_i(u) = (1-u)^2 a_i + 2u(1-u) c_i + u^2 b_i``
with a free middle point ``c_i``; neighbours meet at the join
``b_i = a_(i+1) = (1 - lambda_i) c_i + lambda_i c_(i+1)``, so the curve is G1
by construction. Each user point ``p_i`` is reached at ``u = t_i``, the
parameter of maximum curvature of its segment. Three couplings are solved by
fixed-point iteration (a tolerance and an iteration cap):

1. ``lambda_i = sqrt(A) / (sqrt(A) + sqrt(B))`` with the triangle areas
   ``A = |Delta(a_i, c_i, c_(i+1))|``, ``B = |Delta(c_i, c_(i+1), b_(i+1))|``
   of the current curve (1/2 in a cold start's first iteration); each square
   root gets ``+1e-10`` (in normalized coordinates) so collinear input gives
   1/2. This choice makes |curvature| equal on both sides of the join (G2 up
   to sign at inflections).
2. joins from ``lambda``.
3. ``t_i``: the root in [0, 1] of the cubic
   ``|v|^2 t^3 + 3 v.w t^2 + (2|w|^2 - v.w) t - |w|^2``, ``v = b_i - a_i``,
   ``w = a_i - p_i`` (the condition "the maximum-curvature parameter
   ``(a - c).(a - 2c + b) / |a - 2c + b|^2`` of the segment through ``p_i`` at
   ``t_i`` equals ``t_i``"); ``f(0) = -|w|^2 <= 0 <= f(1) = |b_i - p_i|^2``,
   so a bracketing safeguarded Newton iteration always finds it.
4. with ``t`` and ``lambda`` frozen, ``c_i(t_i) = p_i`` is linear in the middle points:
   ``(1-lambda_(i-1))(1-t_i)^2 c_(i-1) + [lambda_(i-1)(1-t_i)^2 + 2t_i(1-t_i)
   + (1-lambda_i) t_i^2] c_i + lambda_i t_i^2 c_(i+1) = p_i`` --
   tridiagonal (open) or cyclic tridiagonal (closed), solved in O(n).

Open curves: points ``p_0 .. p_(n+1)``, the interior points give ``n``
segments and the end points are the fixed first/last joins (curvature minima
there). Closed curves: ``n`` points, ``n`` segments, indices mod ``n``.

The construction is planar (it uses signed areas), so points are 2D.
Internally the points are centred on their centroid and scaled to unit RMS
radius, which makes the epsilon and the tolerance relative and keeps
similarity transforms commuting with the solve.

Convergence. The plain iteration (steps 1-4) converges linearly, at a rate
that approaches 1 as the number of points grows (docs/splines-catmull-rom-kappa.md
gives the measured step ratios): sliding
the joins tangentially along nearly coincident neighbouring parabolas
barely changes the conditions, so that error mode decays slowly. The solver
therefore switches, once a plain step is below :data:`NEWTON_SWITCH`, to
Newton's method on the joins (:meth:`_Problem.join_system`: the residual of
every join depends on three neighbouring joins, so each Newton step is one
O(n) block tridiagonal solve) and always finishes with a plain iteration,
whose middle-point change is the reported :attr:`KappaCurve.final_step`.
Well-spread input (jittered regular polygons of 10 to 100 points) reaches
a 1e-12 step in about ten iterations where the plain iteration needs
hundreds; uneven spacing, flat stretches (inflections) and dense sampling
(a 1e-12 step at 1000 points is below what the ill-conditioned joins allow)
can stall at the cap, as the reference notes, and the best iterate is
returned with ``converged == False``.
"""

from __future__ import annotations

import warnings

import numpy as np

from .validation import GeometryError, as_int, as_parameter, as_point, as_points, positive_scalar
from .bezier import BezierCurve
from .curve import Curve

#: Added to each square root of a triangle area in the lambda rule (normalized units).
LAMBDA_EPSILON = 1e-10
#: Largest plain step (normalized units) at which the solver switches to Newton polishing.
NEWTON_SWITCH = 1e-3
#: ... and once the plain iteration is slow: a step more than this fraction of the previous one.
NEWTON_WHEN_RATIO_ABOVE = 0.2
#: Most Newton steps per attempt (quadratic convergence needs a handful).
NEWTON_STEPS = 20
#: A full Newton step may raise the squared residual by up to this factor (a non-monotone watchdog).
NEWTON_WATCHDOG = 1000.0
#: An attempt that has not cut the squared residual by 1e6 after this many steps is abandoned.
NEWTON_PROBATION = 5
#: Iteration cap of the safeguarded Newton solve of the cubic (bisection alone needs 53).
_CUBIC_ITERATIONS = 100


class ConvergenceWarning(UserWarning):
    """An iterative solve stopped at its iteration cap before meeting its tolerance; the best iterate is kept."""


def unit_interval_cubic_root(a, b, c, d, guess=None) -> np.ndarray:
    """Root in [0, 1] of ``a t^3 + b t^2 + c t + d`` where ``f(0) <= 0 <= f(1)``, elementwise.

    Safeguarded Newton (the ``rtsafe`` rule): the bracket ``[lo, hi]`` with
    ``f(lo) <= 0 <= f(hi)`` shrinks every step; a Newton step that would leave
    it, or that does not at least halve the step before it, is replaced by
    bisection, so it converges on every input (double and triple roots
    included, to the accuracy floating point allows at a multiple root) and
    never divides by a zero slope. An entry stops once its Newton correction
    is below ``4e-16`` (an ulp near 1) or ``|f(t)|`` is below its rounding
    error ``4e-16 (|a| t^3 + |b| t^2 + |c| t + |d|)`` (where its sign is
    noise). ``guess``
    (default 1/2) seeds the iteration; all arrays share one shape.
    """
    a, b, c, d = (np.asarray(x, dtype=np.float64) for x in (a, b, c, d))
    lo = np.zeros(a.shape)
    hi = np.ones(a.shape)
    t = np.full(a.shape, 0.5) if guess is None else np.clip(np.asarray(guess, dtype=np.float64), 0.0, 1.0)
    previous_step = np.full(a.shape, 2.0)
    magnitudes = 4e-16 * np.abs(a), 4e-16 * np.abs(b), 4e-16 * np.abs(c), 4e-16 * np.abs(d)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(_CUBIC_ITERATIONS):
            f = ((a * t + b) * t + c) * t + d
            slope = (3.0 * a * t + 2.0 * b) * t + c
            newton = f / slope
            # Rounding bound of f at t: below it the sign of f is noise.
            noise = ((magnitudes[0] * t + magnitudes[1]) * t + magnitudes[2]) * t + magnitudes[3]
            # Done: |f| at its rounding level, or a sub-ulp correction (NaN, a zero slope, stays active).
            active = (np.abs(f) > noise) & ~(np.abs(newton) <= 4e-16)
            if not active.any():
                break
            below = f < 0
            lo = np.where(below, t, lo)
            hi = np.where(below, hi, t)
            candidate = t - newton
            use_newton = (candidate >= lo) & (candidate <= hi) & (np.abs(2.0 * newton) <= np.abs(previous_step))
            step = np.where(use_newton, newton, t - 0.5 * (lo + hi))
            step = np.where(active, step, 0.0)
            t = t - step
            previous_step = np.where(active, step, previous_step)
    return np.clip(t, 0.0, 1.0)


def max_curvature_parameter(start, end, point, guess=None) -> np.ndarray:
    """Step 3 for complex-encoded 2D points: ``t`` with ``point`` at the curvature maximum.

    The root in [0, 1] of ``|v|^2 t^3 + 3 v.w t^2 + (2|w|^2 - v.w) t - |w|^2``,
    ``v = end - start``, ``w = start - point``. A point on a segment end is a
    triple root there (``f = |v|^2 t^3`` or ``|v|^2 (t - 1)^3``), which
    floating point resolves only to about ``eps^(1/3)``, so those two cases
    return 0 and 1 exactly.
    """
    v = end - start
    w = start - point
    # The root is scale invariant: scale v, w to O(1) so their squares cannot under- or overflow, by a
    # power of two per part (exact; a complex division by a subnormal size would itself overflow).
    size = np.maximum(np.abs(v), np.abs(w))
    _, exponent = np.frexp(np.where(size > 0, size, 1.0))
    v = np.ldexp(v.real, -exponent) + 1j * np.ldexp(v.imag, -exponent)
    w = np.ldexp(w.real, -exponent) + 1j * np.ldexp(w.imag, -exponent)
    vv = v.real**2 + v.imag**2
    ww = w.real**2 + w.imag**2
    vw = (v.conjugate() * w).real
    t = unit_interval_cubic_root(vv, 3.0 * vw, 2.0 * ww - vw, -ww, guess)
    return np.where(point == start, 0.0, np.where(point == end, 1.0, t))


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the 2D cross product of complex-encoded vectors."""
    return (u.conjugate() * v).imag


def _thomas_factor(lower: list, diag: list, upper: list) -> tuple[list, list]:
    """LU factors of a tridiagonal matrix: inverse pivots and ``upper / pivot``.

    The recurrences are sequential (each pivot needs the previous one), so
    this is a plain loop over Python floats: for the curve sizes edited
    interactively (tens to hundreds of points) that is cheaper than the
    dozens of small numpy calls per level of a vectorized cyclic reduction.
    """
    n = len(diag)
    inverse = [0.0] * n
    ratio = [0.0] * n
    previous = 0.0
    for i in range(n):
        w = 1.0 / (diag[i] - lower[i] * previous)
        inverse[i] = w
        previous = ratio[i] = upper[i] * w
    return inverse, ratio


def _thomas_substitute(lower: list, inverse: list, ratio: list, rhs: list) -> list:
    """Forward and back substitution with :func:`_thomas_factor`'s factors (any scalar rhs type)."""
    n = len(rhs)
    y = [0.0] * n
    previous = 0.0
    for i in range(n):
        previous = y[i] = (rhs[i] - lower[i] * previous) * inverse[i]
    for i in range(n - 2, -1, -1):
        y[i] -= ratio[i] * y[i + 1]
    return y


def _solve_tridiagonal(lower, diag, upper, rhs, cyclic: bool) -> np.ndarray:
    """Solve ``lower_i x_(i-1) + diag_i x_i + upper_i x_(i+1) = rhs_i`` (complex rhs, shared matrix).

    ``cyclic``: ``lower_0`` multiplies ``x_(n-1)`` (top-right corner) and
    ``upper_(n-1)`` multiplies ``x_0`` (bottom-left). Sherman-Morrison: with
    ``gamma = -diag_0`` the matrix is ``T + u v^T``,
    ``u = (gamma, 0.., upper_(n-1))``, ``v = (1, 0.., lower_0 / gamma)``,
    where ``T`` is tridiagonal with ``diag_0 - gamma`` and
    ``diag_(n-1) - lower_0 upper_(n-1) / gamma``; ``x = y - (v.y) / (1 + v.z) z``
    with ``T y = rhs`` and ``T z = u`` (one factorization, two substitutions).
    Raises ZeroDivisionError on a zero pivot.
    """
    lower = lower.tolist()
    diag = diag.tolist()
    upper = upper.tolist()
    rhs = rhs.tolist()
    if not cyclic:
        lower[0] = 0.0
        inverse, ratio = _thomas_factor(lower, diag, upper)
        return np.array(_thomas_substitute(lower, inverse, ratio, rhs))
    n = len(diag)
    corner_low, corner_up = lower[0], upper[-1]
    gamma = -diag[0]
    diag[0] -= gamma
    diag[-1] -= corner_low * corner_up / gamma
    lower[0] = 0.0
    upper[-1] = 0.0
    inverse, ratio = _thomas_factor(lower, diag, upper)
    y = _thomas_substitute(lower, inverse, ratio, rhs)
    u = [0.0] * n
    u[0], u[-1] = gamma, corner_up
    z = _thomas_substitute(lower, inverse, ratio, u)
    v_last = corner_low / gamma
    factor = (y[0] + v_last * y[-1]) / (1.0 + z[0] + v_last * z[-1])
    return np.array(y) - factor * np.array(z)


def _block_thomas(lower: np.ndarray, diag: np.ndarray, upper: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Block tridiagonal solve with 2x2 blocks: ``(m, 2, 2)`` matrices, ``rhs (m, 2, 3)`` -> ``(m, 2, 3)``.

    Block Thomas: ``S_i = D_i - L_i X_(i-1)``, ``X_i = S_i^-1 U_i``,
    ``Y_i = S_i^-1 (R_i - L_i Y_(i-1))``, then ``x_i = Y_i - X_i x_(i+1)``.
    ``lower[0]`` and ``upper[-1]`` are ignored. Sequential, so a loop over
    Python floats (see :func:`_thomas_factor`), written out for the three
    right-hand sides the bordered cyclic solve needs. Raises
    ZeroDivisionError on a singular pivot block.
    """
    m = diag.shape[0]
    lo = lower.reshape(m, 4).tolist()
    di = diag.reshape(m, 4).tolist()
    up = upper.reshape(m, 4).tolist()
    r = rhs.reshape(m, 6).tolist()
    forward = [None] * m
    x0 = x1 = x2 = x3 = 0.0
    y0 = y1 = y2 = y3 = y4 = y5 = 0.0
    for i in range(m):
        a, b, c, d = di[i]
        r0, r1, r2, r3, r4, r5 = r[i]
        if i:
            la, lb, lc, ld = lo[i]
            a -= la * x0 + lb * x2
            b -= la * x1 + lb * x3
            c -= lc * x0 + ld * x2
            d -= lc * x1 + ld * x3
            r0 -= la * y0 + lb * y3
            r1 -= la * y1 + lb * y4
            r2 -= la * y2 + lb * y5
            r3 -= lc * y0 + ld * y3
            r4 -= lc * y1 + ld * y4
            r5 -= lc * y2 + ld * y5
        det = a * d - b * c
        ia, ib, ic, id_ = d / det, -b / det, -c / det, a / det
        ua, ub, uc, ud = up[i]
        x0, x1, x2, x3 = ia * ua + ib * uc, ia * ub + ib * ud, ic * ua + id_ * uc, ic * ub + id_ * ud
        y0, y1, y2 = ia * r0 + ib * r3, ia * r1 + ib * r4, ia * r2 + ib * r5
        y3, y4, y5 = ic * r0 + id_ * r3, ic * r1 + id_ * r4, ic * r2 + id_ * r5
        forward[i] = (x0, x1, x2, x3, y0, y1, y2, y3, y4, y5)
    solution = [None] * m
    solution[-1] = (y0, y1, y2, y3, y4, y5)
    for i in range(m - 2, -1, -1):
        x0, x1, x2, x3, r0, r1, r2, r3, r4, r5 = forward[i]
        y0, y1, y2, y3, y4, y5 = (
            r0 - x0 * y0 - x1 * y3,
            r1 - x0 * y1 - x1 * y4,
            r2 - x0 * y2 - x1 * y5,
            r3 - x2 * y0 - x3 * y3,
            r4 - x2 * y1 - x3 * y4,
            r5 - x2 * y2 - x3 * y5,
        )
        solution[i] = (y0, y1, y2, y3, y4, y5)
    return np.array(solution).reshape(m, 2, 3)


def _solve_block_tridiagonal(lower, diag, upper, rhs, cyclic: bool) -> np.ndarray:
    """``L_i x_(i-1) + D_i x_i + U_i x_(i+1) = r_i`` with 2x2 blocks; ``rhs (m, 2)`` -> ``(m, 2)``.

    ``cyclic``: ``L_0`` multiplies ``x_(m-1)`` and ``U_(m-1)`` multiplies ``x_0``.
    Solved by bordering: the first ``m - 1`` unknowns are
    ``x' = y - Z x_(m-1)`` with ``T [y | Z] = [r' | E]`` (``E`` holds ``L_0`` and
    ``U_(m-2)``), and the last block row gives the 2x2 system
    ``(D - L Z_(m-2) - U Z_0) x_(m-1) = r - L y_(m-2) - U y_0``.
    """
    m = diag.shape[0]
    if not cyclic:
        padded = np.zeros((m, 2, 3))
        padded[:, :, 0] = rhs
        return _block_thomas(lower, diag, upper, padded)[:, :, 0]
    right = np.zeros((m - 1, 2, 3))
    right[:, :, 0] = rhs[:-1]
    right[0, :, 1:] += lower[0]
    right[-1, :, 1:] += upper[-2]
    solved = _block_thomas(lower[:-1], diag[:-1], upper[:-1], right)
    y, z = solved[:, :, 0], solved[:, :, 1:]
    schur = diag[-1] - lower[-1] @ z[-1] - upper[-1] @ z[0]
    last_rhs = rhs[-1] - lower[-1] @ y[-1] - upper[-1] @ y[0]
    det = schur[0, 0] * schur[1, 1] - schur[0, 1] * schur[1, 0]
    if det == 0.0:
        raise ZeroDivisionError("singular bordered block")
    last = np.array(
        [schur[1, 1] * last_rhs[0] - schur[0, 1] * last_rhs[1], schur[0, 0] * last_rhs[1] - schur[1, 0] * last_rhs[0]]
    ) / det
    return np.concatenate([y - z @ last, last[None]])


def _vec(z: np.ndarray) -> np.ndarray:
    """Complex ``(m,)`` -> real ``(m, 2)``."""
    out = np.empty(z.shape + (2,))
    out[..., 0] = z.real
    out[..., 1] = z.imag
    return out


def _outer(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Outer products of complex-encoded vectors: ``(m,)``, ``(m,)`` -> ``(m, 2, 2)``."""
    out = np.empty(u.shape + (2, 2))
    out[..., 0, 0] = u.real * v.real
    out[..., 0, 1] = u.real * v.imag
    out[..., 1, 0] = u.imag * v.real
    out[..., 1, 1] = u.imag * v.imag
    return out


class _Problem:
    """The normalized points and the index bookkeeping shared by every iteration."""

    def __init__(self, points: np.ndarray, closed: bool):
        self.centre = points.mean(axis=0)
        radius = float(np.sqrt(np.mean(np.sum((points - self.centre) ** 2, axis=1))))
        if radius == 0.0:
            raise GeometryError("points: all points coincide; a kappa-curve needs distinct points")
        following = points[(np.arange(points.shape[0]) + 1) % points.shape[0]] if closed else points[1:]
        repeats = np.flatnonzero(np.all(following == points[: following.shape[0]], axis=1))
        if repeats.size:
            i = int(repeats[0])
            j = (i + 1) % points.shape[0]
            raise GeometryError(
                f"points: points {i} and {j} coincide; each point is a curvature maximum of its own "
                "segment, so consecutive points must differ (remove the repeat)"
            )
        self.radius = radius
        self.centre_z = complex(self.centre[0], self.centre[1])
        p = self.normalize(points[:, 0] + 1j * points[:, 1])
        self.closed = closed
        if closed:
            self.targets = p
            index = np.arange(p.size)
            self.next = (index + 1) % p.size
            self.prev = (index - 1) % p.size
        else:
            self.targets = p[1:-1]
            self.first, self.last = p[0], p[-1]

    def normalize(self, z: np.ndarray) -> np.ndarray:
        """World complex coordinates -> centred, unit-RMS-radius ones."""
        return (z - self.centre_z) / self.radius

    def denormalize(self, z: np.ndarray) -> np.ndarray:
        return self.centre_z + self.radius * z

    def joins(self, c: np.ndarray, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Start and end point of every segment for middle points ``c`` and join ratios ``lam``."""
        if self.closed:
            ends = c + lam * (c[self.next] - c)
            return ends[self.prev], ends
        inner = c[:-1] + lam * (c[1:] - c[:-1])
        return np.concatenate([[self.first], inner]), np.concatenate([inner, [self.last]])

    def area_lambdas(self, c: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Step 1: ``lambda = sqrt(A) / (sqrt(A) + sqrt(B))`` per join, epsilon-guarded."""
        if self.closed:
            here, there, far = c, c[self.next], ends[self.next]
            near = starts
        else:
            here, there, near, far = c[:-1], c[1:], starts[:-1], ends[1:]
        root_a = np.sqrt(np.abs(_cross(here - near, there - near))) + LAMBDA_EPSILON
        root_b = np.sqrt(np.abs(_cross(there - here, far - here))) + LAMBDA_EPSILON
        return root_a / (root_a + root_b)

    def parameters(self, starts: np.ndarray, ends: np.ndarray, guess: np.ndarray) -> np.ndarray:
        """Step 3: the cubic's root ``t_i`` in [0, 1] for every segment."""
        return max_curvature_parameter(starts, ends, self.targets, guess)

    def middle_points(self, t: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """Step 4: solve the (cyclic) tridiagonal system for the middle points."""
        s = 1.0 - t
        if self.closed:
            left, right = lam[self.prev], lam
        else:
            left = np.concatenate([[0.0], lam])
            right = np.concatenate([lam, [1.0]])
        lower = s * s * (1.0 - left)
        upper = t * t * right
        diag = s * s * left + 2.0 * t * s + t * t * (1.0 - right)
        rhs = self.targets
        if not self.closed:
            rhs = rhs.copy()
            rhs[0] -= lower[0] * self.first
            rhs[-1] -= upper[-1] * self.last
        return _solve_tridiagonal(lower, diag, upper, rhs, self.closed)

    # -- Newton on the joins ----------------------------------------------------------
    def unknown_joins(self, c: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """The free joins ``q``: all ``n`` closed, the ``n - 1`` inner ones open."""
        if self.closed:
            return c + lam * (c[self.next] - c)
        return c[:-1] + lam * (c[1:] - c[:-1])

    def segment_ends(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.closed:
            return q[self.prev], q
        return np.concatenate([[self.first], q]), np.concatenate([q, [self.last]])

    def join_system(self, q: np.ndarray, t_guess: np.ndarray, jacobian: bool):
        """Residual of the joins, ``R_j = (1 - lambda_j) c_j + lambda_j c_(j+1) - q_j``, and its Jacobian.

        With the joins ``q`` as unknowns everything else is local: segment
        ``i`` (from ``a = q_(i-1)`` to ``b = q_i``) gets ``t_i`` from the cubic and
        ``c_i = (p_i - (1-t)^2 a - t^2 b) / (2t(1-t))`` from interpolation, and
        ``lambda_j`` is the area rule, so ``R_j`` depends on ``q_(j-1), q_j, q_(j+1)``
        only and the Jacobian is block tridiagonal (2x2 blocks, cyclic when
        closed). Derivatives: ``dt = -(f_a da + f_b db) / f_t`` (implicit
        function of the cubic ``f``), then the quotient rule for ``c`` and the
        chain rule through the triangle areas for ``lambda``.

        Returns ``(R, t, c, lam, blocks)`` with ``blocks = (L, D, U)`` or None;
        ``R`` is None where a segment degenerates (``t`` at 0 or 1).
        """
        a, b = self.segment_ends(q)
        p = self.targets
        v = b - a
        w = a - p
        vv = v.real**2 + v.imag**2
        ww = w.real**2 + w.imag**2
        vw = (v.conjugate() * w).real
        t = max_curvature_parameter(a, b, p, t_guess)
        s = 1.0 - t
        denominator = 2.0 * t * s
        if not np.all(denominator > 1e-12):
            return None, t, None, None, None
        c = (p - s * s * a - t * t * b) / denominator
        if self.closed:
            left, right = np.arange(c.size), self.next
        else:
            left, right = np.arange(c.size - 1), np.arange(1, c.size)
        here, there, near, far = c[left], c[right], a[left], b[right]
        u_a, w_a = here - near, there - near
        u_b, w_b = there - here, far - here
        area_a = _cross(u_a, w_a)
        area_b = _cross(u_b, w_b)
        root_a = np.sqrt(np.abs(area_a))
        root_b = np.sqrt(np.abs(area_b))
        guarded_a = root_a + LAMBDA_EPSILON
        guarded_b = root_b + LAMBDA_EPSILON
        lam = guarded_a / (guarded_a + guarded_b)
        edge = there - here
        residual = here + lam * edge - q
        if not jacobian:
            return residual, t, c, lam, None

        # Segment derivatives: gradients of f (complex-encoded vectors), then c.
        f_t = 3.0 * vv * t * t + 6.0 * vw * t + 2.0 * ww - vw
        grad_v = 2.0 * t**3 * v + (3.0 * t * t - t) * w
        grad_w = (3.0 * t * t - t) * v + (4.0 * t - 2.0) * w
        t_a = -(grad_w - grad_v) / f_t
        t_b = -grad_v / f_t
        g = 2.0 * s * a - 2.0 * t * b - (2.0 - 4.0 * t) * c
        eye = np.eye(2)
        c_a = (_outer(g, t_a) - (s * s)[:, None, None] * eye) / denominator[:, None, None]
        c_b = (_outer(g, t_b) - (t * t)[:, None, None] * eye) / denominator[:, None, None]

        # lambda = gA / (gA + gB), gX = sqrt|area X| + eps; d area = cross-product gradients.
        total = (guarded_a + guarded_b) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            k_a = np.where(root_a > 0, guarded_b / total * np.sign(area_a) / (2.0 * root_a), 0.0)
            k_b = np.where(root_b > 0, -guarded_a / total * np.sign(area_b) / (2.0 * root_b), 0.0)
        # grad of cross(u, w): d/du = -i w, d/dw = i u (as complex-encoded vectors).
        lam_here = k_a * (-1j * w_a) + k_b * (1j * (w_b - u_b))
        lam_there = k_a * (1j * u_a) + k_b * (-1j * w_b)
        lam_near = k_a * (1j * (w_a - u_a))
        lam_far = k_b * (1j * u_b)
        m_here = (1.0 - lam)[:, None, None] * eye + _outer(edge, lam_here)
        m_there = lam[:, None, None] * eye + _outer(edge, lam_there)
        lower = m_here @ c_a[left] + _outer(edge, lam_near)
        diag = m_here @ c_b[left] + m_there @ c_a[right] - eye
        upper = m_there @ c_b[right] + _outer(edge, lam_far)
        return residual, t, c, lam, (lower, diag, upper)


def _plain_step(problem: _Problem, c, lam, t, first_cold: bool):
    """One iteration of the reference scheme (steps 1-4); None if the solve breaks down."""
    if not first_cold:
        lam = problem.area_lambdas(c, *problem.joins(c, lam))
    starts, ends = problem.joins(c, lam)
    t = problem.parameters(starts, ends, t)
    try:
        solved = problem.middle_points(t, lam)
    except ZeroDivisionError:
        return None
    if not np.all(np.isfinite(solved)):
        return None
    return solved, lam, t


def plain_iteration_steps(points, closed: bool = True, iterations: int = 151) -> np.ndarray:
    """Steps of the reference scheme's plain iteration (no Newton polish) from the cold start.

    ``points``: ``(n, 2)`` as for :class:`KappaCurve`. Returns ``(k,)`` with
    ``k <= iterations``: after each iteration the largest move of a middle
    control point, in the curve's normalized frame (fewer entries if a solve
    breaks down). Their ratios measure the scheme's contraction rate.
    """
    points = as_points(points, "points", min_count=3, dimension=2)
    iterations = as_int(iterations, "iterations", minimum=1)
    problem = _Problem(points, bool(closed))
    n = problem.targets.size
    c, lam, t = problem.targets.copy(), np.full(n if closed else n - 1, 0.5), np.full(n, 0.5)
    steps = []
    for iteration in range(iterations):
        stepped = _plain_step(problem, c, lam, t, iteration == 0)
        if stepped is None:
            break
        solved, lam, t = stepped
        steps.append(float(np.max(np.abs(solved - c))))
        c = solved
    return np.array(steps)


def _newton(problem: _Problem, c, lam, t, budget: int, tolerance: float):
    """Newton's method on the joins from the state ``(c, lam, t)``, at most ``budget`` steps.

    Each step solves the block tridiagonal Jacobian system (O(n)). The full
    step is taken unless it raises the squared residual norm above
    :data:`NEWTON_WATCHDOG` times both the current and the starting one (the
    first steps often cross a hump along the slow sliding mode before
    converging quadratically); otherwise it backtracks (halving, down to
    2^-12) until the norm decreases (Armijo condition). Returns
    ``(state, steps, converged)``: the converged state, or else the accepted
    state of smallest residual (None when no step was accepted). Converged:
    the largest join residual is below ``tolerance / 100``.
    """
    q = problem.unknown_joins(c, lam)
    residual, t, c_q, lam_q, blocks = problem.join_system(q, t, True)
    if residual is None or not np.all(np.isfinite(residual)):
        return None, 0, False
    merit = initial_merit = float(np.vdot(residual, residual).real)
    best_merit = np.inf
    state = None
    for steps in range(1, budget + 1):
        try:
            delta = _solve_block_tridiagonal(*blocks, -_vec(residual), problem.closed)
        except ZeroDivisionError:
            return state, steps, False
        delta = delta[:, 0] + 1j * delta[:, 1]
        if not np.all(np.isfinite(delta)):
            return state, steps, False
        alpha = 1.0
        while alpha >= 2.0**-12:
            trial = q + alpha * delta
            # The full step usually succeeds: evaluate its Jacobian right away.
            result = problem.join_system(trial, t, alpha == 1.0)
            if result[0] is not None and np.all(np.isfinite(result[0])):
                trial_merit = float(np.vdot(result[0], result[0]).real)
                if alpha == 1.0:
                    limit = NEWTON_WATCHDOG * min(merit, initial_merit)
                else:
                    limit = (1.0 - 2e-4 * alpha) * merit
                if trial_merit <= limit:
                    break
            alpha *= 0.5
        else:
            return state, steps, False
        q = trial
        if result[4] is None:
            result = problem.join_system(q, result[1], True)
        residual, t, c_q, lam_q, blocks = result
        merit = float(np.vdot(residual, residual).real)
        if merit < best_merit:
            best_merit = merit
            state = (c_q, lam_q, t)
        if float(np.max(np.abs(residual))) <= 0.01 * tolerance:
            return (c_q, lam_q, t), steps, True
        if steps == NEWTON_PROBATION and merit > 1e-6 * initial_merit:
            # No sign of quadratic convergence: the plain iteration is cheaper.
            return state, steps, False
    return state, budget, False


def _iterate(problem: _Problem, c, lam, t, cold: bool, max_iterations: int, tolerance: float, accelerate: bool):
    """The reference iteration, accelerated by Newton polishing; returns the best state and how it ended.

    Plain iterations (steps 1-4) converge only linearly, and slowly for
    many points (see the module notes), so once a plain step is below
    :data:`NEWTON_SWITCH` and shrinking slowly (by a factor above
    :data:`NEWTON_WHEN_RATIO_ABOVE`; while steps still shrink fast, as for
    dense input to a loose tolerance, the cheap plain step is the better
    deal) the solver switches to Newton's method on the joins, whose
    Jacobian is block tridiagonal (:meth:`_Problem.join_system`). A plain
    iteration always follows, so the returned curve is a solve of step 4
    (exact interpolation) and its step is measured the same way either way.
    A failed Newton attempt falls back to plain iterations and is retried
    after twice as many of them each time.

    ``accelerate=False`` runs the plain iteration only. Every iteration
    counts toward ``max_iterations`` (a Newton step as one). The state
    returned is the last if it converged, else the plain iterate whose step
    was smallest; a solve that breaks down (zero pivot, non-finite values)
    ends the iteration with the best state so far.
    """
    best = (c, lam, t, np.inf)
    iterations = 0
    wait = 0
    patience = 8
    previous_step = np.inf
    # An open curve through three points has no free join (nothing for Newton to do).
    newton_possible = accelerate and (problem.closed or problem.targets.size > 1)
    while iterations < max_iterations:
        stepped = _plain_step(problem, c, lam, t, cold and iterations == 0)
        if stepped is None:
            break
        iterations += 1
        solved, lam, t = stepped
        step = float(np.max(np.abs(solved - c)))
        c = solved
        if step < best[3] or step <= tolerance:
            best = (c, lam, t, step)
        if step <= tolerance:
            return best, iterations, True
        wait -= 1
        slow = step > NEWTON_WHEN_RATIO_ABOVE * previous_step
        previous_step = step
        if newton_possible and slow and step <= NEWTON_SWITCH and wait <= 0 and iterations < max_iterations - 1:
            budget = min(NEWTON_STEPS, max_iterations - 1 - iterations)
            state, used, _ = _newton(problem, c, lam, t, budget, tolerance)
            iterations += used
            if state is not None:
                c, lam, t = state
            wait = patience
            patience *= 2
    return best, iterations, False


class KappaCurve(Curve):
    """kappa-curve through 2D ``points``: quadratic segments, curvature maxima at the points.

    ``points``: ``(N, 2)``, ``N >= 3``, finite, consecutive points distinct
    (and the last distinct from the first when closed). ``closed``: ``N``
    segments (wrap); open: ``N - 2`` segments from ``points[0]`` to
    ``points[-1]`` (the ends are not curvature maxima). ``max_iterations``
    (each plain iteration or Newton step counts one) and ``tolerance`` (the
    largest middle-point change of an iteration, relative to the points' RMS
    radius) stop the solve; reaching the cap is not an error: the best
    iterate is kept, :attr:`converged` is False and a :class:`ConvergenceWarning`
    says so (also after a warm re-solve: :meth:`moved`, :meth:`inserted`, :meth:`removed`). ``accelerate=False``
    runs the reference's plain iteration alone (see the module notes).

    The parameter ``s`` runs over ``[0, n_segments]``: the integer part picks
    the segment, the fraction is its Bezier parameter.
    """

    def __init__(
        self,
        points,
        closed: bool = False,
        max_iterations: int = 500,
        tolerance: float = 1e-12,
        accelerate: bool = True,
    ):
        given = as_points(points, "points", min_count=3, dimension=2)
        for flag, name in ((closed, "closed"), (accelerate, "accelerate")):
            if not isinstance(flag, (bool, np.bool_)):
                raise GeometryError(f"{name}: expected True or False, got {flag!r}")
        self._closed = bool(closed)
        self._max_iterations = as_int(max_iterations, "max_iterations", minimum=1)
        self._tolerance = positive_scalar(tolerance, "tolerance")
        self._accelerate = bool(accelerate)
        self._settle(given, warm=None)

    def _settle(self, points: np.ndarray, warm):
        """Solve from a cold start (``warm=None``) or from ``warm = (c, lam, t)``, ``c`` complex in world units."""
        self._points = np.array(points)
        self._points.setflags(write=False)
        closed = self._closed
        problem = _Problem(self._points, closed)
        n = problem.targets.size
        if warm is None:
            c = problem.targets.copy()
            lam = np.full(n if closed else n - 1, 0.5)
            t = np.full(n, 0.5)
        else:
            world, lam, t = warm
            c = problem.normalize(world)
        (c, lam, t, step), self._iterations, self._converged = _iterate(
            problem, c, lam, t, warm is None, self._max_iterations, self._tolerance, self._accelerate
        )
        self._final_step = step
        if not self._converged:
            warnings.warn(f"KappaCurve: stopped unconverged after {self._iterations} iterations (last step "
                          f"{step:.3g} of the points' RMS radius, tolerance {self._tolerance:.3g}); the curve is "
                          "the best iterate: raise max_iterations or tolerance, or space the points more evenly",
                          ConvergenceWarning, stacklevel=3)
        starts, ends = problem.joins(c, lam)
        controls = problem.denormalize(np.stack([starts, c, ends], axis=1))
        self._controls = np.stack([controls.real, controls.imag], axis=-1)
        if not closed:
            # The fixed ends are the given end points, exactly (not via the normalized frame).
            self._controls[0, 0] = self._points[0]
            self._controls[-1, 2] = self._points[-1]
        self._middle = controls[:, 1]
        self._t = np.array(t)
        self._lambdas = np.array(lam)
        for array in (self._controls, self._t, self._lambdas, self._middle):
            array.setflags(write=False)
        self._segments = None

    def _warm(self, points: np.ndarray, middle: np.ndarray, lam: np.ndarray, t: np.ndarray) -> "KappaCurve":
        """A new curve on ``points`` started from middle points ``middle`` (complex, world units)."""
        curve = type(self).__new__(type(self))
        curve._closed, curve._accelerate = self._closed, self._accelerate
        curve._max_iterations, curve._tolerance = self._max_iterations, self._tolerance
        curve._settle(points, warm=(middle, lam, t))
        return curve

    # -- properties ---------------------------------------------------------------
    @property
    def points(self) -> np.ndarray:
        """The user points ``(N, 2)``."""
        return self._points

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def control_points(self) -> np.ndarray:
        """Quadratic Bezier control points of every segment, ``(n_segments, 3, 2)``."""
        return self._controls

    @property
    def segments(self) -> list[BezierCurve]:
        """The quadratic :class:`BezierCurve` segments, in order."""
        if self._segments is None:
            self._segments = [BezierCurve(control) for control in self._controls]
        return list(self._segments)

    @property
    def segment_count(self) -> int:
        return self._controls.shape[0]

    @property
    def t(self) -> np.ndarray:
        """Parameter ``t_i`` in [0, 1] at which segment ``i`` passes its point (its curvature maximum)."""
        return self._t

    @property
    def lambdas(self) -> np.ndarray:
        """Join ratios ``lambda_i`` in (0, 1): ``(N,)`` closed (join i: segment i to i+1 mod N), ``(N - 3,)`` open."""
        return self._lambdas

    @property
    def iterations(self) -> int:
        """Iterations performed (each ends with one linear solve)."""
        return self._iterations

    @property
    def converged(self) -> bool:
        """Whether the last step was within :attr:`tolerance` before the cap."""
        return self._converged

    @property
    def final_step(self) -> float:
        """Middle-point change (relative to the RMS radius) of the iteration that produced this curve.

        ``inf`` only if not even the first linear solve succeeded (a singular system).
        """
        return self._final_step

    @property
    def max_iterations(self) -> int:
        return self._max_iterations

    @property
    def tolerance(self) -> float:
        return self._tolerance

    @property
    def accelerate(self) -> bool:
        """Whether Newton polishing follows the plain iteration (False: the reference scheme alone)."""
        return self._accelerate

    @property
    def dimension(self) -> int:
        return 2

    @property
    def domain(self) -> tuple[float, float]:
        return (0.0, float(self.segment_count))

    def breakpoints(self) -> np.ndarray:
        return np.arange(self.segment_count + 1, dtype=np.float64)

    def __repr__(self) -> str:
        state = "converged" if self._converged else "not converged"
        return (
            f"KappaCurve(points={self._points.shape[0]}, closed={self._closed}, "
            f"{state} in {self._iterations} iterations, final_step={self._final_step:.3g})"
        )

    # -- evaluation -----------------------------------------------------------------
    def _local(self, s, name: str = "s") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = as_parameter(s, self.domain, name)
        segment = np.clip(np.floor(s).astype(np.intp), 0, self.segment_count - 1)
        return s, segment, s - segment

    def evaluate(self, s):
        """Points at ``s`` in ``[0, n_segments]`` (shape ``S``) -> ``S + (2,)``.

        ``c_k(u) = (1-u)^2 a_k + 2u(1-u) c_k + u^2 b_k`` with ``k = floor(s)``
        (the last segment at ``s = n_segments``) and ``u = s - k``.
        """
        s, segment, u = self._local(s)
        control = self._controls[segment]
        uu = u[..., None]
        return (1.0 - uu) ** 2 * control[..., 0, :] + 2.0 * uu * (1.0 - uu) * control[..., 1, :] + uu**2 * control[
            ..., 2, :
        ]

    def derivative(self, s, order: int = 1):
        """Exact ``d^order/ds^order``: ``2[(1-u)(c - a) + u(b - c)]``, ``2(a - 2c + b)``, then 0."""
        order = as_int(order, "order", minimum=0)
        if order == 0:
            return self.evaluate(s)
        s, segment, u = self._local(s)
        control = self._controls[segment]
        first = control[..., 1, :] - control[..., 0, :]
        second = control[..., 2, :] - control[..., 1, :]
        if order == 1:
            uu = u[..., None]
            return 2.0 * ((1.0 - uu) * first + uu * second)
        if order == 2:
            return 2.0 * (second - first)
        return np.zeros(s.shape + (2,))

    def to_bezier(self) -> list[BezierCurve]:
        """The quadratic segments (exact: the curve is defined by them)."""
        return self.segments

    # -- editing --------------------------------------------------------------------
    def _point_index(self, index, name: str, allow_end: bool = False) -> int:
        count = self._points.shape[0]
        return as_int(index, name, minimum=0, maximum=count if allow_end else count - 1)

    def moved(self, index: int, new_point) -> "KappaCurve":
        """A new curve with ``points[index]`` replaced, warm-started from this solution."""
        index = self._point_index(index, "index")
        point = as_point(new_point, "new_point", dimension=2)
        points = self._points.copy()
        points[index] = point
        return self._warm(points, self._middle, self._lambdas, self._t)

    def inserted(self, index: int, point) -> "KappaCurve":
        """A new curve with ``point`` inserted before ``points[index]`` (``index = N`` appends), warm-started.

        The new segment starts with its middle point at its user point,
        ``t = lambda = 1/2``; the other segments keep their solution.
        """
        index = self._point_index(index, "index", allow_end=True)
        point = as_point(point, "point", dimension=2)
        points = np.insert(self._points, index, point, axis=0)
        if self._closed:
            unknown, guess = index, point
        elif index == 0:
            unknown, guess = 0, self._points[0]  # the old first point becomes interior
        elif index == self._points.shape[0]:
            unknown, guess = self._t.size, self._points[-1]  # the old last point becomes interior
        else:
            unknown, guess = index - 1, point
        middle = np.insert(self._middle, unknown, guess[0] + 1j * guess[1])
        t = np.insert(self._t, unknown, 0.5)
        lam = np.insert(self._lambdas, min(unknown, self._lambdas.size), 0.5)
        return self._warm(points, middle, lam, t)

    def removed(self, index: int) -> "KappaCurve":
        """A new curve without ``points[index]`` (at least 3 points must remain), warm-started.

        The two joins around the removed segment merge into one.
        """
        index = self._point_index(index, "index")
        if self._points.shape[0] <= 3:
            raise GeometryError(
                f"index: cannot remove a point from a {self._points.shape[0]}-point kappa-curve (it needs >= 3)"
            )
        points = np.delete(self._points, index, axis=0)
        # Open curves: removing an end point makes its neighbour the new fixed end.
        unknown = index if self._closed else min(max(index - 1, 0), self._t.size - 1)
        middle = np.delete(self._middle, unknown)
        t = np.delete(self._t, unknown)
        lam = np.delete(self._lambdas, min(unknown, self._lambdas.size - 1))
        return self._warm(points, middle, lam, t)
