"""Measurements behind the analysis in docs/benchmarks.md: where our time goes, and what a fix would gain.

    python -m curvepatch.benchmarks.whatif

(``CURVEPATCH_DOCS_SMOKE=1``: the same blocks on 1e4 parameters, timed once.)

Each block times the code as it is against a variant written here (not in
the library) or its other methods on the same inputs, checks that they give the same result, and
prints a markdown table (median of repetitions, interleaved, as in the bench):

1. The Bernstein basis-times-points product on 1e6 parameters at once
   (an unblocked variant) against ``BezierCurve.evaluate(method="bernstein")``,
   in cache-sized blocks like the de Casteljau path, and de Casteljau.
2. ``CatmullRomSpline.evaluate`` with ``method="pyramid"`` (the
   Barry-Goldman pyramid), ``method="bezier"`` and the default
   ``method="horner"`` (per-span Taylor coefficients, the B-spline fast path
   ``geometry.knots.evaluate_taylor``), and scipy's ``CubicHermiteSpline`` on
   the same knots and tangents.
3. PNG encoding of a rendered demo-sized RGBA image at zlib levels 1, 3 and
   6 (what ``renderer.output.images.encode_png`` uses).
4. ``BezierPatch.grid(256, 256)`` repeated alone, and with a 50 MB array
   touched between repetitions (cold caches and allocator, as when peers
   run interleaved; only the grid call is timed), counting minor page faults.
"""

from __future__ import annotations

import io
import resource
import time

import numpy as np

from .harness import FULL_TIMING, SMOKE_TIMING, measure_interleaved, relative_error, smoke_run
from .report import format_seconds

#: Parameters per evaluation, Catmull-Rom control points, and the timing policy (a smoke run: fewer, once).
PARAMETERS, SPLINE_POINTS, TIMING = (10_000, 1_000, SMOKE_TIMING) if smoke_run() else (1_000_000, 10_000, FULL_TIMING)


def _power_of_ten(count: int) -> str:
    """``1e6`` for 1,000,000 (the sizes above are powers of ten)."""
    return f"1e{len(str(count)) - 1}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def bernstein_blocks() -> str:
    from curvepatch.geometry import BezierCurve
    from curvepatch.geometry.bernstein import bernstein

    t = np.linspace(0.0, 1.0, PARAMETERS)
    rng = np.random.default_rng(3)
    rows = []
    for degree in (3, 10):
        points = rng.uniform(-1.0, 1.0, (degree + 1, 3))
        curve = BezierCurve(points)
        whole, blocks, casteljau = measure_interleaved(
            [lambda: bernstein(degree, t) @ points, lambda: curve.evaluate(t, method="bernstein"),
             lambda: curve.evaluate(t)],
            TIMING,
        )
        error = relative_error(whole.result, blocks.result)
        rows.append([str(degree), format_seconds(whole.seconds), format_seconds(blocks.seconds),
                     format_seconds(casteljau.seconds), f"{error:.1e}"])
    return _table(
        ["degree", f"basis for {_power_of_ten(PARAMETERS)} t at once (before)", "evaluate(method='bernstein'), blocked", "de_casteljau",
         "max diff"],
        rows,
    )


def catmull_rom_horner() -> str:
    from scipy.interpolate import CubicHermiteSpline

    from curvepatch.geometry.catmull_rom import CatmullRomSpline

    from .curves import _centripetal_hermite_data

    rng = np.random.default_rng(4)
    points = np.cumsum(rng.normal(size=(SPLINE_POINTS, 3)), axis=0)
    spline = CatmullRomSpline(points, "centripetal")
    lo, hi = spline.domain
    t = np.linspace(lo, hi, PARAMETERS)
    knots, tangents = _centripetal_hermite_data(points)
    peer = CubicHermiteSpline(knots, points, tangents, axis=0)
    pyramid, bezier, horner, scipy_time = measure_interleaved(
        [lambda: spline.evaluate(t, method="pyramid"), lambda: spline.evaluate(t, method="bezier"),
         lambda: spline.evaluate(t), lambda: peer(t)],
        TIMING,
    )
    error = relative_error(pyramid.result, horner.result)
    return _table(
        [f"{_power_of_ten(SPLINE_POINTS)} points, {_power_of_ten(PARAMETERS)} t", "method='pyramid' (default before)", "method='bezier'", "method='horner' (default)",
         "scipy CubicHermiteSpline", "max diff pyramid/horner"],
        [["centripetal", format_seconds(pyramid.seconds), format_seconds(bezier.seconds),
          format_seconds(horner.seconds), format_seconds(scipy_time.seconds), f"{error:.1e}"]],
    )


def png_levels() -> str:
    from PIL import Image

    rng = np.random.default_rng(5)
    # A demo-sized frame: smooth gradients with some structure (a noise-free image compresses too well).
    y, x = np.mgrid[0:900, 0:1600]
    image = np.empty((900, 1600, 4), dtype=np.uint8)
    image[..., 0] = (x * 255 // 1599).astype(np.uint8)
    image[..., 1] = (y * 255 // 899).astype(np.uint8)
    image[..., 2] = ((np.sin(x / 37.0) * np.cos(y / 23.0) + 1) * 127).astype(np.uint8)
    image[..., 3] = 255
    image[::7, ::5, :3] = rng.integers(0, 255, image[::7, ::5, :3].shape, dtype=np.uint8)
    picture = Image.fromarray(image, "RGBA")

    def encode(level: int):
        def call():
            buffer = io.BytesIO()
            picture.save(buffer, format="PNG", optimize=False, compress_level=level)
            return len(buffer.getvalue())

        return call

    levels = (1, 3, 6)
    timings = measure_interleaved([encode(level) for level in levels], TIMING)
    return _table(
        ["zlib level", "encode 1600x900 RGBA", "bytes"],
        [[str(level), format_seconds(timing.seconds), str(timing.result)] for level, timing in zip(levels, timings)],
    )


def grid_cache_state(repeats: int = 3 if smoke_run() else 25) -> str:
    from curvepatch.geometry.patch import BezierPatch

    patch = BezierPatch(np.random.default_rng(2).uniform(-1.0, 1.0, (4, 4, 3)))
    rows = []
    for label, disturb in (("repeated alone", None), ("after touching 50 MB", lambda: np.ones(50_000_000 // 8).sum())):
        patch.grid(256, 256)
        seconds, faults = [], []
        for _ in range(repeats):
            if disturb is not None:
                disturb()
            before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            t0 = time.perf_counter()
            patch.grid(256, 256)
            seconds.append(time.perf_counter() - t0)
            faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
        rows.append([label, format_seconds(float(np.median(seconds))), f"{np.median(faults):.0f}"])
    return _table(["grid(256, 256)", "time per call (median)", "minor page faults per call"], rows)


def main() -> int:
    for title, block in (
        ("Bernstein evaluation, whole array (before) vs blocks (now)", bernstein_blocks),
        ("Catmull-Rom evaluation: pyramid (before) vs Bezier vs Horner (now) vs scipy", catmull_rom_horner),
        ("PNG encoding by zlib level", png_levels),
        ("Patch grid with warm and disturbed caches", grid_cache_state),
    ):
        print(f"### {title}\n\n{block()}\n", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
