"""``curvepatch view``: the realtime viewer window (see ``docs/viewer.md``).

``curvepatch view [SCENE | --example NAME | --patches FILE]`` opens the
scene (default: the built-in demo) in a window; ``--frames N`` draws N
frames and exits (scripted use: with ``--screenshot PATH`` the last frame
is saved as a PNG, the same pixels ``curvepatch render`` makes with that
camera). User errors (a scene that does not load, a bad size, an output
directory that is missing, no display) print one line and exit with status 2.

Only :mod:`argparse` is imported at module level, so building the command
line parser never loads numpy, glfw or GL.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from curvepatch.renderer.cli.arguments import whole_number

NO_DISPLAY = ("no display to open a window on ({reason}); render images without a window with "
              "`curvepatch render`, or run the viewer under a virtual display: `xvfb-run -a curvepatch view ...`")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scene", nargs="?", help="scene JSON file, reloaded when it changes "
                                                 "(default: the built-in demo)")
    parser.add_argument("--example", metavar="NAME", help="view a built-in example (see `curvepatch examples`)")
    parser.add_argument("--patches", metavar="FILE", help="view a patch file (teapot text format)")
    parser.add_argument("--width", type=whole_number, help="window width (default: the scene's, 1280)")
    parser.add_argument("--height", type=whole_number, help="window height (default: the scene's, 800)")
    parser.add_argument("--pipeline", choices=("tessellation", "compute", "cpu"),
                        help="how geometry reaches the GPU (default: the scene's; P cycles)")
    parser.add_argument("--frames", type=whole_number, metavar="N",
                        help="draw N frames, print their timing and exit (scripted use, benchmarks)")
    parser.add_argument("--screenshot", metavar="PATH",
                        help="PNG written by S, and after the last of --frames N")
    parser.add_argument("--turntable", action="store_true", help="start with the turntable playing (Space)")
    parser.add_argument("--full-quality", action="store_true",
                        help="draw every frame at the scene's samples and tolerance, also while the view moves "
                             "(default: 1 sample and 4x the tolerance while moving, full quality when it stops)")


def _fail(message: str) -> int:
    print(f"curvepatch view: error: {message}", file=sys.stderr)
    return 2


def _window_failure(error) -> str:
    """The window backend's line of a :class:`~renderer.gpu.context.ContextError` (``window: <reason>``)."""
    lines = [line.strip() for line in str(error).splitlines()]
    return next((line for line in lines if line.startswith("window:")), lines[0] if lines else "unknown error")


def _load(args):
    """The scene, its file (watched and saved to) or None, and its display name."""
    from curvepatch.renderer.cli.render import check_input_file
    from curvepatch.renderer.scene.builtin import DEMO, example_path, load_example, patch_file_scene
    from curvepatch.renderer.scene.scene import Scene, SceneError

    sources = [name for name, value in (("SCENE", args.scene), ("--example", args.example),
                                        ("--patches", args.patches)) if value]
    if len(sources) > 1:
        raise SceneError(f"give only one of SCENE, --example and --patches (got {' and '.join(sources)})")
    if args.scene:
        return Scene.load(args.scene), Path(args.scene), Path(args.scene).stem
    if args.patches:
        check_input_file(args.patches, "--patches")
        return patch_file_scene(args.patches), None, Path(args.patches).stem
    name = args.example or DEMO
    example_path(name)
    return load_example(name), None, name


def run(args: argparse.Namespace) -> int:
    from curvepatch.renderer.scene.scene import SceneError, image_side

    try:
        for name in ("width", "height"):
            value = getattr(args, name)
            if value is not None:
                image_side(value, f"--{name}")
        if args.frames is not None and not 1 <= args.frames <= 100000:
            raise SceneError(f"--frames: expected 1 to 100000 frames, got {args.frames}")
        if args.screenshot:
            from curvepatch.renderer.output.images import check_output_path

            check_output_path(args.screenshot)
            if Path(args.screenshot).suffix.lower() != ".png":
                raise SceneError(f"--screenshot {args.screenshot}: give a file name ending in .png")
        scene, source, name = _load(args)
    except (SceneError, ValueError) as exc:
        return _fail(str(exc))
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        return _fail(NO_DISPLAY.format(reason="DISPLAY is not set"))

    from curvepatch.renderer.gpu.context import ContextError
    from curvepatch.renderer.viewer import Viewer

    width = args.width or scene.settings.width
    height = args.height or scene.settings.height
    try:
        viewer = Viewer(scene, width, height, pipeline=args.pipeline, source=source, name=name,
                        screenshot_path=args.screenshot, vsync=args.frames is None,
                        motion_quality=not args.full_quality)
    except ContextError as exc:
        return _fail(NO_DISPLAY.format(reason=_window_failure(exc)))
    except (SceneError, ValueError) as exc:
        return _fail(str(exc))
    with viewer:
        viewer.turntable = args.turntable
        if args.frames is None:
            print(f"viewing {name} ({viewer.pipeline} pipeline); press H for help", flush=True)
            viewer.run()
            return 0
        from curvepatch.renderer.output.progress import ProgressBar

        progress = ProgressBar(args.frames)
        seconds = viewer.run_frames(args.frames, progress)
        progress.close()
        if args.screenshot:
            viewer.save_screenshot(args.screenshot)
        mean = sum(seconds) / len(seconds) if seconds else 0.0
        w, h = viewer.framebuffer_size
        print(f"viewed {name}: {len(seconds)} frames at {w}x{h}, {viewer.pipeline} pipeline, "
              f"{mean * 1e3:.1f} ms/frame ({1.0 / mean if mean else 0.0:.1f} fps), {viewer.stats.summary()}"
              + (f" -> {args.screenshot}" if args.screenshot else ""), flush=True)
    return 0
