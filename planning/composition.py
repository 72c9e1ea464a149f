"""Composed framing: the camera angles that put a POI at a chosen point of the image.

A pinhole camera with heading psi and elevation theta (no roll) sees the direction
``forward + a right - b up`` at the image point (u, v) (0..1, u to the right, v down), with the
target's offsets in focal lengths

    a = (u - 1/2) W / f,   b = (v - 1/2) H / f,   f = (H / 2) / tan(fovy / 2)

(:func:`frame_offset`). Putting a POI seen at azimuth beta and elevation alpha there takes

    theta = h(alpha) = atan(b) + asin(k sin alpha),   k = sqrt(1 + a^2 + b^2) / sqrt(1 + b^2)
    psi   = beta + g(alpha),   g = atan2(a, cos theta + b sin theta)

(the z component of the rotated ray fixes theta; its horizontal bearing, psi - atan2(a, cos theta
+ b sin theta), fixes psi). At the centre (a = b = 0) h is the identity and g is 0. Both depend on
the POI's elevation alone, so the references' rates follow by the chain rule
(:func:`elevation_terms`, :func:`heading_terms`: value, first and second derivative in alpha).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["ONBOARD_FOVY", "frame_offset", "elevation_terms", "heading_terms", "composed_angles", "composed_axis"]

#: the onboard camera's vertical field of view [rad] (models/bebop2.xml, camera ``onboard``;
#: tests/test_composition.py holds the two equal)
ONBOARD_FOVY = math.radians(50.0)


def frame_offset(u: float, v: float, width: int, height: int, fovy: float = ONBOARD_FOVY) -> tuple[float, float]:
    """(a, b): the image point (u, v) in focal lengths from the centre (right, down)."""
    t = math.tan(0.5 * fovy)
    return (2.0 * (u - 0.5) * t * width / height, 2.0 * (v - 0.5) * t)


def elevation_terms(alpha, a: float, b: float):
    """(h, h', h''): the camera elevation for POI elevation ``alpha`` and its derivatives in alpha."""
    k = math.sqrt(1.0 + a * a + b * b) / math.sqrt(1.0 + b * b)
    s = np.clip(k * np.sin(alpha), -1.0 + 1e-12, 1.0 - 1e-12)
    c = k * np.cos(alpha)
    r = np.sqrt(1.0 - s * s)
    return math.atan(b) + np.arcsin(s), c / r, s * (k * k - 1.0) / r**3


def heading_terms(alpha, a: float, b: float):
    """(g, g', g''): the heading offset for POI elevation ``alpha`` and its derivatives in alpha."""
    h, h1, h2 = elevation_terms(alpha, a, b)
    D = np.cos(h) + b * np.sin(h)
    D1 = -np.sin(h) + b * np.cos(h)
    q = D * D + a * a
    g = np.arctan2(a, D)
    gh = -a * D1 / q                                   # dg/dh
    ghh = -a * (-D * q - D1 * 2.0 * D * D1) / (q * q)  # d2g/dh2 (D'' = -D)
    return g, gh * h1, ghh * h1 * h1 + gh * h2


def composed_angles(beta, alpha, a: float, b: float):
    """(psi, theta) [rad] that put the POI at azimuth ``beta``, elevation ``alpha`` at the target."""
    return np.asarray(beta) + heading_terms(alpha, a, b)[0], elevation_terms(alpha, a, b)[0]


def composed_axis(direction, a: float, b: float) -> np.ndarray:
    """(T, 3) camera axes that put the unit ``direction`` (T, 3) to the POI at the target."""
    d = np.asarray(direction, dtype=float).reshape(-1, 3)
    beta = np.arctan2(d[:, 1], d[:, 0])
    alpha = np.arcsin(np.clip(d[:, 2], -1.0, 1.0))
    psi, theta = composed_angles(beta, alpha, a, b)
    return np.column_stack([np.cos(theta) * np.cos(psi), np.cos(theta) * np.sin(psi), np.sin(theta)])
