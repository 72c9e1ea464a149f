"""The one closed flight loop: flight controller at T_S, physics at its fixed step, hooks, a record.

Every flight goes through :class:`FlightLoop`: ``longtake run`` (:mod:`longtake.run`), the dm_env
environment (:mod:`longtake.env`), the tests and the benchmarks. One control step ``k`` at
``t = k T_S`` has dm_control's shape (``control.Environment.step``: ``task.before_step(action)``,
``physics.step(n_sub_steps)``, ``task.after_step()``):

``before_step()``
    a :class:`Step` is made: the grid time ``t``, the true state, ``measured`` (the true state
    until a sensor hook replaces it) and the trajectory reference ``loop.reference(t)``. Each hook's
    ``before_step(step)`` runs in order and fills what it owns: sensors the measured state, the
    heading chain ``heading_ref`` (psi, r, r_dot), the yaw stage the heading command, the camera
    the frame; the recorder (always last) writes the row. Then the flight controller computes the
    rotor thrusts from the measured state and they are applied.
``physics_step()``
    the vehicle advances ``T_S / physics step`` physics steps (checked to divide exactly, as
    dm_control's ``compute_n_steps`` does) with drag and wind.
``after_step()``
    the true state is read back and each hook's ``after_step(step)`` runs.

:meth:`FlightLoop.finish` closes a flight: the hooks see one last row (``step.final``: no command
follows it) and are closed. :meth:`FlightLoop.fly` is ``n`` such steps and ``finish``. A fault
(:class:`~longtake.sim.errors.FlightError`) closes the hooks as failed and carries the record
of the rows flown (row ``k`` is the last: the fault happened during its physics step).

The reference is an object (``loop.reference``, any callable ``t -> TrajectoryReference``), so a
hook may swap it mid-flight (online re-planning); the wind the controller believes is the loop's
``wind_estimate`` (a wind observer belongs with the controller, not in the pipeline).
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from longtake.control.flight_controller import FlightController, HeadingCommand, TrajectoryReference
from longtake.flight.record import FlightRecord, FlightRecorder
from longtake.flight.step import Hook, Step
from longtake.sim.errors import FlightError, RateError
from longtake.sim.rates import compute_n_steps
from longtake.sim.vehicle import Vehicle, VehicleState

__all__ = ["HeadingSchedule", "FlightLoop", "FlightLoopError", "SampledReference", "demo_trajectory",
           "DEMO_WAYPOINTS"]


class HeadingSchedule(Hook):
    """Heading command as a function of time: ``heading_fn(t) -> HeadingCommand`` (tests, benches)."""

    def __init__(self, heading_fn: Callable[[float], HeadingCommand]) -> None:
        self.heading_fn = heading_fn

    def before_step(self, step: Step) -> None:
        h = self.heading_fn(step.t)
        step.heading = h
        step.heading_ref = (h.psi, h.r, h.r_dot)


class FlightLoop:
    """``reset(...)``, then ``fly(duration_s)`` or, step by step, ``before_step()``,
    ``physics_step()``, ``after_step()`` and, at the end, ``finish()``.

    Args:
        vehicle: the simulated vehicle.
        controller: the flight controller (its ``params.dt`` must equal ``control_dt``).
        control_dt: T_S [s], a whole multiple of the physics step.
        wind_estimate: the wind the controller believes (3,) [m/s] (default: none known).
        reference: the trajectory reference, ``reference(t) -> TrajectoryReference`` (replaceable
            between steps as ``loop.reference``); default: hover where the vehicle was reset.
        hooks: run in this order at every step (sensors, heading, camera, ...).
        recorder: the flight recorder, run after the hooks (default: a :class:`FlightRecorder`).

    Raises:
        RateError: T_S is not a whole multiple of the physics step, or differs from the
            controller's period.
    """

    def __init__(self, vehicle: Vehicle, controller: FlightController, *, control_dt: float = 0.005,
                 wind_estimate=(0.0, 0.0, 0.0), reference: Callable[[float], TrajectoryReference] | None = None,
                 hooks=(), recorder: FlightRecorder | None = None) -> None:
        self.vehicle = vehicle
        self.controller = controller
        self.control_dt = float(control_dt)
        self.n_physics = compute_n_steps(self.control_dt, vehicle.dt)
        if abs(controller.params.dt - self.control_dt) > 1e-12:
            raise RateError(f"the controller's dt {controller.params.dt!r} s differs from the loop's "
                            f"control_dt {self.control_dt!r} s")
        self.wind_estimate = np.asarray(wind_estimate, dtype=float).reshape(3)
        self.reference = reference
        self.recorder = recorder if recorder is not None else FlightRecorder()
        self.hooks: list[Hook] = [*hooks, self.recorder]
        self.state: VehicleState = vehicle.state()
        self.last_command = np.zeros(4)
        self.k = 0
        self.step_now: Step | None = None
        self._open = False

    # ------------------------------------------------------------------ flight
    def reset(self, position=(0.0, 0.0, 1.0), yaw: float = 0.0, velocity=(0.0, 0.0, 0.0)) -> VehicleState:
        """Reset vehicle (level, motors at hover), wind, controller and hooks; return the state."""
        self.state = self.vehicle.reset(position, yaw, velocity)
        self.controller.reset()
        self.last_command = np.full(4, self.vehicle.hover_thrust)
        if self.reference is None:
            self.reference = _Hold(self.state.position)
        self.k = 0
        self.step_now = None
        for h in self.hooks:
            h.reset(self)
        self._open = True
        return self.state

    @property
    def time(self) -> float:
        """Grid time of the next row, ``k T_S`` [s]."""
        return self.k * self.control_dt

    def _row(self, final: bool) -> Step:
        s = self.state
        step = Step(self.k, self.k * self.control_dt, s, s, self.reference(self.k * self.control_dt), final)
        self.step_now = step
        for h in self.hooks:
            h.before_step(step)
        return step

    def before_step(self) -> Step:
        """Row ``k``: the hooks fill the step, the flight controller's thrusts are applied."""
        step = self._row(False)
        if step.heading is None:
            raise FlightLoopError("no hook set a heading command (add a heading chain or a HeadingSchedule)")
        measured = step.measured
        u = self.controller.step(measured, step.reference, step.heading, self.wind_estimate)
        self.last_command = u
        step.rotor_cmd = u
        self.vehicle.apply(u)
        return step

    def physics_step(self) -> None:
        """``n_physics`` physics steps with drag and wind (raises FlightError on a fault)."""
        self.vehicle.step(self.n_physics)

    def after_step(self) -> VehicleState:
        """Read the new true state back, advance ``k``, run the hooks' ``after_step``."""
        step = self.step_now
        self.state = self.vehicle.state()
        self.k += 1
        for h in self.hooks:
            h.after_step(step)
        return self.state

    def step(self) -> VehicleState:
        """One control step (before_step, physics_step, after_step); returns the true state."""
        self.before_step()
        self.physics_step()
        return self.after_step()

    def finish(self) -> FlightRecord:
        """The last row (``step.final``: the hooks record it, no command follows), then close."""
        self._row(True)
        self.close(failed=False)
        return self.record

    def close(self, failed: bool) -> None:
        """Close the hooks once (video finalised, or aborted when ``failed``)."""
        if not self._open:
            return
        self._open = False
        errors = []
        for h in self.hooks:
            try:
                h.close(failed)
            except Exception as exc:  # close every hook; report the first problem
                errors.append(exc)
        if errors and not failed:
            raise errors[0]

    @property
    def record(self) -> FlightRecord:
        """The rows recorded so far."""
        return self.recorder.record()

    def fly(self, duration_s: float | None = None, *, n_steps: int | None = None) -> FlightRecord:
        """Fly from the current state for ``duration_s`` [s] (rounded up to whole control steps)
        or ``n_steps`` steps; returns the record of the ``n + 1`` rows (the last one ``final``).

        Raises:
            FlightError: a fault; ``.log`` holds the record of the rows flown (the fault happened
                during the last row's physics step).
        """
        if n_steps is None:
            n_steps = int(math.ceil(float(duration_s) / self.control_dt - 1e-9))
        try:
            for _ in range(n_steps):
                self.before_step()
                self.physics_step()
                self.after_step()
            return self.finish()
        except FlightError as err:
            self.close(failed=True)
            err.log = self.record
            raise
        except BaseException:
            self.close(failed=True)
            raise


class FlightLoopError(RuntimeError):
    """The loop was set up wrongly (a programming error, not a user's)."""


class _Hold:
    def __init__(self, position) -> None:
        self._ref = TrajectoryReference.hold(np.array(position, dtype=float))

    def __call__(self, t: float) -> TrajectoryReference:
        return self._ref


class SampledReference:
    """A trajectory reference tabulated on the T_S grid: ``reference(t) -> TrajectoryReference``.

    p, v, a, j of a trajectory with ``evaluate(t, derivative)`` (e.g.
    :class:`~longtake.planning.PiecewisePolynomial`) are evaluated once, vectorised, on
    ``k * control_dt`` for ``k = 0 .. ceil(duration_s / control_dt) + 1``; a time on the grid
    (within 1e-6 s of a step) is looked up, any other time is evaluated exactly. Beyond the end
    the trajectory holds its end.
    """

    def __init__(self, trajectory, control_dt: float, duration_s: float | None = None) -> None:
        T = float(trajectory.duration if duration_s is None else duration_s)
        self.trajectory = trajectory
        self.control_dt = float(control_dt)
        n = int(math.ceil(T / control_dt - 1e-9)) + 2
        grid = np.arange(n) * control_dt
        tabs = [np.asarray(trajectory.evaluate(grid, k), dtype=float) for k in range(4)]
        self._refs = [TrajectoryReference(tabs[0][i], tabs[1][i], tabs[2][i], tabs[3][i]) for i in range(n)]

    def __call__(self, t: float) -> TrajectoryReference:
        k = int(round(t / self.control_dt))
        if 0 <= k < len(self._refs) and abs(t - k * self.control_dt) < 1e-6:
            return self._refs[k]
        return TrajectoryReference.from_trajectory(self.trajectory, t)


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
