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

Levels for the GPU's control stages (``shaders/lib/tess_levels.glsl``) use
the same bounds on the control net as given (no halving, ``levels=0``), per
curve piece, patch interior and patch edge: :func:`net_segment_counts` is
their CPU mirror, for planning draws and checking the GPU. In screen space
each control point is projected to pixels and the net becomes rational
with weights ``w * clip_w`` (perspective), so the rational bound applies
there with the tolerance in pixels (:func:`level_nets`). A net with a
weight ``<= 0`` leaves its hull and ``min w`` bounds nothing; where its
denominator keeps one sign on the domain, a lower bound of ``|w|`` from
subdividing ``w``'s Bernstein coefficients until they share a sign
(:func:`net_denominator_bounds`, computed once per net and uploaded with it)
takes ``w_min``'s place and ``R = max |w (P - C)| / w_min`` the hull
radius's, since ``S - C = A / w`` (:func:`centred_level_nets`). The pieces of the
bound are public so that other bounds can be built from them
(:func:`hull_bounds`, :func:`quotient_rule_bounds`,
:func:`curve_numerator`, :func:`inner_numerators`).
"""

from __future__ import annotations


import numpy as np

from .validation import GeometryError, as_instances, as_int, positive_scalar
from .bernstein import bernstein_min_abs
from .bezier import BezierCurve
from .flatten import segments_for_tolerance
from .patch import BezierPatch, split_nets, tensor_min_abs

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
    """Homogeneous control points of one patch edge, in the patch's own parameter direction.

    ``homogeneous``: one net ``(m + 1, n + 1, c)`` or stacked nets ``(..., m + 1, n + 1, c)``; the edge keeps
    the leading axes.
    """
    if edge == "u0":
        return homogeneous[..., 0, :, :]
    if edge == "u1":
        return homogeneous[..., -1, :, :]
    if edge == "v0":
        return homogeneous[..., :, 0, :]
    if edge == "v1":
        return homogeneous[..., :, -1, :]
    raise GeometryError(f"edge: expected one of {EDGES}, got {edge!r}")


def _max_norm(differences: np.ndarray) -> np.ndarray:
    """Largest Euclidean norm over the last axis, per stacked net ``(N, ...)`` (0 where empty)."""
    count = differences.shape[0]
    if differences.size == 0:
        return np.zeros(count)
    return np.sqrt(np.einsum("...c,...c->...", differences, differences)).reshape(count, -1).max(axis=1)


def hull_bounds(nets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convex-hull bounds of the first and second partial derivatives of stacked Bezier nets.

    ``nets``: ``(N, m + 1, n + 1, c)`` coefficients (points, homogeneous
    rows, or weights with ``c = 1``); a curve is a net with ``n = 0``.
    Returns ``first (N, 2)`` = ``(m max |D_u q|, n max |D_v q|)`` and
    ``second (N, 3)`` = ``(m (m - 1) max |D_u^2 q|, m n max |D_u D_v q|,
    n (n - 1) max |D_v^2 q|)`` (Euclidean norms of the forward differences,
    0 where a net is too small for one). A derivative of a Bezier function
    is the Bezier function of its scaled differences, so by the convex hull
    each entry bounds that derivative over the whole parameter square.
    """
    m, n = nets.shape[1] - 1, nets.shape[2] - 1
    first = np.stack([m * _max_norm(np.diff(nets, axis=1)), n * _max_norm(np.diff(nets, axis=2))], axis=1)
    second = np.stack(
        [
            m * (m - 1) * _max_norm(np.diff(nets, 2, axis=1)),
            m * n * _max_norm(np.diff(np.diff(nets, axis=1), axis=2)),
            n * (n - 1) * _max_norm(np.diff(nets, 2, axis=2)),
        ],
        axis=1,
    )
    return first, second


def quotient_rule_bounds(first_a, second_a, first_w, second_w, radius, w_min) -> tuple:
    """``(M_uu, M_uv, M_vv)`` of a rational ``S = C + A / w`` from bounds on ``A``, ``w`` and their derivatives.

    ``first_*`` ``(..., 2)`` bound the ``u``, ``v`` derivatives of ``A`` and
    ``w``, ``second_*`` ``(..., 3)`` the ``uu``, ``uv``, ``vv`` ones (as
    :func:`hull_bounds` gives them), ``radius >= max |S - C|`` and
    ``0 < w_min <= min w``; arrays broadcast. The quotient rule of the
    module notes: ``G_u = (|A_u| + |w_u| R) / w_min`` bounds ``|S_u|``, then
    ``M_uu = (|A_uu| + 2 |w_u| G_u + |w_uu| R) / w_min`` and
    ``M_uv = (|A_uv| + |w_u| G_v + |w_v| G_u + |w_uv| R) / w_min``.
    """
    a_u, a_v = first_a[..., 0], first_a[..., 1]
    w_u, w_v = first_w[..., 0], first_w[..., 1]
    a_uu, a_uv, a_vv = second_a[..., 0], second_a[..., 1], second_a[..., 2]
    w_uu, w_uv, w_vv = second_w[..., 0], second_w[..., 1], second_w[..., 2]
    g_u = (a_u + w_u * radius) / w_min
    g_v = (a_v + w_v * radius) / w_min
    return (
        (a_uu + 2.0 * w_u * g_u + w_uu * radius) / w_min,
        (a_uv + w_u * g_v + w_v * g_u + w_uv * radius) / w_min,
        (a_vv + 2.0 * w_v * g_v + w_vv * radius) / w_min,
    )


def net_second_derivative_bounds(nets: np.ndarray, rational: bool,
                                 denominators=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M_uu, M_uv, M_vv)``, each ``(N,)``, of stacked homogeneous nets ``(N, m + 1, n + 1, c)`` taken whole.

    Rows are ``(w P, w)``. Polynomial (``rational`` false): Wang's bound in
    two variables, :func:`hull_bounds` of the points. Rational: the
    quotient-rule bound (:func:`quotient_rule_bounds`) with ``C`` the
    centre of each net's point box, ``A = w (P - C)``, ``R`` the largest
    ``|P - C|`` and ``w_min`` the smallest weight (a lower bound of ``w``
    where all weights are > 0). With ``denominators`` ``(N,)`` (each > 0) the
    rows are centred, ``(A_i, w_i) = (w_i (P_i - C), w_i)`` for a centre ``C``
    the caller chose (:func:`centred_level_nets`), and ``w_min`` is that lower
    bound of ``|w|`` on the domain, ``R = max |A_i| / w_min`` (any weight
    signs). What ``second_derivative_bounds`` of ``lib/tess_levels.glsl``
    computes.
    """
    w = nets[..., -1]
    if denominators is not None:
        a = nets[..., :-1]
        denominators = np.asarray(denominators, dtype=np.float64)
        radius = np.sqrt(np.einsum("...c,...c->...", a, a)).reshape(a.shape[0], -1).max(axis=1) / denominators
        first_a, second_a = hull_bounds(a)
        first_w, second_w = hull_bounds(w[..., None])
        return quotient_rule_bounds(first_a, second_a, first_w, second_w, radius, denominators)
    points = nets[..., :-1] / w[..., None]
    if not rational:
        return tuple(hull_bounds(points)[1].T)
    flat = points.reshape(points.shape[0], -1, points.shape[-1])
    centre = 0.5 * (flat.min(axis=1) + flat.max(axis=1))
    radius = np.linalg.norm(flat - centre[:, None], axis=2).max(axis=1)
    a = w[..., None] * (points - centre[:, None, None])
    w_min = w.reshape(w.shape[0], -1).min(axis=1)
    first_a, second_a = hull_bounds(a)
    first_w, second_w = hull_bounds(w[..., None])
    return quotient_rule_bounds(first_a, second_a, first_w, second_w, radius, w_min)


def curve_numerator(m_uu):
    """``M / 8``: a curve with ``|C''| <= M`` needs ``ceil(sqrt(M / (8 tol)))`` uniform segments (Wang's formula)."""
    return m_uu / 8.0


def inner_numerators(m_uu, m_uv, m_vv) -> tuple:
    """``((M_uu + M_uv) / 4, (M_vv + M_uv) / 4)``: a patch's grid needs ``ceil(sqrt(first / tol))`` segments
    along ``u`` and likewise along ``v`` (see the module notes)."""
    return (m_uu + m_uv) / 4.0, (m_vv + m_uv) / 4.0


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
    m_uu, m_uv, m_vv = _piece_bounds(nets, rational)
    scale = 4.0**levels
    return float(m_uu.max()) * scale, float(m_uv.max()) * scale, float(m_vv.max()) * scale


def _piece_bounds(nets: np.ndarray, rational: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`net_second_derivative_bounds` of stacked homogeneous nets ``(N, m + 1, n + 1, d + 1)``; a
    rational net with a weight ``<= 0`` takes the centred bound (:func:`centred_level_nets`) with its
    denominator's lower bound (:func:`geometry.patch.tensor_min_abs`), inf where that is 0."""
    w = nets[..., -1]
    positive = np.all(w > 0.0, axis=(1, 2))
    if not rational or positive.all():
        return net_second_derivative_bounds(nets, rational)
    bounds = [np.full(nets.shape[0], np.inf) for _ in range(3)]
    if positive.any():
        for out, part in zip(bounds, net_second_derivative_bounds(nets[positive], True)):
            out[positive] = part
    others = np.nonzero(~positive)[0]
    lower = _weights_min_abs(w[others], tensor_min_abs)
    rows, denominators, bounded = centred_level_nets(nets[others], lower)
    if bounded.any():
        for out, part in zip(bounds, net_second_derivative_bounds(rows[bounded], True, denominators[bounded])):
            out[others[bounded]] = part
    return tuple(bounds)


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
    return inner_numerators(*second_derivative_bounds(patch.homogeneous(), patch.is_rational))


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
    splits (see docs/gpu.md).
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


def homogeneous_net(item) -> np.ndarray:
    """The ``(m + 1, n + 1, 4)`` homogeneous rows ``(w x, w y, w z, w)`` of a Bezier curve (``n = 0``) or patch.

    Coordinates beyond the item's dimension are 0 (2D data has ``z = 0``),
    as the GPU stores control points (``shaders/lib/buffers.glsl``).
    """
    homogeneous = item.homogeneous()
    if homogeneous.ndim == 2:
        homogeneous = homogeneous[:, None, :]
    dimension = homogeneous.shape[-1] - 1
    if dimension > 3:
        raise GeometryError(f"{type(item).__name__}: levels need at most 3D control points, got {dimension}D")
    net = np.zeros(homogeneous.shape[:2] + (4,))
    net[..., :dimension] = homogeneous[..., :dimension]
    net[..., 3] = homogeneous[..., -1]
    return net


def _projection(projection, viewport) -> tuple[np.ndarray, np.ndarray]:
    if viewport is None:
        raise GeometryError("viewport: screen-space levels need the viewport size (width, height) in pixels")
    matrix = np.asarray(projection, dtype=np.float64)
    if matrix.shape != (4, 4):
        raise GeometryError(f"projection: expected a 4x4 matrix (projection @ view @ model), got {matrix.shape}")
    size = np.asarray(viewport, dtype=np.float64)
    if size.shape != (2,) or not np.all(size > 0):
        raise GeometryError(f"viewport: expected (width, height) in pixels, both > 0, got {viewport!r}")
    return matrix, size


def level_nets(nets: np.ndarray, projection=None, viewport=None) -> tuple[np.ndarray, np.ndarray]:
    """The nets the level bound is taken on, and which of them have one: ``(nets', bounded (N,))``.

    ``nets``: homogeneous ``(N, m + 1, n + 1, 4)``. Without ``projection``
    the nets themselves (object space). With the 4x4 ``projection @ view @
    model`` matrix and ``viewport`` ``(width, height)``: each control point
    ``P`` (weight ``w``) becomes its pixel position with weight ``w *
    clip_w``, as rows ``(w' x_px, w' y_px, 0, w')``. A net has no bound
    (``bounded`` false; its rows are then arbitrary) where a weight is
    ``<= 0`` (the quotient rule needs ``w > 0``) or, in screen space, a
    control point is at or behind the eye, ``clip_w <= 1e-6 max(1,
    |clip_xyz|)``. ``level_net_homogeneous`` of ``lib/tess_uniforms.glsl``.
    """
    nets = np.asarray(nets, dtype=np.float64)
    w = nets[..., 3]
    bounded = np.all(w > 0, axis=(1, 2))
    if projection is None:
        return nets, bounded
    matrix, size = _projection(projection, viewport)
    safe_w = np.where(w > 0, w, 1.0)
    xyz1 = np.concatenate([nets[..., :3] / safe_w[..., None], np.ones(w.shape + (1,))], axis=-1)
    clip = xyz1 @ matrix.T
    visible = clip[..., 3] > 1e-6 * np.maximum(1.0, np.linalg.norm(clip[..., :3], axis=-1))
    bounded &= np.all(visible, axis=(1, 2))
    clip_w = np.where(visible, clip[..., 3], 1.0)
    weight = safe_w * clip_w
    pixels = (clip[..., :2] / clip_w[..., None] * 0.5 + 0.5) * size
    screen = np.concatenate([pixels * weight[..., None], np.zeros(weight.shape + (1,)), weight[..., None]], axis=-1)
    return screen, bounded


def net_denominator_bounds(nets, patches: bool) -> np.ndarray:
    """Lower bounds of ``|w|`` on each net's domain, the values ``lib/buffers.glsl`` DENOMINATORS holds.

    ``nets``: homogeneous ``(N, m + 1, n + 1, 4)`` (curves: ``n = 0``).
    Returns ``(N,)`` for curves; ``(N, 5)`` for patches: the whole patch on
    ``[0, 1]^2``, then each edge curve (:data:`EDGES` order). A net whose
    weights are all > 0 gets its smallest weight (the convex hull); others
    a lower bound from subdividing ``w``'s Bernstein coefficients until they
    share a sign (:func:`geometry.bernstein.bernstein_min_abs`, within a
    factor 2 of ``min |w|``), 0.0 where ``w`` may vanish (no level bound).
    A curve's bound is the same for its reversed control points, so
    patches that share an edge agree on it.
    """
    nets = np.asarray(nets, dtype=np.float64)
    if nets.ndim != 4 or nets.shape[-1] != 4:
        raise GeometryError(f"nets: expected homogeneous nets of shape (N, m + 1, n + 1, 4), got {nets.shape}")
    if patches:
        edges = [net_denominator_bounds(edge_coefficients(nets, edge)[:, :, None, :], False) for edge in EDGES]
        return np.stack([_weights_min_abs(nets[..., 3], tensor_min_abs), *edges], axis=1)
    return _weights_min_abs(nets[..., 3], lambda w: bernstein_min_abs(w.reshape(-1)))


def _weights_min_abs(weights: np.ndarray, search) -> np.ndarray:
    """``min w`` per net ``(N, m + 1, n + 1)`` where all are > 0, else ``search(weights[k])``."""
    bounds = weights.reshape(weights.shape[0], -1).min(axis=1)
    for k in np.nonzero(~(bounds > 0.0))[0]:
        bounds[k] = search(weights[k])
    return bounds


def centred_level_nets(nets: np.ndarray, object_bounds, projection=None, viewport=None) -> tuple:
    """The level nets of nets with a weight ``<= 0``: ``(rows, denominators (N,), bounded (N,))``.

    ``nets``: homogeneous ``(N, m + 1, n + 1, 4)`` (object space: any
    ``(N, m + 1, n + 1, d + 1)``); ``object_bounds`` ``(N,)`` lower bounds of
    ``|w|`` on the domain (:func:`net_denominator_bounds`).
    The rows are centred on ``C``, the midpoint of the first and last
    control points: ``(w (P - C), w)`` in object space, with
    ``object_bounds`` as denominators; with ``projection`` (``projection @
    view @ model``) and ``viewport``, the clip image ``h' = MVP h`` of each
    row ``h = (w P, w)`` as ``(h'_pixel - h'_w pixel(C), 0, h'_w)``, whose
    denominator ``h'_w(t) = w(t) W(C(t))`` (``W`` the clip ``w``, row 3 of
    ``MVP``) is at least ``b W(C) - |grad W| max |w (P - C)|``. A net has no
    bound where its ``object_bound`` is 0 or, in screen space, that
    denominator is not above ``1e-6 b max(1, |clip_xyz(C)|)``.
    ``level_net`` of ``lib/tess_levels.glsl``.
    """
    nets = np.asarray(nets, dtype=np.float64)
    object_bounds = np.asarray(object_bounds, dtype=np.float64)
    bounded = object_bounds > 0.0
    ends = np.stack([nets[:, 0, 0], nets[:, -1, -1]], axis=1)
    end_w = np.where(ends[..., -1:] != 0.0, ends[..., -1:], 1.0)
    centre = 0.5 * (ends[:, 0, :-1] / end_w[:, 0] + ends[:, 1, :-1] / end_w[:, 1])
    a = nets[..., :-1] - nets[..., -1:] * centre[:, None, None]
    if projection is None:
        return np.concatenate([a, nets[..., -1:]], axis=-1), np.where(bounded, object_bounds, 1.0), bounded
    matrix, size = _projection(projection, viewport)
    centre_clip = np.concatenate([centre, np.ones((len(centre), 1))], axis=1) @ matrix.T
    centre_w = np.where(centre_clip[:, 3:] != 0.0, centre_clip[:, 3:], 1.0)
    centre_pixel = (centre_clip[:, :2] / centre_w * 0.5 + 0.5) * size
    clip = nets @ matrix.T
    scaled = (clip[..., :2] * 0.5 + 0.5 * clip[..., 3:]) * size
    rows = np.concatenate([scaled - clip[..., 3:] * centre_pixel[:, None, None], np.zeros(clip.shape[:-1] + (1,)),
                           clip[..., 3:]], axis=-1)
    a_max = np.linalg.norm(a, axis=-1).reshape(len(nets), -1).max(axis=1)
    front = object_bounds * centre_clip[:, 3] - np.linalg.norm(matrix[3, :3]) * a_max
    bounded &= front > 1e-6 * object_bounds * np.maximum(1.0, np.linalg.norm(centre_clip[:, :3], axis=1))
    return rows, np.where(bounded, front, 1.0), bounded


def _centred_numerators(nets: np.ndarray, object_bounds: np.ndarray, patches: bool, projection, viewport) -> np.ndarray:
    """Count numerators of nets with a weight ``<= 0`` (as :func:`_numerators`): the whole net centred
    (:func:`centred_level_nets`), each patch edge gathered on its own; NaN where no bound."""
    whole = object_bounds[:, 0] if patches else object_bounds
    rows, denominators, bounded = centred_level_nets(nets, whole, projection, viewport)
    numerators = np.full((nets.shape[0], 6 if patches else 1), np.nan)
    if bounded.any():
        m_uu, m_uv, m_vv = net_second_derivative_bounds(rows[bounded], True, denominators[bounded])
        if not patches:
            numerators[bounded, 0] = curve_numerator(m_uu)
            return numerators
        numerators[bounded, :2] = np.stack(inner_numerators(m_uu, m_uv, m_vv), axis=1)
        for e, edge in enumerate(EDGES):
            curves = edge_coefficients(nets[bounded], edge)[:, :, None, :]
            numerators[bounded, 2 + e] = _numerators(curves, False, projection, viewport, True,
                                                     object_bounds[bounded, 1 + e])[:, 0]
    return numerators


def _net_numerators(nets: np.ndarray, rational: bool, patches: bool) -> np.ndarray:
    """Count numerators ``(N, 1)`` of curve nets or ``(N, 6)`` of patch nets (inner u, v, edges in EDGES order)."""
    m_uu, m_uv, m_vv = net_second_derivative_bounds(nets, rational)
    if not patches:
        return curve_numerator(m_uu)[:, None]
    edges = [
        curve_numerator(net_second_derivative_bounds(edge_coefficients(nets, edge)[:, :, None, :], rational)[0])
        for edge in EDGES
    ]
    return np.stack([*inner_numerators(m_uu, m_uv, m_vv), *edges], axis=1)


def net_segment_counts(nets, tolerance: float, patches: bool, projection=None, viewport=None,
                       rational=None, denominators=None) -> np.ndarray:
    """The segment counts the GPU's control stages compute from each net, real-valued: ``sqrt(numerator / tol)``.

    The CPU mirror of ``shaders/lib/tess_levels.glsl`` with
    ``lib/curve_levels.glsl`` and ``tess/patch.tesc``: the GPU's level
    before sub-domain splits and caps is ``max(1, ceil(count))``
    (:func:`whole_counts`). ``nets``: homogeneous ``(N, m + 1, n + 1, 4)``
    (:func:`homogeneous_net`; curves have ``n = 0``). Object space
    (``tolerance`` in model units) without ``projection``; with the 4x4
    ``projection @ view @ model`` and ``viewport`` (pixels) the counts of
    :func:`level_nets`' screen nets, ``tolerance`` in pixels. ``rational``:
    per-net flags ``(N,)`` (or one bool) as the GPU's primitive table holds
    them, by default whether a weight differs from 1; screen nets are
    always rational. A net with a weight ``<= 0`` takes the centred bound
    (:func:`centred_level_nets`) with its lower bounds of ``|w|``:
    ``denominators`` as the GPU holds them (:func:`net_denominator_bounds`,
    ``(N,)`` or ``(N, 5)``), by default computed here.

    Returns ``(N,)`` for curves (Wang's ``sqrt(M_uu / (8 tol))``), ``(N, 6)``
    for patches: the inner counts along ``u`` and ``v``
    (:func:`inner_numerators`), then each edge curve's own count in
    :data:`EDGES` order (``gl_TessLevelOuter`` order). NaN where
    :func:`level_nets` or :func:`centred_level_nets` finds no bound (the
    GPU takes its cap there).
    """
    tolerance = positive_scalar(tolerance, "tolerance")
    nets = np.asarray(nets, dtype=np.float64)
    if nets.ndim != 4 or nets.shape[-1] != 4:
        raise GeometryError(f"nets: expected homogeneous nets of shape (N, m + 1, n + 1, 4), got {nets.shape}")
    count = nets.shape[0]
    if rational is None:
        rational = np.any(nets[..., 3] != 1.0, axis=(1, 2))
    rational = np.broadcast_to(np.asarray(rational, dtype=bool), (count,))
    if denominators is not None:
        denominators = np.asarray(denominators, dtype=np.float64)
        if denominators.shape != ((count, 5) if patches else (count,)):
            raise GeometryError(f"denominators: expected shape {(count, 5) if patches else (count,)} (one bound "
                                f"per {'patch and edge' if patches else 'net'}), got {denominators.shape}")
    counts = np.sqrt(_numerators(nets, patches, projection, viewport, rational, denominators) / tolerance)
    return counts if patches else counts[:, 0]


def _numerators(nets: np.ndarray, patches: bool, projection, viewport, rational, denominators) -> np.ndarray:
    """Count numerators ``(N, 6 or 1)`` of :func:`net_segment_counts` (``rational`` ``(N,)`` or a bool;
    ``denominators`` as :func:`net_denominator_bounds` gives them, or ``None``: computed where needed)."""
    count = nets.shape[0]
    rational = np.broadcast_to(np.asarray(rational, dtype=bool), (count,))
    # The control stages take the hull bound where every weight is > 0 (level_net), else the centred one.
    positive = ~rational | np.all(nets[..., 3] > 0.0, axis=(1, 2))
    level, bounded = level_nets(nets, projection, viewport)
    if projection is not None:
        rational = np.ones(count, dtype=bool)
    numerators = np.full((count, 6 if patches else 1), np.nan)
    for flag in (False, True):
        rows = np.nonzero(bounded & positive & (rational == flag))[0]
        if rows.size == count:
            numerators[:] = _net_numerators(level, flag, patches)
        elif rows.size:
            numerators[rows] = _net_numerators(level[rows], flag, patches)
    others = np.nonzero(~positive)[0]
    if others.size:
        bounds = net_denominator_bounds(nets[others], patches) if denominators is None else denominators[others]
        numerators[others] = _centred_numerators(nets[others], bounds, patches, projection, viewport)
    return numerators


def whole_counts(counts) -> np.ndarray:
    """``max(1, ceil(count))`` as integers: the GPU's ``segment_count`` of real counts (NaN is an error here)."""
    counts = np.asarray(counts, dtype=np.float64)
    if not np.all(np.isfinite(counts)):
        raise GeometryError("counts: a net has no level bound (NaN); see level_nets")
    return np.maximum(1.0, np.ceil(counts)).astype(np.int64)


def _item_counts(item, tolerance, patches: bool, projection, viewport) -> np.ndarray:
    tolerance = positive_scalar(tolerance, "tolerance")
    counts = net_segment_counts(homogeneous_net(item)[None], tolerance, patches, projection, viewport,
                                rational=item.is_rational)[0]
    if np.isnan(counts).any():
        net = homogeneous_net(item)[None]
        if item.is_rational and np.any(item.weights <= 0) and not np.all(net_denominator_bounds(net, patches) > 0):
            raise GeometryError("weights: the denominator vanishes (or nearly) on the domain, so the level has no "
                                "bound; give weights whose denominator keeps one sign")
        raise GeometryError("projection: a control point is at or behind the eye; screen-space levels need w > 0")
    return whole_counts(counts)


def net_curve_count(piece, tolerance: float, projection=None, viewport=None) -> int:
    """The GPU control stage's segment count of one Bezier curve piece (:func:`net_segment_counts`, rounded up).

    ``projection``: the 4x4 ``projection @ view @ model`` matrix and
    ``viewport`` ``(width, height)``; then ``tolerance`` is in pixels.
    """
    if not isinstance(piece, BezierCurve):
        raise GeometryError(f"piece: expected a BezierCurve, got {type(piece).__name__}; use a curve's to_bezier() pieces")
    return int(_item_counts(piece, tolerance, False, projection, viewport))


def net_patch_counts(patch, tolerance: float, projection=None, viewport=None) -> tuple[np.ndarray, np.ndarray]:
    """``inner (2,)`` and ``outer (4,)`` GPU segment counts of one Bezier patch (outer in :data:`EDGES` order).

    :func:`net_segment_counts` rounded up; ``projection`` and ``viewport``
    as for :func:`net_curve_count`.
    """
    counts = _item_counts(_as_patch(patch), tolerance, True, projection, viewport)
    return counts[:2], counts[2:]
