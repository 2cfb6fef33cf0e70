"""Argument types shared by the commands (standard library only: the parser is built for ``--version`` too)."""

from __future__ import annotations

import argparse


def whole_number(text: str) -> int:
    """An argparse type for counts and sizes: the number itself (its range is checked with the message
    of the scene format's limit), or an argparse error for text that is not a whole number."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
