"""``curvepatch curves``: write the lecture's curve figures (:mod:`curvepatch.renderer.output.figures`)."""

from __future__ import annotations

import argparse
import sys


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default="curves", metavar="DIR",
        help="folder for the PNGs, index.html and index.json (created if missing; default: ./curves)",
    )


def run(args: argparse.Namespace) -> int:
    from curvepatch.renderer.output.figures import GalleryError, write_gallery

    try:
        write_gallery(args.out, log=print)
    except GalleryError as exc:
        print(f"curvepatch curves: error: {exc}", file=sys.stderr)
        return 2
    return 0
