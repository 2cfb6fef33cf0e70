"""Procedural demo models shipped with the package (the Utah teapot file is not part of it).

Each builder returns a fresh model that has ``tessellate(...)`` and
``bounding_box()``: exact NURBS quadrics (sphere, torus), a surface of
revolution (a vase from a cubic B-spline profile) and a bicubic Bezier
patch set (a rippled "wave" sheet whose patches join C2).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .validation import GeometryError, as_int
from .bspline import BSplineCurve
from .bspline_surface import BSplineSurface, nurbs_sphere, nurbs_torus, surface_of_revolution
from .knots import clamped_knots
from .patchset import PatchSet

#: The vase profile in the ``xz`` plane (``x`` = radius, ``z`` = height), bottom centre first.
VASE_PROFILE = np.array(
    [
        [0.0, 0.0, 0.0],
        [0.35, 0.0, 0.0],
        [0.55, 0.0, 0.05],
        [0.75, 0.0, 0.45],
        [0.5, 0.0, 1.0],
        [0.28, 0.0, 1.35],
        [0.32, 0.0, 1.65],
        [0.45, 0.0, 1.8],
    ]
)


def demo_sphere() -> BSplineSurface:
    """Unit sphere at the origin (exact NURBS, degree 2 x 2, 8 rational Bezier patches)."""
    return nurbs_sphere((0.0, 0.0, 0.0), 1.0)


def demo_torus() -> BSplineSurface:
    """Ring torus about ``z``: major radius 1, minor radius 0.35 (exact NURBS, 16 patches)."""
    return nurbs_torus((0.0, 0.0, 0.0), 1.0, 0.35)


def demo_vase() -> BSplineSurface:
    """A vase: the cubic clamped B-spline :data:`VASE_PROFILE` revolved about ``z`` (open at the top)."""
    profile = BSplineCurve(VASE_PROFILE, clamped_knots(VASE_PROFILE.shape[0], 3), 3)
    return surface_of_revolution(profile, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0))


def demo_wave(patches_per_side: int = 4) -> PatchSet:
    """A 2 x 2 sheet rippled by ``z = 0.15 sin(pi x) cos(pi y)``, as bicubic Bezier patches.

    Built as a clamped uniform bicubic B-spline surface whose control
    points sample the ripple, then split into its ``patches_per_side^2``
    Bezier patches (so neighbours join C2 and share their edge control
    points exactly).
    """
    count = as_int(patches_per_side, "patches_per_side", minimum=1) + 3
    x = np.linspace(-1.0, 1.0, count)
    xx, yy = np.meshgrid(x, x, indexing="ij")
    net = np.stack([xx, yy, 0.15 * np.sin(np.pi * xx) * np.cos(np.pi * yy)], axis=-1)
    knots = clamped_knots(count, 3)
    return BSplineSurface(net, knots, knots, 3, 3).to_patchset()


#: Demo model builders by name (what ``curvepatch`` scenes and the renderer refer to).
DEMO_MODELS: dict[str, Callable[[], BSplineSurface | PatchSet]] = {
    "sphere": demo_sphere,
    "torus": demo_torus,
    "vase": demo_vase,
    "wave": demo_wave,
}


def demo_model(name: str) -> BSplineSurface | PatchSet:
    """Build the demo model called ``name`` (one of :data:`DEMO_MODELS`)."""
    if not isinstance(name, str) or name not in DEMO_MODELS:
        raise GeometryError(f"name: unknown demo model {name!r}; choose one of {sorted(DEMO_MODELS)}")
    return DEMO_MODELS[name]()
