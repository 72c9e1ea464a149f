"""One control step of the flight loop as its hooks see it: :class:`Step`, the typed blackboard
the hooks of a step fill in turn, and :class:`Hook`, the shape every part of the loop has
(:mod:`longtake.flight.loop` runs them; :mod:`longtake.flight.hooks` and
:mod:`longtake.flight.record` implement them)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from longtake.control.flight_controller import HeadingCommand, TrajectoryReference
from longtake.sim.vehicle import VehicleState

__all__ = ["Step", "Hook"]


@dataclass(eq=False, slots=True)
class Step:
    """What the hooks of one control step share (the loop's typed blackboard).

    k: control step index; t: its grid time ``k T_S`` [s]; state: the true vehicle state at its
    start; measured: the state as the controllers see it (the true state unless a sensor hook
    replaces it); reference: the trajectory reference at ``t``; heading_ref: the camera heading
    reference (psi [rad], r [rad/s], r_dot [rad/s^2]) a heading hook produced (the chain's
    oversampled virtual output z_S, Eq. (7)); heading: the command the flight controller gets
    (psi, r, r_dot and the NMFC yaw torque); yaw: the measured yaw the yaw stage used [rad]
    (unwrapped near psi); final: the last row of a flight (no command, no physics step follows);
    rotor_cmd: the thrusts commanded for this step [N] (4,), set before the physics step;
    camera: the rendered camera's pose (:class:`~longtake.sim.camera.CameraPose`) a camera model
    hook produced (None: the ideal camera, rebuilt from the record when scored).
    """

    k: int
    t: float
    state: VehicleState
    measured: VehicleState
    reference: TrajectoryReference
    final: bool = False
    heading_ref: tuple[float, float, float] | None = None
    heading: HeadingCommand | None = None
    yaw: float = math.nan
    rotor_cmd: np.ndarray | None = field(default=None, repr=False)
    camera: object | None = field(default=None, repr=False)


class Hook:
    """A part of the loop with the controller shape: ``reset(loop)``, ``before_step(step)``,
    ``after_step(step)``, ``close(failed)``; every method defaults to doing nothing."""

    def reset(self, loop) -> None:
        """Start of a flight (after the vehicle was reset); ``loop``: the
        :class:`~longtake.flight.loop.FlightLoop` flying it."""

    def before_step(self, step: Step) -> None:
        """Row ``step.k``: read or fill the step before the flight controller runs."""

    def after_step(self, step: Step) -> None:
        """After the physics step of ``step`` (``loop.state`` is the new state)."""

    def close(self, failed: bool) -> None:
        """End of a flight (``failed``: it stopped on a fault or an exception)."""
