"""The Bebop 2 in MuJoCo: reset, state read-out, rotor commands, drag and wind, fault detection.

External forces (docs/design.md, "Simulation"): the paper's first-order friction
``f_drag = -m lambda (v - v_wind)`` acts at the centre of mass at every physics step. In worlds
built by :func:`longtake.sim.world.build_world` MuJoCo computes it with three Cartesian drag
actuators (force ``c (ctrl - v)``, ``c = m lambda``, ``ctrl = v_wind``), so ``step(n)`` is one
``mj_step`` call of ``n`` steps; in a model without them (``models/bebop2.xml`` alone) it is
written into ``xfrc_applied`` before each physics step. The wind of :mod:`longtake.sim.wind`
advances once per ``step(n)`` call (once per control period) with its exact discretisation,
and is held over the ``n`` physics steps.

Faults stop the flight with :class:`~longtake.sim.errors.FlightError` (checked after each
``step(n)``): a non-finite state, any contact of a vehicle geom, or the body z axis pointing
below the horizontal (attitude beyond 90 deg).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from .errors import FlightError
from .wind import Wind

__all__ = ["ROTOR_NAMES", "VehicleParams", "VehicleState", "Vehicle", "quat_from_yaw"]

ROTOR_NAMES = ("fl", "fr", "rl", "rr")


@dataclass(frozen=True)
class VehicleParams:
    """Simulator-side vehicle parameters (the truth; the controller has its own beliefs).

    drag: lambda, first-order friction coefficient [1/s] (docs/design.md default 0.25).
    tilt_limit_rad: attitude beyond which the flight is stopped [rad] (angle between body z and
        world z; pi/2 is "beyond 90 deg").
    check_contact: stop the flight on any contact of a vehicle geom.
    body_name: the vehicle's free body in the model.
    """

    drag: float = 0.25
    tilt_limit_rad: float = math.pi / 2
    check_contact: bool = True
    body_name: str = "bebop2"

    def __post_init__(self) -> None:
        if not (self.drag >= 0.0 and math.isfinite(self.drag)):
            raise ValueError(f"VehicleParams.drag must be >= 0 [1/s], got {self.drag!r}")
        if not (0.0 < self.tilt_limit_rad <= math.pi):
            raise ValueError(f"VehicleParams.tilt_limit_rad must be in (0, pi], got {self.tilt_limit_rad!r}")


class VehicleState(NamedTuple):
    """True vehicle state at time ``t`` [s] (immutable; a NamedTuple: cheap in the control loop).

    position: world ENU [m] (3,); velocity: world [m/s] (3,); quat_wxyz: body-to-world (4,);
    omega_body: body rates (p, q, r) [rad/s] (3,); R_world_body: rotation matrix (3, 3).
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    quat_wxyz: np.ndarray
    omega_body: np.ndarray
    R_world_body: np.ndarray


def quat_from_yaw(yaw: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` [rad] about world +z."""
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


class Vehicle:
    """Wrapper around the vehicle's free body and four rotor actuators in ``model``/``data``.

    Args:
        model, data: a compiled model holding ``models/bebop2.xml`` and its data.
        params: simulator parameters (drag, fault limits).
        wind: the wind model (default: still air).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData,
                 params: VehicleParams | None = None, wind: Wind | None = None) -> None:
        self.model = model
        self.data = data
        self.params = params if params is not None else VehicleParams()
        self.wind = wind if wind is not None else Wind()
        self.body_id = model.body(self.params.body_name).id
        jnt = model.body_jntadr[self.body_id]
        if jnt < 0 or model.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(f"body {self.params.body_name!r} has no free joint")
        self._qadr = int(model.jnt_qposadr[jnt])
        self._vadr = int(model.jnt_dofadr[jnt])
        self.actuator_ids = np.array([model.actuator(f"thrust_{r}").id for r in ROTOR_NAMES])
        self._act_adr = np.array([model.actuator_actadr[i] for i in self.actuator_ids])
        self._contiguous = bool(np.all(np.diff(self.actuator_ids) == 1))
        self._a0 = int(self.actuator_ids[0])
        self.mass = float(model.body_subtreemass[self.body_id])
        self.thrust_max = model.actuator_ctrlrange[self.actuator_ids, 1].copy()
        self.hover_thrust = self.mass * float(-model.opt.gravity[2]) / 4.0
        self.dt = float(model.opt.timestep)
        # Vehicle geoms: every geom of the vehicle's subtree (for contact classification).
        root = model.body_rootid
        self._vehicle_body = np.array([root[b] == self.body_id for b in range(model.nbody)])
        # Views into MjData used in the hot loop (no allocation per physics step).
        self._qpos = data.qpos[self._qadr:self._qadr + 7]
        self._linvel = data.qvel[self._vadr:self._vadr + 3]
        self._angvel = data.qvel[self._vadr + 3:self._vadr + 6]
        self._xfrc = data.xfrc_applied[self.body_id, 0:3]
        self._xmat = data.xmat[self.body_id]
        self._drag_gain = self.mass * self.params.drag
        self._cos_tilt = math.cos(self.params.tilt_limit_rad)
        self._v_wind = self.wind.velocity()
        self._qvel_all = data.qvel[self._vadr:self._vadr + 6]
        # Drag: MuJoCo actuators when the world has them (sim.world.DRAG_ACTUATORS), else
        # xfrc_applied set before each physics step.
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"drag_{a}") for a in "xyz"]
        if all(i >= 0 for i in ids) and ids == list(range(ids[0], ids[0] + 3)):
            self._drag_ids = ids
            for i in ids:
                model.actuator_gainprm[i, 0] = self._drag_gain
                model.actuator_biasprm[i, :3] = (0.0, 0.0, -self._drag_gain)
        else:
            self._drag_ids = None

    @property
    def drag_by_actuators(self) -> bool:
        """True when drag is computed by MuJoCo's drag actuators, False when by xfrc_applied."""
        return self._drag_ids is not None

    # ------------------------------------------------------------------ set-up and read-out
    def reset(self, position=(0.0, 0.0, 1.0), yaw: float = 0.0, velocity=(0.0, 0.0, 0.0),
              rotor_thrusts=None) -> VehicleState:
        """Put the vehicle at ``position`` [m] with heading ``yaw`` [rad], level, at ``velocity``
        [m/s], motors settled at ``rotor_thrusts`` [N] (default: hover), the wind restarted."""
        m, d = self.model, self.data
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "hover")
        if key >= 0:
            mujoco.mj_resetDataKeyframe(m, d, key)
        else:
            mujoco.mj_resetData(m, d)
        d.qpos[self._qadr:self._qadr + 3] = position
        d.qpos[self._qadr + 3:self._qadr + 7] = quat_from_yaw(yaw)
        d.qvel[self._vadr:self._vadr + 6] = 0.0
        d.qvel[self._vadr:self._vadr + 3] = velocity
        thr = np.full(4, self.hover_thrust) if rotor_thrusts is None else np.asarray(rotor_thrusts, float)
        d.ctrl[self.actuator_ids] = thr
        d.act[self._act_adr] = thr
        self.wind.reset()
        self._v_wind = self.wind.velocity()
        d.xfrc_applied[self.body_id] = 0.0
        if self._drag_ids is not None:
            d.ctrl[self._drag_ids[0]:self._drag_ids[0] + 3] = self._v_wind
        mujoco.mj_forward(m, d)
        return self.state()

    def state(self) -> VehicleState:
        """The current true state (copies)."""
        q = self._qpos.copy()
        v = self._qvel_all.copy()
        return VehicleState(self.data.time, q[0:3], v[0:3], q[3:7], v[3:6], self._xmat.reshape(3, 3).copy())

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def wind_velocity(self) -> np.ndarray:
        """Wind velocity now, world frame [m/s] (copy)."""
        return self._v_wind.copy()

    def rotor_thrusts(self) -> np.ndarray:
        """Actual rotor thrusts after the motor lag [N] (4,)."""
        return self.data.act[self._act_adr].copy()

    # ------------------------------------------------------------------ stepping
    def apply(self, rotor_thrusts) -> None:
        """Command the four rotor thrusts [N] (fl, fr, rl, rr); MuJoCo clamps them to ctrlrange."""
        if self._contiguous:
            self.data.ctrl[self._a0:self._a0 + 4] = rotor_thrusts
        else:
            self.data.ctrl[self.actuator_ids] = rotor_thrusts

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps with drag and wind, then check for faults.

        Raises:
            FlightError: NaN state, vehicle contact, or attitude beyond the tilt limit.
        """
        m, d = self.model, self.data
        vw = self.wind.step(n * self.dt)
        self._v_wind = vw
        if self._drag_ids is not None:
            # Drag by MuJoCo's Cartesian drag actuators, evaluated at every physics step.
            d.ctrl[self._drag_ids[0]:self._drag_ids[0] + 3] = vw
            mujoco.mj_step(m, d, n)
        else:
            xf, v, c = self._xfrc, self._linvel, self._drag_gain
            step = mujoco.mj_step
            for _ in range(n):
                np.subtract(vw, v, out=xf)
                xf *= c
                step(m, d)
        self.check()

    def check(self) -> None:
        """Raise :class:`FlightError` on a non-finite state, a vehicle contact, or a flip."""
        d = self.data
        zz = self._xmat[8]
        if not math.isfinite(sum(self._qvel_all.tolist()) + sum(self._qpos.tolist()) + zz):
            raise FlightError("nan", d.time, self._qpos[0:3],
                              "the state is not finite (the simulation diverged)")
        if d.ncon > 0 and self.params.check_contact:
            self._check_contacts()
        if zz < self._cos_tilt:
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(zz)))))
            raise FlightError("flip", d.time, self._qpos[0:3],
                              f"attitude {tilt:.1f} deg from upright is beyond the limit "
                              f"{math.degrees(self.params.tilt_limit_rad):.1f} deg")

    def _check_contacts(self) -> None:
        m, d = self.model, self.data
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            b1, b2 = m.geom_bodyid[g1], m.geom_bodyid[g2]
            if self._vehicle_body[b1] or self._vehicle_body[b2]:
                own, other = (g1, g2) if self._vehicle_body[b1] else (g2, g1)
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other) or f"geom {other}"
                oname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, own) or f"geom {own}"
                raise FlightError("contact", d.time, self._qpos[0:3],
                                  f"vehicle geom {oname!r} touched {name!r} "
                                  f"(speed {np.linalg.norm(self._linvel):.2f} m/s)", touched=name)
