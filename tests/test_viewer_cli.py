"""``curvepatch view`` as a command: scripted frames under Xvfb, and the exit-2 errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from curvepatch.renderer.output.offscreen import render
from curvepatch.renderer.scene.scene import Scene

from ._render_images import compare, read_png

REPO = Path(__file__).resolve().parents[1]

SCENE = {
    "version": 1,
    "objects": [
        {"type": "bezier", "control_points": [[0, 0], [1, 2], [3, 2], [4, 0]], "style": {"control_points": True}},
        {"type": "circle", "center": [2, 0.5], "radius": 0.75},
    ],
}


def curvepatch(*args, env=None, cwd=None) -> subprocess.CompletedProcess:
    environment = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    environment.update(env or {})
    environment["PYTHONPATH"] = str(REPO) + os.pathsep + environment.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "curvepatch.renderer.cli", "view", *args], capture_output=True, text=True,
                          env=environment, cwd=cwd or REPO, timeout=120)


def test_frames_and_screenshot_under_xvfb_match_render(xvfb_display, tmp_path):
    scene_path = tmp_path / "scene.json"
    scene_path.write_text(json.dumps(SCENE))
    shot = tmp_path / "shot.png"
    result = curvepatch(str(scene_path), "--frames", "3", "--screenshot", str(shot), "--width", "200",
                        "--height", "150", env={"DISPLAY": xvfb_display})
    assert result.returncode == 0, result.stderr
    assert "3 frames at 200x150" in result.stdout and str(shot) in result.stdout
    image = read_png(shot)
    assert image.shape == (150, 200, 4)
    comparison = compare(image, render(Scene.load(scene_path), 200, 150, backend="egl"))
    assert comparison.ok, str(comparison)


def test_no_display_says_what_to_do_and_exits_2(tmp_path):
    scene_path = tmp_path / "scene.json"
    scene_path.write_text(json.dumps(SCENE))
    result = curvepatch(str(scene_path))
    assert result.returncode == 2
    assert "no display" in result.stderr and "curvepatch render" in result.stderr and "xvfb-run" in result.stderr
    assert "Traceback" not in result.stderr
    # A display that does not exist: the same advice, with GLFW's reason.
    result = curvepatch(str(scene_path), env={"DISPLAY": ":4242"})
    assert result.returncode == 2
    assert "curvepatch render" in result.stderr and "xvfb-run" in result.stderr and "Traceback" not in result.stderr


def test_bad_input_exits_2_with_the_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1, "objects": [{"type": "bezier", "control_points": [[0, 0], [1]]}]}')
    result = curvepatch(str(bad))
    assert result.returncode == 2
    assert "objects[0].control_points[1]" in result.stderr and "Traceback" not in result.stderr
    result = curvepatch(str(tmp_path / "missing.json"))
    assert result.returncode == 2 and "no such scene file" in result.stderr
    result = curvepatch("--example", "nosuch")
    assert result.returncode == 2 and "unknown example" in result.stderr
    result = curvepatch(str(bad), "--example", "curves")
    assert result.returncode == 2 and "only one of" in result.stderr
    result = curvepatch("--patches", str(bad), "--screenshot", str(tmp_path / "missing" / "x.png"))
    assert result.returncode == 2 and "does not exist" in result.stderr
