"""Scenes built from Python: geometry objects with keyword styles, images and frames that display in Jupyter,
the reprs, and KappaCurve's ConvergenceWarning with the loader's object path."""

from __future__ import annotations

import io
import warnings

import numpy as np
import pytest

import curvepatch
from curvepatch import geometry, renderer
from curvepatch.renderer.output.display import Frames, Image
from curvepatch.renderer.scene.kinds import OBJECT_KINDS
from curvepatch.renderer.scene.scene import kind_of

ARC = [[1, 0], [1, 1], [0, 1]]
UNCONVERGED_KAPPA = [[0, 0], [1, 2], [3, 1], [4, 0]]


def _geometry_objects():
    """One geometry object of each class the kinds table is made of, and the kind it should draw as."""
    net = np.stack([*np.meshgrid(np.linspace(0, 1, 3), np.linspace(0, 1, 3), indexing="ij"), np.zeros((3, 3))], -1)
    return [
        (geometry.BezierCurve(ARC, weights=[1, np.sqrt(0.5), 1]), "bezier"),
        (geometry.HermiteCurve([0, 0], [1, 0], [1, 1], [1, -1]), "hermite"),
        (geometry.CatmullRomSpline([[0, 0], [1, 2], [3, 2], [4, 0]]), "catmull_rom"),
        (geometry.BSplineCurve(np.random.default_rng(0).random((6, 3)), degree=3), "bspline"),
        (geometry.ParametricCurve.preset("helix"), "parametric"),
        (geometry.KappaCurve([[0, 0], [1, 1], [2, 0]]), "kappa"),
        (geometry.BezierPatch(net), "bezier_patch"),
        (geometry.nurbs_sphere(), "bspline_surface"),
        (geometry.teapot(), "patch_set"),
        (geometry.hair_strands(12), "hair"),
    ]


@pytest.mark.parametrize("value, kind", _geometry_objects(), ids=lambda v: v if isinstance(v, str) else "")
def test_a_geometry_object_takes_the_first_kind_of_the_table_made_of_its_class(value, kind):
    assert kind_of(value) == kind
    assert isinstance(value, OBJECT_KINDS[kind].geometry)
    obj = renderer.Scene([value]).objects[0]
    assert obj.kind == kind and obj.geometry is value and obj.python_object


def test_a_value_that_is_no_geometry_is_refused_naming_the_classes():
    with pytest.raises(TypeError, match=r"objects\[0\]: expected a scene-object dictionary .*BezierCurve.*got Mesh"):
        renderer.Scene([geometry.Mesh.__new__(geometry.Mesh)])
    with pytest.raises(TypeError, match="spec: objects\\[0\\].*got list"):
        renderer.Scene().add([[0, 0], [1, 1]])


def test_keyword_styles_are_validated_like_a_file_style():
    scene = renderer.Scene()
    curve = scene.add(geometry.BezierCurve(ARC), color="crimson", width=5, name="arc", label="an arc")
    assert curve.style.width == 5 and curve.name == "arc" and curve.label.text == "an arc"
    assert np.allclose(curve.style.color[:3], scene.add({"type": "bezier", "control_points": ARC},
                                                        style={"color": "crimson"}).style.color[:3])
    spec = scene.add({"type": "bezier", "control_points": ARC, "style": {"color": "blue", "width": 2}}, width=7)
    assert spec.style.width == 7 and spec.style_json == {"color": "blue", "width": 7}
    with pytest.raises(renderer.SceneError, match=r"objects\[3\]\.style\.width"):
        scene.add(geometry.BezierCurve(ARC), width=-1)
    with pytest.raises(renderer.SceneError, match=r"objects\[3\]\.style\.colour: unknown key 'colour' \(did you mean 'color'\?\)"):
        scene.add(geometry.BezierCurve(ARC), colour="red")
    surface = scene.add(geometry.nurbs_sphere(), shading="zebra", zebra_stripes=6)
    assert surface.style.shading == "zebra" and surface.style.zebra_stripes == 6


def test_a_python_object_draws_its_control_polygon():
    scene = renderer.Scene()
    curve = scene.add(geometry.BezierCurve(ARC), control_polygon=True, control_points=True)
    assert np.array_equal(curve.control_polygon(), np.asarray(ARC, dtype=float))
    spline = scene.add(geometry.CatmullRomSpline([[0, 0], [1, 2], [3, 2], [4, 0]]), control_points=True)
    assert np.array_equal(spline.control_polygon(), [[0, 0], [1, 2], [3, 2], [4, 0]])
    image = np.asarray(renderer.render(scene, width=120, height=80, samples=1))
    bare = np.asarray(renderer.render(renderer.Scene([geometry.BezierCurve(ARC),
                                                      geometry.CatmullRomSpline([[0, 0], [1, 2], [3, 2], [4, 0]])]),
                                      width=120, height=80, samples=1))
    assert np.count_nonzero(np.abs(image.astype(int) - bare.astype(int)).max(axis=-1) > 60) > 20  # polygon and dots


def test_python_objects_refuse_save_and_update_with_the_fix():
    scene = renderer.Scene([geometry.BezierCurve(ARC)])
    with pytest.raises(renderer.SceneError, match=r"objects\[0\]: .*Python BezierCurve.*add it as a dictionary"):
        scene.to_json()
    with pytest.raises(renderer.SceneError, match="update"):
        scene.objects[0].update(control_points=ARC)


def test_the_constructor_takes_json_settings_camera_and_background():
    scene = renderer.Scene([geometry.teapot()], settings={"width": 320, "height": 200},
                           camera={"azimuth_deg": 30}, background={"type": "solid", "color": "white"})
    assert (scene.settings.width, scene.settings.height) == (320, 200)
    assert scene.background.top[:3] == scene.background.bottom[:3]
    saved = renderer.Scene([{"type": "bezier", "control_points": ARC}], settings={"width": 320}).to_json()
    assert saved["settings"] == {"width": 320}
    with pytest.raises(renderer.SceneError, match="settings.width"):
        renderer.Scene(settings={"width": 0})


def test_reprs_say_what_the_scene_holds():
    scene = renderer.Scene([geometry.BezierCurve(ARC), geometry.teapot()], title="tea")
    scene.add(geometry.hair_strands(4), name="hair", visible=False)
    text = repr(scene)
    assert text.startswith("<Scene 'tea', 3 objects [bezier, patch_set, hair 'hair'], 3D, 1280x800")
    assert "tessellation pipeline" in text
    assert repr(scene.objects[2]) == "<SceneObject objects[2]: hair 'hair' (curves, a Python HairStrands, hidden)>"
    assert len(repr(renderer.Scene([{"type": "bezier", "control_points": ARC}] * 9))) < 200


def test_render_returns_an_image_that_displays_and_stays_an_array(tmp_path):
    scene = renderer.Scene([geometry.BezierCurve(ARC)])
    scene.add(geometry.CatmullRomSpline([[0, 0], [1, 2], [3, 2], [4, 0]]), color="crimson", width=3)
    image = renderer.render(scene, width=96, height=64, samples=1)
    assert isinstance(image, Image) and isinstance(image, np.ndarray)
    assert image.shape == (64, 96, 4) and image.dtype == np.uint8
    from PIL import Image as PILImage

    shown = np.asarray(PILImage.open(io.BytesIO(image._repr_png_())))
    assert np.array_equal(shown, np.asarray(image))
    assert (np.asarray(image)[..., :3] < 128).any()  # the curves are drawn
    # numpy operations give plain arrays, crops stay images, and save_png takes either
    assert type(image.astype(np.float64) / 255.0) is np.ndarray and type(image.mean()) is np.float64
    assert type(image == 0) is np.ndarray and isinstance(image[:10], Image)
    assert image.astype(np.float64)._repr_png_() is None
    renderer.save_png(image, tmp_path / "a.png")
    image.save(tmp_path / "b.png")
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_render_turntable_is_exported_and_returns_displayable_frames():
    assert curvepatch.render_turntable is renderer.render_turntable
    frames = renderer.render_turntable(renderer.Scene([geometry.teapot()]), 3, width=48, height=32, samples=1)
    assert isinstance(frames, Frames) and len(frames) == 3 and all(isinstance(f, Image) for f in frames)
    assert frames.info.width == 48 and frames.info.height == 32
    html = frames._repr_html_()
    assert html.startswith('<img src="data:image/png;base64,') and "3 turntable frames" in html
    assert frames._repr_png_() == frames[0]._repr_png_()


def test_kappa_warns_when_it_stops_unconverged():
    with pytest.warns(geometry.ConvergenceWarning, match="stopped unconverged after 500 iterations"):
        curve = geometry.KappaCurve(UNCONVERGED_KAPPA)
    assert not curve.converged
    assert curvepatch.ConvergenceWarning is geometry.ConvergenceWarning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert geometry.KappaCurve([[0, 0], [1, 1], [2, 0]]).converged  # a converged solve is silent


def test_the_scene_loader_reports_the_warning_with_the_object_path():
    text = ('{"objects": [{"type": "bezier", "control_points": [[0, 0], [1, 1]]},'
            f' {{"type": "kappa", "points": {UNCONVERGED_KAPPA}}}]}}')
    with pytest.warns(geometry.ConvergenceWarning) as caught:
        renderer.Scene.loads(text)
    messages = [str(w.message) for w in caught]
    assert len(messages) == 1 and messages[0].startswith("objects[1]: KappaCurve: stopped unconverged")
    with pytest.warns(geometry.ConvergenceWarning, match=r"^objects\[0\]: KappaCurve"):
        renderer.Scene().add({"type": "kappa", "points": UNCONVERGED_KAPPA})
