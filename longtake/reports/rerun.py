"""``flight.rrd``: a run as a Rerun recording (``longtake run --rerun``; the optional ``rerun`` extra).

Open it with the Rerun viewer (``rerun flight.rrd``). The entities, world frame ENU (z up), on the
``time`` timeline (simulation seconds, the video's clock):

- ``world/plan/trajectory``: the planned path (line strip, 50 Hz samples; after ``run --online``
  the trajectory flown online, the kept pieces, labelled so, and ``world/plan/offline`` the
  offline plan's path, thin); ``world/plan/waypoints``
  (points, named); ``world/plan/corridors`` (one cylinder per leg with a corridor, Sec. III-A);
  ``world/plan/autonext`` (one sphere of the validation radius per autonext waypoint);
  ``world/pois`` (points, named). All static.
- ``world/flight/path``: the flown path (static line strip).
- ``world/drone``: the drone's pose over time (translation and rotation), with a static box
  ``world/drone/body`` of the Bebop 2's size.
- ``world/camera``: the onboard camera's pose over time (as the virtual gimbal set it) and its
  pinhole (static: vertical field of view, resolution; MuJoCo's camera axes are right, up, back);
  ``world/camera/image``: the onboard video (the mp4 as an asset, one frame reference per frame),
  so the frames show in the camera's frustum.
- ``metrics/framing_error_deg`` (every control step), ``metrics/camera_jerk_deg_s3`` (at the
  video rate, ``jolt_score``'s integrand), ``metrics/speed_m_s``: time series.

Poses are logged at the video rate (what a viewer can see); the time series at their own rate.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from longtake.errors import LongtakeError

__all__ = ["RRD_NAME", "write_rerun_recording", "ENTITIES", "ONLINE_ENTITIES"]

RRD_NAME = "flight.rrd"
#: the entities a recording of a rendered run holds (a headless run: all but world/camera/image)
ENTITIES = ("world", "world/plan/trajectory", "world/plan/waypoints", "world/plan/corridors", "world/plan/autonext",
            "world/pois", "world/flight/path", "world/drone", "world/drone/body", "world/camera",
            "world/camera/image", "metrics/framing_error_deg", "metrics/camera_jerk_deg_s3", "metrics/speed_m_s")
#: what a recording of ``run --online`` holds besides (the offline plan's path)
ONLINE_ENTITIES = ("world/plan/offline",)
#: Bebop 2 body box [m] (x forward, y left, z up), for the viewer only
BODY_SIZE_M = (0.33, 0.38, 0.09)


def _import_rerun():
    try:
        import rerun as rr
    except ImportError:
        raise LongtakeError("needs rerun-sdk: pip install 'longtake[rerun]'", field="--rerun") from None
    return rr


def _xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo's (w, x, y, z) as Rerun's (x, y, z, w)."""
    q = np.asarray(quat_wxyz, dtype=float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _frame_rows(t: np.ndarray, fps: float) -> np.ndarray:
    """Indices of the rows nearest each frame time k / fps (the poses logged)."""
    if t.size == 0:
        return np.zeros(0, dtype=int)
    frames = np.arange(0.0, t[-1] + 1e-9, 1.0 / fps)
    return np.unique(np.clip(np.searchsorted(t, frames - 1e-9), 0, t.size - 1))


def _corridors(plan):
    """Centres, lengths, radii and axis-angle rotations (z to the leg) of the legs' corridors."""
    centres, lengths, radii, axes, angles = [], [], [], [], []
    wps = plan.waypoints
    for a, b in zip(wps[:-1], wps[1:]):
        if b.corridor is None:
            continue
        p0, p1 = np.asarray(a.position, float), np.asarray(b.position, float)
        d = p1 - p0
        n = float(np.linalg.norm(d))
        if n < 1e-9:
            continue
        d /= n
        ax = np.cross([0.0, 0.0, 1.0], d)
        s = float(np.linalg.norm(ax))
        centres.append((p0 + p1) / 2)
        lengths.append(n)
        radii.append(float(b.corridor))
        axes.append(ax / s if s > 1e-9 else np.array([1.0, 0.0, 0.0]))
        angles.append(math.atan2(s, float(d[2])))
    return centres, lengths, radii, axes, angles


def write_rerun_recording(path: str | os.PathLike, planned, record, scored, targets,
                          video_path: str | os.PathLike | None = None, label: str | None = None,
                          offline=None) -> Path:
    """Write a run's Rerun recording (module docstring) to ``path``.

    Args:
        path: the ``.rrd`` file to write (written beside, then moved into place).
        planned: the :class:`~longtake.planned.PlannedScenario` (after ``run --online``: the
            trajectory flown online, ``online.OnlinePlanner.as_planned``).
        record: the :class:`~longtake.flight.record.FlightRecord` flown.
        scored: its :class:`~longtake.flight.score.ScoredFlight` (camera track, jolt series).
        targets: its :class:`~longtake.flight.score.FlightTargets` (camera: fovy, size, fps).
        video_path: the onboard mp4, or None (a headless run: no frames).
        label: the planned path's label (None: "planned").
        offline: the offline plan's trajectory, logged as ``world/plan/offline`` (or None).

    Returns:
        The path written.

    Raises:
        LongtakeError: rerun-sdk is not installed.
    """
    rr = _import_rerun()
    from longtake.outputs import atomic_path

    path = Path(path)
    scn = planned.scenario
    plan = scn.plan
    traj = planned.result.trajectory
    t = np.asarray(record.t, dtype=float)
    m = t.size
    with atomic_path(path, suffix=".rrd") as tmp:
        rec = rr.RecordingStream("longtake", recording_id=f"longtake-{scn.name}-seed{scn.seed}")
        rec.save(str(tmp))
        rec.send_recording_name(f"{scn.name} ({targets.controller})")
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

        # -- the plan (static)
        ts = traj.sample(50.0)
        rec.log("world/plan/trajectory", rr.LineStrips3D([traj.evaluate(ts)], colors=[[40, 40, 40]], radii=[0.03],
                                                           labels=[label or "planned"]), static=True)
        if offline is not None:
            rec.log("world/plan/offline", rr.LineStrips3D([offline.evaluate(offline.sample(50.0))],
                                                          colors=[[150, 150, 150]], radii=[0.015],
                                                          labels=["offline plan"]), static=True)
        rec.log("world/plan/waypoints", rr.Points3D([w.position for w in plan.waypoints], radii=[0.15],
                                                    labels=[w.name for w in plan.waypoints],
                                                    colors=[[200, 30, 30]]), static=True)
        c, length, r, axes, angles = _corridors(plan)
        if c:
            rec.log("world/plan/corridors", rr.Cylinders3D(
                lengths=length, radii=r, centers=c, colors=[[120, 120, 120, 50]],
                rotation_axis_angles=[rr.RotationAxisAngle(axis=a, radians=g) for a, g in zip(axes, angles)],
                fill_mode=rr.components.FillMode.Solid), static=True)
        auto = [w for w in plan.waypoints if w.type.value == "autonext" and w.radius]
        if auto:
            rec.log("world/plan/autonext", rr.Ellipsoids3D(centers=[w.position for w in auto],
                                                           half_sizes=[[w.radius] * 3 for w in auto],
                                                           colors=[[30, 160, 60]], labels=[w.name for w in auto]),
                    static=True)
        if plan.pois:
            rec.log("world/pois", rr.Points3D(list(plan.pois.values()), labels=list(plan.pois), radii=[0.3],
                                              colors=[[220, 0, 220]]), static=True)

        # -- the flight
        rec.log("world/flight/path", rr.LineStrips3D([record.position[:: max(1, m // 4000)]], colors=[[30, 90, 200]],
                                                     radii=[0.02], labels=["flown"]), static=True)
        rows = _frame_rows(t, float(targets.fps))
        times = rr.TimeColumn("time", duration=t[rows])
        rec.send_columns("world/drone", indexes=[times], columns=rr.Transform3D.columns(
            translation=record.position[rows], quaternion=_xyzw(record.quat[rows])))
        rec.log("world/drone/body", rr.Boxes3D(half_sizes=[np.asarray(BODY_SIZE_M) / 2], colors=[[230, 120, 20]]),
                static=True)
        R_cam = scored.track.R_world_cam
        rec.send_columns("world/camera", indexes=[times], columns=rr.Transform3D.columns(
            translation=record.cam_pos[rows], mat3x3=R_cam[rows]))
        focal_px = 0.5 * targets.height / math.tan(0.5 * float(targets.fovy))  # square pixels
        rec.log("world/camera", rr.Pinhole(focal_length=focal_px, resolution=[targets.width, targets.height],
                                           image_plane_distance=1.0, camera_xyz=rr.ViewCoordinates.RUB), static=True)
        if video_path is not None and Path(video_path).is_file():
            video = rr.AssetVideo(path=str(video_path))
            rec.log("world/camera/image", video, static=True)
            stamps = video.read_frame_timestamps_nanos()
            rec.send_columns("world/camera/image", indexes=[rr.TimeColumn("time", duration=stamps * 1e-9)],
                             columns=rr.VideoFrameReference.columns_nanos(stamps))

        # -- time series
        rec.send_columns("metrics/framing_error_deg", indexes=[rr.TimeColumn("time", duration=t)],
                         columns=rr.Scalars.columns(scalars=np.degrees(scored.track.framing_error)))
        if scored.jolt_series is not None:
            tj, jn = scored.jolt_series
            rec.send_columns("metrics/camera_jerk_deg_s3", indexes=[rr.TimeColumn("time", duration=np.asarray(tj))],
                             columns=rr.Scalars.columns(scalars=np.asarray(jn, dtype=float)))
        rec.send_columns("metrics/speed_m_s", indexes=[rr.TimeColumn("time", duration=t)],
                         columns=rr.Scalars.columns(scalars=np.linalg.norm(record.velocity, axis=1)))
        rec.flush()
        rec.disconnect()
    return path
