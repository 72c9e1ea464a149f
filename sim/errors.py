"""Typed errors of the simulator."""
from __future__ import annotations

import numpy as np

from ..errors import EXIT_RUN_FAILED, LongtakeError

__all__ = ["FlightError", "RateError"]


class FlightError(LongtakeError, RuntimeError):
    """A flight diverged or crashed: NaN state, ground/obstacle contact, or attitude beyond 90 deg.

    Attributes:
        kind: ``"nan"``, ``"contact"`` or ``"flip"``.
        touched: for a contact, the name of the geom the vehicle touched (``"ground"``, a
            building's), else None.
        t: simulation time at which it was detected [s].
        position: world position (ENU) of the vehicle then [m] (may hold NaN for ``"nan"``).
        detail: what happened, in words.
        log: the partial flight log recorded up to the fault (set by the flight loop), or None.
    """

    exit_code = EXIT_RUN_FAILED

    def __init__(self, kind: str, t: float, position, detail: str, *, touched: str | None = None) -> None:
        self.kind = kind
        self.touched = touched
        self.t = float(t)
        self.position = np.array(position, dtype=float)
        self.detail = detail
        self.log = None
        x, y, z = self.position
        super().__init__(f"flight stopped at t = {self.t:.3f} s, position "
                         f"({x:.3f}, {y:.3f}, {z:.3f}) m: {kind}: {detail}")


class RateError(LongtakeError, ValueError):
    """A period is not a whole multiple of the step it is built on."""
