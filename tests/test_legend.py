"""The scene legend: colour bars with value ranges for curvature and zebra shading (renderer.scene.legend)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from curvepatch import renderer
from curvepatch.renderer.pipelines.surface_curvature import SAMPLES, patch_curvature
from curvepatch.renderer.scene import legend
from curvepatch.renderer.scene.fields import SceneError

ROOT = Path(__file__).resolve().parents[1]
BUMP = {"type": "bspline_surface", "name": "bump",
        "control_net": [[[x, y, 1.2 if (x, y) == (1, 1) else 0.0] for y in (0, 0.5, 1, 1.5, 2)] for x in (0, 0.5, 1, 1.5, 2)],
        "knots_u": [0, 0, 0, 0, 0.5, 1, 1, 1, 1], "knots_v": [0, 0, 0, 0, 0.5, 1, 1, 1, 1],
        "style": {"shading": "curvature", "curvature_kind": "gaussian"}}
SIZE = (360, 240)


def _cpu_reference(obj) -> float:
    """The 95th percentile of |curvature| over the 9 x 9 grid of every patch, computed here from the patches."""
    u, v = np.meshgrid(SAMPLES, SAMPLES, indexing="ij")
    values = []
    for patch in obj.geometry.to_bezier():
        value, ok = patch_curvature(patch, u, v, obj.style.curvature_kind)
        values.append(np.abs(value[ok]))
    return float(np.percentile(np.concatenate(values), 95))


def _render(scene, **options):
    return np.asarray(renderer.render(scene, width=SIZE[0], height=SIZE[1], **options)).astype(np.int64)


def _pieces(scene):
    from curvepatch.renderer.output.offscreen import OffscreenRenderer

    with OffscreenRenderer(scene, *SIZE, samples=1) as offscreen:
        offscreen.renderer.sync()
        return offscreen.renderer.legend_pieces(SIZE)


@pytest.mark.parametrize("kind", ["gaussian", "mean"])
def test_the_legend_range_is_the_curvature_range_computed_on_the_cpu(kind):
    scene = renderer.Scene([{**BUMP, "style": {**BUMP["style"], "curvature_kind": kind}}], legend=True)
    from curvepatch.renderer.pipelines.surface_curvature import curvature_reference

    entry = legend.entry_for(scene.objects[0], curvature_reference(scene.objects[0]))
    expected = _cpu_reference(scene.objects[0])
    assert expected > 0
    assert entry.low == pytest.approx(-expected, rel=1e-12) and entry.high == pytest.approx(expected, rel=1e-12)
    assert entry.ticks()[0][1] == f"{-expected:+.3g}" and entry.ticks()[2][1] == f"{expected:+.3g}"
    assert ("Gaussian curvature K (1/length^2)" if kind == "gaussian" else "mean curvature H (1/length)") in entry.title


def test_an_explicit_curvature_scale_is_the_range():
    scene = renderer.Scene([{**BUMP, "style": {"shading": "curvature", "curvature_scale": 2.5}}])
    from curvepatch.renderer.pipelines.surface_curvature import curvature_reference

    entry = legend.entry_for(scene.objects[0], curvature_reference(scene.objects[0]))
    assert (entry.low, entry.high) == (-2.5, 2.5)


def test_the_ramp_is_the_shaders_ramp():
    source = (ROOT / "shaders" / "render" / "curvature.glsl").read_text(encoding="utf-8")
    for name, value in (("cool", legend.RAMP_COOL), ("middle", legend.RAMP_MIDDLE), ("warm", legend.RAMP_WARM)):
        found = re.search(rf"vec3 {name} = vec3\(([^)]*)\)", source).group(1)
        assert tuple(float(x) for x in found.split(",")) == value
    assert np.allclose(legend.diverging_ramp([-1.0, 0.0, 1.0, 7.0]),
                       [legend.RAMP_COOL, legend.RAMP_MIDDLE, legend.RAMP_WARM, legend.RAMP_WARM])
    frag = (ROOT / "shaders" / "render" / "surface.frag").read_text(encoding="utf-8")
    assert f"mix(vec3({legend.ZEBRA_DARK}), vec3({legend.ZEBRA_LIGHT}), stripe)" in frag


def test_a_zebra_entry_has_its_stripes_over_the_elevation():
    scene = renderer.Scene([{"type": "torus", "name": "torus", "style": {"shading": "zebra", "zebra_stripes": 7}}])
    entry = legend.entry_for(scene.objects[0], 1.0)
    assert (entry.low, entry.high, entry.unit) == (-90.0, 90.0, "°")
    light = entry.colors(1400)[:, 0] > 0.5
    assert np.count_nonzero(light[1:] & ~light[:-1]) + int(light[0]) == 7  # seven light stripes


def test_phong_surfaces_and_curves_get_no_entry_and_entries_are_listed_once():
    scene = renderer.Scene([{"type": "sphere"}, {"type": "bezier", "control_points": [[0, 0], [1, 1]]},
                            {"type": "torus", "style": {"shading": "zebra"}},
                            {"type": "torus", "style": {"shading": "zebra"}}])
    assert [legend.entry_for(o, 1.0) is None for o in scene.objects] == [True, True, False, False]
    assert len(legend.entries((o, 1.0) for o in scene.objects)) == 1


def test_the_legend_is_drawn_where_it_is_laid_out():
    scene = renderer.Scene([{**BUMP, "transform": {"translate": [0, 0, 0]}}], legend={"position": "bottom-left"},
                           camera={"azimuth_deg": 20, "elevation_deg": 30}, background={"type": "solid", "color": "white"})
    with_legend = _render(scene, samples=4)
    pieces = _pieces(scene)
    scene.legend = None
    without = _render(scene, samples=4)
    x, y, w, h = legend.panel_box(pieces)
    assert x < SIZE[0] / 2 and y + h > SIZE[1] / 2  # bottom left
    outside = np.ones(with_legend.shape[:2], bool)
    outside[y:y + h, x:x + w] = False
    assert np.array_equal(with_legend[outside], without[outside])  # the legend draws only inside its panel
    bar = [p for p in pieces[1:] if p.mask.shape[0] > 3 and np.all(p.mask == 255) and p.color[:3] != pieces[-1].color[:3]]
    assert len(bar) > 20
    for piece in (bar[0], bar[len(bar) // 2], bar[-1]):  # the bar's colours, both ends and the middle
        cy, cx = piece.y + piece.mask.shape[0] // 2, piece.x + piece.mask.shape[1] // 2
        assert np.abs(with_legend[cy, cx, :3] - np.round(np.asarray(piece.color[:3]) * 255)).max() <= 2
    assert np.allclose(bar[0].color[:3], legend.RAMP_COOL, atol=2 / 255)
    assert np.allclose(bar[-1].color[:3], legend.RAMP_WARM, atol=2 / 255)
    texts = [p for p in pieces[1:] if not np.all(p.mask == 255)]
    assert len(texts) == 4  # the title and three tick labels
    for piece in texts:  # every text piece darkens pixels in its box
        box = with_legend[piece.y:piece.y + piece.mask.shape[0], piece.x:piece.x + piece.mask.shape[1], :3]
        assert (box.min(axis=-1) < 120).any()


def test_a_tiled_render_draws_the_same_legend():
    scene = renderer.Scene([BUMP], legend=True)
    untiled = _render(scene, samples=1)
    tiled = _render(scene, samples=1, tile_size=100)
    assert np.abs(untiled - tiled).max() <= 2


def test_the_scene_file_key():
    text = '{"legend": %s, "objects": [{"type": "torus", "style": {"shading": "zebra"}}]}'
    assert renderer.Scene.loads(text % "true").legend == legend.Legend()
    assert renderer.Scene.loads(text % "false").legend is None
    assert renderer.Scene.loads(text % '{"text_size": 16}').to_json()["legend"] == {"text_size": 16}
    assert "legend" not in renderer.Scene.loads('{"objects": []}').to_json()
    scene = renderer.Scene.loads('{"objects": []}')
    scene.legend = legend.Legend("bottom-left")
    assert scene.to_json()["legend"] == {"position": "bottom-left"}
    with pytest.raises(SceneError, match=r"legend: expected true, false or"):
        renderer.Scene.loads(text % '"yes"')
    with pytest.raises(SceneError, match=r"legend\.position: .*top-right"):
        renderer.Scene.loads(text % '{"position": "middle"}')
