"""GPU buffer objects rewritten in place: a buffer is replaced only when its contents outgrow it."""

from __future__ import annotations

import moderngl

#: Smallest buffer made (bytes): GL rejects empty buffers, and std430 blocks read in 16-byte units.
MIN_BUFFER_BYTES = 16


def reserve_buffer(ctx: moderngl.Context, buffer: moderngl.Buffer | None, size: int) -> moderngl.Buffer:
    """``buffer`` if it holds at least ``size`` bytes, else a new one of that size (``buffer`` released).

    Callers that must rebind on replacement compare the result with ``buffer`` (``is not``).
    """
    size = max(int(size), MIN_BUFFER_BYTES)
    if buffer is not None and buffer.size >= size:
        return buffer
    if buffer is not None:
        buffer.release()
    return ctx.buffer(reserve=size)


def write_buffer(ctx: moderngl.Context, buffer: moderngl.Buffer | None, data: bytes) -> moderngl.Buffer:
    """Write ``data`` at the start of ``buffer``, replacing it (:func:`reserve_buffer`) when too small."""
    buffer = reserve_buffer(ctx, buffer, len(data))
    buffer.write(data)
    return buffer
