"""Shared-edge topology of a set of Bezier patches: which edges meet, how continuously, and orientation.

Two patch edges are *shared* when their corner control points coincide
(bit-for-bit, either orientation) and their curves stay within 5% of the
edge length of each other (two halves of one closed boundary loop, like the
open end of the teapot's handle, share corners but are not neighbours);
among several candidates the closest curves pair first. Collapsed edges
(poles: every control point the same) have no neighbour. A shared edge is
C0 when both edge curves agree (gap 0: identical control points give
bit-identical curve points) and G1 when the two patches' normals agree
along it.

Orientation: a patch's normal is ``Su x Sv``; its boundary, walked
counter-clockwise about that normal, runs along ``v0`` and ``u1`` in their
parameter direction and along ``v1`` and ``u0`` against it. Two patches are
consistently oriented across a shared edge when they walk it in opposite
directions. :func:`orientation_flips` finds, per connected component of the
shared-edge graph, which patches to reverse so that all of them agree.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .bernstein import de_casteljau
from .patch import BezierPatch
from .tessellate import EDGES, edge_coefficients

#: Parameter samples per edge for the continuity report and the pairing of candidate edges.
EDGE_SAMPLES = 17
#: Edges with coinciding corners pair only if their curves stay this close (relative to the edge length):
#: two halves of one closed boundary loop (the teapot handle's open end) share corners but are far apart.
_NEAR_CURVE = 0.05
#: Direction in which a patch's counter-clockwise boundary walks each edge, relative to the edge's parameter.
_WALK = {"v0": 1, "u1": 1, "v1": -1, "u0": -1}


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

    @property
    def orientations_agree(self) -> bool:
        """Whether the two patches' normals ``Su x Sv`` lie on the same side across this edge."""
        return _WALK[self.edge_a] * _WALK[self.edge_b] * (-1 if self.reversed else 1) == -1


@dataclass(frozen=True)
class EdgeContinuity:
    """Continuity of one shared edge: ``gap`` (C0, model units) and ``angle`` (G1, radians)."""

    edge: SharedEdge
    gap: float
    angle: float

    @property
    def is_c0(self) -> bool:
        return self.gap == 0.0


def edge_parameters(edge: str, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u, v)`` of the points at edge parameter ``t`` on edge ``edge``."""
    fixed = np.zeros_like(t) if edge.endswith("0") else np.ones_like(t)
    return (fixed, t) if edge.startswith("u") else (t, fixed)


def project(homogeneous: np.ndarray) -> np.ndarray:
    """Points from homogeneous coordinates ``(..., d + 1)``."""
    return homogeneous[..., :-1] / homogeneous[..., -1:]


def _polygon_length(homogeneous: np.ndarray) -> float:
    """Length of an edge's (projected) control polygon: an upper bound of the curve's length."""
    return float(np.linalg.norm(np.diff(project(homogeneous), axis=0), axis=1).sum())


def find_shared_edges(patches: tuple[BezierPatch, ...]) -> list[SharedEdge]:
    """The shared edges of ``patches`` (module docstring), sorted by ``(patch_a, edge_a)``."""
    t = np.linspace(0.0, 1.0, EDGE_SAMPLES)
    records = []  # (patch, edge, homogeneous edge points, start key, end key)
    groups: dict[frozenset, list[int]] = {}
    for p, patch in enumerate(patches):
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
                curve_x = project(de_casteljau(rx[2], t))
                length = max(_polygon_length(rx[2]), _polygon_length(ry[2]))
                for flipped in orientations:
                    other = ry[2][::-1] if flipped else ry[2]
                    gap = float(np.linalg.norm(curve_x - project(de_casteljau(other, t)), axis=1).max())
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


def edge_continuity(patches: tuple[BezierPatch, ...], shared_edges: list[SharedEdge],
                    samples: int) -> list[EdgeContinuity]:
    """Per shared edge: max position gap (C0) and max angle between the two unit normals (G1, radians).

    The gap compares the two edge curves at ``samples`` matching parameters,
    each evaluated by de Casteljau from its own control points (so identical
    control points give exactly 0). The angle uses each patch's own unit
    normal at its own parameters (limit normals at collapsed corners); it is
    measured between the normals as they are, so it is near pi across an
    edge where the orientations disagree.
    """
    t = np.linspace(0.0, 1.0, samples)
    report = []
    for shared in shared_edges:
        a, b = patches[shared.patch_a], patches[shared.patch_b]
        curve_a = edge_coefficients(a.homogeneous(), shared.edge_a)
        curve_b = edge_coefficients(b.homogeneous(), shared.edge_b)
        if shared.reversed:
            curve_b = curve_b[::-1]
        difference = project(de_casteljau(curve_a, t)) - project(de_casteljau(curve_b, t))
        gap = float(np.linalg.norm(difference, axis=1).max())
        normal_a = a.normal(*edge_parameters(shared.edge_a, t))
        normal_b = b.normal(*edge_parameters(shared.edge_b, 1.0 - t if shared.reversed else t))
        # atan2(|a x b|, a . b): accurate for tiny angles, where arccos(a . b) bottoms out near 2e-8.
        sine = np.linalg.norm(np.cross(normal_a, normal_b), axis=1)
        cosine = np.einsum("ij,ij->i", normal_a, normal_b)
        report.append(EdgeContinuity(shared, gap, float(np.arctan2(sine, cosine).max())))
    return report


def orientation_flips(patch_count: int, shared_edges: list[SharedEdge]) -> tuple[np.ndarray, np.ndarray]:
    """``(flips (P,) bool, components (P,) int)``: which patches to reverse for one orientation per component.

    A breadth-first search over the shared-edge graph from the lowest
    patch of each connected component keeps that patch as it is and
    reverses a neighbour exactly when its orientation disagrees across the
    shared edge (:attr:`SharedEdge.orientations_agree`). ``components``
    numbers the connected components ``0, 1, ...`` in order of their lowest
    patch. On a non-orientable arrangement (a Moebius strip of patches)
    the first assignment reached stands.
    """
    neighbours: list[list[tuple[int, bool]]] = [[] for _ in range(patch_count)]
    for shared in shared_edges:
        differ = not shared.orientations_agree
        neighbours[shared.patch_a].append((shared.patch_b, differ))
        neighbours[shared.patch_b].append((shared.patch_a, differ))
    flips = np.zeros(patch_count, dtype=bool)
    components = np.full(patch_count, -1, dtype=np.int64)
    count = 0
    for start in range(patch_count):
        if components[start] >= 0:
            continue
        components[start] = count
        queue = deque([start])
        while queue:
            patch = queue.popleft()
            for other, differ in neighbours[patch]:
                if components[other] < 0:
                    components[other] = count
                    flips[other] = flips[patch] ^ differ
                    queue.append(other)
        count += 1
    return flips, components


def reversed_u(patch: BezierPatch) -> BezierPatch:
    """The same surface with ``u`` reversed, ``T(u, v) = S(1 - u, v)``: its normals ``Su x Sv`` flip."""
    return BezierPatch.from_homogeneous(patch.homogeneous()[::-1])
