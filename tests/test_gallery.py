"""``curvepatch curves``: files, PNG validity, and the drawn cycloid against its closed form."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from curvepatch.renderer.output import figures as gallery
from curvepatch.renderer.cli.main import main

EXPECTED = [
    "cycloid",
    "hermite",
    "bezier-quadratic",
    "bezier-cubic",
    "bezier-quintic",
    "rational-quadratic",
    "sampling",
]
BLUE = np.array([0x2F, 0x6F, 0xDF], dtype=np.float64)  # the palette's "blue", the cycloid's colour
WHITE = np.array([255.0, 255.0, 255.0])


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Run the command once into a folder that does not exist yet (two levels deep)."""
    out = tmp_path_factory.mktemp("gallery") / "new" / "curves"
    captured = subprocess.run(
        [sys.executable, "-m", "curvepatch.renderer.cli", "curves", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert captured.returncode == 0, captured.stderr
    return out, captured.stdout


def test_every_figure_is_written_and_reported(written):
    out, stdout = written
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([f"{n}.png" for n in EXPECTED] + ["index.html", "index.json"])  # no temp leftovers
    for name in EXPECTED + ["index"]:
        assert f"wrote {out / name}" in stdout
    html = (out / "index.html").read_text()
    assert all(f'src="{n}.png"' in html for n in EXPECTED)
    index = json.loads((out / "index.json").read_text())
    assert [entry["file"] for entry in index] == [f"{n}.png" for n in EXPECTED]


@pytest.mark.parametrize("name", EXPECTED)
def test_pngs_are_valid_sized_and_not_blank(written, name):
    out, _ = written
    path = out / f"{name}.png"
    with Image.open(path) as image:
        image.verify()
    with Image.open(path) as image:
        assert image.format == "PNG" and image.size == gallery.FIGURE_SIZE
        pixels = np.asarray(image.convert("RGB"), dtype=np.int16)
    inked = np.any(pixels < 245, axis=2)
    assert 0.005 < inked.mean() < 0.5  # drawn on, yet mostly white background
    # anti-aliased: edges produce many intermediate shades, not a handful of flat colours
    packed = (pixels[..., 0].astype(np.int32) << 16) | (pixels[..., 1].astype(np.int32) << 8) | pixels[..., 2]
    assert np.unique(packed).size > 200
    # something coloured (saturated) is drawn, not only text
    saturation = pixels.max(axis=2) - pixels.min(axis=2)
    assert np.sum(saturation > 80) > 500


def _blue_mask(pixels: np.ndarray) -> np.ndarray:
    """Pixels that are the curve blue blended with white, at least half blue."""
    towards = WHITE - pixels
    direction = WHITE - BLUE
    alpha = towards @ direction / (direction @ direction)
    residual = np.linalg.norm(towards - alpha[..., None] * direction, axis=-1)
    return (alpha >= 0.5) & (residual <= 25.0)


def test_cycloid_pixels_lie_on_the_closed_form_curve(written):
    out, _ = written
    pixels = np.asarray(Image.open(out / "cycloid.png").convert("RGB"), dtype=np.float64)
    view = json.loads((out / "index.json").read_text())[0]["panels"][0]
    scale, (ox, oy) = view["scale"], view["offset"]
    # the lecture's cycloid, computed here directly (not through geometry), projected to pixels
    t = np.linspace(0.0, 2 * np.pi, 6001)
    curve_px = np.stack([ox + scale * (t - np.sin(t)), oy - scale * (1 - np.cos(t))], axis=1)

    rows, cols = np.nonzero(_blue_mask(pixels))
    centres = np.stack([cols + 0.5, rows + 0.5], axis=1)
    assert centres.shape[0] > 1000
    # 1. every blue pixel is within the stroke half-width (1.5 px) plus anti-aliasing of the curve
    nearest = np.array([np.min(np.hypot(*(curve_px - c).T)) for c in centres[::3]])
    assert nearest.max() < 2.5
    # 2. the whole curve is drawn: every projected curve point has a blue pixel close by
    coverage = np.array([np.min(np.hypot(*(centres - p).T)) for p in curve_px[::20]])
    assert coverage.max() < 1.5
    # 3. the map in index.json agrees with the image itself: the blue extent spans x in [0, 2 pi]
    width_px = centres[:, 0].max() - centres[:, 0].min()
    assert width_px == pytest.approx(2 * np.pi * scale, abs=4.0)
    # tangent arrows (crimson) are present
    crimson = np.linalg.norm(pixels - np.array([0xD9, 0x43, 0x5A]), axis=-1) < 30
    assert crimson.sum() > 300


def test_output_that_is_a_file_is_a_clear_error(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    assert main(["curves", "--out", str(target)]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err
    assert main(["curves", "--out", str(target / "sub")]) == 2
    assert "cannot create the folder" in capsys.readouterr().err


def test_unwritable_output_fails_before_drawing(tmp_path, monkeypatch, capsys):
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    def must_not_draw(*args, **kwargs):
        raise AssertionError("drew a figure into an unwritable folder")

    monkeypatch.setattr(gallery.tempfile, "mkstemp", refuse)
    monkeypatch.setattr(gallery, "render_figure", must_not_draw)
    assert main(["curves", "--out", str(tmp_path / "out")]) == 2
    assert "the folder is not writable (Permission denied)" in capsys.readouterr().err
    assert list((tmp_path / "out").iterdir()) == []


def test_configuring_the_command_imports_nothing_heavy():
    code = (
        "import argparse, sys, curvepatch.renderer.cli.curves as c; c.configure(argparse.ArgumentParser()); "
        "heavy = [m for m in ('moderngl', 'PIL', 'glfw', 'curvepatch.geometry', 'numpy') if m in sys.modules]; "
        "sys.exit(1 if heavy else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code], cwd=Path(__file__).parent.parent, timeout=60).returncode == 0
