"""Turntables and their files: the orbit fits every frame, 2D content is left out of 3D orbits, each
animation format reads back with an independent reader (frame count, size, frame rate, pixels), and the
progress line shows on a terminal only."""

from __future__ import annotations

import json
import os
import pty
import select
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image, ImageFilter

from curvepatch.renderer.cli.main import main
from curvepatch.renderer.output import animation
from curvepatch.renderer.output.animation import (fit_orbit, left_out_of_turntable, render_turntable,
                                                  save_animation, turntable_axis, turntable_cameras)
from curvepatch.renderer.output.offscreen import render_with_info
from curvepatch.renderer.output.progress import CLEAR_LINE, ProgressBar
from curvepatch.renderer.scene.builtin import load_example
from curvepatch.renderer.scene.scene import Scene, SceneError
from curvepatch.renderer.scene.styles import Background

REPO = Path(__file__).resolve().parents[1]
FPS = 24.0


def _border(frame: np.ndarray) -> np.ndarray:
    """The outermost ring of pixels of ``frame`` ``(H, W, C)``, as ``(N, C)``."""
    return np.concatenate([frame[0], frame[-1], frame[1:-1, 0], frame[1:-1, -1]])


def _transparent(name: str) -> Scene:
    scene = load_example(name)
    scene.background = Background(type="transparent")
    return scene


# -- the orbit fits every frame -------------------------------------------------------------------------

@pytest.mark.parametrize(("width", "height", "frames"), [(480, 320, 24), (1280, 800, 12)])
def test_no_turntable_frame_of_the_teapot_touches_the_border(width, height, frames):
    images = render_turntable(_transparent("teapot"), frames, width, height, samples=1, backend="egl")
    assert len(images) == frames
    for i, frame in enumerate(images):
        assert frame.shape == (height, width, 4)
        assert _border(frame)[:, 3].max() == 0, f"frame {i}: the model touches the image border"
        assert frame[..., 3].max() == 255  # the model is drawn


def test_the_orbit_distance_fits_every_point_in_every_frame():
    scene = load_example("teapot")
    points = scene.sample_points()
    camera = scene.resolve_camera(480, 320)
    first_view_only = turntable_cameras(camera, 24, turntable_axis(scene))
    fitted = fit_orbit(first_view_only, points, 480 / 320, margin=0.08)

    def extent(cameras):
        pixels = np.stack([c.project(points, 480, 320)[:, :2] for c in cameras])
        return pixels.min(axis=(0, 1)), pixels.max(axis=(0, 1))

    lo, hi = extent(fitted)
    assert lo[0] >= 0.08 * 480 - 1e-6 and hi[0] <= 0.92 * 480 + 1e-6
    assert lo[1] >= 0.08 * 320 - 1e-6 and hi[1] <= 0.92 * 320 + 1e-6
    assert min(lo[0] - 0.08 * 480, lo[1] - 0.08 * 320, 0.92 * 480 - hi[0], 0.92 * 320 - hi[1]) < 1.0  # tight
    lo, hi = extent(first_view_only)  # the camera fitted to the first view alone leaves the frame
    assert lo.min() < 0 or hi[0] > 480 or hi[1] > 320
    distances = {round(c.focus_distance, 9) for c in fitted}
    assert len(distances) == 1
    for c in fitted:  # every pose looks at one target and keeps every point between the clip planes
        np.testing.assert_allclose(c.target, fitted[0].target, atol=1e-9)
        depth = (c.eye - points) @ c.back
        assert depth.min() > c.near and depth.max() < c.far


def test_a_2d_figure_turns_in_its_plane():
    scene = load_example("curves")
    assert scene.is_2d
    np.testing.assert_allclose(turntable_axis(scene), [0, 0, 1])
    cameras = fit_orbit(turntable_cameras(scene.resolve_camera(400, 300), 8, turntable_axis(scene)),
                        scene.sample_points(), 400 / 300)
    for camera in cameras:
        np.testing.assert_allclose(camera.back, [0, 0, 1], atol=1e-12)  # always facing the figure
    assert not left_out_of_turntable(scene)


def test_an_explicit_pose_orbits_its_own_target():
    scene = Scene.from_json({"camera": {"eye": [6, 2, 0], "target": [1, 0, 0]},
                             "background": {"type": "transparent"},
                             "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]})
    images = render_turntable(scene, 4, 64, 48, samples=1, backend="egl")
    drawn = [int((np.asarray(frame)[..., 3] > 0).sum()) for frame in images]
    assert all(count > 50 for count in drawn)  # the sphere is drawn (within the clip planes) in every frame
    assert max(drawn) > 1.3 * min(drawn)  # the orbit turns about [1, 0, 0], not the sphere: it nears and recedes


def test_the_demo_turntable_leaves_out_its_planar_curves_and_labels():
    scene = _transparent("demo")
    left_out = left_out_of_turntable(scene)
    planar = [o for o in scene.objects if o.is_curve and o.dimension == 2]
    assert planar and list(left_out.objects) == planar
    assert left_out.labels and all(o.label is not None and o not in planar for o in left_out.labels)
    assert "planar curve object" in left_out.describe() and "label" in left_out.describe()
    labels = [o.label for o in scene.objects]
    scene.legend = None  # the colour bars face the camera and stay; this test looks at the model alone
    images = render_turntable(scene, 8, 240, 160, samples=1, backend="egl")
    assert [o.label for o in scene.objects] == labels and all(o.visible for o in scene.objects)  # restored
    for i, frame in enumerate(images):
        assert _border(frame)[:, 3].max() == 0, f"frame {i}: the scene touches the image border"


# -- formats read back with independent readers ---------------------------------------------------------

@pytest.fixture(scope="module")
def frames() -> list[np.ndarray]:
    """Eight opaque turntable frames of the teapot over the gradient background (odd size, for MP4)."""
    return list(render_turntable(load_example("teapot"), 8, 161, 97, samples=4, backend="egl"))


def _blurred_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Mean absolute difference (0 ... 1) of two RGB images after a 2 px Gaussian blur."""
    def blur(image):
        return np.asarray(Image.fromarray(np.ascontiguousarray(image[..., :3])).filter(ImageFilter.GaussianBlur(2)),
                          dtype=np.float64)

    return float(np.abs(blur(a) - blur(b)).mean()) / 255.0


def _pillow_frames(path: Path) -> tuple[list[np.ndarray], list[int], Image.Image]:
    with Image.open(path) as image:
        images, durations = [], []
        for i in range(image.n_frames):
            image.seek(i)
            image.load()
            images.append(np.array(image.convert("RGBA")))
            durations.append(image.info["duration"])
        return images, durations, image


def _ffmpeg_frames(path: Path) -> tuple[dict, list[np.ndarray]]:
    """What imageio-ffmpeg's own ffmpeg executable (not pillow, not the PyAV libraries) reads: its
    metadata and the RGB frames."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    return meta, [np.frombuffer(data, np.uint8).reshape(height, width, 3) for data in reader]


def test_gif_has_a_palette_for_the_frames_and_error_diffusion(frames, tmp_path):
    path = tmp_path / "spin.gif"
    assert save_animation(frames, path, FPS) == [path]
    images, durations, gif = _pillow_frames(path)
    assert gif.format == "GIF" and gif.info["loop"] == 0
    assert len(images) == 8 and images[0].shape == (97, 161, 4)
    # GIF counts whole 1/100 s: 4 and 5 centiseconds in turn add up to 24 frames a second.
    assert set(durations) == {40, 50} and abs(sum(durations) - 8 * 1000 / FPS) <= 5
    meta, decoded_by_ffmpeg = _ffmpeg_frames(path)
    assert meta["size"] == (161, 97) and len(decoded_by_ffmpeg) == 8
    for decoded, frame in zip(images, frames):
        assert _blurred_difference(decoded, frame) < 1.0 / 255.0
        assert len(np.unique(decoded[..., :3].reshape(-1, 3), axis=0)) > 100  # more than a few bands
    # Without dithering the same palette leaves bands: the test tells the two apart.
    palette = animation._gif_palette(frames, animation.GIF_COLORS)
    flat = np.array(Image.fromarray(np.ascontiguousarray(frames[0][..., :3])).quantize(
        palette=palette, dither=Image.Dither.NONE).convert("RGB"))
    assert _blurred_difference(flat, frames[0]) > _blurred_difference(images[0], frames[0])


def test_gif_keeps_a_transparent_background(tmp_path):
    frames = render_turntable(_transparent("teapot"), 3, 96, 64, samples=1, backend="egl")
    path = tmp_path / "clear.gif"
    save_animation(frames, path, FPS)
    images, _, _ = _pillow_frames(path)
    for decoded, frame in zip(images, frames):
        np.testing.assert_array_equal(decoded[..., 3] == 0, frame[..., 3] < 128)


def test_webp_reads_back_with_its_frame_rate(frames, tmp_path):
    path = tmp_path / "spin.webp"
    save_animation(frames, path, FPS)
    images, durations, webp = _pillow_frames(path)
    assert webp.format == "WEBP" and webp.info["loop"] == 0
    assert len(images) == 8 and images[0].shape == (97, 161, 4)
    assert durations == [42] * 8  # milliseconds: 1000 / 24 rounded
    for decoded, frame in zip(images, frames):
        assert _blurred_difference(decoded, frame) < 2.0 / 255.0
    meta, decoded_by_ffmpeg = _ffmpeg_frames(path)
    assert meta["size"] == (161, 97) and len(decoded_by_ffmpeg) == 8
    assert _blurred_difference(decoded_by_ffmpeg[5], frames[5]) < 2.0 / 255.0


def test_mp4_is_h264_at_the_frame_rate_read_by_a_separate_ffmpeg(frames, tmp_path):
    path = tmp_path / "spin.mp4"
    save_animation(frames, path, FPS)
    meta, decoded = _ffmpeg_frames(path)
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert meta["fps"] == pytest.approx(FPS) and meta["size"] == (162, 98)  # odd sides padded to even
    assert len(decoded) == 8 and imageio_ffmpeg.count_frames_and_secs(str(path)) == (8, pytest.approx(8 / FPS, abs=0.01))
    for image, frame in zip(decoded, frames):
        assert _blurred_difference(image[:97, :161], frame) < 2.0 / 255.0


def test_apng_and_numbered_pngs_are_lossless(frames, tmp_path):
    path = tmp_path / "spin.apng"
    save_animation(frames, path, FPS)
    images, durations, _ = _pillow_frames(path)
    assert durations == [42] * 8
    for decoded, frame in zip(images, frames):
        np.testing.assert_array_equal(decoded, frame)
    folder = tmp_path / "not" / "yet" / "there"
    written = save_animation(frames, f"{folder}/", FPS)
    assert [p.name for p in written] == [f"frame_{i:04d}.png" for i in range(8)]
    np.testing.assert_array_equal(np.array(Image.open(written[3])), frames[3])


def test_mp4_without_pyav_says_how_to_install_it(monkeypatch, tmp_path, frames):
    monkeypatch.setitem(sys.modules, "av", None)  # import av now raises ImportError
    with pytest.raises(SceneError, match=r"pip install 'curvepatch\[video\]'"):
        save_animation(frames, tmp_path / "spin.mp4", FPS)


def test_the_render_command_writes_every_format_and_creates_the_folder(capsys, tmp_path):
    fast = ["--backend", "egl", "--width", "64", "--height", "40", "--samples", "1", "--example", "teapot"]
    for name, count in (("spin.mp4", 3), ("spin.webp", 3), ("new/folder/", 3)):
        status = main(["render", *fast, "--turntable", str(count), "-o", f"{tmp_path}/{name}"])
        _, err = capsys.readouterr()
        assert status == 0, err
    assert len(list((tmp_path / "new" / "folder").glob("frame_*.png"))) == 3
    with Image.open(tmp_path / "spin.webp") as webp:
        assert webp.n_frames == 3
    assert imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "spin.mp4"))[0] == 3


@pytest.mark.parametrize(("argv", "message"), [
    (["--transparent", "-o", "spin.mp4"], ".mp4 has no alpha channel"),
    (["-o", "spin.avi"], "a turntable is written as .gif, .webp, .mp4, .apng, .png or DIR/"),
])
def test_bad_turntable_outputs_exit_2_before_rendering(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)

    def refuse(*args, **kwargs):
        raise AssertionError("rendering started although the output was invalid")

    monkeypatch.setattr("curvepatch.renderer.output.offscreen.OffscreenRenderer.__init__", refuse)
    status = main(["render", "--example", "teapot", "--turntable", "2", *argv])
    err = capsys.readouterr().err
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1


def test_mp4_without_pyav_exits_2_before_rendering(capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "av", None)
    monkeypatch.setattr("curvepatch.renderer.output.offscreen.OffscreenRenderer.__init__",
                        lambda *a, **k: pytest.fail("rendering started"))
    status = main(["render", "--example", "teapot", "--turntable", "2", "-o", str(tmp_path / "spin.mp4")])
    err = capsys.readouterr().err
    assert status == 2 and "pip install 'curvepatch[video]'" in err


# -- progress: one line on a terminal, nothing on a pipe ------------------------------------------------

def _terminal_and_pipe_output(write) -> tuple[str, str]:
    """What ``write(stream)`` prints to a pseudo-terminal and to a pipe."""
    master, slave = pty.openpty()
    with os.fdopen(slave, "w", closefd=True) as terminal:
        assert terminal.isatty()
        write(terminal)
    seen = _drain(master)
    read_end, write_end = os.pipe()
    with os.fdopen(write_end, "w") as pipe:
        write(pipe)
    with os.fdopen(read_end) as pipe:
        piped = pipe.read()
    return seen, piped


def _drain(master: int) -> str:
    chunks = []
    while select.select([master], [], [], 0.5)[0]:
        try:
            data = os.read(master, 65536)
        except OSError:  # the terminal's other end closed
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return b"".join(chunks).decode()


def test_progress_is_one_redrawn_line_on_a_terminal_and_silent_on_a_pipe():
    def write(stream):
        bar = ProgressBar(5, "frames", stream=stream, interval=0.0)
        for done in range(1, 6):
            bar.update(done)

    seen, piped = _terminal_and_pipe_output(write)
    assert piped == ""
    # One line, redrawn in place and ended after the last step (the terminal shows a newline as \r\n).
    assert seen.count("\n") == 1 and seen.endswith("left" + CLEAR_LINE + "\r\n")
    assert seen.count("\r[") == 5 and "5/5 frames" in seen and "[" + "#" * 30 + "]" in seen


def test_tiles_of_a_big_render_show_progress(gl_context):
    seen = []

    class Recorder(ProgressBar):
        def update(self, done, total=None, note=""):
            seen.append((done, total))

    render_with_info(load_example("teapot"), 96, 64, samples=1, tile_size=32, ctx=gl_context,
                     progress=Recorder(label="tiles"))
    assert seen == [(i, 6) for i in range(1, 7)]


def _run_on_terminal(argv: list[str], env: dict | None = None) -> tuple[int, str, str]:
    """Run ``python -m curvepatch.renderer.cli ARGV`` with stderr on a pseudo-terminal: (status, stdout, stderr)."""
    master, slave = pty.openpty()
    environment = {**os.environ, **(env or {})}
    process = subprocess.Popen([sys.executable, "-m", "curvepatch.renderer.cli", *argv], stdout=subprocess.PIPE,
                               stderr=slave, env=environment, cwd=REPO)
    os.close(slave)
    chunks = []
    while True:
        ready = select.select([master], [], [], 1.0)[0]
        if ready:
            try:
                data = os.read(master, 65536)
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
        elif process.poll() is not None:
            break
    stdout = process.stdout.read().decode()
    process.wait(timeout=120)
    os.close(master)
    return process.returncode, stdout, b"".join(chunks).decode()


def test_render_turntable_progress_on_a_terminal_and_not_on_a_pipe(tmp_path):
    argv = ["render", "--backend", "egl", "--example", "teapot", "--width", "48", "--height", "32",
            "--samples", "1", "--turntable", "3", "-o", str(tmp_path / "spin.webp")]
    status, _, terminal = _run_on_terminal(argv)
    assert status == 0, terminal
    assert "3/3 frames" in terminal and "\r[" in terminal
    piped = subprocess.run([sys.executable, "-m", "curvepatch.renderer.cli", *argv], capture_output=True, text=True,
                           cwd=REPO, timeout=120)
    assert piped.returncode == 0, piped.stderr
    assert "frames" not in piped.stderr and "[#" not in piped.stderr


def test_tiled_render_progress_on_a_terminal(tmp_path):
    status, _, terminal = _run_on_terminal(["render", "--backend", "egl", "--example", "teapot", "--width", "2100",
                                            "--height", "8", "--samples", "1", "-o", str(tmp_path / "wide.png")])
    assert status == 0, terminal
    assert "2/2 tiles" in terminal  # 2100 px wide: two 2048 px tiles


def test_bench_progress_counts_workloads_on_a_terminal_only():
    argv = ["bench", "--quick", "--only", "bezier,flatten"]
    smoke = {"CURVEPATCH_DOCS_SMOKE": "1"}
    status, stdout, terminal = _run_on_terminal(argv, env=smoke)
    assert status == 0, terminal
    assert "2/2 workloads" in terminal and "workload 5: flatten" in terminal and "| " in stdout
    status, _, quiet = _run_on_terminal([*argv, "--quiet"], env=smoke)
    assert status == 0 and "workloads" not in quiet
    piped = subprocess.run([sys.executable, "-m", "curvepatch.renderer.cli", *argv], capture_output=True, text=True,
                           cwd=REPO, timeout=120, env={**os.environ, **smoke})
    assert piped.returncode == 0, piped.stderr
    assert "workload 5: flatten" in piped.stderr and "2/2 workloads" not in piped.stderr


def test_view_frames_progress_on_a_terminal(xvfb_display, tmp_path):
    scene = tmp_path / "arc.json"
    scene.write_text(json.dumps({"objects": [{"type": "circle", "center": [0, 0], "radius": 1}]}))
    status, stdout, terminal = _run_on_terminal(["view", str(scene), "--frames", "4", "--width", "80",
                                                 "--height", "60"], env={"DISPLAY": xvfb_display})
    assert status == 0, terminal
    assert "4/4 frames" in terminal and "4 frames at 80x60" in stdout


def test_the_readme_turntable_is_a_small_animated_webp():
    path = REPO / "docs" / "img" / "teapot-turntable.webp"
    assert "](docs/img/teapot-turntable.webp)" in (REPO / "README.md").read_text(encoding="utf-8")
    assert path.stat().st_size < 1 << 20
    with Image.open(path) as image:
        assert image.format == "WEBP" and image.n_frames > 12 and image.size == (400, 260)
