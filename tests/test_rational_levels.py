"""Exact tessellation levels for rational nets of every weight sign.

A rational quadratic ``[1, w, 1]`` has the denominator ``w(t) = 1 - 2 (1 - w) t (1 - t)``, at least
``(1 + w) / 2 > 0`` for ``w > -1``: with ``w <= 0`` the net's smallest weight bounds nothing, and the control
stages take the lower bound of ``|w|`` uploaded with the net (``lib/tess_levels.glsl`` ``level_net``). The
three pipelines then draw the same image, and the tessellation stage's own vertices (captured) lie within
the tolerance of the exact curve, where a capped level would facet it.
"""

from __future__ import annotations

import numpy as np
import pytest

from curvepatch import geometry
from curvepatch.geometry.tessellate import homogeneous_net, net_denominator_bounds
from curvepatch.renderer.gpu.evaluator import GpuEvaluator
from curvepatch.renderer.output.offscreen import get_context, render
from curvepatch.renderer.scene.scene import Scene

from ._render_images import GOLDEN_DIR, compare

WEIGHTS = (-0.9, -0.5, 0.0, 0.3, 1.0, 4.0)
POINTS = [[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]]
PIPELINES = ("tessellation", "compute", "cpu")
#: A stroke pixel differs from the cpu pipeline's when a channel is off by more than this (of 255).
STROKE_THRESHOLD = 48


@pytest.fixture(scope="module")
def ctx():
    return get_context("egl")


def quadratic(w: float) -> geometry.BezierCurve:
    return geometry.BezierCurve(POINTS, [1.0, w, 1.0])


def _scene(w: float) -> Scene:
    curve = {"type": "bezier", "control_points": POINTS, "weights": [1.0, w, 1.0],
             "style": {"color": "crimson", "width": 3}}
    return Scene.from_json({"objects": [curve], "settings": {"tolerance_px": 0.25}}, base_dir=GOLDEN_DIR)


def test_the_denominator_bounds_are_true_lower_bounds():
    """The smallest weight where all are > 0; by subdivision within a factor 2 of min |w(t)| (sampled
    densely) where one is <= 0; 0 for a vanishing denominator."""
    t = np.linspace(0.0, 1.0, 20001)
    for w in WEIGHTS:
        bound = net_denominator_bounds(homogeneous_net(quadratic(w))[None], False)[0]
        true = np.abs(1.0 - 2.0 * (1.0 - w) * t * (1.0 - t)).min()
        assert (0.5 * true <= bound <= true) if w <= 0 else bound == min(w, 1.0)
    vanishing = homogeneous_net(quadratic(-0.5))[None] * np.array([1.0, 4.0, 1.0])[None, :, None, None]
    assert net_denominator_bounds(vanishing, False)[0] == 0.0


@pytest.mark.parametrize("w", WEIGHTS)
def test_the_three_pipelines_draw_the_same_rational_quadratic(ctx, w):
    images = {p: render(_scene(w), 240, 200, samples=4, pipeline=p, ctx=ctx) for p in PIPELINES}
    reference = images["cpu"].astype(int)
    stroke = np.abs(reference - reference[0, 0]).max(axis=-1) > 40
    assert stroke.mean() > 0.005  # the curve is drawn
    for other in ("tessellation", "compute"):
        result = compare(images[other], images["cpu"])
        assert result.ok, f"w = {w}: {other} vs cpu: {result}"
        # Facets show on the stroke itself: few of its pixels may differ much (a capped level moves most).
        differing = np.abs(images[other].astype(int) - reference).max(axis=-1) > STROKE_THRESHOLD
        assert differing[stroke].mean() < 0.02, f"w = {w}: {other}: {differing[stroke].mean():.1%} of the stroke"


@pytest.mark.parametrize("w", WEIGHTS)
def test_the_captured_polyline_is_within_the_tolerance_of_the_exact_curve(ctx, w):
    """The tessellation stage's vertices at its own levels (object mode): every chord stays within the
    tolerance of the curve between its ends, and the level exceeds the cap where the curve needs it."""
    tolerance = 2e-3
    curve = quadratic(w)
    evaluator = GpuEvaluator(ctx)
    capture = evaluator.tessellate_curves([curve], tolerance=tolerance)
    order = np.argsort(capture.parameters[:, 0])
    t = capture.parameters[order, 0]
    vertices = capture.positions[order]
    assert t[0] == 0.0 and t[-1] == 1.0
    exact = curve.evaluate(t)
    assert np.abs(vertices - exact).max() < 1e-4 * max(1.0, np.abs(exact).max())  # the vertices are on the curve
    s = np.linspace(0.0, 1.0, 33)[None, :, None]
    between = t[:-1, None] + (t[1:] - t[:-1])[:, None] * s[..., 0]
    chords = vertices[:-1, None] + (vertices[1:] - vertices[:-1])[:, None] * s
    error = np.linalg.norm(curve.evaluate(between.reshape(-1)).reshape(chords.shape) - chords, axis=-1).max()
    assert error <= tolerance * 1.01, f"w = {w}: chord error {error:.3g} above the tolerance {tolerance}"
    if w <= -0.5:
        assert len(t) - 1 > evaluator.level_cap  # more than one sub-domain at the cap
