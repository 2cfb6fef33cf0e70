"""curvepatch: GPU-shader rendering of curves and surface patches, with a float64 CPU reference.

The namespace has four parts, each a folder of the repository:

* ``curvepatch.geometry``: the CPU reference (numpy, no GL) for every curve and surface model;
* ``curvepatch.shaders``: the GLSL sources and their ``#include`` loader;
* ``curvepatch.renderer``: contexts, GPU evaluators, scenes, pipelines, offscreen output, viewer, CLI;
* ``curvepatch.benchmarks``: the workloads behind ``curvepatch bench``.

The everyday names are re-exported here (``import curvepatch as cp; cp.render(...)``). They are
imported on first use, so ``import curvepatch`` costs nothing and loads no GL until it is needed.
"""

from __future__ import annotations

import importlib

#: public name -> subpackage that defines it
_EXPORTS: dict[str, str] = {
    **dict.fromkeys(
        [
            # errors
            "GeometryError", "DomainError", "ConvergenceWarning",
            # curves
            "Curve", "BezierCurve", "ParametricCurve", "HermiteCurve", "HermiteSpline", "CatmullRomSpline",
            "BSplineCurve", "KappaCurve", "HairStrands", "circle", "circular_arc", "nurbs_arc", "nurbs_circle",
            "periodic_bspline", "interpolating_bspline", "hair_strands",
            # surfaces
            "BezierPatch", "BSplineSurface", "PatchSet", "Mesh", "nurbs_sphere", "nurbs_torus", "nurbs_cylinder",
            "surface_of_revolution", "extrude", "ruled", "load_mesh",
            # Newell's tea set (package data)
            "teapot", "teacup", "teaspoon", "tea_set",
            # rotations
            "Quaternion", "slerp",
        ],
        "geometry",
    ),
    **dict.fromkeys(
        [
            "Scene", "SceneError", "Camera", "render", "render_with_info", "render_turntable", "save_png",
            "create_context", "ContextError", "GpuEvaluator",
        ],
        "renderer",
    ),
}

__all__ = ["geometry", "shaders", "renderer", *_EXPORTS]


def __getattr__(name: str):
    if name in ("geometry", "shaders", "renderer", "benchmarks"):
        return importlib.import_module(f"{__name__}.{name}")
    package = _EXPORTS.get(name)
    if package is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{package}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
