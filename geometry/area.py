"""Surface area of Bezier patches (and everything that converts to them) to a requested tolerance.

``area = sum_k int_[0,1]^2 |S_u x S_v| du dv`` over the patches (in any
dimension ``d >= 2``, ``|S_u x S_v| = sqrt(|S_u|^2 |S_v|^2 - (S_u . S_v)^2)``,
the Gram determinant; in 3D the cross product itself). Adaptive tensor
Gauss-Legendre: each rectangle's 8 x 8 rule is compared with the sum of the
same rule on its four quarters, and a rectangle is accepted when the two
differ by at most its share (in parameter area) of ``tolerance`` times the
total. The summed differences of the accepted rectangles are the error
estimate; the sum of the refined values is the area. Patches are
polynomial or rational inside, so the rule converges fast except where the
area element has a kink (a degenerate edge such as a sphere's pole), which
bisection isolates.
"""

from __future__ import annotations

import numpy as np

from .closest import patch_jet, patch_stack
from .patch import BezierPatch
from .validation import GeometryError, as_instances, positive_scalar

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)
_NODES = 0.5 * (_NODES + 1.0)
_WEIGHTS = 0.5 * _WEIGHTS
#: Deepest quartering of one patch (4^-20 of its parameter square).
_MAX_AREA_DEPTH = 20
#: Most rectangles refined at once (bounds time and memory).
_MAX_AREA_RECTANGLES = 1 << 14
#: Smallest relative tolerance: an 8 x 8 sum carries ~1e-16 relative round-off.
MIN_AREA_TOLERANCE = 1e-14


def _rule(nets: np.ndarray, piece: np.ndarray, u0: np.ndarray, v0: np.ndarray, size: np.ndarray) -> np.ndarray:
    """8 x 8 Gauss-Legendre area of each square ``[u0, u0 + size] x [v0, v0 + size]`` of patch ``piece``."""
    count = piece.size
    uu = (u0[:, None, None] + size[:, None, None] * _NODES[None, :, None]) * np.ones((1, 1, _NODES.size))
    vv = (v0[:, None, None] + size[:, None, None] * _NODES[None, None, :]) * np.ones((1, _NODES.size, 1))
    index = np.repeat(piece, _NODES.size**2)
    jet = patch_jet(nets[index], uu.reshape(-1), vv.reshape(-1))
    su, sv = jet[1, 0], jet[0, 1]
    if su.shape[1] == 3:
        element = np.linalg.norm(np.cross(su, sv), axis=-1)
    else:
        gram = np.einsum("nd,nd->n", su, su) * np.einsum("nd,nd->n", sv, sv) - np.einsum("nd,nd->n", su, sv) ** 2
        element = np.sqrt(np.maximum(gram, 0.0))
    element = element.reshape(count, _NODES.size, _NODES.size)
    return size**2 * np.einsum("i,nij,j->n", _WEIGHTS, element, _WEIGHTS)


def surface_area(patches, tolerance: float = 1e-10) -> tuple[float, float]:
    """Area of a list of Bezier patches (``d >= 2``) and its error estimate: ``(area, error)``.

    ``tolerance`` is relative (``>= 1e-14``): refinement stops when the
    estimate is at most ``tolerance * area``. Capped at 20 quarterings of a
    patch and 2^14 rectangles in refinement, so it always terminates; the
    estimate then reports what was reached.
    """
    tolerance = positive_scalar(tolerance, "tolerance")
    if tolerance < MIN_AREA_TOLERANCE:
        raise GeometryError(
            f"tolerance: {tolerance!r} is below float64 round-off for an area; use >= {MIN_AREA_TOLERANCE}"
        )
    patches = as_instances(patches, "patches", BezierPatch)
    nets = patch_stack(patches)
    if nets.shape[-1] - 1 < 2:
        raise GeometryError(f"patches: an area needs points of dimension >= 2, got {nets.shape[-1] - 1}")
    piece = np.arange(nets.shape[0])
    u0 = np.zeros(piece.size)
    v0 = np.zeros(piece.size)
    size = np.ones(piece.size)
    whole = _rule(nets, piece, u0, v0, size)
    budget = tolerance * max(float(np.abs(whole).sum()), np.finfo(float).tiny) / piece.size
    area = 0.0
    error = 0.0
    for depth in range(_MAX_AREA_DEPTH + 1):
        half = 0.5 * size
        cu = np.concatenate([u0, u0 + half, u0, u0 + half])
        cv = np.concatenate([v0, v0, v0 + half, v0 + half])
        quarters = _rule(nets, np.tile(piece, 4), cu, cv, np.tile(half, 4)).reshape(4, -1)
        refined = quarters.sum(axis=0)
        difference = np.abs(refined - whole)
        last = depth == _MAX_AREA_DEPTH or 4 * piece.size > _MAX_AREA_RECTANGLES
        done = (difference <= budget * size**2) | last
        area += float(refined[done].sum())
        error += float(difference[done].sum())
        keep = ~done
        if not keep.any():
            break
        piece = np.tile(piece[keep], 4)
        u0, v0 = cu.reshape(4, -1)[:, keep].reshape(-1), cv.reshape(4, -1)[:, keep].reshape(-1)
        size = np.tile(half[keep], 4)
        whole = quarters[:, keep].reshape(-1)
    return area, error
