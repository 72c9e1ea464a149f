"""Score a flight record: camera orientation, framing error, jolts, tracking, compute times.

After the flight the camera orientation of every recorded control step is rebuilt with the
virtual gimbal's own function (``sim.gimbal.camera_orientation``, exactly as the gimbal set it
on frame steps), the framing error is measured against the desired axis (Sec. V: the direction
to the POI on POI legs, the reference angles elsewhere) and the jolts are scored at the video
rate, so the numbers are the same with and without video. :func:`score_record` gives the
``flight`` object of metrics.json; :func:`flight_csv` the columns of flight.csv (README,
"Outputs").
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from longtake.angles import wrap_angle
from longtake.flight.record import FlightRecord
from longtake.outputs import FLIGHT_HEADER

__all__ = ["FlightTargets", "CameraTrack", "ScoredFlight", "camera_track", "score_record", "ground_clearance", "flight_csv",
           "poi_framing",
           "row_framing_error", "rotation_angle", "stabilisation",
           "FLIGHT_CSV_HEADER"]

FLIGHT_CSV_HEADER = FLIGHT_HEADER + ["heading_cmd_deg", "yaw_deg", "elevation_cmd_deg", "gimbal_clamped",
                                     "x_ref", "y_ref", "z_ref", "wind_x", "wind_y", "wind_z", "cam_roll_deg"]


@dataclass(frozen=True)
class FlightTargets:
    """What a flight is scored against, on the T_S grid (row k at k T_S).

    controller: its name; video: whether it was rendered; heading, elevation (N,): the planned
    camera references [rad]; elevation_cmd (N,): the elevation the gimbal is given [rad];
    poi (N, 3): the framed POI, NaN rows where none (None: no POI leg); limits: the gimbal cone;
    fovy [rad], width, height [px], fps [1/s]: the onboard camera; steps_per_frame: T_S per frame;
    hull: the vehicle's collision hull and ground_z_m: the ground plane's height [m], for the
    clearance (``min_height_m``; None: not scored); camera_model: the camera model flown
    (``ideal``, ``eis``, ``gimbal``).
    """

    controller: str
    video: bool
    heading: np.ndarray = field(repr=False)
    elevation: np.ndarray = field(repr=False)
    elevation_cmd: np.ndarray = field(repr=False)
    poi: np.ndarray | None = field(repr=False)
    limits: object
    fovy: float
    width: int
    height: int
    fps: float
    steps_per_frame: float
    hull: object = field(default=None, repr=False)
    ground_z_m: float | None = None
    camera_model: str = "ideal"


@dataclass(frozen=True)
class CameraTrack:
    """The rendered camera over the recorded rows: R_world_cam (m, 3, 3), clamped (m,), the axis'
    heading (unwrapped near the reference) and elevation [rad], framing error [rad] (m,);
    residual (m,): the angle between the rendered camera's orientation and the commanded, level
    one (the ideal camera's) [rad]; out_of_image (m,): the view left the lens' image."""

    R_world_cam: np.ndarray
    clamped: np.ndarray
    heading: np.ndarray
    elevation: np.ndarray
    framing_error: np.ndarray
    desired_axis: np.ndarray
    residual: np.ndarray | None = None
    out_of_image: np.ndarray | None = None

    @property
    def roll(self) -> np.ndarray:
        """The rendered image's roll [rad]: the right axis' angle above the horizontal, signed
        (positive: the camera's right edge above its left; 0: level)."""
        R = self.R_world_cam
        return np.arctan2(R[:, 2, 0], R[:, 2, 1])


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Angle [rad] of ``Ra^T Rb`` for stacks of rotations (m, 3, 3): how far apart they are."""
    tr = np.einsum("nij,nij->n", Ra, Rb)
    return np.arccos(np.clip(0.5 * (tr - 1.0), -1.0, 1.0))


@dataclass
class ScoredFlight:
    """metrics: the ``flight`` object of metrics.json; track: the camera over the rows;
    jolt_series: (t, |jerk| [deg/s^3]) at the video rate, or None for a flight too short."""

    metrics: dict
    track: CameraTrack
    jolt_series: tuple[np.ndarray, np.ndarray] | None


def camera_track(record: FlightRecord, targets: FlightTargets) -> CameraTrack:
    """The rendered camera at every row and its framing error: the camera model's orientation
    where the record has it (``record.cam_R``: eis, gimbal), else the virtual gimbal's (ideal)."""
    from longtake.scoring.framing import angles_from_axis, desired_axes, framing_error
    from longtake.sim.gimbal import camera_orientation

    m = len(record)
    R_cam = np.empty((m, 3, 3))
    clamped = np.zeros(m, dtype=bool)
    for i in range(m):
        g = camera_orientation(record.R_world_body[i], record.heading_cmd[i], float(targets.elevation_cmd[i]),
                               targets.limits)
        R_cam[i] = g.R_world_cam
        clamped[i] = g.clamped
    residual = np.zeros(m)
    out_of_image = np.zeros(m, dtype=bool)
    if record.cam_R is not None:
        commanded = R_cam
        R_cam, clamped = record.cam_R.copy(), record.cam_clamped.copy()
        out_of_image = record.cam_out_of_image.copy()
        residual = rotation_angle(commanded, R_cam)
    axis = -R_cam[:, :, 2]
    heading, elevation = angles_from_axis(axis)
    head_ref = targets.heading[:m]
    heading = head_ref + wrap_angle(heading - head_ref)
    pois = None if targets.poi is None else targets.poi[:m]
    desired = desired_axes(head_ref, targets.elevation[:m], record.cam_pos, pois)
    return CameraTrack(R_cam, clamped, heading, elevation, framing_error(axis, desired), desired, residual,
                       out_of_image)


def stabilisation(track: CameraTrack, targets: FlightTargets) -> dict:
    """metrics.json ``flight.stabilisation``: the camera model, the residual's RMS and largest
    value over the rows [deg] (0 for the ideal camera), and the video frames (on the frame clock's
    rows, with or without video) whose view left the lens' image."""
    m = track.R_world_cam.shape[0]
    r = np.degrees(track.residual) if track.residual is not None and m else np.zeros(0)
    frames = 0
    if track.out_of_image is not None and m:
        rows = np.floor(np.arange(0.0, m / targets.steps_per_frame) * targets.steps_per_frame + 0.5).astype(int)
        frames = int(track.out_of_image[rows[rows < m]].sum())
    return {"model": targets.camera_model,
            "residual_rms_deg": float(np.sqrt(np.mean(r**2))) if r.size else 0.0,
            "residual_max_deg": float(r.max()) if r.size else 0.0,
            "roll_rms_deg": float(np.degrees(np.sqrt(np.mean(track.roll**2)))) if m else 0.0,
            "out_of_image_frames": frames}


def score_record(record: FlightRecord, targets: FlightTargets, *, heading_compute_s: float = 0.0,
                 wall_s: float | None = None, camera=None, failure: BaseException | None = None,
                 estimator=None) -> ScoredFlight:
    """The ``flight`` object of metrics.json for a record.

    Args:
        record: the rows flown.
        targets: the references and camera the flight is scored against.
        heading_compute_s: time spent in the heading chain [s].
        wall_s: wall time of the flight [s] (None: unknown, real_time_factor None).
        camera: the flight's :class:`~longtake.flight.hooks.CameraHook` (video), or None.
        failure: the fault that stopped the flight, or None.
        estimator: the flight's :class:`~longtake.flight.estimator.EstimatorHook`, or None
            (then no ``estimation``).
    """
    from longtake.scoring.framing import score_flight

    track = camera_track(record, targets)
    m = len(record)
    flown_s = record.flown_s
    out: dict = {"controller": targets.controller, "video": bool(targets.video), "flown_s": flown_s,
                 "fps": targets.fps}  # the rate jolts are measured at (the video's)
    jolt_series = None
    if m >= 5 * targets.steps_per_frame:
        # Scored on every control step (jolts after resampling at the video rate): the frames are
        # taken on the nearest control step, and scoring the dense log keeps that jitter (< T_S/2)
        # out of the numbers, which are then the same with and without video.
        pois = None if targets.poi is None else targets.poi[:m]
        sc = score_flight(record.t, track.R_world_cam, track.desired_axis, cam_pos=record.cam_pos, poi_world=pois,
                          fovy=targets.fovy, width=targets.width, height=targets.height, fps=targets.fps,
                          clamped=track.clamped)
        out.update(sc.summary())
        jolt_series = (sc.motion.t_jerk, np.degrees(np.linalg.norm(sc.motion.jerk, axis=1)))
    out.update(poi_framing(record, track, targets))
    e = record.position_error
    out["tracking_rms_m"] = float(np.sqrt(np.mean(e**2))) if e.size else None
    out["tracking_max_m"] = float(np.max(e)) if e.size else None
    yaw_err = record.yaw_measured - record.heading_cmd
    out["yaw_tracking_rms_deg"] = float(np.degrees(np.sqrt(np.nanmean(yaw_err**2))))
    out["heading_ref_lag_rms_deg"] = float(np.degrees(np.sqrt(np.mean((record.heading_cmd - targets.heading[:m]) ** 2))))
    out.update(ground_clearance(record, targets.hull, targets.ground_z_m, failure))
    out["stabilisation"] = stabilisation(track, targets)
    out["real_time_factor"] = flown_s / wall_s if wall_s else None
    out["wall_s"] = wall_s
    frames = [] if camera is None else camera.frames
    out["compute"] = {
        "heading_chain_s": heading_compute_s,
        "heading_chain_s_per_flight_s": heading_compute_s / flown_s if flown_s > 0 else None,
        "render_encode_s": 0.0 if camera is None else camera.compute_s,
        "frames": len(frames),
    }
    meter = None if camera is None else camera.meter
    if meter is not None and len(meter.shifts) > 3:
        from longtake.scoring.jolts import image_jolt_score

        ij, _ = image_jolt_score(meter.motion(), targets.fps, 0.5 * targets.height / math.tan(0.5 * targets.fovy))
        out["image_jolt_score"] = ij
    det = [(*f.marker_px, *f.projection_px) for f in frames if f.marker_px is not None]
    if det:
        d = np.array(det)
        disc = np.hypot(d[:, 0] - d[:, 2], d[:, 1] - d[:, 3])
        off = np.hypot(d[:, 0] - 0.5 * targets.width, d[:, 1] - 0.5 * targets.height)
        n_poi = sum(1 for f in frames if targets.poi is not None and np.all(np.isfinite(targets.poi[f.step])))
        out["image"] = {
            "marker_frames": int(len(det)),
            "poi_frames": int(n_poi),
            "marker_vs_projection_rms_px": float(np.sqrt(np.mean(disc**2))),
            "marker_vs_projection_max_px": float(np.max(disc)),
            "framing_rms_px_measured": float(np.sqrt(np.mean(off**2))),
        }
    if estimator is not None:
        out["estimation"] = estimator.summary()
    if failure is not None:
        out["error"] = str(failure)
    return ScoredFlight(out, track, jolt_series)


def poi_framing(record: FlightRecord, track: CameraTrack, targets: FlightTargets) -> dict:
    """How the POI was framed over the rows where the flight frames one (metrics.json ``flight``):
    ``framing_rms_deg_poi``, the RMS angle between the camera axis and the direction to the POI
    [deg], and ``poi_in_frame_fraction``, the share of those rows where the POI projects inside
    the image (both None without a POI row)."""
    from longtake.scoring.framing import project_point

    m = len(record)
    pois = None if targets.poi is None else targets.poi[:m]
    ok = np.zeros(m, dtype=bool) if pois is None else np.all(np.isfinite(pois), axis=1)
    if not np.any(ok):
        return {"framing_rms_deg_poi": None, "poi_in_frame_fraction": None}
    err = np.degrees(track.framing_error[ok])
    uv = project_point(pois[ok], record.cam_pos[ok], track.R_world_cam[ok], targets.fovy, targets.width, targets.height)
    inside = np.all(np.isfinite(uv), axis=1) & (uv[:, 0] >= 0) & (uv[:, 0] <= targets.width) & \
        (uv[:, 1] >= 0) & (uv[:, 1] <= targets.height)
    return {"framing_rms_deg_poi": float(np.sqrt(np.mean(err**2))), "poi_in_frame_fraction": float(np.mean(inside))}


def ground_clearance(record: FlightRecord, hull, ground_z_m: float | None,
                     failure: BaseException | None = None) -> dict:
    """The flight's clearance above the ground (metrics.json ``flight``).

    ``min_height_m``: the height of the collision hull's lowest point above the ground, the least
    over the recorded rows [m] (at the start of every control step T_S, from the exact pose:
    :func:`longtake.sim.clearance.hull_lowest_z`), ``min_height_t_s`` when [s] (both None without
    a hull, a ground or a row); ``ground_contact``: the flight was stopped by a contact of the
    vehicle with the ground. Any contact stops a flight (``sim.vehicle``), so a flight that went
    on to its end never touched anything; the rows of a stopped one end at the start of the
    control step of the contact, so its ``min_height_m`` may still be above 0.

    Args:
        record: the rows flown.
        hull: the vehicle's :class:`~longtake.sim.clearance.VehicleHull`, or None.
        ground_z_m: the ground plane's height [m], or None (no ground).
        failure: the fault that stopped the flight, or None.
    """
    from longtake.sim.clearance import GROUND_GEOM, lowest_of_record
    from longtake.sim.errors import FlightError

    out: dict = {"min_height_m": None, "min_height_t_s": None}
    if hull is not None and ground_z_m is not None and len(record):
        z, i = lowest_of_record(hull, record.position, record.R_world_body)
        out = {"min_height_m": z - ground_z_m, "min_height_t_s": float(record.t[i])}
    out["ground_contact"] = bool(isinstance(failure, FlightError) and failure.kind == "contact"
                                 and failure.touched == GROUND_GEOM)
    return out


def flight_csv(record: FlightRecord, targets: FlightTargets, track: CameraTrack,
               estimator=None) -> tuple[list[str], list]:
    """Header and columns of flight.csv (degrees at this edge; README "Outputs"); with an
    ``estimator`` (``EstimatorHook``) its estimate of each row follows (``ESTIMATE_COLUMNS``)."""
    m = len(record)
    cols = [record.t, *record.position.T, *record.velocity.T, *record.quat.T, *record.omega.T,
            np.degrees(track.heading), np.degrees(track.elevation), np.degrees(targets.heading[:m]),
            np.degrees(targets.elevation[:m]), np.degrees(track.framing_error), np.degrees(record.heading_cmd),
            np.degrees(record.yaw_measured), np.degrees(targets.elevation_cmd[:m]), track.clamped.astype(int),
            *record.ref_position.T, *record.wind.T, np.degrees(track.roll)]
    if estimator is not None:
        from longtake.flight.estimator import ESTIMATE_COLUMNS

        return [*FLIGHT_CSV_HEADER, *ESTIMATE_COLUMNS], [*cols, *estimator.estimate_rows()[:m].T]
    return FLIGHT_CSV_HEADER, cols


def row_framing_error(targets: FlightTargets, k: int, R_world_body: np.ndarray, heading_cmd: float,
                      cam_pos, R_world_cam: np.ndarray | None = None) -> float:
    """Framing error [rad] of row ``k`` alone, for a per-step reward: the same geometry as
    :func:`camera_track` (the gimbal's clamped axis, or the rendered camera's ``R_world_cam`` of a
    camera model, against the desired one; equal to rounding), written with scalars (cheaper than
    small-array numpy; bench/README.md)."""
    if R_world_cam is not None:
        a = [-float(x) for x in R_world_cam[:, 2]]
    else:
        lim = targets.limits
        R = R_world_body.tolist()
        h, e = float(heading_cmd), float(targets.elevation_cmd[k])
        ce = math.cos(e)
        d = (ce * math.cos(h), ce * math.sin(h), math.sin(e))
        db = [R[0][i] * d[0] + R[1][i] * d[1] + R[2][i] * d[2] for i in range(3)]      # R^T d
        pan = min(max(math.atan2(db[1], db[0]), -lim.pan_max), lim.pan_max)
        tilt = min(max(math.atan2(db[2], math.hypot(db[0], db[1])), lim.tilt_min), lim.tilt_max)
        ct = math.cos(tilt)
        b = (ct * math.cos(pan), ct * math.sin(pan), math.sin(tilt))
        a = [R[i][0] * b[0] + R[i][1] * b[1] + R[i][2] * b[2] for i in range(3)]        # R b
    poi = None if targets.poi is None else targets.poi[k]
    if poi is not None and all(math.isfinite(x) for x in poi):
        w = [float(poi[i]) - float(cam_pos[i]) for i in range(3)]
    else:
        h0, e0 = float(targets.heading[k]), float(targets.elevation[k])
        w = [math.cos(e0) * math.cos(h0), math.cos(e0) * math.sin(h0), math.sin(e0)]
    cx = a[1] * w[2] - a[2] * w[1]
    cy = a[2] * w[0] - a[0] * w[2]
    cz = a[0] * w[1] - a[1] * w[0]
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), a[0] * w[0] + a[1] * w[1] + a[2] * w[2])
