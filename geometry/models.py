"""Models shipped with the package: Newell's tea set (package data) and procedural demo models.

The tea set: :func:`teapot`, :func:`teacup` and :func:`teaspoon` read the
patch files in ``geometry/data/`` (see its README for where the data came
from) with :mod:`importlib.resources`, so they work from any directory and
from a wheel or an editable install. All three are z-up, bicubic and
oriented outward by default.

The demo builders return a fresh model that has ``tessellate(...)`` and
``bounding_box()``: exact NURBS quadrics (sphere, torus), a surface of
revolution (a vase from a cubic B-spline profile) and a bicubic Bezier
patch set (a rippled "wave" sheet whose patches join C2).
"""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path
from typing import Callable

import numpy as np

from .validation import GeometryError, as_int
from .bspline import BSplineCurve
from .bspline_surface import BSplineSurface, nurbs_sphere, nurbs_torus, surface_of_revolution
from .knots import clamped_knots
from .patchset import PatchSet, check_orient

#: The models of Newell's tea set shipped as package data (``geometry/data/NAME.txt``).
TEA_SET = ("teapot", "teacup", "teaspoon")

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


# -- the tea set ---------------------------------------------------------------------------------
def _tea_set_file(name: str):
    if not isinstance(name, str) or name not in TEA_SET:
        raise GeometryError(f"name: unknown tea set model {name!r}; choose one of {', '.join(TEA_SET)}")
    return resources.files(__package__).joinpath("data", f"{name}.txt")


def tea_set_path(name: str) -> Path:
    """The packaged patch file of tea set model ``name`` (one of :data:`TEA_SET`), for tools that take a path.

    The file is in the classic teapot text format (:mod:`geometry.patch_files`)
    with the patches as the source data orders them.
    """
    return Path(str(_tea_set_file(name)))


def tea_set(name: str, orient: str | None = "outward") -> PatchSet:
    """Tea set model ``name`` (one of :data:`TEA_SET`) as a :class:`PatchSet`, z-up.

    ``orient``: ``"outward"`` (default, normals point out of each piece) or
    ``None`` (the file's patch order); see :meth:`PatchSet.load`. The sets
    are immutable, so every call with the same arguments returns the same one.
    """
    _tea_set_file(name)
    check_orient(orient)
    return _load_tea_set(name, orient)


@functools.lru_cache(maxsize=None)
def _load_tea_set(name: str, orient: str | None) -> PatchSet:
    text = _tea_set_file(name).read_text(encoding="ascii")
    return PatchSet.loads(text, f"curvepatch.geometry/data/{name}.txt", orient=orient)


def teapot(orient: str | None = "outward") -> PatchSet:
    """The Utah teapot: 32 bicubic patches, 306 control points, z-up, x -3 .. 3.434, y -2 .. 2, z 0 .. 3.15.

    Rim, body, handle, spout, lid and bottom; the lid apex ``(0, 0, 3.15)``
    and the bottom centre ``(0, 0, 0)`` are collapsed patch edges (poles).
    ``orient``: see :func:`tea_set`.
    """
    return tea_set("teapot", orient)


def teacup(orient: str | None = "outward") -> PatchSet:
    """Newell's teacup on its saucer: 26 bicubic patches (cup and saucer 24, handle 2), z-up.

    The saucer's radius is about 0.98, the rim's height about 0.86.

    ``orient``: see :func:`tea_set`.
    """
    return tea_set("teacup", orient)


def teaspoon(orient: str | None = "outward") -> PatchSet:
    """Newell's teaspoon: 16 bicubic patches, z-up as converted (the handle runs along z from -1 to 0.21).

    ``orient``: see :func:`tea_set`.
    """
    return tea_set("teaspoon", orient)
