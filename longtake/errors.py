"""The root of every error a user can cause, and its exit codes (imports nothing).

Every layer raises a subclass of :class:`LongtakeError` for what a user can cause (a bad
scenario file, an infeasible plan, a flight that crashes, a missing OpenGL backend): the
planning, control and sim layers import this module alone, so none of them depends on the glue.
The command line catches :class:`LongtakeError` once and prints ``str(err)``, one line naming
the file, the field path (``waypoints[3].speed``) or the leg as the user counts it
(``leg 4 (W3 -> W4)``), what is wrong and what would fix it, then exits with ``err.exit_code``.

The typed subclasses live beside the code that raises them (``PlanError`` and ``MinJerkError``
in planning, ``HeadingControlError`` in control, ``FlightError``, ``RateError``, ``GimbalError``,
``RenderBackendError`` and ``VideoError`` in sim); the ones of the glue are here.
"""
from __future__ import annotations

__all__ = [
    "EXIT_OK",
    "EXIT_EXPECT_FAILED",
    "EXIT_USER_ERROR",
    "EXIT_RUN_FAILED",
    "EXIT_INTERNAL_ERROR",
    "EXIT_INTERRUPTED",
    "LongtakeError",
    "ScenarioError",
    "BudgetError",
    "OutputError",
    "leg_label",
]

EXIT_OK = 0
#: ``run --strict``: a bound of the scenario's ``expect:`` block failed
EXIT_EXPECT_FAILED = 1
#: bad input or an infeasible plan: the user's to fix
EXIT_USER_ERROR = 2
#: the flight (or its video) failed while running
EXIT_RUN_FAILED = 3
#: a bug: an exception that is no LongtakeError (``--debug`` shows its traceback)
EXIT_INTERNAL_ERROR = 70
#: Ctrl-C or SIGTERM
EXIT_INTERRUPTED = 130


class LongtakeError(Exception):
    """Base of the user-facing errors.

    Attributes:
        message: what is wrong and what was expected (or what would fix it).
        file: the file the error is about (as the user named it), or None.
        field: the locus inside it: a field path (``waypoints[3].radius``), ``line 7``, or a
            leg as the user counts it (``leg 4 (W3 -> W4)``), or None.
        leg: the 0-based index of the leg the error is about, when it is about one (the glue
            turns it into ``field`` with the waypoints' names, see :func:`leg_label`), or None.
        exit_code: the command line's exit code for this kind of error.

    ``str(err)`` is ``"file: field: message"`` with the missing parts left out.
    """

    exit_code = EXIT_USER_ERROR

    def __init__(self, message: str = "", *, file: str | None = None, field: str | None = None,
                 leg: int | None = None) -> None:
        self.message = str(message)
        self.file = None if file is None else str(file)
        self.field = field or None
        self.leg = None if leg is None else int(leg)
        super().__init__(self.message)

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        return ": ".join(parts + [self.message])

    def located(self, *, file: str | None = None, field: str | None = None) -> "LongtakeError":
        """Fill in the file and the field where they are missing; returns ``self``."""
        if self.file is None and file is not None:
            self.file = str(file)
        if self.field is None and field:
            self.field = field
        return self

    def __reduce__(self):  # picklable across worker processes, whatever the subclass's __init__
        return (_rebuild, (type(self), self.args, dict(self.__dict__)))


def _rebuild(cls, args, state):
    err = cls.__new__(cls, *args)
    Exception.__init__(err, *args)
    err.__dict__.update(state)
    return err


def leg_label(index: int, names) -> str:
    """The leg ``index`` (0-based) as the user counts it: ``leg 4 (W3 -> W4)`` for index 3.

    Args:
        index: 0-based leg index; leg ``index`` flies from waypoint ``index`` to ``index + 1``.
        names: the waypoints' names, in order.
    """
    i = int(index)
    names = list(names)
    if 0 <= i < len(names) - 1:
        return f"leg {i + 1} ({names[i]} -> {names[i + 1]})"
    return f"leg {i + 1}"


class ScenarioError(LongtakeError):
    """A scenario file that cannot be read or does not follow the schema (docs/design.md)."""


class BudgetError(LongtakeError):
    """A plan that needs more samples, frames, bytes or simulated steps than the budget allows."""


class OutputError(LongtakeError):
    """An output folder that cannot be written (or holds files longtake did not write)."""


def printable_path(path) -> str:
    """``path`` as text that UTF-8 can hold: a file name of bytes that are not UTF-8 (a Latin-1
    name on this system, which Python keeps as lone surrogates) shows them as ``\\xe9`` escapes
    (the names, descriptions and comment lines of the scenarios written are UTF-8 text)."""
    import os

    return os.fsencode(str(path)).decode("utf-8", "backslashreplace")
