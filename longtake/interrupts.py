"""Ctrl-C counted while a block runs (the command's start in :mod:`longtake.entry`, the command
itself in :func:`longtake.commands.main.main`).

A Ctrl-C does not always come out as KeyboardInterrupt: one landing in an extension module's
initialisation (numpy's, during an import) comes out as that import's ImportError ("PyCapsule_Import
could not import module 'datetime'"), and an optional import's ``except ImportError`` may swallow
it. So while the block runs, each SIGINT is recorded before it raises KeyboardInterrupt, as
Python's own handler does, and the caller treats any error raised after one, or a recorded one
whose error was swallowed, as the user's interrupt. Imports nothing beyond the standard library.
"""
from __future__ import annotations

import contextlib
import signal

__all__ = ["sigints_counted"]


@contextlib.contextmanager
def sigints_counted(interrupts: list):
    """While the block runs, a SIGINT is appended to ``interrupts`` and raises KeyboardInterrupt.

    Only where Python's own handler is in place, in the main thread: a process started with
    SIGINT ignored (nohup, a script's background job) keeps ignoring it, and another handler
    (an embedding program's) is left alone. The handler is put back after the block."""
    def on_sigint(signum, frame):
        interrupts.append(signum)
        raise KeyboardInterrupt

    installed = False
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        try:
            signal.signal(signal.SIGINT, on_sigint)
            installed = True
        except ValueError:  # not the main thread: a Ctrl-C is the main thread's
            pass
    try:
        yield
    finally:
        if installed:
            signal.signal(signal.SIGINT, signal.default_int_handler)
