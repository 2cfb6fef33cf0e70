"""``curvepatch examples``: list the built-in example scenes (``curvepatch render --example NAME``)."""

from __future__ import annotations

import argparse
import json


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--paths", action="store_true", help="also print each example's JSON file")


def run(args: argparse.Namespace) -> int:
    from curvepatch.renderer.scene.builtin import builtin_examples

    examples = builtin_examples()
    width = max(len(name) for name in examples)
    for name, path in examples.items():
        title = json.loads(path.read_text(encoding="utf-8")).get("title", "")
        line = f"{name:<{width}}  {title}"
        print(line + (f"  [{path}]" if args.paths else ""))
    print("\nrender one with: curvepatch render --example NAME -o NAME.png")
    return 0
