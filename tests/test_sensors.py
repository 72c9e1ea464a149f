"""Sensor noise: its statistics, its determinism, and a noisy flight that still tracks."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from longtake.sim.sensors import NoisySensor, SensorNoise, perturb_attitude
from longtake.sim.vehicle import VehicleState


def _state(rng):
    R = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    q = Rotation.from_matrix(R).as_quat()  # x, y, z, w
    return VehicleState(1.0, rng.normal(size=3), rng.normal(size=3), np.r_[q[3], q[:3]], rng.normal(size=3), R)


def test_attitude_perturbation_matches_scipy():
    """R exp([w]x) in the body frame, for any angle (up to 3 rad), against scipy's rotations."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        s = _state(rng)
        w = rng.normal(size=3) * rng.uniform(0, 3)
        q, R = perturb_attitude(s.quat_wxyz, w)
        np.testing.assert_allclose(R, s.R_world_body @ Rotation.from_rotvec(w).as_matrix(), atol=1e-12)
        x = Rotation.from_matrix(R).as_quat()
        ref = np.r_[x[3], x[:3]]
        ref = ref if ref[0] >= 0 else -ref
        np.testing.assert_allclose(q, ref, atol=1e-12)


def test_noise_statistics_and_determinism():
    """20,000 draws: zero mean and the stated standard deviation per axis within 3 % (the
    standard error of a standard deviation over n draws is 1/sqrt(2n) = 0.5 %); the attitude
    error angle has RMS sigma * sqrt(3)."""
    rng = np.random.default_rng(1)
    s = _state(rng)
    noise = SensorNoise(position=0.02, velocity=0.05, attitude=0.01, rate=0.003)
    sensor = NoisySensor(noise, seed=7)
    n = 20_000
    draws = [sensor.measure(s) for _ in range(n)]
    dp = np.array([d.position - s.position for d in draws])
    dv = np.array([d.velocity - s.velocity for d in draws])
    dw = np.array([d.omega_body - s.omega_body for d in draws])
    for arr, sigma in ((dp, 0.02), (dv, 0.05), (dw, 0.003)):
        np.testing.assert_allclose(arr.std(axis=0), sigma, rtol=0.03)
        assert np.all(np.abs(arr.mean(axis=0)) < 4 * sigma / np.sqrt(n))
    ang = np.array([Rotation.from_matrix(s.R_world_body.T @ d.R_world_body).magnitude() for d in draws])
    assert np.sqrt(np.mean(ang**2)) == pytest.approx(0.01 * np.sqrt(3), rel=0.03)
    # the quaternion and the matrix of a measurement agree
    d = draws[0]
    x = Rotation.from_matrix(d.R_world_body).as_quat()
    assert abs(abs(np.dot(d.quat_wxyz, np.r_[x[3], x[:3]])) - 1) < 1e-12
    # same seed, same noise; reset restarts it
    again = NoisySensor(noise, seed=7)
    assert np.array_equal(again.measure(s).position, draws[0].position)
    sensor.reset()
    assert np.array_equal(sensor.measure(s).velocity, draws[0].velocity)
    assert not np.array_equal(NoisySensor(noise, seed=8).measure(s).position, draws[0].position)


def test_zero_noise_is_the_true_state():
    s = _state(np.random.default_rng(2))
    m = NoisySensor(SensorNoise(), seed=0).measure(s)
    for a, b in zip(m, s):
        assert np.array_equal(np.asarray(a), np.asarray(b))


def test_noisy_flight_tracks_and_is_reproducible(tmp_path):
    """The outdoor flight with 5 cm / 0.1 m/s / 0.5 deg / 2 deg/s sensor noise (5x the scenario's):
    tracking degrades but stays within 10 cm RMS; the same seed gives the same flight."""
    from pathlib import Path

    from longtake.run import RunOptions, run_scenario
    from longtake.scenario import load_scenario

    text = (Path(__file__).resolve().parents[1] / "scenarios" / "outdoor_flight.yaml").read_text()
    text = text.replace("{position_m: 0.01, velocity_m_s: 0.02, attitude_deg: 0.1, rate_deg_s: 0.3}",
                        "{position_m: 0.05, velocity_m_s: 0.1, attitude_deg: 0.5, rate_deg_s: 2.0}")
    assert "position_m: 0.05" in text
    f = tmp_path / "noisy.yaml"
    f.write_text(text)
    scn = load_scenario(f)
    opts = RunOptions(video=False, plots=False, progress=False, max_duration_s=10.0)
    quiet = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "outdoor_flight.yaml")
    m0 = run_scenario(quiet, tmp_path / "q", opts).metrics["flight"]
    m1 = run_scenario(scn, tmp_path / "a", opts).metrics["flight"]
    m2 = run_scenario(scn, tmp_path / "b", opts).metrics["flight"]
    assert m0["tracking_rms_m"] < m1["tracking_rms_m"] < 0.10
    assert m1["tracking_rms_m"] == m2["tracking_rms_m"]
    assert m1["yaw_tracking_rms_deg"] > m0["yaw_tracking_rms_deg"]


@pytest.mark.parametrize("noise, field", [
    ("{position_m: -0.1}", "sim.sensor_noise.position_m"),
    ("{attitude: 0.1}", "sim.sensor_noise"),
])
def test_bad_sensor_noise_is_a_one_line_error(noise, field):
    from pathlib import Path

    from longtake.errors import ScenarioError
    from longtake.scenario import parse_scenario

    text = (Path(__file__).resolve().parents[1] / "scenarios" / "orbit_short.yaml").read_text()
    with pytest.raises(ScenarioError) as e:
        parse_scenario(text + f"sim: {{sensor_noise: {noise}}}\n", file="x.yaml")
    msg = str(e.value)
    assert msg.startswith(f"x.yaml: {field}") and "\n" not in msg
