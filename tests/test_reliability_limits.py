"""Reliability: the stated limits, degenerate and off-screen geometry, and the one error path.

Every reproducer of the reliability report that falls to limits and validation is here: each either
renders a valid image with something drawn, or fails before any work with one of the documented
error types (GeometryError, DomainError, SceneError, ContextError; TypeError for a wrong Python type
when it names the argument), naming the object and the file, in a few lines, with no numpy warning.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

from curvepatch import geometry
from curvepatch.geometry import DomainError, GeometryError
from curvepatch.geometry.validation import MAX_POINTS
from curvepatch.renderer.gpu.context import ContextError
from curvepatch.renderer.gpu.packing import MAX_CURVE_DEGREE, GpuLimitError
from curvepatch.renderer.pipelines.planning import MAX_PLANNED_VERTICES, capped_counts, outside_view
from curvepatch.renderer.scene import fields
from curvepatch.renderer.scene.camera import Camera
from curvepatch.renderer.scene.scene import MAX_COORDINATE, MAX_OBJECTS, MIN_EXTENT, Scene, SceneError

DOCUMENTED = (GeometryError, SceneError, ContextError)
PIPELINES = ("tessellation", "compute", "cpu")
CIRCLE = {"type": "circle", "center": [0, 0], "radius": 1}


def scene_of(*objects, **top) -> Scene:
    return Scene.from_json({"objects": list(objects), **top})


#: A solid background, so that any pixel of another colour is drawn geometry (a gradient is not).
BACKGROUND = "#FFFFFF"


def drawn_pixels(image: np.ndarray) -> int:
    """Pixels that are not the white :data:`BACKGROUND`."""
    return int(np.count_nonzero(np.any(image[..., :3] != 255, axis=-1)))


def refused(error, call, match: str):
    """``call()`` raises ``error`` matching ``match`` with no warning before it and a short message."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(error, match=match) as caught:
            call()
    message = str(caught.value)
    assert len(message) < 600 and message.count("\n") <= 4, message
    return caught.value


# -- limits stated and enforced before work ------------------------------------------------------

def test_nesting_deeper_than_the_parser_is_a_scene_error():
    refused(SceneError, lambda: Scene.loads("[" * 100_000 + "]" * 100_000),
            f"nest deeper than {fields.MAX_NESTING_DEPTH} levels")


def test_nesting_beyond_the_format_limit_is_refused_before_reading():
    deep = 0
    for _ in range(fields.MAX_NESTING_DEPTH + 2):
        deep = [deep]
    refused(SceneError, lambda: Scene.loads(json.dumps({"objects": [], "title": deep})), "nest deeper")
    refused(SceneError, lambda: Scene().add({"type": "bezier", "control_points": deep}), r"objects\[0\]: .*nest")


def test_object_and_list_counts_are_limited():
    refused(SceneError, lambda: Scene.from_json({"objects": [{}] * (MAX_OBJECTS + 1)}),
            f"exceed the limit of {MAX_OBJECTS}")
    points = [[float(i), 0.0] for i in range(fields.MAX_LIST_LENGTH + 1)]
    refused(SceneError, lambda: scene_of({"type": "bspline", "control_points": points}),
            r"objects\[0\]\.control_points: .* exceed the limit")


def test_numbers_beyond_float64_are_scene_errors():
    text = '{"objects": [{"type": "circle", "center": [0, 0], "radius": 1' + "0" * 400 + "}]}"
    refused(SceneError, lambda: Scene.loads(text), r"objects\[0\]\.radius: expected a finite number")
    text = '{"objects": [{"type": "circle", "center": [0, 0], "radius": 1' + "0" * 5000 + "}]}"
    refused(SceneError, lambda: Scene.loads(text), "invalid JSON")


def test_a_patch_index_beyond_int64_names_its_line():
    indices = ",".join(["1"] * 15 + ["1" + "0" * 30])
    text = "1\n" + indices + "\n1\n0,0,0\n"
    refused(GeometryError, lambda: geometry.PatchSet.loads(text, "f.bpt"), r"f\.bpt:2: patch 1, field 16.*out of range")


def test_sample_and_mesh_sizes_are_limited_before_allocating():
    curve = geometry.BezierCurve([[0.0, 0.0], [1.0, 1.0]])
    refused(GeometryError, lambda: curve.sample(10**12), f"n: must be <= {MAX_POINTS}")
    patch = geometry.BezierPatch([[[0, 0, 0], [1, 0, 0]], [[0, 1, 0], [1, 1, 1]]])
    refused(GeometryError, lambda: patch.tessellate(10**6, 10**6), "mesh vertices exceed the limit")
    assert patch.tessellate(4, 4).positions.shape == (25, 3)
    refused(GeometryError, lambda: patch.grid(10**5, 10**5), "grid exceeds the limit")
    refused(GeometryError, lambda: patch.grid_with_normals(10**12, 3), f"nu: must be <= {MAX_POINTS}")
    assert patch.grid(3, 4).shape == (3, 4, 3)


def test_adding_beyond_the_object_limit_is_refused():
    scene = scene_of(CIRCLE)
    scene.objects = scene.objects * MAX_OBJECTS
    refused(SceneError, lambda: scene.add(CIRCLE), f"at most {MAX_OBJECTS} objects")


def test_planned_counts_are_capped_crack_free():
    counts = np.array([[3000, 3000], [3000, 10], [3000, 3000], [5, 5]])
    capped = capped_counts(counts)
    assert np.sum((capped[:, 0] + 1) * (capped[:, 1] + 1)) <= MAX_PLANNED_VERTICES
    assert capped[0, 0] == capped[0, 1] == capped[1, 0] == capped[2, 0]  # equal counts stay equal
    assert np.all(capped >= 1) and capped[3, 0] < 5
    small = np.array([[4, 4], [8, 2]])
    np.testing.assert_array_equal(capped_counts(small), small)


def test_an_image_too_big_for_memory_is_refused_before_drawing(gl_context):
    import resource

    from curvepatch.renderer.output.offscreen import MAX_IN_MEMORY_PIXELS, render

    scene = scene_of(CIRCLE, background=BACKGROUND)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    refused(SceneError, lambda: render(scene, 32768, 32768, 1, ctx=gl_context),
            r"width x height: 32768 x 32768 = 1,073,741,824 px exceeds .*render_png")
    # Nothing of the 4 GiB image was allocated (ru_maxrss is in KiB on Linux).
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 512 * 1024
    side = int(np.sqrt(MAX_IN_MEMORY_PIXELS))
    assert render(scene, side, 1, 1, ctx=gl_context).shape == (1, side, 4)  # within the limit: drawn


def test_tessellation_subdivisions_are_capped_like_the_planned_pipelines():
    from curvepatch.geometry.tessellate import MAX_SEGMENTS
    from curvepatch.renderer.pipelines.planning import capped_subdivisions

    assert capped_subdivisions(3, 10, 32, patches=False) == 3  # within every limit: unchanged
    assert capped_subdivisions(10**9, 1, 32, patches=False) * 32 <= MAX_SEGMENTS  # one piece: the edge clip
    many = capped_subdivisions(10**9, 100_000, 32, patches=False)
    assert many >= 1 and 100_000 * (many * 32 + 1) <= MAX_PLANNED_VERTICES
    s = capped_subdivisions(10**9, 1024, 32, patches=True)
    assert s >= 1 and 1024 * (s * 32 + 1) ** 2 <= MAX_PLANNED_VERTICES
    assert capped_subdivisions(10**9, 10**8, 32, patches=True) == 1  # never below one sub-domain


def test_an_extreme_weight_ratio_draws_in_every_pipeline_without_hanging(gl_context):
    """The fuzzer's hang: weights [1, 2e8, 1] bound the level at billions of segments; the tessellation
    pipeline instanced that many sub-domains (minutes, gigabytes) where compute and cpu clip."""
    from curvepatch.renderer import render

    scene = scene_of({"type": "bezier", "control_points": [[0, 0], [1, 1], [2, 0]], "weights": [1, 2e8, 1]},
                     background=BACKGROUND)
    start = time.perf_counter()
    images = {pipeline: np.asarray(render(scene, 64, 48, 1, pipeline, ctx=gl_context)) for pipeline in PIPELINES}
    assert time.perf_counter() - start < 30.0
    for pipeline, image in images.items():
        assert drawn_pixels(image) > 20, pipeline
    difference = np.abs(images["tessellation"].astype(int) - images["compute"].astype(int)).max(axis=-1)
    assert np.mean(difference > 48) < 0.02


def test_the_cpu_pipeline_has_the_gpu_degree_limit(gl_context):
    from curvepatch.renderer import render

    points = [[float(i), float((i * 7) % 5)] for i in range(500)]
    scene = scene_of({"type": "bezier", "control_points": points})
    start = time.perf_counter()
    for pipeline in PIPELINES:
        refused(GpuLimitError, lambda: render(scene, 32, 24, 1, pipeline, ctx=gl_context),
                rf"objects\[0\]: pieces\[0\]: degree 499 exceeds the .*limit of {MAX_CURVE_DEGREE}")
    assert time.perf_counter() - start < 20.0


# -- overflowing and degenerate geometry ----------------------------------------------------------

@pytest.mark.parametrize("obj", [
    {**CIRCLE, "transform": {"translate": [1e308, 0]}},
    {"type": "patch_set", "model": "teapot", "transform": {"scale": 1e300}},
    {"type": "torus", "major_radius": 1e308},
    {"type": "bezier", "control_points": [[0, 0], [2e300, 1]]},
    {"type": "parametric", "x": "t", "y": "t", "domain": [0, 1e308]},
    {**CIRCLE, "transform": {"translate": [1e200, 0, 0]}},
], ids=["translate", "teapot-scale", "major-radius", "coordinate", "domain", "off-screen"])
def test_coordinates_beyond_the_limit_are_refused_at_load(obj):
    error = refused(SceneError, lambda: Scene.loads(json.dumps({"objects": [CIRCLE, obj]}), source="s.json"),
                    rf"s\.json: objects\[1\]: its world coordinates .* limit of {re.escape(f'{MAX_COORDINATE:g}')}")
    assert "nan" not in str(error)


@pytest.mark.parametrize("obj", [
    {**CIRCLE, "transform": {"scale": 1e-300}},
    {"type": "patch_set", "model": "teapot", "transform": {"scale": 1e-300}},
    {"type": "sphere", "radius": 1e-30},
], ids=["circle-scale", "teapot-scale", "sphere-radius"])
def test_extents_below_float32_resolution_are_refused_at_load(obj):
    refused(SceneError, lambda: scene_of(CIRCLE, obj),
            rf"objects\[1\]: its world extent .* limit of {re.escape(f'{MIN_EXTENT:g}')}")


def test_a_domain_whose_width_overflows_is_refused():
    refused(GeometryError, lambda: geometry.ParametricCurve("t", "t", domain=(-1e308, 1e308)), "hi - lo overflows")


def test_an_edit_beyond_the_limit_keeps_the_old_geometry():
    scene = scene_of({"type": "bezier", "control_points": [[0, 0], [1, 1]]})
    obj = scene.objects[0]
    refused(SceneError, lambda: obj.update(control_points=[[0, 0], [1e300, 1]]), r"objects\[0\]: its world")
    np.testing.assert_array_equal(obj.geometry.control_points, [[0, 0], [1, 1]])
    assert obj.revision == 0


def test_the_camera_fit_is_finite_or_refused():
    from curvepatch.renderer.scene.camera import require_finite_camera

    for obj in ({**CIRCLE, "transform": {"scale": 1e-15}}, {"type": "bezier", "control_points": [[1e15, 2]] * 3}):
        camera = scene_of(obj).resolve_camera(64, 48)
        assert np.all(np.isfinite(camera.eye)) and 0 < camera.lens.near < camera.lens.far
    bad = Camera.look_at([0.0, 0.0, 1.0], [0.0, 0.0, 0.0], far=float("inf"))
    refused(SceneError, lambda: require_finite_camera(bad), "camera: the fitted camera is not finite")


def _view_frame():
    from curvepatch.renderer.pipelines.frame import FrameState

    camera = Camera.look_at([0.0, 0.0, 5.0], [0.0, 0.0, 0.0], near=0.1, far=100.0)
    return FrameState(camera, (64, 48), (64, 48), (0, 0), (), 0.5, None)


def _box(lo, hi):
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], float)


def test_outside_view_culls_only_boxes_wholly_outside():
    frame = _view_frame()
    assert not outside_view(frame, _box([-1, -1, -1], [1, 1, 1]))
    assert not outside_view(frame, _box([-100, -1, -1], [100, 1, 1]))  # straddles the view
    assert not outside_view(frame, _box([-50, -50, -200], [50, 50, 200]))  # holds the eye
    assert outside_view(frame, _box([1e6, -1, -1], [1e6 + 2, 1, 1]))  # beside
    assert outside_view(frame, _box([-1, -1, 10], [1, 1, 12]))  # behind the eye
    assert outside_view(frame, _box([-1, -1, -1e4], [1, 1, -1e4 + 1]))  # beyond the far plane
    assert not outside_view(frame, None)


@pytest.mark.parametrize("pipeline", PIPELINES)
def test_off_screen_objects_are_culled_and_the_visible_one_drawn(gl_context, pipeline):
    from curvepatch.renderer import render

    far = {"transform": {"translate": [1e6, 0, 0]}}
    scene = scene_of({"type": "sphere"}, {"type": "sphere", **far},
                     {"type": "bezier", "control_points": [[0, 0], [1, 1], [2, 0]], **far},
                     camera={"eye": [0, 0, 5], "target": [0, 0, 0]}, background=BACKGROUND)
    start = time.perf_counter()
    image = render(scene, 64, 48, 1, pipeline, ctx=gl_context)
    assert time.perf_counter() - start < 30.0
    assert drawn_pixels(image) > 200


VISIBLE_REPRODUCERS = {
    "tiny-scale": {**CIRCLE, "transform": {"scale": 1e-15}},
    "large-scale": {"type": "patch_set", "model": "teapot", "transform": {"scale": 1e12}},
    "far-translate": {**CIRCLE, "transform": {"translate": [1e15, 0]}},
    "huge-radius": {"type": "torus", "major_radius": 1e15, "minor_radius": 1e14},
    "point-curve": {"type": "bezier", "control_points": [[1, 1], [1, 1], [1, 1]], "style": {"width": 6}},
}


@pytest.mark.parametrize("pipeline", PIPELINES)
@pytest.mark.parametrize("name", VISIBLE_REPRODUCERS)
def test_a_visible_valid_scene_is_never_background_only(gl_context, pipeline, name):
    from curvepatch.renderer import render

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        image = render(scene_of(VISIBLE_REPRODUCERS[name], background=BACKGROUND), 64, 48, 1, pipeline,
                       ctx=gl_context)
    assert drawn_pixels(image) > 0


# -- expression curves: poles, presets ----------------------------------------------------------------

@pytest.mark.parametrize("y, domain", [("1/(t - 0.1234567)", (0, 1)), ("tan(t)", (0, 3)), ("abs(t)/t", (-1.1, 1))])
def test_a_pole_or_a_step_between_samples_is_refused(y, domain):
    refused(GeometryError, lambda: geometry.ParametricCurve("t", y, domain=domain), "jumps .* split the domain")


@pytest.mark.parametrize("y, domain", [("sqrt(abs(t))", (-1, 1)), ("abs(t)^0.1", (-1, 1)), ("exp(50*t)", (0, 1)),
                                       ("sin(1/t)", (0.01, 1)), ("1/t", (0.001, 1)), ("t^3", (-1, 1))])
def test_continuous_curves_with_steep_parts_are_kept(y, domain):
    curve = geometry.ParametricCurve("t", y, domain=domain)
    assert np.all(np.isfinite(curve.sample(64)))


def test_a_pole_in_a_scene_names_the_object():
    obj = {"type": "parametric", "x": "t", "y": "1/(t - 0.1234567)", "domain": [0, 1]}
    refused(SceneError, lambda: scene_of(CIRCLE, obj), r"objects\[1\]: domain: the curve jumps")


def test_a_preset_parameter_named_name_is_refused_as_a_parameter():
    obj = {"type": "parametric", "preset": "circle", "parameters": {"name": 1}}
    refused(SceneError, lambda: scene_of(obj), r"objects\[0\]: name: not a parameter of the 'circle' preset")


def test_expression_errors_quote_an_excerpt():
    error = refused(GeometryError, lambda: geometry.ParametricCurve("t+)" + "t" * 100_000, "t"), "unexpected '\\)'")
    assert len(str(error)) < 300


def test_long_values_are_cut_in_messages():
    refused(SceneError, lambda: scene_of({"type": "x" * 100_000}), r"objects\[0\]\.type: expected one of")
    refused(SceneError, lambda: scene_of({**CIRCLE, "k" * 100_000: 1}), "unknown key")


# -- geometry answers ---------------------------------------------------------------------------------

def test_catmull_rom_alpha_lies_in_the_unit_interval():
    points = [[0, 0], [1, 1], [2, 0]]
    refused(GeometryError, lambda: geometry.CatmullRomSpline(points, parameterization=2.0), "alpha must be <= 1")
    assert geometry.CatmullRomSpline(points, parameterization=1.0).segment_count == 2


def test_curvature_where_points_coincide_is_the_documented_inf():
    assert geometry.BezierCurve([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]).curvature(0.5) == np.inf
    assert "coincide" in geometry.Curve.curvature.__doc__


def test_a_closed_bspline_with_knots_names_the_object():
    obj = {"type": "bspline", "control_points": [[0, 0], [1, 1], [2, 0], [3, 1]], "closed": True,
           "knots": [0, 0, 0, 0, 1, 1, 1, 1]}
    refused(SceneError, lambda: scene_of(obj), r"objects\[0\]: knots: a closed B-spline")


# -- one error path from the public API --------------------------------------------------------------

def test_wrong_python_types_name_the_argument(tmp_path):
    from curvepatch.renderer import render

    refused(TypeError, lambda: Scene.load(None), "path: expected a scene file path")
    refused(DOCUMENTED + (TypeError,), lambda: geometry.PatchSet.load(None), "path: expected a file path")
    refused(TypeError, lambda: Scene().add([1, 2]), "spec: ")
    refused(TypeError, lambda: render(None), "scene: expected a Scene")
    refused(TypeError, lambda: render({}), "scene: expected a Scene")


def test_render_refuses_a_camera_that_is_no_camera(gl_context):
    from curvepatch.renderer import render

    refused(TypeError, lambda: render(scene_of(CIRCLE), 16, 16, 1, camera="x", ctx=gl_context),
            "camera: expected a Camera")


def test_gpu_evaluator_input_errors(gl_context):
    from curvepatch.renderer import GpuEvaluator

    evaluator = GpuEvaluator(gl_context)
    refused(GeometryError, lambda: evaluator.evaluate_curves(["x"], [0.5]), r"curves\[0\]: expected a curve")
    huge = geometry.BezierCurve([[0.0, 0.0], [1e308, 1.0], [2.0, 0.0]])
    refused(GeometryError, lambda: evaluator.evaluate_curves([huge], [0.1, 0.5, 0.7, 0.9]),
            "beyond the range of the GPU's float32 .* overflows")
    # Representable in float32, but the normal's cross product of 1e30-sized derivatives overflows.
    overflowing = geometry.BezierPatch([[[0, 0, 0], [1e30, 0, 0]], [[0, 1e30, 0], [1e30, 1e30, 1e30]]])
    error = refused(GeometryError, lambda: evaluator.patch_normals([overflowing], [0.5], [0.5]),
                    "the input overflows float32 arithmetic")
    assert "driver" not in str(error)
    # Positions of a curve near float32's maximum stay finite (convex combinations); its derivatives do not.
    steep = geometry.BezierCurve([[0.0, 0.0], [3e38, 3e38], [-3e38, 3e38], [3e38, 0.0]])
    assert np.all(np.isfinite(evaluator.evaluate_curves([steep], np.linspace(0, 1, 5))))
    refused(GeometryError, lambda: evaluator.curve_derivatives([steep], np.linspace(0, 1, 5), order=1),
            "results are not finite: the input overflows float32")


def test_render_errors_name_the_file_and_the_object(gl_context, tmp_path):
    from curvepatch.renderer import render

    path = tmp_path / "deep.json"
    points = [[float(i), float(i % 3)] for i in range(MAX_CURVE_DEGREE + 2)]
    path.write_text(json.dumps({"objects": [CIRCLE, {"type": "bezier", "control_points": points}]}))
    scene = Scene.load(path)
    refused(GpuLimitError, lambda: render(scene, 32, 24, 1, "tessellation", ctx=gl_context),
            rf"{path}: objects\[1\]: pieces\[0\]: degree {MAX_CURVE_DEGREE + 1}")


def test_camera_errors_name_the_file(tmp_path):
    path = tmp_path / "cam.json"
    path.write_text(json.dumps({"objects": [CIRCLE], "camera": {"eye": [0, 0, 1], "up": [0, 0, 1]}}))
    scene = Scene.load(path)
    refused(SceneError, lambda: scene.resolve_camera(64, 48), rf"{re.escape(str(path))}: camera\.up: is parallel")


def test_no_display_names_the_backends_tried(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["CURVEPATCH_BACKEND"] = "window"
    scene = tmp_path / "s.json"
    scene.write_text(json.dumps({"objects": [CIRCLE]}))
    result = subprocess.run([sys.executable, "-m", "curvepatch.renderer.cli", "render", str(scene), "-o",
                             str(tmp_path / "o.png"), "--width", "16", "--height", "16"],
                            env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode != 0
    assert "tried: window" in result.stderr and "Traceback" not in result.stderr, result.stderr
    assert not (tmp_path / "o.png").exists()


def test_the_domain_error_is_a_geometry_error():
    # One error path: DomainError is caught by whoever catches GeometryError.
    assert issubclass(DomainError, GeometryError) and issubclass(SceneError, ValueError)


def test_orienting_a_patch_file_near_float64s_range_is_a_clear_error_without_warnings(tmp_path):
    rows = "\n".join(f"{k % 4},{k // 4},1e308" for k in range(16))
    path = tmp_path / "huge.txt"
    path.write_text("1\n" + ",".join(str(k) for k in range(1, 17)) + f"\n16\n{rows}\n")
    refused(GeometryError, lambda: geometry.PatchSet.load(path), r"orient: .*1e\+308.*orient=None")
    assert len(geometry.PatchSet.load(path, orient=None)) == 1
