"""Shared checks of the sensors' parameter dataclasses."""
from __future__ import annotations

import math


def check_fields(obj, positive=(), nonnegative=()) -> None:
    """Each named field a finite number, > 0 (``positive``) or >= 0 (``nonnegative``); stored as float."""
    cls = type(obj).__name__
    for name in positive:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise ValueError(f"{cls}.{name} must be a number > 0, got {v!r}")
        object.__setattr__(obj, name, float(v))
    for name in nonnegative:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{cls}.{name} must be a number >= 0, got {v!r}")
        object.__setattr__(obj, name, float(v))


def seeded(seed: int, tag: int):
    """The generator of one sensor: its own stream from the flight's seed and a per-sensor tag."""
    import numpy as np

    return np.random.default_rng([int(seed), int(tag)])
