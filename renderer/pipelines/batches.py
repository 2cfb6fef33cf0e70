"""GPU batches for CPU- or kernel-made geometry: polylines, dots and triangle meshes, and their vertex records.

Each batch is a vertex buffer (plus an index buffer) drawn by one shared
program; ``update`` / ``set_records`` rewrite the buffers in place and a
bigger payload replaces them (:func:`renderer.gpu.buffers.write_buffer`).
The record layouts are the stage inputs of ``render/stroke.vert``
(:func:`line_records`) and ``render/surface.vert`` (:func:`mesh_records`);
integer ids travel as the bits of a float attribute (``floatBitsToInt`` in
the shader).
"""

from __future__ import annotations

import moderngl
import numpy as np

from curvepatch.renderer.gpu.buffers import reserve_buffer, write_buffer
from curvepatch.renderer.gpu.uniforms import set_uniforms
from curvepatch.renderer.scene.overlays import to_3d


def int_bits(values) -> np.ndarray:
    """Integers as the float32 values with the same bits, for an attribute the shader reads back with
    ``floatBitsToInt``."""
    return np.ascontiguousarray(values, dtype=np.int32).view(np.float32)


def line_records(points, t, tangents, curves) -> np.ndarray:
    """Stroke vertex records ``(x, y, z, t, tx, ty, tz, curve bits)`` ``(N, 8)`` float32.

    ``points``, ``tangents``: ``(N, 2)`` or ``(N, 3)``; ``t`` ``(N,)``: the
    position along the curve, 0 and 1 exactly at its ends (round caps);
    ``curves``: each vertex's curve index ``(N,)``, or one for all (hair
    colour variation, curve ends).
    """
    t = np.asarray(t)
    record = np.zeros((t.size, 8), dtype=np.float32)
    record[:, :3] = to_3d(points)
    record[:, 3] = t
    record[:, 4:7] = to_3d(tangents)
    record[:, 7] = int_bits(np.broadcast_to(np.asarray(curves, dtype=np.int32), t.shape))
    return record


def strip_line_indices(lengths) -> np.ndarray:
    """GL_LINES indices joining consecutive vertices of strips stored back to back, ``lengths[k]`` vertices
    each (a strip of ``n`` vertices gives ``n - 1`` lines; none across strips)."""
    lengths = np.asarray(lengths, dtype=np.int64)
    last = np.cumsum(lengths)[lengths > 0] - 1
    joined = np.ones(int(lengths.sum()), dtype=bool)
    joined[last] = False
    starts = np.nonzero(joined)[0]
    return np.stack([starts, starts + 1], axis=1).reshape(-1).astype(np.int32)


def polyline_vertices(polylines, curve_ids=None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`line_records` and GL_LINES indices for polylines (``(n, 2)`` or ``(n, 3)`` each).

    The tangent at a vertex is the normalized sum of its adjacent chord
    directions; ``t`` runs 0..1 along each polyline; ``curve_ids[k]`` (default
    ``k``) is polyline ``k``'s curve index. Polylines of fewer than 2 points are skipped.
    """
    records, lengths = [], []
    for k, line in enumerate(polylines):
        line = to_3d(line)
        n = line.shape[0]
        if n < 2:
            continue
        chords = np.diff(line, axis=0)
        chord_lengths = np.linalg.norm(chords, axis=1)
        unit = np.divide(chords, chord_lengths[:, None], out=np.zeros_like(chords), where=chord_lengths[:, None] > 0)
        tangent = np.zeros_like(line)
        tangent[:-1] += unit
        tangent[1:] += unit
        records.append(line_records(line, np.linspace(0.0, 1.0, n), tangent, k if curve_ids is None else curve_ids[k]))
        lengths.append(n)
    if not records:
        return np.zeros((0, 8), np.float32), np.zeros(0, np.int32)
    return np.concatenate(records), strip_line_indices(lengths)


def mesh_records(positions, normals, uvs, patch_ids) -> np.ndarray:
    """Surface vertex records ``(x, y, z, patch bits, nx, ny, nz, 0, u, v, 0, 0)`` ``(N, 12)`` float32 for
    ``render/surface.vert``: ``positions``, ``normals`` ``(N, 3)``, ``uvs`` ``(N, 2)`` patch parameters,
    ``patch_ids`` ``(N,)``."""
    n = positions.shape[0]
    record = np.zeros((n, 12), dtype=np.float32)
    record[:, :3] = positions
    record[:, 3] = int_bits(patch_ids)
    record[:, 4:7] = normals
    record[:, 8:10] = uvs
    return record


class _Batch:
    """A vertex buffer (and optional index buffer) drawn by one program as :attr:`MODE` primitives."""

    MODE = moderngl.POINTS

    def __init__(self, ctx: moderngl.Context, program: moderngl.Program):
        self.ctx = ctx
        self.program = program
        self.vbo: moderngl.Buffer | None = None
        self.ibo: moderngl.Buffer | None = None
        self.vao: moderngl.VertexArray | None = None
        self.count = 0

    def _bind(self, rebuilt: bool, content: list, index_buffer: moderngl.Buffer | None = None) -> None:
        """(Re)make the vertex array when a buffer was replaced."""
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
        for buffer in (self.vbo, self.ibo):
            if buffer is not None:
                buffer.release()
        self.vbo = self.ibo = None


class _IndexedBatch(_Batch):
    """Vertex records of :attr:`RECORD_BYTES` (attributes :attr:`LAYOUT`) and 32-bit indices, written from
    numpy (:meth:`set_records`) or sized for a compute shader to fill (:meth:`allocate`: the ``compute``
    pipeline binds :attr:`vbo` / :attr:`ibo` as storage)."""

    RECORD_BYTES = 0
    LAYOUT: tuple[str, ...] = ()

    def set_records(self, records: np.ndarray, indices: np.ndarray) -> None:
        self._store(write_buffer(self.ctx, self.vbo, np.ascontiguousarray(records, dtype=np.float32).tobytes()),
                    write_buffer(self.ctx, self.ibo, np.ascontiguousarray(indices, dtype=np.int32).tobytes()))
        self.count = int(np.asarray(indices).size)

    def allocate(self, vertex_count: int, index_count: int) -> None:
        """Size the buffers for a compute shader to fill."""
        self._store(reserve_buffer(self.ctx, self.vbo, vertex_count * self.RECORD_BYTES),
                    reserve_buffer(self.ctx, self.ibo, index_count * 4))
        self.count = index_count

    def _store(self, vbo: moderngl.Buffer, ibo: moderngl.Buffer) -> None:
        rebuilt = vbo is not self.vbo or ibo is not self.ibo
        self.vbo, self.ibo = vbo, ibo
        self._bind(rebuilt, [(self.vbo, *self.LAYOUT)], self.ibo)


class LineBatch(_IndexedBatch):
    """Polylines drawn as GL_LINES through the stroke stages (``render/stroke.*``); records as
    :func:`line_records`."""

    MODE = moderngl.LINES
    RECORD_BYTES = 32
    LAYOUT = ("4f 4f", "in_position_t", "in_tangent_curve")

    def update(self, polylines, curve_ids=None) -> None:
        self.set_records(*polyline_vertices(polylines, curve_ids))


class PointBatch(_Batch):
    """Round dots (``render/points.*``)."""

    def update(self, points: np.ndarray) -> None:
        data = to_3d(points).astype(np.float32)
        vbo = write_buffer(self.ctx, self.vbo, data.tobytes())
        rebuilt, self.vbo = vbo is not self.vbo, vbo
        self._bind(rebuilt, [(self.vbo, "3f", "in_position")])
        self.count = int(data.shape[0])


class MeshBatch(_IndexedBatch):
    """Triangle meshes drawn through the surface stages (``render/surface.*``); records as :func:`mesh_records`."""

    MODE = moderngl.TRIANGLES
    RECORD_BYTES = 48
    LAYOUT = ("4f 4f 4f", "in_position_patch", "in_normal", "in_uv")
