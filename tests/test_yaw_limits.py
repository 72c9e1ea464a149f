"""The vehicle's yaw limits (issue 26, part 3): the heading command limiter, the NMFC stage's
rate and acceleration limits, the tilt-first desired attitude, the scenario fields."""
from __future__ import annotations

import math

import numpy as np
import pytest

from longtake.angles import wrap_angle
from longtake.control.flight_controller import FlightController, FlightControllerParams, HeadingCommand, \
    TrajectoryReference
from longtake.control.nmfc import NMFCGains, NMFCYaw
from longtake.control.yaw_limits import HeadingLimiter, YawLimits, YawLimitsError
from longtake.errors import ScenarioError

T_S = 0.005
LIM = YawLimits()   # 100 deg/s, 1000 deg/s^2


def test_defaults_are_the_bebop_settings_and_validate():
    assert math.degrees(LIM.rate_max) == pytest.approx(100.0)
    assert math.degrees(LIM.acc_max) == pytest.approx(1000.0)
    assert YawLimits.from_deg(50.0, 200.0) == YawLimits(math.radians(50.0), math.radians(200.0))
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(YawLimitsError, match="rate_max"):
            YawLimits(rate_max=bad)
        with pytest.raises(YawLimitsError, match="acc_max"):
            YawLimits(acc_max=bad)
    with pytest.raises(YawLimitsError, match="positive"):
        HeadingLimiter(LIM, 0.0)


def _run_limiter(cmd, psi0=0.0, r0=0.0):
    lim = HeadingLimiter(LIM, T_S)
    lim.reset(psi0, r0)
    out = np.array([lim.step(*c) for c in cmd])
    return out


def test_a_command_within_the_limits_passes_bit_for_bit():
    t = np.arange(0.0, 10.0, T_S)
    # a turn at 0.3 rad/s with a 0.5 Hz swing on top: rate up to 46 deg/s, acceleration up to
    # 90 deg/s^2
    psi = 3.0 + 0.3 * t + 0.5 / math.pi * np.sin(math.pi * t)
    r = 0.5 * np.cos(math.pi * t) + 0.3
    r_dot = -0.5 * math.pi * np.sin(math.pi * t)
    cmd = np.stack([psi, r, r_dot], axis=1)
    out = _run_limiter(cmd, psi0=float(cmd[0, 0]), r0=float(cmd[0, 1]))
    assert np.array_equal(out, cmd)
    # the same command wrapped at +-pi: the same headings, the output kept continuous
    wrapped = cmd.copy()
    wrapped[:, 0] = wrap_angle(psi)
    out = _run_limiter(wrapped, psi0=float(cmd[0, 0]), r0=float(cmd[0, 1]))
    np.testing.assert_allclose(out[:, 0], psi, atol=1e-12)
    np.testing.assert_array_equal(out[:, 1:], cmd[:, 1:])


@pytest.mark.parametrize("jump", [math.radians(160.0), -math.pi / 2, 3.0 * math.pi])
def test_a_step_is_reached_within_the_rate_and_acceleration_limits(jump):
    n = 800
    cmd = np.zeros((n, 3))
    cmd[100:, 0] = jump
    lim = HeadingLimiter(LIM, T_S)
    lim.reset(0.0)
    out, limited = [], []
    for c in cmd:
        out.append(lim.step(*c))
        limited.append(lim.limited)
    out = np.array(out)
    np.testing.assert_array_equal(out[:100], cmd[:100])
    # the path: rate and acceleration within the limits at every step (1e-12 for rounding)
    assert np.max(np.abs(out[:, 1])) <= LIM.rate_max * (1 + 1e-12)
    assert np.max(np.abs(out[:, 2])) <= LIM.acc_max * (1 + 1e-12)
    assert np.max(np.abs(np.diff(out[:, 1]))) <= LIM.acc_max * T_S * (1 + 1e-9)
    assert np.max(np.abs(np.diff(out[:, 0]))) <= LIM.rate_max * T_S * (1 + 1e-9)
    # the shortest way round: |wrap(jump)| at 100 deg/s takes at least |wrap(jump)| / rate_max;
    # then the command again, the same heading (continuous: whole turns apart at most)
    e = abs(wrap_angle(jump))
    k_end = 100 + int(np.argmin(limited[100:]))
    assert not any(limited[k_end:])
    np.testing.assert_allclose(wrap_angle(out[k_end:, 0] - cmd[k_end:, 0]), 0.0, atol=1e-12)
    np.testing.assert_array_equal(out[k_end:, 1:], cmd[k_end:, 1:])
    assert abs(out[-1, 0] - math.copysign(e, wrap_angle(jump))) < 1e-9
    assert (k_end - 100) * T_S >= e / LIM.rate_max
    # and is at most 1.5 times slower than the time-optimal rest-to-rest turn (rate-limited)
    t_opt = e / LIM.rate_max + LIM.rate_max / LIM.acc_max
    assert (k_end - 100) * T_S <= 1.5 * t_opt + 0.05


def test_rates_and_accelerations_beyond_the_limits_are_clipped():
    cmd = np.tile([0.0, 1e6, -1e9], (50, 1))
    out = _run_limiter(cmd)
    assert np.max(np.abs(out[:, 1])) <= LIM.rate_max and np.max(np.abs(out[:, 2])) <= LIM.acc_max


def test_nmfc_within_the_limits_is_the_unlimited_law_bit_for_bit():
    a, b = NMFCYaw(NMFCGains(), T_S), NMFCYaw(NMFCGains(), T_S, limits=None)
    rng = np.random.default_rng(3)
    for _ in range(500):
        ref = (rng.normal(0, 0.01), rng.normal(0, 0.3), rng.normal(0, 1.0))
        meas = (ref[0] + rng.normal(0, 0.002), ref[1] + rng.normal(0, 0.05))
        assert a.step(*ref, *meas) == b.step(*ref, *meas)
        assert not a.limited


def _rigid_yaw(nmfc, psi_ref, n, sub=10):
    """I_zz r_dot = tau on a rigid axis from rest at 0; (psi, r, acc) per step."""
    psi = r = 0.0
    h = T_S / sub
    out = []
    for _ in range(n):
        tau = nmfc.step(psi_ref, 0.0, 0.0, psi, r)
        acc = tau / nmfc.gains.i_zz
        out.append((psi, r, acc))
        for _ in range(sub):
            psi += h * r + 0.5 * h * h * acc
            r += h * acc
    return np.array(out)


def test_nmfc_turns_a_90_degree_error_at_the_rate_limit_and_settles():
    """The unlimited law asks 6.3 N m (1,900 rad/s^2) for a 90-degree error; limited, the axis
    turns at 100 deg/s (10 % overshoot at most) with at most 1000 deg/s^2, then settles on the
    reference."""
    n = 600
    unlimited = NMFCYaw(NMFCGains(), T_S, limits=None)
    assert abs(unlimited.step(math.pi / 2, 0.0, 0.0, 0.0, 0.0)) > 6.0
    out = _rigid_yaw(NMFCYaw(NMFCGains(), T_S), math.pi / 2, n)
    assert np.max(np.abs(out[:, 2])) <= LIM.acc_max * (1 + 1e-12)
    assert np.max(out[:, 1]) <= 1.1 * LIM.rate_max
    assert np.max(out[:, 1]) >= 0.95 * LIM.rate_max
    assert abs(out[-1, 0] - math.pi / 2) < 1e-3 and abs(out[-1, 1]) < 1e-2
    assert np.max(out[:, 0]) < math.pi / 2 + math.radians(5.0)    # overshoot under 5 deg


def test_desired_attitude_keeps_its_heading_near_the_measured_yaw():
    """A heading command 160 deg off: the tilt torques are those of a command 30 deg off
    (yaw_error_max); within 30 deg the command is used as it is."""
    from types import SimpleNamespace

    fc = FlightController(FlightControllerParams())
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(0.1), -math.sin(0.1)], [0.0, math.sin(0.1), math.cos(0.1)]])
    state = SimpleNamespace(position=np.array([0.0, 0.0, 1.0]), velocity=np.zeros(3), omega_body=np.zeros(3),
                            R_world_body=tilt)
    ref = TrajectoryReference.hold((0.0, 0.0, 1.0))

    def torque(psi):
        fc.reset()
        fc.step(state, ref, HeadingCommand(psi, 0.0, 0.0, 0.0))
        return np.array(fc.torque), fc.R_des

    far, R_far = torque(math.radians(160.0))
    clip, R_clip = torque(math.radians(30.0))
    np.testing.assert_array_equal(far, clip)
    np.testing.assert_array_equal(R_far, R_clip)
    near, _ = torque(math.radians(20.0))
    unclipped = FlightController(FlightControllerParams(yaw_error_max=None))
    unclipped.step(state, ref, HeadingCommand(math.radians(20.0), 0.0, 0.0, 0.0))
    np.testing.assert_array_equal(near, unclipped.torque)
    # the roll restoring torque of the 10 cm tilt survives the far command (not sign-flipped)
    unclipped.reset()
    unclipped.step(state, ref, HeadingCommand(math.radians(160.0), 0.0, 0.0, 0.0))
    assert far[0] < 0.0 and unclipped.torque[0] > far[0] * 0.2
    with pytest.raises(ValueError, match="yaw_error_max"):
        FlightControllerParams(yaw_error_max=0.0)


def test_scenario_fields(tmp_path):
    from longtake.scenario import load_scenario

    base = (tmp_path / "s.yaml")
    text = ("name: s\nwaypoints:\n  - {name: A, position: [0, 0, 2], type: stop, heading_deg: 0}\n"
            "  - {name: B, position: [5, 0, 2], type: stop, speed: 2.0}\n")
    base.write_text(text)
    assert load_scenario(base).sim.yaw_limits == YawLimits()
    base.write_text(text + "sim: {yaw_rate_max_deg_s: 40, yaw_acc_max_deg_s2: 300}\n")
    assert load_scenario(base).sim.yaw_limits == YawLimits.from_deg(40.0, 300.0)
    for bad, field in (("yaw_rate_max_deg_s: 0", "sim.yaw_rate_max_deg_s"),
                       ("yaw_acc_max_deg_s2: fast", "sim.yaw_acc_max_deg_s2")):
        base.write_text(text + f"sim: {{{bad}}}\n")
        with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
            load_scenario(base)
