"""Typed errors of the longtake glue layer.

Every error a user can cause (a bad scenario file, a missing file) is a :class:`LongtakeError`.
The CLI turns it into one line on stderr and a non-zero exit code, never a traceback.
"""
from __future__ import annotations

__all__ = ["LongtakeError", "ScenarioError"]


class LongtakeError(Exception):
    """Base of the user-facing errors.

    file: the file the error is about (as the user named it), or None.
    field: the field path inside it, e.g. ``waypoints[3].radius``, or None.
    message: what is wrong and what was expected.

    ``str(err)`` is ``"file: field: message"`` with the missing parts left out.
    """

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None) -> None:
        self.message = str(message)
        self.file = None if file is None else str(file)
        self.field = field or None
        super().__init__(self.message)

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        return ": ".join(parts + [self.message])

    def __reduce__(self):  # picklable across worker processes
        return (_rebuild, (type(self), self.message, self.file, self.field))


def _rebuild(cls, message, file, field):
    return cls(message, file=file, field=field)


class ScenarioError(LongtakeError):
    """A scenario file that cannot be read or does not follow the schema (DESIGN.md)."""
