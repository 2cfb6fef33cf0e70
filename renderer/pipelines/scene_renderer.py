"""A scene's GPU resources for one pipeline, and the frame that draws them into any framebuffer.

A pipeline (``"tessellation"``, ``"compute"``, ``"cpu"``) only decides how
an object's *curves* and *surface* reach the rasterizer; the frame around
them is the same for all and lives here.

Strokes are drawn two ways. Without depth (2D scenes, overlays), each
stroke object first writes its coverage into a single-channel *layer* with
``MAX`` blending, then the layer is composited once with the object's colour
and opacity: overlapping segments, round joins and translucent strokes never
double-blend. With depth (3D curves, hair), strokes are drawn twice: the
opaque core writes depth, then the anti-aliased rim blends without writing it.
All colour output is premultiplied alpha (blend ``ONE, ONE_MINUS_SRC_ALPHA``).
Captions (an object's ``label``, :mod:`renderer.scene.captions`) and then the
scene's legend (:mod:`renderer.scene.legend`) come last: their CPU-rasterized
masks go through the same layer and composite pass.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from curvepatch.renderer.gpu.uniforms import mat4, set_uniforms
from curvepatch.renderer.pipelines.batches import LineBatch, PointBatch
from curvepatch.renderer.pipelines.counters import DrawStats, PrimitiveCounter
from curvepatch.renderer.pipelines.drawables import CurveDrawable, SurfaceDrawable
from curvepatch.renderer.pipelines.frame import FrameState
from curvepatch.renderer.pipelines.planning import blame, object_box, outside_view
from curvepatch.renderer.pipelines.programs import Programs
from curvepatch.renderer.pipelines.style_uniforms import (STROKE_CORE, STROKE_LAYER, STROKE_RIM, STROKE_THIN,
                                                          stroke_uniforms, surface_uniforms)
from curvepatch.renderer.pipelines.surface_curvature import curvature_reference
from curvepatch.renderer.scene.camera import Camera
from curvepatch.renderer.scene import legend
from curvepatch.renderer.scene.captions import Caption, boxes_overlap, caption_points, place
from curvepatch.renderer.scene.overlays import (LineSet, Overlays, curve_overlays, overlay_revision,
                                                 surface_overlays, to_3d)
from curvepatch.renderer.scene.styles import LineStyle

PREMULTIPLIED = (moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)
#: Strokes narrower than this (pixels) have next to no opaque core: one depth-tested pass without
#: depth writes draws them (hair), instead of the core + rim pair.
THIN_STROKE_PX = 2.0


@dataclass
class _Item:
    """One scene object's GPU state."""

    obj: object
    revision: int | tuple = -1  # overlays.overlay_revision of what was last built
    curves: CurveDrawable | None = None
    surface: SurfaceDrawable | None = None
    overlays: Overlays | None = None
    overlay_lines: list = field(default_factory=list)   # (LineSet, LineBatch, above: bool)
    overlay_points: list = field(default_factory=list)  # (PointSet, PointBatch)
    curvature_scale: float = 1.0
    extent: np.ndarray | None = None  # object-space points bounding the curves (layer scissor boxes)
    caption_points: np.ndarray | None = None  # world points placing a labelled object's caption
    centre: np.ndarray | None = None  # world centre of a surface's sample points (back-to-front order)
    box: np.ndarray | None = None  # object-space corners holding all it draws (view culling), None: never culled

    def release_overlays(self) -> None:
        for _, batch, _ in self.overlay_lines:
            batch.release()
        for _, batch in self.overlay_points:
            batch.release()
        self.overlay_lines, self.overlay_points = [], []

    def release(self) -> None:
        for drawable in (self.curves, self.surface):
            if drawable is not None:
                drawable.release()
        self.curves = self.surface = None
        self.release_overlays()


class _Layer:
    """Single-channel coverage target the size of the frame (see the module docstring)."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]):
        self.size = size
        self.texture = ctx.texture(size, 1, dtype="f1")
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.fbo = ctx.framebuffer(color_attachments=[self.texture])

    def release(self) -> None:
        self.fbo.release()
        self.texture.release()


class SceneRenderer:
    """A scene's GPU resources for one pipeline, and the frame that draws them.

    ``draw(camera, framebuffer, size)`` renders into any framebuffer
    (an offscreen tile or a window's); :meth:`sync` (called by ``draw``)
    refreshes the buffers of objects whose :attr:`SceneObject.revision`
    changed, so an edit updates buffers instead of rebuilding everything.
    """

    def __init__(self, ctx: moderngl.Context, scene, pipeline: str = "tessellation"):
        from curvepatch.renderer.pipelines import PIPELINE_CLASSES

        if pipeline not in PIPELINE_CLASSES:
            raise ValueError(f"pipeline: expected one of {', '.join(PIPELINE_CLASSES)}, got {pipeline!r}")
        self.ctx = ctx
        self.scene = scene
        self.programs = Programs(ctx)
        self.pipeline = PIPELINE_CLASSES[pipeline](ctx, self.programs)
        self.pipeline_name = pipeline
        self._items: list[_Item] = []
        self._layer: _Layer | None = None
        self._empty_vao = ctx.vertex_array(self.programs.background, [])
        self._composite_vao = ctx.vertex_array(self.programs.composite, [])
        self._counter = PrimitiveCounter(ctx)
        self.stats = DrawStats()
        self._counts_pending = False
        self._legend_pieces: tuple[tuple, list[Caption]] | None = None  # (what they depend on, pieces)
        self._legend_image: tuple[tuple, moderngl.Texture, int, int] | None = None  # (key, texture, x, y)
        self._image_vao: moderngl.VertexArray | None = None

    # -- resources ---------------------------------------------------------------------------------
    def sync(self) -> None:
        """Create or refresh GPU resources for every object (only where something changed)."""
        objects = self.scene.objects
        while len(self._items) > len(objects):
            self._items.pop().release()
        for index, obj in enumerate(objects):
            if index < len(self._items) and self._items[index].obj is not obj:
                self._items[index].release()
                self._items[index] = _Item(obj)
            elif index >= len(self._items):
                self._items.append(_Item(obj))
            item = self._items[index]
            if item.revision != overlay_revision(obj, self.scene):
                with blame(obj, self.scene.source):
                    self._rebuild(item)

    def _rebuild(self, item: _Item) -> None:
        """Bring ``item``'s drawable and overlay batches up to its object's revision."""
        obj = item.obj
        item.release_overlays()
        if obj.is_curve:
            if item.curves is None:
                item.curves = self.pipeline.curves(obj)
            else:
                item.curves.update(obj)
            item.overlays = curve_overlays(obj, self.scene)
            item.extent = np.concatenate([to_3d(c.sample(256)) for c in obj.curves()]) if self.scene.is_2d \
                else None
        else:
            if item.surface is None:
                item.surface = self.pipeline.surface(obj)
            else:
                item.surface.update(obj)
            item.centre = item.surface.world_points.mean(axis=0)
            item.overlays = surface_overlays(obj)
            item.curvature_scale = curvature_reference(obj) if obj.style.shading == "curvature" else 1.0
        for above, group in ((False, item.overlays.below), (True, item.overlays.above)):
            for line_set in group:
                batch = LineBatch(self.ctx, self.programs.lines)
                batch.update(line_set.polylines)
                item.overlay_lines.append((line_set, batch, above))
        for point_set in item.overlays.points:
            batch = PointBatch(self.ctx, self.programs.points)
            batch.update(point_set.points)
            item.overlay_points.append((point_set, batch))
        item.caption_points = caption_points(obj, item.overlays) if obj.label is not None else None
        # A caption is placed in screen space, so a labelled object is never culled.
        overlay_points = [p for line_set, _, _ in item.overlay_lines for p in line_set.polylines] + \
            [point_set.points for point_set, _ in item.overlay_points]
        item.box = None if obj.label is not None else object_box(obj, overlay_points)
        item.revision = overlay_revision(obj, self.scene)

    def drawables(self) -> list:
        """The curve and surface drawables of every synced object, in scene order (objects without one skip)."""
        return [drawable for item in self._items for drawable in (item.curves, item.surface) if drawable is not None]

    def release(self) -> None:
        for item in self._items:
            item.release()
        self._items.clear()
        if self._layer is not None:
            self._layer.release()
            self._layer = None
        self._empty_vao.release()
        self._composite_vao.release()
        if self._image_vao is not None:
            self._image_vao.release()
        if self._legend_image is not None:
            self._legend_image[1].release()
            self._legend_image = None
        self._counter.release()

    # -- drawing -----------------------------------------------------------------------------------
    def draw(self, camera: Camera, framebuffer: moderngl.Framebuffer, size: tuple[int, int],
             image_size: tuple[int, int] | None = None, tile_offset: tuple[int, int] = (0, 0),
             tolerance_px: float | None = None, wait_for_counts: bool = True) -> DrawStats:
        """Draw one frame of the scene into ``framebuffer`` (``size`` pixels).

        ``image_size``/``tile_offset`` place this target inside a larger
        image (tiled rendering); by default the target is the whole image.
        The tessellation follows ``scene.settings`` (adaptive to
        ``tolerance_px``, which ``tolerance_px`` here overrides, or uniform).

        The segment and triangle counts come from queries that are ready
        only once the GPU has drawn the frame. With ``wait_for_counts``
        (the default) this waits for them; without, the returned stats hold
        zeros there until :meth:`counted_stats` reads them, so a caller that
        looks at the counts now and then (the viewer's title) does not stall
        the CPU on the GPU every frame.

        Order: background; surfaces (depth-tested, opaque then translucent);
        in 3D the depth-tested curves, each after its "below" overlays; then
        without depth the layered strokes (2D curves, overlays) and dots;
        captions last.
        """
        self.sync()
        settings = self.scene.settings
        frame = FrameState(camera, tuple(size), tuple(image_size or size), tuple(tile_offset), self.scene.lights,
                           tolerance_px if tolerance_px is not None else settings.tolerance_px,
                           settings.uniform_level_in_use)
        common = frame.common_uniforms()
        self.stats = DrawStats()
        self._counts_pending = False  # an unread frame's queries are simply reused
        self._counter.start_frame()
        self._draw_background(framebuffer, size, common)
        visible = [item for item in self._items if item.obj.visible]
        self.stats.objects = len(visible)
        # Objects wholly outside the view are not planned or drawn (nothing of them would show).
        visible = [item for item in visible if item.box is None
                   or not outside_view(frame, item.obj.transform.apply(item.box))]
        self._draw_surfaces(frame, common, visible)
        if not self.scene.is_2d:
            self._draw_depth_tested_curves(framebuffer, frame, common, visible)
        self.ctx.disable(moderngl.DEPTH_TEST)
        for item in visible:
            with blame(item.obj, self.scene.source):
                self._draw_without_depth(framebuffer, frame, common, item)
        captions = [place(item.obj.label, item.caption_points, frame.camera, frame.image_size, self.scene.background)
                    for item in visible if item.caption_points is not None]
        self._draw_masks(framebuffer, frame, [c for c in captions if c is not None])
        self._draw_legend(framebuffer, frame)
        self.ctx.disable(moderngl.BLEND)
        self._counts_pending = True
        return self.counted_stats() if wait_for_counts else self.stats

    def counted_stats(self) -> DrawStats:
        """The last frame's :class:`DrawStats` with its segment and triangle counts (waits for the GPU to
        finish that frame, the first time it is asked)."""
        if self._counts_pending:
            self.stats.segments, self.stats.triangles = self._counter.totals()
            self._counts_pending = False
        return self.stats

    def _draw_background(self, framebuffer, size: tuple[int, int], common: dict) -> None:
        """Clear ``framebuffer`` (colour to transparent, depth to 1), draw the scene's background unless it
        is transparent, and leave premultiplied blending on."""
        ctx = self.ctx
        background = self.scene.background
        framebuffer.use()
        ctx.viewport = (0, 0, *size)
        framebuffer.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        if not background.transparent:
            set_uniforms(self.programs.background, {**common, "u_top": tuple(background.top[:3]),
                                                    "u_bottom": tuple(background.bottom[:3]),
                                                    "u_vignette": float(background.vignette)})
            self._empty_vao.render(moderngl.TRIANGLES, vertices=3)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = PREMULTIPLIED
        ctx.blend_equation = moderngl.FUNC_ADD

    def _draw_surfaces(self, frame: FrameState, common: dict, visible: list[_Item]) -> None:
        """Surfaces, depth-tested: opaque first (depth writes), then translucent ones over them, farthest
        first (by the depth of each object's centre: blending is in order per object, not per triangle).
        Leaves the depth test on."""
        ctx = self.ctx
        camera = frame.camera
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<="
        surfaces = [item for item in visible if item.surface is not None]
        opaque = [item for item in surfaces if item.obj.style.opacity >= 1.0]
        translucent = sorted((item for item in surfaces if item.obj.style.opacity < 1.0),
                             key=lambda item: -float((camera.eye - item.centre) @ camera.back))
        for writes_depth, group in ((True, opaque), (False, translucent)):
            ctx.depth_mask = writes_depth
            for item in group:
                uniforms = {**common, "u_model": mat4(item.obj.transform.matrix()),
                            **surface_uniforms(item.obj.style, item.curvature_scale)}
                with blame(item.obj, self.scene.source):
                    self._counter.count(lambda: item.surface.draw(frame, uniforms), strokes=False)
                self.stats.patches += item.surface.patch_count
        ctx.depth_mask = True

    def _draw_depth_tested_curves(self, framebuffer, frame: FrameState, common: dict, visible: list[_Item]) -> None:
        """3D curves: each curve's "below" overlays (control polygon, comb) go down just before it, without
        depth, so the depth-tested curve covers them; the rest of the overlays come after everything."""
        ctx = self.ctx
        for item in visible:
            if item.curves is not None:
                ctx.disable(moderngl.DEPTH_TEST)
                self._draw_overlay_lines(framebuffer, frame, common, item, above=False)
                ctx.enable(moderngl.DEPTH_TEST)
                with blame(item.obj, self.scene.source):
                    self._draw_depth_tested_curve(item, frame, common)

    def _draw_without_depth(self, framebuffer, frame: FrameState, common: dict, item: _Item) -> None:
        """``item``'s layered strokes and dots: its "below" overlays (unless drawn with its 3D curve), its
        curves in 2D, its "above" overlays, then its overlay points."""
        two_d = self.scene.is_2d
        if two_d or item.curves is None:
            self._draw_overlay_lines(framebuffer, frame, common, item, above=False)
        if two_d and item.curves is not None:
            self._draw_layered_curve(framebuffer, frame, common, item)
        self._draw_overlay_lines(framebuffer, frame, common, item, above=True)
        model = mat4(item.obj.transform.matrix())
        for point_set, batch in item.overlay_points:
            style = point_set.style
            batch.draw({**common, "u_model": model, "u_size_px": float(style.size),
                        "u_fill": tuple(style.color), "u_outline": tuple(style.outline)})

    def _draw_overlay_lines(self, framebuffer, frame: FrameState, common: dict, item: _Item, above: bool) -> None:
        matrix = item.obj.transform.matrix()
        for line_set, batch, is_above in item.overlay_lines:
            if is_above == above:
                self._draw_layered(framebuffer, frame, common, matrix, line_set, batch.draw)

    def _draw_layered_curve(self, framebuffer, frame: FrameState, common: dict, item: _Item) -> None:
        """A 2D object's curves through the stroke layer, scissored to its curves' extent."""
        style = item.obj.style
        curves = item.curves
        self._draw_layered(framebuffer, frame, common, item.obj.transform.matrix(),
                           LineSet(LineStyle(style.color, style.width, style.opacity), [item.extent]),
                           lambda u: self._counter.count(lambda: curves.draw(frame, u), strokes=True))
        self.stats.curve_pieces += curves.piece_count

    def _draw_depth_tested_curve(self, item: _Item, frame: FrameState, common: dict) -> None:
        """A 3D object's curves: opaque core (depth writes) then rim, or one thin pass (see the module docstring)."""
        ctx = self.ctx
        style = item.obj.style
        base = {**common, "u_model": mat4(item.obj.transform.matrix())}
        passes = ((STROKE_THIN, False),) if style.width < THIN_STROKE_PX else ((STROKE_CORE, True),
                                                                               (STROKE_RIM, False))
        for index, (mode, write_depth) in enumerate(passes):
            ctx.depth_mask = write_depth
            uniforms = {**base, **stroke_uniforms(style.color, style.width, style.opacity, mode,
                                                  style.shading == "hair", style.color_variation)}
            if index == 0:  # every pass draws the same segments: count one
                self._counter.count(lambda: item.curves.draw(frame, uniforms), strokes=True)
            else:
                item.curves.draw(frame, uniforms)
        ctx.depth_mask = True
        self.stats.curve_pieces += item.curves.piece_count

    def _layer_for(self, size: tuple[int, int]) -> _Layer:
        if self._layer is None or self._layer.size != tuple(size):
            if self._layer is not None:
                self._layer.release()
            self._layer = _Layer(self.ctx, tuple(size))
        return self._layer

    def _draw_layered(self, framebuffer, frame: FrameState, common: dict, model: np.ndarray, lines: LineSet,
                      draw) -> None:
        """Coverage into the layer with MAX blending, then one composite with colour and opacity,
        both limited (scissored) to the screen box of ``lines.polylines`` grown by the stroke width."""
        style = lines.style
        points = np.concatenate([to_3d(p) for p in lines.polylines]) if lines.polylines else np.zeros((0, 3))
        box = frame.pixel_box(model, points, style.width * 0.5 + 3.0)
        if box is None:
            return
        ctx = self.ctx
        layer = self._layer_for(frame.viewport)
        layer.fbo.use()
        layer.fbo.clear(0.0, 0.0, 0.0, 0.0, viewport=box)
        ctx.scissor = box
        ctx.blend_equation = moderngl.MAX
        ctx.blend_func = (moderngl.ONE, moderngl.ONE)
        draw({**common, "u_model": mat4(model), **stroke_uniforms(style.color, style.width, 1.0, STROKE_LAYER)})
        self._composite(framebuffer, layer, frame.viewport, box, style.color, style.opacity)

    def _composite(self, framebuffer, layer: _Layer, size: tuple[int, int], box: tuple[int, int, int, int], color,
                   opacity: float) -> None:
        """Blend ``layer``'s coverage inside ``box`` onto ``framebuffer`` as ``color`` at ``opacity``."""
        ctx = self.ctx
        framebuffer.use()
        ctx.viewport = (0, 0, *size)
        ctx.scissor = box
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.blend_func = PREMULTIPLIED
        layer.texture.use(0)
        set_uniforms(self.programs.composite, {"u_layer": 0, "u_color": (*color[:3], opacity * color[3])})
        self._composite_vao.render(moderngl.TRIANGLES, vertices=3)
        ctx.scissor = None

    def legend_pieces(self, image_size: tuple[int, int]) -> list[Caption]:
        """The scene legend's pieces (:func:`renderer.scene.legend.layout`) for an image of ``image_size``
        pixels: one entry per visible surface shaded by curvature or zebra, with the curvature scale its
        shader is given; none when the scene has no legend. Laid out again only when something changed."""
        spec = self.scene.legend
        if spec is None:
            return []
        pairs = [(item.obj, item.curvature_scale) for item in self._items if item.obj.visible]
        entries = legend.entries(pairs)
        key = (spec, tuple(entries), tuple(image_size), self.scene.background)
        if self._legend_pieces is None or self._legend_pieces[0] != key:
            self._legend_pieces = (key, legend.layout(spec, entries, tuple(image_size), self.scene.background))
        return self._legend_pieces[1]

    def _draw_legend(self, framebuffer, frame: FrameState) -> None:
        """The legend (:func:`renderer.scene.legend.image`, uploaded once per layout) in one premultiplied
        pass, scissored to the part of its box in this target."""
        pieces = self.legend_pieces(frame.image_size)
        if not pieces:
            return
        key = self._legend_pieces[0]
        if self._legend_image is None or self._legend_image[0] != key:
            if self._legend_image is not None:
                self._legend_image[1].release()
            x, y, rgba = legend.image(pieces)
            texture = self.ctx.texture((rgba.shape[1], rgba.shape[0]), 4, np.ascontiguousarray(rgba[::-1]).tobytes(),
                                       alignment=1)
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._legend_image = (key, texture, x, y)
        _, texture, x, y = self._legend_image
        (w, h), (_, image_height), (tx, ty) = frame.viewport, frame.image_size, frame.tile_offset
        gx, gy = x - tx, image_height - y - texture.height - ty  # GL: the image's lower-left pixel here
        cx0, cy0, cx1, cy1 = max(gx, 0), max(gy, 0), min(gx + texture.width, w), min(gy + texture.height, h)
        if cx1 <= cx0 or cy1 <= cy0:
            return
        program = self.programs.get("image", vertex="render/fullscreen.vert", fragment="render/image.frag")
        if self._image_vao is None:
            self._image_vao = self.ctx.vertex_array(program, [])
        framebuffer.use()
        self.ctx.viewport = (0, 0, w, h)
        self.ctx.scissor = (cx0, cy0, cx1 - cx0, cy1 - cy0)
        self.ctx.blend_equation = moderngl.FUNC_ADD
        self.ctx.blend_func = PREMULTIPLIED
        texture.use(0)
        set_uniforms(program, {"u_image": 0, "u_origin": (gx, gy)})
        self._image_vao.render(moderngl.TRIANGLES, vertices=3)
        self.ctx.scissor = None

    def _draw_masks(self, framebuffer, frame: FrameState, pieces: list[Caption]) -> None:
        """Caption masks, in order: each mask goes into the layer where it falls in this target,
        then the composite pass blends it in its colour. Masks are uploaded together before their
        composites (an upload into a texture that pending draws read makes the driver wait), unless one
        would overwrite another's pixels before those were composited."""
        (w, h), (_, image_height), (tx, ty) = frame.viewport, frame.image_size, frame.tile_offset
        layer = self._layer_for((w, h))
        pending: list[tuple[tuple[int, int, int, int], tuple[int, int, int, int], tuple]] = []  # written, mask, colour

        def composite_pending() -> None:
            for _, box, color in pending:
                self._composite(framebuffer, layer, (w, h), box, color, 1.0)
            pending.clear()

        for caption in pieces:
            rows, columns = caption.mask.shape
            x0, y0 = caption.x - tx, image_height - caption.y - rows - ty  # GL: the mask's bottom-left here
            cx0, cy0, cx1, cy1 = max(x0, 0), max(y0, 0), min(x0 + columns, w), min(y0 + rows, h)
            if cx1 <= cx0 or cy1 <= cy0:
                continue
            # The mask goes into the layer inside a frame of zero coverage one pixel wide, and the composite
            # is scissored to the mask: multisampled scissoring (llvmpipe's) lets some samples of the pixel
            # row and column just outside the scissor box through, and there they must read no coverage.
            bx0, by0, bx1, by1 = max(cx0 - 1, 0), max(cy0 - 1, 0), min(cx1 + 1, w), min(cy1 + 1, h)
            written = (bx0, by0, bx1 - bx0, by1 - by0)
            if any(boxes_overlap(written, other) for other, _, _ in pending):
                composite_pending()
            framed = np.zeros((by1 - by0, bx1 - bx0), dtype=np.uint8)
            framed[cy0 - by0:cy1 - by0, cx0 - bx0:cx1 - bx0] = \
                caption.mask[::-1][cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0]  # bottom row first
            layer.texture.write(framed.tobytes(), viewport=written, alignment=1)
            pending.append((written, (cx0, cy0, cx1 - cx0, cy1 - cy0), caption.color))
        composite_pending()
