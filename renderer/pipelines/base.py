"""What every render pipeline shares: programs, per-frame state, GPU batches, the frame structure.

A pipeline (``"tessellation"``, ``"compute"``, ``"cpu"``) only decides how
an object's *curves* and *surface* reach the rasterizer; everything else is
common and lives here:

* :class:`FrameState` -- camera matrices (cropped to the tile being drawn),
  viewport, lights, tolerance: the uniforms every stage reads.
* :class:`LineBatch`, :class:`PointBatch`, :class:`MeshBatch` -- GPU buffers
  for CPU-made polylines, dots and triangle meshes, updated in place
  (``update`` rewrites the buffers; a bigger payload orphans them).
* :class:`SceneRenderer` -- a scene's GPU resources and :meth:`SceneRenderer.draw`,
  which draws one frame into any framebuffer (offscreen tiles, or a window).

Strokes are drawn two ways. Without depth (2D scenes, overlays), each
stroke object first writes its coverage into a single-channel *layer* with
``MAX`` blending, then the layer is composited once with the object's colour
and opacity: overlapping segments, round joins and translucent strokes never
double-blend. With depth (3D curves, hair), strokes are drawn twice: the
opaque core writes depth, then the anti-aliased rim blends without writing it.
All colour output is premultiplied alpha (blend ``ONE, ONE_MINUS_SRC_ALPHA``).
Captions (an object's ``label``, :mod:`renderer.scene.captions`) come last: their
CPU-rasterized masks go through the same layer and composite pass.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field, replace

import moderngl
import numpy as np

from curvepatch import shaders

from curvepatch.renderer.scene.camera import Camera
from curvepatch.renderer.scene.captions import place
from curvepatch.renderer.gpu.context import gl_info
from curvepatch.renderer.scene.overlays import LineSet, Overlays, curve_overlays, surface_overlays, to_3d
from curvepatch.renderer.scene.fields import plural
from curvepatch.renderer.scene.styles import LineStyle, srgb_to_linear
from curvepatch.renderer.gpu.levels import safe_level, subdivisions_for

PREMULTIPLIED = (moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)

#: Linear-light hemisphere ambient: from above (sky) and below (ground), view space.
SKY = (0.93, 0.96, 1.0)
GROUND = (0.40, 0.38, 0.36)

STROKE_LAYER, STROKE_CORE, STROKE_RIM, STROKE_THIN = 0, 1, 2, 3
#: Strokes narrower than this (pixels) have next to no opaque core: one depth-tested pass without
#: depth writes draws them (hair), instead of the core + rim pair.
THIN_STROKE_PX = 2.0

#: Curves are tessellated this much finer than ``tolerance_px``: a stroke's
#: anti-aliased edge shows sub-pixel offsets (0.5 px moves edge pixels by up
#: to half their range), a shaded surface's interior does not. Strand
#: families (hair: thousands of thin strokes) keep ``tolerance_px``.
CURVE_TOLERANCE_FACTOR = 0.25
#: The compute and cpu pipelines keep an adaptive tessellation while the wanted tolerance stays within
#: ``[built, built / RETESSELLATE]`` (zooming out a little reuses it, zooming in rebuilds it).
RETESSELLATE = 0.5
#: A rebuild because the view came closer (a finer tolerance is wanted) plans for this fraction of the
#: wanted tolerance, so that a camera still approaching, or an orbit whose nearest point wobbles in
#: depth, does not rebuild every frame: it may come 1 / APPROACH_MARGIN closer first. Counts grow by
#: ``1 / sqrt(APPROACH_MARGIN)`` (12%) in such a rebuild only.
APPROACH_MARGIN = 0.8
SURFACE_MODES = {"phong": 0, "zebra": 1, "curvature": 2, "normals": 3}


# -- programs ----------------------------------------------------------------------------------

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


def mat4(m: np.ndarray) -> bytes:
    """A numpy 4x4 (row-major maths) as the column-major float32 bytes GLSL expects."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype=np.float32).tobytes()


def set_uniforms(program: moderngl.Program, values: dict) -> None:
    """Set the uniforms ``program`` uses; names the linker optimized away are skipped."""
    for name, value in values.items():
        uniform = program.get(name, None)  # a dict lookup (``name in program`` scans every member)
        if uniform is None:
            continue
        if isinstance(value, (bytes, bytearray)):
            uniform.write(value)
        else:
            uniform.value = value


# -- per-frame state ---------------------------------------------------------------------------

def tile_crop(image_size: tuple[int, int], offset: tuple[int, int], size: tuple[int, int]) -> np.ndarray:
    """Clip-space matrix mapping the image rectangle ``offset + size`` (pixels, origin bottom-left)
    onto the whole NDC square: ``x' = sx x + tx w`` with ``sx = W / w``, ``tx = (W - 2 x0 - w) / w``."""
    (W, H), (x0, y0), (w, h) = image_size, offset, size
    m = np.eye(4)
    m[0, 0], m[0, 3] = W / w, (W - 2.0 * x0 - w) / w
    m[1, 1], m[1, 3] = H / h, (H - 2.0 * y0 - h) / h
    return m


@dataclass
class FrameState:
    """Camera, target and lighting for one draw, with the uniforms derived from them."""

    camera: Camera
    viewport: tuple[int, int]
    image_size: tuple[int, int]
    tile_offset: tuple[int, int]
    lights: tuple
    tolerance_px: float
    #: Uniform mode: segments per curve piece / patch edge (``settings.uniform_level``); ``None``: adaptive.
    uniform_level: int | None = None
    view: np.ndarray = field(init=False)
    projection: np.ndarray = field(init=False)

    def __post_init__(self):
        W, H = self.image_size
        self.view = self.camera.view_matrix()
        full = self.camera.projection_matrix(W / H)
        self.projection = tile_crop(self.image_size, self.tile_offset, self.viewport) @ full

    def model_view_projection(self, obj) -> np.ndarray:
        return self.projection @ self.view @ obj.transform.matrix()

    def tolerance_px_for(self, obj) -> float:
        """The pixel tolerance for ``obj``: :data:`CURVE_TOLERANCE_FACTOR` finer for single curves."""
        return self.tolerance_px * (CURVE_TOLERANCE_FACTOR if obj.category == "curve" else 1.0)

    def object_tolerance(self, obj, world_points: np.ndarray) -> float:
        """``obj``'s pixel tolerance in its own units, at its point nearest to the camera."""
        scale = max(abs(s) for s in obj.transform.scale)
        return self.tolerance_px_for(obj) / self.pixels_per_unit(world_points) / scale

    def pixel_box(self, model: np.ndarray, points: np.ndarray, pad: float) -> tuple[int, int, int, int] | None:
        """Scissor box ``(x, y, w, h)`` (target pixels) around object-space ``points`` ``(N, 3)`` grown by
        ``pad`` pixels, clipped to the target; ``None`` when it misses the target. Points behind the
        camera make the box the whole target (their projection is unbounded)."""
        w, h = self.viewport
        if points.size == 0:
            return None
        homogeneous = np.concatenate([points, np.ones((points.shape[0], 1))], axis=1)
        clip = homogeneous @ (self.projection @ self.view @ model).T
        if np.any(clip[:, 3] <= 1e-9):
            return (0, 0, w, h)
        ndc = clip[:, :2] / clip[:, 3:4]
        x = (ndc[:, 0] * 0.5 + 0.5) * w
        y = (ndc[:, 1] * 0.5 + 0.5) * h
        x0, x1 = max(int(math.floor(x.min() - pad)), 0), min(int(math.ceil(x.max() + pad)), w)
        y0, y1 = max(int(math.floor(y.min() - pad)), 0), min(int(math.ceil(y.max() + pad)), h)
        if x1 <= x0 or y1 <= y0:
            return None
        return (x0, y0, x1 - x0, y1 - y0)

    def pixels_per_unit(self, world_points: np.ndarray) -> float:
        """Largest screen scale (pixels per world unit) over ``world_points`` ``(N, 3)``."""
        H = self.image_size[1]
        if self.camera.projection == "orthographic" or world_points.size == 0:
            return self.camera.pixels_per_unit(1.0, H)
        # depth = (eye - p) . back; its minimum without an (N, 3) temporary (100,000 strands: 1.5 ms, not 25).
        back = self.camera.back
        nearest = max(float(self.camera.eye @ back - (world_points @ back).max()), self.camera.near)
        return self.camera.pixels_per_unit(nearest, H)

    def common_uniforms(self) -> dict:
        rotation = self.view[:3, :3]
        directions = np.zeros((3, 3), dtype=np.float32)
        colors = np.zeros((3, 3), dtype=np.float32)
        for i, light in enumerate(self.lights[:3]):
            d = np.asarray(light.direction, dtype=np.float64)
            directions[i] = d if light.space == "view" else rotation @ d
            colors[i] = srgb_to_linear(light.color[:3]) * light.intensity
        return {
            "u_view": mat4(self.view),
            "u_projection": mat4(self.projection),
            "u_view_projection": mat4(self.projection @ self.view),
            "u_viewport": tuple(float(v) for v in self.viewport),
            "u_image_size": tuple(float(v) for v in self.image_size),
            "u_tile_offset": tuple(float(v) for v in self.tile_offset),
            "u_image_offset": tuple(float(v) for v in self.tile_offset),
            "u_eye_world": tuple(self.camera.eye),
            "u_view_axis_world": tuple(self.camera.back),
            "u_orthographic": int(self.camera.projection == "orthographic"),
            "u_light_count": min(len(self.lights), 3),
            "u_light_direction": directions.tobytes(),
            "u_light_color": colors.tobytes(),
            "u_sky": SKY,
            "u_ground": GROUND,
            "u_tolerance_px": float(self.tolerance_px),
        }


# -- GPU batches ---------------------------------------------------------------------------------

class _Buffers:
    """A vertex buffer + index buffer pair rewritten in place (orphaned when it must grow)."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.vbo: moderngl.Buffer | None = None
        self.ibo: moderngl.Buffer | None = None
        self.count = 0

    def _write(self, attr: str, data: bytes) -> bool:
        """Write ``data``; returns True when the buffer object was (re)created."""
        buffer = getattr(self, attr)
        size = max(len(data), 4)
        if buffer is None or buffer.size < size:
            if buffer is not None:
                buffer.release()
            setattr(self, attr, self.ctx.buffer(reserve=size))
            getattr(self, attr).write(data)
            return True
        buffer.write(data)
        return False

    def _reserve(self, attr: str, size: int) -> bool:
        """Make the buffer at least ``size`` bytes (for a compute shader to fill); True if recreated."""
        buffer = getattr(self, attr)
        if buffer is None or buffer.size < max(size, 4):
            if buffer is not None:
                buffer.release()
            setattr(self, attr, self.ctx.buffer(reserve=max(size, 4)))
            return True
        return False

    def release(self) -> None:
        for attr in ("vbo", "ibo"):
            buffer = getattr(self, attr)
            if buffer is not None:
                buffer.release()
                setattr(self, attr, None)


def polyline_vertices(polylines, curve_ids=None) -> tuple[np.ndarray, np.ndarray]:
    """Vertex records ``(x, y, z, t, tx, ty, tz, curve)`` and GL_LINES indices for polylines.

    The tangent at a vertex is the normalized sum of its adjacent chord
    directions; ``t`` runs 0..1 along each polyline; the curve index is
    stored as float bits (``floatBitsToInt`` in the shader).
    """
    records, indices, base = [], [], 0
    for k, line in enumerate(polylines):
        line = to_3d(line)
        n = line.shape[0]
        if n < 2:
            continue
        chords = np.diff(line, axis=0)
        lengths = np.linalg.norm(chords, axis=1)
        unit = np.divide(chords, lengths[:, None], out=np.zeros_like(chords), where=lengths[:, None] > 0)
        tangent = np.zeros_like(line)
        tangent[:-1] += unit
        tangent[1:] += unit
        t = np.linspace(0.0, 1.0, n)
        record = np.zeros((n, 8), dtype=np.float32)
        record[:, :3] = line
        record[:, 3] = t
        record[:, 4:7] = tangent
        curve = k if curve_ids is None else curve_ids[k]
        record[:, 7] = np.array([curve], dtype=np.int32).view(np.float32)[0]
        records.append(record)
        segment = np.arange(n - 1, dtype=np.int32) + base
        indices.append(np.stack([segment, segment + 1], axis=1).reshape(-1))
        base += n
    if not records:
        return np.zeros((0, 8), np.float32), np.zeros(0, np.int32)
    return np.concatenate(records), np.concatenate(indices)


class _Batch(_Buffers):
    """Buffers drawn by one program as :attr:`MODE` primitives through a vertex array."""

    MODE = moderngl.POINTS

    def __init__(self, ctx: moderngl.Context, program: moderngl.Program):
        super().__init__(ctx)
        self.program = program
        self.vao: moderngl.VertexArray | None = None

    def _bind(self, rebuilt: bool, content: list, index_buffer: moderngl.Buffer | None = None) -> None:
        """(Re)make the vertex array when a buffer was recreated."""
        if self.vao is None or rebuilt:
            if self.vao is not None:
                self.vao.release()
            self.vao = self.ctx.vertex_array(self.program, content, index_buffer=index_buffer, index_element_size=4)

    def draw(self, uniforms: dict) -> None:
        if self.count == 0 or self.vao is None:
            return
        set_uniforms(self.program, uniforms)
        self.vao.render(self.MODE, vertices=self.count)

    def release(self) -> None:
        if self.vao is not None:
            self.vao.release()
            self.vao = None
        super().release()


class _IndexedBatch(_Batch):
    """Vertex records of :attr:`RECORD_BYTES` (attributes :attr:`LAYOUT`) and 32-bit indices, written from
    numpy (:meth:`set_records`) or sized for a compute shader to fill (:meth:`allocate`: the ``compute``
    pipeline binds :attr:`vbo` / :attr:`ibo` as storage)."""

    RECORD_BYTES = 0
    LAYOUT: tuple[str, ...] = ()

    def set_records(self, records: np.ndarray, indices: np.ndarray) -> None:
        new_v = self._write("vbo", np.ascontiguousarray(records, dtype=np.float32).tobytes())
        new_i = self._write("ibo", np.ascontiguousarray(indices, dtype=np.int32).tobytes())
        self._bind_records(new_v or new_i)
        self.count = int(np.asarray(indices).size)

    def allocate(self, vertex_count: int, index_count: int) -> None:
        """Size the buffers for a compute shader to fill."""
        new_v = self._reserve("vbo", vertex_count * self.RECORD_BYTES)
        new_i = self._reserve("ibo", index_count * 4)
        self._bind_records(new_v or new_i)
        self.count = index_count

    def _bind_records(self, rebuilt: bool) -> None:
        self._bind(rebuilt, [(self.vbo, *self.LAYOUT)], self.ibo)


class LineBatch(_IndexedBatch):
    """Polylines drawn as GL_LINES through the stroke stages (``render/stroke.*``); records as
    :func:`polyline_vertices`."""

    MODE = moderngl.LINES
    RECORD_BYTES = 32
    LAYOUT = ("4f 4f", "in_position_t", "in_tangent_curve")

    def update(self, polylines, curve_ids=None) -> None:
        self.set_records(*polyline_vertices(polylines, curve_ids))


class PointBatch(_Batch):
    """Round dots (``render/points.*``)."""

    def update(self, points: np.ndarray) -> None:
        data = to_3d(points).astype(np.float32)
        self._bind(self._write("vbo", data.tobytes()), [(self.vbo, "3f", "in_position")])
        self.count = int(data.shape[0])


def mesh_records(positions, normals, uvs, patch_ids) -> np.ndarray:
    """Vertex records ``(x, y, z, patch bits, nx, ny, nz, 0, u, v, 0, 0)`` for ``render/surface.vert``."""
    n = positions.shape[0]
    record = np.zeros((n, 12), dtype=np.float32)
    record[:, :3] = positions
    record[:, 3] = np.asarray(patch_ids, dtype=np.int32).view(np.float32)
    record[:, 4:7] = normals
    record[:, 8:10] = uvs
    return record


class MeshBatch(_IndexedBatch):
    """Triangle meshes drawn through the surface stages (``render/surface.*``); records as :func:`mesh_records`."""

    MODE = moderngl.TRIANGLES
    RECORD_BYTES = 48
    LAYOUT = ("4f 4f 4f", "in_position_patch", "in_normal", "in_uv")


# -- style -> uniforms -----------------------------------------------------------------------------

def stroke_uniforms(color, width: float, opacity: float, mode: int, hair: bool = False,
                    variation: float = 0.0) -> dict:
    return {"u_mode": mode, "u_width_px": float(width), "u_color": (*color[:3], float(opacity) * color[3]),
            "u_hair": int(hair), "u_color_variation": float(variation)}


def surface_uniforms(style, curvature_scale: float) -> dict:
    m = style.material
    iso = style.isolines
    wire = style.wireframe
    return {
        "u_color": (*style.color[:3], style.opacity * style.color[3]),
        "u_back_color": tuple(style.back_color[:3]),
        "u_material": (m.ambient, m.diffuse, m.specular, m.shininess),
        "u_mode": SURFACE_MODES[style.shading],
        "u_zebra_stripes": float(style.zebra_stripes),
        "u_iso_count": (iso.u, iso.v) if iso else (0, 0),
        "u_iso_width": float(iso.width) if iso else 0.0,
        "u_iso_color": tuple(iso.color) if iso else (0.0, 0.0, 0.0, 0.0),
        "u_wire_width": float(wire.width) if wire else 0.0,
        "u_wire_color": (*wire.color[:3], wire.opacity * wire.color[3]) if wire else (0.0, 0.0, 0.0, 0.0),
        "u_curvature_mode": 0 if style.curvature_kind == "mean" else 1,
        "u_curvature_scale": float(curvature_scale),
    }


# -- the pipeline interface ---------------------------------------------------------------------------

class Drawable:
    """One object's geometry on the GPU, as one pipeline draws it (:class:`CurveDrawable`, :class:`SurfaceDrawable`)."""

    def updated(self, obj) -> "Drawable":  # pragma: no cover - interface
        """Refresh the buffers in place for the object's new geometry; returns ``self``."""
        raise NotImplementedError

    def draw(self, frame: FrameState, uniforms: dict) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def release(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError


class CurveDrawable(Drawable):
    """An object's curves. ``piece_count``: the exact Bezier pieces drawn (an expression curve counts as one)."""

    piece_count: int = 0


class SurfaceDrawable(Drawable):
    """An object's surface. ``patch_count``: the Bezier patches drawn."""

    patch_count: int = 0


@dataclass(frozen=True)
class Density:
    """How densely the compute and cpu pipelines tessellate an object for one frame.

    ``level``: uniform mode, segments per curve piece / patch edge (the
    tessellation pipeline draws exactly that many too);
    ``None``: adaptive, to ``tolerance`` (object units: the object's pixel
    tolerance at its point nearest the camera).
    """

    tolerance: float
    level: int | None = None
    #: The fraction of the frame's pixel tolerance that screen-space counts are planned for
    #: (:data:`APPROACH_MARGIN` after a rebuild for a closer view, else 1); ``tolerance`` includes it.
    margin: float = 1.0
    #: The frame's pixel tolerance for the object (the viewer's motion frames use a coarser one).
    tolerance_px_wanted: float | None = None

    def covers(self, wanted: "Density") -> bool:
        """Whether a tessellation built for ``self`` serves ``wanted``: the same uniform level, or adaptive
        with the wanted tolerance in ``[built, built / RETESSELLATE]`` (never coarser than wanted)."""
        if self.level is not None or wanted.level is not None:
            return self.level == wanted.level
        return self.tolerance <= wanted.tolerance <= self.tolerance / RETESSELLATE

    def for_rebuild(self, built: "Density | None") -> "Density":
        """What to build when ``self`` is wanted and ``built`` does not cover it: ``self``, or after a
        view that came closer (adaptive, finer than ``built`` at the same pixel tolerance: not the switch
        from motion to still frames), :data:`APPROACH_MARGIN` times finer."""
        if (built is None or self.level is not None or built.level is not None or self.tolerance >= built.tolerance
                or self.tolerance_px_wanted != built.tolerance_px_wanted):
            return self
        return replace(self, tolerance=self.tolerance * APPROACH_MARGIN, margin=APPROACH_MARGIN)

    def tolerance_px(self, frame: "FrameState", obj) -> float:
        """The pixel tolerance screen-space counts of ``obj`` are planned for in ``frame``."""
        return frame.tolerance_px_for(obj) * self.margin

    def patch_counts(self, patch_set) -> np.ndarray:
        """Crack-free segment counts ``(P, 2)`` of a :class:`geometry.PatchSet` at this density."""
        if self.level is not None:
            return patch_set.segment_counts(self.level, self.level)
        return patch_set.segment_counts(tolerance=self.tolerance)


class PlannedDrawable:
    """A drawable whose tessellation is planned on the CPU (the compute and cpu pipelines).

    :meth:`refresh` rebuilds it (``build(density, frame)``) only when the
    frame wants a density the last build does not cover; :meth:`invalidate`
    after the object's geometry changed.
    """

    pipeline: "Pipeline"
    obj: object
    world_points: np.ndarray
    built: Density | None = None

    def invalidate(self) -> None:
        self.world_points = self.obj.sample_points()
        self.built = None

    def refresh(self, frame: FrameState) -> None:
        wanted = self.pipeline.density(frame, self.obj, self.world_points)
        if self.built is None or not self.built.covers(wanted):
            planned = wanted.for_rebuild(self.built)
            self.build(planned, frame)
            self.built = planned

    def build(self, density: Density, frame: FrameState) -> None:  # pragma: no cover - interface
        raise NotImplementedError


class Pipeline:
    """Makes GPU drawables for scene objects. Subclasses: ``tessellation``, ``compute``, ``cpu``.

    ``cap``: the driver's safe tessellation level (:func:`renderer.gpu.levels.safe_level`);
    uniform mode splits above it, with the same counts in every pipeline.
    """

    name = "base"

    def __init__(self, ctx: moderngl.Context, programs: Programs):
        self.ctx = ctx
        self.programs = programs
        self.cap = safe_level(gl_info(ctx))

    def uniform_split(self, level: int) -> tuple[int, int]:
        """Uniform mode's ``(S, N)`` for ``N = level`` segments per piece / edge: ``S = ceil(N / cap)``
        sub-domains sharing the ``N`` exactly (:func:`renderer.gpu.levels.fixed_split`)."""
        return subdivisions_for(level, self.cap), level

    def density(self, frame: FrameState, obj, world_points: np.ndarray) -> Density:
        """What ``obj`` is tessellated to in ``frame`` (see :class:`Density`)."""
        level = frame.uniform_level
        return Density(frame.object_tolerance(obj, world_points), level,
                       tolerance_px_wanted=frame.tolerance_px_for(obj))

    def curves(self, obj) -> CurveDrawable:  # pragma: no cover - interface
        raise NotImplementedError

    def surface(self, obj) -> SurfaceDrawable:  # pragma: no cover - interface
        raise NotImplementedError


def curvature_reference(obj) -> float:
    """Curvature magnitude mapped to full colour saturation in ``"curvature"`` mode.

    ``curvature_scale`` from the style, else the 95th percentile of the
    chosen curvature (mean ``H = (eG - 2fF + gE) / 2(EG - F^2)`` or Gaussian
    ``K = (eg - f^2) / (EG - F^2)``) over a 9 x 9 sample grid per patch,
    computed on the CPU from exact derivatives.
    """
    style = obj.style
    if style.curvature_scale is not None:
        return style.curvature_scale
    values = []
    s = np.linspace(0.02, 0.98, 9)
    u, v = np.meshgrid(s, s, indexing="ij")
    for patch in obj.patches():
        su = patch.derivative(u, v, 1, 0)
        sv = patch.derivative(u, v, 0, 1)
        suu = patch.derivative(u, v, 2, 0)
        suv = patch.derivative(u, v, 1, 1)
        svv = patch.derivative(u, v, 0, 2)
        n = np.cross(su, sv)
        length = np.linalg.norm(n, axis=-1)
        ok = length > 1e-12 * max(1.0, float(np.abs(patch.control_net).max()) ** 2)
        n = n / np.where(ok, length, 1.0)[..., None]
        E, F, G = (su * su).sum(-1), (su * sv).sum(-1), (sv * sv).sum(-1)
        e, f, g = (suu * n).sum(-1), (suv * n).sum(-1), (svv * n).sum(-1)
        det = np.where(ok, E * G - F * F, 1.0)
        if style.curvature_kind == "mean":
            value = (e * G - 2 * f * F + g * E) / (2 * det)
        else:
            value = (e * g - f * f) / det
        values.append(np.abs(value[ok]))
    values = np.concatenate(values) if values else np.zeros(0)
    values = values[np.isfinite(values)]
    reference = float(np.percentile(values, 95)) if values.size else 0.0
    return reference if reference > 0 else 1.0


def _overlap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> bool:
    """Whether two pixel boxes ``(x, y, w, h)`` share a pixel."""
    return a[0] < b[0] + b[2] and b[0] < a[0] + a[2] and a[1] < b[1] + b[3] and b[1] < a[1] + a[3]


def caption_points(obj, overlays: Overlays) -> np.ndarray:
    """World points ``(N, 3)`` a caption goes under: the object's sample points and every overlay it draws
    (combs, tangents, constructions), so the caption clears all of it."""
    lines = [obj.transform.apply(to_3d(line)) for group in (overlays.below, overlays.above) for line_set in group
             for line in line_set.polylines]
    return np.concatenate([obj.sample_points(), *lines])


# -- the scene renderer ----------------------------------------------------------------------------------

@dataclass
class _Item:
    """One scene object's GPU state."""

    obj: object
    revision: int = -1
    curves: CurveDrawable | None = None
    surface: SurfaceDrawable | None = None
    overlays: Overlays | None = None
    overlay_lines: list = field(default_factory=list)   # (LineSet, LineBatch, above: bool)
    overlay_points: list = field(default_factory=list)  # (PointSet, PointBatch)
    curvature_scale: float = 1.0
    extent: np.ndarray | None = None  # object-space points bounding the curves (layer scissor boxes)
    caption_points: np.ndarray | None = None  # world points placing a labelled object's caption
    centre: np.ndarray | None = None  # world centre of a surface's sample points (back-to-front order)

    def release(self) -> None:
        for drawable in (self.curves, self.surface):
            if drawable is not None:
                drawable.release()
        for _, batch, _ in self.overlay_lines:
            batch.release()
        for _, batch in self.overlay_points:
            batch.release()
        self.curves = self.surface = None
        self.overlay_lines, self.overlay_points = [], []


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
            if item.revision != obj.revision:
                self._rebuild(item)

    def _rebuild(self, item: _Item) -> None:
        obj = item.obj
        old_curves, old_surface = item.curves, item.surface
        for _, batch, _ in item.overlay_lines:
            batch.release()
        for _, batch in item.overlay_points:
            batch.release()
        item.overlay_lines, item.overlay_points = [], []
        if obj.is_curve:
            item.curves = self.pipeline.curves(obj) if old_curves is None else old_curves.updated(obj)
            item.overlays = curve_overlays(obj)
            item.extent = np.concatenate([to_3d(c.sample(256)) for c in obj.curves()]) if self.scene.is_2d \
                else None
        else:
            item.surface = self.pipeline.surface(obj) if old_surface is None else old_surface.updated(obj)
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
        item.revision = obj.revision

    def release(self) -> None:
        for item in self._items:
            item.release()
        self._items.clear()
        if self._layer is not None:
            self._layer.release()
            self._layer = None
        self._empty_vao.release()
        self._composite_vao.release()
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
        """
        self.sync()
        scene = self.scene
        frame = FrameState(camera, tuple(size), tuple(image_size or size), tuple(tile_offset), scene.lights,
                           tolerance_px if tolerance_px is not None else scene.settings.tolerance_px,
                           scene.settings.fixed_level)
        common = frame.common_uniforms()
        ctx = self.ctx
        self.stats = DrawStats()
        self._counts_pending = False  # an unread frame's queries are simply reused
        self._counter.start_frame()
        framebuffer.use()
        ctx.viewport = (0, 0, *size)
        background = scene.background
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

        visible = [item for item in self._items if item.obj.visible]
        self.stats.objects = len(visible)
        two_d = scene.is_2d
        # Surfaces: opaque first (depth writes), then translucent ones over them, farthest first (by the
        # depth of each object's centre: blending is in order per object, not per triangle).
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<="
        surfaces = [item for item in visible if item.surface is not None]
        translucent_order = sorted((item for item in surfaces if item.obj.style.opacity < 1.0),
                                   key=lambda item: -float((camera.eye - item.centre) @ camera.back))
        for translucent, group in ((False, [item for item in surfaces if item.obj.style.opacity >= 1.0]),
                                   (True, translucent_order)):
            ctx.depth_mask = not translucent
            for item in group:
                uniforms = {**common, "u_model": mat4(item.obj.transform.matrix()),
                            **surface_uniforms(item.obj.style, item.curvature_scale)}
                self._counter.count(lambda: item.surface.draw(frame, uniforms), strokes=False)
                self.stats.patches += item.surface.patch_count
        ctx.depth_mask = True
        if not two_d:
            # 3D: each curve's "below" overlays (control polygon, comb) go down just before it, without
            # depth, so the depth-tested curve covers them; the rest of the overlays come after everything.
            for item in visible:
                if item.curves is not None:
                    ctx.disable(moderngl.DEPTH_TEST)
                    self._draw_overlay_lines(framebuffer, frame, common, item, above=False)
                    ctx.enable(moderngl.DEPTH_TEST)
                    self._draw_curve_with_depth(item, frame, common)
        ctx.disable(moderngl.DEPTH_TEST)
        for item in visible:
            if two_d or item.curves is None:
                self._draw_overlay_lines(framebuffer, frame, common, item, above=False)
            if two_d and item.curves is not None:
                style = item.obj.style
                self._draw_layered(framebuffer, frame, common, item.obj.transform.matrix(),
                                   LineSet(LineStyle(style.color, style.width, style.opacity), [item.extent]),
                                   lambda u, item=item: self._counter.count(lambda: item.curves.draw(frame, u),
                                                                            strokes=True))
                self.stats.curve_pieces += item.curves.piece_count
            self._draw_overlay_lines(framebuffer, frame, common, item, above=True)
            model = mat4(item.obj.transform.matrix())
            for point_set, batch in item.overlay_points:
                style = point_set.style
                batch.draw({**common, "u_model": model, "u_size_px": float(style.size),
                            "u_fill": tuple(style.color), "u_outline": tuple(style.outline)})
        self._draw_captions(framebuffer, frame, [item for item in visible if item.caption_points is not None])
        ctx.disable(moderngl.BLEND)
        self._counts_pending = True
        return self.counted_stats() if wait_for_counts else self.stats

    def counted_stats(self) -> DrawStats:
        """The last frame's :class:`DrawStats` with its segment and triangle counts (waits for the GPU to
        finish that frame, the first time it is asked)."""
        if self._counts_pending:
            self.stats.segments, self.stats.triangles = self._counter.totals()
            self._counts_pending = False
        return self.stats

    def _draw_overlay_lines(self, framebuffer, frame: FrameState, common: dict, item: _Item, above: bool) -> None:
        matrix = item.obj.transform.matrix()
        for line_set, batch, is_above in item.overlay_lines:
            if is_above == above:
                self._draw_layered(framebuffer, frame, common, matrix, line_set, batch.draw)

    def _draw_curve_with_depth(self, item: _Item, frame: FrameState, common: dict) -> None:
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
        size = frame.viewport
        layer = self._layer_for(size)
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

    def _draw_captions(self, framebuffer, frame: FrameState, items: list[_Item]) -> None:
        """The items' captions (:mod:`renderer.scene.captions`): each mask goes into the layer where it falls in
        this target, then the composite pass blends it in the label's colour. Masks are uploaded together
        before their composites (an upload into a texture that pending draws read makes the driver wait),
        unless one would overwrite another's pixels before those were composited."""
        (w, h), (_, image_height), (tx, ty) = frame.viewport, frame.image_size, frame.tile_offset
        layer = self._layer_for((w, h))
        pending: list[tuple[tuple[int, int, int, int], tuple]] = []

        def composite_pending() -> None:
            for box, color in pending:
                self._composite(framebuffer, layer, (w, h), box, color, 1.0)
            pending.clear()

        for item in items:
            caption = place(item.obj.label, item.caption_points, frame.camera, frame.image_size,
                            self.scene.background)
            if caption is None:
                continue
            rows, columns = caption.mask.shape
            x0, y0 = caption.x - tx, image_height - caption.y - rows - ty  # GL: the mask's bottom-left here
            cx0, cy0, cx1, cy1 = max(x0, 0), max(y0, 0), min(x0 + columns, w), min(y0 + rows, h)
            if cx1 <= cx0 or cy1 <= cy0:
                continue
            box = (cx0, cy0, cx1 - cx0, cy1 - cy0)
            if any(_overlap(box, other) for other, _ in pending):
                composite_pending()
            visible_part = caption.mask[::-1][cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0]  # bottom row first
            layer.texture.write(np.ascontiguousarray(visible_part).tobytes(), viewport=box, alignment=1)
            pending.append((box, caption.color))
        composite_pending()
