"""`curvepatch render` and `curvepatch examples`: outputs, messages, turntables and every bad-input case."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import curvepatch.renderer.output.offscreen
from curvepatch.geometry import tea_set_path
from curvepatch.renderer.cli.main import main

from ._render_images import read_png

TEAPOT = tea_set_path("teapot")  # the packaged patch file
FAST = ["--backend", "egl", "--width", "64", "--height", "40", "--samples", "1"]


def run(capsys, *argv) -> tuple[int, str, str]:
    status = main(["render", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_default_demo_renders(capsys, tmp_path):
    target = tmp_path / "demo.png"
    status, out, err = run(capsys, *FAST, "-o", str(target))
    assert status == 0, err
    image = read_png(target)
    assert image.shape == (40, 64, 4)
    assert "rendered demo (" in out and "64x40" in out and "tessellation pipeline" in out and str(target) in out
    assert len(np.unique(image.reshape(-1, 4), axis=0)) > 50  # a picture, not a flat fill


def test_default_output_name_is_the_scene_name(capsys, tmp_path, monkeypatch):
    scene = tmp_path / "arc.json"
    scene.write_text(json.dumps({"objects": [{"type": "arc", "center": [0, 0], "radius": 1, "start_deg": 0,
                                              "end_deg": 200}]}))
    monkeypatch.chdir(tmp_path)
    status, out, err = run(capsys, *FAST, str(scene), "--pipeline", "cpu")
    assert status == 0, err
    assert (tmp_path / "arc.png").is_file() and "cpu pipeline" in out


@pytest.mark.parametrize("pipeline", ["tessellation", "compute", "cpu"])
def test_example_and_pipeline_choice(capsys, tmp_path, pipeline):
    target = tmp_path / "curves.png"
    status, out, err = run(capsys, *FAST, "--example", "curves", "--pipeline", pipeline, "-o", str(target))
    assert status == 0, err
    assert f"{pipeline} pipeline" in out and read_png(target).shape == (40, 64, 4)


def test_patch_file_with_fitted_camera(capsys, tmp_path):
    target = tmp_path / "teapot.png"
    status, out, err = run(capsys, *FAST, "--patches", str(TEAPOT), "-o", str(target), "--transparent")
    assert status == 0, err
    image = read_png(target)
    assert image[0, 0, 3] == 0 and image[20, 32, 3] == 255  # transparent corners, teapot in the middle
    assert "1 surface" in out


def test_uniform_tessellation_level_from_the_command_line(capsys, tmp_path):
    """The teapot's 32 bicubic patches at 4 segments per edge: 32 x 2 x 4^2 = 1024 triangles."""
    target = tmp_path / "teapot.png"
    status, out, err = run(capsys, *FAST, "--patches", str(TEAPOT), "-o", str(target), "--tessellation", "uniform",
                           "--level", "4")
    assert status == 0, err
    assert "uniform tessellation, level 4: 0 segments, 1024 triangles (0 curve pieces, 32 patches)" in out


def test_turntable_outputs(capsys, tmp_path):
    gif = tmp_path / "spin.gif"
    status, out, err = run(capsys, *FAST, "--example", "demo", "--turntable", "3", "-o", str(gif))
    assert status == 0, err
    with Image.open(gif) as animation:
        assert animation.n_frames == 3 and animation.size == (64, 40)
    assert "3/3 frames" not in err  # the progress line is for terminals only (tests/test_animation.py)
    frames = tmp_path / "frames"
    frames.mkdir()
    status, out, err = run(capsys, *FAST, "--patches", str(TEAPOT), "--turntable", "4", "-o", f"{frames}/")
    assert status == 0, err
    images = sorted(frames.glob("frame_*.png"))
    assert len(images) == 4
    first, second = read_png(images[0]), read_png(images[1])
    assert np.abs(first.astype(int) - second.astype(int)).max() > 50  # the camera moved
    apng = tmp_path / "spin.apng"
    status, _, err = run(capsys, *FAST, "--patches", str(TEAPOT), "--turntable", "2", "-o", str(apng))
    assert status == 0, err
    with Image.open(apng) as animation:
        assert getattr(animation, "n_frames", 1) == 2


def test_examples_command_lists_the_builtin_scenes(capsys):
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    names = [line.split()[0] for line in out.splitlines() if line and not line.startswith("render one")]
    assert {"demo", "curves"} <= set(names)


def _fail_if_rendering(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("rendering started although the input was invalid")

    monkeypatch.setattr(curvepatch.renderer.output.offscreen.OffscreenRenderer, "__init__", refuse)


def _unwritable_dir(tmp_path) -> Path:
    if os.geteuid() == 0:  # root ignores permission bits; /proc refuses new files for everyone
        return Path("/proc")
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o555)
    return folder


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--example", "nope"], "unknown example 'nope'"),
        (["--example", "dmeo"], "did you mean 'demo'?"),
        (["--width", "0"], "--width: must be at least 1 pixel, got 0"),
        (["--height", "-5"], "--height: must be at least 1 pixel, got -5"),
        (["--width", "40000"], "--width: 40000 px exceeds the limit of 32768 px per side"),
        (["--samples", "3"], "--samples: expected one of 1, 2, 4, 8 samples, got 3"),
        (["-o", "/nonexistent-dir/x.png"], "directory '/nonexistent-dir' does not exist"),
        (["-o", "out.jpg"], "the output is a PNG"),
        (["--turntable", "0"], "--turntable: expected 1 to 10000 frames, got 0"),
        (["--tessellation", "uniform", "--level", "0"], "--level: must be >= 1, got 0"),
        (["--tessellation", "uniform", "--level", "257"], "--level: must be <= 256, got 257"),
        (["--level", "8"], "--level: sets the uniform tessellation level; add --tessellation uniform"),
        (["--turntable", "2", "-o", "spin.bmp"], "a turntable is written as .gif, .webp, .mp4, .apng, .png or DIR/"),
        (["--patches", "/nonexistent/teapot.txt"], "--patches: no such file"),
        (["missing-scene.json"], "no such scene file"),
        (["scene.json", "--example", "demo"], "give only one of SCENE, --example and --patches"),
    ],
)
def test_bad_input_is_one_line_and_exit_2_before_rendering(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    _fail_if_rendering(monkeypatch)
    status, out, err = run(capsys, *argv)
    assert status == 2
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_unknown_example_lists_the_known_ones(capsys, monkeypatch):
    _fail_if_rendering(monkeypatch)
    status, _, err = run(capsys, "--example", "nope")
    assert status == 2 and "known examples: " in err
    listed = err.split("known examples: ")[1].strip().split(", ")
    assert {"demo", "curves"} <= set(listed)


def test_unwritable_output_directory(capsys, tmp_path, monkeypatch):
    _fail_if_rendering(monkeypatch)
    folder = _unwritable_dir(tmp_path)
    status, _, err = run(capsys, "-o", str(folder / "x.png"))
    assert status == 2 and "is not writable" in err


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ('{"objects": [{"type": "circle", "center": [0, NaN], "radius": 1}]}',
         "objects[0].center[1]: expected a finite number, got nan"),
        ('{"objects": [{"type": "bezier", "control_points": [[0, 0, 0], [1, 1]]}]}',
         "objects[0].control_points[1]: expected 3 numbers, got 2"),
        ('{"objects": [{"type": "circle", "centre": [0, 0], "radius": 1}]}',
         "unknown key 'centre' (did you mean 'center'?)"),
        ('{"objects": [', "invalid JSON"),
    ],
)
def test_bad_scene_files(capsys, tmp_path, monkeypatch, content, message):
    _fail_if_rendering(monkeypatch)
    scene = tmp_path / "bad.json"
    scene.write_text(content)
    status, _, err = run(capsys, str(scene), "-o", str(tmp_path / "bad.png"))
    assert status == 2 and message in err and "Traceback" not in err
    assert not (tmp_path / "bad.png").exists()
