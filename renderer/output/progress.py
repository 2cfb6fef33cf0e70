"""A one-line terminal progress bar for long outputs: the tiles of a big render, turntable frames,
``view --frames``, benchmark workloads.

Hand-written rather than a library's: it needs one redrawn line, silence off a terminal and a
way to step aside for other output, a few lines here; tqdm (the usual choice) writes to
pipes by default and would be a dependency of every install for this one line.
"""

from __future__ import annotations

import sys
import time

#: Erase from the cursor to the end of the line (ANSI, understood by every terminal emulator).
CLEAR_LINE = "\x1b[K"


class ProgressBar:
    """``[#####.....] 3/10 frames  1.2s elapsed,  2.8s left`` redrawn in place on ``stream`` (default stderr)
    while it is a terminal; nothing at all when it is not (a pipe, a file, CI logs).

    ``total``: the number of steps (may be given later, to :meth:`update`); ``label``: what a step is.
    Redraws at most every ``interval`` seconds, always for the last step, which ends the line.
    :attr:`tty` says whether it draws (set it to False to silence a bar, e.g. for ``--quiet``).
    """

    def __init__(self, total: int | None = None, label: str = "frames", stream=None, width: int = 30,
                 interval: float = 0.1):
        self.total = total
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.interval = interval
        self.start = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._drawn = 0.0  # time of the last redraw
        self._open = False  # a line is on screen without its newline

    def update(self, done: int, total: int | None = None, note: str = "") -> None:
        """Report ``done`` of ``total`` (default: the bar's) steps; ``note`` follows the counts."""
        if total is not None:
            self.total = total
        if not self.tty:
            return
        total = max(int(self.total or done or 1), 1)
        now = time.perf_counter()
        last = done >= total
        if not last and self._open and now - self._drawn < self.interval:
            return
        self._drawn = now
        filled = int(round(self.width * min(done / total, 1.0)))
        elapsed = now - self.start
        eta = elapsed / done * (total - done) if done else 0.0
        text = (f"[{'#' * filled}{'.' * (self.width - filled)}] {done}/{total} {self.label} "
                f"{elapsed:5.1f}s elapsed, {eta:5.1f}s left" + (f"  {note}" if note else ""))
        self.stream.write("\r" + text + CLEAR_LINE + ("\n" if last else ""))
        self.stream.flush()
        self._open = not last

    def clear(self) -> None:
        """Erase an unfinished line (before other output goes to the terminal); the next update redraws it."""
        if self._open:
            self.stream.write("\r" + CLEAR_LINE)
            self.stream.flush()
            self._open = False

    def close(self) -> None:
        """End an unfinished line with a newline (a run stopped before its last step)."""
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False


__all__ = ["ProgressBar"]
