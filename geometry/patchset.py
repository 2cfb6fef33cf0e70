"""Sets of Bezier patches with shared-edge topology (the Utah teapot and friends).

The topology (which patch edges are shared, how continuously the patches
meet there, and their orientation) is :mod:`geometry.patch_topology`; the
file format (``PatchSet.load`` / ``save``) is :mod:`geometry.patch_files`.
How well continuity is kept across patches (the hard part of patch
modelling) is what :meth:`PatchSet.edge_continuity` measures.

Tessellation is crack-free: segment counts are unified over chains of
shared edges (a patch's ``u`` count serves both its ``v = 0`` and ``v = 1``
edges, so counts propagate across neighbours), every C0 shared edge gets its
vertices from one evaluation of its edge curve, copied to both patches, and
every patch corner is its exact control point. The result has no T-junctions
and no cracks: the vertices on a shared edge are bit-identical on both sides.
"""

from __future__ import annotations

import numpy as np

from .validation import MAX_POINTS, GeometryError, as_float_array, as_instances, as_int, as_int_array, require_finite
from .bernstein import de_casteljau
from .files import read_bytes, write_atomic
from .mesh import Mesh
from .patch import BezierPatch
from .surface import Surfaces
from .patch_files import format_patch_text, parse_patch_text
from .patch_topology import (EDGE_SAMPLES, EdgeContinuity, SharedEdge, edge_continuity, find_shared_edges,
                             orientation_flips, project, reversed_u)
from .tessellate import (EDGES, counts_from_numerators, edge_coefficients, grid_triangles, patch_count_numerators, resolution,
                         tessellation_levels)

__all__ = ["EdgeContinuity", "PatchSet", "SharedEdge", "ORIENTATIONS"]

#: Edges whose curves differ by at most this (relative to the set's size) share their vertices.
_SAME_CURVE = 1e-12
#: Values of the ``orient`` argument: ``"outward"`` (orient every connected piece outward) or ``None`` (as given).
ORIENTATIONS = ("outward", None)
#: Segments per patch direction of the coarse mesh whose signed volume picks each piece's outward side.
#: Largest control point coordinate :meth:`PatchSet.oriented` measures: normals and volumes multiply three.
_ORIENT_MAX_COORDINATE = 1e100
_ORIENT_SEGMENTS = 6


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


def check_orient(orient) -> None:
    """A GeometryError naming ``orient`` unless it is one of :data:`ORIENTATIONS`."""
    if orient not in ORIENTATIONS:
        raise GeometryError(f"orient: expected 'outward' or None (keep the file's patch order), got {orient!r}")


class PatchSet(Surfaces):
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
    def load(cls, path, *, orient: str | None = "outward") -> "PatchSet":
        """Read a patch file (:mod:`geometry.patch_files`); any defect raises naming ``file:line``.

        A malformed file (empty, truncated, wrong counts, non-numeric or
        non-finite fields, indices out of range, trailing content) never
        yields a partial set. ``orient="outward"`` (the default) returns
        :meth:`oriented`: every connected piece consistently oriented with its
        normals ``Su x Sv`` pointing out of the volume it bounds (the Utah
        teapot file's patches face into the pot). ``orient=None`` keeps the
        patches exactly as the file gives them.
        """
        check_orient(orient)
        return cls.loads(read_bytes(path, "patch set").decode("utf-8", errors="replace"), str(path), orient=orient)

    @classmethod
    def loads(cls, text: str, source: str = "patch set", *, orient: str | None = "outward") -> "PatchSet":
        """:meth:`load` from the text of a patch file; errors name ``source:line``."""
        check_orient(orient)
        vertices, indices = parse_patch_text(text, source)
        patchset = cls.from_indexed(vertices, indices)
        return patchset.oriented() if orient == "outward" else patchset

    def save(self, path) -> None:
        """Write the patch file format atomically (bicubic polynomial 3D patches only).

        Sets read from a file keep their vertex table; other sets get one
        vertex per distinct control point (bit-identical points merge).
        """
        if self._indices is not None:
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
        write_atomic(path, format_patch_text(vertices, indices).encode("ascii"))

    def flipped(self) -> "PatchSet":
        """The same surfaces with every patch's ``u`` and ``v`` swapped, so every normal ``Su x Sv`` flips.

        An indexed set keeps its vertex table (with transposed index grids).
        """
        patches = [patch.transposed() for patch in self._patches]
        if self._indices is None:
            return PatchSet(patches)
        indices = np.ascontiguousarray(self._indices.transpose(0, 2, 1))
        indices.setflags(write=False)
        return PatchSet._indexed(patches, self._vertices, indices)

    def oriented(self) -> "PatchSet":
        """The same surfaces, each connected piece oriented consistently and outward (3D patches).

        Patches are reversed in ``u`` (``T(u, v) = S(1 - u, v)``) where needed
        so that neighbours agree across every shared edge
        (:func:`geometry.patch_topology.orientation_flips`); then each
        connected piece of the shared-edge graph whose coarse tessellation has
        a negative :meth:`Mesh.signed_volume` is reversed as a whole, so the
        normals point out of the volume it bounds (open boundary loops such as
        the teapot's rim count as closed by flat fans). A set that is already
        oriented comes back as it is. An indexed set keeps its vertex table
        (index grids reversed along ``u`` for the reversed patches).
        """
        if self._patches[0].dimension != 3:
            raise GeometryError(f"oriented: needs 3D patches, these have dimension {self._patches[0].dimension}")
        largest = max(float(np.abs(patch.control_net).max()) for patch in self._patches)
        if largest > _ORIENT_MAX_COORDINATE:
            raise GeometryError(
                f"orient: coordinate {largest:.3g} exceeds {_ORIENT_MAX_COORDINATE:g} (volumes overflow float64); "
                "scale the model down, or load with orient=None"
            )
        flips, components = orientation_flips(len(self), self.shared_edges())
        consistent = self._reversed_u(flips)
        counts = np.full((len(self), 2), _ORIENT_SEGMENTS, dtype=np.int64)
        mesh = consistent.tessellate_counts(counts)
        block = (_ORIENT_SEGMENTS + 1) ** 2
        piece = components[mesh.triangles[:, 0] // block]  # the connected piece of each triangle's patch
        for c in range(int(components.max()) + 1):
            triangles = mesh.triangles[piece == c]
            if triangles.size and Mesh(mesh.positions, triangles).signed_volume() < 0.0:
                flips[components == c] ^= True
        return self._reversed_u(flips)

    def _reversed_u(self, flags: np.ndarray) -> "PatchSet":
        """This set with the patches where ``flags`` (``(P,)`` bool) is set reversed in ``u``; ``self`` if none."""
        if not flags.any():
            return self
        patches = [reversed_u(p) if flag else p for p, flag in zip(self._patches, flags)]
        if self._indices is None:
            return PatchSet(patches)
        indices = self._indices.copy()
        indices[flags] = indices[flags, ::-1, :]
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

    @property
    def dimension(self) -> int:
        """``d`` of every patch."""
        return self._patches[0].dimension

    def to_bezier(self) -> tuple[BezierPatch, ...]:
        """The patches, in set order (the :class:`~geometry.surface.Surfaces` contract)."""
        return self._patches

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` of the surfaces (union of :meth:`BezierPatch.bounding_box`)."""
        boxes = [p.bounding_box() for p in self._patches]
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    def _scale(self) -> float:
        points = np.concatenate([p.control_net.reshape(-1, p.dimension) for p in self._patches])
        return max(1.0, float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))))

    # -- topology ------------------------------------------------------------------------------
    def shared_edges(self) -> list[SharedEdge]:
        """Pairs of patch edges with coinciding corners (collapsed edges excluded): :mod:`geometry.patch_topology`."""
        if self._shared is None:
            self._shared = find_shared_edges(self._patches)
        return list(self._shared)

    def edge_continuity(self, samples: int = EDGE_SAMPLES) -> list[EdgeContinuity]:
        """Per shared edge: max position gap (C0) and max angle between the two normals (G1, radians).

        See :func:`geometry.patch_topology.edge_continuity`. Patches must be 3D.
        """
        return edge_continuity(self._patches, self.shared_edges(), as_int(samples, "samples", minimum=2))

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
        vertices = int(np.sum((array[:, 0] + 1.0) * (array[:, 1] + 1.0)))
        if vertices > MAX_POINTS:
            raise GeometryError(f"counts: {vertices:.3g} mesh vertices exceed the limit of {MAX_POINTS:.3g}; "
                                "use fewer segments or a larger tolerance")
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
            interior = project(de_casteljau(curve, t))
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
