"""The sensor models of sim/sensors/ (issue 26, part 1): noise and bias statistics, rates,
latency, correlation, dropouts and ranges of validity, each against its stated parameters."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from longtake.sim.errors import RateError
from longtake.sim.sensors.barometer import Barometer, BarometerParams
from longtake.sim.sensors.gps import Gps, GpsParams
from longtake.sim.sensors.imu import GRAVITY, Imu, ImuParams
from longtake.sim.sensors.magnetometer import Magnetometer, MagnetometerParams
from longtake.sim.sensors.optical_flow import OpticalFlow, OpticalFlowParams
from longtake.sim.sensors.range_finder import RangeFinder, RangeFinderParams
from longtake.sim.sensors.suite import SensorsParams, SensorSuite
from longtake.sim.sensors.truth import Truth

T_S = 0.005


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def truth(t=0.0, z=3.0, v=(0.0, 0.0, 0.0), R=None, omega=(0.0, 0.0, 0.0), acc=(0.0, 0.0, 0.0)):
    return Truth(t, np.array([1.0, 2.0, z]), np.array(v, float), np.eye(3) if R is None else R, np.array(omega, float),
                 np.array(acc, float), 0.0)


def test_imu_noise_density_turn_on_bias_and_gravity():
    p = dataclasses.replace(ImuParams(), gyro_random_walk=0.0, accel_random_walk=0.0)
    imu = Imu(p, T_S, seed=1)
    s = truth(omega=(0.1, 0.0, 0.0))
    x = np.array([np.concatenate([(r := imu.sample(s)).gyro, r.accel]) for _ in range(20000)])
    b = imu.bias
    # mean: the true rate, the specific force (+g up in a level body), plus the turn-on bias
    np.testing.assert_allclose(x.mean(0), np.array([0.1, 0, 0, 0, 0, -GRAVITY[2]]) + b, atol=3e-4)
    # spread: density / sqrt(dt) (5 %)
    np.testing.assert_allclose(x.std(0)[:3], p.gyro_noise_density / math.sqrt(T_S), rtol=0.05)
    np.testing.assert_allclose(x.std(0)[3:], p.accel_noise_density / math.sqrt(T_S), rtol=0.05)
    # the turn-on bias over seeds has its stated spread (15 %: 300 draws)
    B = np.array([Imu(ImuParams(), T_S, seed=k).bias for k in range(300)])
    assert B[:, :3].std() == pytest.approx(p.gyro_turn_on_bias, rel=0.15)
    assert B[:, 3:].std() == pytest.approx(p.accel_turn_on_bias, rel=0.15)
    # a tilted body: gravity turns with it
    f = Imu(dataclasses.replace(p, accel_noise_density=0.0, accel_turn_on_bias=0.0), T_S).sample(
        truth(R=_rot_x(0.3))).accel
    np.testing.assert_allclose(f, _rot_x(0.3).T @ -GRAVITY, atol=1e-12)


def test_imu_bias_random_walk_grows_as_sqrt_time():
    p = dataclasses.replace(ImuParams(), gyro_turn_on_bias=0.0, accel_turn_on_bias=0.0)
    n, T = 150, 300                        # 150 seeds, 1.5 s each
    ends = []
    for seed in range(n):
        imu = Imu(p, T_S, seed)
        for _ in range(T):
            imu.sample(truth())
        ends.append(imu.bias.copy())
    ends = np.array(ends)
    t = T * T_S
    assert ends[:, :3].std() == pytest.approx(p.gyro_random_walk * math.sqrt(t), rel=0.1)
    assert ends[:, 3:].std() == pytest.approx(p.accel_random_walk * math.sqrt(t), rel=0.1)
    assert abs(ends.mean()) < 0.2 * ends.std()


def test_gps_rate_latency_and_correlated_error():
    p = GpsParams()
    gps = Gps(p, seed=2)
    got = []
    for k in range(int(10.0 / T_S)):
        t = k * T_S
        if k % round(1.0 / (p.rate_hz * T_S)) == 0:
            gps.sample(truth(t))
        got += [(t, r) for r in gps.deliver(t)]
    assert len(got) == 50                                   # 5 Hz, the one of 9.8 s delivered at 9.92 s
    for t_deliver, r in got:
        assert t_deliver - r.t == pytest.approx(p.latency_s, abs=T_S)
    # the error: stationary sigma (horizontal 1 m, vertical 2 m) and correlation exp(-dt/tau)
    E = []
    for seed in range(40):
        g = Gps(p, seed)
        e = []
        for k in range(1500):                               # 300 s at 5 Hz
            g.sample(truth(k / p.rate_hz))
            e.append(g.error.copy())
        E.append(e)
    E = np.array(E)
    np.testing.assert_allclose(E.reshape(-1, 3).std(0), [p.sigma_h_m, p.sigma_h_m, p.sigma_v_m], rtol=0.15)
    lag = int(p.correlation_s * p.rate_hz)                  # one correlation time
    x = E[:, :-lag, 0].ravel()
    y = E[:, lag:, 0].ravel()
    assert np.corrcoef(x, y)[0, 1] == pytest.approx(math.exp(-1.0), abs=0.1)


def test_gps_dropouts():
    p = GpsParams(dropout_rate_hz=0.1, dropout_s=2.0)
    gps = Gps(p, seed=4)
    n = 5 * 2000                                            # 2000 s at 5 Hz
    for k in range(n):
        gps.sample(truth(k / p.rate_hz))
    # a fraction r d / (1 + r d) of the time is out (0.167)
    frac = gps.dropped / n
    assert frac == pytest.approx(0.2 / 1.2, abs=0.04)
    with pytest.raises(ValueError, match="dropout_rate_hz"):
        GpsParams(dropout_rate_hz=10.0)


def test_barometer_noise_and_drift():
    p = BarometerParams()
    z = []
    for seed in range(60):
        b = Barometer(p, seed)
        z.append([b.sample(truth(k / p.rate_hz)).altitude - 3.0 for k in range(int(40 * p.rate_hz))])
        z[-1].append(b.drift)
    z = np.array(z)
    assert z[:, :-1].std() == pytest.approx(math.hypot(p.noise_m, p.drift_m_sqrt_s * math.sqrt(20.0)), rel=0.15)
    # after 40 s the drift has spread as drift * sqrt(40 s)
    assert z[:, -1].std() == pytest.approx(p.drift_m_sqrt_s * math.sqrt(40.0), rel=0.25)


def test_magnetometer_reads_the_field_in_the_body_frame():
    p = dataclasses.replace(MagnetometerParams(), noise_gauss=0.0)
    R = _rot_x(0.4)
    np.testing.assert_allclose(Magnetometer(p).sample(truth(R=R)).field, R.T @ np.array(p.field_world), atol=1e-12)
    with pytest.raises(ValueError, match="field_world"):
        MagnetometerParams(field_world=(0.0, 0.0, -0.5))


def test_range_finder_and_optical_flow_valid_below_their_range():
    rf = RangeFinder(dataclasses.replace(RangeFinderParams(), noise_m=0.0))
    assert rf.sample(truth(z=3.0)).distance == pytest.approx(3.0)
    assert rf.sample(truth(z=3.0, R=_rot_x(0.3))).distance == pytest.approx(3.0 / math.cos(0.3))
    assert rf.sample(truth(z=9.0)) is None                    # beyond 8 m
    assert rf.sample(truth(z=3.0, R=_rot_x(0.7))) is None     # tilted 40 deg: echo lost
    of = OpticalFlow(dataclasses.replace(OpticalFlowParams(), noise_rad_s=0.0))
    np.testing.assert_allclose(of.sample(truth(z=2.0, v=(1.0, -0.5, 0.3))).flow, [0.5, -0.25])
    assert of.sample(truth(z=6.0, v=(1.0, 0.0, 0.0))) is None  # above 5 m
    with pytest.raises(ValueError, match="min_m < max_m"):
        RangeFinderParams(min_m=9.0)


def test_suite_rates_checked_and_seeded():
    suite = SensorSuite(SensorsParams(), T_S, seed=7)
    counts = dict.fromkeys(("gps", "baro", "mag", "range", "flow"), 0)
    first = []
    for k in range(200):                                    # 1 s
        r = suite.step(k, truth(k * T_S))
        first.append(r.imu.gyro.copy())
        counts["gps"] += len(r.gps)
        for key in ("baro", "mag", "range", "flow"):
            counts[key] += getattr(r, key) is not None
    assert counts == {"gps": 5, "baro": 25, "mag": 50, "range": 20, "flow": 25}
    suite.reset()
    again = [suite.step(k, truth(k * T_S)).imu.gyro for k in range(200)]
    np.testing.assert_array_equal(first, again)               # the same draws after a reset
    other = SensorSuite(SensorsParams(), T_S, seed=8).step(0, truth()).imu.gyro
    assert not np.array_equal(other, first[0])
    bad = dataclasses.replace(SensorsParams(), gps=GpsParams(rate_hz=3.0))
    with pytest.raises(RateError, match=r"sim\.sensors\.gps\.rate_hz"):
        SensorSuite(bad, T_S)
    with pytest.raises(RateError, match="imu"):
        SensorSuite(dataclasses.replace(SensorsParams(), imu=ImuParams(rate_hz=100.0)), T_S)
    with pytest.raises(ValueError, match="noise_m"):
        BarometerParams(noise_m=-1.0)
