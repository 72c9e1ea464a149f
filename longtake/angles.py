"""Angle wrapping, the one definition the planning, control, simulation and glue layers share.

A leaf module: it imports nothing of the project, so any layer may use it.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_angle"]

TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """``a`` wrapped to [-pi, pi) [rad]: a float for a scalar, an array for an array."""
    if isinstance(a, (int, float)):
        return (float(a) + math.pi) % TWO_PI - math.pi
    return (np.asarray(a, dtype=float) + math.pi) % TWO_PI - math.pi
