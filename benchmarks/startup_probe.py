"""Phase timings of one ``curvepatch render`` in a fresh process (workload 9 runs this as a subprocess).

    python -m curvepatch.benchmarks.startup_probe OUT.json [--example NAME | --patches FILE] [--pipeline P]
                                       [--width W] [--height H] [--samples S]

Does what ``curvepatch render`` does, timing each phase with ``perf_counter``:
``import`` (numpy, moderngl and the renderer modules), ``scene`` (building the
scene), ``context`` (creating the GL context), ``compile`` (time spent inside
moderngl's ``Context.program`` / ``Context.compute_shader``, i.e. shader
compilation and linking, wherever it happens), ``render`` (the rest of the
render: GPU data, draw, read-back) and ``write`` (the PNG); then, outside the
phases, ``second_render``: the same render again in the same process. Writes them as
JSON to OUT.json. Only the standard library is imported before the clock starts.
"""

from __future__ import annotations

import time

_STARTED = time.perf_counter()

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--example", default=None)
    source.add_argument("--patches", default=None)
    parser.add_argument("--pipeline", default=None)
    parser.add_argument("--width", type=int, default=None)
    parser.add_argument("--height", type=int, default=None)
    parser.add_argument("--samples", type=int, default=None)
    parser.add_argument("--image", default=None, help="PNG to write (default: OUT with .png)")
    args = parser.parse_args(argv)
    phases: dict[str, float] = {}

    t0 = time.perf_counter()
    import moderngl
    import numpy  # noqa: F401

    from curvepatch.renderer.scene import builtin
    from curvepatch.renderer.output.images import save_png
    from curvepatch.renderer.output.offscreen import get_context, render_with_info

    phases["import"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    if args.patches:
        scene = builtin.patch_file_scene(args.patches)
    else:
        scene = builtin.load_example(args.example or builtin.DEMO)
    phases["scene"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    get_context(None)
    phases["context"] = time.perf_counter() - t0

    compile_seconds = [0.0]
    originals = (moderngl.Context.program, moderngl.Context.compute_shader)

    def timed(function):
        def wrapper(*a, **k):
            start = time.perf_counter()
            try:
                return function(*a, **k)
            finally:
                compile_seconds[0] += time.perf_counter() - start

        return wrapper

    moderngl.Context.program = timed(originals[0])
    moderngl.Context.compute_shader = timed(originals[1])
    t0 = time.perf_counter()
    try:
        image, info = render_with_info(scene, args.width, args.height, args.samples, args.pipeline, None)
    finally:
        moderngl.Context.program, moderngl.Context.compute_shader = originals
    elapsed = time.perf_counter() - t0
    phases["compile"] = compile_seconds[0]
    phases["render"] = elapsed - compile_seconds[0]

    # A second render in the same process: no compilation, warm caches. What the first render
    # took beyond this is one-time cost (Mesa compiles shader variants lazily at the first draw).
    t0 = time.perf_counter()
    render_with_info(scene, args.width, args.height, args.samples, args.pipeline, None)
    second_render = time.perf_counter() - t0

    t0 = time.perf_counter()
    image_path = args.image or (args.out[:-5] if args.out.endswith(".json") else args.out) + ".png"
    save_png(image, image_path)
    phases["write"] = time.perf_counter() - t0

    result = {
        "phases": phases,
        "since_probe_start": time.perf_counter() - _STARTED - second_render,
        "second_render": second_render,
        "info": {key: value for key, value in dataclasses.asdict(info).items()
                 if isinstance(value, (int, float, str, bool))},
        "image": image_path,
        "image_shape": list(image.shape),
    }
    with open(args.out, "w", encoding="utf-8") as handle:
        json.dump(result, handle)
    return 0


if __name__ == "__main__":
    sys.exit(main())
