"""The render programs shared by every pipeline: compiled once per context, looked up by key."""

from __future__ import annotations

import moderngl

from curvepatch import shaders


def build_program(ctx: moderngl.Context, vertex: str, fragment: str, geometry: str | None = None,
                  tess_control: str | None = None, tess_evaluation: str | None = None,
                  defines: dict | None = None) -> moderngl.Program:
    """Compile and link named shader files (the loader resolves includes and maps error lines)."""
    stages = {"geometry": geometry, "tess_control": tess_control, "tess_evaluation": tess_evaluation}
    return shaders.compile_program(ctx, vertex=vertex, fragment=fragment, defines=defines or {},
                                   **{k: v for k, v in stages.items() if v is not None})


class Programs:
    """The shared render programs of one context, looked up by key.

    The loader compiles each program once per context and keeps it for the
    context's lifetime, so they are never released here; the local table
    only skips re-reading the sources on every lookup.
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._table: dict[str, moderngl.Program] = {}

    def get(self, key: str, **stages) -> moderngl.Program:
        """The program ``key``, built from ``stages`` (:func:`build_program`'s arguments) the first time."""
        program = self._table.get(key)
        if program is None:
            program = self._table[key] = build_program(self.ctx, **stages)
        return program

    @property
    def background(self):
        return self.get("background", vertex="render/fullscreen.vert", fragment="render/background.frag")

    @property
    def composite(self):
        return self.get("composite", vertex="render/fullscreen.vert", fragment="render/composite.frag")

    @property
    def lines(self):
        return self.get("lines", vertex="render/stroke.vert", geometry="render/stroke.geom",
                        fragment="render/stroke.frag")

    @property
    def points(self):
        return self.get("points", vertex="render/points.vert", geometry="render/points.geom",
                        fragment="render/points.frag")

    def mesh(self, curvature: bool = False):
        """Mesh surfaces; ``curvature`` adds the per-pixel curvature colour (reads the patch buffers)."""
        return self.get(f"mesh-{curvature}", vertex="render/surface.vert", geometry="render/surface.geom",
                        fragment="render/surface.frag", defines={"CURVATURE": 1} if curvature else None)
