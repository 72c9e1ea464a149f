"""Argument types shared by the subcommands' parsers (argparse ``type=`` callables)."""
from __future__ import annotations

import argparse
import math

__all__ = ["positive_float", "output_path"]


def positive_float(text: str) -> float:
    """A finite number > 0 (``--planner-slowdown``, ``--cruise-speed``, ``--tolerance``)."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def output_path(text: str) -> str:
    """A path to write to (``--out``, ``--figures``): not empty (an empty one would be the current
    folder, or the default, silently)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a path, got an empty one")
    return text
