"""Render pipelines: how curves and patches reach the rasterizer.

* ``"tessellation"`` (default): curves through the GPU core's isolines
  evaluation stage, patches through its quads stage, drawn directly.
* ``"compute"``: a compute shader writes vertex and index buffers, then an
  ordinary draw (for drivers without tessellation shaders).
* ``"cpu"``: the float64 CPU reference tessellates; the GPU only rasterizes.

All three share the stroke, point and surface shading stages and the frame
structure of :class:`~renderer.pipelines.base.SceneRenderer`, so the same
scene gives the same image within the golden-image tolerance.
"""

from __future__ import annotations

from curvepatch.renderer.pipelines.base import SceneRenderer
from curvepatch.renderer.pipelines.compute import ComputePipeline
from curvepatch.renderer.pipelines.cpu import CpuPipeline
from curvepatch.renderer.pipelines.tessellation import TessellationPipeline

PIPELINE_CLASSES = {
    "tessellation": TessellationPipeline,
    "compute": ComputePipeline,
    "cpu": CpuPipeline,
}

__all__ = ["PIPELINE_CLASSES", "SceneRenderer"]
