"""Tessellation levels on this device: the driver's safe cap and the sub-domain split of a draw.

The counts themselves are geometry (:mod:`geometry.tessellate`:
:func:`~geometry.tessellate.net_segment_counts` mirrors what the control
stages of ``shaders/tess/*.tesc`` compute, ``shaders/lib/tess_levels.glsl``).
What is left here depends on the GPU:

* Levels are capped at :func:`safe_level`. Mesa's llvmpipe advertises
  ``GL_MAX_TESS_GEN_LEVEL = 64`` but renders wrong triangles above about 40
  (docs/gpu.md), so it is capped at 32 there.
* Density beyond the cap comes from drawing each primitive as ``S x S``
  sub-domains (instances; the evaluation stage remaps ``(u, v)``), never
  from a higher level: a count ``N`` becomes ``S = ceil(N_max / cap)``
  sub-domains with level ``ceil(N / S)`` each (:func:`split_counts`). One
  ``S`` serves a whole draw, which keeps shared edges identical.
"""

from __future__ import annotations

import numpy as np

from curvepatch.geometry import GeometryError
from curvepatch.geometry.validation import as_int

#: Level cap on software rasterizers (llvmpipe output is wrong above about 40).
SOFTWARE_SAFE_LEVEL = 32


def safe_level(info) -> int:
    """The highest tessellation level to request on this driver (``info``: :class:`renderer.gpu.context.GLInfo`)."""
    if info.is_software:
        return min(SOFTWARE_SAFE_LEVEL, info.max_tess_gen_level)
    return int(info.max_tess_gen_level)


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


def uniform_starts(segments_per_edge: int, cap: int) -> np.ndarray:
    """Where each of the ``S = ceil(N / cap)`` sub-domains of a uniform-level draw starts: ``floor(k N / S)``,
    ``k = 0 .. S`` (the last is ``N``), as ``lib/tess_uniforms.glsl`` ``uniform_first`` computes them.

    The control stages give sub-domain ``k`` the difference of consecutive
    entries as its level (``floor(N / S)`` or ``ceil(N / S) <= cap``) and the
    evaluation stages put its vertices at ``(first + j) / N``: ``N = 100`` at
    cap 32 is 4 x 25, ``N = 97`` is 24, 24, 24, 25, exactly ``N`` segments.
    """
    segments_per_edge = as_int(segments_per_edge, "segments_per_edge", minimum=1)
    subdivisions = subdivisions_for(segments_per_edge, cap)
    return np.arange(subdivisions + 1) * segments_per_edge // subdivisions
