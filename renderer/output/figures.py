"""The lecture's curve figures as PNGs, drawn with pillow from the CPU reference (``curvepatch curves``).

One PNG per figure plus ``index.html`` (the figures with their captions) and
``index.json`` (file, title and each panel's world-to-pixel map
``px = offset_x + scale * x``, ``py = offset_y - scale * y``, in output
pixels where pixel ``(i, j)`` spans ``[i, i+1) x [j, j+1)``, so the figures
can be checked against the geometry). This is the
ground truth a GPU render can be compared with: every curve comes from
:mod:`geometry` (float64), flattened to a quarter of a pixel.

Drawing: shapes are drawn at :data:`SUPERSAMPLE` times the output size and
box-filtered down, which anti-aliases lines, dots and text alike.
Files are written atomically (temporary file + rename); the output folder is
created if missing and checked to be writable before anything is drawn.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Output size of every figure, pixels.
FIGURE_SIZE = (960, 640)
#: Drawing resolution factor before the box-filter downsample.
SUPERSAMPLE = 4
#: Flattening tolerance, in output pixels.
FLATTEN_PIXELS = 0.25

_MARGIN = 36
_TITLE_BAND = 96
_PANEL_TITLE_BAND = 30
_PANEL_PADDING = 26
_CONTROL = "#9AA5B4"  # control polygons: a neutral grey-blue
_PALE = "#C9DBF6"  # the true curve under a polyline


class GalleryError(Exception):
    """The gallery cannot be written (bad output folder); the message says why."""


# -- figure description (world coordinates) -----------------------------------------------------
@dataclass
class Stroke:
    """An open polyline ``(m, 2)``; ``width`` in output pixels."""

    points: np.ndarray
    color: str
    width: float = 3.0


@dataclass
class Dots:
    """Filled discs at ``points (k, 2)``; ``radius`` in output pixels, white ring for contrast."""

    points: np.ndarray
    color: str
    radius: float = 4.0


@dataclass
class Arrow:
    """An arrow from ``start`` along ``vector`` (world units), head sized in pixels."""

    start: np.ndarray
    vector: np.ndarray
    color: str
    width: float = 2.5


@dataclass
class Label:
    """Text centred ``offset`` output pixels (right, up) from the world point ``at``."""

    at: np.ndarray
    text: str
    color: str = "ink"
    offset: tuple[float, float] = (0.0, 14.0)


@dataclass
class Panel:
    title: str = ""
    shapes: list = field(default_factory=list)
    legend: list[tuple[str, str]] = field(default_factory=list)  # (colour, text)


@dataclass
class Figure:
    name: str  # file stem
    title: str
    subtitle: str
    panels: list[Panel]


# -- the figures: cycloid, Hermite, Bezier and de Casteljau, rational weights, sampling ------------
def _flat(curve, world_per_pixel: float) -> np.ndarray:
    return curve.flatten(FLATTEN_PIXELS * world_per_pixel)


def _world_per_pixel(extent: float, pixels: float = 800.0) -> float:
    return extent / pixels


def _cycloid_figure() -> Figure:
    from curvepatch.geometry import ParametricCurve

    curve = ParametricCurve.preset("cycloid")
    t = np.pi / 6 * np.arange(1, 12)  # interior only: the cusps t = 0, 2 pi have zero tangent
    bases = curve.evaluate(t)
    tangents = curve.derivative(t)
    shapes = [Arrow(p, 0.5 * v, "crimson") for p, v in zip(bases, tangents)]
    shapes += [Dots(bases, "ink", 3.5), Stroke(_flat(curve, _world_per_pixel(2 * np.pi)), "blue", 3.0)]
    return Figure(
        "cycloid",
        "Cycloid with tangent vectors",
        "x(t) = t - sin t,  y(t) = 1 - cos t,  t in [0, 2 pi];  arrows: (x'(t), y'(t)) at t = k pi/6, half length",
        [Panel(shapes=shapes)],
    )


def _hermite_figure() -> Figure:
    from curvepatch.geometry import HermiteCurve

    p0, p1 = np.array([0.0, 0.0]), np.array([5.0, 1.0])
    m0, m1 = np.array([3.0, 9.0]), np.array([4.5, -4.5])
    curve = HermiteCurve(p0, p1, m0, m1)
    shapes = [
        Arrow(p0, m0 / 3, "orange"),
        Arrow(p1, m1 / 3, "orange"),
        Stroke(_flat(curve, _world_per_pixel(6.0)), "teal", 3.0),
        Dots(np.array([p0, p1]), "ink", 5.0),
        Label(p0, "p0", offset=(-18.0, -14.0)),
        Label(p1, "p1", offset=(-4.0, 20.0)),
        Label(p0 + m0 / 3, "m0 / 3", "orange", offset=(-34.0, 4.0)),
        Label(p1 + m1 / 3, "m1 / 3", "orange", offset=(-4.0, -24.0)),
    ]
    return Figure(
        "hermite",
        "Cubic Hermite curve",
        "x(t) = a0 + a1 t + a2 t^2 + a3 t^3,  x(0) = p0, x(1) = p1, x'(0) = m0, x'(1) = m1;"
        "  tangents at 1/3 length = the Bezier handles",
        [Panel(shapes=shapes)],
    )


_LEVEL_COLORS = ("teal", "orange", "violet", "gold", "sky", "green")


def _point_labels(points: np.ndarray, distance: float = 18.0) -> list[Label]:
    """``P0..Pn`` labels, each pushed ``distance`` pixels away from the points' centroid."""
    labels = []
    centre = points.mean(axis=0)
    for i, p in enumerate(points):
        away = p - centre
        size = float(np.hypot(*away))
        direction = away / size if size > 0 else np.array([0.0, 1.0])
        labels.append(Label(p, f"P{i}", "slate", offset=(distance * direction[0], distance * direction[1])))
    return labels


def _bezier_figure(name: str, label: str, control_points) -> Figure:
    from curvepatch.geometry import BezierCurve, de_casteljau_pyramid

    points = np.asarray(control_points, dtype=np.float64)
    curve = BezierCurve(points)
    levels = de_casteljau_pyramid(points, 0.5)
    extent = float(np.ptp(points, axis=0).max())
    shapes: list = [Stroke(points, _CONTROL, 2.0), Stroke(_flat(curve, _world_per_pixel(extent)), "blue", 3.5)]
    for k, level in enumerate(levels[1:-1]):
        color = _LEVEL_COLORS[k % len(_LEVEL_COLORS)]
        shapes += [Stroke(level, color, 1.75), Dots(level, color, 3.5)]
    shapes.append(Dots(points, "ink", 5.0))
    shapes += _point_labels(points)
    final = levels[-1][0]
    shapes += [Dots(final[None, :], "crimson", 6.5), Label(final, "P(0.5)", "crimson", offset=(34.0, -14.0))]
    return Figure(
        name,
        f"{label} Bezier curve (degree {curve.degree})",
        f"control polygon P0..P{curve.degree} and the de Casteljau construction at t = 0.5:"
        f"  P(0.5) = ({final[0]:.4g}, {final[1]:.4g})",
        [Panel(shapes=shapes)],
    )


def _rational_figure() -> Figure:
    from curvepatch.geometry import BezierCurve

    points = np.array([[0.0, 0.0], [2.0, 3.2], [4.0, 0.0]])
    shapes: list = [Stroke(points, _CONTROL, 2.0)]
    legend = []
    for w1, color in zip((2.0, 1.0, 0.5, 0.0, -0.5), ("crimson", "orange", "gold", "teal", "blue")):
        curve = BezierCurve(points, weights=[1.0, w1, 1.0])
        shapes.append(Stroke(_flat(curve, _world_per_pixel(7.0)), color, 3.0))
        legend.append((color, f"w1 = {w1:g}"))
    shapes.append(Dots(points, "ink", 5.0))
    shapes += _point_labels(points)
    return Figure(
        "rational-quadratic",
        "Rational quadratic Bezier curves",
        "w0 = w2 = 1: each basis function is scaled by w_i and renormalized;"
        "  not polynomial, so it can represent arcs",
        [Panel(shapes=shapes, legend=legend)],
    )


def _uniform_count_for(curve, error: float, limit: int = 4096) -> int:
    """Fewest uniform-in-t vertices whose polyline is within ``error`` of ``curve``."""
    from curvepatch.geometry import polyline_deviation

    for count in range(2, limit + 1):
        t = np.linspace(0.0, 1.0, count)
        if polyline_deviation(curve, curve.evaluate(t), parameters=t) <= error:
            return count
    return limit


def _sampling_figure() -> Figure:
    from curvepatch.geometry import BezierCurve, polyline_deviation

    # A quintic wave: its bends are sharper than its flanks, so equal steps in t waste vertices.
    curve = BezierCurve([[0.0, 0.0], [1.0, 4.0], [2.0, -4.0], [3.0, 4.0], [4.0, -4.0], [5.0, 0.0]])
    tolerance = 0.02
    adaptive_t = curve.flatten_parameters(tolerance)
    count = adaptive_t.size
    uniform_t = np.linspace(0.0, 1.0, count)
    truth = _flat(curve, _world_per_pixel(2.5))
    errors = {}
    panels = []
    for kind, t in (("uniform in t", uniform_t), (f"adaptive (tolerance {tolerance:g})", adaptive_t)):
        vertices = curve.evaluate(t)
        errors[kind] = polyline_deviation(curve, vertices, parameters=t)
        panels.append(
            Panel(
                title=f"{kind}: {count} vertices, max error {errors[kind]:.4f}",
                shapes=[Stroke(truth, _PALE, 8.0), Stroke(vertices, "ink", 1.75), Dots(vertices, "orange", 3.5)],
            )
        )
    matching = _uniform_count_for(curve, errors[f"adaptive (tolerance {tolerance:g})"])
    return Figure(
        "sampling",
        "Uniform vs adaptive sampling",
        f"one quintic Bezier curve, same vertex count; uniform sampling needs {matching} vertices"
        " for the adaptive polyline's error",
        panels,
    )


def build_figures() -> list[Figure]:
    """The gallery's figures, in index order (computed from :mod:`geometry`)."""
    return [
        _cycloid_figure(),
        _hermite_figure(),
        _bezier_figure("bezier-quadratic", "Quadratic", [[0.0, 0.0], [2.0, 3.5], [4.0, 0.5]]),
        _bezier_figure("bezier-cubic", "Cubic", [[0.0, 0.0], [0.8, 3.2], [3.4, 3.4], [4.2, 0.4]]),
        _bezier_figure(
            "bezier-quintic", "Quintic", [[0.0, 0.0], [0.4, 3.0], [1.8, 3.6], [2.6, -0.6], [3.8, 0.8], [4.2, 3.2]]
        ),
        _rational_figure(),
        _sampling_figure(),
    ]


# -- drawing ---------------------------------------------------------------------------------------------
def _rgb(color: str) -> tuple[int, int, int]:
    from curvepatch.renderer.scene.styles import PALETTE

    text = PALETTE.get(color, color).lstrip("#")
    return tuple(int(text[i : i + 2], 16) for i in (0, 2, 4))  # type: ignore[return-value]


def _font(pixels: float):
    """Pillow's bundled scalable font (Pillow >= 10.1) at ``pixels`` size."""
    from PIL import ImageFont

    return ImageFont.load_default(size=pixels)


def _shape_extent(shape) -> np.ndarray:
    if isinstance(shape, (Stroke, Dots)):
        return np.asarray(shape.points, dtype=np.float64).reshape(-1, 2)
    if isinstance(shape, Arrow):
        return np.array([shape.start, shape.start + shape.vector], dtype=np.float64)
    return np.asarray(shape.at, dtype=np.float64).reshape(1, 2)


@dataclass(frozen=True)
class _View:
    """World -> output pixels: ``(ox + s x, oy - s y)``."""

    scale: float
    offset_x: float
    offset_y: float

    def __call__(self, points) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return np.stack([self.offset_x + self.scale * p[:, 0], self.offset_y - self.scale * p[:, 1]], axis=1)


def _fit(panel: Panel, box: tuple[float, float, float, float]) -> _View:
    """The largest equal-aspect view putting every shape inside ``box = (x0, y0, x1, y1)``, centred."""
    world = np.concatenate([_shape_extent(shape) for shape in panel.shapes])
    lo, hi = world.min(axis=0), world.max(axis=0)
    x0, y0, x1, y1 = box
    span = np.maximum(hi - lo, 1e-12)
    scale = float(min((x1 - x0) / span[0], (y1 - y0) / span[1]))
    centre = 0.5 * (lo + hi)
    return _View(scale, 0.5 * (x0 + x1) - scale * centre[0], 0.5 * (y0 + y1) + scale * centre[1])


class _Canvas:
    """A supersampled pillow canvas addressed in output pixels."""

    def __init__(self, size: tuple[int, int], factor: int):
        from PIL import Image, ImageDraw

        self.size = size
        self.factor = factor
        self.image = Image.new("RGB", (size[0] * factor, size[1] * factor), (255, 255, 255))
        self.draw = ImageDraw.Draw(self.image)

    def _xy(self, points: np.ndarray) -> list[tuple[float, float]]:
        return [(float(x) * self.factor, float(y) * self.factor) for x, y in points]

    def polyline(self, points: np.ndarray, color: str, width: float) -> None:
        w = max(1, round(width * self.factor))
        xy = self._xy(points)
        if len(xy) >= 2:
            self.draw.line(xy, fill=_rgb(color), width=w, joint="curve")
        for end in (points[0], points[-1]):  # round caps
            self.disc(end, color, width / 2)

    def disc(self, centre, color: str, radius: float, ring: float = 0.0) -> None:
        x, y = float(centre[0]) * self.factor, float(centre[1]) * self.factor
        r = (radius + ring) * self.factor
        if ring:
            self.draw.ellipse((x - r, y - r, x + r, y + r), fill=(255, 255, 255))
            r = radius * self.factor
        self.draw.ellipse((x - r, y - r, x + r, y + r), fill=_rgb(color))

    def arrow(self, start: np.ndarray, tip: np.ndarray, color: str, width: float) -> None:
        direction = tip - start
        length = float(np.hypot(*direction))
        if length < 1e-9:
            return
        unit = direction / length
        head = min(5.0 * width + 4.0, 0.6 * length)
        base = tip - unit * head
        normal = np.array([-unit[1], unit[0]])
        self.polyline(np.array([start, base + unit * 0.5]), color, width)
        triangle = np.array([tip, base + normal * head * 0.45, base - normal * head * 0.45])
        self.draw.polygon(self._xy(triangle), fill=_rgb(color))

    def text(self, at, text: str, color: str, pixels: float, anchor: str = "mm", halo: float = 0.0) -> None:
        """Text at ``at`` (output pixels); ``halo`` pixels of white outline keep labels readable over lines."""
        font = _font(pixels * self.factor)
        self.draw.text((float(at[0]) * self.factor, float(at[1]) * self.factor), text, fill=_rgb(color),
                       font=font, anchor=anchor, stroke_width=round(halo * self.factor), stroke_fill=(255, 255, 255))

    def finish(self):
        from PIL import Image

        return self.image.resize(self.size, Image.Resampling.BOX)


def render_figure(figure: Figure, size: tuple[int, int] = FIGURE_SIZE, supersample: int = SUPERSAMPLE):
    """Draw ``figure`` -> ``(PIL image of `size`, [per-panel view dicts])`` (see the module doc)."""
    width, height = size
    canvas = _Canvas(size, supersample)
    canvas.text((_MARGIN, 40), figure.title, "ink", 28, anchor="ls")
    canvas.text((_MARGIN, 70), figure.subtitle, "slate", 15, anchor="ls")
    count = len(figure.panels)
    panel_width = (width - 2 * _MARGIN) / count
    views = []
    for k, panel in enumerate(figure.panels):
        x0 = _MARGIN + k * panel_width
        top = _TITLE_BAND + (_PANEL_TITLE_BAND if panel.title else 0)
        if panel.title:
            canvas.text((x0 + panel_width / 2, _TITLE_BAND + 12), panel.title, "ink", 17)
        box = (x0 + _PANEL_PADDING, top + _PANEL_PADDING, x0 + panel_width - _PANEL_PADDING, height - _MARGIN)
        view = _fit(panel, box)
        views.append({"title": panel.title, "scale": view.scale, "offset": [view.offset_x, view.offset_y]})
        for shape in panel.shapes:
            if isinstance(shape, Stroke):
                canvas.polyline(view(shape.points), shape.color, shape.width)
            elif isinstance(shape, Dots):
                for centre in view(shape.points):
                    canvas.disc(centre, shape.color, shape.radius, ring=1.5)
            elif isinstance(shape, Arrow):
                start, tip = view([shape.start, shape.start + shape.vector])
                canvas.arrow(start, tip, shape.color, shape.width)
            else:
                anchor = view(shape.at)[0] + np.array([shape.offset[0], -shape.offset[1]])
                canvas.text(anchor, shape.text, shape.color, 15, halo=2.5)
        for row, (color, text) in enumerate(panel.legend):
            y = top + 8 + 24 * row
            right = x0 + panel_width - _PANEL_PADDING
            canvas.polyline(np.array([[right - 150, y], [right - 118, y]]), color, 3.5)
            canvas.text((right - 106, y + 5), text, "ink", 15, anchor="ls")
    return canvas.finish(), views


# -- output -------------------------------------------------------------------------------------------------
def prepare_output(out) -> Path:
    """Create ``out`` if needed and prove it writable (a probe file), before anything is drawn."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise GalleryError(f"--out {path}: exists and is not a directory; choose a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise GalleryError(f"--out {path}: cannot create the folder ({exc.strerror or exc})") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".curvepatch-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise GalleryError(f"--out {path}: the folder is not writable ({exc.strerror or exc})") from None
    return path


def _index_html(entries: list[dict]) -> str:
    from html import escape

    items = "\n".join(
        f'<figure><img src="{escape(e["file"])}" width="{e["size"][0]}" height="{e["size"][1]}" '
        f'alt="{escape(e["title"])}"><figcaption><b>{escape(e["title"])}</b><br>{escape(e["subtitle"])}'
        "</figcaption></figure>"
        for e in entries
    )
    return (
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>curvepatch curves</title>\n"
        "<style>body{font-family:system-ui,sans-serif;margin:2em;color:#1F2430}"
        "figure{margin:0 0 2.5em}img{max-width:100%;height:auto;border:1px solid #E2E8F0}"
        "figcaption{margin-top:.4em;color:#4A5568}</style></head><body>\n"
        "<h1>curvepatch: the lecture's curve figures (CPU reference)</h1>\n"
        f"{items}\n</body></html>\n"
    )


def write_gallery(out, size: tuple[int, int] = FIGURE_SIZE, log=None) -> list[Path]:
    """Render every figure into ``out``; returns the written paths (PNGs, then the two indexes)."""
    from curvepatch.geometry.files import write_atomic

    folder = prepare_output(out)
    written: list[Path] = []
    entries: list[dict] = []
    for figure in build_figures():
        image, views = render_figure(figure, size)
        buffer = io.BytesIO()
        image.save(buffer, format="PNG")
        target = folder / f"{figure.name}.png"
        write_atomic(target, buffer.getvalue())
        written.append(target)
        entries.append({"file": target.name, "title": figure.title, "subtitle": figure.subtitle,
                        "size": list(image.size), "panels": views})
        if log is not None:
            log(f"wrote {target} ({image.size[0]}x{image.size[1]})")
    for name, data in (("index.html", _index_html(entries)), ("index.json", json.dumps(entries, indent=2) + "\n")):
        target = folder / name
        write_atomic(target, data.encode("utf-8"))
        written.append(target)
        if log is not None:
            log(f"wrote {target}")
    return written
