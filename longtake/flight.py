"""The closed flight loop: controller at T_S, physics at its fixed step, a flight log.

Loop shape (dm_control's before_step / physics.step / after_step): at each control step the
controller reads the true state, its rotor thrusts are applied, and the vehicle advances
``T_S / physics step`` physics steps (checked to divide exactly) with drag and wind; faults
raise :class:`~longtake.sim.errors.FlightError` with the partial log attached.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from longtake.control.flight_controller import FlightController, HeadingCommand, TrajectoryReference
from longtake.sim.errors import FlightError, RateError
from longtake.sim.rates import compute_n_steps
from longtake.sim.vehicle import Vehicle, VehicleState

__all__ = ["FlightLog", "FlightLoop", "sampled_reference", "demo_trajectory", "DEMO_WAYPOINTS"]


@dataclass
class FlightLog:
    """One row per control step, at its start (world ENU, SI units).

    t (N,) [s]; position, velocity (N, 3); quat (N, 4) w, x, y, z; omega (N, 3) body p, q, r
    [rad/s]; ref_position, ref_velocity (N, 3); heading_ref (N,) [rad]; rotor_cmd (N, 4) [N]
    (the command applied from that row's time on; the last row's is NaN); wind (N, 3) [m/s].
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    quat: np.ndarray
    omega: np.ndarray
    ref_position: np.ndarray
    ref_velocity: np.ndarray
    heading_ref: np.ndarray
    rotor_cmd: np.ndarray
    wind: np.ndarray

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def position_error(self) -> np.ndarray:
        """Position error norm ||p - p_ref|| per row [m]."""
        return np.linalg.norm(self.position - self.ref_position, axis=1)

    def tracking_rms(self, t_from: float = -math.inf) -> float:
        """RMS of the position error over rows with ``t >= t_from`` [m]."""
        e = self.position_error[self.t >= t_from]
        return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")

    @property
    def yaw(self) -> np.ndarray:
        """Heading of the body x axis about +z [rad]."""
        w, x, y, z = self.quat.T
        return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


class FlightLoop:
    """``reset(...)``, then ``step(ref, heading) -> VehicleState`` (one control step) or ``fly``.

    Args:
        vehicle: the simulated vehicle.
        controller: the flight controller (its ``params.dt`` must equal ``control_dt``).
        control_dt: T_S [s], a whole multiple of the physics step.
        wind_estimate: the wind the controller believes (3,) [m/s] (default: none known).
    """

    def __init__(self, vehicle: Vehicle, controller: FlightController, *, control_dt: float = 0.005,
                 wind_estimate=(0.0, 0.0, 0.0)) -> None:
        self.vehicle = vehicle
        self.controller = controller
        self.control_dt = float(control_dt)
        self.n_physics = compute_n_steps(self.control_dt, vehicle.dt)
        if abs(controller.params.dt - self.control_dt) > 1e-12:
            raise RateError(f"the controller's dt {controller.params.dt!r} s differs from the loop's "
                            f"control_dt {self.control_dt!r} s")
        self.wind_estimate = np.asarray(wind_estimate, dtype=float).reshape(3)
        self.state: VehicleState = vehicle.state()
        self.last_command = np.zeros(4)

    def reset(self, position=(0.0, 0.0, 1.0), yaw: float = 0.0, velocity=(0.0, 0.0, 0.0)) -> VehicleState:
        """Reset vehicle (level, motors at hover), wind and controller; return the state."""
        self.state = self.vehicle.reset(position, yaw, velocity)
        self.controller.reset()
        self.last_command = np.full(4, self.vehicle.hover_thrust)
        return self.state

    def step(self, ref: TrajectoryReference, heading: HeadingCommand, v_wind_est=None,
             measured: VehicleState | None = None) -> VehicleState:
        """One control step: command from the current state (or ``measured``, the state as the
        sensors see it, when given), then ``n_physics`` physics steps; returns the true state.

        Raises:
            FlightError: the flight diverged or crashed during this step.
        """
        u = self.controller.step(self.state if measured is None else measured, ref, heading,
                                 self.wind_estimate if v_wind_est is None else v_wind_est)
        self.last_command = u
        self.vehicle.apply(u)
        self.vehicle.step(self.n_physics)
        self.state = self.vehicle.state()
        return self.state

    def fly(self, reference_fn: Callable[[float], TrajectoryReference],
            heading_fn: Callable[[float], HeadingCommand], duration_s: float,
            callback: Callable[[int, VehicleState, "FlightLoop"], None] | None = None) -> FlightLog:
        """Fly from the current state for ``duration_s`` [s] (rounded up to whole control steps).

        ``reference_fn(t)``, ``heading_fn(t)`` are called with the time at the start of each
        control step; ``callback(k, state, loop)`` after step ``k``. On a fault the
        :class:`FlightError` is raised with ``.log`` holding the rows logged so far (the last
        one being the state at the fault).
        """
        n = int(math.ceil(duration_s / self.control_dt - 1e-9))
        # Rows are gathered in lists (cheap appends) and stacked once at the end.
        states: list[VehicleState] = []
        refs: list[TrajectoryReference] = []
        psis: list[float] = []
        cmds: list = []
        winds: list = []
        vehicle = self.vehicle
        s = self.state
        try:
            for k in range(n):
                ref = reference_fn(s.t)
                heading = heading_fn(s.t)
                states.append(s)
                refs.append(ref)
                psis.append(heading.psi)
                winds.append(vehicle._v_wind.tolist())
                s = self.step(ref, heading)
                cmds.append(self.last_command)
                if callback is not None:
                    callback(k, s, self)
            ref = reference_fn(s.t)
            states.append(s)
            refs.append(ref)
            psis.append(heading_fn(s.t).psi)
            winds.append(vehicle._v_wind.tolist())
            cmds.append(np.full(4, np.nan))
        except FlightError as err:
            # The state at the fault (as the vehicle holds it) closes the partial log.
            if len(cmds) < len(states):
                cmds.append(self.last_command)
            states.append(vehicle.state())
            refs.append(refs[-1] if refs else TrajectoryReference.hold(np.full(3, np.nan)))
            psis.append(psis[-1] if psis else np.nan)
            winds.append(vehicle._v_wind.tolist())
            cmds.append(np.full(4, np.nan))
            err.log = _stack(states, refs, psis, cmds, winds)
            raise
        return _stack(states, refs, psis, cmds, winds)


def _stack(states, refs, psis, cmds, winds) -> FlightLog:
    return FlightLog(
        t=np.array([s.t for s in states]),
        position=np.array([s.position for s in states]).reshape(-1, 3),
        velocity=np.array([s.velocity for s in states]).reshape(-1, 3),
        quat=np.array([s.quat_wxyz for s in states]).reshape(-1, 4),
        omega=np.array([s.omega_body for s in states]).reshape(-1, 3),
        ref_position=np.array([r.p for r in refs], dtype=float).reshape(-1, 3),
        ref_velocity=np.array([r.v for r in refs], dtype=float).reshape(-1, 3),
        heading_ref=np.array(psis, dtype=float),
        rotor_cmd=np.array(cmds, dtype=float).reshape(-1, 4),
        wind=np.array(winds, dtype=float).reshape(-1, 3),
    )


def sampled_reference(trajectory, control_dt: float, duration_s: float | None = None
                      ) -> Callable[[float], TrajectoryReference]:
    """``reference_fn`` for :meth:`FlightLoop.fly` from a trajectory with ``evaluate(t, derivative)``
    (e.g. :class:`~longtake.planning.PiecewisePolynomial`): p, v, a, j are evaluated once,
    vectorised, on the grid ``k * control_dt``; a time on the grid (within 1e-6 of a step) is
    looked up, any other time is evaluated exactly. Beyond the end the trajectory holds its end.
    """
    T = float(trajectory.duration if duration_s is None else duration_s)
    n = int(math.ceil(T / control_dt - 1e-9)) + 2
    grid = np.arange(n) * control_dt
    tabs = [np.asarray(trajectory.evaluate(grid, k), dtype=float) for k in range(4)]
    refs = [TrajectoryReference(tabs[0][i], tabs[1][i], tabs[2][i], tabs[3][i]) for i in range(n)]

    def reference_fn(t: float) -> TrajectoryReference:
        k = int(round(t / control_dt))
        if 0 <= k < n and abs(t - k * control_dt) < 1e-6:
            return refs[k]
        return TrajectoryReference.from_trajectory(trajectory, t)

    return reference_fn


DEMO_WAYPOINTS = ((0.0, 0.0, 2.0), (15.0, 0.0, 4.0), (25.0, 5.0, 5.0), (30.0, 20.0, 5.0), (20.0, 30.0, 3.0))


def demo_trajectory(speed: float = 4.0, waypoints=DEMO_WAYPOINTS, end_factor: float = 1.875):
    """A handcrafted C2 multi-segment reference for tests and benchmarks (not the planner's).

    Quintic Hermite segments through ``waypoints`` [m]: stopped at both ends; at interior
    waypoints the velocity is ``speed`` [m/s] along the chord of its neighbours and the
    acceleration is zero. Interior segments last ``length / speed``, the first and last
    ``end_factor`` times longer (1.875 is the peak-to-mean speed ratio of a rest-to-rest quintic).
    Returns a :class:`~longtake.planning.PiecewisePolynomial`.
    """
    from longtake.planning.polynomial import PiecewisePolynomial, quintic_hermite

    P = np.asarray(waypoints, dtype=float)
    n = len(P)
    V = np.zeros_like(P)
    for i in range(1, n - 1):
        d = P[i + 1] - P[i - 1]
        V[i] = speed * d / np.linalg.norm(d)
    z = np.zeros(3)
    durations, coeffs = [], []
    for i in range(n - 1):
        T = float(np.linalg.norm(P[i + 1] - P[i])) / speed
        if i == 0 or i == n - 2:
            T *= end_factor if n > 2 else 1.0
        durations.append(T)
        coeffs.append(quintic_hermite(P[i], V[i], z, P[i + 1], V[i + 1], z, T))
    return PiecewisePolynomial(np.array(durations), np.array(coeffs))
