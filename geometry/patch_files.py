"""The classic text format of bicubic patch sets (the Utah teapot's): parsing and writing.

Layout: a line with the patch count; one line per patch with 16 one-based
vertex indices (row-major 4x4 control net, ``index[4 i + j]`` is ``P_ij``);
a line with the vertex count; one ``x, y, z`` line per vertex. Fields are
separated by commas and/or spaces; blank lines are ignored.

:func:`parse_patch_text` returns the vertex table and zero-based index grids;
:class:`geometry.PatchSet` builds its patches from them.
"""

from __future__ import annotations

import re

import numpy as np

from .validation import GeometryError

_SEPARATORS = re.compile(r"\s*,\s*|\s+")


def _quoted(text: str, limit: int = 40) -> str:
    """``repr(text)``, cut to ``limit`` characters with its full length stated (messages stay one short line)."""
    return repr(text) if len(text) <= limit else f"{text[:limit]!r}... ({len(text)} characters)"


def _count_text(value: int) -> str:
    """A count for a message: in full up to 20 digits, else its first digits and its length."""
    digits = str(value)
    return digits if len(digits) <= 20 else f"{digits[:20]}... ({len(digits)} digits)"


def parse_patch_text(text: str, source: str) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (V, 3) float64, indices (P, 4, 4) zero-based int64)`` from the text of a patch file.

    Any defect (empty, truncated, wrong counts, non-numeric or non-finite
    fields, indices out of range, trailing content) raises a GeometryError
    naming ``source:line``; nothing partial is returned.
    """
    lines = [(number, line.strip()) for number, line in enumerate(text.splitlines(), start=1) if line.strip()]
    if not lines:
        raise GeometryError(f"{source}: the file is empty; expected the patch count on line 1")
    cursor = 0

    def next_line(what: str) -> tuple[int, list[str]]:
        nonlocal cursor
        if cursor >= len(lines):
            raise GeometryError(f"{source}:{lines[-1][0] + 1}: unexpected end of file; expected {what}")
        number, content = lines[cursor]
        cursor += 1
        fields = _SEPARATORS.split(content)
        if "" in fields:
            raise GeometryError(f"{source}:{number}: empty field in {_quoted(content)} (doubled or trailing separator)")
        return number, fields

    #: Larger indices cannot be any file's vertex (and overflow the int64 index table).
    _MAX_INDEX = 2**62

    def count_line(what: str) -> int:
        number, fields = next_line(what)
        if len(fields) != 1:
            raise GeometryError(f"{source}:{number}: {what}: expected one integer, got {len(fields)} fields")
        try:
            value = int(fields[0])
        except ValueError:
            raise GeometryError(f"{source}:{number}: {what}: expected an integer, got {_quoted(fields[0])}") from None
        if value < 1:
            raise GeometryError(f"{source}:{number}: {what}: must be >= 1, got {_count_text(value)}")
        return value

    patch_count = count_line("the patch count")
    index_rows, index_lines = [], []
    for p in range(patch_count):
        number, fields = next_line(f"patch line {p + 1} of {_count_text(patch_count)} (16 vertex indices)")
        if len(fields) != 16:
            raise GeometryError(
                f"{source}:{number}: patch {p + 1}: expected 16 vertex indices, got {len(fields)} "
                "(is the patch count right?)"
            )
        row = []
        for k, field in enumerate(fields):
            try:
                row.append(int(field))
            except ValueError:
                raise GeometryError(
                    f"{source}:{number}: patch {p + 1}, field {k + 1}: expected an integer vertex index, got {_quoted(field)}"
                ) from None
            if abs(row[-1]) > _MAX_INDEX:
                raise GeometryError(f"{source}:{number}: patch {p + 1}, field {k + 1}: vertex index "
                                    f"{field[:20]}... ({len(field)} digits) is out of range")
        index_rows.append(row)
        index_lines.append(number)
    vertex_count = count_line("the vertex count")
    # Rows are collected as they are read (not preallocated from the count), so a count far beyond
    # the file's length ends as "unexpected end of file" instead of allocating the announced table.
    vertex_rows = []
    for k in range(vertex_count):
        number, fields = next_line(f"vertex line {k + 1} of {_count_text(vertex_count)} (x, y, z)")
        if len(fields) != 3:
            raise GeometryError(f"{source}:{number}: vertex {k + 1}: expected 3 coordinates, got {len(fields)}")
        row = []
        for c, field in enumerate(fields):
            try:
                value = float(field)
            except ValueError:
                raise GeometryError(
                    f"{source}:{number}: vertex {k + 1}, {'xyz'[c]}: expected a number, got {_quoted(field)}"
                ) from None
            if not np.isfinite(value):
                raise GeometryError(f"{source}:{number}: vertex {k + 1}, {'xyz'[c]}: non-finite value {_quoted(field)}")
            row.append(value)
        vertex_rows.append(row)
    if cursor < len(lines):
        number, content = lines[cursor]
        raise GeometryError(
            f"{source}:{number}: unexpected content {_quoted(content)} after the last vertex "
            f"(the file announced {vertex_count} vertices)"
        )
    vertices = np.array(vertex_rows, dtype=np.float64).reshape(vertex_count, 3)
    indices = np.array(index_rows, dtype=np.int64)
    for p, (row, number) in enumerate(zip(indices, index_lines)):
        bad = np.flatnonzero((row < 1) | (row > vertex_count))
        if bad.size:
            k = int(bad[0])
            raise GeometryError(
                f"{source}:{number}: patch {p + 1}, field {k + 1}: vertex index {int(row[k])} is out of range "
                f"1..{vertex_count} (indices are one-based)"
            )
    return vertices, (indices - 1).reshape(-1, 4, 4)


def format_patch_text(vertices: np.ndarray, indices: np.ndarray) -> str:
    """The text of a patch file for a vertex table ``(V, 3)`` and zero-based index grids ``(P, 4, 4)``.

    Coordinates are written with ``repr`` (the shortest decimal that reads
    back as the same float64), so a written set loads bit-identically.
    """
    lines = [str(indices.shape[0])]
    lines += [",".join(str(int(i) + 1) for i in row.reshape(-1)) for row in indices]
    lines.append(str(vertices.shape[0]))
    lines += [",".join(repr(float(x)) for x in vertex) for vertex in vertices]
    return "\n".join(lines) + "\n"
