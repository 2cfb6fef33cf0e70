"""curvepatch.renderer: GL contexts, GPU evaluators and pipelines, scenes, offscreen output, viewer, CLI.

Public names are imported lazily (on first attribute access), so that
``import curvepatch.renderer.cli`` and ``curvepatch --version`` never load moderngl.
"""

from __future__ import annotations

import importlib

#: public name -> module that defines it
_LAZY_EXPORTS: dict[str, str] = {
    # -- GPU core: contexts, limits, evaluators --
    "create_context": "curvepatch.renderer.gpu.context",
    "gl_info": "curvepatch.renderer.gpu.context",
    "make_current": "curvepatch.renderer.gpu.context",
    "ContextError": "curvepatch.renderer.gpu.context",
    "GLInfo": "curvepatch.renderer.gpu.context",
    "GpuEvaluator": "curvepatch.renderer.gpu.evaluator",
    "TessellationCapture": "curvepatch.renderer.gpu.capture",
    "GpuLimitError": "curvepatch.renderer.gpu.packing",
    # -- rendering: scenes, cameras, pipelines, offscreen output and image files --
    "Scene": "curvepatch.renderer.scene.scene",
    "SceneObject": "curvepatch.renderer.scene.scene",
    "SceneError": "curvepatch.renderer.scene.scene",
    "Camera": "curvepatch.renderer.scene.camera",
    "render": "curvepatch.renderer.output.offscreen",
    "render_with_info": "curvepatch.renderer.output.offscreen",
    "render_turntable": "curvepatch.renderer.output.animation",
    "Image": "curvepatch.renderer.output.display",
    "Frames": "curvepatch.renderer.output.display",
    "save_png": "curvepatch.renderer.output.images",
    "OffscreenRenderer": "curvepatch.renderer.output.offscreen",
    "SceneRenderer": "curvepatch.renderer.pipelines",
}


def __getattr__(name: str):
    module_name = _LAZY_EXPORTS.get(name)
    if module_name is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY_EXPORTS))
