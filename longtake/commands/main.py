"""The ``longtake`` command line: one subcommand per task, user errors as one line.

Each subcommand is a module of :mod:`longtake.commands` with the same two functions:
``register(sub)`` adds its parser to the subparsers ``sub`` and sets ``func`` to its
``run(args) -> int``. :func:`build_parser` registers them from ``_COMMANDS``; ``main``
dispatches, and catches once:

- a :class:`~longtake.errors.LongtakeError` (every error a user can cause, from any layer) is
  printed as one line on stderr, naming the file, the field or leg, what is wrong and the fix;
  the exit code is the error's (2: bad input or an infeasible plan, 3: the flight failed);
- Ctrl-C, and SIGTERM (handled like Ctrl-C), exit 130 in one line; the outputs of the command
  are written as a set that appears whole or not at all, so nothing is left under a final name;
- any other exception is a bug: one line, exit 70.

``--debug`` (before or after the command) prints the traceback as well.
"""
from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import traceback
from typing import Sequence

from longtake import __version__
from longtake.errors import (
    EXIT_INTERNAL_ERROR,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_USER_ERROR,
    LongtakeError,
)
from longtake.commands.args import error_line, internal_line
from longtake.interrupts import sigints_counted

__all__ = ["main", "build_parser", "preload", "exit_process"]


def _debug_parent() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                   help="print the traceback of an error as well as its line")
    return p


class _Parser(argparse.ArgumentParser):
    """argparse with a usage error on one line (``longtake plan: --horizon: ... (see --help)``)."""

    def error(self, message: str):
        self.exit(EXIT_USER_ERROR, f"{self.prog}: {' '.join(message.split())} (see {self.prog} --help)\n")


#: every subcommand, in the order of ``--help``, and its module. A command's module is imported
#: when its parser is built: ``longtake plan`` builds only its own (the sweep's engines, for one,
#: import multiprocessing).
_COMMANDS = {
    "check": "longtake.commands.check",
    "plan": "longtake.commands.plan",
    "run": "longtake.commands.run",
    "tune": "longtake.commands.tune",
    "sweep": "longtake.commands.sweep",
    "import": "longtake.commands.import_mission",
    "export": "longtake.commands.export_mission",
    "report": "longtake.commands.report",
    "compare": "longtake.commands.compare",
    "score": "longtake.commands.score",
}


def _command_of(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` runs where the parser of that one alone parses it as the whole
    parser would: its first word, behind the main parser's own options only (no ``--help``)."""
    for a in argv:
        if a in ("--debug", "--version"):
            continue
        return a if a in _COMMANDS else None
    return None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``longtake`` parser: every subcommand, or ``command``'s alone (what :func:`main`
    builds for a command line naming one: the others' modules are not imported)."""
    parser = _Parser(
        prog="longtake",
        description="Autonomous aerial long takes: plan, fly and film cinematographic flight plans in MuJoCo.",
        epilog="Exit codes: 0 ok, 1 an expect: bound failed (run --strict), 2 bad input or an infeasible plan, "
        "3 the flight failed, 70 a bug, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"longtake {__version__}")
    parser.add_argument("--debug", action="store_true", help="print the traceback of an error as well as its line")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    # every subcommand takes --debug too (after its name); a subparser made by add_parser gets
    # the parent's arguments through ``parents=``, so patch add_parser once here
    add = sub.add_parser

    def add_parser(name, **kw):
        kw.setdefault("parents", []).append(_debug_parent())
        return add(name, **kw)

    sub.add_parser = add_parser
    import importlib

    for name, module in _COMMANDS.items():
        if command is None or name == command:
            importlib.import_module(module).register(sub)
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C so that every cleanup runs."""


def _on_sigterm(signum, frame):
    raise _Terminated()


@contextlib.contextmanager
def _signals_as_interrupt(interrupts: list):
    """SIGTERM raises :class:`_Terminated`; a SIGINT is recorded in ``interrupts`` and raises
    KeyboardInterrupt (:func:`longtake.interrupts.sigints_counted`): a command's own lazy imports
    (scipy.sparse of a whole plan, matplotlib where the plot worker died) can turn a Ctrl-C into
    an ImportError, which is still the user's interrupt."""
    try:
        old = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave the signals as they are
        yield
        return
    try:
        with sigints_counted(interrupts):
            yield
    finally:
        signal.signal(signal.SIGTERM, old)


#: options whose value may start with a minus sign followed by a digit and a comma (a southern
#: latitude, ``--home -33.86,151.21,0``), which argparse would take for an option of its own
_SIGNED_LIST_OPTIONS = ("--home",)


def _join_signed_values(argv: Sequence[str]) -> list[str]:
    """``--home -33.8,151.2`` as ``--home=-33.8,151.2`` (argparse reads ``-33.8`` alone as a number
    but ``-33.8,151.2`` as an unknown option)."""
    out: list[str] = []
    it = iter(argv)
    for a in it:
        if a in _SIGNED_LIST_OPTIONS:
            nxt = next(it, None)
            if nxt is not None and len(nxt) > 1 and nxt[0] == "-" and (nxt[1].isdigit() or nxt[1] == "."):
                out.append(f"{a}={nxt}")
                continue
            out.append(a)
            if nxt is not None:
                out.append(nxt)
            continue
        out.append(a)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code (see ``build_parser``'s epilog and ``longtake.errors``)."""
    argv = _join_signed_values(sys.argv[1:] if argv is None else list(argv))
    parser = build_parser(_command_of(argv))
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse: --help, --version, or a usage error (code 2)
        return int(e.code) if isinstance(e.code, int) else (0 if e.code is None else EXIT_USER_ERROR)
    if not hasattr(args, "debug"):
        args.debug = False
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USER_ERROR
    file = getattr(args, "scenario", None)
    interrupts: list[int] = []
    with _signals_as_interrupt(interrupts):
        try:
            return int(args.func(args))
        except LongtakeError as e:
            if args.debug:
                traceback.print_exc()
            print(error_line(e.located(file=file)), file=sys.stderr)
            return e.exit_code
        except KeyboardInterrupt as e:
            if args.debug:
                traceback.print_exc()
            what = "terminated (SIGTERM)" if isinstance(e, _Terminated) else "interrupted"
            print(f"{file + ': ' if file else ''}{what}; nothing was written under a final name", file=sys.stderr)
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # stdout closed early (longtake check ... | head)
            import os

            with contextlib.suppress(OSError, ValueError):
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())  # so that the exit's flush does not fail again
            return EXIT_OK
        except Exception as e:
            if args.debug:
                traceback.print_exc()
            if interrupts:  # an error a Ctrl-C caused (an interrupted import): the interrupt
                print(f"{file + ': ' if file else ''}interrupted; nothing was written under a final name", file=sys.stderr)
                return EXIT_INTERRUPTED
            print(internal_line(e, file), file=sys.stderr)
            return EXIT_INTERNAL_ERROR


def preload(argv: Sequence[str] | None = None) -> None:
    """Import what the command of ``argv`` runs on: numpy, scipy and the planner
    (``longtake.planned``) and the command's own module. :mod:`longtake.entry` calls it under
    its Ctrl-C guard, as when this module imported them all: a Ctrl-C there is one line and exit
    130, where one landing in an extension module's initialisation inside a command marks the
    interpreter to end by SIGINT (-2) whatever the command returns."""
    import importlib

    command = _command_of(_join_signed_values(sys.argv[1:] if argv is None else list(argv)))
    if command is None:  # --version, --help, no or an unknown command: nothing of the planner runs
        return
    importlib.import_module("longtake.planned")
    importlib.import_module(_COMMANDS[command])


def exit_process(code: int) -> None:
    """End the process with ``code`` once its command has returned, without the interpreter's
    teardown of every module (numpy's and scipy's are long): the exit
    handlers (``atexit``) run and the standard streams are flushed first, as at a normal exit.
    Where a thread other than the main one (and not a daemon) still runs, the usual exit, which
    waits for it."""
    import atexit
    import os
    import threading

    run_exit_handlers = getattr(atexit, "_run_exitfuncs", None)
    others = [t for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon and t.is_alive()]
    if run_exit_handlers is None or others:
        sys.exit(code)
    run_exit_handlers()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # closed, or a reader gone (| head): nothing more to say
            pass
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    exit_process(main())
