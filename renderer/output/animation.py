"""Turntables: orbiting camera poses, rendering the frames, and writing them as GIF, APNG or numbered PNGs."""

from __future__ import annotations

import io
import math
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from curvepatch.geometry.files import write_atomic

from curvepatch.renderer.output.images import check_output_path, encode_png, pil_image
from curvepatch.renderer.output.offscreen import OffscreenRenderer, RenderInfo
from curvepatch.renderer.output.progress import ProgressBar
from curvepatch.renderer.scene.scene import SceneError

#: File suffixes a turntable can be written as (a directory ending in '/' is the fourth choice).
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
    images = [pil_image(f) for f in frames]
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


def turntable_cameras(camera, frames: int, axis=(0.0, 1.0, 0.0), keys: int = 4) -> list:
    """``frames`` camera poses orbiting ``camera.target`` once about the world ``axis`` (the scene's up).

    Key orientations every ``360 / keys`` degrees (each under 180 degrees
    apart, so the shortest-arc slerp turns the right way) are blended by
    quaternion slerp (representing and blending poses with unit quaternions);
    the eye follows the blended orientation at the focus distance.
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


__all__ = ["ANIMATION_FORMATS", "save_animation", "turntable_cameras", "render_turntable"]
