"""The ``longtake`` command's entry point (``[project.scripts]``, ``python -m longtake``).

A command imports numpy, scipy and the planner before :mod:`longtake.commands.main`'s ``main``
can catch anything, and a Ctrl-C then would print the import machinery's traceback. This module
imports nothing heavy; it imports the command line under the same one-line rule as the rest of
the command (exit 130, nothing written: no command has started).
"""
from __future__ import annotations

import os
import sys

from .errors import EXIT_INTERRUPTED  # no third-party import there
from .interrupts import sigints_counted

#: how the process ends after a Ctrl-C during the CLI's import (tests replace it). Not
#: ``sys.exit``: an interrupt that lands in C code running Python source (some extension
#: modules' initialisation does) marks the interpreter, which then ends itself by SIGINT
#: whatever the exit status (-2); nothing is open yet to clean up.
_exit = os._exit


def main(argv=None) -> int:
    """Import :mod:`longtake.commands.main` and run its ``main`` (a Ctrl-C during the import: one line, 130).

    Called without ``argv`` (as the process's entry point) it ends the process by
    :func:`longtake.commands.main.exit_process` with the command's code: the exit handlers run and the
    streams are flushed, then no teardown of numpy and scipy, and an interrupt that landed in
    an extension's Python code cannot turn the exit into death by SIGINT (-2); with ``argv`` it
    returns the code.

    A Ctrl-C during the import is whatever error the import then raises, not only
    KeyboardInterrupt: one landing in numpy's extension initialisation comes out as numpy's
    ImportError ("PyCapsule_Import could not import module 'datetime'"). So the SIGINTs that
    arrive meanwhile are counted (and raise KeyboardInterrupt, as Python's own handler does):
    a KeyboardInterrupt, or any error of an import that one interrupted, is that interrupt, and
    so is a counted one whose error was swallowed on the way. A process started with SIGINT
    ignored keeps ignoring it."""
    interrupts: list[int] = []
    try:
        with sigints_counted(interrupts):
            from longtake.commands.main import main as cli_main, preload

            preload(argv)  # numpy, scipy, the planner and the command's module: under this guard
        if interrupts:  # the interrupt's error swallowed on the way (an optional import's except ImportError)
            raise KeyboardInterrupt
    except BaseException as e:
        if not (interrupts or isinstance(e, KeyboardInterrupt)):
            raise
        print("interrupted while starting; nothing was written", file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        _exit(EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    code = cli_main(argv)
    if argv is None:  # the process's own entry (the console script, python -m longtake): end it here
        from longtake.commands.main import exit_process

        exit_process(code)
    return code
