"""Surface workload (2): bicubic Bezier patches on tensor grids, against peers and the bandwidth limit."""

from __future__ import annotations

import numpy as np

from .harness import BenchContext, Peer, Section, compare, sized, workload

def teapot_nets() -> np.ndarray:
    """The built-in Utah teapot's 32 bicubic control nets, ``(32, 4, 4, 3)``."""
    from curvepatch.geometry import teapot

    return np.stack([patch.control_net for patch in teapot().patches])

#: A clamped cubic knot vector on [0, 1]: one B-spline span is one Bezier patch.
_BEZIER_KNOTS = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0])


def _grid_parameters(n: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, n)


def _splipy_peer(nets: np.ndarray, n: int) -> Peer:
    """splipy ``Surface(u, v)``: separable tensor evaluation in compiled code (splipy-core).

    splipy numbers control points with the first parametric index fastest,
    so the net ``(4, 4, 3)`` indexed ``[i_u, j_v]`` is passed transposed.
    """
    u = _grid_parameters(n)

    def prepare():
        import splipy

        basis = splipy.BSplineBasis(order=4, knots=_BEZIER_KNOTS)
        surfaces = [splipy.Surface(basis, basis, net.transpose(1, 0, 2).reshape(-1, 3)) for net in nets]
        return lambda: [surface(u, u) for surface in surfaces]

    return Peer("splipy", prepare, tolerance=1e-12, points=nets.shape[0] * n * n, convert=np.asarray)


def _ndbspline_peer(nets: np.ndarray, n: int) -> Peer:
    """scipy ``NdBSpline`` at the grid's ``(u, v)`` pairs (it is not separable: one de Boor per point)."""
    u = _grid_parameters(n)
    uu, vv = np.meshgrid(u, u, indexing="ij")
    pairs = np.stack([uu.ravel(), vv.ravel()], axis=-1)

    def prepare():
        from scipy.interpolate import NdBSpline

        splines = [NdBSpline((_BEZIER_KNOTS, _BEZIER_KNOTS), net, 3) for net in nets]
        return lambda: [spline(pairs).reshape(n, n, 3) for spline in splines]

    return Peer("scipy NdBSpline", prepare, tolerance=1e-12, points=nets.shape[0] * n * n, convert=np.asarray)


def _geomdl_peer(nets: np.ndarray, n: int, subset: int, reference) -> Peer:
    """geomdl ``BSpline.Surface.evaluate_list`` (pure Python), on the first ``subset`` grid points of patch 0."""
    u = _grid_parameters(n)
    uu, vv = np.meshgrid(u, u, indexing="ij")
    pairs = np.stack([uu.ravel(), vv.ravel()], axis=-1)[:subset].tolist()

    def prepare():
        from geomdl import BSpline

        surface = BSpline.Surface()
        surface.degree_u = surface.degree_v = 3
        surface.ctrlpts_size_u = surface.ctrlpts_size_v = 4
        surface.ctrlpts = nets[0].reshape(-1, 3).tolist()  # v fastest, as geomdl expects
        surface.knotvector_u = surface.knotvector_v = _BEZIER_KNOTS.tolist()
        return lambda: surface.evaluate_list(pairs)

    return Peer(
        "geomdl",
        prepare,
        tolerance=1e-12,
        points=subset,
        convert=np.asarray,
        reference=lambda: reference().reshape(-1, 3)[:subset],
        note=f"first {subset} points",
    )


def _patch_rows(ctx: BenchContext, section: Section, case: str, nets: np.ndarray, n: int) -> None:
    """One row: our ``BezierPatch.grid(n, n)`` for every net, against each peer on the same nets."""
    from curvepatch.geometry.patch import BezierPatch

    patches = [BezierPatch(net) for net in nets]
    subset = sized(ctx, 512, 4096)
    peers = [
        _splipy_peer(nets, n),
        _ndbspline_peer(nets, n),
        _geomdl_peer(nets, n, subset, lambda: patches[0].grid(n, n)),
    ]
    size = f"{nets.shape[0]} x {n}x{n}" if nets.shape[0] > 1 else f"{n}x{n}"
    section.rows.append(
        compare(
            ctx,
            case,
            size,
            lambda: [patch.grid(n, n) for patch in patches],
            nets.shape[0] * n * n,
            peers,
            limit_points_per_s=ctx.grid_limit_points_per_s,
        )
    )


@workload("patch", 2, "Bicubic Bezier patches on a 256x256 grid")
def patch_grids(ctx: BenchContext) -> Section:
    n = sized(ctx, 64, 256)
    section = Section("patch", "Bicubic Bezier patches on a 256x256 grid")
    rng = np.random.default_rng(2)
    single = rng.uniform(-1.0, 1.0, (1, 4, 4, 3))
    _patch_rows(ctx, section, "one bicubic patch", single, n)
    # The same call with nothing interleaved: caches and the allocator stay warm between repetitions.
    from curvepatch.geometry.patch import BezierPatch

    alone = BezierPatch(single[0])
    section.rows.append(
        compare(ctx, "one bicubic patch, ours alone", f"{n}x{n}", lambda: alone.grid(n, n), n * n,
                limit_points_per_s=ctx.grid_limit_points_per_s)
    )
    _patch_rows(ctx, section, "Utah teapot, 32 patches", teapot_nets(), n)
    section.notes += [
        "Ours: BezierPatch.grid(n, n) per patch (two matrix products, separable); splipy: Surface(u, v) "
        "(separable, compiled); scipy NdBSpline at the n*n (u, v) pairs (not separable); geomdl: "
        "evaluate_list on a prefix of patch 0's pairs. Peers get the net as a clamped cubic B-spline "
        "(one span = the Bezier patch).",
        "Limit: the grid writes 24 B per point (3 float64); the ceiling is the measured copy bandwidth / 24 "
        "(a copy into a preallocated array). 'ours alone' repeats our call with no peer in between: the other "
        "rows interleave ours and the peers per repetition, so every implementation starts with caches and "
        "allocator state disturbed by the others, which costs a small grid most.",
    ]
    return section
