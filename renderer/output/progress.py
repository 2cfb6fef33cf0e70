"""A terminal progress bar for long multi-step outputs (turntable frames)."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """A one-line terminal progress bar on stderr (plain lines when stderr is not a terminal).

    ``update(done)`` reports ``done`` of ``total`` steps with the elapsed time and an estimate of the
    time left; a non-terminal stream gets a line for the first step, every tenth of the total and the last.
    """

    def __init__(self, total: int, label: str = "frames", stream=None, width: int = 30):
        self.total = max(total, 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.start = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def update(self, done: int) -> None:
        fraction = done / self.total
        filled = int(round(self.width * fraction))
        elapsed = time.perf_counter() - self.start
        eta = elapsed / done * (self.total - done) if done else 0.0
        text = (f"[{'#' * filled}{'.' * (self.width - filled)}] {done}/{self.total} {self.label} "
                f"{elapsed:5.1f}s elapsed, {eta:5.1f}s left")
        if self.tty:
            self.stream.write("\r" + text + ("\n" if done >= self.total else ""))
        elif done >= self.total or done == 1 or done % max(1, self.total // 10) == 0:
            self.stream.write(text + "\n")
        self.stream.flush()


__all__ = ["ProgressBar"]
