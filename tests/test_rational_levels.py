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



@pytest.mark.parametrize("w", WEIGHTS)
def test_the_drawn_polyline_is_within_tolerance_px_of_the_exact_curve(ctx, w):
    """The GPU's screen-space count at the scene's camera (the count kernel: the control stage's GLSL) is the
    CPU mirror's; the polyline the tessellation pipeline draws from it (S sub-domains of ceil(N / S) uniform
    segments) stays within the pixel tolerance of the exact curve, projected."""
    from curvepatch.geometry.tessellate import net_segment_counts
    from curvepatch.renderer.gpu.context import gl_info
    from curvepatch.renderer.gpu.levels import safe_level, subdivisions_for
    from curvepatch.renderer.output.offscreen import OffscreenRenderer
    from curvepatch.renderer.pipelines.frame import FrameState

    width, height, tolerance_px = 240, 200, 0.25
    with OffscreenRenderer(_scene(w), width, height, samples=1, pipeline="compute", ctx=ctx) as off:
        off.render()
        drawable = off.renderer._items[0].curves
        frame = FrameState(off.camera(), (width, height), (width, height), (0, 0), off.scene.lights, tolerance_px,
                           None)
        mvp = frame.model_view_projection(off.scene.objects[0])
        gpu = drawable._screen_counts(frame, tolerance_px)
        (nets,) = drawable.primitives.groups
        (denominators,) = drawable.primitives.group_denominators
    mirror = net_segment_counts(nets, tolerance_px, False, mvp, (width, height), denominators=denominators)
    count = int(gpu[0])
    assert count == max(1.0, np.ceil(mirror[0]))
    subdivisions = subdivisions_for(count, safe_level(gl_info(ctx)))
    segments = subdivisions * -(-count // subdivisions)
    t = np.linspace(0.0, 1.0, 16 * segments + 1)

    def pixels(points: np.ndarray) -> np.ndarray:
        clip = np.concatenate([points, np.zeros((len(points), 1)), np.ones((len(points), 1))], axis=1) @ mvp.T
        return (clip[:, :2] / clip[:, 3:] * 0.5 + 0.5) * np.array([width, height])

    curve = pixels(quadratic(w).evaluate(t[:-1])).reshape(segments, 16, 2)
    ends = pixels(quadratic(w).evaluate(np.linspace(0.0, 1.0, segments + 1)))
    s = np.linspace(0.0, 1.0, 17)[:-1, None]
    chords = ends[:-1, None] + (ends[1:] - ends[:-1])[:, None] * s
    error = np.linalg.norm(curve - chords, axis=-1).max()
    assert error <= tolerance_px, f"w = {w}: {error:.3g} px from the curve at {segments} segments"


def _patch_net() -> np.ndarray:
    """A biquadratic net ``(3, 3, 4)``, rows ``(w P, w)``: an inner and an edge weight < 0, the denominator
    at least 0.2 on ``[0, 1]^2`` (float32-exact, as the GPU holds it)."""
    u, v = np.meshgrid(np.linspace(0.0, 2.0, 3), np.linspace(0.0, 2.0, 3), indexing="ij")
    points = np.stack([u, v, 0.3 * (u - 1.0) ** 2 - 0.2 * u * v], axis=-1)
    weights = np.ones((3, 3))
    weights[1, 1] = -0.5
    weights[0, 1] = -0.5  # on the edge u = 0
    return np.concatenate([points * weights[..., None], weights[..., None]], axis=-1).astype(np.float32)


def _surface(net: np.ndarray, uv: np.ndarray) -> np.ndarray:
    from curvepatch.geometry.bernstein import bernstein

    homogeneous = np.einsum("ki,kj,ijc->kc", bernstein(2, uv[:, 0]), bernstein(2, uv[:, 1]), net.astype(np.float64))
    return homogeneous[:, :3] / homogeneous[:, 3:]


def test_a_patch_with_a_negative_weight_is_tessellated_at_its_bound_levels(ctx):
    """The patch control stage takes the centred bound for a net with weights < 0 (the CPU mirror's counts,
    so the capture splits it into sub-domains), and each captured edge polyline stays within the tolerance
    of the exact edge curve (the edge u = 0 has a weight < 0 itself; the others are gathered on their own)."""
    from curvepatch.geometry.tessellate import EDGES, net_segment_counts, whole_counts
    from curvepatch.renderer.gpu.levels import subdivisions_for
    from curvepatch.renderer.gpu.packing import PackedPrimitives, denominator_bounds

    net = _patch_net()
    table = np.array([[0, 2, 2, 1]], dtype=np.int32)
    points = net.reshape(-1, 4)
    packed = PackedPrimitives(table, points, 3, 2, denominator_bounds(table, points, True))
    assert packed.denominators[0, 0] >= 0.1 and packed.denominators[0, 1] > 0.0  # bounded away from 0
    tolerance = 2e-3
    counts = whole_counts(net_segment_counts(net[None].astype(np.float64), tolerance, True,
                                             denominators=packed.denominators)[0])
    evaluator = GpuEvaluator(ctx)
    cap = evaluator.level_cap
    subdivisions = subdivisions_for(int(counts.max()), cap)
    assert subdivisions > 1  # the levels exceed the cap: split into sub-domains
    capture = evaluator.capturer.capture("patch", packed, subdivisions, cap, tolerance)
    exact = _surface(net, capture.parameters)
    assert np.abs(capture.positions - exact).max() < 1e-4
    s = np.linspace(0.0, 1.0, 33)[None, :, None]
    for k, edge in enumerate(EDGES):
        rows = capture.edge_rows(0, edge)
        along = 1 if edge[0] == "u" else 0  # the edge u = c runs along v
        # Sub-domains that meet on the edge each captured their shared corner: one row per parameter.
        _, distinct = np.unique(capture.parameters[rows, along], return_index=True)
        order = rows[distinct]
        uv = capture.parameters[order]
        # Sub-domain s of S takes ceil(count / S) segments of the edge's own count (tess/patch.tesc).
        assert len(order) - 1 == subdivisions * -(-counts[2 + k] // subdivisions)
        between = uv[:-1, None] + (uv[1:] - uv[:-1])[:, None] * s
        vertices = capture.positions[order]
        chords = vertices[:-1, None] + (vertices[1:] - vertices[:-1])[:, None] * s
        curve = _surface(net, between.reshape(-1, 2)).reshape(chords.shape)
        error = np.linalg.norm(curve - chords, axis=-1).max()
        assert error <= tolerance * 1.01, f"edge {edge}: chord error {error:.3g} above {tolerance}"


def test_the_three_pipelines_draw_the_same_patch_with_negative_weights(ctx):
    """The net of the capture test as a scene's bezier_patch: the patch control stage's centred levels, the
    compute pipeline's grid (geometry.PatchSet.segment_counts) and the cpu mesh agree to the golden tolerance."""
    net = _patch_net().astype(np.float64)
    weights = net[..., 3]
    patch = {"type": "bezier_patch", "control_net": (net[..., :3] / weights[..., None]).tolist(),
             "weights": weights.tolist(), "style": {"color": "gold"}}
    scene = Scene.from_json({"camera": {"up": [0, 0, 1], "azimuth_deg": 30, "elevation_deg": 35}, "objects": [patch]},
                            base_dir=GOLDEN_DIR)
    images = {p: render(scene, 240, 200, samples=4, pipeline=p, ctx=ctx) for p in PIPELINES}
    reference = images["cpu"].astype(int)
    assert (np.abs(reference - reference[0, 0]).max(axis=-1) > 40).mean() > 0.1  # the patch is drawn
    for other in ("tessellation", "compute"):
        result = compare(images[other], images["cpu"])
        assert result.ok, f"{other} vs cpu: {result}"


def test_a_patch_takes_weights_whose_denominator_keeps_one_sign():
    """Weights < 0 are accepted while w(u, v) stays away from 0 and refused, naming them, where it vanishes;
    the bounding box still contains the surface (which leaves its net's hull), and the chordal-error
    counts of geometry.tessellate keep the grid within the tolerance."""
    from curvepatch.geometry.tessellate import chordal_error_bound, patch_segment_counts

    net = _patch_net().astype(np.float64)
    points, weights = net[..., :3] / net[..., 3:], net[..., 3]
    patch = geometry.BezierPatch(points, weights)
    vanishing = weights.copy()
    vanishing[1, 1] = -5.0  # w(1/2, 1/2) = -1/2
    with pytest.raises(geometry.GeometryError, match="^weights: the rational denominator"):
        geometry.BezierPatch(points, vanishing)
    grid = np.linspace(0.0, 1.0, 201)
    surface = patch.grid(grid, grid).reshape(-1, 3)
    lo, hi = patch.bounding_box()
    assert np.all(surface >= lo - 1e-9) and np.all(surface <= hi + 1e-9)
    assert np.any(surface.max(axis=0) > points.reshape(-1, 3).max(axis=0) + 0.1)  # outside the net's box
    tolerance = 1e-3
    nu, nv = patch_segment_counts(patch, tolerance)
    assert chordal_error_bound(patch, nu, nv) <= tolerance
    u, v = np.linspace(0.0, 1.0, nu + 1), np.linspace(0.0, 1.0, nv + 1)
    corners = patch.grid(u, v)
    s = np.linspace(0.0, 1.0, 9)
    for i in range(0, nu, max(1, nu // 16)):  # the grid's u-lines against the surface between its vertices
        between = patch.evaluate(np.full(nv * 8 + 1, u[i]), np.linspace(0.0, 1.0, nv * 8 + 1))
        chords = corners[i, :-1, None] + (corners[i, 1:] - corners[i, :-1])[:, None] * s[None, :-1, None]
        assert np.linalg.norm(between[:-1].reshape(nv, 8, 3) - chords, axis=-1).max() <= tolerance
