"""Offscreen rendering to numpy images, PNG/GIF/APNG output, tiling and turntables.

``render(scene, width, height, samples, pipeline, backend)`` draws a scene
into an offscreen multisampled framebuffer, resolves it to RGBA8 and returns
a ``uint8`` array of shape ``(H, W, 4)`` (top row first). Images larger than
the tile size (at most the driver's maximum renderbuffer) are drawn tile by
tile with a projection cropped to each tile and stitched: the result is the
same image, pixel for pixel up to float rounding, as an untiled render.

``save_png(image, path)`` writes atomically (a temporary file in the target
directory, then ``os.replace``), so a crash never leaves a partial PNG.
"""

from __future__ import annotations

import io
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from curvepatch.geometry.files import write_atomic

from curvepatch.renderer.scene.scene import MAX_IMAGE_SIDE, PIPELINES, SceneError, image_side, sample_count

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
    (:class:`~renderer.pipelines.base.DrawStats` of one tile; every tile draws the whole scene)."""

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
    settings = scene.settings
    width = image_side(settings.width if width is None else width, "width")
    height = image_side(settings.height if height is None else height, "height")
    samples = sample_count(settings.samples if samples is None else samples, "samples")
    pipeline = settings.pipeline if pipeline is None else pipeline
    if pipeline not in PIPELINES:
        raise SceneError(f"pipeline: expected one of {', '.join(PIPELINES)}, got {pipeline!r}")
    return width, height, samples, pipeline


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


def unpremultiply(image: np.ndarray) -> np.ndarray:
    """Premultiplied RGBA8 -> straight alpha (what PNG stores): ``rgb = rgb / a``."""
    alpha = image[..., 3:4].astype(np.float64)
    rgb = image[..., :3].astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        straight = np.where(alpha > 0, np.round(rgb * 255.0 / alpha), 0.0)
    out = image.copy()
    out[..., :3] = np.clip(straight, 0, 255).astype(np.uint8)
    return out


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

    def render(self, camera=None) -> np.ndarray:
        """One image ``(H, W, 4)`` uint8, top row first; straight alpha when the background is transparent."""
        camera = camera if camera is not None else self.camera()
        image = np.empty((self.height, self.width, 4), dtype=np.uint8)
        make_current(self.ctx)
        for x0, y0, w, h in self.tiles:
            self.last_stats = self.renderer.draw(camera, self.target.fbo, self.tile, (self.width, self.height),
                                                 (x0, y0))
            pixels = self.target.read((w, h))
            rows = slice(self.height - y0 - h, self.height - y0)
            image[rows, x0:x0 + w] = pixels[::-1]
        if self.scene.background.transparent:
            image = unpremultiply(image)
        return image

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
                     tile_size: int | None = None, ctx=None) -> tuple[np.ndarray, RenderInfo]:
    """:func:`render` plus a :class:`RenderInfo` describing what was done."""
    start = time.perf_counter()
    with OffscreenRenderer(scene, width, height, samples, pipeline, backend, tile_size, ctx) as offscreen:
        image = offscreen.render(camera)
        info = offscreen.info(time.perf_counter() - start)
    return image, info


def render(scene, width=None, height=None, samples=None, pipeline=None, backend=None, camera=None,
           tile_size: int | None = None, ctx=None) -> np.ndarray:
    """Render ``scene`` to a ``uint8`` array ``(H, W, 4)`` (RGBA, top row first).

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


# -- files ---------------------------------------------------------------------------------------------

def check_output_path(path: str | os.PathLike, directory: bool = False) -> Path:
    """Refuse, before any rendering, an output whose directory is missing or not writable."""
    path = Path(path)
    folder = path if directory else (path.parent if str(path.parent) else Path("."))
    if directory and path.exists() and not path.is_dir():
        raise SceneError(f"{path}: exists and is not a directory")
    if not folder.exists():
        raise SceneError(f"{path}: directory {str(folder)!r} does not exist; create it first")
    if not folder.is_dir():
        raise SceneError(f"{path}: {str(folder)!r} is not a directory")
    # Probe by creating a file: permission bits alone do not tell (root, read-only or virtual filesystems).
    try:
        fd, probe = tempfile.mkstemp(prefix=".curvepatch-write-test.", dir=folder)
    except OSError as exc:
        raise SceneError(f"{path}: directory {str(folder)!r} is not writable ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    if not directory and path.is_dir():
        raise SceneError(f"{path}: is a directory; give a file name such as {path / 'render.png'}")
    return path


def _as_image(image: Any) -> np.ndarray:
    array = np.asarray(image)
    if array.dtype != np.uint8 or array.ndim != 3 or array.shape[2] not in (3, 4) or 0 in array.shape:
        raise ValueError(f"image: expected a uint8 array of shape (H, W, 3 or 4), got {array.dtype} "
                         f"{array.shape}")
    return array


def _pil(image: np.ndarray):
    from PIL import Image

    array = _as_image(image)
    return Image.fromarray(np.ascontiguousarray(array), "RGBA" if array.shape[2] == 4 else "RGB")


def encode_png(image) -> bytes:
    buffer = io.BytesIO()
    _pil(image).save(buffer, format="PNG", optimize=False, compress_level=6)
    return buffer.getvalue()


def save_png(image, path: str | os.PathLike) -> Path:
    """Write ``image`` (uint8 ``(H, W, 3|4)``) as a PNG at ``path``, atomically."""
    path = check_output_path(path)
    write_atomic(path, encode_png(image))
    return path


ANIMATION_FORMATS = (".png", ".gif", ".apng")


def save_animation(frames: list[np.ndarray], path: str | os.PathLike, fps: float = 24.0) -> list[Path]:
    """Write turntable frames: ``.gif`` / ``.apng`` animations, ``DIR/`` numbered PNGs, or
    ``.png`` (an animated PNG, which viewers without APNG support show as the first frame).

    Returns the paths written (one file, or one per frame for a directory).
    """
    path = Path(path)
    if str(path).endswith(os.sep) or path.is_dir():
        check_output_path(path, directory=True)
        digits = max(4, len(str(len(frames) - 1)))
        written = []
        for i, frame in enumerate(frames):
            target = path / f"frame_{i:0{digits}d}.png"
            write_atomic(target, encode_png(frame))
            written.append(target)
        return written
    check_output_path(path)
    suffix = path.suffix.lower()
    if suffix not in ANIMATION_FORMATS:
        raise SceneError(f"{path}: turntable output must end in .png, .gif or .apng, or be a directory ending "
                         "in '/'")
    images = [_pil(f) for f in frames]
    buffer = io.BytesIO()
    duration = int(round(1000.0 / fps))
    if suffix == ".gif":
        converted = [im.convert("RGB").quantize(colors=255, method=2, dither=0) for im in images]
        converted[0].save(buffer, format="GIF", save_all=True, append_images=converted[1:], duration=duration,
                          loop=0, disposal=2)
    else:
        images[0].save(buffer, format="PNG", save_all=True, append_images=images[1:], duration=duration, loop=0)
    write_atomic(path, buffer.getvalue())
    return [path]


# -- turntables -----------------------------------------------------------------------------------------

def turntable_cameras(camera, frames: int, axis=(0.0, 1.0, 0.0), keys: int = 4) -> list:
    """``frames`` camera poses orbiting ``camera.target`` once about the world ``axis`` (the scene's up).

    Key orientations every ``360 / keys`` degrees (each under 180 degrees
    apart, so the shortest-arc slerp turns the right way) are blended by
    quaternion slerp, the seed's "representing and blending poses"; the eye
    follows the blended orientation at the focus distance.
    """
    from curvepatch.geometry import Quaternion, slerp

    if frames < 1:
        raise SceneError(f"turntable: need at least 1 frame, got {frames}")
    axis = np.asarray(axis, dtype=np.float64)
    start = Quaternion.from_matrix(camera.orientation)
    key_poses = [Quaternion.from_axis_angle(axis, 2.0 * math.pi * k / keys) * start for k in range(keys + 1)]
    target = camera.target
    cameras = []
    for i in range(frames):
        position = keys * i / frames
        k = min(int(position), keys - 1)
        q = slerp(key_poses[k], key_poses[k + 1], float(position - k))
        rotation = np.asarray(q.normalized().to_matrix(), dtype=np.float64)
        eye = target + rotation[:, 2] * camera.focus_distance
        cameras.append(replace(camera, eye=eye, orientation=rotation))
    return cameras


class ProgressBar:
    """A one-line terminal progress bar on stderr (plain lines when stderr is not a terminal)."""

    def __init__(self, total: int, label: str = "frames", stream=None, width: int = 30):
        self.total = max(total, 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.start = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def update(self, done: int) -> None:
        fraction = done / self.total
        filled = int(round(self.width * fraction))
        elapsed = time.perf_counter() - self.start
        eta = elapsed / done * (self.total - done) if done else 0.0
        text = (f"[{'#' * filled}{'.' * (self.width - filled)}] {done}/{self.total} {self.label} "
                f"{elapsed:5.1f}s elapsed, {eta:5.1f}s left")
        if self.tty:
            self.stream.write("\r" + text + ("\n" if done >= self.total else ""))
        elif done >= self.total or done == 1 or done % max(1, self.total // 10) == 0:
            self.stream.write(text + "\n")
        self.stream.flush()


def render_turntable(scene, frames: int, width=None, height=None, samples=None, pipeline=None, backend=None,
                     progress: ProgressBar | None = None) -> tuple[list[np.ndarray], RenderInfo]:
    """Render ``frames`` turntable images of ``scene`` (see :func:`turntable_cameras`)."""
    start = time.perf_counter()
    with OffscreenRenderer(scene, width, height, samples, pipeline, backend) as offscreen:
        cameras = turntable_cameras(offscreen.camera(), frames, scene.camera.data.get("up", (0.0, 1.0, 0.0)))
        images = []
        for i, camera in enumerate(cameras):
            images.append(offscreen.render(camera))
            if progress is not None:
                progress.update(i + 1)
        info = offscreen.info(time.perf_counter() - start)
    return images, info


__all__ = ["render", "render_with_info", "save_png", "save_animation", "OffscreenRenderer", "RenderInfo",
           "RenderTarget", "turntable_cameras", "render_turntable", "check_output_path", "MAX_IMAGE_SIDE",
           "get_context"]
