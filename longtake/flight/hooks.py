"""The hooks of the flight loop (:mod:`longtake.flight.loop`): sensors, the heading chain of Fig. 7,
the NMFC yaw stage (Sec. IV-A), the virtual gimbal with the onboard camera, a progress bar.

Each is a small object with ``reset(loop)``, ``before_step(step)``, ``after_step(step)`` and
``close(failed)``, run in the order the loop was given them; what one produces the next reads
from the :class:`~longtake.flight.step.Step` (typed fields, no keys).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from longtake.control.flight_controller import HeadingCommand
from longtake.angles import wrap_angle
from longtake.control.nmfc import NMFCYaw
from longtake.flight.loop import FlightLoop
from longtake.flight.step import Hook, Step

__all__ = ["SensorHook", "HeadingChainHook", "HeadingInput", "YawStage", "CameraModelHook", "FrameRecord", "CameraHook",
           "ProgressHook", "marker_near"]


class SensorHook(Hook):
    """Measurement noise: ``step.measured = sensor.measure(step.state)`` (the sensor reset with
    the flight, so every flight sees the same draws)."""

    def __init__(self, sensor) -> None:
        self.sensor = sensor

    def reset(self, loop: FlightLoop) -> None:
        self.sensor.reset()

    def before_step(self, step: Step) -> None:
        step.measured = self.sensor.measure(step.state)


class HeadingChainHook(Hook):
    """The heading reference chain (Fig. 7): ``chain.step(t, ref_fn)`` every T_S gives
    ``step.heading_ref`` = (psi, r, r_dot), the oversampled virtual model's output z_S (7).

    Args:
        chain: a heading reference generator (``HeadingController`` or ``PDHeadingTracker``).
        ref_fn: the previewed camera references, ``ref_fn(times) -> (n, 3)`` (psi, r, r_dot).
        psi0: the heading the virtual model starts at [rad].

    ``compute_s``: time spent in ``chain.step`` this flight [s].
    """

    def __init__(self, chain, ref_fn, psi0: float) -> None:
        self.chain = chain
        self.ref_fn = ref_fn
        self.psi0 = float(psi0)
        self.compute_s = 0.0
        self.last = None
        self._next_start: float | None = None

    def start_next_at(self, psi: float) -> None:
        """The next :meth:`reset` (only that one) starts the virtual model at ``psi`` [rad]
        instead of ``psi0``: a hook that resets before this one and knows a better take-off
        heading (the online planner's window 0) sets it, and nothing needs restoring after."""
        self._next_start = float(psi)

    def reset(self, loop: FlightLoop) -> None:
        psi, self._next_start = (self.psi0 if self._next_start is None else self._next_start), None
        self.chain.reset(psi, 0.0, 0.0)
        self.compute_s = 0.0

    def before_step(self, step: Step) -> None:
        c0 = time.perf_counter()
        h = self.chain.step(step.t, self.ref_fn)
        self.compute_s += time.perf_counter() - c0
        self.last = h
        step.heading_ref = (h.psi, h.r, h.r_dot)


class HeadingInput(Hook):
    """The heading reference from outside (a policy's action, :mod:`longtake.env`): ``set(psi,
    r, r_dot)`` before each step; ``step.heading_ref`` is the value set last."""

    def __init__(self, psi0: float) -> None:
        self.psi0 = float(psi0)
        self.value = (self.psi0, 0.0, 0.0)

    def reset(self, loop: FlightLoop) -> None:
        self.value = (self.psi0, 0.0, 0.0)

    def set(self, psi: float, r: float, r_dot: float) -> None:
        self.value = (float(psi), float(r), float(r_dot))

    def before_step(self, step: Step) -> None:
        step.heading_ref = self.value


class YawStage(Hook):
    """The NMFC feedback stage (Sec. IV-A): the measured yaw and rate and the heading reference
    give the yaw torque; sets ``step.yaw`` and ``step.heading`` (no torque on the final row).

    With a ``limiter`` (:class:`~longtake.control.yaw_limits.HeadingLimiter`, started at the
    vehicle's yaw) the command is ``step.heading_ref`` kept within the vehicle's yaw rate and
    acceleration (unchanged where it already is); ``limited_steps`` counts the steps where it
    was not.
    """

    def __init__(self, nmfc: NMFCYaw, limiter=None) -> None:
        self.nmfc = nmfc
        self.limiter = limiter
        self.limited_steps = 0

    def reset(self, loop: FlightLoop) -> None:
        self.nmfc.reset()
        self.limited_steps = 0
        if self.limiter is not None:
            R = loop.state.R_world_body
            self.limiter.reset(math.atan2(R[1, 0], R[0, 0]), float(loop.state.omega_body[2]))

    def before_step(self, step: Step) -> None:
        psi, r, r_dot = step.heading_ref
        if self.limiter is not None and not step.final:
            psi, r, r_dot = self.limiter.step(psi, r, r_dot)
            self.limited_steps += self.limiter.limited
        R = step.measured.R_world_body
        yaw = psi + wrap_angle(math.atan2(R[1, 0], R[0, 0]) - psi)
        step.yaw = yaw
        tau = None if step.final else self.nmfc.step(psi, r, r_dot, yaw, float(step.measured.omega_body[2]))
        step.heading = HeadingCommand(psi, r, r_dot, tau)


class CameraModelHook(Hook):
    """The camera model (``eis`` or ``gimbal``, :mod:`longtake.sim.camera`) at every control step:
    ``step.camera = model.step(true attitude, measured attitude, heading_ref psi,
    elevation_cmd[k])``, the pose the onboard camera is rendered with and the flight is scored on
    (the ideal camera needs no hook: it is the virtual gimbal itself)."""

    def __init__(self, model, elevation_cmd) -> None:
        self.model = model
        self.set_elevation(elevation_cmd)

    def set_elevation(self, elevation_cmd) -> None:
        """The elevation command (N,) on the T_S grid [rad] from now on (the online planner's)."""
        self.elevation_cmd = np.asarray(elevation_cmd, dtype=float)
        self._n = self.elevation_cmd.size

    def reset(self, loop: FlightLoop) -> None:
        self.model.reset()

    def before_step(self, step: Step) -> None:
        k = min(step.k, self._n - 1)
        step.camera = self.model.step(step.state.R_world_body, step.measured.R_world_body, step.heading_ref[0],
                                      float(self.elevation_cmd[k]))


@dataclass(frozen=True)
class FrameRecord:
    """One onboard frame: the control step it was taken on; the POI marker found in it (u, v)
    and the POI's geometric projection (u, v) [px] (None when no POI is framed or not found)."""

    step: int
    marker_px: tuple[float, float] | None = None
    projection_px: tuple[float, float] | None = None


def marker_near(frame: np.ndarray, proj: np.ndarray, radius_px: float):
    """(u, v) of the POI marker found within ``radius_px`` of its projection, or None.

    Only a window around the projection is searched (a full-frame labelling is costly: bench/README.md);
    a blob cut by the window's or the image's edge is partly hidden, and its
    centroid would be biased, so it does not count.
    """
    from longtake.scoring.framing import find_marker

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


class CameraHook(Hook):
    """The virtual gimbal and the onboard camera on frame steps (video rate, simulation clock).

    On a step where ``clock`` has a frame due, the camera is pointed: at the pose a camera model
    hook put in ``step.camera`` (eis, gimbal) or, without one, by the virtual gimbal (heading: the
    heading reference's psi, which the drone's yaw follows, the pan limited to the cone;
    elevation: ``elevation_cmd[k]``). The view is rendered (an EIS crop's pixels outside the
    fisheye's circle black), written to ``writer`` (if any), fed to ``meter`` (if any) and
    searched for the POI marker where ``poi_rows[k]`` is finite.

    Args:
        clock: the frame clock (``FrameClock``).
        gimbal, renderer: ``VirtualGimbal`` and ``OnboardRenderer`` of the loop's model.
        elevation_cmd: (N,) elevation command on the T_S grid [rad].
        poi_rows: (N, 3) framed POI per step, NaN rows where none (or None).
        writer: a ``VideoWriter`` (or None); meter: an ``ImageMotionMeter`` (or None).

    ``frames`` holds a :class:`FrameRecord` per frame; ``last_frame`` the last image;
    ``compute_s`` the time spent rendering and encoding [s]. ``close`` finalises the video (or
    aborts it on a failure) and closes the renderer unless ``keep_renderer`` (set for flights
    flown again, the environment's episodes; then ``renderer.close()`` is the owner's).
    """

    def __init__(self, clock, gimbal, renderer, elevation_cmd, poi_rows=None, writer=None, meter=None) -> None:
        self.clock, self.gimbal, self.renderer = clock, gimbal, renderer
        self.elevation_cmd = np.asarray(elevation_cmd, dtype=float)
        self.poi_rows = poi_rows
        self.writer, self.meter = writer, meter
        self.frames: list[FrameRecord] = []
        self.last_frame: np.ndarray | None = None
        self.compute_s = 0.0
        self.keep_renderer = False
        self.circle = None
        self._data = None
        self._rays_cam = None
        self.history = None
        self.rolling_shutter_s = self.exposure_s = 0.0
        self._pixel_rays_cache = None

    def set_effects(self, rolling_shutter_s: float, exposure_s: float, dt: float) -> None:
        """Render with a rolling shutter of readout ``rolling_shutter_s`` and a motion blur of
        exposure ``exposure_s`` [s] (``sim/camera/effects.py``; needs ``step.camera`` at every
        step, from a camera model hook); ``dt``: the control period [s]."""
        from longtake.sim.camera.effects import OrientationHistory

        self.rolling_shutter_s, self.exposure_s = float(rolling_shutter_s), float(exposure_s)
        self.history = OrientationHistory(self.rolling_shutter_s + self.exposure_s, dt)

    def _effects(self, frame: np.ndarray, t: float, R_ref: np.ndarray) -> np.ndarray:
        from longtake.sim.camera.effects import motion_blur, rolling_shutter, row_times

        r = self.renderer
        rows = row_times(t, r.height, self.rolling_shutter_s)
        rays = self._pixel_rays()
        if self.exposure_s > 0:
            n = min(16, max(2, int(math.ceil(self.exposure_s / 0.002))))
            offs = -self.exposure_s * (1.0 - (np.arange(n) + 0.5) / n)
            if self.rolling_shutter_s > 0:
                R_sub = self.history.at((rows[None, :] + offs[:, None]).ravel()).reshape(n, r.height, 3, 3)
            else:
                R_sub = self.history.at(t + offs)
            return motion_blur(frame, r.focal_px, R_ref, R_sub, rays)
        return rolling_shutter(frame, r.focal_px, R_ref, self.history.at(rows), rays)

    def _pixel_rays(self) -> np.ndarray:
        if self._pixel_rays_cache is None:
            from longtake.sim.camera.effects import pixel_rays

            r = self.renderer
            self._pixel_rays_cache = pixel_rays(r.width, r.height, r.focal_px)
        return self._pixel_rays_cache

    def _point(self, data, R_world_cam: np.ndarray) -> None:
        """Set the camera to ``R_world_cam`` relative to its parent body, now."""
        import mujoco

        from longtake.sim.gimbal import mat_to_quat_wxyz

        g = self.gimbal
        R_wp = data.xmat[g.parent_id].reshape(3, 3)
        g.model.cam_quat[g.cam_id] = mat_to_quat_wxyz(R_wp.T @ R_world_cam)
        mujoco.mj_camlight(g.model, data)

    def _rays(self) -> np.ndarray:
        """(H, W, 3) unit rays of the pixels in the camera frame (MuJoCo: -z forward, y up)."""
        if self._rays_cam is None:
            r = self.renderer
            f = r.focal_px
            u = (np.arange(r.width) + 0.5 - 0.5 * r.width) / f
            v = -(np.arange(r.height) + 0.5 - 0.5 * r.height) / f
            rays = np.stack(np.broadcast_arrays(u[None, :], v[:, None], -np.ones((1, 1))), axis=-1)
            self._rays_cam = (rays / np.linalg.norm(rays, axis=-1, keepdims=True)).astype(np.float32)
        return self._rays_cam

    def reset(self, loop: FlightLoop) -> None:
        self._data = loop.vehicle.data
        self.frames = []
        self.last_frame = None
        self.compute_s = 0.0
        self.gimbal.reset()
        if self.history is not None:
            self.history.reset()
        if self.meter is not None:
            self.meter.reset()

    def before_step(self, step: Step) -> None:
        k = step.k
        if self.history is not None:
            self.history.push(step.t, step.camera.R_world_cam)
        if not self.clock.is_due(k):
            return
        from longtake.scoring.framing import project_point

        c0 = time.perf_counter()
        data = self._data
        pose = step.camera
        if pose is None:
            self.gimbal.apply(data, step.heading_ref[0], float(self.elevation_cmd[k]))
        else:
            self._point(data, pose.R_world_cam)
        frame = self.renderer.render(data)
        if self.history is not None:
            frame = self._effects(frame, step.t, pose.R_world_cam)
        if pose is not None and pose.out_of_image and self.circle is not None:
            frame[self.circle(self._rays())] = 0
        self.last_frame = frame
        if self.writer is not None:
            self.writer.write(frame)
        if self.meter is not None:
            self.meter.step(frame)
        rec = FrameRecord(k)
        if self.poi_rows is not None and np.all(np.isfinite(self.poi_rows[k])):
            r = self.renderer
            cam = self.gimbal.cam_id
            R_wc = data.cam_xmat[cam].reshape(3, 3)
            proj = project_point(self.poi_rows[k], data.cam_xpos[cam], R_wc, r.fovy, r.width, r.height)
            uv = marker_near(frame, proj, 0.1 * r.width)
            if uv is not None:
                rec = FrameRecord(k, (float(uv[0]), float(uv[1])), (float(proj[0]), float(proj[1])))
        self.frames.append(rec)
        self.compute_s += time.perf_counter() - c0

    def close(self, failed: bool) -> None:
        try:
            if self.writer is not None:
                if failed:
                    self.writer.abort()
                else:
                    self.writer.close()
        finally:
            if not self.keep_renderer:
                self.renderer.close()


class ProgressHook(Hook):
    """A tqdm bar of the simulated time (on a terminal only: no carriage-return lines in logs)."""

    def __init__(self, total_s: float, desc: str, every: int = 200) -> None:
        self.total_s, self.desc, self.every = float(total_s), desc, int(every)
        self.bar = None
        self._dt = 0.0

    def reset(self, loop: FlightLoop) -> None:
        from tqdm import tqdm

        self._dt = loop.control_dt
        self.bar = tqdm(total=round(self.total_s, 2), unit="s", desc=self.desc, leave=False, disable=None,
                        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s sim [{elapsed}<{remaining}]")

    def after_step(self, step: Step) -> None:
        if step.k % self.every == self.every - 1:
            self.bar.update(self.every * self._dt)

    def close(self, failed: bool) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
