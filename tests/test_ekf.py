"""The error-state EKF (control/ekf.py) against known answers and its own consistency, on
kinematic flights (the true state written down, the sensors of sim/sensors/ sampling it; no
physics): a still vehicle, whose covariance converges to the Riccati solution of its sensors'
noise; a constant-rate turn, whose attitude error stays within its 3-sigma bound; and the
normalised estimation error squared within its chi-square band over seeded flights."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from longtake.control.ekf import GATE_CHI2, EkfParams, ErrorStateEkf, so3_exp, so3_log
from longtake.sim.sensors.suite import SensorsParams, SensorSuite
from longtake.sim.sensors.truth import Truth

T_S = 0.005


def still(t: float) -> Truth:
    return Truth(t, np.array([0.0, 0.0, 3.0]), np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3), 0.0)


def turn(t: float, omega: float = 0.5, radius: float = 5.0, h: float = 3.0) -> Truth:
    """A circle of ``radius`` at ``omega`` [rad/s], the nose along the path (yaw rate omega)."""
    c, s = math.cos(omega * t), math.sin(omega * t)
    return Truth(t, np.array([radius * c, radius * s, h]), np.array([-radius * omega * s, radius * omega * c, 0.0]),
                 so3_exp((0.0, 0.0, omega * t + math.pi / 2)), np.array([0.0, 0.0, omega]),
                 np.array([-radius * omega ** 2 * c, -radius * omega ** 2 * s, 0.0]), 0.0)


def fly(truth, duration_s: float, seed: int = 0, sensors: SensorsParams = SensorsParams(), ekf_params=None,
        each=None):
    """Sensors and filter over a kinematic flight; ``each(k, truth, ekf)`` after every step."""
    suite = SensorSuite(sensors, T_S, seed)
    ekf = ErrorStateEkf(ekf_params or EkfParams.from_sensors(sensors), T_S)
    s0 = truth(0.0)
    ekf.reset(s0.position, s0.velocity, s0.R_world_body)
    for k in range(int(round(duration_s / T_S)) + 1):
        s = truth(k * T_S)
        r = suite.step(k, s)
        if k > 0:
            ekf.predict(r.imu.gyro, r.imu.accel)
        ekf.fuse(r, 0.0)
        if each is not None:
            each(k, s, ekf)
    return ekf


def test_so3_exp_and_log_are_inverse():
    rng = np.random.default_rng(0)
    for _ in range(50):
        w = rng.normal(0, 1.0, 3)
        w *= min(1.0, 3.0 / np.linalg.norm(w))
        R = so3_exp(w)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(so3_log(R), w, atol=1e-9)
    np.testing.assert_allclose(so3_exp((0.0, 0.0, 1e-10)), np.eye(3), atol=1e-9)


def test_still_vehicle_height_covariance_converges_to_the_riccati_solution():
    """Still and level, the IMU and the range finder alone (no bias drift): the height error is
    a double integrator driven by the accelerometer's white noise and measured by the range
    finder every 10 steps. Its steady-state covariance is the discrete algebraic Riccati
    equation's solution for those two noises; the filter's converges to it (0.5 %)."""
    from scipy.linalg import solve_discrete_are

    imu = dataclasses.replace(SensorsParams().imu, gyro_turn_on_bias=0.0, accel_turn_on_bias=0.0,
                              gyro_random_walk=0.0, accel_random_walk=0.0)
    sensors = SensorsParams(imu=imu, gps=None, barometer=None, optical_flow=None)
    params = dataclasses.replace(EkfParams.from_sensors(sensors), gyro_bias0=1e-9, accel_bias0=1e-9)
    q, r = imu.accel_noise_density ** 2, params.range ** 2
    every = 10   # 20 Hz on the 200 Hz grid
    F = np.array([[1.0, T_S], [0.0, 1.0]])
    Q = np.diag([0.0, q * T_S])
    A, Qd = np.eye(2), np.zeros((2, 2))
    for _ in range(every):
        A, Qd = F @ A, F @ Qd @ F.T + Q
    prior = solve_discrete_are(A.T, np.array([[1.0], [0.0]]), Qd, np.array([[r]]))
    seen = {}

    def each(k, s, ekf):
        if k % every == every - 1:       # the step before a range reading: propagate one more
            P = ekf.P[np.ix_([2, 5], [2, 5])]
            seen[k + 1] = F @ P @ F.T + Q   # the prior the next reading meets
    fly(still, 30.0, sensors=sensors, ekf_params=params, each=each)
    P = seen[max(seen)]
    np.testing.assert_allclose(P, prior, rtol=5e-3)
    # in words: about 5 mm of height and 2.6 mm/s of climb rate from a 2 cm range finder
    assert math.sqrt(prior[0, 0]) == pytest.approx(0.0052, abs=3e-4)


def test_still_vehicle_errors_match_the_covariance():
    """All the sensors, 20 s still: the velocity converges to its steady state (its sigma changes
    under 2 % over the last 5 s; the tilt does not settle: still, it cannot be told apart from
    the accelerometer's bias), and the errors are of the size the covariance says."""
    sig, err = [], []

    def each(k, s, ekf):
        if k * T_S >= 10.0:
            sig.append(ekf.sigma()[:9])
            err.append(ekf.errors(s.position, s.velocity, s.R_world_body))
    ekf = fly(still, 20.0, each=each)
    sig, err = np.array(sig), np.array(err)
    n5 = int(5.0 / T_S)
    for i in (3, 4, 5):
        assert abs(sig[-1, i] / sig[-n5, i] - 1.0) < 0.02, i
    # errors well within their 3 sigma, and not far smaller than sigma (the filter not too shy)
    frac = np.mean(np.abs(err) <= 3.0 * sig, axis=0)
    assert np.all(frac >= 0.98), frac
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    assert np.all(rms <= 2.0 * sig.mean(axis=0)), (rms, sig.mean(axis=0))
    assert sum(ekf.rejected.values()) <= 0.01 * sum(ekf.fused.values())


def test_constant_rate_turn_attitude_error_stays_within_three_sigma():
    """A circle of 5 m at 0.5 rad/s (29 deg/s of yaw, 1.25 m/s^2 centripetal), 20 s: each axis of
    the attitude error within its 3-sigma bound at 99.5 % of the steps, the yaw within 3 deg (2.1
    measured: the gyro's turn-on bias, 0.5 deg/s, is learnt from the magnetometer) and within
    0.5 deg RMS over the last 10 s."""
    sig, err = [], []

    def each(k, s, ekf):
        sig.append(ekf.sigma()[6:9])
        err.append(ekf.errors(s.position, s.velocity, s.R_world_body)[6:9])
    fly(turn, 20.0, seed=3, each=each)
    sig, err = np.array(sig), np.array(err)
    assert np.all(np.mean(np.abs(err) <= 3.0 * sig, axis=0) >= 0.995)
    assert np.max(np.abs(err[:, 2])) < math.radians(3.0)
    assert np.sqrt(np.mean(err[len(err) // 2:, 2] ** 2)) < math.radians(0.5)


def test_nees_within_its_chi_square_band_over_seeded_flights():
    """Five seeded 10-second turns: the NEES of (p, v, theta), averaged over the flights at each
    step, within the two-sided 95 % band of chi^2(9 M) / M at 90 % of the steps or more (95 %
    for a perfectly consistent filter), and its mean within 25 % of 9."""
    from scipy.stats import chi2

    M = 5
    nees = []
    for seed in range(M):
        row = []
        fly(turn, 10.0, seed=seed, each=lambda k, s, ekf: row.append(ekf.nees(s.position, s.velocity,
                                                                              s.R_world_body)))
        nees.append(row)
    a = np.mean(nees, axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], 9 * M) / M
    assert np.mean((a >= lo) & (a <= hi)) >= 0.90
    assert abs(np.mean(a) / 9.0 - 1.0) < 0.25


def test_gate_rejects_an_outlier_and_the_filter_survives_a_gps_dropout():
    from longtake.sim.sensors.gps import GpsReading

    ekf = fly(still, 5.0)
    p = ekf.p.copy()
    n = ekf.rejected["gps"]
    ekf.fuse_gps(GpsReading(ekf.t, p + np.array([50.0, 0.0, 0.0]), np.zeros(3)))   # 50 m off
    # the position rejected (the velocity of the same reading, right, moves it by its correlation)
    assert ekf.rejected["gps"] == n + 1 and np.linalg.norm(ekf.p - p) < 0.01
    assert GATE_CHI2[1] == pytest.approx(10.828) and GATE_CHI2[3] == pytest.approx(16.266)
    # an outage of 20 s of the GPS from t = 2 s: the horizontal sigma grows, the error stays in it
    gps = dataclasses.replace(SensorsParams().gps, dropout_rate_hz=5.0, dropout_s=1000.0)
    errs = []
    ekf = fly(turn, 20.0, sensors=dataclasses.replace(SensorsParams(), gps=gps),
              each=lambda k, s, e: errs.append(np.abs(e.errors(s.position, s.velocity, s.R_world_body)[:2])
                                               <= 3.0 * e.sigma()[:2]))
    assert ekf.fused["gps"] == 0
    assert np.mean(errs) >= 0.99
