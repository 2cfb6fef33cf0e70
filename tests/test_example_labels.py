"""The example scenes label what they show and fit their cells: captions render, sit on free background, never
overlap each other or the legend, and every curve that shares a cell with others has a key in its colour."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from curvepatch import renderer
from curvepatch.renderer.output.offscreen import OffscreenRenderer
from curvepatch.renderer.scene import legend
from curvepatch.renderer.scene.builtin import load_example
from curvepatch.renderer.scene.captions import boxes_overlap, place

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = {
    "curves": lambda: load_example("curves"),
    "demo": lambda: load_example("demo"),
    "lecture-figures": lambda: renderer.Scene.load(ROOT / "examples" / "lecture-figures.json"),
    "gallery-3d": lambda: renderer.Scene.load(ROOT / "examples" / "gallery-3d.json"),
    "curvature": lambda: renderer.Scene.load(ROOT / "examples" / "curvature.json"),
}
#: Curves drawn together in one cell, told apart by a key: object name pattern -> its key's name.
SHARED_CELLS = {r"rational (w1 = .*)": r"key: \1", r"Catmull-Rom, (.*)": r"key: Catmull-Rom \1",
                r"Bernstein basis (.*)": None, r"Hermite basis (h\d\d)": r"key: Hermite \1"}


def _size(scene):
    """The example's own image size (captions have a fixed size in pixels: the layout is made for it)."""
    return scene.settings.width, scene.settings.height


def _captions(scene, size):
    """(object, whole-image box (x, y, w, h) top-left origin) of every caption, and the legend's panel box."""
    with OffscreenRenderer(scene, *size, samples=1) as offscreen:
        drawer = offscreen.renderer
        drawer.sync()
        camera = offscreen.camera()
        boxes = []
        for item in drawer._items:
            if item.obj.visible and item.caption_points is not None:
                caption = place(item.obj.label, item.caption_points, camera, size, scene.background)
                boxes.append((item.obj, (caption.x, caption.y, caption.mask.shape[1], caption.mask.shape[0])))
        return boxes, legend.panel_box(drawer.legend_pieces(size)), camera


@pytest.fixture(scope="module", params=list(EXAMPLES))
def example(request):
    scene = EXAMPLES[request.param]()
    size = _size(scene)
    boxes, panel, camera = _captions(scene, size)
    labelled = np.asarray(renderer.render(scene, *size, samples=1)).astype(np.int64)
    for obj in scene.objects:
        obj.label = None
    spec, scene.legend = scene.legend, None
    bare = np.asarray(renderer.render(scene, *size, samples=1, camera=camera)).astype(np.int64)
    for obj in scene.objects:
        obj.visible = False
    background = np.asarray(renderer.render(scene, *size, samples=1, camera=camera)).astype(np.int64)
    return request.param, size, boxes, panel, labelled, bare, background, spec


def test_every_caption_renders_inside_the_image(example):
    name, (width, height), boxes, _, labelled, bare, _, _ = example
    assert len(boxes) >= (2 if name == "curvature" else 8), f"{name}: expected a caption per figure"
    for obj, (x, y, w, h) in boxes:
        assert 0 <= x and 0 <= y and x + w <= width and y + h <= height, f"{name}: {obj.name}'s caption leaves the image"
        drawn = np.abs(labelled[y:y + h, x:x + w, :3] - bare[y:y + h, x:x + w, :3]).max(axis=-1)
        assert np.count_nonzero(drawn > 60) > 10, f"{name}: {obj.name}'s caption draws no text"


def test_captions_sit_on_free_background_and_never_overlap(example):
    name, _, boxes, panel, _, bare, background, _ = example
    for index, (obj, box) in enumerate(boxes):
        x, y, w, h = box
        covered = np.abs(bare[y:y + h, x:x + w, :3] - background[y:y + h, x:x + w, :3]).max(axis=-1) > 24
        assert covered.mean() < 0.02, f"{name}: {obj.name}'s caption lies on drawn geometry ({covered.mean():.0%})"
        for other, other_box in boxes[index + 1:]:
            assert not boxes_overlap(box, other_box), f"{name}: the captions of {obj.name} and {other.name} overlap"
        if panel is not None:
            assert not boxes_overlap(box, panel), f"{name}: {obj.name}'s caption is under the legend"


def test_the_legend_is_on_where_the_shadings_need_it(example):
    name, _, _, panel, labelled, bare, background, spec = example
    shaded = any(o.category == "surface" and o.style.shading in legend.LEGEND_SHADINGS for o in EXAMPLES[name]().objects)
    assert (spec is not None) == shaded and (panel is not None) == shaded
    if panel is not None:
        x, y, w, h = panel
        under = np.abs(bare[y:y + h, x:x + w, :3] - background[y:y + h, x:x + w, :3]).max(axis=-1) > 24
        assert under.mean() < 0.02, f"{name}: the legend covers geometry"


@pytest.mark.parametrize("name", ["curves", "lecture-figures"])
def test_curves_that_share_a_cell_have_a_key_in_their_colour(name):
    scene = EXAMPLES[name]()
    by_name = {o.name: o for o in scene.objects}
    checked = 0
    for obj in scene.objects:
        for pattern, key in SHARED_CELLS.items():
            match = re.fullmatch(pattern, obj.name or "")
            if match is None or (key is None and name != "lecture-figures"):
                continue
            keys = [k for k in scene.objects if (k.name or "").startswith("key: ") and k.label is not None
                    and np.allclose(k.style.color, obj.style.color)] if key is None else [by_name[match.expand(key)]]
            assert keys and keys[0].label.color is not None, f"{name}: {obj.name} has no key"
            assert np.allclose(keys[0].label.color, obj.style.color) and np.allclose(keys[0].style.color, obj.style.color)
            checked += 1
    assert checked >= 8
