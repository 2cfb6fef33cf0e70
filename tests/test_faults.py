"""Faults around the renderer: signals mid-write, a full disk, unwritable or missing directories, FIFO,
device and oversized inputs, an unreachable GL backend, symbolic links. Each ends with one error line
(exit 2), or the signal's exit status, and leaves no temporary file and the previous output intact."""

from __future__ import annotations

import errno
import io
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from curvepatch.geometry import GeometryError, PatchSet
from curvepatch.geometry.files import MAX_INPUT_BYTES, OutputError, read_bytes, write_atomic
from curvepatch.renderer.scene.scene import Scene, SceneError
from tests.fuzz import time_limit

CLI = [sys.executable, "-m", "curvepatch.renderer.cli"]
TINY = ["--width", "32", "--height", "24", "--samples", "1", "--pipeline", "cpu"]
PREVIOUS = b"previous output\n"


def _cli(*argv, cwd=None, env=None, timeout=120, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *argv], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout,
                          **kwargs)


def _one_error_line(result: subprocess.CompletedProcess, *fragments: str) -> str:
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, (result.returncode, result.stderr)
    assert lines[0].startswith("curvepatch render: error: ") and "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


# -- signals while the PNG is written -------------------------------------------------------------


@pytest.mark.parametrize(("name", "status"), [("SIGTERM", 143), ("SIGHUP", 129), ("SIGINT", 130)])
def test_a_signal_mid_write_removes_the_temporary_file_and_keeps_the_old_output(tmp_path, name, status):
    output = tmp_path / "out.png"
    output.write_bytes(PREVIOUS)
    # Tiles are streamed into the temporary PNG as they are drawn: the file exists for the whole render.
    process = subprocess.Popen([*CLI, "render", "--width", "4096", "--height", "4096", "--samples", "1",
                                "--pipeline", "cpu", "-o", str(output)], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not _temporaries(tmp_path) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert _temporaries(tmp_path), f"no temporary file appeared: {process.communicate()}"
    process.send_signal(getattr(signal, name))
    _, err = process.communicate(timeout=120)
    assert process.returncode == status, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] in ("interrupted", f"terminated by {name}")
    assert _temporaries(tmp_path) == [] and output.read_bytes() == PREVIOUS


# -- the file system refusing the output -----------------------------------------------------------


def _file_size_limit(limit: int):
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG from write() instead of being killed
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_a_file_size_limit_is_one_line_and_leaves_nothing(tmp_path):
    output = tmp_path / "out.png"
    output.write_bytes(PREVIOUS)
    result = _cli("render", "--width", "400", "--height", "300", "--samples", "1", "--pipeline", "cpu",
                  "-o", str(output), preexec_fn=_file_size_limit(4096))
    _one_error_line(result, "cannot write", "File too large")
    assert _temporaries(tmp_path) == [] and output.read_bytes() == PREVIOUS


@pytest.mark.parametrize(("code", "words"), [(errno.ENOSPC, "free space"), (errno.EROFS, "read-only"),
                                             (errno.EDQUOT, "quota")])
def test_write_failures_are_one_output_error_line(tmp_path, monkeypatch, code, words):
    target = tmp_path / "out.bin"
    target.write_bytes(PREVIOUS)

    def refuse(src, dst):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(OutputError, match=words) as caught:
        write_atomic(target, b"new")
    assert isinstance(caught.value, GeometryError) and "\n" not in str(caught.value)
    assert str(target) in str(caught.value) and os.strerror(code) in str(caught.value)
    assert _temporaries(tmp_path) == [] and target.read_bytes() == PREVIOUS


def test_a_failure_while_streaming_chunks_leaves_nothing(tmp_path):
    target = tmp_path / "out.bin"

    def chunks():
        yield b"first"
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomic(target, chunks())
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("output", "words"), [
    ("/proc/out.png", "does not accept new files"),
    ("missing-folder/out.png", "does not exist"),
    ("a" * 300 + ".png", "over the limit of 255"),
])
def test_unwritable_outputs_are_one_line_before_rendering(tmp_path, output, words):
    result = _cli("render", *TINY, "-o", output, cwd=tmp_path)
    line = _one_error_line(result, words)
    assert len(line) < 300 and list(tmp_path.iterdir()) == []


def test_writing_through_a_symlink_writes_its_target(tmp_path):
    target = tmp_path / "real.png"
    link = tmp_path / "link.png"
    link.symlink_to(target.name)
    result = _cli("render", *TINY, "-o", str(link))
    assert result.returncode == 0, result.stderr
    assert link.is_symlink() and os.readlink(link) == target.name
    with Image.open(target) as image:
        assert image.size == (32, 24)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.png", "real.png"]


# -- inputs that are not regular files, or too large ------------------------------------------------


@pytest.fixture()
def fifo(tmp_path):
    path = tmp_path / "pipe.json"
    os.mkfifo(path)
    return path


def test_a_fifo_or_device_is_refused_without_reading(fifo):
    with time_limit(10):
        for path in (fifo, Path("/dev/zero"), Path("/dev/urandom"), fifo.parent):
            with pytest.raises(SceneError, match="not a regular scene file"):
                Scene.load(path)
            with pytest.raises(GeometryError, match="not a regular patch set file"):
                PatchSet.load(path)


def test_a_fifo_or_device_as_a_patch_set_path_is_refused(fifo):
    with time_limit(10):
        for path in (fifo, "/dev/zero"):
            text = f'{{"objects": [{{"type": "patch_set", "path": "{path}"}}]}}'
            with pytest.raises(SceneError, match=r"objects\[0\].*not a regular patch set file"):
                Scene.loads(text, base_dir=fifo.parent)


@pytest.mark.parametrize("kind", ["fifo", "/dev/zero", "/dev/urandom", "directory"])
@pytest.mark.parametrize("option", ["SCENE", "--patches"])
def test_the_command_line_says_what_a_non_file_input_is(tmp_path, fifo, kind, option):
    path = {"fifo": str(fifo), "directory": str(tmp_path)}.get(kind, kind)
    what = {"fifo": "FIFO", "directory": "directory"}.get(kind, "character device")
    argv = [path] if option == "SCENE" else ["--patches", path]
    result = _cli("render", *TINY, *argv, "-o", str(tmp_path / "out.png"), timeout=60)
    _one_error_line(result, what)


def test_an_oversized_input_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.json"
    with open(path, "wb") as handle:
        handle.truncate(MAX_INPUT_BYTES + 1)  # sparse: no disk, but stat reports the size
    start = time.perf_counter()
    with pytest.raises(SceneError, match=f"over the limit of {MAX_INPUT_BYTES} bytes"):
        Scene.load(path)
    assert time.perf_counter() - start < 1.0


def test_the_reader_caps_what_it_reads(tmp_path):
    path = tmp_path / "data.bin"
    path.write_bytes(b"x" * 100)
    assert read_bytes(path, "test", limit=100) == b"x" * 100
    with pytest.raises(GeometryError, match="100 bytes, over the limit of 99"):
        read_bytes(path, "test", limit=99)
    with pytest.raises(GeometryError, match="path: expected a file path"):
        read_bytes(None, "test")


def test_invalid_utf8_is_a_scene_error(tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"title": "caf\xe9", "objects": []}')
    with pytest.raises(SceneError, match="not UTF-8 text"):
        Scene.load(path)


# -- no usable GL context -----------------------------------------------------------------------------


@pytest.mark.parametrize("how", [["--backend", "window"], []])
def test_an_unreachable_backend_is_one_line_naming_what_was_tried(tmp_path, how):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if not how:
        env["CURVEPATCH_BACKEND"] = "window"
    result = _cli("render", *TINY, *how, "-o", str(tmp_path / "out.png"), env=env)
    line = _one_error_line(result, "tried: window")
    assert list(tmp_path.iterdir()) == [] and len(line) < 300


# -- large images are streamed ------------------------------------------------------------------------


def test_render_png_streams_tile_bands_and_matches_the_in_memory_render(gl_context, tmp_path):
    from curvepatch.renderer.output.offscreen import OffscreenRenderer, render_png
    from curvepatch.renderer.scene.builtin import load_example

    scene = load_example("teapot")
    with OffscreenRenderer(scene, 70, 50, 1, "cpu", tile_size=16, ctx=gl_context) as offscreen:
        heights = [band.shape[0] for band in offscreen.bands()]
        expected = np.asarray(offscreen.render())
    assert heights == [2, 16, 16, 16] and sum(heights) == 50
    render_png(scene, tmp_path / "out.png", 70, 50, 1, "cpu", tile_size=16, ctx=gl_context)
    with Image.open(io.BytesIO((tmp_path / "out.png").read_bytes())) as image:
        assert (np.asarray(image) == expected).all()


def test_the_viewer_reload_reports_a_fifo_put_at_the_watched_path(tmp_path):
    from curvepatch.renderer.viewer.watcher import FileWatcher

    path = tmp_path / "scene.json"
    path.write_text('{"objects": []}')
    errors = []
    watcher = FileWatcher(path, Scene.load, errors.append, errors=(SceneError,), interval=0.0)
    path.unlink()
    os.mkfifo(path)
    with time_limit(10):
        assert watcher.check() is None
    assert len(errors) == 1 and "FIFO" in str(errors[0])


@pytest.mark.parametrize(("argv", "words"), [
    (["check", "--teapot", "/dev/zero"], "--teapot /dev/zero: it is a character device, not a regular file"),
    (["view", "--patches", "/dev/zero"], "--patches: '/dev/zero' is a character device, not a regular file"),
    (["view", "/dev/zero"], "/dev/zero: cannot read: it is a character device, not a regular scene file"),
])
def test_other_commands_say_what_a_non_file_input_is(argv, words):
    result = _cli(*argv, timeout=60)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [f"curvepatch {argv[0]}: " + (words if argv[0] == "check"
                                                                                 else f"error: {words}")]


@pytest.mark.parametrize("option", ["--json", "--markdown"])
def test_bench_refuses_an_unwritable_report_before_running(tmp_path, option):
    result = _cli("bench", "--quick", option, str(tmp_path / "missing" / "run.out"), timeout=60)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        f"curvepatch bench: error: {tmp_path / 'missing' / 'run.out'}: directory "
        f"'{tmp_path / 'missing'}' does not exist; create it first"]
