"""The viewer's display toggles, as changes to the scene's own style objects and settings. No GL.

Each toggle builds new style values with the scene format's defaults
(``CurveStyle.from_json`` / ``SurfaceStyle.from_json`` given ``true`` for
the overlay, the object's colour as the automatic one) and puts a restyled
copy of each affected object in the scene, so the renderer's
:meth:`~renderer.pipelines.SceneRenderer.sync` rebuilds exactly those
objects with the programs their new style needs (e.g. the curvature
colour). The file's style keys (``style_json``) are untouched: saving
writes the scene's own styles, not the viewer's display state.

A toggle turns its feature on everywhere if no object shows it yet, and off
everywhere otherwise. Each returns a one-line description for the terminal.
"""

from __future__ import annotations

from dataclasses import replace

from curvepatch.renderer.scene.overlays import control_polygon
from curvepatch.renderer.scene.scene import CURVE, MAX_UNIFORM_LEVEL
from curvepatch.renderer.scene.fields import plural
from curvepatch.renderer.scene.styles import CurveStyle, SurfaceStyle

#: ``Z`` cycles the surfaces through these shadings.
SHADING_CYCLE = ("phong", "zebra", "curvature")
#: Tolerance limits of ``+``/``-`` (pixels; the scene format's range for ``settings.tolerance_px``).
TOLERANCE_RANGE = (0.01, 16.0)
#: Uniform-level limits of ``+``/``-`` (the scene format's range for ``settings.uniform_level``).
LEVEL_RANGE = (1, MAX_UNIFORM_LEVEL)


def _curve_defaults(obj, **overlays) -> CurveStyle:
    """The object's style as the scene format builds it with the given overlay keys (e.g. ``control_polygon=True``)."""
    return CurveStyle.from_json(overlays, obj.path + ".style", obj.style.color, obj.style.shading)


def _surface_defaults(obj, **overlays) -> SurfaceStyle:
    return SurfaceStyle.from_json(overlays, obj.path + ".style", obj.style.color)


def restyle(scene, index: int, style) -> None:
    """Replace ``scene.objects[index]`` by a copy with ``style`` (the renderer rebuilds it on its next sync)."""
    scene.objects[index] = replace(scene.objects[index], style=style)


def toggle_wireframe(scene) -> str:
    """``W``: the tessellation's triangle edges on every surface."""
    surfaces = [i for i, o in enumerate(scene.objects) if not o.is_curve]
    if not surfaces:
        return "wireframe: this scene has no surfaces"
    on = not any(scene.objects[i].style.wireframe is not None for i in surfaces)
    for i in surfaces:
        obj = scene.objects[i]
        restyle(scene, i, replace(obj.style, wireframe=_surface_defaults(obj, wireframe=True).wireframe if on
                                  else None))
    return f"wireframe {'on' if on else 'off'} ({plural(len(surfaces), 'surface')})"


def toggle_control(scene) -> str:
    """``C``: control polygons and points of curves, control nets and points of surfaces."""
    curves = [i for i, o in enumerate(scene.objects) if o.is_curve and control_polygon(o) is not None]
    surfaces = [i for i, o in enumerate(scene.objects) if not o.is_curve]
    if not curves and not surfaces:
        return "control points: no object in this scene has control points"
    shown = any(scene.objects[i].style.control_polygon is not None or scene.objects[i].style.control_points
                is not None for i in curves)
    shown = shown or any(scene.objects[i].style.control_net is not None or scene.objects[i].style.control_points
                         is not None for i in surfaces)
    on = not shown
    for i in curves:
        obj = scene.objects[i]
        defaults = _curve_defaults(obj, control_polygon=True, control_points=True)
        restyle(scene, i, replace(obj.style, control_polygon=defaults.control_polygon if on else None,
                                  control_points=defaults.control_points if on else None))
    for i in surfaces:
        obj = scene.objects[i]
        defaults = _surface_defaults(obj, control_net=True, control_points=True)
        restyle(scene, i, replace(obj.style, control_net=defaults.control_net if on else None,
                                  control_points=defaults.control_points if on else None))
    return f"control points {'on' if on else 'off'} ({plural(len(curves) + len(surfaces), 'object')})"


def toggle_normals(scene) -> str:
    """``N``: curvature combs on curves (not on strand families such as hair); normal-colour shading on
    surfaces (back to Phong when off)."""
    curves = [i for i, o in enumerate(scene.objects) if o.category == CURVE]
    surfaces = [i for i, o in enumerate(scene.objects) if not o.is_curve]
    on = not (any(scene.objects[i].style.curvature_comb is not None for i in curves)
              or any(scene.objects[i].style.shading == "normals" for i in surfaces))
    for i in curves:
        obj = scene.objects[i]
        comb = _curve_defaults(obj, curvature_comb=True).curvature_comb if on else None
        restyle(scene, i, replace(obj.style, curvature_comb=comb))
    for i in surfaces:
        restyle(scene, i, replace(scene.objects[i].style, shading="normals" if on else "phong"))
    parts = []
    if curves:
        parts.append(f"curvature combs {'on' if on else 'off'} ({plural(len(curves), 'curve object')})")
    if surfaces:
        parts.append(f"normal shading {'on' if on else 'off'} ({plural(len(surfaces), 'surface')})")
    return "; ".join(parts) or "normals: the scene is empty"


def cycle_shading(scene) -> str:
    """``Z``: surfaces Phong -> zebra stripes -> curvature colour -> Phong (all follow the first surface)."""
    surfaces = [i for i, o in enumerate(scene.objects) if not o.is_curve]
    if not surfaces:
        return "zebra/curvature: this scene has no surfaces"
    current = scene.objects[surfaces[0]].style.shading
    following = SHADING_CYCLE[(SHADING_CYCLE.index(current) + 1) % len(SHADING_CYCLE)] \
        if current in SHADING_CYCLE else SHADING_CYCLE[1]
    for i in surfaces:
        restyle(scene, i, replace(scene.objects[i].style, shading=following))
    return f"surface shading: {following} ({plural(len(surfaces), 'surface')})"


def toggle_tessellation(scene) -> str:
    """``A``: adaptive tessellation (levels from ``tolerance_px``) <-> uniform (``uniform_level`` everywhere)."""
    mode = "uniform" if scene.settings.tessellation == "adaptive" else "adaptive"
    scene.settings = replace(scene.settings, tessellation=mode)
    return scene.settings.describe_tessellation()


def refine(scene, finer: bool) -> str:
    """``+`` (``finer``) / ``-``: adaptive mode halves / doubles ``tolerance_px`` within
    :data:`TOLERANCE_RANGE`; uniform mode doubles / halves ``uniform_level`` within :data:`LEVEL_RANGE`."""
    settings = scene.settings
    if settings.tessellation == "uniform":
        low, high = LEVEL_RANGE
        level = settings.uniform_level * 2 if finer else settings.uniform_level // 2
        scene.settings = replace(settings, uniform_level=min(max(level, low), high))
    else:
        low, high = TOLERANCE_RANGE
        tolerance = settings.tolerance_px * (0.5 if finer else 2.0)
        scene.settings = replace(settings, tolerance_px=min(max(tolerance, low), high))
    return scene.settings.describe_tessellation()
