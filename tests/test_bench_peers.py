"""Uniform time scaling of bench/peers.py: known powers of k and the smallest admissible k.

Independent of the peer packages (only the helpers are exercised, on quintic Hermite segments).
"""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from longtake.planning import PiecewisePolynomial, quintic_hermite

_spec = importlib.util.spec_from_file_location("bench_peers", Path(__file__).resolve().parents[1] / "bench" / "peers.py")
peers = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("bench_peers", peers)
_spec.loader.exec_module(peers)


def _trajectory(seed: int = 3) -> PiecewisePolynomial:
    """Three C2 quintic segments through random states, at rest at both ends."""
    rng = np.random.default_rng(seed)
    p = rng.uniform(-10.0, 10.0, (4, 3))
    v = np.vstack([np.zeros(3), rng.uniform(-3, 3, (2, 3)), np.zeros(3)])
    a = np.vstack([np.zeros(3), rng.uniform(-2, 2, (2, 3)), np.zeros(3)])
    T = rng.uniform(2.0, 5.0, 3)
    c = np.stack([quintic_hermite(p[i], v[i], a[i], p[i + 1], v[i + 1], a[i + 1], T[i]) for i in range(3)])
    return PiecewisePolynomial(T, c)


@pytest.mark.parametrize("k", [0.5, 1.7, 3.0])
def test_time_scaling_powers(k):
    """p_k(t) = p(t/k): speed, acceleration, jerk peaks scale by 1/k, 1/k^2, 1/k^3 (exact, 1e-9 rel)."""
    tr = _trajectory()
    sk = peers.time_scaled(tr, k)
    assert sk.duration == pytest.approx(k * tr.duration, rel=1e-12)
    t = np.linspace(0.0, tr.duration, 37)
    for d in range(4):
        np.testing.assert_allclose(sk.evaluate(k * t, d), tr.evaluate(t, d) / k**d, rtol=1e-9, atol=1e-9)
    assert sk.speed_maxima().max == pytest.approx(tr.speed_maxima().max / k, rel=1e-9)
    assert sk.acceleration_maxima().max == pytest.approx(tr.acceleration_maxima().max / k**2, rel=1e-9)
    assert sk.jerk_maxima().max == pytest.approx(tr.jerk_maxima().max / k**3, rel=1e-9)
    # the sampled form scales the same way
    s = peers.SampledTrajectory(t, tr.evaluate(t, 1), tr.evaluate(t, 2), tr.evaluate(t, 3)).scaled(k)
    np.testing.assert_allclose(s.j, sk.evaluate(k * t, 3), rtol=1e-9, atol=1e-12)


def test_minimal_scale_matches_closed_form_without_drag():
    """Without drag every ratio is a power of 1/k: k* = max(r_v, sqrt(r_a), cbrt(r_j))."""
    tr = _trajectory()
    b = peers.Bounds(speed_max=2.0, climb_max=1.0, descent_max=0.8, acc_max=1.5, drag=0.0, jerk_max=0.7)
    r = peers.peak_ratios(tr, b)
    k_star = max(r["speed_h"], r["climb"], r["descent"], math.sqrt(r["acc"]), r["jerk"] ** (1 / 3))
    k, scaled = peers.scale_to_bounds(tr, b, rtol=1e-9)
    assert k == pytest.approx(k_star, rel=1e-7)
    assert peers.worst_ratio(scaled, b)[0] <= 1.0
    assert peers.worst_ratio(peers.time_scaled(tr, k * (1 - 1e-6)), b)[0] > 1.0


def test_minimal_scale_with_drag_is_tight():
    """With drag, the bisection's k is admissible and 0.1 % less is not; a fast start speeds up (k < 1)."""
    tr = _trajectory()
    b = peers.Bounds(speed_max=8.0, climb_max=2.0, descent_max=1.5, acc_max=3.0, drag=0.25, jerk_max=4.0,
                     wind=(1.0, -0.5, 0.0))
    k, scaled = peers.scale_to_bounds(tr, b, rtol=1e-8)
    assert peers.worst_ratio(scaled, b)[0] <= 1.0
    assert peers.worst_ratio(peers.time_scaled(tr, k * (1 - 1e-3)), b)[0] > 1.0
    slow = peers.time_scaled(tr, 10.0 * k)
    k2, _ = peers.scale_to_bounds(slow, b, rtol=1e-8)
    assert k2 == pytest.approx(0.1, rel=1e-6)


def test_sampled_and_exact_checks_agree():
    """1 kHz samples of a smooth trajectory find the same scale as the exact check to 1e-4."""
    tr = _trajectory()
    b = peers.Bounds(speed_max=3.0, climb_max=1.0, descent_max=1.0, acc_max=1.0, drag=0.25, jerk_max=0.5)
    t = tr.sample(1000.0)
    s = peers.SampledTrajectory(t, tr.evaluate(t, 1), tr.evaluate(t, 2), tr.evaluate(t, 3))
    k_exact, _ = peers.scale_to_bounds(tr, b)
    k_sampled, _ = peers.scale_to_bounds(s, b)
    assert k_sampled <= k_exact * (1 + 1e-6)
    assert k_sampled == pytest.approx(k_exact, rel=1e-4)


def test_leg_times_allocations():
    P = np.array([[0, 0, 0], [10, 0, 0], [10, 1, 0]], float)
    np.testing.assert_allclose(peers.leg_times(P, 5.0, acc=2.0, allocation="distance"), [2.0, 0.2])
    # 5 m/s at 2 m/s^2 needs v^2/a = 12.5 m to reach cruise and brake: neither leg does -> 2 sqrt(d/a)
    np.testing.assert_allclose(peers.leg_times(P, 5.0, acc=2.0), [2 * math.sqrt(5.0), 2 * math.sqrt(0.5)])
    with pytest.raises(ValueError, match="unknown time allocation"):
        peers.leg_times(P, 5.0, acc=2.0, allocation="x")


def test_batched_exact_peaks_match_polynomial_module():
    """The vectorised exact maxima equal PiecewisePolynomial's per-segment ones (1e-9 rel)."""
    tr = _trajectory(seed=11)
    b = peers.Bounds(speed_max=8.0, climb_max=2.0, descent_max=1.5, acc_max=3.0, drag=0.25, jerk_max=4.0,
                     wind=(0.5, 0.0, 0.0))
    p = peers._exact_peaks(tr, b)
    assert p["speed_h"] == pytest.approx(tr.norm_maxima({1: 1.0}, axes=(0, 1)).max, rel=1e-9)
    assert p["acc"] == pytest.approx(tr.acceleration_maxima(0.25, np.array([0.5, 0, 0])).max, rel=1e-9)
    assert p["jerk"] == pytest.approx(tr.jerk_maxima().max, rel=1e-9)
    vz_max, vz_min = tr.axis_extrema(1, 2)
    assert p["climb"] == pytest.approx(max(vz_max.max(), 0.0), rel=1e-9)
    assert p["descent"] == pytest.approx(max(-vz_min.min(), 0.0), rel=1e-9)
    # a lower-degree polynomial padded with zeros (a cubic in a quintic's slots) is handled
    cubic = np.array([[1.0, -3.0, 0.0, 1.0, 0.0, 0.0]])  # 1 - 3t + t^3: max on [0, 2] is 3 at t=2, local max 1 at 0
    assert peers.batched_poly_max(cubic, np.array([2.0]))[0] == pytest.approx(3.0)
    assert peers.batched_poly_max(-cubic, np.array([2.0]))[0] == pytest.approx(1.0)  # its min is -1 at t=1
