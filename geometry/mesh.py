"""Triangle meshes: the CPU tessellation output, with OBJ, binary STL and PLY files.

A :class:`Mesh` holds ``positions (N, 3)``, optional per-vertex ``normals
(N, 3)`` and ``uvs (N, 2)`` (surface parameters), and ``triangles (M, 3)``
of vertex indices, counter-clockwise seen from the side the normals point
to. Writers are atomic: the file is written to a temporary name in the same
directory and renamed over the target (``os.replace``), so a failure never
leaves a half-written file. Readers turn malformed files into a
:class:`GeometryError` naming the file and line (or byte offset).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .validation import GeometryError, as_float_array, as_instances, as_int_array, require_finite
from . import files
from .files import write_atomic

_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip


def read_bytes(path, what: str) -> bytes:
    """The contents of the mesh file ``path`` (:func:`geometry.files.read_bytes`: regular files only, at most
    :data:`~geometry.files.MAX_MESH_BYTES`); anything else is a GeometryError."""
    return files.read_bytes(path, what, files.MAX_MESH_BYTES)


def _as_index_array(value, name: str, vertex_count: int) -> np.ndarray:
    array = as_int_array(value, name)
    if array.ndim != 2 or array.shape[1] != 3:
        raise GeometryError(f"{name}: expected shape (M, 3) (three vertex indices per triangle), got {array.shape}")
    if array.size and (array.min() < 0 or array.max() >= vertex_count):
        bad = tuple(int(i) for i in np.argwhere((array < 0) | (array >= vertex_count))[0])
        raise GeometryError(
            f"{name}: index {int(array[bad])} at {bad} is out of range; there are {vertex_count} vertices "
            "(indices are zero-based)"
        )
    return array


def _as_attribute(value, name: str, count: int, width: int) -> np.ndarray:
    array = require_finite(as_float_array(value, name), name)
    if array.shape != (count, width):
        raise GeometryError(f"{name}: expected shape ({count}, {width}) (one per vertex), got {array.shape}")
    return array


class Mesh:
    """Indexed triangle mesh (float64 attributes, int64 indices); see the module docstring."""

    def __init__(self, positions, triangles, normals=None, uvs=None):
        positions = require_finite(as_float_array(positions, "positions"), "positions")
        if positions.ndim != 2 or positions.shape[1] != 3 or positions.shape[0] < 1:
            raise GeometryError(f"positions: expected shape (N, 3) with N >= 1, got {positions.shape}")
        count = positions.shape[0]
        self.positions = positions
        self.triangles = _as_index_array(triangles, "triangles", count)
        self.normals = None if normals is None else _as_attribute(normals, "normals", count, 3)
        self.uvs = None if uvs is None else _as_attribute(uvs, "uvs", count, 2)

    def __repr__(self) -> str:
        return f"Mesh(vertices={self.vertex_count}, triangles={self.triangle_count})"

    @property
    def vertex_count(self) -> int:
        return self.positions.shape[0]

    @property
    def triangle_count(self) -> int:
        return self.triangles.shape[0]

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)``: the smallest axis-aligned box holding every vertex."""
        return self.positions.min(axis=0), self.positions.max(axis=0)

    def face_normals(self) -> np.ndarray:
        """Unit normals of the triangles ``(M, 3)`` from their winding (zero for degenerate ones)."""
        a, b, c = (self.positions[self.triangles[:, k]] for k in range(3))
        cross = np.cross(b - a, c - a)
        length = np.linalg.norm(cross, axis=1, keepdims=True)
        return np.divide(cross, length, out=np.zeros_like(cross), where=length > 0)

    def welded(self) -> tuple[np.ndarray, np.ndarray]:
        """``(positions (K, 3), triangles (M, 3))`` with bit-identical positions merged into one vertex.

        The tessellators give both sides of a shared patch edge, and every
        point of a collapsed edge (a pole), the same coordinates, so the
        welded triangles show the surface's connectivity.
        """
        positions, inverse = np.unique(self.positions + 0.0, axis=0, return_inverse=True)  # + 0.0: -0.0 -> 0.0
        return positions, inverse.reshape(-1)[self.triangles]

    def signed_volume(self) -> float:
        """Volume enclosed by the surface (divergence theorem), positive when the winding faces outward.

        ``sum det(a, b, c) / 6`` over the triangles, after welding
        (:meth:`welded`). Each open boundary loop (a chain of edges used by one
        triangle) is closed by a fan from the mean of its vertices, so an
        open model such as the teapot's rim, spout or handle end still
        measures the volume it bounds; for a closed mesh the fans are empty.
        """
        positions, triangles = self.welded()
        a, b, c = (positions[triangles[:, k]] for k in range(3))
        volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum())
        directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
        _, first, uses = np.unique(np.sort(directed, axis=1), axis=0, return_index=True, return_counts=True)
        boundary = directed[first[uses == 1]]
        if boundary.size:
            members, local = np.unique(boundary, return_inverse=True)
            local = local.reshape(-1, 2)
            loops = _edge_components(local, members.size)  # loop label of each boundary vertex
            sums = np.zeros((loops.max() + 1, 3))
            np.add.at(sums, loops, positions[members])
            centres = sums / np.bincount(loops)[:, None]
            labels = loops[local[:, 0]]
            start, end = positions[boundary[:, 0]], positions[boundary[:, 1]]
            volume += float(np.einsum("ij,ij->i", centres[labels], np.cross(end, start)).sum())
        return volume / 6.0

    def compacted(self) -> "Mesh":
        """The same triangles without the vertices no triangle uses (indices renumbered, order kept).

        The tessellators keep one vertex block per patch, so the corners that
        only collapsed triangles used (at poles) stay behind unreferenced;
        the file writers save this compacted mesh.
        """
        used = np.zeros(self.vertex_count, dtype=bool)
        used[self.triangles.reshape(-1)] = True
        if used.all():
            return self
        renumber = np.cumsum(used) - 1
        return Mesh(
            self.positions[used],
            renumber[self.triangles],
            None if self.normals is None else self.normals[used],
            None if self.uvs is None else self.uvs[used],
        )

    @staticmethod
    def merge(meshes) -> "Mesh":
        """One mesh holding all of ``meshes`` (indices offset); normals/uvs kept if every mesh has them."""
        meshes = as_instances(meshes, "meshes", Mesh)
        offsets = np.cumsum([0] + [m.vertex_count for m in meshes[:-1]])
        triangles = np.concatenate([m.triangles + offset for m, offset in zip(meshes, offsets)])
        normals = None
        if all(m.normals is not None for m in meshes):
            normals = np.concatenate([m.normals for m in meshes])
        uvs = None
        if all(m.uvs is not None for m in meshes):
            uvs = np.concatenate([m.uvs for m in meshes])
        return Mesh(np.concatenate([m.positions for m in meshes]), triangles, normals, uvs)

    # -- writers ------------------------------------------------------------------------------
    def save(self, path) -> None:
        """Write by extension: ``.obj``, ``.stl`` (binary) or ``.ply`` (binary)."""
        suffix = Path(path).suffix.lower()
        writers = {".obj": self.save_obj, ".stl": self.save_stl, ".ply": self.save_ply}
        if suffix not in writers:
            raise GeometryError(f"path: unknown mesh format {suffix!r}; use .obj, .stl or .ply")
        writers[suffix](path)

    def save_obj(self, path) -> None:
        """Wavefront OBJ (text): ``v``, ``vt``, ``vn`` lines that round-trip float64 exactly, 1-based faces.

        Writes :meth:`compacted`: only the vertices some triangle uses.
        """
        mesh = self.compacted()
        parts = ["# curvepatch mesh\n"]
        parts.append(_format_rows("v", mesh.positions))
        if mesh.uvs is not None:
            parts.append(_format_rows("vt", mesh.uvs))
        if mesh.normals is not None:
            parts.append(_format_rows("vn", mesh.normals))
        one = mesh.triangles + 1
        if mesh.uvs is not None and mesh.normals is not None:
            corners = np.repeat(one, 3, axis=1)
            faces = _format_rows("f", corners, "%d/%d/%d %d/%d/%d %d/%d/%d")
        elif mesh.normals is not None:
            faces = _format_rows("f", np.repeat(one, 2, axis=1), "%d//%d %d//%d %d//%d")
        elif mesh.uvs is not None:
            faces = _format_rows("f", np.repeat(one, 2, axis=1), "%d/%d %d/%d %d/%d")
        else:
            faces = _format_rows("f", one, "%d %d %d")
        parts.append(faces)
        write_atomic(path, "".join(parts).encode("ascii"))

    def save_stl(self, path) -> None:
        """Binary STL: 80-byte header, triangle count, per triangle its normal and 3 corners (float32)."""
        records = np.zeros(self.triangle_count, dtype=_STL_RECORD)
        records["normal"] = self.face_normals()
        records["vertices"] = self.positions[self.triangles]
        header = b"curvepatch binary STL".ljust(80, b" ")
        count = np.array([self.triangle_count], dtype="<u4").tobytes()
        write_atomic(path, header + count + records.tobytes())

    def save_ply(self, path, binary: bool = True) -> None:
        """PLY: vertices ``x y z [nx ny nz] [s t]`` as double, faces as ``list uchar int``.

        ``binary=True`` writes ``binary_little_endian 1.0``, else ``ascii 1.0``.
        Writes :meth:`compacted`: only the vertices some triangle uses.
        """
        mesh = self.compacted()
        names = ["x", "y", "z"]
        columns = [mesh.positions]
        if mesh.normals is not None:
            names += ["nx", "ny", "nz"]
            columns.append(mesh.normals)
        if mesh.uvs is not None:
            names += ["s", "t"]
            columns.append(mesh.uvs)
        vertices = np.concatenate(columns, axis=1)
        header = [
            "ply",
            f"format {'binary_little_endian' if binary else 'ascii'} 1.0",
            "comment curvepatch mesh",
            f"element vertex {mesh.vertex_count}",
            *[f"property double {name}" for name in names],
            f"element face {mesh.triangle_count}",
            "property list uchar int vertex_indices",
            "end_header",
        ]
        head = ("\n".join(header) + "\n").encode("ascii")
        if binary:
            face_type = np.dtype([("count", "u1"), ("indices", "<i4", (3,))])
            faces = np.zeros(mesh.triangle_count, dtype=face_type)
            faces["count"] = 3
            faces["indices"] = mesh.triangles
            body = vertices.astype("<f8").tobytes() + faces.tobytes()
        else:
            body = (
                _format_rows("", vertices)
                + _format_rows("3", mesh.triangles, "%d %d %d")
            ).encode("ascii")
        write_atomic(path, head + body)


def _edge_components(edges: np.ndarray, vertex_count: int) -> np.ndarray:
    """Connected-component label ``(vertex_count,)`` of each vertex under ``edges (E, 2)`` (union-find)."""
    parent = np.arange(vertex_count)

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in edges.tolist():
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
    roots = np.array([find(x) for x in range(vertex_count)])
    return np.unique(roots, return_inverse=True)[1]


def _format_rows(tag: str, rows: np.ndarray, fmt: str | None = None) -> str:
    """Text lines ``tag v0 v1 ...``; floats as ``%r`` (the shortest decimal that round-trips float64)."""
    if rows.shape[0] == 0:
        return ""
    if fmt is None:
        fmt = " ".join(["%r"] * rows.shape[1])
    line = (f"{tag} " if tag else "") + fmt
    return "\n".join(line % tuple(row) for row in rows.tolist()) + "\n"


# -- readers ----------------------------------------------------------------------------------
def load_mesh(path) -> Mesh:
    """Read a mesh by extension (``.obj``, ``.stl``, ``.ply``)."""
    suffix = Path(path).suffix.lower()
    readers = {".obj": load_obj, ".stl": load_stl, ".ply": load_ply}
    if suffix not in readers:
        raise GeometryError(f"path: unknown mesh format {suffix!r}; use .obj, .stl or .ply")
    return readers[suffix](path)


def load_obj(path) -> Mesh:
    """Read a Wavefront OBJ: ``v``/``vt``/``vn``/``f`` (polygons fan-triangulated, negative indices allowed).

    When every corner uses one index for its position, uv and normal (as
    :meth:`Mesh.save_obj` writes) the vertex table is kept as is, unused
    vertices included; otherwise each distinct (position, uv, normal) index
    triple becomes a vertex. Other statements (``o``, ``g``, ``s``, ``usemtl``, ...) are ignored.
    """
    text = read_bytes(path, "OBJ").decode("utf-8", errors="replace")
    attributes = {"v": [], "vt": [], "vn": []}
    corners: list[tuple[int, int, int]] = []  # (v, vt, vn) 1-based after sign fix; 0 = absent
    triangles: list[tuple[int, int, int]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        fields = line.split()
        tag = fields[0]
        if tag in attributes:
            width = 2 if tag == "vt" else 3
            try:
                values = [float(x) for x in fields[1 : 1 + width]]
            except ValueError:
                raise GeometryError(f"{path}:{number}: non-numeric {tag} coordinate in {raw.strip()!r}") from None
            if len(values) < width or not all(np.isfinite(values)):
                raise GeometryError(f"{path}:{number}: expected {width} finite numbers after {tag!r}, got {raw.strip()!r}")
            attributes[tag].append(values)
        elif tag == "f":
            if len(fields) < 4:
                raise GeometryError(f"{path}:{number}: a face needs at least 3 corners, got {raw.strip()!r}")
            face = [_obj_corner(path, number, field, attributes) for field in fields[1:]]
            base = len(corners)
            corners.extend(face)
            triangles.extend((base, base + k, base + k + 1) for k in range(1, len(face) - 1))
    if not attributes["v"]:
        raise GeometryError(f"{path}: no vertices ('v' lines) in the OBJ file")
    if not triangles:
        raise GeometryError(f"{path}: no faces ('f' lines) in the OBJ file")
    table = np.array(corners, dtype=np.int64)
    count = len(attributes["v"])
    aligned = all(
        np.all((table[:, k] == table[:, 0]) | (table[:, k] == 0)) and len(attributes[kind]) in (0, count)
        for k, kind in ((1, "vt"), (2, "vn"))
    )
    if aligned:  # one index per vertex (what save_obj writes): keep the vertex table as it is
        positions = np.array(attributes["v"])
        uvs = np.array(attributes["vt"]) if np.all(table[:, 1] > 0) else None
        normals = np.array(attributes["vn"]) if np.all(table[:, 2] > 0) else None
        return Mesh(positions, table[:, 0][np.array(triangles)] - 1, normals, uvs)
    unique, inverse = np.unique(table, axis=0, return_inverse=True)
    positions = np.array(attributes["v"])[unique[:, 0] - 1]
    uvs = normals = None
    if np.all(unique[:, 1] > 0):
        uvs = np.array(attributes["vt"])[unique[:, 1] - 1]
    if np.all(unique[:, 2] > 0):
        normals = np.array(attributes["vn"])[unique[:, 2] - 1]
    return Mesh(positions, inverse.reshape(-1)[np.array(triangles)], normals, uvs)


def _obj_corner(path, number: int, field: str, attributes: dict) -> tuple[int, int, int]:
    parts = field.split("/")
    if len(parts) > 3 or not parts[0]:
        raise GeometryError(f"{path}:{number}: malformed face corner {field!r} (expected v, v/vt, v//vn or v/vt/vn)")
    result = []
    for kind, part in zip(("v", "vt", "vn"), parts + [""] * (3 - len(parts))):
        if not part:
            result.append(0)
            continue
        try:
            index = int(part)
        except ValueError:
            raise GeometryError(f"{path}:{number}: non-integer {kind} index {part!r} in face corner {field!r}") from None
        count = len(attributes[kind])
        resolved = index if index > 0 else count + index + 1
        if index == 0 or not 1 <= resolved <= count:
            raise GeometryError(
                f"{path}:{number}: {kind} index {index} is out of range (1..{count} defined so far)"
            )
        result.append(resolved)
    return tuple(result)


def load_stl(path) -> Mesh:
    """Read a binary STL; corners with bit-identical coordinates are welded into one vertex.

    The stored facet normals are not per-vertex data, so ``normals`` is ``None``.
    """
    data = read_bytes(path, "STL")
    if len(data) < 84:
        raise GeometryError(f"{path}: {len(data)} bytes is too short for a binary STL (header 80 + count 4)")
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    expected = 84 + count * _STL_RECORD.itemsize
    if len(data) != expected:
        hint = " (this looks like ASCII STL, which is not supported)" if data[:5].lower() == b"solid" else ""
        raise GeometryError(
            f"{path}: binary STL announces {count} triangles ({expected} bytes) but the file has "
            f"{len(data)} bytes{hint}"
        )
    if count == 0:
        raise GeometryError(f"{path}: the STL file holds no triangles")
    records = np.frombuffer(data, dtype=_STL_RECORD, count=count, offset=84)
    corners = records["vertices"].reshape(-1, 3).astype(np.float64)
    if not np.all(np.isfinite(corners)):
        bad = int(np.argwhere(~np.isfinite(corners))[0, 0]) // 3
        raise GeometryError(f"{path}: triangle {bad} has a non-finite coordinate")
    positions, inverse = np.unique(corners, axis=0, return_inverse=True)
    return Mesh(positions, inverse.reshape(-1, 3))


def load_ply(path) -> Mesh:
    """Read a PLY file (ascii, binary little or big endian) with ``vertex`` and ``face`` elements.

    Uses ``x y z`` and, when present, ``nx ny nz`` and ``s t`` (or ``u v``);
    polygons are fan-triangulated; other elements are skipped.
    """
    data = read_bytes(path, "PLY")
    end = re.search(rb"end_header\r?\n", data)
    if not data.startswith(b"ply") or end is None:
        raise GeometryError(f"{path}: not a PLY file (missing 'ply' magic or 'end_header' line)")
    header_lines = data[: end.start()].decode("ascii", errors="replace").splitlines()
    fmt = None
    elements: list[tuple[str, int, list[tuple]]] = []
    for number, line in enumerate(header_lines, start=1):
        words = line.split()
        if not words or words[0] in ("ply", "comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) == 3:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            if len(words) == 5 and words[1] == "list" and words[2] in _PLY_TYPES and words[3] in _PLY_TYPES:
                elements[-1][2].append((words[4], "list", _PLY_TYPES[words[2]], _PLY_TYPES[words[3]]))
            elif len(words) == 3 and words[1] in _PLY_TYPES:
                elements[-1][2].append((words[2], "scalar", _PLY_TYPES[words[1]]))
            else:
                raise GeometryError(f"{path}:{number}: unsupported PLY property line {line!r}")
        else:
            raise GeometryError(f"{path}:{number}: unexpected PLY header line {line!r}")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise GeometryError(f"{path}: unknown or missing PLY format {fmt!r}")
    body = data[end.end() :]
    parsed = _ply_ascii(path, body, elements, len(header_lines) + 1) if fmt == "ascii" else _ply_binary(
        path, body, elements, "<" if fmt == "binary_little_endian" else ">"
    )
    if "vertex" not in parsed or "face" not in parsed:
        raise GeometryError(f"{path}: a PLY mesh needs 'vertex' and 'face' elements")
    vertex = parsed["vertex"]
    for name in ("x", "y", "z"):
        if name not in vertex:
            raise GeometryError(f"{path}: the vertex element has no {name!r} property")
    positions = np.stack([vertex[k] for k in ("x", "y", "z")], axis=1).astype(np.float64)
    normals = uvs = None
    if all(k in vertex for k in ("nx", "ny", "nz")):
        normals = np.stack([vertex[k] for k in ("nx", "ny", "nz")], axis=1).astype(np.float64)
    for pair in (("s", "t"), ("u", "v"), ("texture_u", "texture_v")):
        if all(k in vertex for k in pair):
            uvs = np.stack([vertex[k] for k in pair], axis=1).astype(np.float64)
            break
    faces = parsed["face"].get("vertex_indices", parsed["face"].get("vertex_index"))
    if faces is None:
        raise GeometryError(f"{path}: the face element has no 'vertex_indices' list")
    if isinstance(faces, np.ndarray):  # every polygon has the same corner count
        triangles = np.concatenate(
            [faces[:, [0, k, k + 1]] for k in range(1, faces.shape[1] - 1)], axis=0
        ) if faces.shape[1] >= 3 else np.empty((0, 3), dtype=np.int64)
    else:
        triangles = [(f[0], f[k], f[k + 1]) for f in faces for k in range(1, len(f) - 1)]
    if len(triangles) == 0:
        raise GeometryError(f"{path}: the PLY file holds no triangles")
    try:
        return Mesh(positions, np.array(triangles, dtype=np.int64), normals, uvs)
    except GeometryError as exc:
        raise GeometryError(f"{path}: {exc}") from None


def _ply_ascii(path, body: bytes, elements, first_line: int) -> dict:
    lines = body.decode("ascii", errors="replace").splitlines()
    result = {}
    cursor = 0
    for name, count, properties in elements:
        columns: dict[str, list] = {prop[0]: [] for prop in properties}
        for _ in range(count):
            while cursor < len(lines) and not lines[cursor].strip():
                cursor += 1
            if cursor >= len(lines):
                raise GeometryError(f"{path}: truncated PLY: element {name!r} announces {count} entries")
            tokens = lines[cursor].split()
            where = f"{path}:{first_line + cursor}"
            cursor += 1
            position = 0
            try:
                for prop in properties:
                    if prop[1] == "list":
                        length = int(tokens[position])
                        values = [int(float(x)) for x in tokens[position + 1 : position + 1 + length]]
                        if len(values) != length:
                            raise IndexError
                        columns[prop[0]].append(values)
                        position += 1 + length
                    else:
                        columns[prop[0]].append(float(tokens[position]))
                        position += 1
            except (ValueError, IndexError):
                raise GeometryError(f"{where}: malformed {name!r} entry {lines[cursor - 1].strip()!r}") from None
        result[name] = {
            key: (values if props[1] == "list" else np.array(values))
            for (key, values), props in zip(columns.items(), properties)
        }
    return result


def _ply_binary(path, body: bytes, elements, order: str) -> dict:
    result = {}
    offset = 0
    for name, count, properties in elements:
        if all(prop[1] == "scalar" for prop in properties):
            dtype = np.dtype([(prop[0], order + prop[2]) for prop in properties])
            if offset + count * dtype.itemsize > len(body):
                raise GeometryError(f"{path}: truncated PLY: element {name!r} needs {count * dtype.itemsize} bytes")
            table = np.frombuffer(body, dtype=dtype, count=count, offset=offset)
            offset += count * dtype.itemsize
            result[name] = {prop[0]: table[prop[0]] for prop in properties}
            continue
        fixed = _fixed_list_layout(body, offset, properties, order)
        if fixed is not None and offset + count * fixed.itemsize <= len(body):
            table = np.frombuffer(body, dtype=fixed, count=count, offset=offset)
            lengths_match = all(
                np.all(table[f"{prop[0]}_count"] == fixed[prop[0]].shape[0]) for prop in properties if prop[1] == "list"
            )
            if lengths_match:
                offset += count * fixed.itemsize
                result[name] = {
                    prop[0]: table[prop[0]] for prop in properties
                }
                continue
        columns: dict[str, list] = {prop[0]: [] for prop in properties}
        for _ in range(count):
            for prop in properties:
                if prop[1] == "list":
                    length_type = np.dtype(order + prop[2])
                    item_type = np.dtype(order + prop[3])
                    if offset + length_type.itemsize > len(body):
                        raise GeometryError(f"{path}: truncated PLY in element {name!r}")
                    length = int(np.frombuffer(body, length_type, 1, offset)[0])
                    offset += length_type.itemsize
                    if offset + length * item_type.itemsize > len(body):
                        raise GeometryError(f"{path}: truncated PLY in element {name!r}")
                    columns[prop[0]].append(np.frombuffer(body, item_type, length, offset).tolist())
                    offset += length * item_type.itemsize
                else:
                    item_type = np.dtype(order + prop[2])
                    if offset + item_type.itemsize > len(body):
                        raise GeometryError(f"{path}: truncated PLY in element {name!r}")
                    columns[prop[0]].append(float(np.frombuffer(body, item_type, 1, offset)[0]))
                    offset += item_type.itemsize
        result[name] = {
            key: (values if props[1] == "list" else np.array(values))
            for (key, values), props in zip(columns.items(), properties)
        }
    return result


def _fixed_list_layout(body: bytes, offset: int, properties, order: str) -> np.dtype | None:
    """A record dtype for an element whose lists all have the lengths of its first entry, or None."""
    fields = []
    position = offset
    for prop in properties:
        if prop[1] == "list":
            length_type = np.dtype(order + prop[2])
            item_type = np.dtype(order + prop[3])
            if position + length_type.itemsize > len(body):
                return None
            length = int(np.frombuffer(body, length_type, 1, position)[0])
            if length < 1:
                return None
            fields.append((f"{prop[0]}_count", length_type))
            fields.append((prop[0], item_type, (length,)))
            position += length_type.itemsize + length * item_type.itemsize
        else:
            item_type = np.dtype(order + prop[2])
            fields.append((prop[0], item_type))
            position += item_type.itemsize
    return np.dtype(fields)
