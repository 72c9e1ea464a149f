"""Explicit, checked rates (dm_control's ``compute_n_steps``): physics step, T_S, T_MPC, video."""
from __future__ import annotations

from .errors import RateError

__all__ = ["compute_n_steps"]


def compute_n_steps(period: float, base_step: float, *, rtol: float = 1e-9) -> int:
    """Number of ``base_step`` steps in one ``period``.

    Args:
        period: the slower period [s] (e.g. the control period T_S = 5 ms).
        base_step: the faster step it is built on [s] (e.g. the physics step 1 ms).
        rtol: relative tolerance on the ratio being a whole number (floating-point slack).

    Raises:
        RateError: unless both are positive, finite and ``period`` is a whole multiple of
            ``base_step`` (within ``rtol``).
    """
    if not (base_step > 0.0 and period > 0.0) or base_step == float("inf") or period == float("inf"):
        raise RateError(f"periods must be positive and finite, got period={period!r} s, "
                        f"base_step={base_step!r} s")
    ratio = period / base_step
    n = round(ratio)
    if n < 1 or abs(ratio - n) > rtol * max(1.0, ratio):
        raise RateError(f"period {period!r} s is not a whole multiple of the step {base_step!r} s "
                        f"(ratio {ratio:.9g}); choose a period that is k * {base_step!r} s")
    return int(n)
