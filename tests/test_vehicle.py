"""The simulator: rates, drag and wind, state read-out, determinism, faults (issue #3)."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import math  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from longtake.control.flight_controller import (FlightController, HeadingCommand,  # noqa: E402
                                                TrajectoryReference)
from longtake.flight.loop import FlightLoop, HeadingSchedule, SampledReference, demo_trajectory  # noqa: E402
from longtake.flight.step import Hook  # noqa: E402
from longtake.sim.errors import FlightError, RateError  # noqa: E402
from longtake.sim.rates import compute_n_steps  # noqa: E402
from longtake.sim.vehicle import Vehicle, VehicleParams  # noqa: E402
from longtake.sim.wind import Wind, WindParams  # noqa: E402
from longtake.sim.world import VEHICLE_XML, build_world  # noqa: E402


@pytest.fixture(scope="module")
def world():
    return build_world(seed=1)


def _vehicle(model, wind=None, params=None):
    return Vehicle(model, mujoco.MjData(model), params or VehicleParams(), Wind(wind or WindParams()))


# ---------------------------------------------------------------------------------- rates
def test_rates_divide_or_raise():
    assert compute_n_steps(0.005, 0.001) == 5
    assert compute_n_steps(0.1, 0.005) == 20          # T_MPC over T_S
    assert compute_n_steps(1 / 25, 0.001) == 40       # 25 fps video over physics
    assert compute_n_steps(0.003, 0.0015) == 2
    with pytest.raises(RateError, match="not a whole multiple"):
        compute_n_steps(1 / 30, 0.005)                # 30 fps does not divide T_S = 5 ms
    with pytest.raises(RateError, match="not a whole multiple"):
        compute_n_steps(0.0055, 0.001)
    with pytest.raises(RateError, match="positive"):
        compute_n_steps(0.005, 0.0)
    with pytest.raises(RateError):
        compute_n_steps(0.0005, 0.001)                # slower period shorter than the step


def test_flight_loop_checks_its_rates(world):
    v = _vehicle(world)
    with pytest.raises(RateError):
        FlightLoop(v, FlightController(), control_dt=0.0055)
    with pytest.raises(RateError, match="controller's dt"):
        FlightLoop(v, FlightController(), control_dt=0.01)


# ---------------------------------------------------------------------------- drag, wind
@pytest.mark.parametrize("source", ["world_actuators", "xfrc_applied"])
def test_drag_decays_velocity_exponentially(world, source):
    """Known answer: hover thrust, v0 horizontal, still air -> v(t) = v0 exp(-lambda t)."""
    model = world if source == "world_actuators" else mujoco.MjModel.from_xml_path(str(VEHICLE_XML))
    v = _vehicle(model, params=VehicleParams(drag=0.25, check_contact=False))
    assert v.drag_by_actuators == (source == "world_actuators")
    v.reset((0, 0, 5), 0.3, velocity=(2.0, -1.0, 0.0))
    v.step(2000)
    s = v.state()
    # Euler integration at 1 ms: relative error about lambda*h/2 over the run, far below 1e-3.
    np.testing.assert_allclose(s.velocity[:2], np.array([2.0, -1.0]) * math.exp(-0.25 * 2.0), rtol=1e-3)
    assert abs(s.velocity[2]) < 1e-9


@pytest.mark.parametrize("source", ["world_actuators", "xfrc_applied"])
def test_mean_wind_drives_the_vehicle_to_its_speed(world, source):
    """Known answer: at rest in a 3 m/s wind: v(t) = v_w (1 - exp(-lambda t))."""
    model = world if source == "world_actuators" else mujoco.MjModel.from_xml_path(str(VEHICLE_XML))
    v = _vehicle(model, wind=WindParams(mean=(3.0, 0.0, 0.0)), params=VehicleParams(drag=0.25))
    v.reset((0, 0, 5))
    for _ in range(400):
        v.step(5)
    np.testing.assert_allclose(v.state().velocity, [3.0 * (1 - math.exp(-0.5)), 0, 0], rtol=1e-3, atol=1e-9)
    np.testing.assert_allclose(v.wind_velocity, [3, 0, 0])


def test_gusts_have_the_stated_statistics_and_are_seeded():
    p = WindParams(mean=(3.0, -1.0, 0.0), intensity=(1.0, 0.5, 0.2), time_constant=2.0, seed=11)
    w = Wind(p)
    dt, n = 0.05, 200_000
    xs = np.array([w.step(dt).copy() for _ in range(n)])
    np.testing.assert_allclose(xs.mean(axis=0), p.mean, atol=0.08)
    # 200k samples, correlation time 40 samples: the std estimate is good to a few percent.
    np.testing.assert_allclose(xs.std(axis=0), [1.0, 0.5, 0.2], rtol=0.06)
    g = xs[:, 0] - 3.0
    lag = int(round(2.0 / dt))
    rho = np.corrcoef(g[:-lag], g[lag:])[0, 1]
    assert rho == pytest.approx(math.exp(-1.0), abs=0.05)   # first-order: exp(-lag/tau)
    w2 = Wind(p)
    ys = np.array([w2.step(dt).copy() for _ in range(1000)])
    assert np.array_equal(xs[:1000], ys)
    w2.reset()
    assert np.array_equal(np.array([w2.step(dt).copy() for _ in range(10)]), xs[:10])
    other = Wind(WindParams(mean=p.mean, intensity=p.intensity, time_constant=2.0, seed=12))
    assert not np.array_equal(np.array([other.step(dt).copy() for _ in range(10)]), xs[:10])


def test_wind_params_validate():
    with pytest.raises(ValueError, match="intensity"):
        WindParams(intensity=-1.0)
    with pytest.raises(ValueError, match="time_constant"):
        WindParams(intensity=1.0, time_constant=0.0)
    with pytest.raises(ValueError, match="mean"):
        WindParams(mean=(1.0, 2.0))


# ------------------------------------------------------------------------------ read-out
def test_state_read_out_frames(world):
    v = _vehicle(world)
    s = v.reset((1.0, 2.0, 3.0), yaw=0.8)
    np.testing.assert_allclose(s.position, [1, 2, 3])
    np.testing.assert_allclose(s.quat_wxyz, [math.cos(0.4), 0, 0, math.sin(0.4)])
    np.testing.assert_allclose(s.R_world_body[:, 0], [math.cos(0.8), math.sin(0.8), 0], atol=1e-12)
    v.data.qvel[3:6] = [0.1, 0.2, 0.3]                     # body rates p, q, r
    v.data.qvel[0:3] = [1.0, 0.0, 0.0]                     # world velocity
    mujoco.mj_forward(v.model, v.data)
    s = v.state()
    np.testing.assert_allclose(s.omega_body, v.data.sensor("gyro").data)
    np.testing.assert_allclose(s.velocity, [1, 0, 0])
    # the state is a copy: stepping does not change it
    p = s.position.copy()
    v.step(5)
    np.testing.assert_array_equal(s.position, p)


def _seeded_run(model):
    traj = demo_trajectory(4.0)
    wind = WindParams(mean=(3.0, 0.0, 0.0), intensity=1.0, time_constant=1.5, seed=7)
    loop = FlightLoop(_vehicle(model, wind), FlightController(), wind_estimate=wind.mean,
                      reference=SampledReference(traj, 0.005), hooks=[HeadingSchedule(lambda t: HeadingCommand(0.2))])
    loop.reset(traj.evaluate(0.0))
    return loop.fly(6.0)


def test_two_seeded_runs_are_bit_identical(world):
    a, b = _seeded_run(world), _seeded_run(build_world(seed=1))
    for name in ("t", "position", "velocity", "quat", "omega", "rotor_cmd", "wind"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert np.std(a.wind[:, 0]) > 0.1         # the gusts were really on


# --------------------------------------------------------------------------------- faults
class _After(Hook):
    """Calls ``fn(k, loop)`` after the physics step of row k (to disturb the flight)."""

    def __init__(self, fn):
        self.fn = fn

    def reset(self, loop):
        self.loop = loop

    def after_step(self, step):
        self.fn(step.k, self.loop)


def _loop(model, z=5.0, reference=None, disturb=None):
    hooks = [HeadingSchedule(lambda t: HeadingCommand(0.0))] + ([_After(disturb)] if disturb else [])
    loop = FlightLoop(_vehicle(model), FlightController(), reference=reference, hooks=hooks)
    loop.reset((0.0, 0.0, z))
    return loop


def _assert_fault(err, kind, t_min, t_max):
    e = err.value
    assert e.kind == kind
    assert t_min <= e.t <= t_max
    msg = str(e)
    assert f"t = {e.t:.3f} s" in msg and "position (" in msg
    log = e.log
    assert log is not None and 2 <= len(log) and np.all(np.diff(log.t) > 0)
    # the record ends with the row whose physics step faulted, one control step before the fault
    assert log.t[-1] + 0.005 == pytest.approx(e.t)
    assert np.all(np.isfinite(log.position))
    if kind != "nan":
        assert np.linalg.norm(log.position[-1] - e.position) < 0.05
    return e


def test_nan_state_raises_with_when_and_where(world):
    hold = TrajectoryReference.hold([0.0, 0.0, 5.0])

    def poison(k, lp):
        if k == 100:
            lp.vehicle.data.qvel[4] = np.nan

    loop = _loop(world, reference=lambda t: hold, disturb=poison)
    with pytest.raises(FlightError) as err:
        loop.fly(2.0)
    e = _assert_fault(err, "nan", 0.5, 0.52)
    assert "not finite" in str(e)
    assert len(e.log) == 102          # rows 0..101: the physics step of row 101 met the NaN


def test_ground_contact_raises_with_when_and_where(world):
    below = TrajectoryReference.hold([0.0, 0.0, -1.0])     # asked to fly into the ground
    loop = _loop(world, z=1.0, reference=lambda t: below)
    with pytest.raises(FlightError) as err:
        loop.fly(5.0)
    e = _assert_fault(err, "contact", 0.2, 3.0)
    assert "'hull'" in str(e) and "'ground'" in str(e)
    assert e.position[2] < 0.1


def test_flip_beyond_90_deg_raises(world):
    hold = TrajectoryReference.hold([0.0, 0.0, 20.0])

    def kick(k, lp):
        if k == 20:
            lp.vehicle.data.qvel[3] = 60.0                 # 60 rad/s roll: beyond recovery in time

    loop = _loop(world, z=20.0, reference=lambda t: hold, disturb=kick)
    with pytest.raises(FlightError) as err:
        loop.fly(2.0)
    e = _assert_fault(err, "flip", 0.1, 0.2)
    assert "beyond the limit 90.0 deg" in str(e)


def test_contact_with_a_building_is_a_crash():
    m = build_world(n_buildings=1, seed=2)
    b = m.geom("building_0")
    start = b.pos + np.array([0.0, 0.0, b.size[2] + 1.0])   # 1 m above the roof
    loop = _loop(m, reference=lambda t: TrajectoryReference.hold(b.pos))
    loop.reset(start)
    with pytest.raises(FlightError) as err:
        loop.fly(5.0)
    assert err.value.kind == "contact" and "'building_0'" in str(err.value)
