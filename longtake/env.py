"""A dm_env environment on the one flight loop, for learning or testing a camera heading controller.

``load(scenario_path, **overrides)`` plans the scenario and returns a :class:`FlightEnvironment`,
a ``dm_control.rl.control.Environment``: dm_control's ``Task`` / ``Physics`` split fits what is
here without translation. Its ``step`` is ``task.before_step(action)`` / ``physics.step(n)`` /
``task.after_step()``, the shape of :class:`~longtake.flight.loop.FlightLoop`, so the task forwards to
the loop's ``before_step`` / ``physics_step`` / ``after_step`` and the environment flies exactly
what ``longtake run`` flies. :class:`FlightPhysics` is dm_control's MuJoCo ``Physics`` over the
scenario's world (built with MjSpec, ``sim/world.py``); its ``step`` is the vehicle's (drag and
wind once per control step, fault checks). Composer would have asked to rebuild the world as
MJCF entities (PyMJCF: slow, names prefixed) for nothing this needs.

Rates (checked): one environment step is one control step T_S (``scenario sim.control_dt``,
5 ms by default; ``n_sub_steps = T_S / physics step`` by dm_control's ``compute_n_steps``).
The built-in MPC inside :func:`controller_policy` updates every T_MPC = N T_S and interpolates
in between (FOH, Eq. (6)), as in the run.

Action (``action_spec()``: float64 (3,), named ``heading_ref``): the camera heading reference
(psi [rad], r [rad/s], r_dot [rad/s^2]) for the current control step, exactly what the built-in
chain of Fig. 7 produces at T_S (the oversampled virtual model's output z_S, Eq. (7)): the NMFC
yaw stage (Sec. IV-A) tracks it with the yaw torque and the virtual gimbal points the camera at
psi (its cone clamps, which counts as framing error); psi is unwrapped (no jump at +-pi).

Observation (an ordered dict): ``time`` [s], the grid time ``k T_S`` of the row the next action
drives; ``position`` [m], ``velocity`` [m/s], ``quat_wxyz``, ``omega_body`` [rad/s] (the true
vehicle state; with ``sensor_noise`` the flight controller sees its noisy copy, as in the run);
``heading_preview`` (H_p, 3): the camera reference (psi, r, r_dot) at ``time + i T_MPC``,
i = 1..H_p, the preview the built-in MPC gets (H_p and T_MPC from the tuned settings);
``frame`` (H, W, 3) uint8 with ``frames=True``: the last onboard frame, rendered at the video
rate (``fps``) and held in between.

Reward of a step [deg]: ``-framing_error - jolt_weight * |r_dot_k - r_dot_{k-1}| / T_S``: the
framing error of the row the action drove (angle between the camera axis and the desired one,
as metrics.json scores it) and the magnitude of the commanded heading jerk [deg/s^3], with
``jolt_weight`` [s^3] (default 0.01: a 1 deg/s^3 jerk costs as much as 0.01 deg of framing).

Episodes: the flight plan plus its margin, ``N = ceil(duration / T_S)`` control steps, then one
more step that records the end state with its action (the run's last flight.csv row) without
advancing the physics: N + 1 actions, the last time step with discount 1. A crash ends the
episode at once with discount 0 (``metrics()["error"]`` says what happened). ``metrics()`` after
an episode is the ``flight`` object of metrics.json; ``controller_policy(env, name)`` wraps a
built-in chain as a policy whose episode reproduces ``longtake run --no-video --controller name``
(same flight metrics and flight.csv numbers; the wall times differ).
"""
from __future__ import annotations

import collections
import math
import os
import time
from pathlib import Path

import numpy as np
from dm_control.mujoco import Physics, wrapper
from dm_control.rl import control
from dm_env import specs

from longtake.errors import LongtakeError
from longtake.flight.setup import CONTROLLER_VARIANTS, Flight, build_flight, heading_chain, heading_reference
from longtake.sim.errors import FlightError

__all__ = ["FlightPhysics", "FlightTask", "FlightEnvironment", "load", "controller_policy", "run_episode",
           "JOLT_WEIGHT"]

#: default weight of the commanded heading jerk in the reward [s^3] (deg per deg/s^3)
JOLT_WEIGHT = 0.01


class FlightPhysics(Physics):
    """dm_control's MuJoCo Physics whose ``step(n)`` is the flight loop's physics step.

    A :class:`~longtake.sim.errors.FlightError` (crash, divergence, flip) does not escape: it is
    kept in ``fault`` and the task ends the episode. ``skip_next_step`` makes the next
    ``step`` do nothing (the final row of an episode).
    """

    _flight: Flight | None = None
    fault: FlightError | None = None
    skip_next_step: bool = False

    def bind(self, flight: Flight) -> None:
        self._flight = flight

    def step(self, nstep: int = 1) -> None:
        if self.skip_next_step:
            self.skip_next_step = False
            return
        loop = self._flight.loop
        if nstep != loop.n_physics:
            raise LongtakeError(f"the environment steps {nstep} physics steps, the flight loop {loop.n_physics}")
        with self.check_invalid_state():
            try:
                loop.physics_step()
            except FlightError as err:
                self.fault = err


class FlightTask(control.Task):
    """The task: forwards the action to the loop's heading input, scores each row."""

    def __init__(self, flight: Flight, preview_times, jolt_weight: float = JOLT_WEIGHT, frames: bool = False,
                 random=None) -> None:
        super().__init__()
        self.flight = flight
        self.preview_offsets = np.asarray(preview_times, dtype=float)
        self.jolt_weight = float(jolt_weight)
        self.frames = bool(frames)
        self.heading_compute_s = 0.0
        self.done = False
        self._reward = 0.0
        self._r_dot_prev = 0.0
        self._wall0 = time.perf_counter()
        self.wall_s: float | None = None

    # ---------------------------------------------------------------- episode
    def initialize_episode(self, physics: FlightPhysics) -> None:
        physics.fault = None
        physics.skip_next_step = False
        self.flight.reset()
        self.heading_compute_s = 0.0
        self.done = False
        self._reward = 0.0
        self._r_dot_prev = 0.0
        self.wall_s = None
        self._wall0 = time.perf_counter()

    def before_step(self, action, physics: FlightPhysics) -> None:
        if self.done:
            raise LongtakeError("the episode is over: reset the environment")
        a = np.asarray(action, dtype=float).reshape(3)
        if not np.all(np.isfinite(a)):
            raise LongtakeError(f"the heading_ref action must be finite (psi, r, r_dot), got {a!r}")
        self.flight.heading_input.set(*a)
        loop = self.flight.loop
        if loop.k >= self.flight.n_steps:          # the end row: recorded, no physics step
            loop.finish()
            physics.skip_next_step = True
            self.done = True
        else:
            loop.before_step()
        row = loop.step_now
        e = _row_error(self.flight, row)
        jerk = abs(a[2] - self._r_dot_prev) / loop.control_dt
        self._r_dot_prev = a[2]
        self._reward = -math.degrees(e) - self.jolt_weight * math.degrees(jerk)

    def after_step(self, physics: FlightPhysics) -> None:
        loop = self.flight.loop
        if physics.fault is not None:
            loop.close(failed=True)
            loop.state = loop.vehicle.state()
            self.done = True
        elif not loop.step_now.final:
            loop.after_step()
        if self.done:
            self.wall_s = time.perf_counter() - self._wall0

    # ---------------------------------------------------------------- dm_env parts
    def action_spec(self, physics) -> specs.Array:
        return specs.Array((3,), np.float64, name="heading_ref")

    def get_observation(self, physics) -> collections.OrderedDict:
        loop = self.flight.loop
        s = loop.state
        t = loop.time
        obs = collections.OrderedDict(
            time=np.float64(t),
            position=np.asarray(s.position, dtype=float).copy(),
            velocity=np.asarray(s.velocity, dtype=float).copy(),
            quat_wxyz=np.asarray(s.quat_wxyz, dtype=float).copy(),
            omega_body=np.asarray(s.omega_body, dtype=float).copy(),
            heading_preview=np.asarray(self.flight.heading_ref(t + self.preview_offsets), dtype=float).copy(),
        )
        if self.frames:
            cam = self.flight.camera
            f = None if cam is None else cam.last_frame
            o = self.flight.options
            obs["frame"] = np.zeros((o.height, o.width, 3), np.uint8) if f is None else f.copy()
        return obs

    def observation_spec(self, physics) -> collections.OrderedDict:
        o = self.flight.options
        spec = collections.OrderedDict(
            time=specs.Array((), np.float64, name="time"),
            position=specs.Array((3,), np.float64, name="position"),
            velocity=specs.Array((3,), np.float64, name="velocity"),
            quat_wxyz=specs.Array((4,), np.float64, name="quat_wxyz"),
            omega_body=specs.Array((3,), np.float64, name="omega_body"),
            heading_preview=specs.Array((self.preview_offsets.size, 3), np.float64, name="heading_preview"),
        )
        if self.frames:
            spec["frame"] = specs.Array((o.height, o.width, 3), np.uint8, name="frame")
        return spec

    def get_reward(self, physics) -> float:
        return float(self._reward)

    def get_termination(self, physics):
        if physics.fault is not None:
            return 0.0
        return 1.0 if self.done else None


def _row_error(flight: Flight, step) -> float:
    from longtake.flight.score import row_framing_error

    vehicle = flight.vehicle
    cam_pos = vehicle.data.cam_xpos[flight.model.camera("onboard").id]
    pose = step.camera
    return row_framing_error(flight.targets, step.k, step.state.R_world_body, step.heading_ref[0], cam_pos,
                             None if pose is None else pose.R_world_cam)


class FlightEnvironment(control.Environment):
    """``control.Environment`` over one planned scenario, with ``metrics()`` and the pieces a
    policy needs (``flight``: the built flight; ``controller``: the controller name it is
    scored as; ``planned``: the plan)."""

    def __init__(self, flight: Flight, task: FlightTask, physics: FlightPhysics) -> None:
        scn = flight.planned.scenario
        super().__init__(physics, task, control_timestep=scn.sim.control_dt)
        n_sub = control.compute_n_steps(scn.sim.control_dt, physics.timestep())
        if abs(self.control_timestep() - flight.loop.control_dt) > 1e-12 or n_sub != flight.loop.n_physics:
            raise LongtakeError(f"environment step {self.control_timestep()} s does not match the "
                                f"control step {flight.loop.control_dt} s")
        self.flight = flight
        self.controller = flight.options.controller
        self.planned = flight.planned

    def metrics(self) -> dict:
        """The ``flight`` object of metrics.json for the episode so far (after a LAST time step:
        the whole episode). Its ``compute.heading_chain_s`` is what :func:`controller_policy`
        spent in the chain; ``wall_s`` is the episode's wall time, policy included."""
        from longtake.flight.score import score_record

        task: FlightTask = self.task
        loop = self.flight.loop
        wall = task.wall_s if task.wall_s is not None else time.perf_counter() - task._wall0
        return score_record(loop.record, self.flight.targets, heading_compute_s=task.heading_compute_s,
                            wall_s=wall, camera=self.flight.camera, failure=self.physics.fault,
                            estimator=self.flight.estimator).metrics


    def close(self) -> None:
        """Free the onboard renderer (``frames=True``); the environment is unusable afterwards."""
        if self.flight.camera is not None:
            self.flight.camera.renderer.close()
        super().close()

    def write_flight_csv(self, path: str | os.PathLike) -> Path:
        """Write the episode's flight.csv (the columns of ``longtake run``'s, README "Outputs")."""
        from longtake.flight.score import camera_track, flight_csv
        from longtake.outputs import write_csv

        record = self.flight.loop.record
        header, cols = flight_csv(record, self.flight.targets, camera_track(record, self.flight.targets),
                                  self.flight.estimator)
        return write_csv(path, header, cols)


_OVERRIDES = ("controller", "horizon", "restarts", "max_duration_s", "frames", "width", "height", "fps",
              "quality", "jolt_weight", "camera")


def load(scenario_path: str | os.PathLike, **overrides) -> FlightEnvironment:
    """Plan a scenario and return its environment (see the module docstring).

    Args:
        scenario_path: the scenario YAML file.
        **overrides: ``controller`` (name the episode is scored as and whose preview it shows,
            default the scenario's), ``horizon`` (receding horizon, 0: whole plan), ``restarts``,
            ``max_duration_s`` (shorter episodes), ``frames`` (add the onboard frame to the
            observation), ``width``, ``height``, ``fps``, ``quality`` (the onboard camera),
            ``jolt_weight`` (reward weight [s^3]), ``camera`` (the camera model: ``ideal`` for the
            paper's setting, ``eis``, ``gimbal``; default the scenario's).

    Raises:
        LongtakeError: an unknown override or controller; ScenarioError: a bad scenario file.
    """
    from longtake.planned import plan_scenario
    from longtake.run import RunOptions, flight_options
    from longtake.scenario import load_scenario

    bad = sorted(set(overrides) - set(_OVERRIDES))
    if bad:
        raise LongtakeError(f"unknown override(s) {', '.join(bad)}: expected some of {', '.join(_OVERRIDES)}")
    ov = dict(overrides)
    frames = bool(ov.pop("frames", False))
    jolt_weight = float(ov.pop("jolt_weight", JOLT_WEIGHT))
    if not (math.isfinite(jolt_weight) and jolt_weight >= 0):
        raise LongtakeError(f"jolt_weight must be >= 0 [s^3], got {jolt_weight!r}")
    scn = load_scenario(Path(scenario_path))
    run_opts = RunOptions(video=frames, progress=False, plots=False, **ov)
    planned = plan_scenario(scn, run_opts.horizon, restarts=run_opts.restarts)
    opts = flight_options(scn, run_opts, None, external_heading=True, progress=False)
    holder: dict = {}

    def make_data(model):
        holder["physics"] = FlightPhysics.from_model(wrapper.MjModel(model))
        return holder["physics"].data.ptr

    flight = build_flight(planned, opts, data_factory=make_data)
    if flight.camera is not None:
        flight.camera.keep_renderer = True       # episodes are flown again; env.close() closes it
    physics: FlightPhysics = holder["physics"]
    physics.bind(flight)
    preview = _preview_offsets(scn)
    task = FlightTask(flight, preview, jolt_weight=jolt_weight, frames=frames)
    return FlightEnvironment(flight, task, physics)


def _preview_offsets(scn) -> np.ndarray:
    """i T_MPC, i = 1..H_p, of the tuned predictive chain."""
    chain = heading_chain(scn, "foh_mpc")
    return chain.mpc.preview_times(0.0)


class _ControllerPolicy:
    def __init__(self, env: FlightEnvironment, name: str) -> None:
        f = env.flight
        self.env, self.name = env, name
        self.chain = heading_chain(env.planned.scenario, name)
        self.ref = f.heading_ref if name == env.controller else heading_reference(env.planned, name, f.duration_s + 5.0)
        self.psi0 = f.psi0

    def __call__(self, time_step) -> np.ndarray:
        if time_step.first():
            self.chain.reset(self.psi0, 0.0, 0.0)
        t = float(time_step.observation["time"])
        c0 = time.perf_counter()
        h = self.chain.step(t, self.ref)
        self.env.task.heading_compute_s += time.perf_counter() - c0
        return np.array([h.psi, h.r, h.r_dot])


def controller_policy(env: FlightEnvironment, name: str | None = None):
    """A built-in heading chain as a policy ``time_step -> action`` (the action spec's array).

    Args:
        env: the environment (:func:`load`).
        name: ``foh_mpc``, ``zoh_mpc``, ``full_rate_mpc`` or ``pd`` (default: ``env.controller``).
            The chain is reset on a FIRST time step and stepped at the observation's ``time``;
            with ``name == env.controller`` an episode reproduces ``longtake run --no-video
            --controller name``.
    """
    name = env.controller if name is None else name
    if name not in CONTROLLER_VARIANTS:
        raise LongtakeError(f"unknown controller {name!r}: choose one of {', '.join(CONTROLLER_VARIANTS)}")
    return _ControllerPolicy(env, name)


def run_episode(env: FlightEnvironment, policy) -> tuple[float, int]:
    """Run one episode of ``policy``; return (the sum of rewards, the number of steps)."""
    ts = env.reset()
    total, n = 0.0, 0
    while not ts.last():
        ts = env.step(policy(ts))
        total += float(ts.reward)
        n += 1
    return total, n


