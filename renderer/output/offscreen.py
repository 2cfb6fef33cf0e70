"""Offscreen rendering to numpy images, tiled above the driver's framebuffer limits.

``render(scene, width, height, samples, pipeline, backend)`` draws a scene
into an offscreen multisampled framebuffer, resolves it to RGBA8 and returns
a ``uint8`` array of shape ``(H, W, 4)`` (top row first). Images larger than
the tile size (at most the driver's maximum renderbuffer) are drawn tile by
tile with a projection cropped to each tile and stitched: the result is the
same image, pixel for pixel up to float rounding, as an untiled render.

Writing images is :mod:`~curvepatch.renderer.output.images`; turntables are
:mod:`~curvepatch.renderer.output.animation`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from curvepatch.renderer.output.display import Image
from curvepatch.renderer.output.images import unpremultiply
from curvepatch.renderer.scene.camera import require_camera
from curvepatch.renderer.scene.scene import (MAX_IMAGE_SIDE, PIPELINES, SceneError, image_side, require_scene,
                                             sample_count)

#: Largest tile side drawn at once (bounds the multisampled framebuffer's memory).
DEFAULT_TILE = 2048

_CONTEXTS: dict[str, Any] = {}


def make_current(ctx) -> None:
    from curvepatch.renderer.gpu.context import make_current as _make_current

    _make_current(ctx)


def get_context(backend: str | None = None):
    """A GL 4.3 context for ``backend`` (``None``/``"auto"``: the first that works), cached per process."""
    from curvepatch.renderer.gpu.context import create_context

    key = backend or "auto"
    ctx = _CONTEXTS.get(key)
    if ctx is None:
        ctx = create_context(key)
        _CONTEXTS[key] = ctx
    return ctx


@dataclass(frozen=True)
class RenderInfo:
    """What a render did: size, samples actually used, pipeline, tiles, time, and what was drawn
    (:class:`~renderer.pipelines.counters.DrawStats` of one tile; every tile draws the whole scene)."""

    width: int
    height: int
    samples: int
    samples_requested: int
    pipeline: str
    renderer: str
    tiles: int
    seconds: float
    stats: Any


def _resolve_options(scene, width, height, samples, pipeline) -> tuple[int, int, int, str]:
    settings = require_scene(scene).settings
    width = image_side(settings.width if width is None else width, "width")
    height = image_side(settings.height if height is None else height, "height")
    samples = sample_count(settings.samples if samples is None else samples, "samples")
    pipeline = settings.pipeline if pipeline is None else pipeline
    if pipeline not in PIPELINES:
        raise SceneError(f"pipeline: expected one of {', '.join(PIPELINES)}, got {pipeline!r}")
    return width, height, samples, pipeline


#: Pixels of an image returned whole (1 GiB as RGBA8); larger renders go to a file band by band (:func:`render_png`).
MAX_IN_MEMORY_PIXELS = 1 << 28


class RenderTarget:
    """What :class:`~renderer.pipelines.SceneRenderer` draws into: an RGBA8 colour + depth framebuffer
    :attr:`fbo` of ``size`` pixels with ``samples`` MSAA samples, and (when ``samples > 1``) its
    single-sample resolve framebuffer :attr:`resolve_fbo`. The offscreen renderer draws its tiles into
    one; the viewer draws each frame into one and copies :meth:`resolved` to the window.
    """

    def __init__(self, ctx, size: tuple[int, int], samples: int):
        self.ctx = ctx
        self.size = size
        self.samples = samples
        self.color = ctx.renderbuffer(size, 4, samples=samples if samples > 1 else 0)
        self.depth = ctx.depth_renderbuffer(size, samples=samples if samples > 1 else 0)
        self.fbo = ctx.framebuffer(color_attachments=[self.color], depth_attachment=self.depth)
        if samples > 1:
            self.resolve_color = ctx.renderbuffer(size, 4)
            self.resolve_fbo = ctx.framebuffer(color_attachments=[self.resolve_color])
        else:
            self.resolve_color = self.resolve_fbo = None

    def resolved(self):
        """The single-sample framebuffer holding the drawn pixels (the MSAA samples resolved into it)."""
        if self.resolve_fbo is None:
            return self.fbo
        self.ctx.copy_framebuffer(self.resolve_fbo, self.fbo)
        return self.resolve_fbo

    def read(self, size: tuple[int, int]) -> np.ndarray:
        """The first ``size`` pixels as ``(h, w, 4)`` uint8, bottom row first (GL order)."""
        data = self.resolved().read(viewport=(0, 0, *size), components=4, alignment=1)
        return np.frombuffer(data, dtype=np.uint8).reshape(size[1], size[0], 4)

    def release(self) -> None:
        for item in (self.fbo, self.resolve_fbo, self.color, self.depth, self.resolve_color):
            if item is not None:
                item.release()


class OffscreenRenderer:
    """Renders one scene repeatedly (e.g. turntable frames) with its GPU resources kept.

    ``camera=None`` in :meth:`render` uses the scene's camera fitted to this
    image size. Use as a context manager or call :meth:`close`.
    """

    def __init__(self, scene, width=None, height=None, samples=None, pipeline=None, backend=None,
                 tile_size: int | None = None, ctx=None):
        from curvepatch.renderer.pipelines import SceneRenderer

        self.scene = scene
        self.width, self.height, self.samples_requested, self.pipeline = _resolve_options(
            scene, width, height, samples, pipeline)
        self.ctx = ctx if ctx is not None else get_context(backend)
        make_current(self.ctx)
        max_samples = max(1, int(self.ctx.max_samples))
        self.samples = min(self.samples_requested, max_samples)
        limit = int(self.ctx.info.get("GL_MAX_RENDERBUFFER_SIZE", DEFAULT_TILE))
        tile = min(DEFAULT_TILE, limit) if tile_size is None else int(tile_size)
        if tile < 1:
            raise SceneError(f"tile_size: must be at least 1 pixel, got {tile}")
        self.tile = (min(tile, self.width), min(tile, self.height))
        self.renderer = SceneRenderer(self.ctx, scene, self.pipeline)
        self.target = RenderTarget(self.ctx, self.tile, self.samples)
        self.last_stats = None

    @property
    def tiles(self) -> list[tuple[int, int, int, int]]:
        """Tile rectangles ``(x0, y0, w, h)`` in GL pixel coordinates (origin bottom-left)."""
        tw, th = self.tile
        return [(x, y, min(tw, self.width - x), min(th, self.height - y))
                for y in range(0, self.height, th) for x in range(0, self.width, tw)]

    def camera(self):
        return self.scene.resolve_camera(self.width, self.height)

    def bands(self, camera=None, progress=None):
        """The image as bands of rows, top band first: one uint8 ``(h, W, 4)`` array per row of tiles,
        straight alpha when the background is transparent. Each band is drawn when it is asked for, so a
        consumer that writes bands as they come (:func:`~renderer.output.images.save_png_bands`) never
        holds the whole image. ``progress`` (a :class:`~renderer.output.progress.ProgressBar`) counts the
        tiles of a tiled render."""
        camera = require_camera(camera) if camera is not None else self.camera()
        tw, th = self.tile
        count, done = len(self.tiles), 0
        for y0 in reversed(range(0, self.height, th)):
            h = min(th, self.height - y0)
            band = np.empty((h, self.width, 4), dtype=np.uint8)
            make_current(self.ctx)
            for x0 in range(0, self.width, tw):
                w = min(tw, self.width - x0)
                self.last_stats = self.renderer.draw(camera, self.target.fbo, self.tile, (self.width, self.height),
                                                     (x0, y0))
                band[:, x0:x0 + w] = self.target.read((w, h))[::-1]
                done += 1
                if progress is not None and count > 1:
                    progress.update(done, count)
            yield unpremultiply(band) if self.scene.background.transparent else band

    def render(self, camera=None, progress=None) -> Image:
        """One image ``(H, W, 4)`` uint8, top row first (an :class:`~renderer.output.display.Image`: a numpy
        array that displays in Jupyter); straight alpha when the background is transparent. ``progress``:
        as in :meth:`bands`. Refused above :data:`MAX_IN_MEMORY_PIXELS`, before anything is drawn."""
        if self.width * self.height > MAX_IN_MEMORY_PIXELS:
            raise SceneError(
                f"width x height: {self.width} x {self.height} = {self.width * self.height:,} px exceeds the "
                f"{MAX_IN_MEMORY_PIXELS:,} px ({4 * MAX_IN_MEMORY_PIXELS >> 30} GiB RGBA) of an image returned "
                "in memory; render it to a file instead (render_png, or curvepatch render -o), which streams "
                "it band by band"
            )
        image = np.empty((self.height, self.width, 4), dtype=np.uint8)
        row = 0
        for band in self.bands(camera, progress):
            image[row:row + band.shape[0]] = band
            row += band.shape[0]
        return Image.of(image)

    def info(self, seconds: float) -> RenderInfo:
        return RenderInfo(self.width, self.height, self.samples, self.samples_requested, self.pipeline,
                          str(self.ctx.info.get("GL_RENDERER", "?")), len(self.tiles), seconds, self.last_stats)

    def close(self) -> None:
        make_current(self.ctx)
        self.renderer.release()
        self.target.release()

    def __enter__(self) -> "OffscreenRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def render_with_info(scene, width=None, height=None, samples=None, pipeline=None, backend=None, camera=None,
                     tile_size: int | None = None, ctx=None, progress=None) -> tuple[np.ndarray, RenderInfo]:
    """:func:`render` plus a :class:`RenderInfo` describing what was done; ``progress`` (a
    :class:`~renderer.output.progress.ProgressBar`) counts the tiles of a tiled render."""
    start = time.perf_counter()
    with OffscreenRenderer(scene, width, height, samples, pipeline, backend, tile_size, ctx) as offscreen:
        image = offscreen.render(camera, progress)
        info = offscreen.info(time.perf_counter() - start)
    return image, info


def render_png(scene, path, width=None, height=None, samples=None, pipeline=None, backend=None, camera=None,
               tile_size: int | None = None, ctx=None, progress=None) -> RenderInfo:
    """Render ``scene`` straight into the PNG file ``path`` (atomically), band by band of tiles, so the
    image is never held whole (a 32768 x 32768 render needs one band of tiles in memory, not 4 GiB);
    the :class:`RenderInfo` counts the encoding in its seconds. Arguments as in :func:`render`."""
    from curvepatch.renderer.output.images import save_png_bands

    start = time.perf_counter()
    with OffscreenRenderer(scene, width, height, samples, pipeline, backend, tile_size, ctx) as offscreen:
        save_png_bands(offscreen.bands(camera, progress), offscreen.width, offscreen.height, path)
        return offscreen.info(time.perf_counter() - start)


def render(scene, width=None, height=None, samples=None, pipeline=None, backend=None, camera=None,
           tile_size: int | None = None, ctx=None) -> Image:
    """Render ``scene`` to a ``uint8`` array ``(H, W, 4)`` (RGBA, top row first): an
    :class:`~renderer.output.display.Image`, the ndarray subclass that Jupyter displays inline.

    ``width``/``height``/``samples``/``pipeline`` default to the scene's
    settings; ``samples`` is 1, 2, 4 or 8 MSAA samples (clamped to the
    driver's maximum: llvmpipe has 4); ``pipeline`` is ``"tessellation"``,
    ``"compute"`` or ``"cpu"``; ``backend`` picks the GL context
    (``"egl"``, ``"osmesa"``, ``"window"``, default auto). ``camera``
    overrides the scene's (a :class:`renderer.scene.camera.Camera`). ``tile_size``
    forces smaller tiles (tiling is automatic above the driver's limits);
    ``ctx`` renders in an existing moderngl context instead of ``backend``'s.
    """
    return render_with_info(scene, width, height, samples, pipeline, backend, camera, tile_size, ctx)[0]


__all__ = ["render", "render_with_info", "render_png", "OffscreenRenderer", "RenderInfo", "RenderTarget", "MAX_IMAGE_SIDE",
           "MAX_IN_MEMORY_PIXELS",
           "get_context"]
