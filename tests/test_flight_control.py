"""The cascaded flight controller: mixer, attitude, position loop, closed-loop tracking (issue #3)."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import dataclasses  # noqa: E402
import math  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from longtake.control.attitude import AttitudeGains, attitude_error, attitude_torque  # noqa: E402
from longtake.control.flight_controller import (FlightController, FlightControllerParams,  # noqa: E402
                                                HeadingCommand)
from longtake.control.mixer import MixerParams, allocation_matrix, mix, wrench  # noqa: E402
from longtake.control.position import (PositionGains, body_rate_feedforward,  # noqa: E402
                                       desired_attitude)
from longtake.flight.loop import FlightLoop, HeadingSchedule, SampledReference, demo_trajectory  # noqa: E402
from longtake.sim.vehicle import Vehicle, VehicleParams  # noqa: E402
from longtake.sim.wind import Wind, WindParams  # noqa: E402

MP = MixerParams()


class _Hold:
    """A constant-position 'trajectory' with the PiecewisePolynomial evaluate interface."""

    def __init__(self, position, duration):
        self.position, self.duration = np.asarray(position, float), float(duration)

    def evaluate(self, t, derivative=0):
        t = np.asarray(t, float)
        out = np.zeros(t.shape + (3,))
        if derivative == 0:
            out[...] = self.position
        return out


def _fly(model, traj, *, wind=WindParams(), wind_estimate=(0, 0, 0), params=None, heading=None,
         extra_s=2.0):
    v = Vehicle(model, mujoco.MjData(model), VehicleParams(drag=0.25), Wind(wind))
    heading = heading or (lambda t: HeadingCommand(0.0))
    loop = FlightLoop(v, FlightController(params or FlightControllerParams()), wind_estimate=wind_estimate,
                      reference=SampledReference(traj, 0.005, traj.duration + extra_s),
                      hooks=[HeadingSchedule(heading)])
    loop.reset(traj.evaluate(0.0))
    return loop.fly(traj.duration + extra_s)


# ---------------------------------------------------------------------------------- mixer
def test_mixer_is_exact_when_feasible():
    A = allocation_matrix(MP)
    rng = np.random.default_rng(0)
    for _ in range(50):
        T = rng.uniform(0.5, 2.5, 4)
        w = A @ T
        np.testing.assert_allclose(mix(w[0], w[1:], MP), T, atol=1e-12)
    np.testing.assert_allclose(wrench(mix(4.9, (0.01, -0.02, 0.003), MP), MP), [4.9, 0.01, -0.02, 0.003],
                               atol=1e-12)


def test_mixer_saturation_reduces_yaw_first():
    # Feasible collective and roll, impossible yaw: roll and collective kept exactly, yaw as large
    # as the rotor range allows (one rotor at a bound), same sign.
    f, tx, tz = 6.0, 0.05, 0.2
    T = mix(f, (tx, 0.0, tz), MP)
    w = wrench(T, MP)
    np.testing.assert_allclose(w[:3], [f, tx, 0.0], atol=1e-12)
    assert 0.0 < w[3] < tz
    assert np.isclose(T.min(), MP.thrust_min) or np.isclose(T.max(), MP.thrust_max)
    assert np.all((T >= 0) & (T <= MP.thrust_max))


def test_mixer_saturation_scales_roll_pitch_after_yaw():
    # Roll/pitch alone beyond the range: yaw dropped, roll/pitch scaled keeping their direction,
    # collective kept.
    f, tx, ty, tz = 6.0, 0.5, -0.3, 0.05
    T = mix(f, (tx, ty, tz), MP)
    w = wrench(T, MP)
    assert w[0] == pytest.approx(f)
    assert w[3] == pytest.approx(0.0, abs=1e-12)
    s = w[1] / tx
    assert 0.0 < s < 1.0 and w[2] / ty == pytest.approx(s)
    assert np.all((T >= -1e-12) & (T <= MP.thrust_max + 1e-12))


def test_mixer_clips_impossible_collective():
    T = mix(20.0, (0.0, 0.0, 0.0), MP)
    np.testing.assert_allclose(T, MP.thrust_max)
    T = mix(-1.0, (0.01, 0.0, 0.0), MP)
    assert np.all(T >= 0.0)


def test_mixer_params_validate():
    with pytest.raises(ValueError, match="thrust_max"):
        MixerParams(thrust_max=0.0)
    with pytest.raises(ValueError, match="singular"):
        MixerParams(rotor_xy=((0.1, 0.1),) * 4)


# ------------------------------------------------------------------------------- attitude
def _rot(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_attitude_error_and_restoring_torque():
    Rd = _rot([0.3, -0.2, 1.0], 0.7)
    b1, b2, b3 = Rd[:, 0].tolist(), Rd[:, 1].tolist(), Rd[:, 2].tolist()
    e, _ = attitude_error(Rd.tolist(), b1, b2, b3)
    np.testing.assert_allclose(e, 0.0, atol=1e-15)
    # A small rotation by angle phi about body axis n: e_R = sin(phi) n (the vee of the skew part).
    phi, n = 0.1, np.array([1.0, 0.0, 0.0])
    R = Rd @ _rot(n, phi)
    e, _ = attitude_error(R.tolist(), b1, b2, b3)
    np.testing.assert_allclose(e, math.sin(phi) * n, atol=1e-12)
    J = (1.92e-3, 1.85e-3, 3.34e-3)
    g = AttitudeGains()
    tau = attitude_torque(R.tolist(), (0, 0, 0), b1, b2, b3, (0, 0, 0), (0, 0, 0), g, J)
    np.testing.assert_allclose(tau, [-J[0] * g.k_R[0] * math.sin(phi), 0, 0], atol=1e-12)
    tau = attitude_torque(R.tolist(), (0, 0, 0), b1, b2, b3, (0, 0, 0), (0, 0, 0), g, J, tau_z=0.004)
    assert tau[2] == 0.004


def test_desired_attitude_follows_force_and_heading():
    F = [1.0, -2.0, 6.0]
    b1, b2, b3, fn = desired_attitude(F, 0.9)
    Rd = np.array([b1, b2, b3]).T
    np.testing.assert_allclose(Rd.T @ Rd, np.eye(3), atol=1e-12)
    assert np.linalg.det(Rd) == pytest.approx(1.0)
    np.testing.assert_allclose(np.array(b3) * fn, F)
    # b1 lies in the vertical plane of the heading: its horizontal part points along psi,
    # whatever the tilt (the camera's neutral axis is the body x axis).
    assert math.atan2(b1[1], b1[0]) == pytest.approx(0.9, abs=1e-12)
    assert b1[0] * -math.sin(0.9) + b1[1] * math.cos(0.9) == pytest.approx(0.0, abs=1e-12)


def test_jerk_feedforward_matches_the_derivative_of_the_desired_attitude():
    """Known answer: along a trajectory, p, q from the jerk equal the body rates of R_d(t)
    obtained by differencing (R_d^T dR_d/dt)^vee numerically."""
    traj = demo_trajectory(4.0)
    m, g, lam, psi_rate = 0.5, 9.81, 0.25, 0.3

    def Rd_at(t):
        a, v = traj.evaluate(t, 2), traj.evaluate(t, 1)
        F = m * (a + lam * v + np.array([0, 0, g]))
        b1, b2, b3, fn = desired_attitude(F.tolist(), 0.1 + psi_rate * t)
        return np.array([b1, b2, b3]).T, F

    for t in (1.0, 4.3, 7.7, 12.2):
        h = 1e-5
        R0, F = Rd_at(t)
        W = R0.T @ (Rd_at(t + h)[0] - Rd_at(t - h)[0]) / (2 * h)
        omega_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
        jf = (traj.evaluate(t, 3) + lam * traj.evaluate(t, 2)).tolist()
        b1, b2, b3 = R0[:, 0].tolist(), R0[:, 1].tolist(), R0[:, 2].tolist()
        p, q, r, _ = body_rate_feedforward(b1, b2, b3, float(np.linalg.norm(F)), m, jf, psi_rate)
        np.testing.assert_allclose([p, q], omega_fd[:2], atol=2e-6)
        assert abs(p) + abs(q) > 1e-3          # the trajectory really turns here


def test_gains_validate():
    with pytest.raises(ValueError, match="unstable"):
        PositionGains(kp=1.0, kd=1.0, ki=2.0)
    with pytest.raises(ValueError, match="kp"):
        PositionGains(kp=-1.0)
    with pytest.raises(ValueError, match="mass"):
        FlightControllerParams(mass=0.0)


# ---------------------------------------------------------------------------- closed loop
def test_hover_holds_position_within_1_cm_for_10_s(world):
    log = _fly(world, _Hold([3.0, -2.0, 2.5], 10.0), heading=lambda t: HeadingCommand(1.2), extra_s=0.0)
    assert log.t[-1] == pytest.approx(10.0)
    assert log.position_error.max() < 0.01
    settled = log.t >= 3.0                   # it started at yaw 0 and turned to 1.2 rad
    assert np.max(np.abs(log.yaw[settled] - 1.2)) < math.radians(0.5)


def test_min_jerk_trajectory_tracked_within_5_cm_rms_in_still_air(world):
    traj = demo_trajectory(4.0)
    vmax = traj.speed_maxima().max
    assert 3.0 <= vmax <= 5.0 and traj.n_segments >= 4
    log = _fly(world, traj)
    speed = np.linalg.norm(log.velocity, axis=1)
    assert speed.max() > 3.5                 # it really flew at speed
    assert log.tracking_rms() <= 0.05
    assert log.position_error.max() <= 0.10


def test_min_jerk_trajectory_tracked_within_20_cm_rms_in_wind_and_gusts(world):
    traj = demo_trajectory(4.0)
    wind = WindParams(mean=(3.0, 0.0, 0.0), intensity=1.0, time_constant=2.0, seed=3)
    # The controller knows the mean wind (an estimate), not the gusts.
    log = _fly(world, traj, wind=wind, wind_estimate=wind.mean)
    assert np.std(log.wind[:, 0]) > 0.3
    assert log.tracking_rms() <= 0.20
    # Without any wind estimate the integral action takes the mean drag up.
    log_blind = _fly(world, traj, wind=wind)
    assert log_blind.tracking_rms() <= 0.20


@pytest.mark.parametrize("mass_factor", [0.9, 1.1])
def test_ten_percent_mass_error_is_absorbed(world, mass_factor):
    traj = demo_trajectory(4.0)
    params = FlightControllerParams(mass=0.5 * mass_factor)
    log = _fly(world, traj, params=params, extra_s=6.0)
    assert log.tracking_rms() <= 0.05
    assert log.position_error.max() <= 0.15
    assert log.position_error[-1] <= 0.005                        # settled at the end
    # The integral is what absorbs it: without it the weight error stays as a steady offset
    # of about (delta m / m) g / kp_z.
    no_i = dataclasses.replace(params, position=PositionGains(ki=0.0))
    log_p = _fly(world, traj, params=no_i, extra_s=6.0)
    expected = abs(1 - 1 / mass_factor) * 9.81 / PositionGains().kp[2]
    assert abs(log_p.position[-1, 2] - log_p.ref_position[-1, 2]) == pytest.approx(expected, rel=0.15)


def test_heading_ramp_and_yaw_torque_override(world):
    rate = math.radians(60.0)
    log = _fly(world, _Hold([0.0, 0.0, 3.0], 4.0), heading=lambda t: HeadingCommand(rate * t, r=rate), extra_s=0.0)
    yaw = np.unwrap(log.yaw)
    late = log.t > 1.0
    np.testing.assert_allclose(yaw[late], rate * log.t[late], atol=math.radians(1.0))
    # tau_z override: a constant yaw torque gives r(t) = tau t / Jzz (no yaw feedback).
    tau = 2e-4
    log = _fly(world, _Hold([0.0, 0.0, 3.0], 4.0), heading=lambda t: HeadingCommand(0.0, tau_z=tau), extra_s=0.0)
    k = np.searchsorted(log.t, 1.0)
    assert log.omega[k, 2] == pytest.approx(tau * log.t[k] / 3.34e-3, rel=0.05)


def test_planned_scenario_trajectory_is_tracked(world):
    """The planner's minimum-jerk trajectory of a scenario:
    RMS <= 5 cm in still air, <= 20 cm in a 3 m/s wind with 1 m/s gusts."""
    from longtake.planning import plan_trajectory
    from longtake.scenario import load_scenario

    root = os.path.join(os.path.dirname(__file__), "..", "scenarios", "example2.yaml")
    plan = load_scenario(root).plan
    traj = plan_trajectory(plan).trajectory
    assert traj.speed_maxima().max >= 3.0
    params = FlightControllerParams(drag=plan.limits.drag)
    log = _fly(world, traj, params=params, extra_s=0.0)
    assert log.tracking_rms() <= 0.05
    wind = WindParams(mean=(3.0, 0.0, 0.0), intensity=1.0, time_constant=2.0, seed=5)
    log = _fly(world, traj, params=params, wind=wind, wind_estimate=wind.mean, extra_s=0.0)
    assert log.tracking_rms() <= 0.20
