"""Rendered images and turntable frames that display themselves in Jupyter while staying numpy data.

:class:`Image` is an ``ndarray`` subclass (``uint8 (H, W, 3|4)``, top row
first) with ``_repr_png_``, so a notebook cell ending in ``render(scene)``
shows the picture. Indexing, ``copy`` and ``astype`` keep the class (a crop
still displays; an array that is no longer ``uint8 (H, W, 3|4)`` shows as
text); ufuncs and reductions (arithmetic, comparisons, ``mean``) return
plain arrays and scalars: they are data, not pictures.
:class:`Frames` is a list of :class:`Image` with the render's
:class:`~renderer.output.offscreen.RenderInfo`; it displays as an animated
PNG (``_repr_html_``) and its first frame as its PNG.
"""

from __future__ import annotations

import base64
import io

import numpy as np

from curvepatch.renderer.output.images import encode_png, pil_image, save_png


def _is_picture(array: np.ndarray) -> bool:
    return array.dtype == np.uint8 and array.ndim == 3 and array.shape[2] in (3, 4) and 0 not in array.shape


class Image(np.ndarray):
    """A rendered image: ``uint8 (H, W, 3|4)``, top row first, that Jupyter displays inline.

    Build one with ``Image.of(array)`` (a view, no copy). :meth:`save`
    writes it as a PNG (the same bytes as :func:`renderer.save_png`).
    """

    @classmethod
    def of(cls, array) -> "Image":
        """``array`` viewed as an :class:`Image` (no copy)."""
        return np.asarray(array).view(cls)

    def __array_wrap__(self, array, context=None, return_scalar=False):
        # Results of ufuncs and reductions are plain arrays (or scalars): they are data, not pictures.
        if return_scalar:
            return array[()]
        return np.asarray(array)

    def _repr_png_(self) -> bytes | None:
        """PNG bytes for IPython's display (None, so it falls back to the text repr, when no longer a picture)."""
        array = np.asarray(self)
        return encode_png(array) if _is_picture(array) else None

    def save(self, path):
        """Write this image as a PNG at ``path`` (atomically); returns the path."""
        return save_png(np.asarray(self), path)


class Frames(list):
    """Turntable frames: a list of :class:`Image`, with ``info`` (the render's
    :class:`~renderer.output.offscreen.RenderInfo`) and ``fps`` (for display), that Jupyter shows as an
    animation."""

    def __init__(self, frames=(), info=None, fps: float = 24.0):
        super().__init__(Image.of(frame) for frame in frames)
        self.info = info
        self.fps = fps

    def _repr_html_(self) -> str | None:
        if not self:
            return None
        images = [pil_image(np.asarray(frame)) for frame in self]
        buffer = io.BytesIO()
        images[0].save(buffer, format="PNG", save_all=True, append_images=images[1:],
                       duration=int(round(1000.0 / self.fps)), loop=0)
        data = base64.b64encode(buffer.getvalue()).decode("ascii")
        return f'<img src="data:image/png;base64,{data}" alt="{len(self)} turntable frames"/>'

    def _repr_png_(self) -> bytes | None:
        return self[0]._repr_png_() if self else None


__all__ = ["Image", "Frames"]
