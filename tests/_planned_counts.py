"""Expected segment and triangle counts of the tessellation pipeline, from the GPU core's CPU mirror.

The control stages choose levels with the bounds of
``geometry.tessellate`` (``net_curve_count`` per curve piece,
``net_patch_counts`` per patch, both in pixels through ``projection @ view @ model``).
From those levels:

* a curve piece with count ``N`` in a draw split into ``S`` sub-domains is
  ``S`` isolines of level ``clamp(ceil(N / S), 1, cap)``;
* a quad domain with outer levels ``o_0..o_3`` (boundary vertices
  ``B = sum o``) and inner levels ``a, b`` has ``(a - 1)(b - 1)`` interior
  vertices, so a triangulation of it has ``T = 2 V - B - 2 = B + 2 (a - 1)(b - 1) - 2``
  triangles (Euler's formula for a triangulated disc). With equal spacing an
  inner level 1 counts as 2 unless every level is 1 (then two triangles).
"""

from __future__ import annotations

import math

from curvepatch.renderer.pipelines.frame import CURVE_TOLERANCE_FACTOR
from curvepatch.geometry.tessellate import net_curve_count, net_patch_counts


def model_view_projection(camera, size, obj):
    width, height = size
    return camera.projection_matrix(width / height) @ camera.view_matrix() @ obj.transform.matrix()


def curve_piece_counts(obj, camera, size, tolerance_px: float) -> list[int]:
    """Each Bezier piece's segment count of a single-curve object (tolerance ``CURVE_TOLERANCE_FACTOR`` finer)."""
    mvp = model_view_projection(camera, size, obj)
    return [net_curve_count(piece, tolerance_px * CURVE_TOLERANCE_FACTOR, projection=mvp, viewport=size)
            for curve in obj.curves() for piece in curve.to_bezier()]


def curve_segments(obj, camera, size, tolerance_px: float, cap: int) -> int:
    """Isoline segments of one single-curve object drawn in ``S = ceil(max N / cap)`` sub-domains."""
    counts = curve_piece_counts(obj, camera, size, tolerance_px)
    subdivisions = math.ceil(max(counts) / cap)
    return sum(subdivisions * min(max(math.ceil(n / subdivisions), 1), cap) for n in counts)


def quad_domain_triangles(outer, inner) -> int:
    if all(level == 1 for level in (*outer, *inner)):
        return 2
    a, b = (max(level, 2) for level in inner)
    return int(sum(outer)) + 2 * (a - 1) * (b - 1) - 2


def surface_triangles(obj, camera, size, tolerance_px: float, cap: int) -> int:
    """Triangles of a surface object whose patches all stay within ``cap`` (no sub-domain split)."""
    mvp = model_view_projection(camera, size, obj)
    total = 0
    for patch in obj.patches():
        inner, outer = net_patch_counts(patch, tolerance_px, projection=mvp, viewport=size)
        assert max(*inner, *outer) <= cap, "the expectation covers unsplit draws only"
        total += quad_domain_triangles(outer, inner)
    return total
