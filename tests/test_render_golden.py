"""Golden images: small renders on Mesa llvmpipe compared with committed PNGs.

Metric (tests/_render_images.py): at most 0.5 % of pixels differ by more
than 16/255 and the mean absolute difference is at most 1/255. A failing
test writes ``NAME.actual.png`` and ``NAME.diff.png`` (red: pixels over the
threshold) next to ``tests/golden/NAME.png``.

Regenerate after an intended change of the look (then look at the PNGs
before committing them):

    CURVEPATCH_REGENERATE_GOLDEN=1 .venv/bin/python -m pytest tests/test_render_golden.py
"""

from __future__ import annotations

import os

import pytest

from curvepatch.renderer.output.images import save_png
from curvepatch.renderer.output.offscreen import get_context, render
from curvepatch.renderer.scene.scene import Scene

from ._render_images import GOLDEN_DIR, REGENERATE_ENV, compare, diff_image, read_png

SIZE = (256, 256)
SCENES = sorted(p.stem for p in GOLDEN_DIR.glob("*.json"))


@pytest.mark.parametrize("name", SCENES)
def test_golden_image(name):
    scene = Scene.load(GOLDEN_DIR / f"{name}.json")
    image = render(scene, *SIZE, samples=4, pipeline="tessellation", ctx=get_context("egl"))
    golden = GOLDEN_DIR / f"{name}.png"
    if os.environ.get(REGENERATE_ENV):
        save_png(image, golden)
    expected = read_png(golden)
    result = compare(image, expected)
    if not result.ok:
        save_png(image, GOLDEN_DIR / f"{name}.actual.png")
        save_png(diff_image(image, expected), GOLDEN_DIR / f"{name}.diff.png")
    assert result.ok, f"{name}: {result} (wrote {name}.actual.png and {name}.diff.png in tests/golden/)"


def test_every_golden_scene_has_an_image():
    assert SCENES, "no golden scenes"
    assert all((GOLDEN_DIR / f"{name}.png").is_file() for name in SCENES)
