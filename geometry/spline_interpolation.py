"""C2 cubic spline interpolation through points, returned as a B-spline.

The question for cubic splines is "given values as only input, set the
derivatives automatically". Catmull-Rom answers it locally (C1, each
tangent from its neighbours); the interpolating cubic spline answers it
globally: the unique C2 cubic through ``P_0 .. P_(m-1)`` at parameters
``t_0 < .. < t_(m-1)`` plus two end conditions. In B-spline form (clamped
cubic knots at the parameters) the unknowns are the ``m + 2`` control
points ``c_j`` and the conditions are rows of a banded linear system:

    C(t_k) = sum_j N_(j,3)(t_k) c_j = P_k              (each k)
    natural:     C''(t_0) = C''(t_(m-1)) = 0
    clamped:     C'(t_0) = T_0,  C'(t_(m-1)) = T_1      (given tangents)
    not-a-knot:  no extra rows; t_1 and t_(m-2) are dropped from the knots,
                 so the first two and last two pieces are one cubic each
                 (then there are ``m`` control points).

Each row touches at most 4 consecutive control points, so the system is
solved in ``O(m)`` by banded Gaussian elimination with partial pivoting
(:func:`solve_banded`); no scipy at runtime.
"""

from __future__ import annotations

import numpy as np

from .validation import GeometryError, as_float_array, as_int, as_points, require_finite
from .bspline import BSplineCurve
from .catmull_rom import knot_gaps, parameterization_alpha
from .kappa import _solve_tridiagonal
from .knots import basis_function_derivatives

#: Accepted ``end_conditions`` of :func:`interpolating_bspline`.
END_CONDITIONS = ("natural", "clamped", "not-a-knot")


def solve_banded(bandwidths, band, rhs) -> np.ndarray:
    """Solve ``A x = rhs`` for a banded ``A`` (the layout of ``scipy.linalg.solve_banded``).

    ``bandwidths = (l, u)``: ``A[i, j] = 0`` unless ``-l <= j - i <= u``.
    ``band``: shape ``(l + u + 1, n)`` with ``band[u + i - j, j] = A[i, j]``.
    ``rhs``: shape ``(n,)`` or ``(n, k)``. Gaussian elimination with partial
    pivoting (row swaps widen ``U`` to ``l + u`` super-diagonals), ``O(n (l + u) l)``.
    A zero pivot (a singular matrix) is a :class:`GeometryError`.
    """
    if isinstance(bandwidths, (str, bytes)) or not hasattr(bandwidths, "__len__") or len(bandwidths) != 2:
        raise GeometryError(f"bandwidths: expected a pair (l, u) of non-negative integers, got {bandwidths!r}")
    lower = as_int(bandwidths[0], "bandwidths[0]", minimum=0)
    upper = as_int(bandwidths[1], "bandwidths[1]", minimum=0)
    band = require_finite(as_float_array(band, "band"), "band")
    rhs = require_finite(as_float_array(rhs, "rhs"), "rhs")
    if band.ndim != 2 or band.shape[0] != lower + upper + 1:
        raise GeometryError(f"band: expected shape ({lower + upper + 1}, n) for bandwidths {(lower, upper)}, got {band.shape}")
    n = band.shape[1]
    if n < 1:
        raise GeometryError("band: the matrix is empty (0 columns); give at least one unknown")
    if rhs.shape[:1] != (n,) or rhs.ndim > 2:
        raise GeometryError(f"rhs: expected shape ({n},) or ({n}, k), got {rhs.shape}")
    vector = rhs.ndim == 1
    b = rhs.reshape(n, -1).copy()
    # Work storage: A[i, j] = work[offset + i - j, j], with room for the l rows of fill-in above.
    offset = lower + upper
    work = np.zeros((2 * lower + upper + 1, n))
    work[lower:] = band
    scale = max(float(np.abs(band).max()), np.finfo(float).tiny)
    for j in range(n):
        last_row = min(j + lower, n - 1)
        last_col = min(j + offset, n - 1)
        column = work[offset : offset + last_row - j + 1, j]
        pivot = j + int(np.argmax(np.abs(column)))
        if abs(work[offset + pivot - j, j]) <= 1e-14 * scale:
            raise GeometryError(f"band: the matrix is singular (no usable pivot in column {j})")
        cols = np.arange(j, last_col + 1)
        if pivot != j:
            row_j = work[offset + j - cols, cols].copy()
            work[offset + j - cols, cols] = work[offset + pivot - cols, cols]
            work[offset + pivot - cols, cols] = row_j
            b[[j, pivot]] = b[[pivot, j]]
        if last_row > j:
            rows = np.arange(j + 1, last_row + 1)
            factors = work[offset + rows - j, j] / work[offset, j]
            right = cols[1:]
            work[offset + rows[:, None] - right[None, :], right[None, :]] -= (
                factors[:, None] * work[offset + j - right, right][None, :]
            )
            work[offset + rows - j, j] = 0.0
            b[rows] -= factors[:, None] * b[j]
    x = np.empty_like(b)
    for j in range(n - 1, -1, -1):
        last_col = min(j + offset, n - 1)
        cols = np.arange(j + 1, last_col + 1)
        x[j] = (b[j] - work[offset + j - cols, cols] @ x[cols]) / work[offset, j]
    return x[:, 0] if vector else x


def data_parameters(points: np.ndarray, parameterization) -> np.ndarray:
    """Parameters ``t_0 = 0``, ``t_k = t_(k-1) + |P_k - P_(k-1)|^alpha`` (uniform / centripetal / chordal).

    A zero step (two equal consecutive points under chordal or centripetal
    parameters) is a :class:`GeometryError` naming the points.
    """
    alpha = parameterization_alpha(parameterization)
    gaps = knot_gaps(points, alpha)
    stalled = np.flatnonzero(~(gaps > 0))
    if stalled.size:
        k = int(stalled[0])
        raise GeometryError(
            f"points: points[{k}] and points[{k + 1}] coincide, so the {parameterization!r} parameter does not "
            "advance between them; remove the repeated point"
        )
    return np.concatenate([[0.0], np.cumsum(gaps)])


def _periodic_cubic(data: np.ndarray, parameterization) -> BSplineCurve:
    """The closed C2 cubic through the loop ``data (m, d)``, ``m >= 3``; see :func:`interpolating_bspline`."""
    if np.array_equal(data[0], data[-1]):
        data = data[:-1]
    m = data.shape[0]
    if m < 3:
        raise GeometryError(f"points: a closed interpolating cubic needs at least 3 distinct points, got {m}")
    t = data_parameters(np.concatenate([data, data[:1]]), parameterization)
    period = t[-1]
    knots = np.concatenate([t[m - 3 : m] - period, t, t[1:4] + period])
    # At the simple knot t_k only N_k, N_(k+1), N_(k+2) are non-zero: row k couples c_k, c_(k+1), c_(k+2).
    _, basis = basis_function_derivatives(knots, 3, t[:-1], 0)
    lower, diagonal, upper = basis[:, 0, 0], basis[:, 0, 1], basis[:, 0, 2]
    shifted = np.column_stack(
        [_solve_tridiagonal(lower, diagonal, upper, data[:, k], cyclic=True) for k in range(data.shape[1])]
    )
    control = np.roll(shifted, 1, axis=0)  # shifted[k] = c_(k+1)
    return BSplineCurve(np.concatenate([control, control[:3]]), knots, 3)


def interpolating_bspline(
    points, end_conditions: str = "natural", parameterization="chordal", tangents=None, periodic: bool = False
) -> BSplineCurve:
    """The C2 cubic spline through ``points``, as a :class:`BSplineCurve` on ``[0, t_(m-1)]``.

    ``points``: ``(m, d)``, ``m >= 2`` (``m >= 4`` for ``"not-a-knot"``).
    ``parameterization``: ``"chordal"`` (default), ``"centripetal"``,
    ``"uniform"`` or a float alpha in [0, 1] (see :func:`data_parameters`); the
    curve passes through ``points[k]`` at ``t_k`` (``curve.breakpoints()``
    for natural / clamped ends).
    ``end_conditions``: ``"natural"`` (zero second derivative at both ends),
    ``"clamped"`` (first derivatives ``tangents = (T_0, T_1)``, each ``(d,)``,
    in units per unit of the parameter ``t``) or ``"not-a-knot"`` (third
    derivative continuous at ``t_1`` and ``t_(m-2)``). ``m = 2`` natural is
    the straight segment; ``m = 2`` clamped the Hermite cubic.
    ``periodic=True``: the closed C2 cubic through the loop (``m >= 3``
    distinct points; a last point equal to the first is dropped), on
    ``[0, T]`` with ``T`` the parameter after the closing step back to
    ``points[0]``; it is C2 at the seam too. Its knots are the parameters
    continued periodically, its ``m`` control points wrapped as in
    :func:`geometry.periodic_bspline`, found from a cyclic tridiagonal system
    (Sherman-Morrison over Thomas, shared with the kappa-curves, ``O(m)``). End conditions do not
    apply (a closed curve has no ends).
    """
    if not isinstance(periodic, (bool, np.bool_)):
        raise GeometryError(f"periodic: expected True or False, got {periodic!r}")
    if periodic:
        if end_conditions != "natural" or tangents is not None:
            raise GeometryError(
                "periodic: a closed curve has no ends; leave end_conditions and tangents out with periodic=True"
            )
        return _periodic_cubic(as_points(points, "points", min_count=3), parameterization)
    if end_conditions not in END_CONDITIONS:
        allowed = ", ".join(repr(name) for name in END_CONDITIONS)
        raise GeometryError(f"end_conditions: unknown value {end_conditions!r}; use one of {allowed}")
    minimum = 4 if end_conditions == "not-a-knot" else 2
    data = as_points(points, "points", min_count=minimum)
    m, d = data.shape
    if end_conditions == "clamped":
        if tangents is None:
            raise GeometryError("tangents: clamped end conditions need tangents=(start_tangent, end_tangent)")
        ends = require_finite(as_float_array(tangents, "tangents"), "tangents")
        if ends.shape != (2, d):
            raise GeometryError(f"tangents: expected shape (2, {d}) (start and end derivative), got {ends.shape}")
    elif tangents is not None:
        raise GeometryError(f"tangents: only used with end_conditions='clamped', not {end_conditions!r}")
    t = data_parameters(data, parameterization)
    inner = t[2:-2] if end_conditions == "not-a-knot" else t[1:-1]
    knots = np.concatenate([np.full(4, t[0]), inner, np.full(4, t[-1])])
    n_control = knots.size - 4
    span, basis = basis_function_derivatives(knots, 3, t, 2)
    # Conditions as (span, basis row, right-hand side), in the order that keeps the matrix banded.
    value_rows = basis[:, 0]
    if end_conditions == "not-a-knot":
        row_spans, rows, rhs = span, value_rows, data
    else:
        order = 2 if end_conditions == "natural" else 1
        start_rhs = np.zeros(d) if order == 2 else ends[0]
        end_rhs = np.zeros(d) if order == 2 else ends[1]
        row_spans = np.concatenate([span[:1], span[:1], span[1:-1], span[-1:], span[-1:]])
        rows = np.concatenate([value_rows[:1], basis[:1, order], value_rows[1:-1], basis[-1:, order], value_rows[-1:]])
        rhs = np.concatenate([data[:1], start_rhs[None], data[1:-1], end_rhs[None], data[-1:]])
    first_column = row_spans - 3
    index = np.arange(n_control)
    lower = int(np.max(index - first_column))
    upper = int(np.max(first_column + 3 - index))
    band = np.zeros((lower + upper + 1, n_control))
    columns = first_column[:, None] + np.arange(4)
    band[upper + index[:, None] - columns, columns] = rows
    control_points = solve_banded((lower, upper), band, rhs)
    return BSplineCurve(control_points, knots, 3)
