"""Image files: output-path checks, straight alpha, PNG encoding and atomic PNG writing.

``save_png(image, path)`` writes atomically (a temporary file in the target
directory, then ``os.replace``), so a crash never leaves a partial PNG.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from curvepatch.geometry.files import write_atomic

from curvepatch.renderer.scene.scene import SceneError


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


def encode_png(image) -> bytes:
    """``image`` (uint8 ``(H, W, 3|4)``) as PNG file bytes (zlib level 6)."""
    buffer = io.BytesIO()
    pil_image(image).save(buffer, format="PNG", optimize=False, compress_level=6)
    return buffer.getvalue()


def save_png(image, path: str | os.PathLike) -> Path:
    """Write ``image`` (uint8 ``(H, W, 3|4)``) as a PNG at ``path``, atomically."""
    path = check_output_path(path)
    write_atomic(path, encode_png(image))
    return path


__all__ = ["check_output_path", "unpremultiply", "pil_image", "encode_png", "save_png"]
