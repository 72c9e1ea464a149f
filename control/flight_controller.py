"""The cascaded flight controller: position loop -> geometric attitude -> mixer -> rotor thrusts.

One ``step`` per control period T_S: the position loop (:mod:`.position`) turns the trajectory
reference (p, v, a, j) into a desired force and body-rate feedforward; the heading command
(the reference heading, or the NMFC stage's yaw torque, Sec. IV-A) closes the yaw channel of the
attitude law (:mod:`.attitude`); the mixer (:mod:`.mixer`) allocates rotor thrusts.

Tilt before heading: the desired attitude is built at a heading at most ``yaw_error_max`` from
the measured yaw (the commanded one when it is that close, bit for bit). Lee's attitude error
for a yaw offset theta and a tilt error delta is e_R,xy = ((1 + cos theta) delta - sin theta
delta^perp) / 2: at 90 deg the roll/pitch stiffness halves and turns by 45 deg, near 180 deg it
vanishes, and a heading step of that size left the vehicle without tilt control. PX4's
attitude controller keeps the same priority (the reduced, tilt-only attitude first, the yaw
added with a lower weight: AttitudeControl.cpp, MC_YAW_WEIGHT); here the yaw channel is the
NMFC stage's torque, so the heading only needs to stay close.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from longtake.angles import wrap_angle

from .attitude import AttitudeGains, attitude_torque
from .mixer import MixerParams, mix
from .position import PositionController, PositionGains, body_rate_feedforward, desired_attitude
from .wind_observer import WindObserver, WindObserverParams

__all__ = ["TrajectoryReference", "HeadingCommand", "FlightControllerParams", "FlightController"]


@dataclass(frozen=True)
class TrajectoryReference:
    """Reference at one instant, world ENU: position p [m], velocity v [m/s], acceleration a
    [m/s^2], jerk j [m/s^3] (each (3,))."""

    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray

    @staticmethod
    def hold(position) -> "TrajectoryReference":
        """Hover at ``position`` [m]: zero velocity, acceleration and jerk."""
        z = np.zeros(3)
        return TrajectoryReference(np.asarray(position, dtype=float), z, z, z)

    @staticmethod
    def from_trajectory(traj, t: float) -> "TrajectoryReference":
        """Sample a trajectory with ``evaluate(t, derivative)`` (e.g. PiecewisePolynomial) at ``t`` [s]."""
        return TrajectoryReference(*(np.asarray(traj.evaluate(t, k), dtype=float).reshape(3) for k in range(4)))


@dataclass(frozen=True)
class HeadingCommand:
    """Heading command: psi [rad] (yaw about +z from +x), its rate r [rad/s] and acceleration
    r_dot [rad/s^2]; tau_z [N m] overrides the yaw torque when given (NMFC stage)."""

    psi: float
    r: float = 0.0
    r_dot: float = 0.0
    tau_z: float | None = None


@dataclass(frozen=True)
class FlightControllerParams:
    """What the controller believes and how it is tuned.

    mass [kg], inertia (Jxx, Jyy, Jzz) [kg m^2], drag lambda [1/s], gravity [m/s^2],
    dt: control period T_S [s]; mixer: rotor layout, yaw moment coefficient [m], thrust range [N];
    position, attitude: gains; wind_observer_s: time constant [s] of the online wind estimate
    (:class:`~longtake.control.wind_observer.WindObserver`), None: the wind is given to ``step``;
    yaw_error_max: the largest heading offset [rad] of the desired attitude from the measured
    yaw (module docstring; None: the commanded heading as it is).
    """

    mass: float = 0.5
    inertia: tuple = (1.92e-3, 1.85e-3, 3.34e-3)
    drag: float = 0.25
    gravity: float = 9.81
    dt: float = 0.005
    mixer: MixerParams = field(default_factory=MixerParams)
    position: PositionGains = field(default_factory=PositionGains)
    attitude: AttitudeGains = field(default_factory=AttitudeGains)
    wind_observer_s: float | None = None
    yaw_error_max: float | None = math.radians(30.0)

    def __post_init__(self) -> None:
        if not (self.mass > 0 and math.isfinite(self.mass)):
            raise ValueError(f"FlightControllerParams.mass must be > 0 [kg], got {self.mass!r}")
        J = tuple(float(x) for x in self.inertia)
        if len(J) != 3 or any(not (x > 0) for x in J):
            raise ValueError(f"FlightControllerParams.inertia must be three values > 0 [kg m^2], got {self.inertia!r}")
        object.__setattr__(self, "inertia", J)
        if not (self.drag >= 0):
            raise ValueError(f"FlightControllerParams.drag must be >= 0 [1/s], got {self.drag!r}")
        if not (self.gravity > 0):
            raise ValueError(f"FlightControllerParams.gravity must be > 0 [m/s^2], got {self.gravity!r}")
        if not (self.dt > 0):
            raise ValueError(f"FlightControllerParams.dt must be > 0 [s], got {self.dt!r}")
        if 4 * self.mixer.thrust_max <= self.mass * self.gravity:
            raise ValueError("FlightControllerParams: 4 * thrust_max cannot lift the believed weight")
        if self.yaw_error_max is not None and not (0.0 < self.yaw_error_max <= math.pi):
            raise ValueError(f"FlightControllerParams.yaw_error_max must be in (0, pi] [rad] or None, "
                             f"got {self.yaw_error_max!r}")
        if self.wind_observer_s is not None:
            try:
                self.observer_params()  # validates tau against dt and needs drag > 0
            except ValueError as e:
                raise ValueError(f"FlightControllerParams.wind_observer_s = {self.wind_observer_s!r}: {e}") from None

    def observer_params(self) -> WindObserverParams:
        """The wind observer's parameters (the believed mass, drag and gravity, T_S, tau)."""
        if self.wind_observer_s is None:
            raise ValueError("FlightControllerParams.wind_observer_s is None: no wind observer")
        if not self.drag > 0:
            raise ValueError("FlightControllerParams: the wind observer needs drag > 0 (with no drag the "
                             "wind does not act on the vehicle and cannot be observed)")
        return WindObserverParams(mass=self.mass, drag=self.drag, gravity=self.gravity, dt=self.dt,
                                  time_constant_s=self.wind_observer_s)


_ZERO3 = (0.0, 0.0, 0.0)


class FlightController:
    """``reset()``, then ``step(state, ref, heading, v_wind_est) -> rotor thrusts (4,) [N]``.

    After each step, ``thrust`` [N], ``torque`` [N m] (3,) and ``R_des`` (3x3, world from desired
    body) give what was asked, for logging, and ``wind_used`` the wind the drag feedforward used
    [m/s] (the observer's estimate when there is one, else ``v_wind_est``).
    """

    def __init__(self, params: FlightControllerParams | None = None) -> None:
        self.params = p = params if params is not None else FlightControllerParams()
        self.position = PositionController(p.position, mass=p.mass, drag=p.drag, gravity=p.gravity, dt=p.dt)
        self.observer = WindObserver(p.observer_params()) if p.wind_observer_s is not None else None
        self.reset()

    def reset(self) -> None:
        self.position.reset()
        if self.observer is not None:
            self.observer.reset()
        self._applied = 0.0  # collective of the last rotor command [N]
        self.wind_used = [0.0, 0.0, 0.0]
        self.thrust = self.params.mass * self.params.gravity
        self.torque = [0.0, 0.0, 0.0]
        self._b = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))

    def step(self, state, ref: TrajectoryReference, heading: HeadingCommand,
             v_wind_est=_ZERO3) -> np.ndarray:
        """Rotor thrusts (fl, fr, rl, rr) [N] for one control period.

        Args:
            state: a VehicleState-like object (position, velocity, omega_body, R_world_body).
            ref: the trajectory reference now.
            heading: the heading command now (``tau_z`` given: used as the yaw torque).
            v_wind_est: the wind the controller believes, world [m/s] (3,); ignored when the
                controller has a wind observer (``params.wind_observer_s``).
        """
        P = self.params
        R = state.R_world_body.tolist()
        if self.observer is not None:
            vw = self.observer.step(state.velocity.tolist(), (R[0][2], R[1][2], R[2][2]), self._applied)
        else:
            vw = v_wind_est.tolist() if isinstance(v_wind_est, np.ndarray) else v_wind_est
        self.wind_used = vw
        F, jf = self.position.step(state.position.tolist(), state.velocity.tolist(),
                                   ref.p.tolist(), ref.v.tolist(), ref.a.tolist(), ref.j.tolist(), vw)
        psi = heading.psi
        if P.yaw_error_max is not None:
            yaw = math.atan2(R[1][0], R[0][0])
            d = wrap_angle(psi - yaw)
            if abs(d) > P.yaw_error_max:
                psi = yaw + math.copysign(P.yaw_error_max, d)
        b1, b2, b3, fn = desired_attitude(F, psi)
        pd, qd, rd, rdd = body_rate_feedforward(b1, b2, b3, fn, P.mass, jf, heading.r, heading.r_dot)
        tau = attitude_torque(R, state.omega_body.tolist(), b1, b2, b3, (pd, qd, rd), (0.0, 0.0, rdd),
                              P.attitude, P.inertia, heading.tau_z)
        # Collective: the desired force projected on the actual body z axis.
        f = F[0] * R[0][2] + F[1] * R[1][2] + F[2] * R[2][2]
        self.thrust, self.torque, self._b = f, tau, (b1, b2, b3)
        u = mix(f, tau, P.mixer)
        self._applied = float(u[0] + u[1] + u[2] + u[3])
        return u

    @property
    def R_des(self) -> np.ndarray:
        """Desired attitude of the last step (3, 3), world from desired body."""
        return np.array(self._b).T
