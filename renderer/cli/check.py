"""``curvepatch check``: the CPU-versus-GPU consistency table (renderer/gpu/consistency.py).

Exit status 0 when every row passes, 1 when any fails, 2 for bad arguments
or no usable GL context. ``configure`` imports nothing heavy, so
``curvepatch --version`` stays fast.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


#: ``--teapot`` without a path: the built-in teapot (resolved in :func:`run`, so that ``configure`` stays light).
BUILT_IN_TEAPOT = object()


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--backend", default="auto", choices=("auto", "egl", "osmesa", "window"),
                        help="GL context backend (default: auto, or $CURVEPATCH_BACKEND)")
    parser.add_argument("--precision", default="float32", choices=("float32", "float64", "both"),
                        help="GPU working precision (default: float32)")
    parser.add_argument("--teapot", type=Path, nargs="?", const=BUILT_IN_TEAPOT, default=None, metavar="PATH",
                        help="also check the Utah teapot: the built-in one, or the patch file at PATH")
    parser.add_argument("--samples", type=int, default=64, help="parameters per model for the compute rows (default 64)")
    parser.add_argument("--models", nargs="+", default=None, metavar="WORD",
                        help="only models whose name contains one of these words (e.g. bezier teapot)")


def run(args: argparse.Namespace) -> int:
    from curvepatch.geometry import GeometryError, tea_set_path
    from curvepatch.geometry.files import file_kind

    from curvepatch.renderer.gpu.consistency import EPS32, NORMAL_ANGLE, bound_factor, format_table, run_checks
    from curvepatch.renderer.gpu.context import ContextError, create_context, gl_info

    if args.samples < 8:
        print("curvepatch check: --samples must be >= 8", file=sys.stderr)
        return 2
    if args.teapot is BUILT_IN_TEAPOT:
        args.teapot = tea_set_path("teapot")
    kind = file_kind(args.teapot) if args.teapot is not None else None
    if kind is not None:
        what = "no such file" if kind == "missing" else f"it is {kind}, not a regular file"
        print(f"curvepatch check: --teapot {args.teapot}: {what}", file=sys.stderr)
        return 2
    try:
        ctx = create_context(args.backend)
    except ContextError as exc:
        print(f"curvepatch check: {exc}", file=sys.stderr)
        return 2
    info = gl_info(ctx)
    print(f"{info.renderer} | {info.version} | backend {info.backend}")
    precisions = ("float32", "float64") if args.precision == "both" else (args.precision,)
    failed = 0
    for precision in precisions:
        try:
            rows = run_checks(ctx, precision, args.teapot, args.samples, models=set(args.models) if args.models else None)
        except GeometryError as exc:
            print(f"curvepatch check: {exc}", file=sys.stderr)
            return 2
        print(f"\nprecision {precision}: positions/derivatives within {bound_factor(precision) / EPS32:.3g} "
              f"eps32 * scale, normals within {NORMAL_ANGLE:g} rad"
              + ("; parametric curves are float32 only (GLSL has no double sin/cos)" if precision == "float64" else ""))
        if not rows:
            print("no model matches --models")
            return 2
        print(format_table(rows))
        failed += sum(not row.passed for row in rows)
    print(f"\n{failed} failing row(s)" if failed else "\nall rows pass")
    return 1 if failed else 0
