"""Live reload: watch a file and load it again when it changes. No GL, no window.

A :class:`FileWatcher` compares the file's state (modification time in
nanoseconds and size, from ``stat``) with the last state it handled. Polls
are rate-limited to one per ``interval`` seconds, so the state a save leaves
behind is picked up once however often the frame loop asks; each new state
is loaded exactly once. A load that fails (a half-written file, a validation
error, the file gone) is handed to ``on_error`` instead of raised, so the
caller keeps what it last loaded; that state is not retried until the file
changes again.

The viewer's ``load`` is ``Scene.load``, which reads through
:func:`geometry.files.read_text` (regular files only, size-capped): a FIFO,
device or huge file put at the watched path is reported to ``on_error``
without being read, so the frame loop never blocks on it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable

#: Seconds between checks of the watched file.
RELOAD_INTERVAL = 0.5


class FileWatcher:
    """Watches ``path`` (None: nothing) and loads it with ``load(path)`` when it changes.

    ``errors``: the exception types of a failed load, passed to
    ``on_error(exc)``; any other exception propagates. ``now``: the time
    (seconds, the clock of :meth:`poll`) the watch starts, the state on
    disk then counting as handled.
    """

    def __init__(self, path: str | os.PathLike | None, load: Callable[[Path], Any],
                 on_error: Callable[[Exception], None], errors: tuple[type[Exception], ...] = (OSError, ValueError),
                 interval: float = RELOAD_INTERVAL, now: float = 0.0):
        if not interval >= 0.0:
            raise ValueError(f"interval: expected seconds >= 0, got {interval!r}")
        self.load = load
        self.on_error = on_error
        self.errors = errors
        self.interval = interval
        self._last_poll = now
        self.watch(path)

    @property
    def path(self) -> Path | None:
        return self._path

    def watch(self, path: str | os.PathLike | None) -> None:
        """Watch ``path`` from now on, its current state counting as handled (e.g. after writing it)."""
        self._path = Path(path) if path is not None else None
        self._seen = self.state()

    def state(self) -> tuple[int, int] | None:
        """``(st_mtime_ns, st_size)`` of the file, None when there is no path or it cannot be read."""
        if self._path is None:
            return None
        try:
            stat = self._path.stat()
        except OSError:
            return None
        return (stat.st_mtime_ns, stat.st_size)

    def poll(self, now: float) -> Any | None:
        """:meth:`check` if ``interval`` seconds have passed since the last poll at ``now``, else None."""
        if now - self._last_poll < self.interval:
            return None
        self._last_poll = now
        return self.check()

    def check(self) -> Any | None:
        """What ``load`` returns if the file changed since the state last handled; None when it did not
        or the load failed (reported to ``on_error``)."""
        state = self.state()
        if self._path is None or state == self._seen:
            return None
        self._seen = state
        try:
            return self.load(self._path)
        except self.errors as exc:
            self.on_error(exc)
            return None
