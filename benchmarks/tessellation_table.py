"""Surface tessellation figures for docs/surfaces.md: mesh sizes, measured chordal error, bound tightness, grid speed.

Run: ``.venv/bin/python -m curvepatch.benchmarks.tessellation_table`` (the teapot is the built-in one).
Prints markdown tables:

* adaptive tessellation per model and tolerance: segment counts after the
  crack-free unification, vertices and triangles, the measured chordal
  error (max over 28 barycentric samples of every triangle of
  ``|S(uv) - flat triangle|``, the quantity the bound controls) as a fraction
  of the tolerance, and the wall time of ``tessellate`` (fastest of 3);
* the second-derivative bounds against the sampled maxima (201 x 201 grid of
  exact derivatives) for one teapot patch and one NURBS-sphere patch;
* ``BezierPatch.grid(256, 256)`` on a bicubic patch (fastest of 20), with
  splipy's ``Surface(u, v)`` on the same net when splipy is installed.
"""

from __future__ import annotations

import time

import numpy as np

from curvepatch.geometry import BezierPatch, PatchSet, demo_model, nurbs_sphere, teapot
from curvepatch.geometry.tessellate import second_derivative_bounds

TOLERANCES = (1e-2, 1e-3)


def fastest(call, repeats: int) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = call()
        best = min(best, time.perf_counter() - start)
    return best, result


def chordal_error(patches, counts, mesh, samples: int = 6) -> float:
    """Max distance between each patch and its triangles at matching parameters (block layout of PatchSet)."""
    offsets = np.concatenate([[0], np.cumsum((counts[:, 0] + 1) * (counts[:, 1] + 1))[:-1]])
    worst = 0.0
    for k, patch in enumerate(patches):
        size = (counts[k, 0] + 1) * (counts[k, 1] + 1)
        inside = np.all((mesh.triangles >= offsets[k]) & (mesh.triangles < offsets[k] + size), axis=1)
        triangles = mesh.triangles[inside]
        corner_uv, corner_xyz = mesh.uvs[triangles], mesh.positions[triangles]
        for a in range(samples + 1):
            for b in range(samples + 1 - a):
                weights = np.array([a, b, samples - a - b]) / samples
                uv = np.einsum("k,tkc->tc", weights, corner_uv)
                flat = np.einsum("k,tkc->tc", weights, corner_xyz)
                error = np.linalg.norm(patch.evaluate(uv[:, 0], uv[:, 1]) - flat, axis=1).max()
                worst = max(worst, float(error))
    return worst


def models() -> dict[str, PatchSet]:
    """Each model as a PatchSet of Bezier patches (local uvs, which the error check needs)."""
    result = {}
    result["teapot (32 bicubic)"] = teapot()
    result["wave (16 bicubic)"] = demo_model("wave")
    result["sphere (8 rational)"] = demo_model("sphere").to_patchset()
    result["torus (16 rational)"] = demo_model("torus").to_patchset()
    result["vase (16 rational)"] = demo_model("vase").to_patchset()
    return result


def tessellation_rows() -> list[str]:
    rows = [
        "| model | tolerance | segments per patch (min..max of nu x nv) | vertices | triangles | measured error / tolerance | time |",
        "| --- | ---: | --- | ---: | ---: | ---: | ---: |",
    ]
    for name, patchset in models().items():
        for tolerance in TOLERANCES:
            counts = patchset.segment_counts(tolerance=tolerance)
            seconds, mesh = fastest(lambda: patchset.tessellate(tolerance=tolerance), 3)
            error = chordal_error(patchset, counts, mesh)
            cells = counts[:, 0] * counts[:, 1]
            low, high = counts[np.argmin(cells)], counts[np.argmax(cells)]
            rows.append(
                f"| {name} | {tolerance:g} | {low[0]}x{low[1]} .. {high[0]}x{high[1]} | {mesh.vertex_count:,} | "
                f"{mesh.triangle_count:,} | {error / tolerance:.2f} | {seconds * 1e3:.0f} ms |"
            )
    return rows


def bound_rows() -> list[str]:
    rows = ["| patch | bound M_uu / sampled | M_uv | M_vv |", "| --- | ---: | ---: | ---: |"]
    cases = {"sphere patch (rational, 3 levels)": nurbs_sphere().to_bezier()[0]}
    cases = {"teapot body patch 8 (1 level)": teapot()[8], **cases}
    u, v = np.meshgrid(np.linspace(0, 1, 201), np.linspace(0, 1, 201), indexing="ij")
    for name, patch in cases.items():
        bounds = second_derivative_bounds(patch.homogeneous(), patch.is_rational)
        sampled = [np.linalg.norm(patch.derivative(u, v, a, b), axis=-1).max() for a, b in ((2, 0), (1, 1), (0, 2))]
        rows.append(f"| {name} | " + " | ".join(f"{x:.3g} / {y:.3g}" for x, y in zip(bounds, sampled)) + " |")
    return rows


def grid_rows() -> list[str]:
    net = np.random.default_rng(0).uniform(-1.0, 1.0, (4, 4, 3))
    patch = BezierPatch(net)
    points = 256 * 256
    seconds, ours = fastest(lambda: patch.grid(256, 256), 20)
    rows = ["| evaluator | 256 x 256 bicubic grid | points/s |", "| --- | ---: | ---: |"]
    rows.append(f"| BezierPatch.grid | {seconds * 1e3:.3f} ms | {points / seconds:.3g} |")
    try:
        import splipy
    except ImportError:
        rows.append("| splipy | not installed | |")
        return rows
    knots = [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]
    basis = splipy.BSplineBasis(order=4, knots=knots)
    surface = splipy.Surface(basis, basis, net.transpose(1, 0, 2).reshape(-1, 3))
    t = np.linspace(0.0, 1.0, 256)
    seconds, theirs = fastest(lambda: surface(t, t), 20)
    assert np.abs(np.asarray(theirs) - ours).max() < 1e-12
    rows.append(f"| splipy Surface(u, v) | {seconds * 1e3:.3f} ms | {points / seconds:.3g} |")
    return rows


def main() -> None:
    for title, rows in (
        ("Adaptive tessellation", tessellation_rows()),
        ("Second-derivative bounds against sampled maxima", bound_rows()),
        ("Tensor-grid evaluation", grid_rows()),
    ):
        print(f"### {title}\n")
        print("\n".join(rows))
        print()


if __name__ == "__main__":
    main()
