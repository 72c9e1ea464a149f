"""The typed record of a flight: one row per control step, at its start (world ENU, SI units).

:class:`FlightRecorder` is the loop's logger hook (:mod:`longtake.flight.loop`): it keeps row ``k``
in ``before_step`` (after the other hooks filled the step) and the command applied during the
step in ``after_step``; the flight length need not be known ahead.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import mujoco
import numpy as np

from longtake.flight.step import Step

__all__ = ["FlightRecord", "FlightRecorder"]


@dataclass(frozen=True)
class FlightRecord:
    """The rows of a flight; row ``k`` is the start of control step ``k``.

    t (N,): the simulation time [s]; position, velocity (N, 3) [m], [m/s]; quat (N, 4) w, x, y, z
    body to world; omega (N, 3) body rates p, q, r [rad/s]; R_world_body (N, 3, 3);
    ref_position, ref_velocity (N, 3): the trajectory reference; heading_cmd, heading_rate_cmd
    (N,): psi [rad] and r [rad/s] of the heading command (the chain's output); yaw_measured (N,):
    the measured yaw the yaw stage used, unwrapped near psi [rad] (NaN without a yaw stage);
    tau_z (N,): the NMFC yaw torque [N m] (NaN on the final row or without NMFC); rotor_cmd (N, 4):
    the thrusts applied from that row on [N] (NaN on the final row); cam_pos (N, 3): the onboard
    camera's position [m] (NaN without one); wind (N, 3): the wind velocity then [m/s];
    cam_R (N, 3, 3), cam_clamped, cam_out_of_image (N,): the rendered camera's orientation and
    flags from a camera model (None: the ideal camera, whose orientation the scoring rebuilds).
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    quat: np.ndarray
    omega: np.ndarray
    R_world_body: np.ndarray
    ref_position: np.ndarray
    ref_velocity: np.ndarray
    heading_cmd: np.ndarray
    heading_rate_cmd: np.ndarray
    yaw_measured: np.ndarray
    tau_z: np.ndarray
    rotor_cmd: np.ndarray
    cam_pos: np.ndarray
    wind: np.ndarray
    cam_R: np.ndarray | None = None
    cam_clamped: np.ndarray | None = None
    cam_out_of_image: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def flown_s(self) -> float:
        """Time from the first row to the last [s]."""
        return float(self.t[-1] - self.t[0]) if self.t.size > 1 else 0.0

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
        """True heading of the body x axis about +z [rad] (from the attitude)."""
        w, x, y, z = self.quat.T
        return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    def head(self, n: int) -> "FlightRecord":
        """The first ``n`` rows."""
        return FlightRecord(**{f.name: None if getattr(self, f.name) is None else getattr(self, f.name)[:n]
                               for f in fields(self)})


class FlightRecorder:
    """The logger hook: ``reset(loop)``, ``before_step(step)`` keeps the row, ``after_step`` its
    command; ``record()`` stacks the rows so far into a :class:`FlightRecord`.

    Rows are kept as the loop made them (the immutable state, the reference, a few floats) in
    lists, cheap to append at 200 Hz, and stacked only when a record is asked for.

    Args:
        camera: the camera whose position is logged (absent from the model: NaN).
    """

    def __init__(self, camera: str = "onboard") -> None:
        self.camera = camera
        self._loop = None
        self._cam_id = -1
        self._clear()

    def _clear(self) -> None:
        self._states: list = []
        self._refs: list = []
        self._heading: list = []
        self._tau: list = []
        self._cam: list = []
        self._wind: list = []
        self._cmd: list = []
        self._poses: list = []

    @property
    def n(self) -> int:
        """Rows recorded so far."""
        return len(self._states)

    def reset(self, loop) -> None:
        self._loop = loop
        self._cam_id = mujoco.mj_name2id(loop.vehicle.model, mujoco.mjtObj.mjOBJ_CAMERA, self.camera)
        self._clear()

    def before_step(self, step: Step) -> None:
        vehicle = self._loop.vehicle
        self._states.append(step.state)
        self._refs.append(step.reference)
        hr = step.heading_ref
        self._heading.append(_NAN3 if hr is None else (hr[0], hr[1], step.yaw))
        h = step.heading
        self._tau.append(math.nan if h is None or h.tau_z is None else h.tau_z)
        self._cam.append(vehicle.data.cam_xpos[self._cam_id].tolist() if self._cam_id >= 0 else _NAN3)
        self._wind.append(vehicle.wind_velocity.tolist())
        self._poses.append(step.camera)

    def after_step(self, step: Step) -> None:
        self._cmd.append(step.rotor_cmd.tolist())

    def close(self, failed: bool) -> None:
        pass

    def record(self) -> FlightRecord:
        """The rows recorded so far (new arrays)."""
        n = self.n
        st, refs = self._states, self._refs
        heading = np.array(self._heading, dtype=float).reshape(n, 3)
        cmd = np.full((n, 4), np.nan)
        if self._cmd:
            cmd[: len(self._cmd)] = self._cmd
        return FlightRecord(
            t=np.array([s.t for s in st], dtype=float),
            position=np.array([s.position for s in st], dtype=float).reshape(n, 3),
            velocity=np.array([s.velocity for s in st], dtype=float).reshape(n, 3),
            quat=np.array([s.quat_wxyz for s in st], dtype=float).reshape(n, 4),
            omega=np.array([s.omega_body for s in st], dtype=float).reshape(n, 3),
            R_world_body=np.array([s.R_world_body for s in st], dtype=float).reshape(n, 3, 3),
            ref_position=np.array([r.p for r in refs], dtype=float).reshape(n, 3),
            ref_velocity=np.array([r.v for r in refs], dtype=float).reshape(n, 3),
            heading_cmd=heading[:, 0].copy(),
            heading_rate_cmd=heading[:, 1].copy(),
            yaw_measured=heading[:, 2].copy(),
            tau_z=np.array(self._tau, dtype=float),
            rotor_cmd=cmd,
            cam_pos=np.array(self._cam, dtype=float).reshape(n, 3),
            wind=np.array(self._wind, dtype=float).reshape(n, 3),
            **self._camera_columns(n),
        )

    def _camera_columns(self, n: int) -> dict:
        poses = self._poses
        if n == 0 or all(p is None for p in poses):
            return {}
        R = np.full((n, 3, 3), np.nan)
        clamped = np.zeros(n, dtype=bool)
        out = np.zeros(n, dtype=bool)
        for i, p in enumerate(poses):
            if p is not None:
                R[i], clamped[i], out[i] = p.R_world_cam, p.clamped, p.out_of_image
        return {"cam_R": R, "cam_clamped": clamped, "cam_out_of_image": out}


_NAN3 = (math.nan, math.nan, math.nan)
