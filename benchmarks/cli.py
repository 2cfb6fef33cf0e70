"""``curvepatch bench [--quick] [--only NAME[,NAME...]] [--json out.json] [--markdown out.md]``.

Runs the registered workloads (see :mod:`benchmarks.harness`), prints one
markdown table per workload to stdout, and optionally writes the whole run
as JSON. Exit status 0 when every workload ran and every row's results
agreed, 1 otherwise. With ``CURVEPATCH_DOCS_SMOKE=1`` every run is a quick one
(:func:`benchmarks.harness.smoke_run`).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="small sizes and short timing (CI smoke run, < 1 min)")
    parser.add_argument(
        "--only",
        metavar="NAME",
        help="comma-separated workload names to run (default: all; an unknown name lists the valid ones)",
    )
    parser.add_argument("--json", metavar="PATH", help="also write the run (machine, limits, every row) as JSON")
    parser.add_argument(
        "--markdown", metavar="PATH", help="also write the printed tables to a markdown file (after every workload)"
    )
    parser.add_argument("--quiet", action="store_true", help="do not log progress to stderr")


def _gl_renderer() -> str | None:
    """``GL_RENDERER (GL_VERSION)`` of a headless EGL context, or ``None`` without one."""
    try:
        import moderngl

        ctx = moderngl.create_standalone_context(backend="egl", require=430)
    except Exception:  # no EGL/GL on this machine: the GPU workloads report it themselves
        return None
    try:
        return f"{ctx.info['GL_RENDERER']} (OpenGL {ctx.info['GL_VERSION']})"
    finally:
        ctx.release()


def _write_atomically(path: str, text: str) -> None:
    from curvepatch.geometry.files import write_atomic

    write_atomic(path, text.encode("utf-8"))


def run(args: argparse.Namespace) -> int:
    from . import workloads  # noqa: F401  (registers every workload)
    from .harness import FULL_TIMING, QUICK_TIMING, WORKLOADS, BenchContext, memory_bandwidth, smoke_run
    from .report import machine_description, machine_markdown, section_markdown

    selected = sorted(WORKLOADS.values(), key=lambda w: w.number)
    if args.only:
        wanted = [name.strip() for name in args.only.split(",") if name.strip()]
        unknown = [name for name in wanted if name not in WORKLOADS]
        if unknown or not wanted:
            valid = ", ".join(w.name for w in selected)
            print(f"--only: unknown workload {', '.join(unknown) or '(empty)'}; choose from: {valid}", file=sys.stderr)
            return 2
        selected = [w for w in selected if w.name in wanted]

    from curvepatch.renderer.output.images import check_output_path
    from curvepatch.renderer.scene.scene import SceneError

    try:  # before the first workload: a run is long, and its report must have somewhere to go
        for path in (args.json, args.markdown):
            if path:
                check_output_path(path)
    except SceneError as exc:
        print(f"curvepatch bench: error: {exc}", file=sys.stderr)
        return 2

    if smoke_run():
        args.quick = True
    from curvepatch.renderer.output.progress import ProgressBar

    # On a terminal one progress line counts the workloads; the tables (stdout) and log lines step past it.
    progress = ProgressBar(len(selected), "workloads")
    if args.quiet:
        progress.tty = False

    def log(message: str) -> None:
        if not args.quiet:
            progress.clear()
            print(message, file=sys.stderr, flush=True)

    timing = QUICK_TIMING if args.quick else FULL_TIMING
    ctx = BenchContext(quick=args.quick, timing=timing, log=log)
    started = time.perf_counter()
    log("measuring memory bandwidth")
    ctx.bandwidth_bytes_per_s = memory_bandwidth((64 if args.quick else 512) << 20, timing)
    machine = machine_description(_gl_renderer())

    mode = "quick" if args.quick else "full"
    chunks = [f"## curvepatch bench ({mode})", "", machine_markdown(machine, ctx.bandwidth_bytes_per_s), ""]
    print("\n".join(chunks), flush=True)
    sections = []
    failures = []

    def write_partial(section) -> None:
        if args.markdown:
            partial = section_markdown(section, current[0]) + "\n_(workload still running)_\n"
            _write_atomically(args.markdown, "\n".join(chunks + [partial]) + "\n")

    current = [0]
    ctx.progress = write_partial
    for done, entry in enumerate(selected):
        current[0] = entry.number
        log(f"workload {entry.number}: {entry.name}")
        progress.update(done, note=entry.name)
        t0 = time.perf_counter()
        try:
            section = entry.run(ctx)
        except Exception as exc:  # report and go on: one broken workload must not hide the others
            failures.append({"name": entry.name, "error": f"{type(exc).__name__}: {exc}"})
            text = f"### {entry.number}. {entry.title} (`{entry.name}`)\n\nFAILED: {type(exc).__name__}: {exc}\n"
            progress.clear()
            print(text, flush=True)
            chunks.append(text)
            if args.markdown:  # written after every workload, so a run cut short keeps its tables
                _write_atomically(args.markdown, "\n".join(chunks) + "\n")
            continue
        log(f"  done in {time.perf_counter() - t0:.1f} s")
        sections.append(section)
        text = section_markdown(section, entry.number)
        progress.clear()
        print(text, flush=True)
        chunks.append(text)
        if args.markdown:
            _write_atomically(args.markdown, "\n".join(chunks) + "\n")
    progress.update(len(selected))
    elapsed = time.perf_counter() - started
    load = ", ".join(f"{value:.2f}" for value in os.getloadavg())
    footer = f"_{mode} run: {len(sections)} workloads in {elapsed:.1f} s; load average at the end: {load}_"
    print(footer)
    chunks.append(footer)

    agreed = all(section.agreed for section in sections)
    if args.json:
        payload = {
            "mode": mode,
            "machine": machine,
            "bandwidth_bytes_per_s": ctx.bandwidth_bytes_per_s,
            "grid_limit_points_per_s": ctx.grid_limit_points_per_s,
            "elapsed_s": elapsed,
            "sections": [section.to_json() for section in sections],
            "failures": failures,
            "agreed": agreed,
        }
        _write_atomically(args.json, json.dumps(payload, indent=2) + "\n")
    if args.markdown:
        _write_atomically(args.markdown, "\n".join(chunks) + "\n")
    if failures:
        print(f"{len(failures)} workload(s) failed: {', '.join(f['name'] for f in failures)}", file=sys.stderr)
    if not agreed:
        print("some results disagreed with a peer (see the DISAGREE / FAILED cells)", file=sys.stderr)
    return 0 if agreed and not failures else 1
