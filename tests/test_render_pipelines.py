"""GPU rendering on llvmpipe: pipeline equivalence, silhouettes against the CPU reference, strokes,
MSAA, tiles, transparency, backends, in-place updates and PNG output."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from curvepatch.renderer.gpu.context import gl_info
from curvepatch.renderer.output.images import save_png
from curvepatch.renderer.output.offscreen import OffscreenRenderer, get_context, render, render_with_info
from curvepatch.renderer.scene.scene import Scene, SceneError
from curvepatch.renderer.scene.styles import Background
from curvepatch.renderer.gpu.levels import safe_level

from . import _planned_counts as planned
from ._render_images import GOLDEN_DIR, compare, read_png

PIPELINES = ("tessellation", "compute", "cpu")


@pytest.fixture(scope="module")
def ctx():
    return get_context("egl")


def _scene(*objects, **top) -> Scene:
    return Scene.from_json({"objects": list(objects), **top}, base_dir=GOLDEN_DIR)


# -- pipeline equivalence -------------------------------------------------------------------------------

EQUIVALENCE_SCENES = {
    "curves2d": lambda: Scene.load(GOLDEN_DIR / "curves2d.json"),
    "surfaces": lambda: Scene.load(GOLDEN_DIR / "surfaces.json"),
    "curves3d": lambda: Scene.load(GOLDEN_DIR / "curves3d.json"),
    "hair": lambda: Scene.load(GOLDEN_DIR / "hair.json"),
}


@pytest.mark.parametrize("name", sorted(EQUIVALENCE_SCENES))
def test_pipelines_draw_the_same_image(ctx, name):
    images = {p: render(EQUIVALENCE_SCENES[name](), 200, 160, samples=4, pipeline=p, ctx=ctx) for p in PIPELINES}
    for other in ("compute", "cpu"):
        result = compare(images["tessellation"], images[other])
        assert result.ok, f"{name}: tessellation vs {other}: {result}"
    # ... and something was drawn: not just the background.
    background = images["cpu"][0, 0].astype(int)
    drawn = (np.abs(images["cpu"].astype(int) - background).max(axis=-1) > 40).mean()
    assert drawn > 0.02



def test_compute_pipeline_plans_the_tessellation_pipelines_curve_counts(ctx):
    """The compute pipeline's per-segment counts come from the control stage's own GLSL
    (render/curve_counts.comp): at one camera, without a sub-domain split (hair: short spans), both
    pipelines draw the same segments; and the kernel's counts are the CPU mirror's,
    geometry.tessellate.net_segment_counts, to float32 rounding (one group of cubic spans, in table order)."""
    from curvepatch.renderer.pipelines.frame import FrameState
    from curvepatch.geometry.tessellate import net_segment_counts

    segments = {}
    for pipeline in ("tessellation", "compute"):
        with OffscreenRenderer(EQUIVALENCE_SCENES["hair"](), 200, 160, samples=1, pipeline=pipeline, ctx=ctx) as off:
            off.render()
            segments[pipeline] = off.renderer.stats.segments
            if pipeline == "compute":
                item = next(item for item in off.renderer._items if item.curves is not None)
                frame = FrameState(off.camera(), (200, 160), (200, 160), (0, 0), off.scene.lights, 1.0, None)
                gpu = item.curves._screen_counts(frame, 1.0)
                (nets,) = item.curves.primitives.groups
                cpu = np.maximum(np.ceil(net_segment_counts(nets, 1.0, False, frame.model_view_projection(item.obj),
                                                            (200, 160))), 1.0)
                assert gpu.shape == cpu.shape and np.abs(gpu - cpu).max() <= 1.0
                assert np.mean(gpu == cpu) > 0.99
    assert segments["tessellation"] == segments["compute"] > 0


def test_compute_pipeline_plans_a_negative_weight_curve_from_its_screen_space_bound(ctx):
    """A weight <= 0 whose denominator stays away from 0 (w = 1 - 3 t + 3 t^2 >= 1/4) has a screen-space
    bound: the quotient rule on the net centred on its ends, with the uploaded lower bound of |w|
    (lib/tess_levels.glsl level_net). The GPU count kernel gives the CPU mirror's count
    (geometry.tessellate.net_segment_counts), and both pipelines draw that many segments."""
    from curvepatch.renderer.pipelines.frame import FrameState
    from curvepatch.geometry.tessellate import net_segment_counts

    scene = _scene({"type": "bezier", "control_points": [[0, 0], [1, 2], [2, 0]], "weights": [1, -0.5, 1]})
    segments = {}
    for pipeline in ("compute", "tessellation"):
        with OffscreenRenderer(scene, 200, 160, samples=1, pipeline=pipeline, ctx=ctx) as off:
            off.render()
            segments[pipeline] = off.renderer.stats.segments
            if pipeline == "compute":
                drawable = off.renderer._items[0].curves
                frame = FrameState(off.camera(), (200, 160), (200, 160), (0, 0), off.scene.lights, 0.125, None)
                (nets,) = drawable.primitives.groups
                (denominators,) = drawable.primitives.group_denominators
                mirror = net_segment_counts(nets, 0.125, False, frame.model_view_projection(off.scene.objects[0]),
                                            (200, 160), denominators=denominators)
                gpu = drawable._screen_counts(frame, 0.125)
                assert np.isfinite(mirror).all() and np.array_equal(gpu, np.maximum(1.0, np.ceil(mirror)))
    # Above the level cap the tessellation pipeline splits the piece into S sub-domains, each level rounded up.
    assert segments["compute"] > 32 and 0 <= segments["tessellation"] - segments["compute"] <= segments["compute"] / 30

# -- silhouette against the CPU reference ------------------------------------------------------------------

def test_teapot_silhouette_matches_projected_cpu_surface(ctx):
    """IoU >= 0.98 between the rendered coverage mask and densely sampled CPU surface points
    projected with the same camera (each pixel covered when >= half of its 4 x 4 sub-cells hold a point)."""
    scene = Scene.load(GOLDEN_DIR / "teapot.json")
    scene.objects[0].style = dataclasses.replace(scene.objects[0].style, control_net=None)
    scene.background = Background(type="transparent")
    width, height = 256, 192
    with OffscreenRenderer(scene, width, height, samples=4, ctx=ctx) as offscreen:
        camera = offscreen.camera()
        image = offscreen.render(camera)
    rendered = image[..., 3] >= 128
    sub = 4
    cells = np.zeros((height * sub, width * sub), dtype=bool)
    for patch in scene.objects[0].patches():
        # Samples at most half a sub-cell apart: the projected control net bounds the patch on screen.
        net = camera.project(patch.control_net.reshape(-1, 3), width, height)
        count = int(min(1500, 2 + 2 * sub * np.ptp(net[:, :2], axis=0).max()))
        grid = np.linspace(0.0, 1.0, count)
        points = patch.grid(grid, grid).reshape(-1, 3)
        projected = camera.project(points, width, height)
        x = np.floor(projected[:, 0] * sub).astype(int)
        y = np.floor(projected[:, 1] * sub).astype(int)
        keep = (x >= 0) & (x < width * sub) & (y >= 0) & (y < height * sub)
        cells[y[keep], x[keep]] = True
    coverage = cells.reshape(height, sub, width, sub).mean(axis=(1, 3))
    reference = coverage >= 0.5
    iou = (rendered & reference).sum() / (rendered | reference).sum()
    assert reference.sum() > 0.1 * width * height
    assert iou >= 0.98, f"silhouette IoU {iou:.4f}"


# -- strokes --------------------------------------------------------------------------------------------

def _horizontal_line(width_px: float, samples: int, ctx) -> np.ndarray:
    """A horizontal black stroke across the middle of a white 2D scene, 100 x 60 px, ortho 1 unit = 1 px."""
    scene = _scene({"type": "bezier", "control_points": [[-30, 0.25], [30, 0.25]],
                    "style": {"color": "black", "width": width_px}},
                   camera={"projection": "orthographic", "height": 60, "eye": [0, 0, 10], "target": [0, 0, 0]},
                   background="white")
    return render(scene, 100, 60, samples=samples, pipeline="cpu", ctx=ctx)


@pytest.mark.parametrize("width_px", [1.0, 3.0, 20.0])
def test_stroke_width_in_pixels_and_coverage_antialiasing(ctx, width_px):
    image = _horizontal_line(width_px, 1, ctx)
    column = 255 - image[:, 50, 0].astype(np.float64)  # darkness along a column through the stroke
    # Total coverage across the stroke is its width (box-filtered edges), even without MSAA.
    assert column.sum() / 255 == pytest.approx(width_px, abs=0.35)
    # Partially covered (anti-aliased) edge pixels exist for a stroke whose edges fall mid-pixel.
    if width_px != 20.0:
        assert np.any((column > 20) & (column < 235))
    # Round caps: the stroke extends half its width beyond the end points (x = 20 .. 80 px).
    row = 255 - image[30, :, 0].astype(np.float64)
    covered = np.nonzero(row > 127)[0]
    if width_px >= 3:
        assert covered.min() == pytest.approx(20 - width_px / 2, abs=1.0)
        assert covered.max() == pytest.approx(80 + width_px / 2 - 1, abs=1.0)


def test_translucent_stroke_does_not_darken_where_segments_overlap(ctx):
    scene = _scene({"type": "parametric", "x": "20 * cos(t)", "y": "20 * sin(t)", "domain": [0, "2*pi"],
                    "style": {"color": "black", "width": 12, "opacity": 0.5}},
                   camera={"projection": "orthographic", "height": 60, "eye": [0, 0, 10], "target": [0, 0, 0]},
                   background="white")
    image = render(scene, 60, 60, samples=1, pipeline="cpu", ctx=ctx)
    ring = image[..., 0][(image[..., 0] < 200)]
    # Fully covered ring pixels are exactly 50 % black over white: 255 * 0.5, never darker.
    assert ring.min() >= 126
    assert np.count_nonzero(np.abs(ring.astype(int) - 128) <= 2) > 300


# -- MSAA, tiles, transparency, backends ------------------------------------------------------------------

def test_msaa_sample_counts_and_clamping(ctx):
    scene = Scene.load(GOLDEN_DIR / "surfaces.json")
    results = {}
    for samples in (1, 4, 8):
        image, info = render_with_info(scene, 96, 64, samples=samples, ctx=ctx)
        assert info.samples == min(samples, ctx.max_samples) and info.samples_requested == samples
        results[samples] = image
    edges_1 = len(np.unique(results[1][..., :3].reshape(-1, 3), axis=0))
    edges_4 = len(np.unique(results[4][..., :3].reshape(-1, 3), axis=0))
    assert edges_4 > edges_1  # resolved edge samples make new in-between colours


def test_samples_outside_the_allowed_counts_are_refused():
    scene = _scene({"type": "circle", "center": [0, 0], "radius": 1})
    with pytest.raises(SceneError, match="samples: expected one of 1, 2, 4, 8 samples, got 3"):
        render(scene, 10, 10, samples=3)


def test_tiled_render_equals_untiled(ctx):
    scene = Scene.load(GOLDEN_DIR / "curves3d.json")
    whole, info = render_with_info(scene, 230, 170, ctx=ctx)
    tiled, tiled_info = render_with_info(scene, 230, 170, tile_size=64, ctx=ctx)
    assert info.tiles == 1 and tiled_info.tiles == 4 * 3
    result = compare(tiled, whole)
    assert result.ok, str(result)


def test_transparent_background(ctx):
    scene = _scene({"type": "model", "model": "sphere"}, background="transparent")
    image = render(scene, 64, 64, ctx=ctx)
    assert image[0, 0, 3] == 0 and image[-1, -1, 3] == 0
    assert image[32, 32, 3] == 255
    edge = image[..., 3][(image[..., 3] > 0) & (image[..., 3] < 255)]
    assert edge.size > 0  # anti-aliased silhouette keeps partial alpha


def test_egl_and_osmesa_give_the_same_image(ctx):
    scene = Scene.load(GOLDEN_DIR / "surfaces.json")
    egl = render(scene, 128, 96, ctx=ctx)
    osmesa = render(scene, 128, 96, backend="osmesa")
    result = compare(egl, osmesa)
    assert result.ok, str(result)



@pytest.mark.parametrize("pipeline", PIPELINES)
def test_translucent_surfaces_blend_back_to_front_whatever_their_order_in_the_scene(ctx, pipeline):
    """A translucent red square in front of a translucent blue one: where they overlap, red (blended last)
    dominates, and listing them the other way round draws the same image."""
    def square(z, color):
        return {"type": "bezier_patch", "control_net": [[[-1 + z, -1, z], [-1 + z, 1, z]], [[1 + z, -1, z], [1 + z, 1, z]]],
                "style": {"color": color, "opacity": 0.5}}

    near, far = square(0.5, "#ff0000"), square(-0.5, "#0000ff")
    camera = {"projection": "orthographic", "height": 4, "eye": [0, 0, 10], "target": [0, 0, 0]}
    images = [render(_scene(*objects, camera=camera, background="white"), 80, 80, samples=1, pipeline=pipeline,
                     ctx=ctx) for objects in ((near, far), (far, near))]
    np.testing.assert_array_equal(images[0], images[1])
    red, green, blue = images[0][40, 40, :3].astype(int)  # the overlap, x in [-0.5, 1.5] and [-1.5, 0.5]
    assert red > blue + 40

# -- in-place updates -------------------------------------------------------------------------------------

@pytest.mark.parametrize("pipeline", PIPELINES)
def test_editing_a_control_point_updates_the_drawn_curve(ctx, pipeline):
    scene = _scene({"type": "bezier", "control_points": [[-20, -10], [0, 20], [20, -10]],
                    "style": {"color": "black", "width": 4}},
                   camera={"projection": "orthographic", "height": 50, "eye": [0, 0, 10], "target": [0, 0, 0]},
                   background="white")
    with OffscreenRenderer(scene, 60, 50, samples=1, pipeline=pipeline, ctx=ctx) as offscreen:
        camera = offscreen.camera()
        before = offscreen.render(camera)
        drawable = offscreen.renderer._items[0].curves
        scene.objects[0].update(control_points=[[-20, -10], [0, -30], [20, -10]])
        after = offscreen.render(camera)
        assert offscreen.renderer._items[0].curves is drawable  # updated in place, not rebuilt
    # The apex C(1/2) = (P0 + 2 P1 + P2) / 4 moves from y = +5 to y = -20: image rows 20 and 45
    # (row = 25 - y) at the centre column x = 0.
    assert before[20, 30, 0] < 100 and after[20, 30, 0] > 200
    assert after[45, 30, 0] < 100 and before[45, 30, 0] > 200



@pytest.mark.parametrize("pipeline", ("tessellation", "compute"))
def test_curve_programs_are_sized_by_degree_and_follow_an_edit_that_raises_it(ctx, pipeline):
    """A cubic gets the 4-point curve program; an edit to degree 9 switches to the 16-point one and draws
    what a fresh renderer of the edited scene draws (a 4-point program would leave the curve out)."""
    cubic = [[-20, -10], [-5, 20], [5, -20], [20, 10]]
    high = [[-20 + 4.4 * k, 15 * (-1) ** k] for k in range(10)]
    spec = {"type": "bezier", "control_points": cubic, "style": {"color": "black", "width": 3}}
    camera = {"projection": "orthographic", "height": 50, "eye": [0, 0, 10], "target": [0, 0, 0]}
    scene = _scene(spec, camera=camera, background="white")
    with OffscreenRenderer(scene, 60, 50, samples=1, pipeline=pipeline, ctx=ctx) as offscreen:
        offscreen.render(offscreen.camera())
        primitives = offscreen.renderer._items[0].curves.primitives
        assert primitives.curve_defines() == {"CURVEPATCH_MAX_POINTS": 4}
        scene.objects[0].update(control_points=high)
        edited = offscreen.render(offscreen.camera())
        assert primitives.curve_defines() == {"CURVEPATCH_MAX_POINTS": 16}
    fresh = render(_scene({**spec, "control_points": high}, camera=camera, background="white"), 60, 50, samples=1,
                   pipeline=pipeline, ctx=ctx)
    assert (edited[..., 0] < 128).sum() > 100
    np.testing.assert_array_equal(edited, fresh)


@pytest.mark.parametrize("pipeline", ("tessellation", "compute"))
def test_sized_curve_programs_draw_what_the_largest_program_draws(ctx, pipeline, monkeypatch):
    """Spare capacity adds no arithmetic: the hair scene's 4-point program and the 32-point one give the
    same pixels."""
    from curvepatch.renderer.pipelines.control_buffers import GpuPrimitives

    sized = render(EQUIVALENCE_SCENES["hair"](), 160, 120, samples=1, pipeline=pipeline, ctx=ctx)
    monkeypatch.setattr(GpuPrimitives, "curve_defines", lambda self: {"CURVEPATCH_MAX_POINTS": 32})
    largest = render(EQUIVALENCE_SCENES["hair"](), 160, 120, samples=1, pipeline=pipeline, ctx=ctx)
    np.testing.assert_array_equal(sized, largest)


def test_planned_density_is_never_coarser_than_wanted_and_survives_small_moves():
    from curvepatch.renderer.pipelines.planning import APPROACH_MARGIN, Density

    built = Density(1.0, tolerance_px_wanted=0.5)
    assert not built.covers(Density(0.99))  # zooming in: rebuild, a coarser mesh is never reused
    assert built.covers(Density(1.0)) and built.covers(Density(1.9))  # zooming out a little: reuse
    assert not built.covers(Density(2.1))  # far out: rebuild at the coarser tolerance
    assert Density(2.1, tolerance_px_wanted=0.5).for_rebuild(built) == Density(2.1, tolerance_px_wanted=0.5)
    closer = Density(0.9, tolerance_px_wanted=0.5).for_rebuild(built)  # a rebuild for a closer view plans ahead
    assert closer.tolerance == pytest.approx(0.9 * APPROACH_MARGIN) and closer.margin == APPROACH_MARGIN
    assert closer.covers(Density(0.9 * APPROACH_MARGIN)) and not closer.covers(Density(0.9 * APPROACH_MARGIN * 0.99))
    # A finer pixel tolerance (the still frame after the viewer's motion frames) is built exactly.
    still = Density(0.25, tolerance_px_wanted=0.125)
    assert still.for_rebuild(built) == still
    assert Density(0.5, 8).for_rebuild(built) == Density(0.5, 8)  # uniform levels: exactly the level


@pytest.mark.parametrize("pipeline", ("compute", "cpu"))
def test_zooming_in_rebuilds_the_planned_mesh_and_orbiting_close_by_does_not(ctx, pipeline):
    scene = Scene.load(GOLDEN_DIR / "teapot.json")
    with OffscreenRenderer(scene, 160, 120, samples=1, pipeline=pipeline, ctx=ctx) as offscreen:
        camera = offscreen.camera()
        offscreen.render(camera)
        surface = offscreen.renderer._items[0].surface
        first = surface.built
        closer = dataclasses.replace(camera, eye=camera.target + (camera.eye - camera.target) * 0.9)
        offscreen.render(closer)
        assert surface.built is not first and surface.built.tolerance < 0.9 * first.tolerance
        planned = surface.built
        for fraction in (0.97, 0.94, 0.9):  # still closer, within the approach margin: no rebuild
            offscreen.render(dataclasses.replace(closer, eye=closer.target + (closer.eye - closer.target) * fraction))
            assert surface.built is planned

# -- what was drawn ------------------------------------------------------------------------------------------

COUNTED_SCENE = {
    "objects": [
        {"type": "bezier", "control_points": [[0, 0, 0], [1, 1.5, 0], [2, 0, 1], [3, 1, 0]]},
        {"type": "bezier_patch", "control_net": [[[0, 0, 0], [0, 1, 1], [0, 2, 0]],
                                                 [[1, 0, 1], [1, 1, 2], [1, 2, 1]],
                                                 [[2, 0, 0], [2, 1, 1], [2, 2, 0]]],
         "transform": {"translate": [0, -2.5, 0]}},
    ],
    "background": "white",
}



def test_counts_read_later_are_the_counts_of_that_frame(ctx):
    """``draw(wait_for_counts=False)`` leaves the query counts for :meth:`counted_stats` (the viewer reads
    them for its title only); a frame whose counts nobody read does not disturb the next frame's."""
    from curvepatch.renderer.output.offscreen import RenderTarget
    from curvepatch.renderer.pipelines.scene_renderer import SceneRenderer

    scene = _scene(*COUNTED_SCENE["objects"], background="white")
    target = RenderTarget(ctx, (200, 150), 1)
    renderer = SceneRenderer(ctx, scene, "tessellation")
    try:
        camera = scene.camera.resolve(np.concatenate([o.sample_points() for o in scene.objects]), 200 / 150, False)
        waited = dataclasses.replace(renderer.draw(camera, target.fbo, (200, 150)))
        assert waited.segments > 0 and waited.triangles > 0
        pending = renderer.draw(camera, target.fbo, (200, 150), wait_for_counts=False)
        assert (pending.segments, pending.triangles) == (0, 0)
        assert renderer.counted_stats() == waited
        # An unread frame at another density, then a frame at the first one: its own counts.
        renderer.draw(camera, target.fbo, (200, 150), tolerance_px=8.0, wait_for_counts=False)
        renderer.draw(camera, target.fbo, (200, 150), wait_for_counts=False)
        assert renderer.counted_stats() == waited
        coarse = renderer.draw(camera, target.fbo, (200, 150), tolerance_px=8.0)
        assert coarse.segments < waited.segments
    finally:
        renderer.release()
        target.release()


def test_a_released_renderer_hands_its_queries_to_the_next(ctx):
    """moderngl cannot release a query: a viewer cycling pipelines must not create new ones each time."""
    from curvepatch.renderer.output.offscreen import RenderTarget
    from curvepatch.renderer.pipelines.scene_renderer import SceneRenderer

    scene = _scene(*COUNTED_SCENE["objects"], background="white")
    target = RenderTarget(ctx, (64, 48), 1)
    camera = scene.camera.resolve(np.concatenate([o.sample_points() for o in scene.objects]), 64 / 48, False)
    pools = []
    try:
        for pipeline in (*PIPELINES, *PIPELINES):
            renderer = SceneRenderer(ctx, scene, pipeline)
            stats = renderer.draw(camera, target.fbo, (64, 48))
            assert stats.segments > 0 and stats.triangles > 0
            pools.append({id(query) for query in renderer._counter._pool})
            renderer.release()
    finally:
        target.release()
    assert len(pools[0]) == 2  # one query per counted draw: the curve and the patch
    assert all(pool == pools[0] for pool in pools)  # the same two queries, reused six times

def test_draw_stats_count_what_the_gpu_generated(ctx):
    """The tessellation pipeline's segments and triangles (a primitives query) equal the levels of the
    GPU core's CPU mirror; the compute and cpu pipelines' equal the buffers they planned."""
    scene = _scene(*COUNTED_SCENE["objects"], background="white")
    size = (200, 150)
    stats = {}
    for pipeline in PIPELINES:
        with OffscreenRenderer(scene, *size, samples=1, pipeline=pipeline, ctx=ctx) as offscreen:
            camera = offscreen.camera()
            offscreen.render(camera)
            stats[pipeline] = offscreen.renderer.stats
            if pipeline != "tessellation":
                curves, surface = (item.curves or item.surface for item in offscreen.renderer._items)
                assert stats[pipeline].segments == curves.batch.count // 2  # GL_LINES index pairs
                assert stats[pipeline].triangles == surface.batch.count // 3
    cap = safe_level(gl_info(ctx))
    tolerance = scene.settings.tolerance_px
    expected_segments = planned.curve_segments(scene.objects[0], camera, size, tolerance, cap)
    expected_triangles = planned.surface_triangles(scene.objects[1], camera, size, tolerance, cap)
    piece_counts = planned.curve_piece_counts(scene.objects[0], camera, size, tolerance)
    assert max(piece_counts) > cap  # the curve's draw is split into sub-domains
    assert expected_triangles > 50  # patch levels well above 1
    assert (stats["tessellation"].segments, stats["tessellation"].triangles) == (expected_segments,
                                                                                expected_triangles)
    # The compute pipeline samples curves at the control stage's screen-space counts, before the split.
    assert stats["compute"].segments == sum(piece_counts)
    for pipeline in PIPELINES:
        assert (stats[pipeline].curve_pieces, stats[pipeline].patches, stats[pipeline].objects) == (1, 1, 2)


# -- uniform tessellation ---------------------------------------------------------------------------------------

UNIFORM_OBJECTS = [
    {"type": "bspline", "control_points": [[0, 0, 0], [1, 1, 0], [2, 0, 1], [3, 1, 0], [4, 0, 0]]},
    {"type": "parametric", "preset": "helix"},
    {"type": "hair", "count": 5, "points_per_strand": 4},
    {"type": "bezier_patch", "control_net": [[[0, 0, 0], [0, 1, 1], [0, 2, 0]], [[1, 0, 1], [1, 1, 2], [1, 2, 1]],
                                             [[2, 0, 0], [2, 1, 1], [2, 2, 0]]]},
    {"type": "model", "model": "wave"},
]


def _uniform(scene: Scene, level: int) -> Scene:
    scene.settings = dataclasses.replace(scene.settings, tessellation="uniform", uniform_level=level)
    return scene


@pytest.mark.parametrize("level", [7, 37])
def test_uniform_mode_draws_exactly_the_level_per_piece_and_edge(ctx, level):
    """Every curve piece (Bezier piece, expression curve, hair span) gets N segments and every patch 2 N^2
    triangles, N = level exactly; above the driver's cap S = ceil(level / cap) sub-domains share the N
    (37 -> 18 + 19 at llvmpipe's cap of 32)."""
    scene = _uniform(_scene(*UNIFORM_OBJECTS), level)
    cap = safe_level(gl_info(ctx))
    assert (level > cap) == (level == 37)  # one level below the cap, one split into sub-domains
    drawn = level
    bspline, _, hair, patch, wave = scene.objects
    pieces = len(bspline.geometry.to_bezier()) + 1 + len(hair.geometry) * (4 - 1)
    patches = len(patch.patches()) + len(wave.patches())
    for pipeline in PIPELINES:
        with OffscreenRenderer(scene, 160, 120, samples=1, pipeline=pipeline, ctx=ctx) as offscreen:
            offscreen.render()
            stats = offscreen.renderer.stats
        assert (stats.segments, stats.triangles) == (pieces * drawn, patches * 2 * drawn ** 2), pipeline


def test_uniform_level_1_draws_the_chords_where_adaptive_draws_the_arc(ctx):
    """A circle is four rational quadratic quarter arcs: at level 1 they become the inscribed square's
    sides, so the stroke passes the chord midpoint (r/2, r/2) and misses the arc's point r (cos 45, sin 45)."""
    radius = 40.0

    def circle() -> Scene:
        return _scene({"type": "circle", "center": [0, 0], "radius": radius, "style": {"color": "black", "width": 2}},
                      camera={"projection": "orthographic", "height": 100, "eye": [0, 0, 10], "target": [0, 0, 0]},
                      background="white")

    def darkest(image, x, y):  # darkest red value around world point (x, y); pixel centre row 50 - y
        col, row = int(round(50 + x - 0.5)), int(round(50 - y - 0.5))
        return int(image[row - 1:row + 2, col - 1:col + 2, 0].min())

    arc = radius * np.sqrt(0.5)
    for pipeline in PIPELINES:
        adaptive = render(circle(), 100, 100, samples=1, pipeline=pipeline, ctx=ctx)
        square = render(_uniform(circle(), 1), 100, 100, samples=1, pipeline=pipeline, ctx=ctx)
        assert darkest(adaptive, arc, arc) < 60 and darkest(adaptive, radius / 2, radius / 2) > 240, pipeline
        assert darkest(square, radius / 2, radius / 2) < 60 and darkest(square, arc, arc) > 240, pipeline
        assert darkest(square, radius, 0) < 60  # the square's corners are on the circle


def test_pipelines_agree_in_uniform_mode(ctx):
    scene = _uniform(Scene.load(GOLDEN_DIR / "surfaces.json"), 6)
    images = {p: render(scene, 160, 120, samples=4, pipeline=p, ctx=ctx) for p in PIPELINES}
    for other in ("compute", "cpu"):
        result = compare(images["tessellation"], images[other])
        assert result.ok, f"tessellation vs {other}: {result}"
    adaptive = render(Scene.load(GOLDEN_DIR / "surfaces.json"), 160, 120, samples=4, ctx=ctx)
    assert not compare(images["tessellation"], adaptive).ok  # level 6 is visibly coarser than 0.5 px


# -- PNG output -----------------------------------------------------------------------------------------------

def test_save_png_round_trips_and_is_atomic(tmp_path):
    image = np.zeros((5, 7, 4), dtype=np.uint8)
    image[..., 0] = np.arange(7)
    image[..., 3] = 255
    path = save_png(image, tmp_path / "x.png")
    np.testing.assert_array_equal(read_png(path), image)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]
    with pytest.raises(ValueError, match="image: expected a uint8 array"):
        save_png(image.astype(np.float32), tmp_path / "y.png")
    with pytest.raises(SceneError, match="does not exist"):
        save_png(image, tmp_path / "missing" / "z.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]
