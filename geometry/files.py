"""File input and output shared by every reader and writer in the project (scenes, patch sets, meshes, PNGs).

Input: :func:`read_bytes` / :func:`read_text` read regular files only, with a
size cap, so a FIFO (which would block forever), a device (``/dev/zero``
never ends) or a huge file is refused with one line before anything is read.

Output: :func:`write_atomic` writes through a temporary file in the target
directory and ``os.replace``, so readers see the old content or the new one,
never a partial file.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from pathlib import Path

from .validation import GeometryError

#: Largest scene or patch file read, in bytes: bounds the memory and parse time of one input
#: (the largest shipped file is a few kilobytes; a scene this large would take minutes to build).
MAX_INPUT_BYTES = 64 * 1024 * 1024

#: Largest mesh file (OBJ, STL, PLY) read, in bytes: a binary STL of 10 million triangles fits.
MAX_MESH_BYTES = 512 * 1024 * 1024

_FILE_TYPES = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(path) -> str | None:
    """What ``path`` is when it is not a regular file (symlinks followed): ``"missing"``, ``"a directory"``,
    ``"a FIFO (named pipe)"``, ``"a character device"``, ...; None for a regular file."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "missing"
    except OSError:
        return None  # unreadable for another reason: the read reports it with the system's words
    return _kind_of_mode(mode)


def _kind_of_mode(mode: int) -> str | None:
    if stat.S_ISREG(mode):
        return None
    return next((name for test, name in _FILE_TYPES if test(mode)), "not a regular file")


def read_bytes(path, what: str, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The contents of the regular file ``path`` (symlinks followed), at most ``limit`` bytes.

    ``what`` names the file in errors (``"scene"``, ``"patch set"``). A
    missing file, a directory, FIFO, device or socket, a file over ``limit``
    bytes, or any read error is a GeometryError ``"<path>: cannot read: ..."``;
    nothing is read from a file that is refused. The file is opened without
    blocking, so a FIFO put in place between the check and the open is still
    refused instead of waiting for a writer.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise GeometryError(f"path: expected a file path (str or os.PathLike), got {type(path).__name__}")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise GeometryError(f"{path}: cannot read: no such {what} file") from None
    except OSError as exc:
        raise GeometryError(f"{path}: cannot read the {what} file ({_reason(exc)})") from None
    try:
        info = os.fstat(fd)
        kind = _kind_of_mode(info.st_mode)
        if kind is not None:
            raise GeometryError(f"{path}: cannot read: it is {kind}, not a regular {what} file")
        if info.st_size > limit:
            raise GeometryError(f"{path}: cannot read: the {what} file has {info.st_size} bytes, over the limit "
                                f"of {limit} bytes")
        chunks, total = [], 0
        while True:
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:  # the file grew while it was read
                raise GeometryError(f"{path}: cannot read: the {what} file has more than {limit} bytes")
        return b"".join(chunks)
    except OSError as exc:
        raise GeometryError(f"{path}: cannot read the {what} file ({_reason(exc)})") from None
    finally:
        os.close(fd)


def read_text(path, what: str, limit: int = MAX_INPUT_BYTES) -> str:
    """:func:`read_bytes` decoded as UTF-8; invalid UTF-8 is a GeometryError naming the byte offset."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GeometryError(f"{path}: cannot read: the {what} file is not UTF-8 text (byte {exc.start}: "
                            f"{exc.reason})") from None


def _reason(exc: OSError) -> str:
    """The system's words for an OSError, without the repeated file name."""
    return exc.strerror or errno.errorcode.get(exc.errno or 0, "") or str(exc)


def write_failure(exc: OSError) -> str:
    """Why a write failed, for one line: the system's reason and what to do about it
    (``"No space left on device; free space on that file system or write elsewhere"``)."""
    hints = {
        errno.ENAMETOOLONG: "use a shorter file name",
        errno.ENOSPC: "free space on that file system or write elsewhere",
        errno.EDQUOT: "the disk quota is exhausted; free space or write elsewhere",
        errno.EFBIG: "the file is larger than this process or file system allows; write a smaller image",
        errno.EROFS: "that file system is read-only; write elsewhere",
        errno.EACCES: "no permission to write there; write elsewhere",
        errno.EPERM: "not permitted to write there; write elsewhere",
        errno.ENOENT: "that directory does not accept new files (a virtual file system such as /proc); write elsewhere",
    }
    hint = hints.get(exc.errno or 0)
    return _reason(exc) + (f"; {hint}" if hint else "")


def output_error(path, exc: OSError) -> str:
    """One line for a file-system error writing ``path``: ``"<path>: cannot write (<reason>; <hint>)"``."""
    return f"{path}: cannot write ({write_failure(exc)})"


class OutputError(GeometryError, OSError):
    """A file could not be written: one line with the path, the system's reason and what to do.

    Both a GeometryError (the project's documented error) and an OSError (what file-system code expects).
    """


def _default_mode() -> int:
    """``0o666`` filtered by the process umask: the mode ``open()`` would give a new file."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write_target(path) -> Path:
    """The file a write to ``path`` changes: the final target when ``path`` is a symbolic link (which is
    kept, as a plain ``open(path, "wb")`` would), else ``path`` itself."""
    path = Path(path)
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def write_atomic(path, data) -> Path:
    """Write ``data`` (bytes, or an iterable of bytes chunks) to ``path`` via a temporary file in the same
    directory and ``os.replace``; returns ``path``.

    Readers never see a partial file: either the old content or the new one.
    A symbolic link is kept and its target written (:func:`write_target`).
    The new file gets the permissions a plain ``open(path, "wb")`` would
    (``mkstemp`` alone would leave it 0600). Any exception, including a
    signal turned into one and KeyboardInterrupt, removes the temporary
    file. A missing directory is a GeometryError naming it; any other
    file-system failure (name too long, disk full, file too large,
    read-only) is an :class:`OutputError`.
    """
    path = Path(path)
    target = write_target(path)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise GeometryError(f"path: directory {str(directory)!r} does not exist; create it first")
    chunks = (data,) if isinstance(data, (bytes, bytearray, memoryview)) else data
    temporary = None
    try:
        fd, temporary = tempfile.mkstemp(prefix=f".{target.name[:200]}.", suffix=".tmp", dir=directory)
        with os.fdopen(fd, "wb") as handle:
            for chunk in chunks:
                handle.write(chunk)
        os.chmod(temporary, _default_mode())
        os.replace(temporary, target)
        temporary = None
    except OSError as exc:
        raise OutputError(output_error(path, exc)) from None
    finally:
        if temporary is not None and os.path.exists(temporary):
            os.unlink(temporary)
    return path


__all__ = ["MAX_INPUT_BYTES", "MAX_MESH_BYTES", "OutputError", "file_kind", "read_bytes", "read_text",
           "output_error", "write_atomic", "write_failure", "write_target"]
