"""CPU (float64) versus GPU evaluation of every model kind, as a table (``curvepatch check``).

Each row compares one quantity (position, derivative, normal) of one model
evaluated by one GPU method (``compute`` kernels or the captured
``tessellation`` evaluation stage) against the float64 CPU reference
evaluated from exactly what the GPU saw: the control data rounded to the
working precision (:func:`renderer.gpu.packing.unpack_pieces`) at the
parameters the GPU used (rounded local parameters; for tessellation the
captured ``gl_TessCoord``-derived parameters).

Bounds (docs/gpu.md gives the reasoning):

* float32 positions: ``|error| <= 8 eps32 * scale`` (the issue's 16, tightened) with ``scale`` the
  largest control point norm (times ``max w / min w`` for rational data:
  the homogeneous division can amplify by that ratio).
* float32 derivatives of order k: ``8 eps32 * n!/(n-k)! * scale / width^k``
  (the hodograph's control points are differences of control points times
  ``n``, and the piece mapping contributes ``1 / width`` per order).
* float64: the same scales with ``1e-12`` in place of ``8 eps32``.
* normals: angle ``<= 1e-4`` rad where the tangent plane is well
  conditioned (``|Su x Sv| >= 1e-3 (|Su|^2 + |Sv|^2)`` on the CPU); every
  normal, degenerate corners included, finite and of unit length.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

EPS32 = float(np.finfo(np.float32).eps)
#: Position/derivative bound in units of eps32 * scale (float32).
FLOAT32_FACTOR = 8.0
#: Relative bound in float64 mode.
FLOAT64_RELATIVE = 1e-12
#: Normal angle bound (radians) at well-conditioned points.
NORMAL_ANGLE = 1e-4
#: ``|Su x Sv| / (|Su|^2 + |Sv|^2)`` below which a point counts as near-degenerate for the angle check.
WELL_CONDITIONED = 1e-3
#: ``| |n| - 1 |`` allowed for every normal (float32 rounding of a normalized vector).
UNIT_SLACK = {"float32": 1e-5, "float64": 1e-12}

HEADER = ("model", "method", "quantity", "samples", "max |error|", "error/(eps32*scale)", "bound", "result")


@dataclass(frozen=True)
class CheckRow:
    """One line of the table; ``bound`` is in the same units as ``units``."""

    model: str
    method: str
    quantity: str
    samples: int
    max_error: float
    units: float
    bound: float
    passed: bool
    note: str = ""

    def cells(self) -> tuple[str, ...]:
        bound = f"{self.bound:.3g}" + (" rad" if self.quantity == "normal angle" else "")
        units = "-" if self.quantity.startswith("normal") else f"{self.units:.3g}"
        result = ("pass" if self.passed else "FAIL") + (f" ({self.note})" if self.note else "")
        return (self.model, self.method, self.quantity, str(self.samples), f"{self.max_error:.3g}", units, bound, result)


def format_table(rows: list[CheckRow]) -> str:
    cells = [HEADER] + [row.cells() for row in rows]
    widths = [max(len(line[k]) for line in cells) for k in range(len(HEADER))]
    lines = ["  ".join(text.ljust(width) for text, width in zip(line, widths)).rstrip() for line in cells]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)


# -- models -------------------------------------------------------------------------------------
def curve_models(rng: np.random.Generator) -> dict[str, list]:
    """Every curve kind that exists in geometry, as lists of curves of one dimension."""
    from curvepatch import geometry

    models: dict[str, list] = {}
    models["bezier deg 1-15"] = [geometry.BezierCurve(rng.uniform(-3.5, 3.5, (n + 1, 3))) for n in range(1, 16)]
    models["rational bezier deg 1-15"] = [
        geometry.BezierCurve(rng.uniform(-1, 1, (n + 1, 3)), rng.uniform(0.5, 2.0, n + 1)) for n in range(1, 16)
    ]
    models["circular arcs (rational)"] = list(geometry.circle((0.5, -0.25), 2.0)) + list(
        geometry.circular_arc((0.0, 0.0), 1.0, 0.0, 2.5)
    )
    points2 = rng.uniform(-2, 2, (9, 2))
    models["hermite spline"] = [geometry.HermiteSpline(points2, rng.uniform(-1, 1, (9, 2)))]
    models["catmull-rom"] = [
        geometry.CatmullRomSpline(points2, parameterization=p) for p in ("uniform", "centripetal", "chordal")
    ]
    models["b-spline / nurbs"] = [
        geometry.BSplineCurve(rng.uniform(-2, 2, (10, 3)), degree=3),
        geometry.BSplineCurve(rng.uniform(-2, 2, (8, 3)), degree=5, weights=rng.uniform(0.5, 2, 8)),
    ]
    models["nurbs circle"] = [geometry.nurbs_circle((0.0, 0.0, 0.0), 1.5)]
    models["kappa curve"] = [geometry.KappaCurve(np.array([[0, 0], [1, 2], [3, 2.5], [4, 0], [6, 1]], float))]
    return models


def parametric_models() -> dict[str, list]:
    from curvepatch import geometry

    presets = geometry.parametric_presets()
    return {f"parametric {name}": [curve] for name, curve in sorted(presets.items())[:3]}


def patch_models(rng: np.random.Generator, teapot: Path | None) -> dict[str, list]:
    from curvepatch import geometry
    from curvepatch.geometry.patch import BezierPatch

    models: dict[str, list] = {}
    models["bicubic patches"] = [BezierPatch(rng.uniform(-2, 2, (4, 4, 3))) for _ in range(6)]
    models["general patches (m, n) <= 7"] = [
        BezierPatch(rng.uniform(-2, 2, (m + 1, n + 1, 3))) for m, n in ((1, 1), (2, 5), (7, 7), (4, 2), (6, 3), (3, 7))
    ]
    models["rational patches"] = [
        BezierPatch(rng.uniform(-2, 2, (m + 1, n + 1, 3)), rng.uniform(0.5, 2, (m + 1, n + 1))) for m, n in ((3, 3), (2, 4), (5, 5))
    ]
    models["nurbs sphere"] = [geometry.nurbs_sphere((0.25, 0.0, -0.5), 2.0)]
    if teapot is not None:
        models["utah teapot"] = list(geometry.PatchSet.load(teapot).patches)
    return models


# -- scales and bounds --------------------------------------------------------------------------
def _segment_scale(packed, rows) -> np.ndarray:
    """Per-piece ``max |P_i| * (max w / min w)`` of the packed (rounded) data."""
    out = np.empty(packed.count)
    points = packed.control_points.astype(np.float64)
    for k in range(packed.count):
        first, d0, d1, rational = (int(x) for x in packed.table[k])
        count = rows(d0, d1)
        h = points[first : first + count]
        w = h[:, 3]
        euclid = h[:, :3] / w[:, None] if rational else h[:, :3]
        out[k] = np.linalg.norm(euclid, axis=1).max() * (w.max() / w.min() if rational else 1.0)
    return np.maximum(out, np.finfo(float).tiny)


def bound_factor(precision: str) -> float:
    """Bound on ``|error| / scale``: ``FLOAT32_FACTOR * eps32`` or ``FLOAT64_RELATIVE``."""
    return FLOAT32_FACTOR * EPS32 if precision == "float32" else FLOAT64_RELATIVE


def _row(model, method, quantity, error, scale, precision, note="") -> CheckRow:
    """Row for absolute errors ``error`` with per-sample ``scale`` (both flat)."""
    error = np.asarray(error, dtype=np.float64).reshape(-1)
    scale = np.asarray(scale, dtype=np.float64).reshape(-1)
    finite = np.all(np.isfinite(error))
    relative = error / scale
    units = float(np.max(relative, initial=0.0)) / EPS32
    bound = bound_factor(precision) / EPS32
    passed = bool(finite and units <= bound)
    return CheckRow(model, method, quantity, error.size, float(np.max(error, initial=0.0)), units, bound, passed, note)


def _normal_rows(model, method, gpu, cpu, su, sv, precision) -> list[CheckRow]:
    """Angle row (well-conditioned points) plus the unit/finite check over every point."""
    gpu = gpu.reshape(-1, 3)
    cpu = cpu.reshape(-1, 3)
    su = su.reshape(-1, 3)
    sv = sv.reshape(-1, 3)
    ratio = np.linalg.norm(np.cross(su, sv), axis=1) / np.maximum(
        np.einsum("ij,ij->i", su, su) + np.einsum("ij,ij->i", sv, sv), np.finfo(float).tiny
    )
    good = ratio >= WELL_CONDITIONED
    cosine = np.clip(np.einsum("ij,ij->i", gpu, cpu), -1.0, 1.0)
    sine = np.linalg.norm(np.cross(gpu, cpu), axis=1)
    angle = np.arctan2(sine, cosine)
    finite = np.all(np.isfinite(gpu))
    unit_error = np.abs(np.linalg.norm(gpu, axis=1) - 1.0) if finite else np.array([np.inf])
    worst = float(np.max(angle[good], initial=0.0))
    skipped = int(np.sum(~good))
    rows = [
        CheckRow(model, method, "normal angle", int(good.sum()), worst, float("nan"), NORMAL_ANGLE,
                 bool(finite and worst <= NORMAL_ANGLE), f"{skipped} near-degenerate excluded" if skipped else ""),
        CheckRow(model, method, "normal unit+finite", gpu.shape[0], float(np.max(unit_error, initial=0.0)), float("nan"),
                 UNIT_SLACK[precision], bool(finite and np.max(unit_error, initial=0.0) <= UNIT_SLACK[precision])),
    ]
    return rows


# -- checks ---------------------------------------------------------------------------------------
def check_curves(ev, name: str, curves: list, samples: int, tess_level: int) -> list[CheckRow]:
    from curvepatch.renderer.gpu.packing import unpack_pieces

    rows = []
    t = np.linspace(0.0, 1.0, samples)
    packed, piece, local, scale = ev.curve_samples(curves, t, normalized=True)
    references = unpack_pieces(packed)
    piece_scale = _segment_scale(packed, lambda d0, d1: d0 + 1)
    degrees = packed.table[:, 1].astype(np.float64)
    gpu = ev.evaluate_curves(curves, t, normalized=True)
    gpu_d = ev.curve_derivatives(curves, t, 1, normalized=True)
    flat_piece = piece.reshape(-1)
    flat_local = local.reshape(-1)
    cpu = np.empty((flat_piece.size, packed.dimension))
    cpu_d = np.empty_like(cpu)
    for k in np.unique(flat_piece):
        sel = flat_piece == k
        cpu[sel] = references[k].evaluate(flat_local[sel])
        cpu_d[sel] = references[k].derivative(flat_local[sel], 1)
    cpu_d *= scale.reshape(-1)[:, None]
    position_scale = piece_scale[flat_piece]
    derivative_scale = position_scale * np.maximum(degrees[flat_piece], 1.0) * scale.reshape(-1)
    rows.append(_row(name, "compute", "position", np.linalg.norm(gpu.reshape(-1, packed.dimension) - cpu, axis=1),
                     position_scale, ev.precision))
    rows.append(_row(name, "compute", "derivative", np.linalg.norm(gpu_d.reshape(-1, packed.dimension) - cpu_d, axis=1),
                     derivative_scale, ev.precision))
    capture = ev.tessellate_curves(curves, tess_level)
    params = capture.parameters[:, 0]
    cpu = np.empty_like(capture.positions)
    cpu_d = np.empty_like(capture.vectors)
    for k in np.unique(capture.primitive):
        sel = capture.primitive == k
        cpu[sel] = references[k].evaluate(params[sel])
        cpu_d[sel] = references[k].derivative(params[sel], 1)
    scale_t = piece_scale[capture.primitive]
    rows.append(_row(name, "tessellation", "position", np.linalg.norm(capture.positions - cpu, axis=1), scale_t, ev.precision))
    rows.append(_row(name, "tessellation", "derivative", np.linalg.norm(capture.vectors - cpu_d, axis=1),
                     scale_t * np.maximum(degrees[capture.primitive], 1.0), ev.precision))
    return rows


def check_parametric(ev, name: str, curves: list, samples: int) -> list[CheckRow]:
    """Expression curves: GPU float32 transcendental functions, so a scale from the values themselves.

    Scale per sample: ``max(|C(t)|, |t| |C'(t)|, 1)``: rounding ``t`` and the
    argument reduction inside sin/cos act like a relative error on ``t``.
    """
    rows = []
    for curve in curves:
        t = np.linspace(0.0, 1.0, samples)
        lo, hi = curve.domain
        # The GPU reads float32 parameters; the CPU refuses the rounded end beyond the domain
        # (an excursion of eps32 |t|, inside the |t| |C'| term of the scale).
        params = np.clip((lo + (hi - lo) * t).astype(np.float32).astype(np.float64), lo, hi)
        gpu = ev.evaluate_curves([curve], t, normalized=True)[0]
        gpu_d = ev.curve_derivatives([curve], t, 1, normalized=True)[0]
        cpu = curve.evaluate(params)
        cpu_d = curve.derivative(params, 1)
        cpu_dd = curve.derivative(params, 2)
        scale = np.maximum.reduce([np.linalg.norm(cpu, axis=1), np.abs(params) * np.linalg.norm(cpu_d, axis=1), np.ones(t.size)])
        scale_d = np.maximum.reduce([np.linalg.norm(cpu_d, axis=1), np.abs(params) * np.linalg.norm(cpu_dd, axis=1), np.ones(t.size)])
        rows.append(_row(name, "compute", "position", np.linalg.norm(gpu - cpu, axis=1), scale, ev.precision))
        rows.append(_row(name, "compute", "derivative", np.linalg.norm(gpu_d - cpu_d, axis=1), scale_d, ev.precision))
    return rows


def check_patches(ev, name: str, patches: list, samples: int, tess_level: int) -> list[CheckRow]:
    from curvepatch.renderer.gpu.packing import unpack_patches

    rng = np.random.default_rng(7)
    u = np.concatenate([[0.0, 1.0, 0.0, 1.0, 0.5, 0.0], rng.uniform(0, 1, samples - 6)])
    v = np.concatenate([[0.0, 0.0, 1.0, 1.0, 0.0, 0.5], rng.uniform(0, 1, samples - 6)])
    packed, piece, local, scale = ev.patch_samples(patches, u, v)
    references = unpack_patches(packed)
    piece_scale = _segment_scale(packed, lambda m, n: (m + 1) * (n + 1))
    degree_u = packed.table[:, 1].astype(np.float64)
    degree_v = packed.table[:, 2].astype(np.float64)
    gpu = ev.evaluate_patches(patches, u, v)
    gpu_du, gpu_dv = ev.patch_derivatives(patches, u, v)
    gpu_n = ev.patch_normals(patches, u, v)
    flat_piece = piece.reshape(-1)
    flat_local = local.reshape(-1, 2)
    d = packed.dimension
    cpu, cpu_du, cpu_dv, cpu_n = (np.empty((flat_piece.size, d)) for _ in range(4))
    for k in np.unique(flat_piece):
        sel = flat_piece == k
        uu, vv = flat_local[sel, 0], flat_local[sel, 1]
        cpu[sel] = references[k].evaluate(uu, vv)
        cpu_du[sel] = references[k].derivative(uu, vv, 1, 0)
        cpu_dv[sel] = references[k].derivative(uu, vv, 0, 1)
        cpu_n[sel] = references[k].normal(uu, vv)
    su = scale.reshape(-1, 2)
    cpu_du *= su[:, :1]
    cpu_dv *= su[:, 1:]
    position_scale = piece_scale[flat_piece]
    rows = [
        _row(name, "compute", "position", np.linalg.norm(gpu.reshape(-1, d) - cpu, axis=1), position_scale, ev.precision),
        _row(name, "compute", "derivative du", np.linalg.norm(gpu_du.reshape(-1, d) - cpu_du, axis=1),
             position_scale * np.maximum(degree_u[flat_piece], 1.0) * su[:, 0], ev.precision),
        _row(name, "compute", "derivative dv", np.linalg.norm(gpu_dv.reshape(-1, d) - cpu_dv, axis=1),
             position_scale * np.maximum(degree_v[flat_piece], 1.0) * su[:, 1], ev.precision),
    ]
    rows += _normal_rows(name, "compute", gpu_n, cpu_n, cpu_du, cpu_dv, ev.precision)
    capture = ev.tessellate_patches(patches, tess_level)
    cpu = np.empty_like(capture.positions)
    cpu_n = np.empty_like(capture.vectors)
    cpu_du = np.empty_like(capture.vectors)
    cpu_dv = np.empty_like(capture.vectors)
    for k in np.unique(capture.primitive):
        sel = capture.primitive == k
        uu, vv = capture.parameters[sel, 0], capture.parameters[sel, 1]
        cpu[sel] = references[k].evaluate(uu, vv)
        cpu_n[sel] = references[k].normal(uu, vv)
        cpu_du[sel] = references[k].derivative(uu, vv, 1, 0)
        cpu_dv[sel] = references[k].derivative(uu, vv, 0, 1)
    rows.append(_row(name, f"tessellation x{capture.level}", "position",
                     np.linalg.norm(capture.positions - cpu, axis=1), piece_scale[capture.primitive], ev.precision))
    rows += _normal_rows(name, f"tessellation x{capture.level}", capture.vectors, cpu_n, cpu_du,
                         cpu_dv, ev.precision)
    return rows


def run_checks(ctx, precision: str = "float32", teapot: Path | None = None, samples: int = 64,
               tess_level: int = 8, models: set[str] | None = None, seed: int = 20240601) -> list[CheckRow]:
    """Every check for ``precision`` on ``ctx``; ``models`` restricts to names containing any given word."""
    from curvepatch.renderer.gpu.evaluator import GpuEvaluator

    ev = GpuEvaluator(ctx, precision)
    rng = np.random.default_rng(seed)

    def wanted(name: str) -> bool:
        return models is None or any(word in name for word in models)

    rows: list[CheckRow] = []
    for name, curves in curve_models(rng).items():
        if wanted(name):
            rows += check_curves(ev, name, curves, samples, tess_level)
    if precision == "float32":
        for name, curves in parametric_models().items():
            if wanted(name):
                rows += check_parametric(ev, name, curves, samples)
    for name, patches in patch_models(rng, teapot).items():
        if wanted(name):
            rows += check_patches(ev, name, patches, samples, tess_level)
    return rows
