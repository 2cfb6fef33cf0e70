"""The object-level screen-count bound (:class:`renderer.pipelines.control_buffers.NetExtent`) that lets the
tessellation pipeline skip the per-net bound: it must never be below the per-net counts the GPU's control
stage computes (:func:`geometry.tessellate.net_segment_counts`), and it must be tight enough to be taken on real
scenes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curvepatch.renderer.scene.camera import Camera
from curvepatch.geometry.tessellate import net_segment_counts
from curvepatch.renderer.pipelines.control_buffers import NetExtent

VIEWPORT = (800, 600)


def _mvp(eye, target, projection: str, fov_deg: float = 40.0, aspect: float = 800 / 600) -> np.ndarray:
    camera = Camera.look_at(eye, target, projection=projection, fov_deg=fov_deg, height=6.0)
    return camera.projection_matrix(aspect) @ camera.view_matrix()


def _nets(rng: np.random.Generator, count: int, shape: tuple[int, int], rational: bool, spread: float) -> np.ndarray:
    """Random homogeneous nets (q = (w P, w)) of ``shape`` control points, near the origin."""
    centres = rng.uniform(-2.0, 2.0, (count, 1, 1, 3))
    points = centres + rng.normal(0.0, spread, (count, *shape, 3))
    weights = rng.uniform(0.2, 3.0, (count, *shape, 1)) if rational else np.ones((count, *shape, 1))
    return np.concatenate([points * weights, weights], axis=-1)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(["cubic", "degree 7", "bicubic", "biquadratic x cubic"]),
       rational=st.booleans(), projection=st.sampled_from(["perspective", "orthographic"]),
       distance=st.floats(3.0, 60.0), spread=st.floats(0.01, 1.5), count=st.sampled_from([1, 50]))
def test_the_extent_bound_is_at_least_every_nets_screen_count(seed, kind, rational, projection, distance, spread,
                                                              count):
    """Random nets and cameras. With one polynomial net the bound comes within 1% of its count (measured:
    1.005 to 7 times it, median 1.2; rational nets 2 to 20 times), so a missing term shows."""
    rng = np.random.default_rng(seed)
    shape = {"cubic": (4, 1), "degree 7": (8, 1), "bicubic": (4, 4), "biquadratic x cubic": (3, 4)}[kind]
    patches = shape[1] > 1
    groups = [_nets(rng, count, shape, rational, spread)]
    if not patches and count > 1:
        groups.append(_nets(rng, 20, (3, 1), rational, spread))  # objects mix degrees: one group per shape
    direction = rng.normal(size=3)
    eye = direction / np.linalg.norm(direction) * distance
    mvp = _mvp(eye, rng.uniform(-1.0, 1.0, 3), projection)
    extent = NetExtent.of(groups, patches)
    tolerance = float(rng.uniform(0.1, 2.0))
    bound = extent.count_bound(mvp, VIEWPORT, tolerance)
    exact = np.concatenate([net_segment_counts(nets, tolerance, patches, mvp, VIEWPORT).reshape(len(nets), -1)
                            for nets in groups])
    if bound is None:  # only when a corner of the control-point box is at or behind the eye
        corners = np.array(np.meshgrid(*extent.box.T)).reshape(3, -1).T
        assert (np.concatenate([corners, np.ones((8, 1))], axis=1) @ mvp[3]).min() < 1e-3 * distance
        return
    assert np.isfinite(exact).any()
    assert bound >= np.nanmax(exact) * (1.0 - 1e-12)


def test_a_box_reaching_behind_the_eye_gives_no_bound():
    rng = np.random.default_rng(3)
    nets = _nets(rng, 10, (4, 1), False, 0.3)
    extent = NetExtent.of([nets], patches=False)
    inside = _mvp((0.0, 0.0, 0.5), (0.0, 0.0, -1.0), "perspective")  # the eye sits inside the control-point box
    assert extent.count_bound(inside, VIEWPORT, 0.5) is None
    assert extent.count_bound(_mvp((0.0, 0.0, 30.0), (0.0, 0.0, 0.0), "perspective"), VIEWPORT, 0.5) is not None


def test_weights_at_or_below_zero_give_no_extent():
    rng = np.random.default_rng(4)
    nets = _nets(rng, 5, (3, 1), True, 0.5)
    nets[2, 1] *= -1.0  # a negative weight: no quotient-rule bound
    assert NetExtent.of([nets], patches=False) is None
    assert NetExtent.of([], patches=False) is None


@pytest.mark.parametrize("example", ["hair", "demo"])
def test_the_pipeline_takes_the_extent_bound_on_the_examples(gl_context, example, monkeypatch):
    """At the examples' own cameras the hair objects' extent bounds are within the cap, so no frame bounds
    their nets one by one (that would cost seconds a frame for 100,000 strands); the image equals the one
    drawn with the per-net bound everywhere. (Small objects may still take the per-net path: the NURBS
    sphere's rational bound, for one, is about twice its per-net count.)"""
    from curvepatch.renderer.output.offscreen import render
    from curvepatch.renderer.pipelines.control_buffers import GpuPrimitives
    from curvepatch.renderer.scene.builtin import load_example

    per_net = GpuPrimitives.screen_segments
    bounded: list[int] = []

    def only_small_objects(self, *args):
        bounded.append(self.count)
        assert self.count < 1000, f"the per-net screen bound ran over {self.count} nets"
        return per_net(self, *args)

    with monkeypatch.context() as patch:
        patch.setattr(GpuPrimitives, "screen_segments", only_small_objects)
        fast = render(load_example(example), 240, 180, samples=1, pipeline="tessellation", ctx=gl_context)
    with monkeypatch.context() as patch:
        patch.setattr(GpuPrimitives, "screen_subdivisions",
                      lambda self, mvp, viewport, tol, cap: -(-per_net(self, mvp, viewport, tol) // cap))
        everywhere = render(load_example(example), 240, 180, samples=1, pipeline="tessellation", ctx=gl_context)
    np.testing.assert_array_equal(fast, everywhere)
