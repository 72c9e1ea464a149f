"""Typed errors of the QP layer (one root, :class:`QPError`)."""
from __future__ import annotations

__all__ = ["InfeasibleError", "ProblemError", "QPError", "SolverError"]


class QPError(ValueError):
    """Base of the errors of :mod:`longtake.qp`."""


class ProblemError(QPError):
    """A quadratic program built from inconsistent or non-finite data (the message names the field)."""


class InfeasibleError(QPError):
    """The constraints of a quadratic program cannot all hold."""


class SolverError(QPError):
    """A backend stopped without a solution (iteration limit, failed factorisation)."""
