"""How finely to tessellate a Bezier patch: chordal-error bounds and segment counts.

Split the parameter square into ``nu x nv`` cells of size ``hu = 1/nu``,
``hv = 1/nv`` and each cell into two triangles. For a triangle with
barycentric weights ``l_k`` at its corners ``p_k`` and any point ``p`` in
it, Taylor with integral remainder gives
``S(p) - sum_k l_k S(p_k) = -(1/2) sum_k l_k D^2 S(xi_k)[p_k - p, p_k - p]``;
the weighted variances of the corners are at most ``hu^2 / 4`` and
``hv^2 / 4`` (and the covariance term at most ``hu hv / 4``), so the
chordal error (surface point versus the flat triangle at the same
parameters) is bounded by

    E <= (1/8) (M_uu hu^2 + 2 M_uv hu hv + M_vv hv^2),        (Filip et al. 1986)

with ``M_uu >= sup |S_uu|``, ``M_uv >= sup |S_uv|``, ``M_vv >= sup |S_vv|``.
For a polynomial patch the derivatives are Bezier patches of the
differenced net (Wang's bound in two variables):
``M_uu = m (m-1) max |D_u^2 P|``, ``M_uv = m n max |D_u D_v P|``,
``M_vv = n (n-1) max |D_v^2 P|``. A rational patch ``S = A / w`` with
``A = w (S - C)`` (``C`` the net's box centre, ``R = max |P - C|``) obeys
``A_uu = w_uu (S - C) + 2 w_u S_u + w S_uu``, so with the same difference
bounds on ``A`` and ``w`` and ``w >= w_min``:
``|S_u| <= G_u = (|A_u| + |w_u| R) / w_min``,
``|S_uu| <= (|A_uu| + 2 |w_u| G_u + |w_uu| R) / w_min`` and
``|S_uv| <= (|A_uv| + |w_u| G_v + |w_v| G_u + |w_uv| R) / w_min``: rigorous,
and equal to the polynomial bound when all weights are 1. Both are taken on
the nets of the patch split into ``2^L x 2^L`` pieces (exact de Casteljau
halving): a piece of width ``h`` has ``S_ss = h^2 S_uu``, so its bound times
``4^L`` holds on its part, and the largest over the pieces is a tighter
bound for the whole (see :func:`second_derivative_bounds`).

Counts: ``2 M_uv hu hv <= M_uv (hu^2 + hv^2)`` gives
``E <= (1/8) ((M_uu + M_uv) hu^2 + (M_vv + M_uv) hv^2)``, so
``nu = ceil(sqrt((M_uu + M_uv) / (4 tol)))`` and
``nv = ceil(sqrt((M_vv + M_uv) / (4 tol)))`` give ``E <= tol``.
A single edge curve (degree ``n``) needs ``ceil(sqrt(M / (8 tol)))``
segments (Wang's formula, ``M`` its second-derivative bound; see
:mod:`geometry.flatten`, whose curve bound is the one-variable case of this).
"""

from __future__ import annotations


import numpy as np

from .validation import GeometryError, as_instances, as_int, positive_scalar
from .bezier import BezierCurve
from .flatten import segments_for_tolerance
from .patch import BezierPatch, split_nets

#: Patch edges in OpenGL quad-tessellation order: ``gl_TessLevelOuter[k]`` belongs to ``EDGES[k]``
#: when ``gl_TessCoord.xy = (u, v)``. ``"u0"`` is the edge ``u = 0`` (it runs along ``v``).
EDGES = ("u0", "v0", "u1", "v1")
#: Segment count limit per patch direction (a guard against a tolerance that is far too small).
MAX_SEGMENTS = 4096
#: Halvings per direction before the net-difference bounds are taken (2^levels x 2^levels pieces):
#: polynomial bounds are close after one, the looser rational bound keeps gaining (measured on the
#: NURBS sphere patch: 34, 16, 13, 10 against a true max |S_uu| of 5.5 for 0..3 levels).
POLYNOMIAL_BOUND_LEVELS = 1
RATIONAL_BOUND_LEVELS = 3


def edge_coefficients(homogeneous: np.ndarray, edge: str) -> np.ndarray:
    """Homogeneous control points of one patch edge, in the patch's own parameter direction."""
    if edge == "u0":
        return homogeneous[0]
    if edge == "u1":
        return homogeneous[-1]
    if edge == "v0":
        return homogeneous[:, 0]
    if edge == "v1":
        return homogeneous[:, -1]
    raise GeometryError(f"edge: expected one of {EDGES}, got {edge!r}")


def _max_norm(differences: np.ndarray) -> np.ndarray:
    """Largest Euclidean norm over the last axis, per stacked net ``(N, ...)`` (0 where empty)."""
    count = differences.shape[0]
    if differences.size == 0:
        return np.zeros(count)
    return np.sqrt(np.einsum("...c,...c->...", differences, differences)).reshape(count, -1).max(axis=1)


def _max_abs(differences: np.ndarray) -> np.ndarray:
    count = differences.shape[0]
    if differences.size == 0:
        return np.zeros(count)
    return np.abs(differences).reshape(count, -1).max(axis=1)


def _net_bounds(nets: np.ndarray, rational: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Difference bounds ``(M_uu, M_uv, M_vv)`` of stacked homogeneous nets ``(N, m + 1, n + 1, c)``."""
    m, n = nets.shape[1] - 1, nets.shape[2] - 1
    w = nets[..., -1]
    points = nets[..., :-1] / w[..., None]
    if not rational:
        return (
            m * (m - 1) * _max_norm(np.diff(points, 2, axis=1)),
            m * n * _max_norm(np.diff(np.diff(points, axis=1), axis=2)),
            n * (n - 1) * _max_norm(np.diff(points, 2, axis=2)),
        )
    flat = points.reshape(points.shape[0], -1, points.shape[-1])
    centre = 0.5 * (flat.min(axis=1) + flat.max(axis=1))
    radius = np.linalg.norm(flat - centre[:, None], axis=2).max(axis=1)
    a = w[..., None] * (points - centre[:, None, None])
    w_min = w.reshape(w.shape[0], -1).min(axis=1)
    a_u, a_v = m * _max_norm(np.diff(a, axis=1)), n * _max_norm(np.diff(a, axis=2))
    w_u, w_v = m * _max_abs(np.diff(w, axis=1)), n * _max_abs(np.diff(w, axis=2))
    a_uu = m * (m - 1) * _max_norm(np.diff(a, 2, axis=1))
    a_vv = n * (n - 1) * _max_norm(np.diff(a, 2, axis=2))
    a_uv = m * n * _max_norm(np.diff(np.diff(a, axis=1), axis=2))
    w_uu = m * (m - 1) * _max_abs(np.diff(w, 2, axis=1))
    w_vv = n * (n - 1) * _max_abs(np.diff(w, 2, axis=2))
    w_uv = m * n * _max_abs(np.diff(np.diff(w, axis=1), axis=2))
    g_u = (a_u + w_u * radius) / w_min
    g_v = (a_v + w_v * radius) / w_min
    return (
        (a_uu + 2.0 * w_u * g_u + w_uu * radius) / w_min,
        (a_uv + w_u * g_v + w_v * g_u + w_uv * radius) / w_min,
        (a_vv + 2.0 * w_v * g_v + w_vv * radius) / w_min,
    )


def second_derivative_bounds(
    homogeneous: np.ndarray, rational: bool, levels: int | None = None
) -> tuple[float, float, float]:
    """``(M_uu, M_uv, M_vv)``: bounds on ``|S_uu|``, ``|S_uv|``, ``|S_vv|`` over the patch (see module doc).

    ``homogeneous``: ``(m + 1, n + 1, d + 1)`` rows ``(w P, w)``. The patch
    is first split ``levels`` times in half along each direction (de
    Casteljau, exact); a piece of width ``h`` has ``S_ss = h^2 S_uu``, so
    each piece's net bound divided by ``h^2`` (``hu hv`` for ``M_uv``) is a
    bound on its part of the patch, and the maximum over pieces a bound on
    the whole, tighter than the whole net's because the pieces' nets hug
    the surface more closely (the rational bound gains most). ``levels``
    defaults to :data:`POLYNOMIAL_BOUND_LEVELS` / :data:`RATIONAL_BOUND_LEVELS`.
    """
    if levels is None:
        levels = RATIONAL_BOUND_LEVELS if rational else POLYNOMIAL_BOUND_LEVELS
    nets = homogeneous[None]
    for _ in range(levels):
        nets = np.concatenate(split_nets(nets, 1, 0.5))
        nets = np.concatenate(split_nets(nets, 2, 0.5))
    m_uu, m_uv, m_vv = _net_bounds(nets, rational)
    scale = 4.0**levels
    return float(m_uu.max()) * scale, float(m_uv.max()) * scale, float(m_vv.max()) * scale


def _as_patch(patch) -> BezierPatch:
    if not isinstance(patch, BezierPatch):
        raise GeometryError(
            f"patch: expected a BezierPatch, got {type(patch).__name__}; for a B-spline surface use its "
            "to_patchset() patches"
        )
    return patch


def resolution(nu, nv, tolerance) -> tuple[int, int, None] | tuple[None, None, float]:
    """Validate the ``tessellate(nu[, nv])`` / ``tessellate(tolerance=eps)`` arguments.

    Returns ``(nu, nv, None)`` (``nv`` defaults to ``nu``) or ``(None, None, tolerance)``.
    """
    if (tolerance is None) == (nu is None):
        raise GeometryError("tessellate: give either segment counts (nu[, nv]) or tolerance=, not both or neither")
    if tolerance is None:
        nu = as_int(nu, "nu", minimum=1)
        return nu, (nu if nv is None else as_int(nv, "nv", minimum=1)), None
    if nv is not None:
        raise GeometryError("nv: not used with tolerance=; give one or the other")
    return None, None, positive_scalar(tolerance, "tolerance")


def chordal_error_bound(patch, nu: int, nv: int) -> float:
    """Upper bound of the chordal error of the ``nu x nv`` grid triangulation of ``patch`` (model units)."""
    patch = _as_patch(patch)
    nu = as_int(nu, "nu", minimum=1)
    nv = as_int(nv, "nv", minimum=1)
    m_uu, m_uv, m_vv = second_derivative_bounds(patch.homogeneous(), patch.is_rational)
    return (m_uu / nu**2 + 2.0 * m_uv / (nu * nv) + m_vv / nv**2) / 8.0


def patch_count_numerators(patch) -> tuple[float, float]:
    """``((M_uu + M_uv) / 4, (M_vv + M_uv) / 4)``: ``nu = ceil(sqrt(first / tol))``, likewise ``nv``, for any
    tolerance (the bounds do not depend on it, so a caller that re-plans at many tolerances keeps these)."""
    patch = _as_patch(patch)
    m_uu, m_uv, m_vv = second_derivative_bounds(patch.homogeneous(), patch.is_rational)
    return (m_uu + m_uv) / 4.0, (m_vv + m_uv) / 4.0


def counts_from_numerators(numerators, tolerance: float) -> np.ndarray:
    """``max(1, ceil(sqrt(numerators / tolerance)))`` as integers, elementwise (``(P, 2)`` from
    :func:`patch_count_numerators`); a count above :data:`MAX_SEGMENTS` is a :class:`GeometryError` naming it."""
    tolerance = positive_scalar(tolerance, "tolerance")
    ratio = np.asarray(numerators, dtype=np.float64).reshape(-1, 2) / tolerance
    with np.errstate(invalid="ignore", over="ignore"):
        counts = np.where(np.isfinite(ratio), np.maximum(1.0, np.ceil(np.sqrt(ratio))), np.inf)
    too_many = np.argwhere(counts > MAX_SEGMENTS)
    if too_many.size:
        row, column = too_many[0]
        count = counts[row, column]
        raise GeometryError(
            f"tolerance: {tolerance!r} would need {count:.0f} segments along {'uv'[column]} (more than "
            f"{MAX_SEGMENTS}); use a larger tolerance"
        )
    return counts.astype(np.int64)


def patch_segment_counts(patch, tolerance: float) -> tuple[int, int]:
    """``(nu, nv)`` for a grid triangulation of ``patch`` with chordal error <= ``tolerance`` (model units)."""
    patch = _as_patch(patch)
    tolerance = positive_scalar(tolerance, "tolerance")
    nu, nv = counts_from_numerators(np.array([patch_count_numerators(patch)]), tolerance)[0]
    return int(nu), int(nv)


def edge_segment_count(patch, edge: str, tolerance: float) -> int:
    """Segments for one edge curve of ``patch`` alone: ``ceil(sqrt(M / (8 tol)))``, at least 1.

    The edge is a Bezier curve, so this is
    :func:`geometry.flatten.segments_for_tolerance` (Wang's formula, or the
    quotient-rule bound for rational edges).

    Depends only on the edge's own control points, so two patches that share
    an edge compute the same count independently (what GPU outer
    tessellation levels need). A collapsed edge (a point) gets 1.
    """
    patch = _as_patch(patch)
    tolerance = positive_scalar(tolerance, "tolerance")
    curve = BezierCurve.from_homogeneous(edge_coefficients(patch.homogeneous(), edge))
    count = segments_for_tolerance(curve, tolerance)
    if count > MAX_SEGMENTS:
        raise GeometryError(
            f"tolerance: {tolerance!r} would need {count} segments along edge {edge} (more than "
            f"{MAX_SEGMENTS}); use a larger tolerance"
        )
    return count


def tessellation_levels(patches, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-patch GPU tessellation levels for a chordal ``tolerance``.

    Returns ``inner (P, 2)`` = :func:`patch_segment_counts` (along ``u``, ``v``)
    and ``outer (P, 4)`` = :func:`edge_segment_count` per edge in
    :data:`EDGES` order (``gl_TessLevelOuter`` order for quads with
    ``gl_TessCoord.xy = (u, v)``). Outer levels come from each edge alone,
    so shared edges get equal levels on both sides (crack-free), without
    any topology. The GPU's ring triangulation between inner and outer
    vertices is not the grid the bound was proved for, so treat it as a
    close estimate there; levels above the hardware cap must become patch
    splits (see shared/reference/gpu-notes.md).
    """
    tolerance = positive_scalar(tolerance, "tolerance")
    patches = as_instances(patches, "patches", BezierPatch)
    inner = np.array([patch_segment_counts(p, tolerance) for p in patches], dtype=np.int64).reshape(-1, 2)
    outer = np.array(
        [[edge_segment_count(p, edge, tolerance) for edge in EDGES] for p in patches], dtype=np.int64
    ).reshape(-1, 4)
    return inner, outer


def grid_triangles(nu: int, nv: int) -> np.ndarray:
    """Triangles ``(2 nu nv, 3)`` of a ``(nu + 1) x (nv + 1)`` vertex block stored row-major (``i * (nv + 1) + j``).

    Cell ``(i, j)`` becomes ``(i,j) (i+1,j) (i+1,j+1)`` and ``(i,j) (i+1,j+1) (i,j+1)``:
    counter-clockwise in the ``(u, v)`` plane, so the winding agrees with ``Su x Sv``.
    """
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * (nv + 1) + j).reshape(-1)
    b = a + (nv + 1)
    first = np.stack([a, b, b + 1], axis=1)
    second = np.stack([a, b + 1, a + 1], axis=1)
    return np.stack([first, second], axis=1).reshape(-1, 3)
