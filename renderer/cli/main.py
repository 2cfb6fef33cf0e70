"""The ``curvepatch`` command line.

Each subcommand lives in its own module, imported only when that subcommand
runs (so ``curvepatch --version`` never touches GL). A command module
provides ``configure(parser)`` to declare its arguments and ``run(args) -> int``
returning the process exit status.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from importlib.metadata import PackageNotFoundError, version

#: name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "bench": ("curvepatch.benchmarks.cli", "benchmark workloads against peers and the machine's limits"),
    "render": ("curvepatch.renderer.cli.render", "render a scene, a built-in example or a patch file to PNG"),
    "examples": ("curvepatch.renderer.cli.examples", "list the built-in example scenes"),
    "view": ("curvepatch.renderer.cli.view", "open a scene in the realtime viewer window (orbit, toggles, editing)"),
    "curves": ("curvepatch.renderer.cli.curves", "write the lecture's curve figures as PNGs drawn from the CPU reference"),
    "check": ("curvepatch.renderer.cli.check", "compare GPU and CPU evaluation of every model kind (exit 1 on any failure)"),
}


def _version() -> str:
    try:
        return version("curvepatch")
    except PackageNotFoundError:  # running from a source tree without install
        return "0+unknown"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="curvepatch",
        description="GPU-shader renderer for curves and surface patches.",
    )
    parser.add_argument("--version", action="version", version=f"curvepatch {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        command_parser = sub.add_parser(name, help=help_text, description=help_text)
        command_parser.set_defaults(_module=module_name)
        configure = getattr(importlib.import_module(module_name), "configure")
        configure(command_parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    module = importlib.import_module(args._module)
    previous = _raise_on_termination()
    try:
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        print(f"terminated by {signal.Signals(exc.signum).name}", file=sys.stderr)
        return 128 + exc.signum
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived: raised like KeyboardInterrupt for SIGINT, so the same cleanup runs
    (a half-written output's temporary file is removed) and the command exits ``128 + signum``."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _terminate(signum, frame):
    raise Terminated(signum)


def _raise_on_termination() -> dict:
    """Turn SIGTERM and SIGHUP into :class:`Terminated` for the command's run; the previous handlers, to restore.
    Nothing changes off the main thread (Python delivers signals only there)."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    names = ("SIGTERM", "SIGHUP")
    return {sig: signal.signal(sig, _terminate) for sig in (getattr(signal, n) for n in names if hasattr(signal, n))}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
