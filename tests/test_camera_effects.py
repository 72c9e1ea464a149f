"""Rendering effects (sim/camera/effects.py) against known answers: a camera turning at a known
rate about its up axis skews a vertical edge under a rolling shutter by f tan(w (t_y - t_frame))
per row, and streaks a point under motion blur over f tan(w E) pixels with its light conserved
(averaged in linear light)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from longtake.sim.camera.effects import (OrientationHistory, linear_to_srgb, motion_blur, rolling_shutter, row_times,
                                         srgb_to_linear)

W, H = 640, 360
F = 0.5 * H / math.tan(math.radians(25.0))   # the onboard camera: fovy 50 deg
RATE = math.radians(90.0)                     # rad/s about the camera's up axis
R_REF = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])   # looking along +x, level


def _turned(phi: float) -> np.ndarray:
    """The camera turned by phi about its own up (y) axis."""
    c, s = math.cos(phi), math.sin(phi)
    return R_REF @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _history(t_frame: float, span: float, dt: float = 0.005) -> OrientationHistory:
    h = OrientationHistory(span, dt)
    for t in np.arange(t_frame - span - 2 * dt, t_frame + 1e-9, dt):
        h.push(t, _turned(RATE * (t - t_frame)))
    return h


def _edge_columns(img: np.ndarray) -> np.ndarray:
    """Per row, the sub-pixel column where a white-left / black-right edge crosses half intensity
    (linear between the two pixels around the crossing)."""
    g = img[..., 0].astype(float)
    out = np.empty(g.shape[0])
    for y, row in enumerate(g):
        i = int(np.argmax(row < 127.5))
        out[y] = (i - 1) + (row[i - 1] - 127.5) / (row[i - 1] - row[i])
    return out


def test_rolling_shutter_skews_a_vertical_edge_by_the_turn_during_the_readout():
    """Readout 30 ms, 90 deg/s: row y (exposed at t_y = t - T + y T / H) shows the edge, rendered on
    the centre column at the frame's time, at x_c + f tan(w (t_y - t)); top to bottom 18.1 px."""
    img = np.zeros((H, W, 3), np.uint8)
    img[:, : W // 2] = 255                       # the edge between columns 319 and 320: x = 319.5
    T = 0.030
    t = 1.0
    hist = _history(t, T)
    rows = row_times(t, H, T)
    out = rolling_shutter(img, F, R_REF, hist.at(rows))
    x = _edge_columns(out)
    # the ray at pixel x of row y, turned back into the render's frame, lies on the edge's plane:
    # cos(phi) (x - x_c) / f - sin(phi) = 0 with phi the row's turn relative to the frame
    phi = RATE * (rows - t)
    expected = 0.5 * W - 0.5 + F * np.tan(phi)
    np.testing.assert_allclose(x, expected, atol=0.15)   # a sampled step edge, bilinear, rounded to uint8
    assert abs(x[0] - x[-1]) == pytest.approx(F * math.tan(RATE * T * (H - 1) / H), abs=0.1)
    assert abs(x[0] - x[-1]) > 18.0
    # a camera at rest: the frame unchanged
    still = OrientationHistory(T, 0.005)
    for tt in np.arange(0.9, 1.0 + 1e-9, 0.005):
        still.push(tt, R_REF)
    np.testing.assert_array_equal(rolling_shutter(img, F, R_REF, still.at(rows)), img)


def test_motion_blur_streaks_a_point_over_the_turn_in_the_exposure_and_keeps_its_light():
    """Exposure 10 ms at 90 deg/s, 8 sub-frames: a lit pixel becomes 8 dots from f tan(-w E 15/16)
    to f tan(-w E / 16) px beside it (the sub-frames' times; f w E = 6.1 px of turn in the exposure,
    f w E (n-1)/n = 5.3 px between the first and the last dot), and the streak's linear light sums
    to the point's, 1: averaged in linear light (averaging the sRGB values would leave each dot at
    255 / 8, whose light sums to 0.11)."""
    img = np.zeros((H, W, 3), np.uint8)
    cx, cy = W // 2, H // 2
    img[cy, cx] = 255
    E, n, t = 0.010, 8, 1.0
    offs = -E * (1.0 - (np.arange(n) + 0.5) / n)
    R_sub = _history(t, E).at(t + offs)
    out = motion_blur(img, F, R_REF, R_sub)
    lin = srgb_to_linear(out)[..., 0]
    lit = np.nonzero(lin[cy] > 0.01)[0]
    # each sub-frame puts the point at x = x_p + f tan(phi_j) relative to its column (bilinear
    # between two pixels): the first and the last dots' centroids
    xs = cx + F * np.tan(RATE * offs)
    assert lit.min() == pytest.approx(xs.min(), abs=1.0) and lit.max() == pytest.approx(xs.max(), abs=1.0)
    assert xs.max() - xs.min() == pytest.approx(F * RATE * E * (n - 1) / n, rel=0.01)
    assert lin.sum() == pytest.approx(1.0, rel=0.03)        # the light of one white pixel
    dots_if_srgb_averaged = n * srgb_to_linear(np.array([round(255 / n)], np.uint8))[0]
    assert dots_if_srgb_averaged < 0.15


def test_srgb_round_trip():
    v = np.arange(256, dtype=np.uint8)
    np.testing.assert_array_equal(linear_to_srgb(srgb_to_linear(v)), v)
