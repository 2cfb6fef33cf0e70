"""Object styles as the uniforms of the shared stroke and surface stages (``render/stroke.*``,
``render/surface.*``)."""

from __future__ import annotations

#: ``u_mode`` of the stroke stages: coverage into the stroke layer, the opaque core of a depth-tested
#: stroke, its anti-aliased rim, or a thin stroke in one depth-tested pass without depth writes.
STROKE_LAYER, STROKE_CORE, STROKE_RIM, STROKE_THIN = 0, 1, 2, 3
#: ``u_mode`` of the surface stages per ``style.shading``.
SURFACE_MODES = {"phong": 0, "zebra": 1, "curvature": 2, "normals": 3}


def stroke_uniforms(color, width: float, opacity: float, mode: int, hair: bool = False,
                    variation: float = 0.0) -> dict:
    """Stroke-stage uniforms: sRGB ``color`` (RGBA) at ``opacity``, ``width`` in pixels, one of the
    ``STROKE_*`` modes; ``hair`` shading with per-curve colour ``variation``."""
    return {"u_mode": mode, "u_width_px": float(width), "u_color": (*color[:3], float(opacity) * color[3]),
            "u_hair": int(hair), "u_color_variation": float(variation)}


def surface_uniforms(style, curvature_scale: float) -> dict:
    """Surface-stage uniforms of a surface ``style``; ``curvature_scale``: the curvature magnitude shown
    at full saturation in ``"curvature"`` shading (:func:`renderer.pipelines.surface_curvature.curvature_reference`)."""
    m = style.material
    iso = style.isolines
    wire = style.wireframe
    return {
        "u_color": (*style.color[:3], style.opacity * style.color[3]),
        "u_back_color": tuple(style.back_color[:3]),
        "u_material": (m.ambient, m.diffuse, m.specular, m.shininess),
        "u_mode": SURFACE_MODES[style.shading],
        "u_zebra_stripes": float(style.zebra_stripes),
        "u_iso_count": (iso.u, iso.v) if iso else (0, 0),
        "u_iso_width": float(iso.width) if iso else 0.0,
        "u_iso_color": tuple(iso.color) if iso else (0.0, 0.0, 0.0, 0.0),
        "u_wire_width": float(wire.width) if wire else 0.0,
        "u_wire_color": (*wire.color[:3], wire.opacity * wire.color[3]) if wire else (0.0, 0.0, 0.0, 0.0),
        "u_curvature_mode": 0 if style.curvature_kind == "mean" else 1,
        "u_curvature_scale": float(curvature_scale),
    }
