"""``longtake run``: plan, fly, film and score one scenario (DESIGN.md "Data flow").

The loop, at every control step T_S (dm_control's before_step / physics.step / after_step shape):

1. the trajectory reference p, v, a, j at t (sampled once on the T_S grid);
2. the heading chain of Fig. 7 (MPC every T_MPC on model (8), FOH (6), oversampled virtual model
   (7)) gives psi_ref, r_ref, r_dot_ref and the feedforward; the NMFC stage turns them and the
   measured yaw into the yaw torque (Sec. IV-A);
3. the cascaded position/attitude controller and the mixer give the rotor thrusts; MuJoCo steps
   T_S / physics step times with drag and wind;
4. on frame steps (video rate, on the simulation clock) the virtual gimbal points the camera
   (heading: the chain's psi_ref, which the drone's yaw follows, the relative pan limited to the
   cone; elevation: the zero-phase filtered elevation reference) and the onboard camera is
   rendered and piped to ffmpeg.

After the flight the camera orientation of every control step is rebuilt with the same gimbal
function, the framing error and jolts are scored at the video rate (the same numbers with and
without video), and the files are written atomically.
"""
from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path

import numpy as np

from longtake.errors import LongtakeError
from longtake.outputs import FLIGHT_HEADER, write_csv, write_metrics_json
from longtake.pipeline import PlannedScenario, plan_scenario, write_plan_outputs
from longtake.planning.flight_plan import AngleMode
from longtake.scenario import Scenario

__all__ = ["FlightFailed", "RunOptions", "RunResult", "run_scenario", "CONTROLLER_VARIANTS"]

#: scenario/CLI controller names -> heading reference generator variants (control/heading.py)
CONTROLLER_VARIANTS = {"foh_mpc": "foh", "zoh_mpc": "zoh", "full_rate_mpc": "full_rate", "pd": "pd"}


class FlightFailed(LongtakeError):
    """The simulated flight diverged or crashed; what was logged before is kept on disk."""


@dataclasses.dataclass(frozen=True)
class RunOptions:
    """How to run a scenario (overrides of its file).

    video: render the onboard video (None: the scenario's ``render.enabled``).
    controller: heading controller name (None: the scenario's).
    horizon: receding horizon override (None: the scenario's; 0: whole plan).
    restarts: a second start of the times of flight (``plan_trajectory``).
    width, height, fps, quality: render overrides (None: the scenario's).
    progress: show progress bars (planning, then the flight) on stderr when it is a terminal;
    plots: write the PNG plots.
    max_duration_s: stop the flight early (tests); None flies the whole plan plus its margin.
    """

    video: bool | None = None
    controller: str | None = None
    horizon: int | None = None
    restarts: bool = False
    width: int | None = None
    height: int | None = None
    fps: int | None = None
    quality: bool | None = None
    progress: bool = True
    plots: bool = True
    max_duration_s: float | None = None

    def __post_init__(self) -> None:
        if self.controller is not None and self.controller not in CONTROLLER_VARIANTS:
            raise LongtakeError(f"unknown controller {self.controller!r}: choose one of "
                                f"{', '.join(CONTROLLER_VARIANTS)}", field="--controller")


@dataclasses.dataclass
class RunResult:
    metrics: dict
    out_dir: Path
    planned: PlannedScenario
    log: dict


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def _poi_rows(planned: PlannedScenario, t: np.ndarray) -> np.ndarray | None:
    """(T, 3) POI position where both camera angles of the leg point at a POI, NaN elsewhere."""
    plan = planned.scenario.plan
    legs = planned.result.trajectory.segment_index(t)
    out = np.full((t.size, 3), np.nan)
    any_poi = False
    for i, w in enumerate(plan.waypoints[1:]):
        h, e = w.heading, w.elevation
        if h is not None and e is not None and h.mode is AngleMode.POI and e.mode is AngleMode.POI:
            if np.allclose(h.poi_position, e.poi_position):
                out[legs == i] = h.poi_position
                any_poi = True
    return out if any_poi else None


def _build_sim(scn: Scenario, planned: PlannedScenario, quality: bool):
    import mujoco

    from longtake.control.flight_controller import FlightController, FlightControllerParams
    from longtake.flight import FlightLoop
    from longtake.sim.vehicle import Vehicle, VehicleParams
    from longtake.sim.wind import Wind, WindParams
    from longtake.sim.world import build_world

    path = planned.result.trajectory.evaluate(planned.result.trajectory.sample(2.0))
    model = build_world(scn.plan.pois, quality=quality, seed=scn.seed, keep_clear=[path])
    model.opt.timestep = scn.sim.physics_dt
    data = mujoco.MjData(model)
    w = scn.wind
    wind = Wind(WindParams(mean=tuple(w.mean), intensity=w.gust_intensity,
                           time_constant=w.gust_time_constant, seed=w.seed))
    vehicle = Vehicle(model, data, VehicleParams(drag=scn.plan.limits.drag), wind)
    believed_mass = vehicle.mass * (1.0 + scn.sim.mass_error)
    # what the drag feedforward knows of the wind (sim.wind_estimate): estimated online (observer),
    # the scenario's true mean (the paper's idealisation) or nothing
    observer = scn.sim.wind_observer_s if scn.sim.wind_estimate == "observer" else None
    fc = FlightController(FlightControllerParams(mass=believed_mass, drag=scn.plan.limits.drag,
                                                 dt=scn.sim.control_dt, wind_observer_s=observer))
    told = tuple(w.mean) if scn.sim.wind_estimate == "true_mean" else (0.0, 0.0, 0.0)
    loop = FlightLoop(vehicle, fc, control_dt=scn.sim.control_dt, wind_estimate=told)
    return model, data, vehicle, loop


def _heading_chain(scn: Scenario, name: str):
    from longtake.control.heading import make_heading_controller
    from longtake.control.tuning import load_tuned_settings

    settings = load_tuned_settings(scn.camera.tuning)
    if abs(settings.t_s - scn.sim.control_dt) > 1e-12:
        settings = dataclasses.replace(settings, t_s=scn.sim.control_dt)
    return make_heading_controller(CONTROLLER_VARIANTS[name], settings)


class _RefTable:
    """Camera heading state (psi, r, r_dot) tabulated on the T_S grid (looked up by the MPC)."""

    def __init__(self, camera, dt: float, t_end: float) -> None:
        self.dt = dt
        n = int(math.ceil(t_end / dt)) + 1
        self.t = np.arange(n) * dt
        self.z = np.asarray(camera.heading_state(self.t), dtype=float)
        self.camera = camera

    def __call__(self, times: np.ndarray) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        k = np.rint(times / self.dt).astype(int)
        if np.all((k >= 0) & (k < self.t.size)) and np.allclose(k * self.dt, times, atol=1e-7):
            return self.z[k]
        return np.asarray(self.camera.heading_state(times), dtype=float)


def _marker_near(frame: np.ndarray, proj: np.ndarray, radius_px: float):
    """(u, v) of the POI marker found within ``radius_px`` of its projection, or None.

    Only a window around the projection is searched (a full-frame labelling costs ~20 ms at
    640 x 360); a blob cut by the window's or the image's edge is partly hidden, and its
    centroid would be biased, so it does not count.
    """
    from longtake.scoring import find_marker

    h, w = frame.shape[:2]
    if not np.all(np.isfinite(proj)):
        return None
    r = int(math.ceil(radius_px))
    c0, r0 = max(0, int(proj[0]) - r), max(0, int(proj[1]) - r)
    c1, r1 = min(w, int(proj[0]) + r + 1), min(h, int(proj[1]) + r + 1)
    if c1 <= c0 or r1 <= r0:
        return None
    det = find_marker(frame[r0:r1, c0:c1], near=(proj[0] - c0, proj[1] - r0), max_distance_px=radius_px)
    if det is None or det.touches_border:
        return None
    return det.u + c0, det.v + r0


def run_scenario(scn: Scenario, out_dir: str | os.PathLike, options: RunOptions = RunOptions()) -> RunResult:
    """Plan, simulate, (render,) score and write every output of ``longtake run`` under ``out_dir``.

    Raises:
        FlightFailed: the flight crashed or diverged (flight.csv and metrics.json of what was
            flown are still written).
    """
    from longtake.control.elevation import zero_phase_lowpass
    from longtake.control.nmfc import NMFCYaw
    from longtake.control.flight_controller import HeadingCommand
    from longtake.flight import sampled_reference
    from longtake.scoring import angles_from_axis, desired_axes, framing_error, score_flight
    from longtake.sim.errors import FlightError
    from longtake.sim.gimbal import GimbalLimits, camera_orientation
    from longtake.sim.renderer import FrameClock

    out_dir = Path(out_dir)
    render = scn.render
    video = render.enabled if options.video is None else options.video
    width = options.width or render.width
    height = options.height or render.height
    fps = options.fps or render.fps
    quality = render.quality if options.quality is None else options.quality
    ctrl_name = options.controller or scn.camera.controller

    planned = plan_scenario(scn, options.horizon, restarts=options.restarts, progress=options.progress)
    metrics = write_plan_outputs(out_dir, planned, plot=options.plots)
    traj, cam = planned.result.trajectory, planned.camera

    dt = scn.sim.control_dt
    duration = traj.duration + scn.sim.duration_margin_s
    if options.max_duration_s is not None:
        duration = min(duration, options.max_duration_s)
    n_steps = int(math.ceil(duration / dt - 1e-9))
    clock = FrameClock(fps, dt)

    model, data, vehicle, loop = _build_sim(scn, planned, quality)
    chain = _heading_chain(scn, ctrl_name)
    nmfc = NMFCYaw(dt=dt)
    ref_table = _RefTable(cam, dt, duration + 5.0)
    heading_ref = ref_table
    if CONTROLLER_VARIANTS[ctrl_name] != "pd" and scn.camera.reference_filter_hz > 0:
        from longtake.control.heading import ZeroPhaseReference

        # the planned reference is known ahead: low-pass it without lag for the predictive chain
        heading_ref = ZeroPhaseReference(ref_table, 0.0, float(ref_table.t[-1]), dt, scn.camera.reference_filter_hz)
    grid = np.arange(n_steps + 1) * dt
    reference_fn = sampled_reference(traj, dt, duration)  # p, v, a, j tabulated on the T_S grid
    elev_raw = np.asarray(cam.elevation(grid), dtype=float)
    elev_ref = zero_phase_lowpass(grid, elev_raw) if grid.size > 20 else elev_raw
    head_raw = np.asarray(cam.heading(grid), dtype=float)
    limits = GimbalLimits()

    sensor = None
    if scn.sim.sensor_noise.enabled:
        from longtake.sim.sensors import NoisySensor

        sensor = NoisySensor(scn.sim.sensor_noise, seed=scn.seed)
    psi0 = float(head_raw[0])
    loop.reset(position=reference_fn(0.0).p, yaw=psi0)
    chain.reset(psi0, 0.0, 0.0)
    nmfc.reset()

    cam_id = model.camera("onboard").id
    rows = n_steps + 1
    log = {k: np.full((rows, 3), np.nan) for k in ("position", "velocity", "omega", "ref_position", "cam_pos", "wind")}
    log["quat"] = np.full((rows, 4), np.nan)
    log["R_body"] = np.full((rows, 3, 3), np.nan)
    for k in ("t", "psi_cmd", "r_cmd", "yaw", "tau_z"):
        log[k] = np.full(rows, np.nan)

    renderer = writer = meter = None
    gimbal = None
    frames_meta: list[tuple[int, np.ndarray | None]] = []  # (step, detected marker uv or None)
    if video:
        from longtake.jolts import ImageMotionMeter
        from longtake.sim.gimbal import VirtualGimbal
        from longtake.sim.renderer import OnboardRenderer
        from longtake.sim.video import VideoWriter

        renderer = OnboardRenderer(model, "onboard", width, height, quality=quality)
        writer = VideoWriter(out_dir / "onboard.mp4", fps, width, height)
        gimbal = VirtualGimbal(model, "onboard", limits=limits)
        meter = ImageMotionMeter(factor=max(2, width // 160))  # 160 px wide: ~2 ms a frame
    from longtake.scoring import project_point

    poi_rows = _poi_rows(planned, grid)
    bar = None
    if options.progress:
        from tqdm import tqdm

        bar = tqdm(total=round(duration, 2), unit="s", desc=f"{scn.name} ({ctrl_name}{', video' if video else ''})",
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s sim [{elapsed}<{remaining}]", leave=False,
                   disable=None)  # shown on a terminal only (no carriage-return lines in logs)

    t_mpc = 0.0
    t_render = 0.0
    failure: FlightError | None = None
    wall0 = time.perf_counter()
    k = 0
    state = loop.state
    try:
        for k in range(n_steps + 1):
            t = k * dt
            s = state
            log["t"][k] = s.t
            log["position"][k] = s.position
            log["velocity"][k] = s.velocity
            log["quat"][k] = s.quat_wxyz
            log["omega"][k] = s.omega_body
            log["R_body"][k] = s.R_world_body
            ref = reference_fn(t)
            log["ref_position"][k] = ref.p
            log["cam_pos"][k] = data.cam_xpos[cam_id]
            log["wind"][k] = vehicle.wind.velocity()
            c0 = time.perf_counter()
            h = chain.step(t, heading_ref)
            t_mpc += time.perf_counter() - c0
            sm = s if sensor is None else sensor.measure(s)   # what the controllers see
            R = sm.R_world_body
            yaw_meas = math.atan2(R[1, 0], R[0, 0])
            yaw = h.psi + float(_wrap(yaw_meas - h.psi))
            log["psi_cmd"][k] = h.psi
            log["r_cmd"][k] = h.r
            log["yaw"][k] = yaw
            if renderer is not None and clock.is_due(k):
                c0 = time.perf_counter()
                gimbal.apply(data, h.psi, float(elev_ref[k]))
                frame = renderer.render(data)
                writer.write(frame)
                meter.step(frame)
                uv = None
                if poi_rows is not None and np.all(np.isfinite(poi_rows[k])):
                    R_wc = data.cam_xmat[cam_id].reshape(3, 3)
                    proj = project_point(poi_rows[k], data.cam_xpos[cam_id], R_wc, renderer.fovy, width, height)
                    uv = _marker_near(frame, proj, 0.1 * width)
                    if uv is not None:
                        uv = np.array([uv[0], uv[1], proj[0], proj[1]])
                frames_meta.append((k, uv))
                t_render += time.perf_counter() - c0
            if k == n_steps:
                break
            tau = nmfc.step(h.psi, h.r, h.r_dot, yaw, float(sm.omega_body[2]))
            log["tau_z"][k] = tau
            state = loop.step(ref, HeadingCommand(h.psi, h.r, h.r_dot, tau), measured=None if sensor is None else sm)
            if bar is not None and k % 200 == 199:
                bar.update(200 * dt)
    except FlightError as err:
        failure = err
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            if failure is None:
                writer.close()
            else:
                writer.abort()
        if renderer is not None:
            renderer.close()
    wall = time.perf_counter() - wall0
    flown = {key: v[: k + 1] for key, v in log.items()}  # rows 0..k were logged (a fault: during step k)
    flown_s = float(flown["t"][-1] - flown["t"][0]) if flown["t"].size > 1 else 0.0

    # Camera orientation at every logged step, exactly as the gimbal set it on frame steps.
    m = flown["t"].size
    R_cam = np.empty((m, 3, 3))
    clamped = np.zeros(m, dtype=bool)
    for i in range(m):
        g = camera_orientation(flown["R_body"][i], flown["psi_cmd"][i], float(elev_ref[i]), limits)
        R_cam[i] = g.R_world_cam
        clamped[i] = g.clamped
    axis = -R_cam[:, :, 2]
    cam_heading, cam_elev = angles_from_axis(axis)
    cam_heading = head_raw[:m] + _wrap(cam_heading - head_raw[:m])
    pois = None if poi_rows is None else poi_rows[:m]
    desired = desired_axes(head_raw[:m], elev_raw[:m], flown["cam_pos"], pois)
    ferr = framing_error(axis, desired)

    fovy = math.radians(float(model.cam_fovy[cam_id]))
    metrics_flight: dict = {"controller": ctrl_name, "video": bool(video), "flown_s": flown_s}
    jolt_series = None
    if m >= 5 * clock.steps_per_frame:
        # Scored on every control step (jolts after resampling at the video rate): the frames are
        # taken on the nearest control step, and scoring the dense log keeps that jitter (< T_S/2)
        # out of the numbers, which are then the same with and without video.
        sc = score_flight(flown["t"], R_cam, desired, cam_pos=flown["cam_pos"], poi_world=pois,
                          fovy=fovy, width=width, height=height, fps=fps, clamped=clamped)
        metrics_flight.update(sc.summary())
        jolt_series = (sc.motion.t_jerk, np.degrees(np.linalg.norm(sc.motion.jerk, axis=1)))
    e = np.linalg.norm(flown["position"] - flown["ref_position"], axis=1)
    metrics_flight["tracking_rms_m"] = float(np.sqrt(np.mean(e**2))) if e.size else None
    metrics_flight["tracking_max_m"] = float(np.max(e)) if e.size else None
    yaw_err = flown["yaw"] - flown["psi_cmd"]
    metrics_flight["yaw_tracking_rms_deg"] = float(np.degrees(np.sqrt(np.nanmean(yaw_err**2))))
    metrics_flight["heading_ref_lag_rms_deg"] = float(np.degrees(np.sqrt(np.mean((flown["psi_cmd"] - head_raw[:m]) ** 2))))
    metrics_flight["real_time_factor"] = flown_s / wall if wall > 0 else None
    metrics_flight["wall_s"] = wall
    metrics_flight["compute"] = {
        "heading_chain_s": t_mpc,
        "heading_chain_s_per_flight_s": t_mpc / flown_s if flown_s > 0 else None,
        "render_encode_s": t_render,
        "frames": len(frames_meta),
    }
    if meter is not None and len(meter.shifts) > 3:
        from longtake.jolts import image_jolt_score

        ij, _ = image_jolt_score(meter.motion(), fps, 0.5 * height / math.tan(0.5 * fovy))
        metrics_flight["image_jolt_score"] = ij
    det = [uv for _, uv in frames_meta if uv is not None]
    if det:
        d = np.array(det)
        disc = np.hypot(d[:, 0] - d[:, 2], d[:, 1] - d[:, 3])
        off = np.hypot(d[:, 0] - 0.5 * width, d[:, 1] - 0.5 * height)
        n_poi = sum(1 for kk, _ in frames_meta if poi_rows is not None and np.all(np.isfinite(poi_rows[kk])))
        metrics_flight["image"] = {
            "marker_frames": int(len(det)),
            "poi_frames": int(n_poi),
            "marker_vs_projection_rms_px": float(np.sqrt(np.mean(disc**2))),
            "marker_vs_projection_max_px": float(np.max(disc)),
            "framing_rms_px_measured": float(np.sqrt(np.mean(off**2))),
        }
    if failure is not None:
        metrics_flight["error"] = str(failure)
    metrics["flight"] = metrics_flight

    cols = [flown["t"], *flown["position"].T, *flown["velocity"].T, *flown["quat"].T, *flown["omega"].T,
            np.degrees(cam_heading), np.degrees(cam_elev), np.degrees(head_raw[:m]), np.degrees(elev_raw[:m]),
            np.degrees(ferr), np.degrees(flown["psi_cmd"]), np.degrees(flown["yaw"]), np.degrees(elev_ref[:m]),
            clamped.astype(int), *flown["ref_position"].T, *flown["wind"].T]
    header = FLIGHT_HEADER + ["heading_cmd_deg", "yaw_deg", "elevation_cmd_deg", "gimbal_clamped",
                              "x_ref", "y_ref", "z_ref", "wind_x", "wind_y", "wind_z"]
    write_csv(out_dir / "flight.csv", header, cols)
    plot_log = {
        "t": flown["t"], "position": flown["position"], "ref_position": flown["ref_position"],
        "cam_heading": cam_heading, "heading_ref": head_raw[:m], "cam_elevation": cam_elev,
        "elevation_ref": elev_raw[:m], "framing_error": ferr, "clamped": clamped,
    }
    if jolt_series is not None:
        plot_log["jolt_t"], plot_log["jolt"] = jolt_series
    if options.plots and m > 2:
        from longtake.report import plot_flight, plot_plan

        plot_flight(out_dir / "flight.png", plot_log)
        plot_plan(out_dir / "plan.png", planned.result, cam,
                  flown={"t": flown["t"], "position": flown["position"], "cam_heading": cam_heading,
                         "cam_elevation": cam_elev})
    write_metrics_json(out_dir / "metrics.json", metrics)
    if failure is not None:
        raise FlightFailed(f"flight failed: {failure} (flight.csv and metrics.json hold what was flown)",
                           file=str(scn.path) if scn.path else None) from failure
    return RunResult(metrics, out_dir, planned, plot_log)
