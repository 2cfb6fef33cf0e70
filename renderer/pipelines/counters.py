"""What a frame drew: :class:`DrawStats`, and the pooled ``GL_PRIMITIVES_GENERATED`` queries that count
the segments and triangles the GPU generated."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import moderngl

from curvepatch.renderer.scene.fields import plural


@dataclass
class DrawStats:
    """What the last :meth:`SceneRenderer.draw` drew.

    ``curve_pieces`` and ``patches``: the exact Bezier pieces and patches
    (an expression curve counts as one piece). ``segments`` and
    ``triangles``: the line segments of the curves and the triangles of the
    surfaces the GPU generated for them this frame, measured with a
    ``GL_PRIMITIVES_GENERATED`` query around each object's draw (overlays
    such as control polygons are not counted). ``objects``: the visible objects.
    """

    curve_pieces: int = 0
    patches: int = 0
    segments: int = 0
    triangles: int = 0
    objects: int = 0

    def summary(self) -> str:
        """``"1200 segments, 5400 triangles (33 curve pieces, 61 patches)"``: the window title's counts."""
        return (f"{plural(self.segments, 'segment')}, {plural(self.triangles, 'triangle')} "
                f"({plural(self.curve_pieces, 'curve piece')}, {plural(self.patches, 'patch', 'patches')})")


#: Queries of released :class:`PrimitiveCounter` s, per context.
_FREE_QUERIES: "weakref.WeakKeyDictionary[moderngl.Context, list]" = weakref.WeakKeyDictionary()


class PrimitiveCounter:
    """``GL_PRIMITIVES_GENERATED`` queries around draws, read together once the frame is drawn.

    The query counts what the last vertex-processing stage emits: one
    triangle per surface triangle from ``render/surface.geom``, and
    :data:`STROKE_TRIANGLES_PER_SEGMENT` per line segment from
    ``render/stroke.geom`` (segments wholly behind the eye emit nothing).
    Queries are pooled and reused frame after frame; moderngl cannot release
    one, so :meth:`release` hands the pool to the next counter of the same
    context (a viewer switching pipelines creates no new queries).
    """

    #: ``render/stroke.geom`` expands each line segment into a 4-vertex triangle strip: 2 triangles.
    STROKE_TRIANGLES_PER_SEGMENT = 2

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._pool: list = []
        self._used: list[tuple[object, bool]] = []  # (query, counts strokes)

    def start_frame(self) -> None:
        self._used = []

    def count(self, draw, strokes: bool) -> None:
        """Run ``draw()`` inside a query; ``strokes``: it draws curves (else surfaces)."""
        if len(self._used) == len(self._pool):
            free = _FREE_QUERIES.get(self.ctx)
            self._pool.append(free.pop() if free else self.ctx.query(primitives=True))
        query = self._pool[len(self._used)]
        self._used.append((query, strokes))
        with query:
            draw()

    def release(self) -> None:
        """Give the queries back to the context's free list (for the next counter to reuse)."""
        _FREE_QUERIES.setdefault(self.ctx, []).extend(self._pool)
        self._pool, self._used = [], []

    def totals(self) -> tuple[int, int]:
        """``(segments, triangles)`` of the draws counted since :meth:`start_frame` (waits for the GPU)."""
        segments = triangles = 0
        for query, strokes in self._used:
            if strokes:
                segments += query.primitives // self.STROKE_TRIANGLES_PER_SEGMENT
            else:
                triangles += query.primitives
        return segments, triangles
