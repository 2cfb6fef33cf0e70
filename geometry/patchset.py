"""Sets of Bezier patches with shared-edge topology (the Utah teapot and friends).

Two patch edges are *shared* when their corner control points coincide
(bit-for-bit, either orientation) and their curves stay within 5% of the
edge length of each other (two halves of one closed boundary loop, like the
open end of the teapot's handle, share corners but are not neighbours);
among several candidates the closest curves pair first. A shared edge is C0 when both edge
curves agree (gap 0: identical control points give bit-identical curve
points) and G1 when the two patches' normals agree along it; the seed's
"hard to maintain continuity across patches" is what
:meth:`PatchSet.edge_continuity` measures.

Tessellation is crack-free: segment counts are unified over chains of
shared edges (a patch's ``u`` count serves both its ``v = 0`` and ``v = 1``
edges, so counts propagate across neighbours), every C0 shared edge gets its
vertices from one evaluation of its edge curve, copied to both patches, and
every patch corner is its exact control point. The result has no T-junctions
and no cracks: the vertices on a shared edge are bit-identical on both sides.

File format (``PatchSet.load`` / ``save``), as in ``shared/data/teapot.txt``:
a line with the patch count; one line per patch with 16 one-based vertex
indices (row-major 4x4 control net, ``index[4 i + j]`` is ``P_ij``); a line
with the vertex count; one ``x, y, z`` line per vertex. Fields are separated
by commas and/or spaces; blank lines are ignored.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
import numpy as np

from .validation import GeometryError, as_float_array, as_instances, as_int, as_int_array, require_finite
from .bernstein import de_casteljau
from .files import write_atomic
from .mesh import Mesh, read_bytes
from .patch import BezierPatch
from .tessellate import (EDGES, counts_from_numerators, edge_coefficients, grid_triangles, patch_count_numerators, resolution,
                         tessellation_levels)

#: Parameter samples per edge for the continuity report and the pairing of candidate edges.
_EDGE_SAMPLES = 17
#: Edges with coinciding corners pair only if their curves stay this close (relative to the edge length):
#: two halves of one closed boundary loop (the teapot handle's open end) share corners but are far apart.
_NEAR_CURVE = 0.05
#: Edges whose curves differ by at most this (relative to the set's size) share their vertices.
_SAME_CURVE = 1e-12
_SEPARATORS = re.compile(r"\s*,\s*|\s+")


@dataclass(frozen=True)
class SharedEdge:
    """Edge ``edge_a`` of patch ``patch_a`` meets edge ``edge_b`` of ``patch_b``.

    ``reversed``: the two edges run in opposite parameter directions.
    ``gap``: max distance between the two edge curves at matching
    parameters (0.0 exactly for identical control points).
    """

    patch_a: int
    edge_a: str
    patch_b: int
    edge_b: str
    reversed: bool
    gap: float


@dataclass(frozen=True)
class EdgeContinuity:
    """Continuity of one shared edge: ``gap`` (C0, model units) and ``angle`` (G1, radians)."""

    edge: SharedEdge
    gap: float
    angle: float

    @property
    def is_c0(self) -> bool:
        return self.gap == 0.0


def _edge_parameters(edge: str, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u, v)`` of the points at edge parameter ``t`` on edge ``edge``."""
    fixed = np.zeros_like(t) if edge.endswith("0") else np.ones_like(t)
    return (fixed, t) if edge.startswith("u") else (t, fixed)


def _slot(patch: int, edge: str) -> int:
    """Index of the count (in the flattened ``(P, 2)`` counts) that an edge uses: u0/u1 run along v."""
    return 2 * patch + (1 if edge.startswith("u") else 0)


def _edge_block_indices(edge: str, nu: int, nv: int) -> np.ndarray:
    """Vertex indices (within a patch's block) of one edge, in the edge's parameter order."""
    if edge == "u0":
        return np.arange(nv + 1)
    if edge == "u1":
        return nu * (nv + 1) + np.arange(nv + 1)
    if edge == "v0":
        return np.arange(nu + 1) * (nv + 1)
    return np.arange(nu + 1) * (nv + 1) + nv


def _project(homogeneous: np.ndarray) -> np.ndarray:
    return homogeneous[..., :-1] / homogeneous[..., -1:]


def _polygon_length(homogeneous: np.ndarray) -> float:
    """Length of an edge's (projected) control polygon: an upper bound of the curve's length."""
    return float(np.linalg.norm(np.diff(_project(homogeneous), axis=0), axis=1).sum())


class PatchSet:
    """An ordered collection of :class:`BezierPatch` (same dimension) with shared-edge topology.

    Sets made by :meth:`from_indexed` / :meth:`load` also keep their vertex
    table and index grids (:attr:`vertices`, :attr:`indices`).
    """

    def __init__(self, patches):
        patches = as_instances(patches, "patches", BezierPatch)
        dimensions = {p.dimension for p in patches}
        if len(dimensions) != 1:
            raise GeometryError(f"patches: all patches need one dimension, got {sorted(dimensions)}")
        self._patches = tuple(patches)
        self._vertices: np.ndarray | None = None
        self._indices: np.ndarray | None = None
        self._shared: list[SharedEdge] | None = None
        self._count_numerators: np.ndarray | None = None  # (P, 2), tolerance-independent
        self._direction_roots: np.ndarray | None = None  # (2 P,), unify_counts' chains

    # -- construction and files ---------------------------------------------------------------
    @classmethod
    def from_indexed(cls, vertices, indices) -> "PatchSet":
        """Bicubic patches from a vertex table ``(V, 3)`` and zero-based indices ``(P, 4, 4)`` or ``(P, 16)``."""
        vertices = np.array(require_finite(as_float_array(vertices, "vertices"), "vertices"))  # a copy: made read-only below
        if vertices.ndim != 2 or vertices.shape[1] != 3 or vertices.shape[0] < 1:
            raise GeometryError(f"vertices: expected shape (V, 3) with V >= 1, got {vertices.shape}")
        index_array = as_int_array(indices, "indices")
        if index_array.ndim == 2 and index_array.shape[1] == 16:
            index_array = index_array.reshape(-1, 4, 4)
        if index_array.ndim != 3 or index_array.shape[1:] != (4, 4) or index_array.shape[0] < 1:
            raise GeometryError(f"indices: expected shape (P, 4, 4) or (P, 16) with P >= 1, got {index_array.shape}")
        bad = (index_array < 0) | (index_array >= vertices.shape[0])
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            raise GeometryError(
                f"indices: index {int(index_array[where])} at {where} is out of range 0..{vertices.shape[0] - 1}"
            )
        vertices.setflags(write=False)
        index_array.setflags(write=False)
        patches = [BezierPatch(vertices[index_array[k]]) for k in range(index_array.shape[0])]
        return cls._indexed(patches, vertices, index_array)

    @classmethod
    def _indexed(cls, patches, vertices: np.ndarray, indices: np.ndarray) -> "PatchSet":
        """A set of ``patches`` that keeps the (validated) vertex table and index grids they came from."""
        result = cls(patches)
        result._vertices, result._indices = vertices, indices
        return result

    @classmethod
    def load(cls, path) -> "PatchSet":
        """Read the teapot text format (module docstring); any defect raises naming ``file:line``.

        A malformed file (empty, truncated, wrong counts, non-numeric or
        non-finite fields, indices out of range, trailing content) never
        yields a partial set.
        """
        text = read_bytes(path, "patch set").decode("utf-8", errors="replace")
        lines = [(number, line.strip()) for number, line in enumerate(text.splitlines(), start=1) if line.strip()]
        if not lines:
            raise GeometryError(f"{path}: the file is empty; expected the patch count on line 1")
        cursor = 0

        def next_line(what: str) -> tuple[int, list[str]]:
            nonlocal cursor
            if cursor >= len(lines):
                last = lines[-1][0] if lines else 0
                raise GeometryError(f"{path}:{last + 1}: unexpected end of file; expected {what}")
            number, content = lines[cursor]
            cursor += 1
            fields = _SEPARATORS.split(content)
            if "" in fields:
                raise GeometryError(f"{path}:{number}: empty field in {content!r} (doubled or trailing separator)")
            return number, fields

        def count_line(what: str) -> tuple[int, int]:
            number, fields = next_line(what)
            if len(fields) != 1:
                raise GeometryError(f"{path}:{number}: {what}: expected one integer, got {len(fields)} fields")
            try:
                value = int(fields[0])
            except ValueError:
                raise GeometryError(f"{path}:{number}: {what}: expected an integer, got {fields[0]!r}") from None
            if value < 1:
                raise GeometryError(f"{path}:{number}: {what}: must be >= 1, got {value}")
            return number, value

        _, patch_count = count_line("the patch count")
        index_rows, index_lines = [], []
        for p in range(patch_count):
            number, fields = next_line(f"patch line {p + 1} of {patch_count} (16 vertex indices)")
            if len(fields) != 16:
                raise GeometryError(
                    f"{path}:{number}: patch {p + 1}: expected 16 vertex indices, got {len(fields)} "
                    "(is the patch count right?)"
                )
            row = []
            for k, field in enumerate(fields):
                try:
                    row.append(int(field))
                except ValueError:
                    raise GeometryError(
                        f"{path}:{number}: patch {p + 1}, field {k + 1}: expected an integer vertex index, got {field!r}"
                    ) from None
            index_rows.append(row)
            index_lines.append(number)
        _, vertex_count = count_line("the vertex count")
        vertices = np.empty((vertex_count, 3))
        for k in range(vertex_count):
            number, fields = next_line(f"vertex line {k + 1} of {vertex_count} (x, y, z)")
            if len(fields) != 3:
                raise GeometryError(f"{path}:{number}: vertex {k + 1}: expected 3 coordinates, got {len(fields)}")
            for c, field in enumerate(fields):
                try:
                    value = float(field)
                except ValueError:
                    raise GeometryError(
                        f"{path}:{number}: vertex {k + 1}, {'xyz'[c]}: expected a number, got {field!r}"
                    ) from None
                if not np.isfinite(value):
                    raise GeometryError(f"{path}:{number}: vertex {k + 1}, {'xyz'[c]}: non-finite value {field!r}")
                vertices[k, c] = value
        if cursor < len(lines):
            number, content = lines[cursor]
            raise GeometryError(
                f"{path}:{number}: unexpected content {content[:40]!r} after the last vertex "
                f"(the file announced {vertex_count} vertices)"
            )
        indices = np.array(index_rows, dtype=np.int64)
        for p, (row, number) in enumerate(zip(indices, index_lines)):
            bad = np.flatnonzero((row < 1) | (row > vertex_count))
            if bad.size:
                k = int(bad[0])
                raise GeometryError(
                    f"{path}:{number}: patch {p + 1}, field {k + 1}: vertex index {int(row[k])} is out of range "
                    f"1..{vertex_count} (indices are one-based)"
                )
        return cls.from_indexed(vertices, indices - 1)

    def save(self, path) -> None:
        """Write the teapot text format atomically (bicubic polynomial 3D patches only).

        Sets read from a file keep their vertex table; other sets get one
        vertex per distinct control point (bit-identical points merge).
        """
        if self._vertices is not None:
            vertices, indices = self._vertices, self._indices
        else:
            for k, patch in enumerate(self._patches):
                if patch.degree != (3, 3) or patch.is_rational or patch.dimension != 3:
                    raise GeometryError(
                        f"patches[{k}]: the patch file format holds bicubic polynomial 3D patches only, "
                        f"this one is {patch!r}"
                    )
            nets = np.stack([p.control_net for p in self._patches]).reshape(-1, 3)
            vertices, inverse = np.unique(nets, axis=0, return_inverse=True)
            indices = inverse.reshape(-1, 4, 4)
        lines = [str(indices.shape[0])]
        lines += [",".join(str(int(i) + 1) for i in row.reshape(-1)) for row in indices]
        lines.append(str(vertices.shape[0]))
        lines += [",".join(repr(float(x)) for x in vertex) for vertex in vertices]
        write_atomic(path, ("\n".join(lines) + "\n").encode("ascii"))

    def flipped(self) -> "PatchSet":
        """The same surfaces with every patch's ``u`` and ``v`` swapped, so every normal ``Su x Sv`` flips.

        The teapot file's patches are oriented with ``Su x Sv`` pointing into
        the pot; ``PatchSet.load(path).flipped()`` has outward normals. An
        indexed set keeps its vertex table (with transposed index grids).
        """
        patches = [patch.transposed() for patch in self._patches]
        if self._indices is None:
            return PatchSet(patches)
        indices = np.ascontiguousarray(self._indices.transpose(0, 2, 1))
        indices.setflags(write=False)
        return PatchSet._indexed(patches, self._vertices, indices)

    # -- access ---------------------------------------------------------------------------------
    @property
    def patches(self) -> tuple[BezierPatch, ...]:
        return self._patches

    @property
    def vertices(self) -> np.ndarray | None:
        """The shared vertex table ``(V, 3)`` of an indexed set (from a file), else ``None``."""
        return self._vertices

    @property
    def indices(self) -> np.ndarray | None:
        """Zero-based control-point indices ``(P, 4, 4)`` of an indexed set, else ``None``."""
        return self._indices

    def __len__(self) -> int:
        return len(self._patches)

    def __iter__(self):
        return iter(self._patches)

    def __getitem__(self, index: int) -> BezierPatch:
        return self._patches[index]

    def __repr__(self) -> str:
        return f"PatchSet({len(self)} patches)"

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` of the surfaces (union of :meth:`BezierPatch.bounding_box`)."""
        boxes = [p.bounding_box() for p in self._patches]
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    def _scale(self) -> float:
        points = np.concatenate([p.control_net.reshape(-1, p.dimension) for p in self._patches])
        return max(1.0, float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))))

    # -- topology ------------------------------------------------------------------------------
    def shared_edges(self) -> list[SharedEdge]:
        """Pairs of patch edges with coinciding corners (collapsed edges excluded); see module doc."""
        if self._shared is None:
            self._shared = self._find_shared_edges()
        return list(self._shared)

    def _find_shared_edges(self) -> list[SharedEdge]:
        t = np.linspace(0.0, 1.0, _EDGE_SAMPLES)
        records = []  # (patch, edge, homogeneous edge points, start key, end key)
        groups: dict[frozenset, list[int]] = {}
        for p, patch in enumerate(self._patches):
            h = patch.homogeneous()
            net = patch.control_net
            for edge in EDGES:
                coefficients = edge_coefficients(h, edge)
                points = edge_coefficients(net, edge)  # the edge's control points (projected)
                if np.all(points == points[0]):
                    continue  # a collapsed edge (a pole): no neighbour across it
                start, end = (points[0] + 0.0).tobytes(), (points[-1] + 0.0).tobytes()  # + 0.0: -0.0 -> 0.0
                groups.setdefault(frozenset((start, end)), []).append(len(records))
                records.append((p, edge, coefficients, start, end))
        candidates = []
        for members in groups.values():
            for x_pos, x in enumerate(members):
                for y in members[x_pos + 1 :]:
                    rx, ry = records[x], records[y]
                    orientations = []
                    if rx[3] == ry[3] and rx[4] == ry[4]:
                        orientations.append(False)
                    if rx[3] == ry[4] and rx[4] == ry[3]:
                        orientations.append(True)
                    curve_x = _project(de_casteljau(rx[2], t))
                    length = max(_polygon_length(rx[2]), _polygon_length(ry[2]))
                    for flipped in orientations:
                        other = ry[2][::-1] if flipped else ry[2]
                        gap = float(np.linalg.norm(curve_x - _project(de_casteljau(other, t)), axis=1).max())
                        if gap <= _NEAR_CURVE * length:
                            candidates.append((gap, x, y, flipped))
        candidates.sort(key=lambda c: (c[0], c[1], c[2]))
        used: set[int] = set()
        shared = []
        for gap, x, y, flipped in candidates:
            if x in used or y in used:
                continue
            used.update((x, y))
            shared.append(SharedEdge(records[x][0], records[x][1], records[y][0], records[y][1], flipped, gap))
        shared.sort(key=lambda s: (s.patch_a, EDGES.index(s.edge_a)))
        return shared

    def edge_continuity(self, samples: int = _EDGE_SAMPLES) -> list[EdgeContinuity]:
        """Per shared edge: max position gap (C0) and max angle between the two normals (G1, radians).

        The gap compares the two edge curves at ``samples`` matching
        parameters, each evaluated by de Casteljau from its own control
        points (so identical control points give exactly 0). The angle uses
        each patch's own unit normal at its own parameters (limit normals at
        collapsed corners). Patches must be 3D.
        """
        samples = as_int(samples, "samples", minimum=2)
        t = np.linspace(0.0, 1.0, samples)
        report = []
        for shared in self.shared_edges():
            a, b = self._patches[shared.patch_a], self._patches[shared.patch_b]
            curve_a = edge_coefficients(a.homogeneous(), shared.edge_a)
            curve_b = edge_coefficients(b.homogeneous(), shared.edge_b)
            if shared.reversed:
                curve_b = curve_b[::-1]
            difference = _project(de_casteljau(curve_a, t)) - _project(de_casteljau(curve_b, t))
            gap = float(np.linalg.norm(difference, axis=1).max())
            normal_a = a.normal(*_edge_parameters(shared.edge_a, t))
            normal_b = b.normal(*_edge_parameters(shared.edge_b, 1.0 - t if shared.reversed else t))
            # atan2(|a x b|, a . b): accurate for tiny angles, where arccos(a . b) bottoms out near 2e-8.
            sine = np.linalg.norm(np.cross(normal_a, normal_b), axis=1)
            cosine = np.einsum("ij,ij->i", normal_a, normal_b)
            report.append(EdgeContinuity(shared, gap, float(np.arctan2(sine, cosine).max())))
        return report

    # -- tessellation ----------------------------------------------------------------------------
    def segment_counts(self, nu: int | None = None, nv: int | None = None, *, tolerance: float | None = None) -> np.ndarray:
        """Crack-free per-patch segment counts ``(P, 2)`` (along ``u``, ``v``) used by :meth:`tessellate`.

        Start from ``(nu, nv)`` for every patch (``nv`` defaults to ``nu``) or
        from :func:`geometry.tessellate.patch_segment_counts` for ``tolerance``,
        then :meth:`unify_counts`.
        """
        nu, nv, tolerance = resolution(nu, nv, tolerance)
        if tolerance is None:
            counts = np.tile(np.array([nu, nv], dtype=np.int64), (len(self), 1))
        else:
            # The bounds do not depend on the tolerance: computed once, re-plans are one vectorized step.
            if self._count_numerators is None:
                self._count_numerators = np.array([patch_count_numerators(p) for p in self._patches])
            counts = counts_from_numerators(self._count_numerators, tolerance)
        return self.unify_counts(counts)

    def unify_counts(self, counts) -> np.ndarray:
        """Raise per-patch counts ``(P, 2)`` so that both sides of every shared edge agree.

        A patch's ``u`` count serves both its ``v = 0`` and ``v = 1`` edges,
        so a shared edge ties whole chains of patch directions together;
        each chain (union-find over the ``2 P`` patch directions) takes the
        largest count among its members. No count decreases.
        """
        counts = self._check_counts(counts)
        roots = self._chains()
        flat = counts.reshape(-1)
        largest = np.zeros(flat.size, dtype=np.int64)
        np.maximum.at(largest, roots, flat)
        return largest[roots].reshape(-1, 2)

    def _chains(self) -> np.ndarray:
        """The union-find root of each of the ``2 P`` patch directions (slot ``2 k`` + 0 for u, 1 for v),
        computed once: the shared edges never change."""
        if self._direction_roots is None:
            parent = list(range(2 * len(self)))

            def find(x: int) -> int:
                while parent[x] != x:
                    parent[x] = parent[parent[x]]
                    x = parent[x]
                return x

            for shared in self.shared_edges():
                ra, rb = find(_slot(shared.patch_a, shared.edge_a)), find(_slot(shared.patch_b, shared.edge_b))
                if ra != rb:
                    parent[ra] = rb
            self._direction_roots = np.array([find(k) for k in range(2 * len(self))], dtype=np.int64)
        return self._direction_roots

    def _check_counts(self, counts) -> np.ndarray:
        array = as_int_array(counts, "counts")
        if array.shape != (len(self), 2) or np.any(array < 1):
            raise GeometryError(
                f"counts: expected ({len(self)}, 2) integers >= 1 (segments along u and v per patch), "
                f"got shape {array.shape}"
            )
        return array

    def tessellation_levels(self, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
        """GPU levels ``(inner (P, 2), outer (P, 4))``; see :func:`geometry.tessellate.tessellation_levels`."""
        return tessellation_levels(self._patches, tolerance)

    def tessellate(self, nu: int | None = None, nv: int | None = None, *, tolerance: float | None = None) -> Mesh:
        """Crack-free triangle mesh of every patch (3D patches).

        ``tessellate(n)`` / ``tessellate(nu, nv)``: at least that many
        segments per patch direction; ``tessellate(tolerance=eps)``: chordal
        error <= ``eps`` (the bound of :mod:`geometry.tessellate`). Counts
        are unified across shared edges (:meth:`segment_counts`).

        Layout: patch ``k`` owns a contiguous block of ``(nu_k + 1)(nv_k + 1)``
        vertices in patch order, vertex ``i * (nv_k + 1) + j`` at
        ``(u_i, v_j) = (i / nu_k, j / nv_k)``; ``uvs`` are those parameters
        and normals the patch's unit normals (limit normals at poles).
        Triangles that collapse at a degenerate edge (two corners at the
        same position) are left out.
        """
        return self.tessellate_counts(self.segment_counts(nu, nv, tolerance=tolerance))

    def tessellate_counts(self, counts) -> Mesh:
        """The mesh of :meth:`tessellate` for given per-patch counts ``(P, 2)``.

        ``counts`` must agree across shared edges (use :meth:`unify_counts`);
        otherwise the mesh would have T-junctions, which is an error.
        """
        if self._patches[0].dimension != 3:
            raise GeometryError(f"tessellate: needs 3D patches, these have dimension {self._patches[0].dimension}")
        counts = self._check_counts(counts)
        flat = counts.reshape(-1)
        for shared in self.shared_edges():
            na = flat[_slot(shared.patch_a, shared.edge_a)]
            nb = flat[_slot(shared.patch_b, shared.edge_b)]
            if na != nb:
                raise GeometryError(
                    f"counts: patch {shared.patch_a} edge {shared.edge_a} has {na} segments but the shared edge "
                    f"{shared.edge_b} of patch {shared.patch_b} has {nb}; pass the counts through unify_counts()"
                )
        positions, normals, uvs, triangles = [], [], [], []
        offset = 0
        offsets = []
        for patch, (cu, cv) in zip(self._patches, counts):
            us = np.linspace(0.0, 1.0, cu + 1)
            vs = np.linspace(0.0, 1.0, cv + 1)
            points, patch_normals = patch.grid_with_normals(us, vs)
            points = points.reshape(-1, 3)
            corners = patch.control_net[[0, 0, -1, -1], [0, -1, 0, -1]]
            points[[0, cv, cu * (cv + 1), cu * (cv + 1) + cv]] = corners
            for edge in EDGES:
                edge_points = edge_coefficients(patch.control_net, edge)
                if np.all(edge_points == edge_points[0]):  # a pole: exactly its point, not sum_j b_j P ~ P
                    points[_edge_block_indices(edge, int(cu), int(cv))] = edge_points[0]
            uu, vv = np.meshgrid(us, vs, indexing="ij")
            positions.append(points)
            normals.append(patch_normals.reshape(-1, 3))
            uvs.append(np.stack([uu.reshape(-1), vv.reshape(-1)], axis=1))
            triangles.append(grid_triangles(int(cu), int(cv)) + offset)
            offsets.append(offset)
            offset += points.shape[0]
        positions = np.concatenate(positions)
        same_curve = _SAME_CURVE * self._scale()
        for shared in self.shared_edges():
            if shared.gap > same_curve:
                continue
            a = shared.patch_a
            count = int(flat[_slot(a, shared.edge_a)])
            t = np.linspace(0.0, 1.0, count + 1)[1:-1]
            curve = edge_coefficients(self._patches[a].homogeneous(), shared.edge_a)
            interior = _project(de_casteljau(curve, t))
            for patch, edge, flip in ((a, shared.edge_a, False), (shared.patch_b, shared.edge_b, shared.reversed)):
                cu, cv = counts[patch]
                block = offsets[patch] + _edge_block_indices(edge, int(cu), int(cv))[1:-1]
                positions[block[::-1] if flip else block] = interior
        triangles = np.concatenate(triangles)
        corners = positions[triangles]
        collapsed = (
            np.all(corners[:, 0] == corners[:, 1], axis=1)
            | np.all(corners[:, 1] == corners[:, 2], axis=1)
            | np.all(corners[:, 0] == corners[:, 2], axis=1)
        )
        return Mesh(positions, triangles[~collapsed], np.concatenate(normals), np.concatenate(uvs))
