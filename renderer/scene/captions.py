"""Object captions: text rasterized on the CPU, placed under each labelled object's screen box. No GL.

A scene object's optional ``label`` (:class:`renderer.scene.styles.Label`) becomes
a :class:`Caption`: a coverage mask (Pillow's bundled scalable font,
anti-aliased, one byte per pixel) and its place in whole-image pixels.
Placement projects the object's sample points (:meth:`SceneObject.sample_points`,
the points that frame it) with the frame's camera, takes their screen
bounding box and centres the text under it, :data:`GAP_EM` of the text size
below the box. Positions are whole pixels of the full image, so a tiled
render places every caption exactly as an untiled one, and all pipelines
draw the same caption pixels. The renderer composites the masks last, over
everything (:meth:`renderer.pipelines.SceneRenderer.draw`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from curvepatch.renderer.scene.overlays import to_3d

#: Space between an object's screen box and its caption's top, in units of the text size.
GAP_EM = 0.45
#: Transparent margin around the rasterized text (pixels), so anti-aliased edges are never cut.
PAD = 2


@dataclass(frozen=True)
class Caption:
    """A caption ready to composite: ``mask`` ``(h, w)`` uint8 coverage, top row first, whose top-left pixel
    is at column ``x``, row ``y`` of the whole image (origin top-left), drawn in sRGB ``color``."""

    mask: np.ndarray
    x: int
    y: int
    color: tuple


@functools.lru_cache(maxsize=32)
def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


@functools.lru_cache(maxsize=512)
def rasterize(text: str, size: float) -> np.ndarray:
    """Coverage mask ``(h, w)`` uint8 of ``text`` at ``size`` pixels (lines centred), with :data:`PAD` pixels
    of margin; read-only (cached)."""
    from PIL import Image, ImageDraw

    font = _font(int(round(size)))
    measure = ImageDraw.Draw(Image.new("L", (1, 1)))
    box = measure.multiline_textbbox((0, 0), text, font=font, align="center")
    left, top, right, bottom = math.floor(box[0]), math.floor(box[1]), math.ceil(box[2]), math.ceil(box[3])
    image = Image.new("L", (right - left + 2 * PAD, bottom - top + 2 * PAD), 0)
    ImageDraw.Draw(image).multiline_text((PAD - left, PAD - top), text, fill=255, font=font, align="center")
    mask = np.asarray(image, dtype=np.uint8).copy()
    mask.setflags(write=False)
    return mask


def place(label, world_points: np.ndarray, camera, image_size: tuple[int, int], background) -> Caption | None:
    """The caption of ``label`` for an object whose sample points are ``world_points`` ``(N, 3)``, seen by
    ``camera`` in an image of ``image_size`` pixels; ``None`` when the object has no points in front of
    the camera (a box of points behind the eye has no screen position)."""
    width, height = image_size
    if world_points.size == 0:
        return None
    projected = camera.project(world_points, width, height)
    in_front = projected[:, 2] > camera.near * 0.5
    if not np.all(in_front):
        return None
    mask = rasterize(label.text, label.size)
    centre = 0.5 * (projected[:, 0].min() + projected[:, 0].max())
    bottom = projected[:, 1].max()
    x = int(math.floor(centre - mask.shape[1] / 2.0 + 0.5))
    y = int(math.floor(bottom + GAP_EM * label.size - PAD + 0.5))
    return Caption(mask, x, y, label.color_on(background))


def caption_points(obj, overlays) -> np.ndarray:
    """World points ``(N, 3)`` a caption goes under: the object's sample points and every line its
    :class:`~renderer.scene.overlays.Overlays` draw (combs, tangents, constructions), so the caption
    clears all of it."""
    lines = [obj.transform.apply(to_3d(line)) for group in (overlays.below, overlays.above) for line_set in group
             for line in line_set.polylines]
    return np.concatenate([obj.sample_points(), *lines])


def boxes_overlap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> bool:
    """Whether two pixel boxes ``(x, y, w, h)`` share a pixel."""
    return a[0] < b[0] + b[2] and b[0] < a[0] + a[2] and a[1] < b[1] + b[3] and b[1] < a[1] + a[3]
