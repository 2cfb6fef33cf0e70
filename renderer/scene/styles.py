"""Colours, the default palette, and the per-object styles, lights and backgrounds of a scene.

Colours are written in scene files as ``"#RRGGBB"`` / ``"#RRGGBBAA"`` / ``"#RGB"``,
as ``[r, g, b]`` or ``[r, g, b, a]`` floats in [0, 1], or as a palette name
(``"blue"``, ``"orange"``...). They are sRGB; the shaders convert to linear
light for shading and back to sRGB for output.

Every style is a frozen dataclass with ``from_json(value, path)`` (strict:
unknown keys are errors naming the JSON path) and defaults chosen to look good
without configuration. Scene files keep only the keys they set, so a saved
scene stays as small as the one that was loaded.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from curvepatch.renderer.scene import fields
from curvepatch.renderer.scene.fields import SceneError

Color = tuple[float, float, float, float]

#: The project palette (sRGB hex): saturated but not garish, distinct in
#: hue and lightness, readable on the light default background.
PALETTE: dict[str, str] = {
    "blue": "#2F6FDF",
    "orange": "#F08C2E",
    "teal": "#13A38B",
    "crimson": "#D9435A",
    "violet": "#7C5CD6",
    "gold": "#DDA91F",
    "sky": "#3FAEE3",
    "green": "#5AAA3C",
    "pink": "#DD5E9B",
    "slate": "#4A5568",
    "ink": "#1F2430",
    "porcelain": "#F2EEE6",
    "white": "#FFFFFF",
    "black": "#000000",
}

#: Order in which objects without an explicit colour take palette entries.
AUTO_COLORS = ("blue", "orange", "teal", "crimson", "violet", "gold", "sky", "green", "pink")

_HEX = re.compile(r"^#([0-9a-fA-F]{3}|[0-9a-fA-F]{6}|[0-9a-fA-F]{8})$")


def parse_color(value: Any, path: str) -> Color:
    """A colour in any accepted notation -> sRGB ``(r, g, b, a)`` floats in [0, 1]."""
    if isinstance(value, str):
        text = PALETTE.get(value, value)
        match = _HEX.match(text)
        if not match:
            names = ", ".join(PALETTE)
            raise SceneError(f"{path}: expected '#RRGGBB', '#RRGGBBAA', [r, g, b(, a)] or a palette name "
                             f"({names}), got {value!r}")
        digits = match.group(1)
        if len(digits) == 3:
            digits = "".join(c * 2 for c in digits)
        if len(digits) == 6:
            digits += "ff"
        return tuple(int(digits[i:i + 2], 16) / 255.0 for i in range(0, 8, 2))  # type: ignore[return-value]
    components = fields.numbers_list(value, path, what="colour components (0..1)")
    if components.size not in (3, 4):
        raise SceneError(f"{path}: expected 3 or 4 colour components, got {components.size}")
    if np.any(components < 0) or np.any(components > 1):
        raise SceneError(f"{path}: colour components must lie in [0, 1], got {components.tolist()}")
    if components.size == 3:
        components = np.append(components, 1.0)
    return tuple(float(c) for c in components)  # type: ignore[return-value]


def srgb_to_linear(c):
    """sRGB transfer function inverse (IEC 61966-2-1), elementwise."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def mix(a: Color, b: Color, t: float) -> Color:
    """Linear blend of two sRGB colours (for derived tints such as back faces)."""
    return tuple(float(x + (y - x) * t) for x, y in zip(a, b))  # type: ignore[return-value]


# -- readers -------------------------------------------------------------------------------
#
# A style is read as a base instance (its defaults, some of them derived from the object's colour)
# overridden by the keys the JSON object sets, each read by its field's reader at ``path.key``.

#: A field reader: ``reader(value, path)`` returns the clean value or raises a SceneError naming ``path``.
Reader = Callable[[Any, str], Any]


def _optional(data: Mapping, key: str, reader: Reader, path: str, default):
    return reader(data[key], fields.join(path, key)) if key in data else default


def _present(data: Mapping, path: str, readers: Mapping[str, Reader]) -> dict[str, Any]:
    """The fields ``data`` sets, each read by its reader at ``path.key``, in the order of ``readers``
    (so with several bad fields the first in that order is the one reported)."""
    return {key: reader(data[key], fields.join(path, key)) for key, reader in readers.items() if key in data}


def _overlay(value: Any, path: str, readers: Mapping[str, Reader], base):
    """An optional overlay style: ``false``/``null`` -> off (``None``), ``true`` -> ``base``, or an object
    whose keys (those of ``readers``) override ``base``'s fields."""
    if value is None or value is False:
        return None
    if value is True:
        return base
    data = fields.mapping(value, path, tuple(readers))
    return replace(base, **_present(data, path, readers))


def _number(minimum: float | None = None, maximum: float | None = None, positive: bool = False) -> Reader:
    return lambda value, path: fields.number(value, path, minimum=minimum, maximum=maximum, positive=positive)


def _integer(minimum: int, maximum: int) -> Reader:
    return lambda value, path: fields.integer(value, path, minimum=minimum, maximum=maximum)


def _choice(choices: tuple[str, ...]) -> Reader:
    return lambda value, path: fields.string(value, path, choices)


#: Stroke widths in pixels.
_width = _number(minimum=0.25, maximum=256.0)
#: Numbers in [0, 1]: opacities, fractions, curve parameters.
_fraction = _number(minimum=0.0, maximum=1.0)
#: Optional scale factors (``None`` when unset picks one from the object's size).
_scale = _number(positive=True)


@dataclass(frozen=True)
class LineStyle:
    """An overlay drawn as anti-aliased strokes: colour, width in pixels, opacity."""

    color: Color
    width: float = 1.5
    opacity: float = 1.0

    @classmethod
    def from_json(cls, value: Any, path: str, default: "LineStyle") -> "LineStyle | None":
        """``true`` -> ``default``, ``false``/``null`` -> off, or an object overriding its fields."""
        return _overlay(value, path, {"color": parse_color, "width": _width, "opacity": _fraction}, default)


@dataclass(frozen=True)
class PointStyle:
    """Control points drawn as round anti-aliased dots with a thin outline."""

    color: Color
    size: float = 7.0
    outline: Color = (1.0, 1.0, 1.0, 1.0)

    @classmethod
    def from_json(cls, value: Any, path: str, default: "PointStyle") -> "PointStyle | None":
        """``true`` -> ``default``, ``false``/``null`` -> off, or an object overriding its fields."""
        readers = {"color": parse_color, "size": _number(minimum=1.0, maximum=256.0), "outline": parse_color}
        return _overlay(value, path, readers, default)


@dataclass(frozen=True)
class ConstructionStyle:
    """De Casteljau construction at parameter ``t``: the intermediate polygons and the point P(t)."""

    t: float
    color: Color
    width: float = 1.25

    @classmethod
    def from_json(cls, value: Any, path: str, default_color: Color) -> "ConstructionStyle | None":
        """``false``/``null`` -> off, a number -> ``t``, or an object with ``t`` (required), ``color``, ``width``."""
        if value is None or value is False:
            return None
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return cls(t=_fraction(value, path), color=default_color)
        readers = {"t": _fraction, "color": parse_color, "width": _width}
        data = fields.mapping(value, path, tuple(readers), required=("t",))
        return cls(**{"color": default_color, **_present(data, path, readers)})


@dataclass(frozen=True)
class CombStyle:
    """Curvature comb: at ``count`` samples, a tooth along the normal of length ``scale * kappa``.

    ``scale`` is in scene units per unit curvature; ``None`` picks one so the
    longest tooth is 15 % of the object's size.
    """

    color: Color
    scale: float | None = None
    count: int = 160
    width: float = 1.0

    @classmethod
    def from_json(cls, value: Any, path: str, default_color: Color) -> "CombStyle | None":
        readers = {"color": parse_color, "scale": _scale, "count": _integer(2, 100000), "width": _width}
        return _overlay(value, path, readers, cls(color=default_color))


@dataclass(frozen=True)
class TangentStyle:
    """Tangent vectors ``C'(t)`` as arrows at ``count`` parameters spread over the domain.

    Arrow length is ``scale * |C'(t)|`` (scene units per unit speed); ``None``
    picks one so the median arrow is 12 % of the object's size.
    """

    color: Color
    count: int = 9
    scale: float | None = None
    width: float = 1.5

    @classmethod
    def from_json(cls, value: Any, path: str, default_color: Color) -> "TangentStyle | None":
        readers = {"color": parse_color, "count": _integer(1, 10000), "scale": _scale, "width": _width}
        return _overlay(value, path, readers, cls(color=default_color))


CURVE_SHADINGS = ("flat", "hair")


@dataclass(frozen=True)
class PickMarker:
    """A picked parameter of a curve object, drawn as a dot at ``C(t)`` and an arrow along ``C'(t)``.

    ``curve``: the index into the object's curves; ``t``: the parameter on
    it (clamped to its domain when an edit has changed the domain). The
    viewer sets it (its closest-point pick); it is display state, not a
    scene-file key.
    """

    curve: int
    t: float
    color: Color = (0.86, 0.08, 0.24, 1.0)


@dataclass(frozen=True)
class CurveStyle:
    """How a curve (or a family of strands) is drawn.

    ``width`` is the stroke width in pixels (anti-aliased, round joins and
    caps). ``shading="hair"`` lights 3D strands with the Kajiya-Kay model
    from their tangent; ``"flat"`` is the plain colour (2D figures).
    ``color_variation`` in [0, 1] jitters the lightness per strand.
    ``intersections`` marks where the (2D) curve crosses itself and every other
    curve object of the scene whose style also sets it (the group).
    """

    color: Color
    width: float = 3.0
    opacity: float = 1.0
    shading: str = "flat"
    color_variation: float = 0.0
    control_polygon: LineStyle | None = None
    control_points: PointStyle | None = None
    construction: ConstructionStyle | None = None
    curvature_comb: CombStyle | None = None
    tangents: TangentStyle | None = None
    intersections: PointStyle | None = None
    pick: PickMarker | None = None  # the viewer's pick (not in KEYS: display state, never read from a file)

    KEYS = ("color", "width", "opacity", "shading", "color_variation", "control_polygon", "control_points",
            "construction", "curvature_comb", "tangents", "intersections")

    @classmethod
    def from_json(cls, value: Any, path: str, auto_color: Color, shading: str = "flat", width: float = 3.0,
                  color_variation: float = 0.0) -> "CurveStyle":
        """``value`` (``null``: all defaults) over ``auto_color`` and the given defaults; the overlays'
        default colours derive from the curve's colour."""
        data = fields.mapping({} if value is None else value, path, cls.KEYS)
        color = _optional(data, "color", parse_color, path, auto_color)
        polygon = LineStyle(color=mix(color, parse_color("slate", path), 0.55), width=1.25, opacity=0.8)
        points = PointStyle(color=mix(color, parse_color("ink", path), 0.35))
        construction = parse_color("slate", path)
        comb = mix(color, (1, 1, 1, 1), 0.35)
        tangents = parse_color("crimson", path)
        crossings = PointStyle(color=parse_color("crimson", path), size=9.0)
        readers = {
            "width": _width,
            "opacity": _fraction,
            "shading": _choice(CURVE_SHADINGS),
            "color_variation": _fraction,
            "control_polygon": lambda v, p: LineStyle.from_json(v, p, polygon),
            "control_points": lambda v, p: PointStyle.from_json(v, p, points),
            "construction": lambda v, p: ConstructionStyle.from_json(v, p, construction),
            "curvature_comb": lambda v, p: CombStyle.from_json(v, p, comb),
            "tangents": lambda v, p: TangentStyle.from_json(v, p, tangents),
            "intersections": lambda v, p: PointStyle.from_json(v, p, crossings),
        }
        base = cls(color=color, width=width, shading=shading, color_variation=color_variation)
        return replace(base, **_present(data, path, readers))


SURFACE_SHADINGS = ("phong", "zebra", "curvature", "normals")
CURVATURE_KINDS = ("mean", "gaussian")


@dataclass(frozen=True)
class Material:
    """Blinn-Phong coefficients: ``ambient + diffuse * max(n.l, 0) + specular * max(n.h, 0)^shininess``."""

    ambient: float = 0.32
    diffuse: float = 0.78
    specular: float = 0.5
    shininess: float = 60.0

    @classmethod
    def from_json(cls, value: Any, path: str) -> "Material":
        """``value`` (``null``: the defaults) overriding the coefficients it names."""
        coefficient = _number(minimum=0.0, maximum=4.0)
        readers = {"ambient": coefficient, "diffuse": coefficient, "specular": coefficient,
                   "shininess": _number(minimum=1.0, maximum=4096.0)}
        data = fields.mapping({} if value is None else value, path, tuple(readers))
        return cls(**_present(data, path, readers))


@dataclass(frozen=True)
class IsolineStyle:
    """``u`` x ``v`` isoparametric lines per patch, drawn in the surface's fragment shader."""

    u: int = 8
    v: int = 8
    color: Color = (0.1, 0.12, 0.16, 0.55)
    width: float = 1.0

    @classmethod
    def from_json(cls, value: Any, path: str) -> "IsolineStyle | None":
        count = _integer(1, 256)
        return _overlay(value, path, {"u": count, "v": count, "color": parse_color, "width": _width}, cls())


@dataclass(frozen=True)
class SurfaceStyle:
    """How a surface (patch, patch set, B-spline/NURBS surface, model) is drawn.

    ``back_color`` (default: ``color``) paints the side the normals point
    away from; patch orientation varies between data sets (the Utah teapot's
    normals point inward), so only set it where the orientation is known.
    ``shading``: ``"phong"`` (two-sided Blinn-Phong), ``"zebra"`` (reflection
    stripes, the class-A surface check), ``"curvature"`` (mean or Gaussian
    curvature mapped to a diverging colour ramp), ``"normals"`` (normal as colour).
    ``wireframe`` draws the tessellation's triangle edges in the same pass
    (edge distance in the geometry shader); ``isolines`` draws u/v parameter
    lines; ``control_net`` the control net with its points.
    """

    color: Color
    back_color: Color
    opacity: float = 1.0
    shading: str = "phong"
    material: Material = field(default_factory=Material)
    wireframe: LineStyle | None = None
    isolines: IsolineStyle | None = None
    control_net: LineStyle | None = None
    control_points: PointStyle | None = None
    zebra_stripes: int = 10
    curvature_kind: str = "mean"
    curvature_scale: float | None = None

    KEYS = ("color", "back_color", "opacity", "shading", "material", "wireframe", "isolines", "control_net",
            "control_points", "zebra_stripes", "curvature_kind", "curvature_scale")

    @classmethod
    def from_json(cls, value: Any, path: str, auto_color: Color) -> "SurfaceStyle":
        """``value`` (``null``: all defaults) over ``auto_color``; the overlays' default colours derive from
        the surface's colour."""
        data = fields.mapping({} if value is None else value, path, cls.KEYS)
        color = _optional(data, "color", parse_color, path, auto_color)
        wireframe = LineStyle(color=mix(color, parse_color("ink", path), 0.7), width=1.0, opacity=0.6)
        net = LineStyle(color=parse_color("slate", path), width=1.25, opacity=0.85)
        points = PointStyle(color=parse_color("crimson", path), size=6.0)
        readers = {
            "back_color": parse_color,
            "opacity": _fraction,
            "shading": _choice(SURFACE_SHADINGS),
            "material": Material.from_json,
            "wireframe": lambda v, p: LineStyle.from_json(v, p, wireframe),
            "isolines": IsolineStyle.from_json,
            "control_net": lambda v, p: LineStyle.from_json(v, p, net),
            "control_points": lambda v, p: PointStyle.from_json(v, p, points),
            "zebra_stripes": _integer(1, 200),
            "curvature_kind": _choice(CURVATURE_KINDS),
            "curvature_scale": _scale,
        }
        return replace(cls(color=color, back_color=color), **_present(data, path, readers))


# -- lights and background ------------------------------------------------------------------

LIGHT_SPACES = ("view", "world")


@dataclass(frozen=True)
class DirectionalLight:
    """Light travelling *from* ``direction`` toward the scene (the vector points at the light).

    ``space="view"`` (default) fixes the light to the camera, so a turntable
    keeps the subject lit the same way; ``"world"`` fixes it to the scene.
    """

    direction: tuple[float, float, float]
    color: Color = (1.0, 1.0, 1.0, 1.0)
    intensity: float = 1.0
    space: str = "view"

    @classmethod
    def from_json(cls, value: Any, path: str) -> "DirectionalLight":
        data = fields.mapping(value, path, ("direction", "color", "intensity", "space"), required=("direction",))
        direction = fields.point(data["direction"], fields.join(path, "direction"), (3,))
        norm = float(np.linalg.norm(direction))
        if norm == 0:
            raise SceneError(f"{fields.join(path, 'direction')}: must be a non-zero vector")
        readers = {"color": parse_color, "intensity": _number(minimum=0.0, maximum=16.0), "space": _choice(LIGHT_SPACES)}
        return cls(direction=tuple(float(c) for c in direction / norm),  # type: ignore[arg-type]
                   **_present(data, path, readers))


def _normalized(v) -> tuple[float, float, float]:
    v = np.asarray(v, dtype=np.float64)
    return tuple(float(c) for c in v / np.linalg.norm(v))  # type: ignore[return-value]


#: A studio three-light rig in view space: warm key upper left, cool fill
#: right, rim from behind (so silhouettes separate from the background).
DEFAULT_LIGHTS: tuple[DirectionalLight, ...] = (
    DirectionalLight(_normalized((-0.45, 0.65, 0.62)), (1.0, 0.97, 0.92, 1.0), 0.95),
    DirectionalLight(_normalized((0.75, 0.15, 0.45)), (0.80, 0.87, 1.0, 1.0), 0.35),
    DirectionalLight(_normalized((0.15, 0.55, -0.85)), (1.0, 1.0, 1.0, 1.0), 0.45),
)

MAX_LIGHTS = 3


def parse_lights(value: Any, path: str) -> tuple[DirectionalLight, ...]:
    """``lights``: a list of 1 to 3 directional lights."""
    if not isinstance(value, (list, tuple)):
        raise SceneError(f"{path}: expected a list of 1 to {MAX_LIGHTS} lights, got {fields._kind(value)}")
    if not 1 <= len(value) <= MAX_LIGHTS:
        raise SceneError(f"{path}: expected 1 to {MAX_LIGHTS} directional lights, got {len(value)}")
    return tuple(DirectionalLight.from_json(item, fields.join(path, i)) for i, item in enumerate(value))


#: Caption text sizes accepted (pixels: the font's em size).
LABEL_SIZE_RANGE = (6.0, 96.0)
#: Longest caption accepted (characters).
MAX_LABEL_LENGTH = 200


@dataclass(frozen=True)
class Label:
    """An object's caption: ``text`` centred under the object's screen box, ``size`` pixels high.

    ``color=None`` picks dark text over a light background and light text
    over a dark one (:meth:`color_on`). The text may have several lines
    (``"\\n"``), each centred.
    """

    text: str
    color: Color | None = None
    size: float = 14.0

    @classmethod
    def from_json(cls, value: Any, path: str) -> "Label":
        """``"cubic Bezier"`` or ``{"text": "cubic Bezier", "color": "slate", "size": 16}``."""
        if isinstance(value, str):
            return cls(text=cls._text(value, path))
        if not isinstance(value, Mapping):
            raise SceneError(f'{path}: expected the caption\'s text or {{"text", "color", "size"}}, got {fields._kind(value)}')
        readers = {"text": cls._text, "color": parse_color, "size": _number(*LABEL_SIZE_RANGE)}
        data = fields.mapping(value, path, tuple(readers), required=("text",))
        return cls(**_present(data, path, readers))

    @staticmethod
    def _text(value: Any, path: str) -> str:
        text = fields.string(value, path)
        if not text.strip():
            raise SceneError(f"{path}: expected the caption's text, got an empty string")
        if len(text) > MAX_LABEL_LENGTH:
            raise SceneError(f"{path}: a caption has at most {MAX_LABEL_LENGTH} characters, got {len(text)}")
        return text

    def color_on(self, background: "Background") -> Color:
        """The text colour: the label's own, else ink on light (or transparent) backgrounds, paper on dark ones
        (relative luminance of the background's bottom colour below 0.35)."""
        if self.color is not None:
            return self.color
        r, g, b = srgb_to_linear(background.bottom[:3])
        dark = not background.transparent and 0.2126 * r + 0.7152 * g + 0.0722 * b < 0.35
        return parse_color("#EEF0F3" if dark else "#3A4150", "label.color")


BACKGROUND_TYPES = ("gradient", "solid", "transparent")


@dataclass(frozen=True)
class Background:
    """Vertical gradient (``top`` to ``bottom``) with a faint radial vignette, a solid colour, or transparent."""

    type: str = "gradient"
    top: Color = (0.972, 0.976, 0.984, 1.0)
    bottom: Color = (0.855, 0.871, 0.898, 1.0)
    vignette: float = 0.12

    @property
    def transparent(self) -> bool:
        return self.type == "transparent"

    @classmethod
    def from_json(cls, value: Any, path: str) -> "Background":
        if isinstance(value, str) and value == "transparent":
            return cls(type="transparent")
        if isinstance(value, str) or (isinstance(value, (list, tuple))):
            color = parse_color(value, path)
            return cls(type="solid", top=color, bottom=color, vignette=0.0)
        data = fields.mapping(value, path, ("type", "top", "bottom", "color", "vignette"))
        kind = _optional(data, "type", _choice(BACKGROUND_TYPES), path, "gradient")
        if kind == "solid":
            if "top" in data or "bottom" in data:
                raise SceneError(f"{path}: a solid background takes 'color', not 'top'/'bottom'")
            color = _optional(data, "color", parse_color, path, cls.top)
            return cls(type="solid", top=color, bottom=color,
                       vignette=_optional(data, "vignette", _fraction, path, 0.0))
        if "color" in data:
            raise SceneError(f"{fields.join(path, 'color')}: only a solid background takes 'color'; "
                             "a gradient takes 'top' and 'bottom'")
        if kind == "transparent":
            return cls(type="transparent")
        return cls(**_present(data, path, {"top": parse_color, "bottom": parse_color, "vignette": _fraction}))


#: The 2D default: near-white paper with the faintest gradient, no vignette.
PAPER = Background(type="gradient", top=(0.995, 0.995, 0.997, 1.0), bottom=(0.955, 0.962, 0.972, 1.0),
                   vignette=0.0)

