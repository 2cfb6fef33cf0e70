"""Image files: output-path checks, straight alpha, PNG encoding and atomic PNG writing.

``save_png(image, path)`` writes atomically (a temporary file in the target
directory, then ``os.replace``), so a crash or a signal never leaves a
partial PNG. :func:`png_stream` encodes an image given band by band (the
offscreen renderer's rows of tiles), so an image far larger than memory is
written without ever being held whole.
"""

from __future__ import annotations

import os
import struct
import tempfile
import zlib
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from curvepatch.geometry.files import write_atomic, write_failure, write_target

from curvepatch.renderer.scene.scene import SceneError

#: Rows filtered and compressed at once by :func:`png_stream` (bounds its working memory per band).
_PNG_ROWS = 256


def check_output_name(path: str | os.PathLike) -> Path:
    """Refuse an output path the file system cannot name: a component over 255 bytes or a path over
    4096 bytes (Linux's NAME_MAX and PATH_MAX), before anything looks at the disk."""
    path = Path(path)
    shown = str(path) if len(str(path)) <= 80 else f"{str(path)[:77]}..."
    longest = max(path.parts, key=lambda part: len(os.fsencode(part)), default="")
    if len(os.fsencode(longest)) > 255:
        raise SceneError(f"{shown}: a file name of {len(os.fsencode(longest))} bytes, over the limit of 255; "
                         "use a shorter name")
    if len(os.fsencode(path)) > 4096:
        raise SceneError(f"{shown}: a path of {len(os.fsencode(path))} bytes, over the limit of 4096; "
                         "use a shorter path")
    return path


def check_output_path(path: str | os.PathLike, directory: bool = False) -> Path:
    """Refuse, before any rendering, an output whose directory is missing or not writable."""
    path = check_output_name(path)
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
        raise SceneError(f"{path}: directory {str(folder)!r} is not writable: {write_failure(exc)}") from None
    os.close(fd)
    os.unlink(probe)
    if not directory and path.is_dir():
        raise SceneError(f"{path}: is a directory; give a file name such as {path / 'render.png'}")
    return path


def unpremultiply(image: np.ndarray) -> np.ndarray:
    """Premultiplied RGBA8 -> straight alpha (what PNG stores): ``rgb = rgb / a``."""
    alpha = image[..., 3:4].astype(np.float64)
    rgb = image[..., :3].astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        straight = np.where(alpha > 0, np.round(rgb * 255.0 / alpha), 0.0)
    out = image.copy()
    out[..., :3] = np.clip(straight, 0, 255).astype(np.uint8)
    return out


def _as_image(image: Any) -> np.ndarray:
    array = np.asarray(image)
    if array.dtype != np.uint8 or array.ndim != 3 or array.shape[2] not in (3, 4) or 0 in array.shape:
        raise ValueError(f"image: expected a uint8 array of shape (H, W, 3 or 4), got {array.dtype} "
                         f"{array.shape}")
    return array


def pil_image(image):
    """``image`` (uint8 ``(H, W, 3|4)``, top row first) as a pillow image (RGB or RGBA)."""
    from PIL import Image

    array = _as_image(image)
    return Image.fromarray(np.ascontiguousarray(array), "RGBA" if array.shape[2] == 4 else "RGB")


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png_stream(bands: Iterable[Any], width: int, height: int, channels: int = 4, level: int = 6) -> Iterator[bytes]:
    """The bytes of a PNG file, piece by piece, for an 8-bit RGB (``channels=3``) or RGBA (4) image of
    ``width`` x ``height`` pixels given as ``bands``: uint8 arrays ``(h, width, channels)``, top band first,
    whose heights add up to ``height``. Rows use PNG's "Up" filter; ``level`` is the zlib level (0-9).
    Only one band (and a few hundred filtered rows) is in memory at a time.
    """
    colour_type = {3: 2, 4: 6}.get(channels)
    if colour_type is None:
        raise ValueError(f"channels: expected 3 (RGB) or 4 (RGBA), got {channels!r}")
    yield b"\x89PNG\r\n\x1a\n"
    yield _png_chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0))
    compressor = zlib.compressobj(level)
    previous = np.zeros(width * channels, dtype=np.uint8)
    rows = 0
    for band in bands:
        band = _as_image(band)
        if band.shape[1:] != (width, channels):
            raise ValueError(f"bands: expected rows of shape ({width}, {channels}), got {band.shape[1:]}")
        flat = band.reshape(band.shape[0], width * channels)
        for start in range(0, flat.shape[0], _PNG_ROWS):
            block = flat[start:start + _PNG_ROWS]
            filtered = np.empty((block.shape[0], 1 + block.shape[1]), dtype=np.uint8)
            filtered[:, 0] = 2  # filter type Up: each byte minus the byte above it, modulo 256
            np.subtract(block[:1], previous, out=filtered[:1, 1:])
            np.subtract(block[1:], block[:-1], out=filtered[1:, 1:])
            previous = block[-1].copy()
            data = compressor.compress(filtered.data)
            if data:
                yield _png_chunk(b"IDAT", data)
        rows += band.shape[0]
    if rows != height:
        raise ValueError(f"bands: expected {height} rows in all, got {rows}")
    yield _png_chunk(b"IDAT", compressor.flush())
    yield _png_chunk(b"IEND", b"")


def encode_png(image) -> bytes:
    """``image`` (uint8 ``(H, W, 3|4)``) as PNG file bytes (zlib level 6)."""
    array = _as_image(image)
    return b"".join(png_stream([array], array.shape[1], array.shape[0], array.shape[2]))


def save_png(image, path: str | os.PathLike) -> Path:
    """Write ``image`` (uint8 ``(H, W, 3|4)``) as a PNG at ``path``, atomically."""
    array = _as_image(image)
    return save_png_bands([array], array.shape[1], array.shape[0], path, array.shape[2])


def save_png_bands(bands: Iterable[Any], width: int, height: int, path: str | os.PathLike,
                   channels: int = 4) -> Path:
    """Write an image given as bands of rows (:func:`png_stream`) as a PNG at ``path``, atomically: the
    bands are encoded as they come, so the whole image is never in memory."""
    path = check_output_path(path)
    write_atomic(path, png_stream(bands, width, height, channels))
    return path


__all__ = ["check_output_name", "check_output_path", "unpremultiply", "pil_image", "png_stream", "encode_png", "save_png",
           "save_png_bands"]
