"""Turntables: orbiting camera poses fitted to every frame, rendering the frames, and writing them as
GIF, animated WebP, MP4 (H.264), APNG or numbered PNGs.

MP4 needs the optional ``video`` extra (PyAV, which ships its own FFmpeg with libx264):
``pip install 'curvepatch[video]'``. Every other format is written with pillow.
"""

from __future__ import annotations

import io
import math
import os
import time
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

import numpy as np

from curvepatch.geometry.files import write_atomic

from curvepatch.renderer.output.display import Frames
from curvepatch.renderer.output.images import check_output_path, encode_png, pil_image
from curvepatch.renderer.output.offscreen import OffscreenRenderer, RenderInfo
from curvepatch.renderer.output.progress import ProgressBar
from curvepatch.renderer.scene.scene import SceneError

#: File suffixes a turntable can be written as (a directory ending in '/' is one more choice).
ANIMATION_FORMATS = (".gif", ".webp", ".mp4", ".apng", ".png")

#: Formats that keep a transparent background (MP4's yuv420p has no alpha channel).
ALPHA_FORMATS = (".gif", ".webp", ".apng", ".png")

#: Colours of a GIF palette (one more index is the transparent one when a frame has alpha).
GIF_COLORS = 255

#: H.264 constant-rate factor (0 lossless ... 51 worst; 18 is visually lossless for rendered shading).
MP4_CRF = 18

#: Animated WebP quality (0 ... 100, lossy).
WEBP_QUALITY = 90

VIDEO_MISSING = ("MP4 output needs PyAV (FFmpeg with libx264, installed from PyPI with its own libraries): "
                 "pip install 'curvepatch[video]'; or write .gif, .webp or .apng instead")


def is_directory_output(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a folder of numbered PNGs (it ends in '/' or is an existing directory)."""
    return str(path).endswith(("/", os.sep)) or Path(path).is_dir()


def require_video() -> None:
    """Raise :class:`SceneError` with the install command when PyAV (the ``video`` extra) is missing."""
    try:
        import av  # noqa: F401
    except ImportError:
        raise SceneError(VIDEO_MISSING) from None


def check_animation_output(path: str | os.PathLike, transparent: bool = False) -> Path:
    """Refuse, before any rendering, a turntable output that cannot be written: an unknown suffix, a
    transparent MP4, MP4 without PyAV, or a folder that is not writable. A folder output
    (``DIR/``) is created, with its parents, when it does not exist yet."""
    directory = is_directory_output(path)
    path = Path(path)
    if directory:
        if path.exists() and not path.is_dir():
            raise SceneError(f"{path}: exists and is not a directory")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SceneError(f"{path}: cannot create the folder ({exc.strerror or exc})") from None
        return check_output_path(path, directory=True)
    suffix = path.suffix.lower()
    if suffix not in ANIMATION_FORMATS:
        raise SceneError(f"{path}: a turntable is written as {', '.join(ANIMATION_FORMATS)} or DIR/ "
                         "(numbered PNGs)")
    if transparent and suffix not in ALPHA_FORMATS:
        raise SceneError(f"{path}: {suffix} has no alpha channel; drop the transparent background or write "
                         f"{', '.join(ALPHA_FORMATS)}")
    if suffix == ".mp4":
        require_video()
    return check_output_path(path)


def _has_alpha(frames: list[np.ndarray]) -> bool:
    return any(f.shape[2] == 4 and bool((f[..., 3] < 255).any()) for f in frames)


def _gif_palette(frames: list[np.ndarray], colors: int):
    """One palette image for every frame: median cut over every frame's pixels (subsampled to about
    a million pixels in all), so the colours of the whole orbit share the palette."""
    from PIL import Image

    total = sum(f.shape[0] * f.shape[1] for f in frames)
    step = max(1, int(math.ceil(math.sqrt(total / 1.0e6))))
    sample = np.concatenate([np.ascontiguousarray(f[::step, ::step, :3]).reshape(-1, 3) for f in frames])
    width = 1024
    rows = -(-sample.shape[0] // width)
    padded = np.concatenate([sample, np.repeat(sample[-1:], rows * width - sample.shape[0], axis=0)])
    montage = Image.fromarray(padded.reshape(rows, width, 3), "RGB")
    return montage.quantize(colors=colors, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)


def encode_gif(frames: list[np.ndarray], fps: float) -> bytes:
    """Frames ``(H, W, 3|4)`` uint8 as a looping GIF: one palette of :data:`GIF_COLORS` colours built for
    all the frames, Floyd-Steinberg error diffusion, and (when a frame has alpha) one transparent
    index for the pixels under half coverage. GIF stores delays in whole 1/100 s: frame ``i`` shows for
    ``round((i + 1) 100 / fps) - round(i 100 / fps)`` of them, so the delays add up to the frame rate
    (24 fps: 4 and 5 centiseconds in turn, 41.7 ms on average)."""
    from PIL import Image

    palette = _gif_palette(frames, GIF_COLORS)
    transparent = _has_alpha(frames)
    images = []
    for frame in frames:
        image = pil_image(np.ascontiguousarray(frame[..., :3])).quantize(palette=palette,
                                                                         dither=Image.Dither.FLOYDSTEINBERG)
        if transparent:
            indices = np.array(image)
            indices[frame[..., 3] < 128] = GIF_COLORS
            image = Image.fromarray(indices, "P")
            image.putpalette(palette.getpalette()[:3 * GIF_COLORS] + [0, 0, 0])
        images.append(image)
    buffer = io.BytesIO()
    options = {"transparency": GIF_COLORS, "disposal": 2} if transparent else {"disposal": 1}
    ticks = [round(i * 100.0 / fps) for i in range(len(frames) + 1)]
    durations = [10 * (b - a) for a, b in zip(ticks, ticks[1:])]
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:], optimize=False,
                   duration=durations if len(durations) > 1 else durations[0], loop=0, **options)
    return buffer.getvalue()


def encode_webp(frames: list[np.ndarray], fps: float) -> bytes:
    """Frames ``(H, W, 3|4)`` uint8 as a looping animated WebP (lossy, :data:`WEBP_QUALITY`, alpha kept)."""
    images = [pil_image(f) for f in frames]
    buffer = io.BytesIO()
    images[0].save(buffer, format="WEBP", save_all=True, append_images=images[1:], loop=0,
                   duration=_frame_milliseconds(fps), quality=WEBP_QUALITY, method=4)
    return buffer.getvalue()


def encode_apng(frames: list[np.ndarray], fps: float) -> bytes:
    """Frames ``(H, W, 3|4)`` uint8 as a looping animated PNG (lossless)."""
    images = [pil_image(f) for f in frames]
    buffer = io.BytesIO()
    images[0].save(buffer, format="PNG", save_all=True, append_images=images[1:],
                   duration=_frame_milliseconds(fps), loop=0)
    return buffer.getvalue()


def encode_mp4(frames: list[np.ndarray], fps: float) -> bytes:
    """Frames ``(H, W, 3|4)`` uint8 (opaque) as an H.264 MP4 (yuv420p, CRF :data:`MP4_CRF`) at ``fps``
    frames per second, with PyAV. yuv420p needs even sides: an odd last row or column is repeated."""
    require_video()
    import av

    if _has_alpha(frames):
        raise ValueError("frames: MP4 has no alpha channel; render with an opaque background")
    height, width = frames[0].shape[:2]
    even_h, even_w = height + height % 2, width + width % 2
    buffer = io.BytesIO()
    with av.open(buffer, mode="w", format="mp4") as container:
        stream = container.add_stream("libx264", rate=Fraction(fps).limit_denominator(1001))
        stream.width, stream.height, stream.pix_fmt = even_w, even_h, "yuv420p"
        stream.options = {"crf": str(MP4_CRF), "preset": "medium"}
        for frame in frames:
            rgb = np.ascontiguousarray(frame[..., :3])
            if (even_h, even_w) != (height, width):
                rgb = np.pad(rgb, ((0, even_h - height), (0, even_w - width), (0, 0)), mode="edge")
            container.mux(stream.encode(av.VideoFrame.from_ndarray(rgb, format="rgb24")))
        container.mux(stream.encode())
    return buffer.getvalue()


def _frame_milliseconds(fps: float) -> int:
    return int(round(1000.0 / fps))


#: Animation suffix -> encoder ``(frames, fps) -> bytes``.
ENCODERS = {".gif": encode_gif, ".webp": encode_webp, ".mp4": encode_mp4, ".apng": encode_apng,
            ".png": encode_apng}


def save_animation(frames: list[np.ndarray], path: str | os.PathLike, fps: float = 24.0) -> list[Path]:
    """Write turntable frames (uint8 ``(H, W, 3|4)``, top row first) at ``fps`` frames per second:
    ``.gif``, ``.webp``, ``.mp4`` (the ``video`` extra), ``.apng`` or ``.png`` (an animated PNG, which
    viewers without APNG support show as the first frame), or ``DIR/`` numbered PNGs (the folder is
    created). Files are written atomically.

    Returns the paths written (one file, or one per frame for a directory).
    """
    if not frames:
        raise ValueError("frames: need at least one frame")
    if not fps > 0:
        raise ValueError(f"fps: expected a positive frame rate, got {fps}")
    directory = is_directory_output(path)
    path = check_animation_output(path)
    if directory:
        digits = max(4, len(str(len(frames) - 1)))
        written = []
        for i, frame in enumerate(frames):
            target = path / f"frame_{i:0{digits}d}.png"
            write_atomic(target, encode_png(frame))
            written.append(target)
        return written
    write_atomic(path, ENCODERS[path.suffix.lower()](frames, fps))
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


def fit_orbit(cameras: list, points, aspect: float, margin: float = 0.08) -> list:
    """The orbit ``cameras`` (one target, any orientations) moved to one common distance (perspective)
    or visible height (orthographic) at which ``points`` ``(N, 3)`` fit every frame with ``margin`` of
    the image free on the limiting side of the tightest frame; clip planes enclose the points in every
    frame.

    Perspective: with ``x, y, z`` a point's offsets from the target along a frame's right, up and
    back axes, it fits when ``|x| <= (d - z) tan(fov_x / 2)`` and ``|y| <= (d - z) tan(fov_y / 2)``,
    so ``d = max over frames and points of max(|x| / tan_x, |y| / tan_y) + z``.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if points.shape[0] == 0 or not cameras:
        return list(cameras)
    target = cameras[0].target
    scale = max(float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))), 1e-6)
    local = np.stack([(points - target) @ c.orientation for c in cameras])  # (frames, N, 3)
    shrink = 1.0 - 2.0 * margin
    lens = cameras[0].lens
    if lens.projection == "orthographic":
        height = max(float(2.0 * np.abs(local[..., 1]).max()), float(2.0 * np.abs(local[..., 0]).max()) / aspect,
                     1e-6 * scale) / shrink
        distance = float(local[..., 2].max()) + scale
        depths = distance - local[..., 2]
        lens = replace(lens, height=height, near=max(float(depths.min()) - 0.5 * scale, 1e-4 * scale),
                       far=float(depths.max()) + 0.5 * scale)
    else:
        tan_y = math.tan(math.radians(lens.fov_deg) / 2.0) * shrink
        tan_x = tan_y * aspect
        distance = max(float(np.max(np.maximum(np.abs(local[..., 0]) / tan_x, np.abs(local[..., 1]) / tan_y)
                                    + local[..., 2])), 1e-6 * scale)
        depths = distance - local[..., 2]
        lens = replace(lens, near=max(float(depths.min()) * 0.5, 1e-4 * scale),
                       far=float(depths.max()) * 1.5 + 1e-3 * scale)
    return [replace(c, eye=target + c.back * distance, focus_distance=distance, lens=lens) for c in cameras]


def turntable_axis(scene) -> np.ndarray:
    """The orbit axis: the scene camera's up vector (3D scenes), the view axis of a 2D figure (it turns
    in its plane, as in the viewer)."""
    if scene.is_2d:
        return np.array([0.0, 0.0, 1.0])
    return np.asarray(scene.camera.data.get("up", (0.0, 1.0, 0.0)), dtype=np.float64)


@dataclass(frozen=True)
class LeftOut:
    """What a 3D turntable leaves out (:func:`left_out_of_turntable`): ``objects`` (planar curve
    objects, hidden with their labels) and ``labels`` (the objects drawn without their captions)."""

    objects: tuple = ()
    labels: tuple = ()

    def __bool__(self) -> bool:
        return bool(self.objects or self.labels)

    def describe(self) -> str:
        """One line for the user: what was left out and why (empty when nothing was)."""
        from curvepatch.renderer.scene.fields import plural

        parts = [plural(len(self.objects), "planar curve object")] if self.objects else []
        parts += [plural(len(self.labels), "label")] if self.labels else []
        if not parts:
            return ""
        return (f"the turntable leaves out {' and '.join(parts)} (2D content: the orbit would show planar "
                "curves edge-on and captions crossing each other); render without --turntable to see them")


def left_out_of_turntable(scene) -> LeftOut:
    """What a turntable of a 3D scene leaves out: its visible planar (2D) curve objects, which the orbit
    would show edge-on (unless nothing else is visible), and the labels of the objects it draws, whose
    captions would cross each other and the image border as the objects turn. A 2D scene turns in
    its own plane and keeps everything."""
    if scene.is_2d:
        return LeftOut()
    visible = scene.visible_objects()
    planar = [o for o in visible if o.is_curve and o.dimension == 2]
    if len(planar) == len(visible):
        planar = []
    labelled = [o for o in visible if o.label is not None and all(o is not p for p in planar)]
    return LeftOut(tuple(planar), tuple(labelled))


def _fits(scene) -> bool:
    """Whether the scene's camera is fitted to the geometry (no explicit pose, or ``fit: true``)."""
    data = scene.camera.data
    return bool(data.get("fit", "eye" not in data and "position" not in data))


def render_turntable(scene, frames: int, width=None, height=None, samples=None, pipeline=None, backend=None,
                     progress: ProgressBar | None = None) -> Frames:
    """Render ``frames`` turntable images ``(H, W, 4)`` uint8 of ``scene`` orbiting once about
    :func:`turntable_axis` (poses from :func:`turntable_cameras`): a :class:`~renderer.output.display.Frames`
    list of images (each as :func:`renderer.render` returns it) whose ``info`` is the :class:`RenderInfo`;
    Jupyter shows it as an animation.

    A fitted camera orbits the centre of the scene's bounding box at one distance that fits every
    frame (:func:`fit_orbit`), so no frame clips; an explicit pose orbits its own target with clip
    planes that enclose the scene in every frame. What :func:`left_out_of_turntable` names is hidden
    while the frames are drawn (the scene is left as it was).
    """
    start = time.perf_counter()
    left_out = left_out_of_turntable(scene)
    labels = [obj.label for obj in left_out.labels]
    for obj in left_out.objects:
        obj.visible = False
    for obj in left_out.labels:
        obj.label = None
    try:
        with OffscreenRenderer(scene, width, height, samples, pipeline, backend) as offscreen:
            points = scene.sample_points()
            aspect = offscreen.width / offscreen.height
            camera = offscreen.camera()
            if _fits(scene) and points.size:
                centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
                camera = replace(camera, eye=centre + camera.back * camera.focus_distance)
                margin = scene.camera.data.get("margin", 0.06 if scene.is_2d else 0.08)
                cameras = fit_orbit(turntable_cameras(camera, frames, turntable_axis(scene)), points, aspect,
                                    margin)
            else:
                cameras = turntable_cameras(camera, frames, turntable_axis(scene))
                cameras = _enclosing_clip(cameras, points)
            images = []
            for i, frame_camera in enumerate(cameras):
                images.append(offscreen.render(frame_camera))
                if progress is not None:
                    progress.update(i + 1)
            info = offscreen.info(time.perf_counter() - start)
    finally:
        for obj in left_out.objects:
            obj.visible = True
        for obj, label in zip(left_out.labels, labels):
            obj.label = label
    return Frames(images, info)


def _enclosing_clip(cameras: list, points: np.ndarray) -> list:
    """The cameras with near/far planes that enclose ``points`` in every frame (explicit poses)."""
    if points.size == 0:
        return cameras
    depths = np.concatenate([(c.eye - points) @ c.back for c in cameras])
    size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) or 1.0
    near = min(cameras[0].lens.near, max(float(depths.min()) * 0.5, 1e-4 * size))
    far = max(cameras[0].lens.far, float(depths.max()) * 1.5 + 1e-3 * size)
    return [replace(c, near=near, far=far) for c in cameras]


__all__ = ["ANIMATION_FORMATS", "ALPHA_FORMATS", "ENCODERS", "save_animation", "check_animation_output",
           "is_directory_output", "require_video", "encode_gif", "encode_webp", "encode_apng", "encode_mp4",
           "turntable_cameras", "turntable_axis", "fit_orbit", "LeftOut", "left_out_of_turntable", "render_turntable"]
