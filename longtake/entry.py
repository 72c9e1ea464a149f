"""The ``longtake`` command's entry point (``[project.scripts]``, ``python -m longtake``).

:mod:`longtake.cli` imports numpy, scipy and the planner (about 0.6 s here) before its ``main``
can catch anything: a Ctrl-C in that first second printed the import machinery's traceback.
This module imports nothing heavy; it imports the CLI under the same one-line rule as the rest
of the command (exit 130, nothing written: no command has started).
"""
from __future__ import annotations

import os
import sys

from .errors import EXIT_INTERRUPTED  # no third-party import there

#: how the process ends after a Ctrl-C during the CLI's import (tests replace it). Not
#: ``sys.exit``: an interrupt that lands in C code running Python source (some extension
#: modules' initialisation does) marks the interpreter, which then ends itself by SIGINT
#: whatever the exit status (-2 in one start of three, 0.25 s in); nothing is open yet to clean up.
_exit = os._exit


def main(argv=None) -> int:
    """Import :mod:`longtake.cli` and run its ``main`` (a Ctrl-C during the import: one line, 130)."""
    try:
        from longtake.cli import main as cli_main
    except KeyboardInterrupt:
        print("interrupted while starting; nothing was written", file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        _exit(EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    return cli_main(argv)
