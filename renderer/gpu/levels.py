"""Tessellation levels: from a chordal tolerance, per shared edge, capped, with sub-domain splits.

The CPU side of what ``shaders/tess/*.tesc`` computes on the GPU
(``shaders/lib/tess_levels.glsl``), so that pipelines can plan draws and
tests can check the GPU's levels:

* Counts come from bounds on the second derivatives (Wang's formula and its
  two-variable and rational forms, :func:`geometry.tessellate.second_derivative_bounds`
  on the whole net, ``levels=0``: what the control stage computes from the
  control points alone, without the CPU's extra subdivision):
  an edge curve alone needs ``ceil(sqrt(M / (8 tol)))`` segments, a patch's
  interior ``ceil(sqrt((M_uu + M_uv) / (4 tol)))`` along ``u`` (likewise
  ``v``). In screen space the control points are projected to pixels and the
  net becomes rational with weights ``w * clip_w`` (perspective), so the
  rational bound applies with the tolerance in pixels.
* An edge's level depends on that edge's control points alone, so two
  patches sharing an edge get the same level from both sides (crack-free).
* Levels are capped at :func:`safe_level`. Mesa's llvmpipe advertises
  ``GL_MAX_TESS_GEN_LEVEL = 64`` but renders wrong triangles above about 40
  (shared/reference/gpu-notes.md), so it is capped at 32 there. Density beyond
  the cap comes from drawing each primitive as ``S x S`` sub-domains
  (instances; the evaluation stage remaps ``(u, v)``), never from a higher
  level: a count ``N`` becomes ``S = ceil(N_max / cap)`` sub-domains with
  level ``ceil(N / S)`` each (:func:`split_counts`). One ``S`` serves a whole
  draw, which keeps shared edges identical.
"""

from __future__ import annotations

import math

import numpy as np

from curvepatch.geometry import GeometryError
from curvepatch.geometry.validation import as_int, positive_scalar
from curvepatch.geometry.tessellate import EDGES, edge_coefficients, second_derivative_bounds

#: Level cap on software rasterizers (llvmpipe output is wrong above ~40).
SOFTWARE_SAFE_LEVEL = 32


def safe_level(info) -> int:
    """The highest tessellation level to request on this driver (``info``: :class:`renderer.gpu.context.GLInfo`)."""
    if info.is_software:
        return min(SOFTWARE_SAFE_LEVEL, info.max_tess_gen_level)
    return int(info.max_tess_gen_level)


def _count(numerator: float, tolerance: float) -> int:
    """``max(1, ceil(sqrt(numerator / tolerance)))``."""
    return max(1, math.ceil(math.sqrt(numerator / tolerance)))


def _screen_homogeneous(homogeneous: np.ndarray, view_projection: np.ndarray, viewport) -> np.ndarray:
    """Homogeneous ``(w x_px, w y_px, 0, w)`` net in pixels with weights ``w * clip_w``.

    Raises if a control point is at or behind the eye (no finite projection).
    """
    dimension = homogeneous.shape[-1] - 1
    weights = homogeneous[..., -1]
    points = homogeneous[..., :-1] / weights[..., None]
    xyz = np.zeros(points.shape[:-1] + (3,))
    xyz[..., :dimension] = points
    clip = np.einsum("ij,...j->...i", view_projection, np.concatenate([xyz, np.ones(xyz.shape[:-1] + (1,))], axis=-1))
    if np.any(clip[..., 3] <= 0):
        raise GeometryError("projection: a control point is at or behind the eye; screen-space levels need w > 0")
    pixels = (clip[..., :2] / clip[..., 3:] * 0.5 + 0.5) * np.asarray(viewport, dtype=np.float64)
    w = weights * clip[..., 3]
    return np.concatenate([pixels * w[..., None], np.zeros(w.shape + (1,)), w[..., None]], axis=-1)


def _prepare(homogeneous: np.ndarray, rational: bool, projection, viewport) -> tuple[np.ndarray, bool]:
    if projection is None:
        return homogeneous, rational
    if viewport is None:
        raise GeometryError("viewport: screen-space levels need the viewport size (width, height) in pixels")
    view_projection = np.asarray(projection, dtype=np.float64)
    if view_projection.shape != (4, 4):
        raise GeometryError(f"projection: expected a 4x4 matrix (projection @ view @ model), got {view_projection.shape}")
    return _screen_homogeneous(homogeneous, view_projection, viewport), True


def segment_count(segment, tolerance: float, projection=None, viewport=None) -> int:
    """Segments for one Bezier curve segment: Wang's formula (object space) or in pixels.

    ``projection``: the 4x4 ``projection @ view @ model`` matrix and
    ``viewport`` ``(width, height)``; then ``tolerance`` is in pixels.
    """
    tolerance = positive_scalar(tolerance, "tolerance")
    homogeneous, rational = _prepare(segment.homogeneous(), segment.is_rational, projection, viewport)
    m_uu = second_derivative_bounds(homogeneous[:, None, :], rational, levels=0)[0]
    return _count(m_uu / 8.0, tolerance)


def patch_counts(patch, tolerance: float, projection=None, viewport=None) -> tuple[np.ndarray, np.ndarray]:
    """``inner (2,)`` and ``outer (4,)`` segment counts of one Bezier patch (outer in ``EDGES`` order).

    ``EDGES`` order is ``gl_TessLevelOuter`` order for quads with
    ``gl_TessCoord.xy = (u, v)``: edges ``u = 0``, ``v = 0``, ``u = 1``, ``v = 1``.
    """
    tolerance = positive_scalar(tolerance, "tolerance")
    homogeneous, rational = _prepare(patch.homogeneous(), patch.is_rational, projection, viewport)
    m_uu, m_uv, m_vv = second_derivative_bounds(homogeneous, rational, levels=0)
    inner = np.array([_count((m_uu + m_uv) / 4.0, tolerance), _count((m_vv + m_uv) / 4.0, tolerance)])
    outer = np.array(
        [
            _count(second_derivative_bounds(edge_coefficients(homogeneous, edge)[:, None, :], rational, levels=0)[0] / 8.0, tolerance)
            for edge in EDGES
        ]
    )
    return inner, outer


def subdivisions_for(max_count: int, cap: int) -> int:
    """Sub-domains per direction ``S = ceil(max_count / cap)`` so that no level exceeds ``cap``."""
    max_count = as_int(max_count, "max_count", minimum=1)
    cap = as_int(cap, "cap", minimum=1)
    return -(-max_count // cap)


def split_counts(counts, cap: int) -> tuple[int, np.ndarray]:
    """``(S, levels)``: one sub-domain factor for the whole draw and each count's level ``ceil(N / S)``.

    ``counts``: any integer array (>= 1). Every level is then in ``[1, cap]``
    and equal counts (a shared edge) give equal levels.
    """
    counts = np.asarray(counts, dtype=np.int64)
    if counts.size == 0:
        return 1, counts.copy()
    if counts.min() < 1:
        raise GeometryError("counts: segment counts must be >= 1")
    subdivisions = subdivisions_for(int(counts.max()), cap)
    return subdivisions, -(-counts // subdivisions)


def fixed_split(segments_per_edge: int, cap: int) -> np.ndarray:
    """Where each of the ``S = ceil(N / cap)`` sub-domains of a fixed-level draw starts: ``floor(k N / S)``,
    ``k = 0 .. S`` (the last is ``N``), as ``lib/tess_uniforms.glsl`` ``fixed_first`` computes them.

    The control stages give sub-domain ``k`` the difference of consecutive
    entries as its level (``floor(N / S)`` or ``ceil(N / S) <= cap``) and the
    evaluation stages put its vertices at ``(first + j) / N``: ``N = 100`` at
    cap 32 is 4 x 25, ``N = 97`` is 24, 24, 24, 25, exactly ``N`` segments.
    """
    segments_per_edge = as_int(segments_per_edge, "segments_per_edge", minimum=1)
    subdivisions = subdivisions_for(segments_per_edge, cap)
    return np.arange(subdivisions + 1) * segments_per_edge // subdivisions
