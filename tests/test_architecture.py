"""The contracts of docs/architecture.md hold: its worked example kind (one geometry class, one table row)
loads, saves, edits and renders through all three pipelines as written; every kind's row matches what it
builds; the geometry contracts give what the pipelines read; and the renderer tests no kind by type or name."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from curvepatch import geometry
from curvepatch.renderer.scene import kinds
from curvepatch.renderer.scene.overlays import control_polygon
from curvepatch.renderer.scene.scene import Scene

from ._render_images import compare
from .test_render_scene import KIND_EXAMPLES

ROOT = Path(__file__).resolve().parents[1]
ARCHITECTURE = ROOT / "docs" / "architecture.md"
PIPELINES = ("tessellation", "compute", "cpu")


def _example_blocks() -> list[str]:
    """The worked example's python blocks: the geometry module, the table row, the render."""
    section = ARCHITECTURE.read_text(encoding="utf-8").split("## Worked example", 1)[1]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


@pytest.fixture
def example():
    """The namespace of the doc's example after its geometry module and table row ran; the row is
    unregistered afterwards (the shipped table stays as it is)."""
    geometry_module, table_row, _ = _example_blocks()
    namespace: dict = {"__name__": "architecture_example"}
    exec(compile(geometry_module, f"{ARCHITECTURE}: geometry module", "exec"), namespace)
    exec(compile(table_row, f"{ARCHITECTURE}: table row", "exec"), namespace)
    try:
        yield namespace
    finally:
        kinds.unregister("polyline")
    assert "polyline" not in kinds.OBJECT_KINDS


def test_the_example_is_one_geometry_class_and_one_row(example):
    row = kinds.OBJECT_KINDS["polyline"]
    assert row.geometry is example["Polyline"] and row.category == kinds.CURVE and row.resizable
    line = example["Polyline"]([[0, 0], [1, 2], [3, 2]])
    assert line.has_bezier_form and line.domain == (0.0, 2.0)
    # The exact Bezier form is the curve: pieces on [k, k + 1] agree with evaluate and derivative.
    t = np.linspace(0.0, 2.0, 41)
    pieces = line.to_bezier()
    k = np.minimum(np.floor(t).astype(int), 1)
    np.testing.assert_allclose([pieces[j].evaluate(s) for j, s in zip(k, t - k)], line.evaluate(t), atol=1e-15)
    np.testing.assert_allclose(line.derivative(t), [pieces[j].derivative(s) for j, s in zip(k, t - k)])
    np.testing.assert_allclose(line.length(), np.sqrt(5.0) + 2.0, rtol=1e-12)


def test_the_example_kind_loads_saves_and_edits(example, tmp_path):
    scene = Scene.from_json({"objects": [{"type": "polyline", "points": [[0, 0], [1, 2], [2, 0]],
                                          "style": {"control_polygon": True}}]})
    obj = scene.objects[0]
    assert obj.is_curve and obj.dimension == 2 and scene.is_2d
    np.testing.assert_array_equal(control_polygon(obj)[:, :2], [[0, 0], [1, 2], [2, 0]])
    path = tmp_path / "polyline.json"
    scene.save(path)
    assert json.loads(path.read_text())["objects"][0]["points"] == [[0, 0], [1, 2], [2, 0]]
    obj.update(points=[[0, 0], [1, 2], [2, 0], [3, 3]])
    assert len(obj.curves()[0].to_bezier()) == 3 and obj.revision == 1
    assert "polyline" in kinds.resizable_kinds()


def test_the_example_kind_renders_alike_in_all_three_pipelines(example):
    _, _, render_block = _example_blocks()
    exec(compile(render_block, f"{ARCHITECTURE}: render", "exec"), example)
    images = example["images"]
    assert set(images) == set(PIPELINES)
    for other in ("compute", "cpu"):
        result = compare(images["tessellation"], images[other])
        assert result.ok, f"tessellation vs {other}: {result}"
    background = images["cpu"][0, 0].astype(int)
    drawn = np.abs(images["cpu"].astype(int) - background).max(axis=-1) > 40
    assert 0.01 < drawn.mean() < 0.5
    # Straight strokes: the drawn pixels' columns span the polyline's width across the frame.
    columns = np.flatnonzero(drawn.any(axis=0))
    assert columns[-1] - columns[0] > 0.6 * drawn.shape[1]


# -- every row matches what it builds -----------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(KIND_EXAMPLES))
def test_every_row_declares_the_geometry_it_builds(name):
    obj = Scene.from_json({"objects": [{"type": name, **KIND_EXAMPLES[name]}]}).objects[0]
    row = kinds.OBJECT_KINDS[name]
    assert obj.object_kind is row
    if row.category == kinds.CURVE:
        curves = obj.curves()
        assert curves and all(isinstance(c, row.geometry) and isinstance(c, geometry.Curve) for c in curves)
        assert obj.family is None
    elif row.category == kinds.CURVES:
        assert isinstance(obj.geometry, row.geometry) and isinstance(obj.geometry, geometry.CurveFamily)
        assert obj.family is obj.geometry and len(obj.curves()) == len(obj.geometry)
    else:
        assert isinstance(obj.geometry, row.geometry) and isinstance(obj.geometry, geometry.Surfaces)
        assert [p.control_net.tobytes() for p in obj.patches()] == \
            [p.control_net.tobytes() for p in obj.geometry.to_bezier()]
    if row.construction:
        assert all(isinstance(c, geometry.BezierCurve) for c in obj.curves())


def test_registering_a_taken_name_or_an_unknown_category_is_refused():
    row = kinds.OBJECT_KINDS["bezier"]
    with pytest.raises(ValueError, match="already registered"):
        kinds.register(row)
    with pytest.raises(ValueError, match="category"):
        kinds.ObjectKind("x", "lines", {}, lambda params, context: None, "", geometry.BezierCurve)


# -- the geometry contracts ---------------------------------------------------------------------------------
def test_surfaces_give_flat_bezier_patches():
    patch = geometry.BezierPatch(np.random.default_rng(3).uniform(-1, 1, (3, 4, 3)))
    assert patch.to_bezier() == (patch,) and isinstance(patch, geometry.Surface)
    np.testing.assert_array_equal(np.concatenate(patch.breakpoints()), [0.0, 1.0, 0.0, 1.0])
    sphere = geometry.nurbs_sphere()
    bu, bv = sphere.breakpoints()
    flat = sphere.to_bezier()
    assert len(flat) == (bu.size - 1) * (bv.size - 1)
    # Row-major: patch i * s_v + j covers cell (i, j) of the breakpoints.
    i, j = bu.size - 2, bv.size - 2  # the last cell
    u = bu[i] + 0.3 * (bu[i + 1] - bu[i])
    v = bv[j] + 0.6 * (bv[j + 1] - bv[j])
    np.testing.assert_allclose(flat[i * (bv.size - 1) + j].evaluate(0.3, 0.6), sphere.evaluate(u, v), atol=1e-14)
    patches = sphere.to_patchset()
    assert isinstance(patches, geometry.Surfaces) and not isinstance(patches, geometry.Surface)
    assert patches.dimension == 3 and len(patches.to_bezier()) == len(flat)


def test_a_family_gives_its_pieces_grouped_by_curve():
    strands = geometry.hair_strands(4, 5, seed=1)
    nets = strands.to_bezier()
    assert (nets.count, nets.degree, nets.dimension, nets.curve_count) == (16, 3, 3, 4)
    assert strands.piece_count == nets.count
    np.testing.assert_array_equal(nets.curve_of_piece, np.repeat(np.arange(4), 4))
    np.testing.assert_array_equal(nets.first_pieces(), np.tile([True, False, False, False], 4))
    for index, strand in enumerate(strands):
        np.testing.assert_allclose(nets.control_points[nets.curve_of_piece == index], strand.bezier_control_points,
                                   atol=1e-14)
    np.testing.assert_array_equal(strands.frame_points(), strands.control_points.reshape(-1, 3))


def test_a_native_curve_declares_it_and_bounds_its_own_segments():
    curve = geometry.ParametricCurve.preset("cycloid")
    assert not curve.has_bezier_form and isinstance(curve, geometry.NativeCurve)
    with pytest.raises(geometry.GeometryError, match="no exact Bezier form"):
        curve.to_bezier()
    assert "vec3 parametric_position(float t)" in curve.glsl()
    tolerance = 1e-3
    count = curve.segment_bound(tolerance)
    lo, hi = curve.domain
    polyline = curve.evaluate(np.linspace(lo, hi, count + 1))
    assert geometry.polyline_deviation(curve, polyline) <= tolerance
    coarser = curve.evaluate(np.linspace(lo, hi, count // 4 + 1))
    assert geometry.polyline_deviation(curve, coarser) > tolerance  # the bound is not wildly loose


# -- no ladders ---------------------------------------------------------------------------------------------
#: Geometry kinds a renderer module must not test for (Bezier pieces and patches, what the contracts give,
#: may be checked where they are packed).
KIND_CLASSES = ("HairStrands", "ParametricCurve", "BSplineSurface", "PatchSet", "KappaCurve", "CatmullRomSpline",
                "BSplineCurve", "HermiteCurve", "HermiteSpline", "CurveFamily", "NativeCurve")


def test_the_renderer_tests_no_kind_by_type_or_name():
    offences = []
    by_type = re.compile(rf"isinstance\([^)]*\b({'|'.join(KIND_CLASSES)})\b")
    by_name = re.compile(r"(\.kind|\bkind_name)\s*(==|!=|not in\b|in\b)")
    for path in sorted((ROOT / "renderer").rglob("*.py")):
        if path.name == "kinds.py":
            continue  # the table itself
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if by_type.search(line) or by_name.search(line):
                offences.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offences, "ask the contracts or the kinds table instead:\n" + "\n".join(offences)


#: Modules that read objects, curves and surfaces: they ask the contracts, not what attributes exist.
CONTRACT_READERS = ("renderer/scene/scene.py", "renderer/scene/overlays.py", "renderer/viewer/editing.py",
                    "renderer/pipelines/cpu.py", "renderer/pipelines/compute.py", "renderer/pipelines/tessellation.py",
                    "renderer/pipelines/control_buffers.py", "renderer/gpu/evaluator.py", "renderer/gpu/curves.py",
                    "renderer/gpu/patches.py", "renderer/gpu/packing.py")


@pytest.mark.parametrize("module", CONTRACT_READERS)
def test_contract_readers_use_no_hasattr_checks(module):
    assert "hasattr(" not in (ROOT / module).read_text(encoding="utf-8")
