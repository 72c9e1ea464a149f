"""The typed record of a flight: one row per control step, at its start (world ENU, SI units).

:class:`FlightRecorder` is the loop's logger hook (:mod:`longtake.flight`): it writes row ``k``
in ``before_step`` (after the other hooks filled the step) and the command applied during the
step in ``after_step``; arrays grow by doubling, so the flight length need not be known ahead.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from longtake.flight import FlightLoop, Step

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
    camera's position [m] (NaN without one); wind (N, 3): the wind velocity then [m/s].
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
        return FlightRecord(**{f.name: getattr(self, f.name)[:n] for f in fields(self)})


_SHAPES = {"t": (), "position": (3,), "velocity": (3,), "quat": (4,), "omega": (3,), "R_world_body": (3, 3),
           "ref_position": (3,), "ref_velocity": (3,), "heading_cmd": (), "heading_rate_cmd": (),
           "yaw_measured": (), "tau_z": (), "rotor_cmd": (4,), "cam_pos": (3,), "wind": (3,)}


class FlightRecorder:
    """The logger hook: ``reset(loop)``, ``before_step(step)`` writes the row, ``after_step`` its
    command; ``record()`` returns the rows so far.

    Args:
        camera: the camera whose position is logged (absent from the model: NaN).
        capacity: rows allocated at first (grown by doubling).
    """

    def __init__(self, camera: str = "onboard", capacity: int = 1024) -> None:
        self.camera = camera
        self._capacity0 = max(16, int(capacity))
        self._alloc(self._capacity0)
        self.n = 0
        self._loop = None
        self._cam_id = -1

    def _alloc(self, n: int) -> None:
        self._a = {k: np.full((n, *s), np.nan) for k, s in _SHAPES.items()}

    def _grow(self) -> None:
        old = self._a
        self._alloc(2 * old["t"].shape[0])
        for k, v in old.items():
            self._a[k][: v.shape[0]] = v

    def reset(self, loop: "FlightLoop") -> None:
        self._loop = loop
        m = loop.vehicle.model
        self._cam_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, self.camera)
        if self._a["t"].shape[0] != self._capacity0:
            self._alloc(self._capacity0)
        else:
            for v in self._a.values():
                v.fill(np.nan)
        self.n = 0

    def before_step(self, step: "Step") -> None:
        if self.n == self._a["t"].shape[0]:
            self._grow()
        a, i, s = self._a, self.n, step.state
        a["t"][i] = s.t
        a["position"][i] = s.position
        a["velocity"][i] = s.velocity
        a["quat"][i] = s.quat_wxyz
        a["omega"][i] = s.omega_body
        a["R_world_body"][i] = s.R_world_body
        a["ref_position"][i] = step.reference.p
        a["ref_velocity"][i] = step.reference.v
        vehicle = self._loop.vehicle
        if self._cam_id >= 0:
            a["cam_pos"][i] = vehicle.data.cam_xpos[self._cam_id]
        a["wind"][i] = vehicle.wind_velocity
        h = step.heading
        if step.heading_ref is not None:
            a["heading_cmd"][i] = step.heading_ref[0]
            a["heading_rate_cmd"][i] = step.heading_ref[1]
        a["yaw_measured"][i] = step.yaw
        if h is not None and h.tau_z is not None:
            a["tau_z"][i] = h.tau_z
        self.n += 1

    def after_step(self, step: "Step") -> None:
        self._a["rotor_cmd"][step.k] = step.rotor_cmd

    def close(self, failed: bool) -> None:
        pass

    def record(self) -> FlightRecord:
        """The rows recorded so far (copies)."""
        return FlightRecord(**{k: v[: self.n].copy() for k, v in self._a.items()})
