"""Object captions (``label``): the scene format, placement under the projected box, and the pixels drawn.

Expected positions come from the orthographic camera's closed form (1 world
unit = 1 pixel here); expected pixels from blending the caption's own mask
(Pillow) over the background in numpy.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from curvepatch.renderer.scene.captions import GAP_EM, PAD, place, rasterize
from curvepatch.renderer.output.offscreen import get_context, render
from curvepatch.renderer.scene.scene import Scene, SceneError
from curvepatch.renderer.scene.styles import PAPER, Background, parse_color

W, H = 160, 120
#: Orthographic, 1 world unit per pixel, the image centre at the world origin.
CAMERA = {"projection": "orthographic", "height": H, "eye": [0, 0, 10], "target": [0, 0, 0]}
RED = (1.0, 0.0, 0.0, 1.0)


@pytest.fixture(scope="module")
def ctx():
    return get_context("egl")


def _scene(label=None, **object_keys) -> Scene:
    obj = {"type": "bezier", "control_points": [[-40, 10], [0, 50], [40, 10]],
           "style": {"color": "black", "width": 2}, **object_keys}
    if label is not None:
        obj["label"] = label
    return Scene.from_json({"objects": [obj], "camera": CAMERA, "background": "white"})


# -- the scene format -----------------------------------------------------------------------------------------

def test_labels_round_trip_in_both_forms(tmp_path):
    scene = Scene.from_json({"objects": [
        {"type": "circle", "center": [0, 0], "radius": 1, "label": "NURBS circle"},
        {"type": "circle", "center": [3, 0], "radius": 1,
         "label": {"text": "two\nlines", "color": "crimson", "size": 20}},
        {"type": "circle", "center": [6, 0], "radius": 1},
    ]})
    first, second, third = (o.label for o in scene.objects)
    assert (first.text, first.color, first.size) == ("NURBS circle", None, 14.0)
    assert (second.text, second.color, second.size) == ("two\nlines", parse_color("crimson", "c"), 20.0)
    assert third is None
    path = tmp_path / "labels.json"
    scene.save(path)
    saved = json.loads(path.read_text())["objects"]
    assert saved[0]["label"] == "NURBS circle"
    assert saved[1]["label"] == {"text": "two\nlines", "color": "crimson", "size": 20}
    assert "label" not in saved[2]
    assert [o.label for o in Scene.load(path).objects] == [first, second, third]


@pytest.mark.parametrize(("label", "message"), [
    ("", "objects[0].label: expected the caption's text, got an empty string"),
    (42, "objects[0].label: expected the caption's text or {\"text\", \"color\", \"size\"}, got a number"),
    ({"txt": "a"}, "objects[0].label.txt: unknown key 'txt' (did you mean 'text'?)"),
    ({"size": 12}, "objects[0].label: missing required key 'text'"),
    ({"text": "a", "size": 200}, "objects[0].label.size: must be <= 96.0, got 200.0"),
    ("x" * 201, "objects[0].label: a caption has at most 200 characters, got 201"),
])
def test_bad_labels_name_the_json_path(label, message):
    with pytest.raises(SceneError) as caught:
        _scene(label)
    assert message in str(caught.value)


def test_default_text_colour_reads_on_the_background():
    label = _scene("a").objects[0].label
    dark, light = label.color_on(Background(type="solid", top=(0.1, 0.1, 0.12, 1.0), bottom=(0.1, 0.1, 0.12, 1.0))), \
        label.color_on(PAPER)
    assert min(dark[:3]) > 0.8 and max(light[:3]) < 0.4
    assert _scene({"text": "a", "color": "crimson"}).objects[0].label.color_on(PAPER) == parse_color("crimson", "c")


# -- placement (no GL) ----------------------------------------------------------------------------------------

def test_caption_is_centred_under_the_projected_box():
    scene = _scene({"text": "cubic Bezier", "size": 16}, transform={"translate": [10, -20]})
    obj = scene.objects[0]
    camera = scene.resolve_camera(W, H)
    caption = place(obj.label, obj.sample_points(), camera, (W, H), scene.background)
    mask = rasterize("cubic Bezier", 16)
    assert caption.mask is mask
    # The curve spans x in [-40, 40] + 10, its lowest points are the end points at y = 10 - 20 = -10:
    # pixel column x + W/2, row H/2 - y.
    centre_column, bottom_row = 10 + W / 2, H / 2 + 10
    assert abs(caption.x + mask.shape[1] / 2 - centre_column) <= 0.5
    assert abs(caption.y + PAD - (bottom_row + GAP_EM * 16)) <= 0.5
    assert caption.color == obj.label.color_on(scene.background)


def test_rasterized_text_grows_with_its_length_size_and_lines():
    short, long_, big, two_lines = (rasterize(t, s) for t, s in (("ab", 14), ("abab", 14), ("ab", 28), ("ab\nab", 14)))
    assert short.dtype == np.uint8 and short.max() == 255 and short.min() == 0
    assert long_.shape[1] > short.shape[1] + 5 and big.shape[0] > short.shape[0] + 5
    assert two_lines.shape[0] > short.shape[0] + 8 and abs(two_lines.shape[1] - short.shape[1]) <= 2
    # The margin stays empty: anti-aliased edges are never cut off.
    assert not short[:PAD].any() and not short[-PAD:].any() and not short[:, :PAD].any() and not short[:, -PAD:].any()


# -- drawn pixels ---------------------------------------------------------------------------------------------

def test_the_caption_is_drawn_over_the_background_in_its_colour(ctx):
    """The caption's pixels are the label colour blended over white by the mask's coverage, in every
    pipeline and in a tiled render; outside the caption the image is the unlabelled one."""
    label = {"text": "cubic Bezier", "color": [1, 0, 0], "size": 16}
    scene = _scene(label, transform={"translate": [10, -20]})
    obj = scene.objects[0]
    caption = place(obj.label, obj.sample_points(), scene.resolve_camera(W, H), (W, H), scene.background)
    rows, columns = caption.mask.shape
    region = (slice(caption.y, caption.y + rows), slice(caption.x, caption.x + columns))
    coverage = caption.mask.astype(np.float64)[..., None] / 255.0
    expected = np.round(255.0 * (coverage * np.array(RED[:3]) + (1.0 - coverage))).astype(int)
    for pipeline in ("tessellation", "compute", "cpu"):
        image = render(scene, W, H, samples=4, pipeline=pipeline, ctx=ctx)
        plain = render(_scene(None, transform={"translate": [10, -20]}), W, H, samples=4, pipeline=pipeline, ctx=ctx)
        drawn = image[region][..., :3].astype(int)
        assert np.abs(drawn - expected).max() <= 2, pipeline
        outside = np.ones((H, W), dtype=bool)
        outside[region] = False
        np.testing.assert_array_equal(image[outside], plain[outside])
    tiled = render(scene, W, H, samples=4, ctx=ctx, tile_size=48)  # the caption straddles tile borders
    assert np.abs(tiled[region][..., :3].astype(int) - expected).max() <= 2


def test_overlapping_captions_blend_in_object_order(ctx):
    """Two objects in one place: the second caption is blended over the first, each with its own mask."""
    curve = {"type": "bezier", "control_points": [[-40, 10], [0, 50], [40, 10]], "style": {"color": "black"}}
    scene = Scene.from_json({"objects": [{**curve, "label": {"text": "iiii", "color": [1, 0, 0]}},
                                         {**curve, "label": {"text": "WWWW", "color": [0, 0, 1]}}],
                             "camera": CAMERA, "background": "white"})
    image = render(scene, W, H, samples=1, pipeline="cpu", ctx=ctx).astype(np.float64)
    camera = scene.resolve_camera(W, H)
    first, second = (place(o.label, o.sample_points(), camera, (W, H), scene.background) for o in scene.objects)
    expected = np.full((H, W, 3), 255.0)
    for caption, rgb in ((first, (255.0, 0.0, 0.0)), (second, (0.0, 0.0, 255.0))):
        rows, columns = caption.mask.shape
        region = (slice(caption.y, caption.y + rows), slice(caption.x, caption.x + columns))
        a = caption.mask.astype(np.float64)[..., None] / 255.0
        expected[region] = a * np.array(rgb) + (1.0 - a) * expected[region]
    both = (slice(min(first.y, second.y), max(first.y + first.mask.shape[0], second.y + second.mask.shape[0])),
            slice(min(first.x, second.x), max(first.x + first.mask.shape[1], second.x + second.mask.shape[1])))
    assert np.abs(image[both][..., :3] - np.round(expected[both])).max() <= 3
    assert (image[both][..., 0] < 100).any() and (image[both][..., 2] < 100).any()  # both texts show


def test_a_caption_follows_its_object_when_it_is_edited(ctx):
    scene = _scene({"text": "moved", "color": [1, 0, 0]})
    before = render(scene, W, H, samples=1, pipeline="cpu", ctx=ctx)
    scene.objects[0].update(control_points=[[-40, -30], [0, 10], [40, -30]])  # 40 units (pixels) lower
    after = render(scene, W, H, samples=1, pipeline="cpu", ctx=ctx)

    def red_rows(image):
        red = (image[..., 0] > 200) & (image[..., 1] < 80)
        return np.nonzero(red.any(axis=1))[0]

    assert red_rows(before).size > 5
    assert red_rows(after).min() - red_rows(before).min() == 40
