"""``curvepatch render``: render a scene, a built-in example or a patch file to PNG (or a turntable).

With no scene it renders the built-in demo (a gallery of every curve kind
and the procedural surfaces). User errors (a bad scene, an unknown example,
an impossible size, an output directory that is missing or not writable)
print one line and exit with status 2 before any rendering starts.

Only :mod:`argparse` is imported at module level, so building the command
line parser (``curvepatch --version``) never loads numpy or GL.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from curvepatch.renderer.cli.arguments import whole_number
from curvepatch.renderer.scene.builtin import DEMO, example_path, load_example, patch_file_scene

def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scene", nargs="?", help="scene JSON file (default: the built-in demo)")
    parser.add_argument("-o", "--output", help="output .png (turntables: .gif, .webp, .mp4, .apng, .png or DIR/, "
                                               "which is created); default: <scene name>.png in the current "
                                               "directory")
    parser.add_argument("--width", type=whole_number, help="image width in pixels (default: the scene's, 1280)")
    parser.add_argument("--height", type=whole_number, help="image height in pixels (default: the scene's, 800)")
    parser.add_argument("--samples", type=whole_number, help="MSAA samples: 1, 2, 4 or 8 (default 4)")
    parser.add_argument("--pipeline", choices=("tessellation", "compute", "cpu"),
                        help="how geometry reaches the GPU (default: tessellation)")
    parser.add_argument("--tessellation", choices=("adaptive", "uniform"),
                        help="adaptive: levels from the pixel tolerance (default); uniform: --level segments "
                             "per curve piece and patch edge")
    parser.add_argument("--level", type=whole_number, metavar="N",
                        help="uniform tessellation: segments per curve piece and patch edge (1 to 256; "
                             "default: the scene's settings.uniform_level, 16)")
    parser.add_argument("--backend", choices=("auto", "egl", "osmesa", "window"),
                        help="GL context (default: auto, or $CURVEPATCH_BACKEND)")
    parser.add_argument("--example", metavar="NAME", help="render a built-in example (see `curvepatch examples`)")
    parser.add_argument("--patches", metavar="FILE", help="render a patch file (teapot text format)")
    parser.add_argument("--transparent", action="store_true", help="transparent background")
    parser.add_argument("--turntable", type=whole_number, metavar="N",
                        help="render N frames orbiting the scene (slerp between key poses), fitted so that "
                             "no frame clips")
    parser.add_argument("--fps", type=float, default=24.0,
                        help="turntable frame rate for .gif/.webp/.mp4/.apng (default 24)")


def _fail(message: str) -> int:
    print(f"curvepatch render: error: {message}", file=sys.stderr)
    return 2


def check_input_file(path: str, option: str) -> None:
    """Refuse an input file argument that is missing or not a regular file (a directory, FIFO, device),
    naming ``option`` and what the path is (SceneError)."""
    from curvepatch.geometry.files import file_kind
    from curvepatch.renderer.scene.scene import SceneError

    kind = file_kind(path)
    if kind == "missing":
        raise SceneError(f"{option}: no such file {path!r}")
    if kind is not None:
        raise SceneError(f"{option}: {path!r} is {kind}, not a regular file")


def _describe(scene) -> str:
    from curvepatch.renderer.scene.fields import plural

    curves = sum(1 for o in scene.objects if o.is_curve)
    surfaces = len(scene.objects) - curves
    parts = [plural(n, noun) for n, noun in ((curves, "curve object"), (surfaces, "surface")) if n]
    return ", ".join(parts) or "no objects"


def apply_tessellation(scene, mode: str | None, level: int | None) -> None:
    """``--tessellation MODE`` and ``--level N`` over the scene's settings (``--level`` needs uniform mode)."""
    import dataclasses

    from curvepatch.renderer.scene.scene import SceneError, uniform_level

    settings = scene.settings
    mode = mode or settings.tessellation
    if level is not None and mode != "uniform":
        raise SceneError("--level: sets the uniform tessellation level; add --tessellation uniform")
    scene.settings = dataclasses.replace(settings, tessellation=mode, uniform_level=settings.uniform_level
                                         if level is None else uniform_level(level, "--level"))


def run(args: argparse.Namespace) -> int:
    from curvepatch.renderer.scene.scene import SceneError, image_side, sample_count, uniform_level
    from curvepatch.renderer.scene.styles import Background

    sources = [name for name, value in (("SCENE", args.scene), ("--example", args.example),
                                        ("--patches", args.patches)) if value]
    if len(sources) > 1:
        return _fail(f"give only one of SCENE, --example and --patches (got {' and '.join(sources)})")
    try:
        for name in ("width", "height"):
            value = getattr(args, name)
            if value is not None:
                image_side(value, f"--{name}")
        if args.samples is not None:
            sample_count(args.samples, "--samples")
        if args.level is not None:
            uniform_level(args.level, "--level")
        if args.turntable is not None and not 1 <= args.turntable <= 10000:
            raise SceneError(f"--turntable: expected 1 to 10000 frames, got {args.turntable}")
        if not (args.fps > 0 and args.fps <= 100):
            raise SceneError(f"--fps: expected a frame rate in (0, 100], got {args.fps}")
        if args.scene:
            name = Path(args.scene).stem
        elif args.example:
            example_path(args.example)
            name = args.example
        elif args.patches:
            name = Path(args.patches).stem
        else:
            name = DEMO
        output = args.output or (f"{name}-turntable.gif" if args.turntable else f"{name}.png")
        from curvepatch.renderer.output.animation import is_directory_output
        from curvepatch.renderer.output.images import check_output_name, check_output_path

        check_output_name(output)
        if not args.turntable:
            if is_directory_output(output):
                raise SceneError(f"-o {output}: a directory output is only for --turntable; give a .png file "
                                 "name")
            check_output_path(output)
            if Path(output).suffix.lower() != ".png":
                raise SceneError(f"-o {output}: the output is a PNG; give a file name ending in .png")

        from curvepatch.renderer.scene.scene import Scene

        if args.scene:
            scene = Scene.load(args.scene)
        elif args.patches:
            check_input_file(args.patches, "--patches")
            scene = patch_file_scene(args.patches)
        else:
            scene = load_example(args.example or DEMO)
        if args.transparent:
            scene.background = Background(type="transparent")
        apply_tessellation(scene, args.tessellation, args.level)
        if args.turntable:
            from curvepatch.renderer.output.animation import check_animation_output

            check_animation_output(output, scene.background.transparent)
    except (SceneError, ValueError) as exc:
        return _fail(str(exc))

    from curvepatch.renderer.gpu.context import ContextError
    from curvepatch.renderer.output.animation import render_turntable, save_animation
    from curvepatch.renderer.output.offscreen import render_png
    from curvepatch.renderer.output.progress import ProgressBar

    backend = args.backend
    try:
        if args.turntable:
            from curvepatch.renderer.output.animation import left_out_of_turntable

            left_out = left_out_of_turntable(scene)
            if left_out:
                print(f"note: {left_out.describe()}", file=sys.stderr)
            progress = ProgressBar(args.turntable)
            frames = render_turntable(scene, args.turntable, args.width, args.height, args.samples,
                                      args.pipeline, backend, progress=progress)
            info = frames.info
            written = save_animation(frames, output, args.fps)
            where = written[0] if len(written) == 1 else f"{written[0].parent}/ ({len(written)} frames)"
        else:
            info = render_png(scene, output, args.width, args.height, args.samples, args.pipeline, backend,
                              progress=ProgressBar(label="tiles"))
            where, info_seconds = output, info.seconds
    except ContextError as exc:
        return _fail(str(exc).splitlines()[0] + " (run `curvepatch check` for details)")
    except (SceneError, ValueError) as exc:
        return _fail(str(exc))
    samples = f"{info.samples}x MSAA" if info.samples > 1 else "no MSAA"
    if info.samples != info.samples_requested:
        samples += f" ({info.samples_requested} requested; the driver's maximum is {info.samples})"
    what = f"{name} ({_describe(scene)})"
    frames_text = f"{args.turntable} frames, " if args.turntable else ""
    seconds = info.seconds if args.turntable else info_seconds
    tiles = f", {info.tiles} tiles" if info.tiles > 1 else ""
    print(f"rendered {what}: {frames_text}{info.width}x{info.height}, {samples}{tiles}, {info.pipeline} pipeline "
          f"on {info.renderer}, {scene.settings.describe_tessellation()}: {info.stats.summary()}, {seconds:.2f} s "
          f"-> {where}")
    return 0
