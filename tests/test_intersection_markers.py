"""Intersection markers from the scene (``style.intersections`` on a group of 2D curves): found on the CPU
with Curve.intersections / self_intersections, drawn as point markers by every pipeline."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from curvepatch.renderer.output.offscreen import get_context, render
from curvepatch.renderer.scene.overlays import curve_overlays, intersection_points
from curvepatch.renderer.scene.scene import Scene, SceneError

PIPELINES = ("tessellation", "compute", "cpu")
W, H = 240, 200
MARKER = "#00c000"
HALF = math.sqrt(3.0) / 2.0  # unit circles at x = -1/2 and x = +1/2 cross at (0, +-sqrt(3)/2)


def circles(marked=True, transform_second=None) -> Scene:
    style = {"color": "#2040ff", "intersections": {"color": MARKER, "size": 11}} if marked else {"color": "#2040ff"}
    second = {"type": "circle", "center": [0.5, 0], "radius": 1, "style": dict(style, color="#ff4020")}
    if transform_second is not None:
        second["transform"] = transform_second
    return Scene.from_json({"background": "#ffffff", "objects": [
        {"type": "circle", "center": [-0.5, 0], "radius": 1, "style": style}, second]})


@pytest.fixture(scope="module")
def ctx():
    return get_context("egl")


def is_marker(pixels: np.ndarray) -> np.ndarray:
    rgb = pixels[..., :3].astype(int)
    return (rgb[..., 1] > 150) & (rgb[..., 0] < 80) & (rgb[..., 2] < 80)


def test_markers_sit_at_the_exact_crossings_of_two_circles():
    scene = circles()
    for obj in scene.objects:
        points = intersection_points(obj, [o for o in scene.objects if o is not obj])
        order = np.argsort(points[:, 1])
        np.testing.assert_allclose(points[order], [[0, -HALF, 0], [0, HALF, 0]], atol=1e-12)
    # The four quarter arcs of one circle join end to end: the joins are not crossings.
    assert intersection_points(scene.objects[0]).shape == (0, 3)
    assert curve_overlays(circles(marked=False).objects[0], scene).points == []


def test_a_self_intersecting_curve_marks_its_loop():
    # x = t^2 - 1, y = t^3 - t crosses itself at the origin (t = -1 and t = 1): as a Bezier on [-2, 2] -> [0, 1].
    scene = Scene.from_json({"objects": [{"type": "bezier", "style": {"intersections": True},
                                          "control_points": [[3, -6], [-7 / 3, 26 / 3], [-7 / 3, -26 / 3], [3, 6]]}]})
    points = intersection_points(scene.objects[0])
    assert points.shape[0] == 1
    curve = scene.objects[0].curves()[0]
    np.testing.assert_allclose(points[0, :2], curve.evaluate(0.25), atol=1e-10)
    np.testing.assert_allclose(points[0, :2], curve.evaluate(0.75), atol=1e-10)


@pytest.mark.parametrize("pipeline", PIPELINES)
def test_every_pipeline_draws_the_markers_at_the_crossings(ctx, pipeline):
    scene = circles()
    camera = scene.resolve_camera(W, H)
    image = render(scene, W, H, samples=4, pipeline=pipeline, ctx=ctx)
    plain = render(circles(marked=False), W, H, samples=4, pipeline=pipeline, ctx=ctx)
    crossings = camera.project(np.array([[0.0, HALF, 0.0], [0.0, -HALF, 0.0]]), W, H)
    for x, y, _ in crossings:
        row, col = int(round(y - 0.5)), int(round(x - 0.5))
        patch = image[row - 1:row + 2, col - 1:col + 2]
        assert is_marker(patch).all(), f"{pipeline}: no marker at pixel ({x:.1f}, {y:.1f})"
        assert not is_marker(plain[row - 1:row + 2, col - 1:col + 2]).any()
    # Nothing else is marked: the marker pixels are all within the dots' radius of the two crossings.
    ys, xs = np.nonzero(is_marker(image))
    nearest = np.min(np.hypot(xs[:, None] + 0.5 - crossings[None, :, 0], ys[:, None] + 0.5 - crossings[None, :, 1]),
                     axis=1)
    assert xs.size > 0 and nearest.max() <= 8.0


def test_bad_groups_are_refused_with_the_field_named(ctx):
    with pytest.raises(SceneError, match="different transform"):
        render(circles(transform_second={"translate": [0.1, 0]}), W, H, pipeline="cpu", ctx=ctx)
    scene = Scene.from_json({"objects": [{"type": "bezier", "style": {"intersections": True},
                                          "control_points": [[0, 0, 0], [1, 1, 1], [2, 0, 0]]}]})
    with pytest.raises(SceneError, match=r"objects\[0\]\.style\.intersections: .*2D"):
        render(scene, W, H, pipeline="cpu", ctx=ctx)
    with pytest.raises(SceneError, match="intersections"):
        Scene.from_json({"objects": [{"type": "circle", "center": [0, 0], "radius": 1,
                                      "style": {"intersections": {"size": "big"}}}]})


def test_the_documented_example_marks_the_circles_and_the_loop():
    text = (Path(__file__).resolve().parents[1] / "docs" / "scene-format.md").read_text(encoding="utf-8")
    section = text.split("### Intersection markers", 1)[1]
    scene = Scene.from_json(json.loads(section.split("```json\n", 1)[1].split("```", 1)[0]))
    group = scene.objects
    found = [intersection_points(obj, [o for o in group if o is not obj]) for obj in group]
    for expected in ([0, HALF, 0], [0, -HALF, 0]):
        assert any(np.min(np.linalg.norm(points - expected, axis=1)) < 1e-12 for points in found[:2])
    assert np.min(np.linalg.norm(found[2], axis=1)) < 1e-9  # the loop's own crossing at the origin
