"""Atomic file output shared by every writer in the project (meshes, patch sets, scenes, PNGs)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .validation import GeometryError


def _default_mode() -> int:
    """``0o666`` filtered by the process umask: the mode ``open()`` would give a new file."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write_atomic(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` via a temporary file in the same directory and ``os.replace``.

    Readers never see a partial file: either the old content or the new one.
    The new file gets the permissions a plain ``open(path, "wb")`` would
    (``mkstemp`` alone would leave it 0600). A missing directory is a
    GeometryError naming it.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise GeometryError(f"path: directory {str(directory)!r} does not exist; create it first")
    fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(temporary, _default_mode())
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise
    return path
