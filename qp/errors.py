"""Typed errors of the QP layer (one root, :class:`QPError`, itself a
:class:`~longtake.errors.LongtakeError`: a QP that a user's plan makes infeasible is the user's
to fix, and reaches them as one line)."""
from __future__ import annotations

from ..errors import LongtakeError

__all__ = ["InfeasibleError", "NotConvergedError", "ProblemError", "QPError", "SolverError"]


class QPError(LongtakeError, ValueError):
    """Base of the errors of :mod:`longtake.qp`."""


class ProblemError(QPError):
    """A quadratic program built from inconsistent or non-finite data (the message names the field)."""


class InfeasibleError(QPError):
    """The constraints of a quadratic program cannot all hold.

    row: the inequality row that could not be added (None: not known); rows: the rows of the
    working set it conflicts with (the certificate of infeasibility, with ``row``).
    """

    def __init__(self, message: str = "", *, row: int | None = None, rows: tuple[int, ...] = ()) -> None:
        super().__init__(message)
        self.row = None if row is None else int(row)
        self.rows = tuple(int(r) for r in rows)


class SolverError(QPError):
    """A backend stopped without a solution (iteration limit, failed factorisation)."""


class NotConvergedError(SolverError):
    """An exact method reached its step limit without the optimum."""
