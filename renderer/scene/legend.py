"""Colour-bar legends for the ``"curvature"`` and ``"zebra"`` shadings, drawn on the CPU. No GL.

A scene's ``legend`` (:class:`Legend`, off unless the scene asks) gets one
entry (:class:`LegendEntry`) per visible surface shaded ``"curvature"`` or
``"zebra"``: a title, the colour bar and its value range with ticks.

* curvature: the bar is the shader's diverging ramp (``shaders/render/curvature.glsl``:
  blue, grey, red, mixed in sRGB) over ``[-scale, +scale]``, where ``scale`` is the
  curvature shown at full saturation (:func:`renderer.pipelines.surface_curvature.curvature_reference`,
  the style's ``curvature_scale`` or the 95th percentile of ``|H|`` or ``|K|`` over the patches);
  values beyond it take the end colours;
* zebra: the stripes of ``shaders/render/surface.frag`` over the reflected view vector's elevation,
  -90 to +90 degrees, ``zebra_stripes`` light-dark periods.

The colours are those of a surface point facing the camera (the shaders
darken points turned away by up to 40%). The legend is laid out as
:class:`~renderer.scene.captions.Caption` pieces (a coverage mask, its place in
whole-image pixels, a colour): a translucent panel, the bar one run of
equal 8-bit colour per piece, tick marks and text (rasterized like the
captions). :func:`image` composites them on the CPU into one premultiplied
RGBA image, which the renderer draws after the captions in one pass, so
tiled and untiled renders and every pipeline draw the same legend pixels.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from curvepatch.renderer.scene import fields
from curvepatch.renderer.scene.captions import Caption, rasterize
from curvepatch.renderer.scene.styles import Label

#: The diverging ramp's end and middle colours (sRGB), as in ``shaders/render/curvature.glsl``.
RAMP_COOL = (0.230, 0.299, 0.754)
RAMP_MIDDLE = (0.865, 0.865, 0.865)
RAMP_WARM = (0.706, 0.016, 0.150)
#: The zebra stripes' dark and light shades (linear light), as in ``shaders/render/surface.frag``.
ZEBRA_DARK, ZEBRA_LIGHT = 0.02, 0.92

#: Where the legend goes: a corner (entries stacked) or the middle of the top or bottom edge (entries in a row).
POSITIONS = ("top-right", "top-left", "bottom-right", "bottom-left", "top", "bottom")
#: The shadings that get a legend entry.
LEGEND_SHADINGS = ("curvature", "zebra")


def diverging_ramp(x) -> np.ndarray:
    """The curvature shading's colour (sRGB ``(..., 3)``) at ``x = value / scale`` (clamped to [-1, 1])."""
    x = np.clip(np.asarray(x, dtype=np.float64), -1.0, 1.0)[..., None]
    middle, cool, warm = (np.asarray(c) for c in (RAMP_MIDDLE, RAMP_COOL, RAMP_WARM))
    return np.where(x < 0, middle + (cool - middle) * -x, middle + (warm - middle) * x)


def linear_to_srgb(c) -> np.ndarray:
    """sRGB transfer function (IEC 61966-2-1), elementwise, of linear values clamped to [0, 1]."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1.0 / 2.4) - 0.055)


def zebra_shade(elevation_deg, stripes: int) -> np.ndarray:
    """The zebra shading's grey (sRGB ``(..., 3)``) for a reflected view vector at ``elevation_deg``
    (-90 to 90): ``stripes`` dark-light periods over the half circle, light where ``sin`` is positive."""
    x = (np.asarray(elevation_deg, dtype=np.float64) / 180.0 + 0.5) * stripes
    light = np.sin(2.0 * math.pi * x) > 0
    return np.repeat(linear_to_srgb(np.where(light, ZEBRA_LIGHT, ZEBRA_DARK))[..., None], 3, axis=-1)


@dataclass(frozen=True)
class Legend:
    """Where and how large the scene's legend is drawn.

    ``position``: one of :data:`POSITIONS`; ``text_size``: pixels (``None``:
    2% of the image height, 11 to 26 px). In a scene file: ``"legend": true``
    or ``{"position": "bottom", "text_size": 14}``.
    """

    position: str = "top-right"
    text_size: float | None = None

    @classmethod
    def from_json(cls, value: Any, path: str = "legend") -> "Legend | None":
        """``true`` (the defaults), ``false`` (no legend: None) or ``{"position", "text_size"}``."""
        if isinstance(value, bool):
            return cls() if value else None
        if not isinstance(value, Mapping):
            raise fields.SceneError(f'{path}: expected true, false or {{"position", "text_size"}}, '
                                    f"got {fields._kind(value)}")
        data = fields.mapping(value, path, ("position", "text_size"))
        position = fields.string(data["position"], fields.join(path, "position"), POSITIONS) \
            if "position" in data else cls.position
        size = fields.number(data["text_size"], fields.join(path, "text_size"), minimum=6.0, maximum=96.0) \
            if "text_size" in data else None
        return cls(position, size)

    def to_json(self) -> dict[str, Any]:
        """The keys that differ from the defaults."""
        out: dict[str, Any] = {}
        if self.position != Legend.position:
            out["position"] = self.position
        if self.text_size is not None:
            out["text_size"] = self.text_size
        return out

    def text_px(self, image_height: int) -> float:
        """The text size in pixels for an image ``image_height`` pixels high."""
        if self.text_size is not None:
            return float(self.text_size)
        return float(min(max(round(0.02 * image_height), 11), 26))


@dataclass(frozen=True)
class LegendEntry:
    """One colour bar: ``title``, the value at each end (``low``, ``high``) with ``unit``, and the sRGB
    colour of ``samples`` evenly spaced values from low to high (``colors``, ``(samples, 3)``)."""

    title: str
    low: float
    high: float
    unit: str
    shading: str
    scale: float
    stripes: int = 0

    def colors(self, samples: int) -> np.ndarray:
        """sRGB ``(samples, 3)`` of the values ``linspace(low, high, samples)``, as the shader colours them."""
        values = np.linspace(self.low, self.high, samples)
        if self.shading == "curvature":
            return diverging_ramp(values / self.scale)
        return zebra_shade(values, self.stripes)

    def ticks(self) -> list[tuple[float, str]]:
        """``(fraction along the bar, text)`` at both ends and at zero."""
        def text(value: float) -> str:
            if value == 0:
                return "0"
            return f"{value:+.3g}{self.unit}" if self.unit == "°" else f"{value:+.3g}"

        return [(0.0, text(self.low)), (0.5, text(0.0)), (1.0, text(self.high))]


def entry_for(obj, curvature_scale: float) -> LegendEntry | None:
    """The legend entry of scene object ``obj`` (None unless a surface shaded as in :data:`LEGEND_SHADINGS`);
    ``curvature_scale``: the curvature at full saturation, as the renderer passes it to the shader."""
    if obj.is_curve or obj.style.shading not in LEGEND_SHADINGS:
        return None
    style, shading = obj.style, obj.style.shading
    name = obj.name if obj.name is not None else obj.kind
    if shading == "zebra":
        return LegendEntry(f"{name}: zebra, {style.zebra_stripes} stripes (reflection elevation)", -90.0, 90.0,
                           "°", "zebra", 90.0, style.zebra_stripes)
    gaussian = style.curvature_kind == "gaussian"
    unit = "1/length^2" if gaussian else "1/length"
    what = "Gaussian curvature K" if gaussian else "mean curvature H"
    scale = float(curvature_scale)
    return LegendEntry(f"{name}: {what} ({unit})", -scale, scale, "", "curvature", scale)


def entries(pairs) -> list[LegendEntry]:
    """The entries of ``(object, curvature_scale)`` pairs, in order, each distinct entry once."""
    out: list[LegendEntry] = []
    for obj, scale in pairs:
        entry = entry_for(obj, scale)
        if entry is not None and entry not in out:
            out.append(entry)
    return out


def _solid(height: int, width: int) -> np.ndarray:
    return np.full((height, width), 255, dtype=np.uint8)


def _entry_pieces(entry: LegendEntry, text: float, bar_width: int, ink) -> tuple[list, int, int]:
    """One entry's pieces ``(mask, x, y, colour)`` relative to its top-left, and its width and height."""
    pieces: list[tuple[np.ndarray, int, int, tuple]] = []
    bar_height = int(round(0.9 * text))
    tick = max(2, int(round(0.3 * text)))
    title = rasterize(entry.title, text)
    bar_width = max(bar_width, title.shape[1] - 4)  # a bar as wide as its title
    pieces.append((title, 0, 0, ink))
    y = title.shape[0] + int(round(0.15 * text))
    colors = np.round(entry.colors(bar_width) * 255.0).astype(np.int64)
    # One piece per run of columns of the same 8-bit colour.
    starts = np.flatnonzero(np.r_[True, np.any(colors[1:] != colors[:-1], axis=1)])
    for start, end in zip(starts, np.r_[starts[1:], bar_width]):
        color = tuple(float(c) / 255.0 for c in colors[start]) + (1.0,)
        pieces.append((_solid(bar_height, int(end - start)), int(start), y, color))
    y += bar_height
    labels_top = y + tick
    for fraction, label in entry.ticks():
        x = min(int(round(fraction * (bar_width - 1))), bar_width - 1)
        pieces.append((_solid(tick, 1), x, y, ink))
        mask = rasterize(label, 0.85 * text)
        left = min(max(x - mask.shape[1] // 2, -2), bar_width - mask.shape[1] + 2)
        pieces.append((mask, left, labels_top, ink))
    height = labels_top + rasterize("0", 0.85 * text).shape[0]
    return pieces, max(bar_width, title.shape[1]), height


def layout(legend: Legend, items: list[LegendEntry], image_size: tuple[int, int], background) -> list[Caption]:
    """The pieces that draw ``items`` at the legend's position in an image of ``image_size`` pixels, panel
    first (:class:`Caption` masks in whole-image pixels, origin top-left): stacked in a corner, side by
    side at the top or bottom edge."""
    if not items:
        return []
    width, height = image_size
    text = legend.text_px(height)
    ink = Label("legend").color_on(background)
    dark_text = sum(ink[:3]) < 1.5
    panel_color = (1.0, 1.0, 1.0, 0.8) if dark_text else (0.1, 0.12, 0.15, 0.72)
    pad = int(round(0.6 * text))
    row = legend.position in ("top", "bottom")
    bar_width = int(min(max(round(0.18 * width / (len(items) if row else 1)), 100), 400, max(width - 4 * pad, 8)))
    pieces: list[tuple[np.ndarray, int, int, tuple]] = []  # relative to the panel's top-left
    x = y = pad
    panel_w = panel_h = 0
    for entry in items:
        entry_pieces, entry_w, entry_h = _entry_pieces(entry, text, bar_width, ink)
        pieces.extend((mask, x + dx, y + dy, color) for mask, dx, dy, color in entry_pieces)
        panel_w, panel_h = max(panel_w, x + entry_w + pad), max(panel_h, y + entry_h + pad)
        if row:
            x += entry_w + 2 * pad
        else:
            y += entry_h + pad
    margin = pad
    if row:
        x0 = (width - panel_w) // 2
    else:
        x0 = width - panel_w - margin if legend.position.endswith("right") else margin
    y0 = margin if legend.position.startswith("top") else height - panel_h - margin
    placed = [Caption(_solid(panel_h, panel_w), x0, y0, panel_color)]
    placed.extend(Caption(mask, x0 + dx, y0 + dy, tuple(color)) for mask, dx, dy, color in pieces)
    return placed


def image(pieces: list[Caption]) -> tuple[int, int, np.ndarray] | None:
    """The pieces composited in order over transparency, as the layer composite pass would draw them:
    ``(x, y, rgba)`` with ``rgba`` premultiplied uint8 ``(h, w, 4)`` (top row first) the size of the
    panel, whose top-left pixel is column ``x``, row ``y`` of the whole image; None without pieces."""
    box = panel_box(pieces)
    if box is None:
        return None
    x0, y0, w, h = box
    out = np.zeros((h, w, 4))
    for piece in pieces:
        rows, columns = piece.mask.shape
        top, left = piece.y - y0, piece.x - x0
        t0, l0, t1, l1 = max(top, 0), max(left, 0), min(top + rows, h), min(left + columns, w)
        if t1 <= t0 or l1 <= l0:
            continue
        alpha = piece.mask[t0 - top:t1 - top, l0 - left:l1 - left, None] / 255.0 * piece.color[3]
        source = np.concatenate([np.broadcast_to(np.asarray(piece.color[:3]), alpha.shape[:2] + (3,)) * alpha, alpha],
                                axis=-1)
        out[t0:t1, l0:l1] = source + out[t0:t1, l0:l1] * (1.0 - alpha)
    return x0, y0, np.round(np.clip(out, 0.0, 1.0) * 255.0).astype(np.uint8)


def panel_box(pieces: list[Caption]) -> tuple[int, int, int, int] | None:
    """The legend panel's box ``(x, y, w, h)`` in whole-image pixels (origin top-left), or None."""
    if not pieces:
        return None
    panel = pieces[0]
    return panel.x, panel.y, panel.mask.shape[1], panel.mask.shape[0]


__all__ = ["Legend", "LegendEntry", "POSITIONS", "LEGEND_SHADINGS", "diverging_ramp", "zebra_shade", "linear_to_srgb",
           "entry_for", "entries", "layout", "image", "panel_box"]
