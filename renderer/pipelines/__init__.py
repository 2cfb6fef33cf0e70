"""Render pipelines: how curves and patches reach the rasterizer.

* ``"tessellation"`` (default): curves through the GPU core's isolines
  evaluation stage, patches through its quads stage, drawn directly.
* ``"compute"``: a compute shader writes vertex and index buffers, then an
  ordinary draw (for drivers without tessellation shaders).
* ``"cpu"``: the float64 CPU reference tessellates; the GPU only rasterizes.

All three share the stroke, point and surface shading stages and the frame
structure of :class:`~renderer.pipelines.scene_renderer.SceneRenderer`, so the
same scene gives the same image within the golden-image tolerance.

Modules, one concern each: :mod:`.programs` (the shared render programs),
:mod:`.frame` (per-frame camera state and common uniforms), :mod:`.batches`
(GPU buffers of CPU- or kernel-made geometry and their vertex records),
:mod:`.style_uniforms` (styles as stage uniforms), :mod:`.surface_curvature`
(the curvature colour's scale), :mod:`.drawables` (the pipeline interface),
:mod:`.planning` (CPU-planned tessellation density), :mod:`.control_buffers`
(an object's control data in storage buffers), :mod:`.counters` (draw
statistics and primitive queries), :mod:`.scene_renderer` (the frame); then
one module per pipeline.
"""

from __future__ import annotations

from curvepatch.renderer.pipelines.compute import ComputePipeline
from curvepatch.renderer.pipelines.cpu import CpuPipeline
from curvepatch.renderer.pipelines.scene_renderer import SceneRenderer
from curvepatch.renderer.pipelines.tessellation import TessellationPipeline

PIPELINE_CLASSES = {
    "tessellation": TessellationPipeline,
    "compute": ComputePipeline,
    "cpu": CpuPipeline,
}

__all__ = ["PIPELINE_CLASSES", "SceneRenderer"]
