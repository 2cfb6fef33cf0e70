"""The ``"curvature"`` shading's colour scale: surface curvature of the patches, on the CPU."""

from __future__ import annotations

import numpy as np

#: Parameters of the sample grid (per direction, per patch) the reference curvature is taken over.
SAMPLES = np.linspace(0.02, 0.98, 9)


def patch_curvature(patch, u: np.ndarray, v: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Curvature of ``patch`` at parameters ``u``, ``v`` (equal shapes) from its exact derivatives.

    ``kind``: ``"mean"`` ``H = (eG - 2fF + gE) / 2(EG - F^2)`` or Gaussian
    ``K = (eg - f^2) / (EG - F^2)`` (first and second fundamental forms).
    Returns ``(values, ok)``: ``ok`` is False where the surface normal is
    degenerate (there ``values`` is meaningless); units 1/length
    (mean) or 1/length^2 (Gaussian).
    """
    su = patch.derivative(u, v, 1, 0)
    sv = patch.derivative(u, v, 0, 1)
    suu = patch.derivative(u, v, 2, 0)
    suv = patch.derivative(u, v, 1, 1)
    svv = patch.derivative(u, v, 0, 2)
    n = np.cross(su, sv)
    length = np.linalg.norm(n, axis=-1)
    ok = length > 1e-12 * max(1.0, float(np.abs(patch.control_net).max()) ** 2)
    n = n / np.where(ok, length, 1.0)[..., None]
    E, F, G = (su * su).sum(-1), (su * sv).sum(-1), (sv * sv).sum(-1)
    e, f, g = (suu * n).sum(-1), (suv * n).sum(-1), (svv * n).sum(-1)
    det = np.where(ok, E * G - F * F, 1.0)
    if kind == "mean":
        return (e * G - 2 * f * F + g * E) / (2 * det), ok
    return (e * g - f * f) / det, ok


def curvature_reference(obj) -> float:
    """Curvature magnitude mapped to full colour saturation in ``"curvature"`` shading.

    ``curvature_scale`` from the style, else the 95th percentile of
    ``|``:func:`patch_curvature` ``|`` of the style's kind over a 9 x 9
    sample grid per patch (1 when that is 0: a flat surface).
    """
    style = obj.style
    if style.curvature_scale is not None:
        return style.curvature_scale
    u, v = np.meshgrid(SAMPLES, SAMPLES, indexing="ij")
    values = []
    for patch in obj.patches():
        value, ok = patch_curvature(patch, u, v, style.curvature_kind)
        values.append(np.abs(value[ok]))
    values = np.concatenate(values) if values else np.zeros(0)
    values = values[np.isfinite(values)]
    reference = float(np.percentile(values, 95)) if values.size else 0.0
    return reference if reference > 0 else 1.0
