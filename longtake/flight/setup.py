"""Build the flight of a planned scenario: world, vehicle, controllers, references, hooks.

:func:`build_flight` assembles, from a :class:`~longtake.planned.PlannedScenario`, the one
:class:`~longtake.flight.loop.FlightLoop` that ``longtake run`` and the dm_env environment fly:

- the world (``longtake/scenario_world.py``: the park, kept clear of the waypoints' polyline, and
  a subject at each POI) and the vehicle with
  drag and wind; the flight controller believes the mass with the scenario's ``mass_error``
  and the mean wind;
- the references on the T_S grid: p, v, a, j of the trajectory (:class:`SampledReference`); the
  camera heading state (psi, r, r_dot) the heading chain previews (:class:`HeadingStateTable`,
  zero-phase low-passed when ``camera_control.reference_filter_hz`` > 0 for the predictive
  chains); the elevation command (zero-phase low-pass of the planned elevation, Sec. V-A);
- the hooks in their order: the estimator (``sim.estimator``: the sensors and the EKF, or white
  noise on the state), the heading chain (or a
  :class:`~longtake.flight.hooks.HeadingInput` for an outside policy), the NMFC yaw stage, the
  camera model (``eis``, ``gimbal``; the ``ideal`` camera needs none), the onboard camera
  (with video), a progress bar.

Rates are checked where they are built: T_S against the physics step (``FlightLoop``), the
video rate against T_S (``FrameClock``), T_MPC against T_S (``HeadingMPC``).
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from longtake.flight.loop import FlightLoop, SampledReference
from longtake.flight.hooks import (CameraHook, CameraModelHook, HeadingChainHook, HeadingInput, ProgressHook,
                                   SensorHook, YawStage)
from longtake.flight.score import FlightTargets
from longtake.planned import PlannedScenario
from longtake.planning.flight_plan import AngleMode

__all__ = ["CONTROLLER_VARIANTS", "FlightOptions", "Flight", "HeadingStateTable", "build_flight", "heading_chain",
           "heading_reference", "poi_rows"]

#: scenario/CLI controller names -> heading reference generator variants (control/heading.py)
from longtake.control.controllers import CONTROLLERS as CONTROLLER_VARIANTS  # noqa: E402  (the one table)


@dataclasses.dataclass(frozen=True)
class FlightOptions:
    """How to fly a planned scenario (the scenario's values already resolved).

    controller: heading controller name (``CONTROLLER_VARIANTS``); video: render the onboard
    camera; video_path: where the H.264 video goes (None: rendered, not written); width, height
    [px], fps [1/s]: the onboard camera; quality: shadows, reflections, multisampling;
    max_duration_s: stop early (None: the plan plus its margin); progress: a progress bar;
    external_heading: the heading reference comes from outside (``HeadingInput``) instead of
    the built-in chain; camera: the camera model (``ideal``, ``eis``, ``gimbal``; None: the
    scenario's ``camera.model``); rolling_shutter_s, exposure_s: the readout and exposure times of
    the rendering effects [s] (0: off); keep_clear: more paths ((K, 3) polylines [m]) the world's buildings keep
    clear of, beside the flight's own (``longtake compare``: every flight on the same world).
    """

    controller: str = "foh_mpc"
    video: bool = False
    video_path: Path | None = None
    width: int = 640
    height: int = 360
    fps: float = 30.0
    quality: bool = False
    max_duration_s: float | None = None
    progress: bool = False
    external_heading: bool = False
    camera: str | None = None
    rolling_shutter_s: float = 0.0
    exposure_s: float = 0.0
    keep_clear: tuple = dataclasses.field(default=(), compare=False)


@dataclasses.dataclass
class Flight:
    """A flight ready to fly: ``loop.reset(**start)`` then ``loop.fly(n_steps=n_steps)``.

    ``chain`` is the built-in heading reference generator (also built with an external heading,
    for policies that wrap it), ``heading_ref`` the camera references it previews, ``chain_hook``
    / ``heading_input`` the hook that feeds the loop its heading reference, ``camera`` the
    camera hook (video only), ``targets`` what the flight is scored against, ``reference`` the
    planned trajectory reference on the T_S grid, ``camera_model`` the camera model's hook (eis,
    gimbal; None for the ideal camera);
    planned trajectory reference on the T_S grid, ``estimator`` the sensors-and-EKF hook
    (``sim.estimator: ekf``) or None.
    """

    options: FlightOptions
    planned: PlannedScenario
    model: object
    data: object
    vehicle: object
    loop: FlightLoop
    chain: object
    heading_ref: object
    chain_hook: HeadingChainHook | None
    heading_input: HeadingInput | None
    camera: CameraHook | None
    targets: FlightTargets
    n_steps: int
    duration_s: float
    psi0: float
    reference: SampledReference
    estimator: object = None
    camera_model: CameraModelHook | None = None

    def reset(self):
        """Reset the loop at the trajectory's start, heading psi0 (the planned reference restored,
        should a hook have swapped it during the last flight)."""
        self.loop.reference = self.reference
        return self.loop.reset(position=self.reference(0.0).p, yaw=self.psi0)

    @property
    def heading_compute_s(self) -> float:
        return self.chain_hook.compute_s if self.chain_hook is not None else 0.0


class HeadingStateTable:
    """Camera heading state (psi, r, r_dot) tabulated on the T_S grid (the MPC's preview).

    ``table(times) -> (n, 3)``: times on the grid are looked up, others evaluated exactly.
    """

    def __init__(self, camera, dt: float, t_end: float) -> None:
        self.dt = dt
        n = int(math.ceil(t_end / dt)) + 1
        self.t = np.arange(n) * dt
        self.z = np.asarray(camera.heading_state(self.t), dtype=float)
        self.camera = camera

    def __call__(self, times: np.ndarray) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        with np.errstate(invalid="ignore"):
            k = np.rint(times / self.dt).astype(int)
        # on the grid: np.allclose(k dt, times, atol=1e-7), written out (cheaper per call)
        if k.size and k.min() >= 0 and k.max() < self.t.size and \
                bool((np.abs(k * self.dt - times) <= 1e-7 + 1e-5 * np.abs(times)).all()):
            return self.z[k]
        return np.asarray(self.camera.heading_state(times), dtype=float)


def poi_rows(planned: PlannedScenario, t: np.ndarray, trajectory=None) -> np.ndarray | None:
    """(T, 3) POI position where both camera angles of the leg point at a POI, NaN elsewhere
    (legs timed by ``trajectory``, default the planned one; the online planner's flown one).
    A camera that knows what it frames (an app's, ``missions.apps``) gives its own rows."""
    own = getattr(planned.camera, "poi_rows", None)
    if own is not None and trajectory is None:
        return own(t)
    plan = planned.scenario.plan
    legs = (trajectory or planned.result.trajectory).segment_index(t)
    out = np.full((t.size, 3), np.nan)
    any_poi = False
    for i, w in enumerate(plan.waypoints[1:]):
        h, e = w.heading, w.elevation
        if h is not None and e is not None and h.mode is AngleMode.POI and e.mode is AngleMode.POI:
            if np.allclose(h.poi_position, e.poi_position):
                out[legs == i] = h.poi_position
                any_poi = True
    return out if any_poi else None


def frame_rows(planned: PlannedScenario, t: np.ndarray, trajectory=None) -> np.ndarray | None:
    """(T, 2) the framed POI's image point offsets (a, b) in focal lengths on legs that compose
    their shot (``frame_at``), NaN elsewhere; None where no leg does."""
    plan = planned.scenario.plan
    legs = (trajectory or planned.result.trajectory).segment_index(t)
    out = np.full((t.size, 2), np.nan)
    any_frame = False
    for i, w in enumerate(plan.waypoints[1:]):
        h = w.heading
        if h is not None and h.mode is AngleMode.POI and getattr(h, "frame", None) is not None:
            out[legs == i] = h.frame
            any_frame = True
    return out if any_frame else None


def heading_chain(scenario, name: str):
    """The built-in heading reference generator ``name`` with the scenario's tuning, at T_S."""
    from longtake.control.heading import make_heading_controller
    from longtake.control.tuning import load_tuned_settings

    settings = load_tuned_settings(scenario.camera.tuning)
    if abs(settings.t_s - scenario.sim.control_dt) > 1e-12:
        settings = dataclasses.replace(settings, t_s=scenario.sim.control_dt)
    return make_heading_controller(CONTROLLER_VARIANTS[name], settings)


def heading_reference(planned: PlannedScenario, name: str, t_end: float, camera=None):
    """The camera references (psi, r, r_dot) controller ``name`` previews, on the T_S grid up to
    ``t_end`` [s]: the planned ones (or ``camera``'s: the online planner's), zero-phase
    low-passed for the predictive chains when the scenario asks
    (``camera_control.reference_filter_hz`` > 0; the PD tracker previews nothing)."""
    scn = planned.scenario
    dt = scn.sim.control_dt
    table = HeadingStateTable(camera or planned.camera, dt, t_end)
    if CONTROLLER_VARIANTS[name] != "pd" and scn.camera.reference_filter_hz > 0:
        from longtake.control.heading import ZeroPhaseReference

        # the planned reference is known ahead: low-pass it without lag for the predictive chain
        return ZeroPhaseReference(table, 0.0, float(table.t[-1]), dt, scn.camera.reference_filter_hz)
    return table


def _world(scn, planned: PlannedScenario, quality: bool, data_factory, keep_clear=()):
    from longtake.control.flight_controller import FlightController, FlightControllerParams
    from longtake.sim.vehicle import Vehicle, VehicleParams
    from longtake.sim.wind import Wind, WindParams
    from longtake.scenario_world import build_scenario_world

    model = build_scenario_world(scn, quality=quality, keep_clear=keep_clear)
    model.opt.timestep = scn.sim.physics_dt
    data = data_factory(model)
    w = scn.wind
    wind = Wind(WindParams(mean=tuple(w.mean), intensity=w.gust_intensity,
                           time_constant=w.gust_time_constant, seed=w.seed))
    vehicle = Vehicle(model, data, VehicleParams(drag=scn.plan.limits.drag), wind)
    believed_mass = vehicle.mass * (1.0 + scn.sim.mass_error)
    # what the drag feedforward knows of the wind (sim.wind_estimate): estimated online by the
    # controller's observer (the default), the scenario's true mean (the paper's idealisation; see
    # wind_told) or nothing
    observer = scn.sim.wind_observer_s if scn.sim.wind_estimate == "observer" else None
    fc = FlightController(FlightControllerParams(mass=believed_mass, drag=scn.plan.limits.drag,
                                                 dt=scn.sim.control_dt, wind_observer_s=observer))
    return model, data, vehicle, fc


def wind_told(scn) -> tuple[float, float, float]:
    """The wind the loop hands the controller: the true mean with ``sim.wind_estimate: true_mean``,
    else zero (the observer, when there is one, replaces it)."""
    return tuple(float(x) for x in scn.wind.mean) if scn.sim.wind_estimate == "true_mean" else (0.0, 0.0, 0.0)


def _estimator_hook(scn, dt: float, ground_z_m: float):
    """The hook that gives the controllers what they see (``sim.estimator_used``): the noisy state,
    the EKF on the sensors (an :class:`~longtake.flight.estimator.EstimatorHook`), or None (the
    true state)."""
    if scn.sim.estimator_used == "noisy_state":
        from longtake.sim.sensors import NoisySensor

        return SensorHook(NoisySensor(scn.sim.sensor_noise, seed=scn.seed))
    if scn.sim.estimator_used == "ekf":
        from longtake.control.ekf import EkfParams, ErrorStateEkf
        from longtake.flight.estimator import EstimatorHook
        from longtake.sim.sensors.suite import SensorSuite

        sensors = scn.sim.sensors
        return EstimatorHook(SensorSuite(sensors, dt, seed=scn.seed), ErrorStateEkf(EkfParams.from_sensors(sensors), dt),
                             ground_z_m)
    return None


def build_flight(planned: PlannedScenario, options: FlightOptions = FlightOptions(), *,
                 data_factory=None, heading_hook=None) -> Flight:
    """The flight of ``planned`` (see the module docstring); nothing is flown yet.

    Args:
        planned: the planned scenario.
        options: how to fly it.
        data_factory: ``data_factory(model) -> MjData`` makes the simulation's data (default
            ``mujoco.MjData``; the dm_env environment makes it through dm_control's Physics).
        heading_hook: a hook that sets ``step.heading_ref`` in place of the heading chain (an
            app's commanded yaw, ``missions.apps.flight.AppHeadingHook``), or None.
    Raises ScenarioError where a setting of the flight cannot be flown (``Scenario.check_flight``).
    """
    planned.scenario.check_flight()
    import mujoco

    from longtake.control.elevation import zero_phase_lowpass
    from longtake.control.nmfc import NMFCYaw
    from longtake.sim.clearance import ground_height, vehicle_hull
    from longtake.sim.gimbal import GimbalLimits
    from longtake.sim.renderer import FrameClock
    from longtake.scenario_world import scenario_sight_lines

    scn = planned.scenario
    traj, cam = planned.result.trajectory, planned.camera
    name = options.controller
    dt = scn.sim.control_dt
    duration = traj.duration + scn.sim.duration_margin_s
    if options.max_duration_s is not None:
        duration = min(duration, options.max_duration_s)
    n_steps = int(math.ceil(duration / dt - 1e-9))
    clock = FrameClock(options.fps, dt)

    model, data, vehicle, fc = _world(scn, planned, options.quality, data_factory or mujoco.MjData, options.keep_clear)
    chain = heading_chain(scn, name)
    heading_ref = heading_reference(planned, name, duration + 5.0)
    grid = np.arange(n_steps + 1) * dt
    elev_raw = np.asarray(cam.elevation(grid), dtype=float)
    elev_cmd = zero_phase_lowpass(grid, elev_raw) if grid.size > 20 else elev_raw
    head_raw = np.asarray(cam.heading(grid), dtype=float)
    pois = poi_rows(planned, grid)
    limits = GimbalLimits()
    cam_id = model.camera("onboard").id
    fovy = math.radians(float(model.cam_fovy[cam_id]))
    cam_spec = scn.camera_model
    cam_name = cam_spec.model if options.camera is None else options.camera
    targets = FlightTargets(controller=name, video=bool(options.video), heading=head_raw, elevation=elev_raw,
                            elevation_cmd=elev_cmd, poi=pois, limits=limits, fovy=fovy, width=options.width,
                            height=options.height, fps=options.fps, steps_per_frame=clock.steps_per_frame,
                            hull=vehicle_hull(model, vehicle.body_id), ground_z_m=ground_height(model),
                            sight=None if pois is None else scenario_sight_lines(scn, model),
                            frame=None if pois is None else frame_rows(planned, grid),
                            camera_model=cam_name)
    psi0 = float(head_raw[0])

    sensing = _estimator_hook(scn, dt, ground_height(model))
    hooks: list = [] if sensing is None else [sensing]
    estimator = None if isinstance(sensing, SensorHook) else sensing  # the EKF's, for its scores
    chain_hook = heading_input = None
    if heading_hook is not None:
        hooks.append(heading_hook)
    elif options.external_heading:
        heading_input = HeadingInput(psi0)
        hooks.append(heading_input)
    else:
        chain_hook = HeadingChainHook(chain, heading_ref, psi0)
        hooks.append(chain_hook)
    from longtake.control.yaw_limits import HeadingLimiter

    yaw_limits = scn.sim.yaw_limits
    hooks.append(YawStage(NMFCYaw(dt=dt, limits=yaw_limits), HeadingLimiter(yaw_limits, dt)))
    cam_model = model_hook = None
    effects = bool(options.video) and (options.rolling_shutter_s > 0 or options.exposure_s > 0)
    # the ideal camera is the virtual gimbal itself: no hook, unless the effects need its pose at
    # every step (the same function, so the same orientation)
    if cam_name != "ideal" or effects:
        from longtake.sim.camera import make_camera_model

        cam_model = make_camera_model(cam_name, eis=cam_spec.eis, gimbal=cam_spec.gimbal, dt=dt, limits=limits,
                                      fovy=fovy, aspect=options.width / options.height)
        model_hook = CameraModelHook(cam_model, elev_cmd)
        hooks.append(model_hook)
    camera = None
    if options.video:
        from longtake.scoring.jolts import ImageMotionMeter
        from longtake.sim.gimbal import VirtualGimbal
        from longtake.sim.renderer import OnboardRenderer
        from longtake.sim.video import VideoWriter

        renderer = OnboardRenderer(model, "onboard", options.width, options.height, quality=options.quality)
        try:
            writer = None if options.video_path is None else VideoWriter(options.video_path, options.fps,
                                                                         options.width, options.height)
        except BaseException:
            renderer.close()
            raise
        camera = CameraHook(clock, VirtualGimbal(model, "onboard", limits=limits), renderer, elev_cmd, pois,
                            writer=writer, meter=ImageMotionMeter(factor=max(2, options.width // 160)))
        camera.circle = getattr(cam_model, "outside_circle", None)
        if effects:
            camera.set_effects(options.rolling_shutter_s, options.exposure_s, dt)
        hooks.append(camera)
    if options.progress:
        video = ", video" if options.video else ""
        hooks.append(ProgressHook(duration, f"{scn.name} ({name}{video})"))
    reference = SampledReference(traj, dt, duration)
    loop = FlightLoop(vehicle, fc, control_dt=dt, wind_estimate=wind_told(scn), reference=reference,
                      hooks=hooks)
    return Flight(options, planned, model, data, vehicle, loop, chain, heading_ref, chain_hook, heading_input,
                  camera, targets, n_steps, duration, psi0, reference, estimator, model_hook)
