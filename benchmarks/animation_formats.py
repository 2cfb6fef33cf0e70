"""What each turntable format costs: file size and encode time for the same rendered frames.

Renders one turntable of a built-in example once, then encodes the frames
in every format of :data:`renderer.output.animation.ENCODERS` (and as
numbered PNGs) ``--repeats`` times each; prints a markdown table with the
file size, the fastest encode time (other processes only ever add to it), and how far the decoded frames are from
the rendered ones (mean absolute difference after a 2 px blur, in 1/255:
the measure the GIF test holds under 1). The numbers quoted in
docs/rendering.md come from it (``CURVEPATCH_DOCS_SMOKE=1``: 4 frames at 64 x 40, one encode).

    .venv/bin/python -m curvepatch.benchmarks.animation_formats [--example teapot --frames 48 --width 480 --height 320]
"""

from __future__ import annotations

import argparse
import io
import os
import time

import numpy as np


def _decode(data: bytes, suffix: str) -> list[np.ndarray]:
    """The RGB frames of an encoded animation (pillow for images; PyAV for MP4)."""
    if suffix == ".mp4":
        import av

        with av.open(io.BytesIO(data)) as container:
            return [frame.to_ndarray(format="rgb24") for frame in container.decode(video=0)]
    from PIL import Image

    frames = []
    with Image.open(io.BytesIO(data)) as image:
        for i in range(getattr(image, "n_frames", 1)):
            image.seek(i)
            frames.append(np.array(image.convert("RGB")))
    return frames


def _blurred_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Mean absolute difference of two RGB images after a 2 px Gaussian blur, in units of 1/255."""
    from PIL import Image, ImageFilter

    def blur(image):
        return np.asarray(Image.fromarray(np.ascontiguousarray(image[..., :3])).filter(ImageFilter.GaussianBlur(2)),
                          dtype=np.float64)

    return float(np.abs(blur(a) - blur(b)).mean())


def measure(frames: list[np.ndarray], fps: float, repeats: int) -> list[dict]:
    """One row per format: ``format``, ``bytes``, ``seconds`` (fastest encode: the least disturbed by other
    processes), ``frames`` (decoded), ``difference`` (mean blurred
    difference of the decoded frames, 1/255 units)."""
    from curvepatch.renderer.output.animation import ENCODERS
    from curvepatch.renderer.output.images import encode_png

    encoders = dict(ENCODERS)
    del encoders[".png"]  # the same APNG encoder as .apng
    encoders["DIR/"] = lambda images, _fps: [encode_png(image) for image in images]
    height, width = frames[0].shape[:2]
    rows = []
    for name, encode in encoders.items():
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            data = encode(frames, fps)
            times.append(time.perf_counter() - start)
        size = sum(map(len, data)) if isinstance(data, list) else len(data)
        decoded = [np.array(_decode(png, ".png")[0]) for png in data] if isinstance(data, list) \
            else _decode(data, name)
        difference = max(_blurred_difference(d[:height, :width], f) for d, f in zip(decoded, frames))
        rows.append({"format": name, "bytes": size, "seconds": min(times), "frames": len(decoded),
                     "difference": difference})
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--example", default="teapot")
    parser.add_argument("--frames", type=int, default=48)
    parser.add_argument("--width", type=int, default=480)
    parser.add_argument("--height", type=int, default=320)
    parser.add_argument("--fps", type=float, default=24.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    from curvepatch.benchmarks.harness import smoke_run

    if smoke_run():  # the docs test runs the same code on the smallest sizes
        args.frames, args.width, args.height, args.repeats = 4, 64, 40, 1

    from curvepatch.benchmarks.report import cpu_model
    from curvepatch.renderer.output.animation import render_turntable
    from curvepatch.renderer.scene.builtin import load_example

    frames = render_turntable(load_example(args.example), args.frames, args.width, args.height)
    rows = measure(list(frames), args.fps, args.repeats)
    print(f"{args.example} turntable, {args.frames} frames at {args.width} x {args.height}, {args.fps:g} fps; "
          f"{cpu_model()}, {os.cpu_count()} cores, {frames.info.renderer}; fastest of {args.repeats} encodes; "
          f"load average {os.getloadavg()[0]:.1f}")
    print()
    print("| format | file size | encode time | per frame | decoded frames | blurred difference (1/255, worst frame) |")
    print("|---|---:|---:|---:|---:|---:|")
    for row in rows:
        print(f"| {row['format']} | {row['bytes'] / 1024:.0f} KiB | {row['seconds']:.2f} s "
              f"| {row['seconds'] / args.frames * 1e3:.1f} ms | {row['frames']} | {row['difference']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
