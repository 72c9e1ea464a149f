"""A planned flight out again, as a mission QGroundControl or Litchi flies (``longtake export``).

The output folder of ``longtake plan`` / ``run`` holds ``trajectory.json`` (the minimum-jerk
trajectory), ``samples.csv`` (its camera references at 50 Hz) and ``scenario.yaml`` (the flight
plan as planned, recorded by :func:`longtake.scenario.writer.record_scenario`). The export places waypoints along the
trajectory, greedily as far apart as the chord between two of them stays within ``tolerance``
of the trajectory (so within its corridors when the tolerance is below them), with a stop
wherever the plan stops and a waypoint wherever the leg's POI changes; each exported leg gets
its largest speed along the trajectory (its reference speed), the camera heading (none on tangent legs: the autopilot's
heading along the path) or the leg's POI, and the gimbal pitch at its end. The intermediate
waypoints are autonext with radius ``tolerance``.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..planning.flight_plan import AngleMode, WaypointType
from ..planning.polynomial import PiecewisePolynomial
from .geodesy import GeoHome
from .mission import MissionError, read_limited

__all__ = ["ExportWaypoint", "export_waypoints", "export_mission"]

SAMPLE_DT_S = 0.02
#: the least chord tolerance [m]: the formats write heights and acceptance radii to the millimetre
#: (a tolerance under 0.5 mm was written as radius 0), waypoints within 1 mm of the last are
#: merged, and the chords are checked on samples SAMPLE_DT_S apart; below a centimetre a mission
#: would claim a precision it does not hold
TOLERANCE_MIN_M = 0.01


@dataclass(frozen=True)
class ExportWaypoint:
    """One waypoint of an exported mission and the leg reaching it.

    position: ENU [m].  stop: the plan stops here.  radius: acceptance radius [m].
    speed: the largest speed on the leg reaching it [m/s], its reference speed (0 for the start).
    heading: camera heading at it [rad].  along_path: the leg's heading is the tangent (QGC: no
    yaw, the autopilot's heading along the path).  pitch_deg: camera elevation at it [deg].
    poi_position: the POI the leg frames (None: none).  t: its time on the trajectory [s].
    """

    position: np.ndarray
    stop: bool
    radius: float
    speed: float
    heading: float
    along_path: bool
    pitch_deg: float
    poi_position: np.ndarray | None
    t: float


def _chord_dist(P: np.ndarray, a: int, b: int) -> float:
    """Largest distance of P[a..b] from the segment P[a]-P[b]."""
    seg = P[a:b + 1]
    d = P[b] - P[a]
    L2 = float(d @ d)
    if L2 < 1e-18:
        return float(np.max(np.linalg.norm(seg - P[a], axis=1)))
    s = np.clip((seg - P[a]) @ d / L2, 0.0, 1.0)
    return float(np.max(np.linalg.norm(seg - (P[a] + s[:, None] * d), axis=1)))


def _farthest(P: np.ndarray, a: int, b: int, tol: float) -> int:
    """The largest j in (a, b] whose chord from P[a] stays within ``tol`` (exponential search,
    then bisection); at least a + 1."""
    if _chord_dist(P, a, b) <= tol:
        return b
    j, step = a + 1, 1
    while j + step <= b and _chord_dist(P, a, j + step) <= tol:
        j += step
        step *= 2
    hi = min(b, j + step)
    while hi - j > 1:
        mid = (j + hi) // 2
        if _chord_dist(P, a, mid) <= tol:
            j = mid
        else:
            hi = mid
    return j


def export_waypoints(scenario, trajectory: PiecewisePolynomial, t_samples: np.ndarray, heading_deg: np.ndarray,
                     elevation_deg: np.ndarray, tolerance: float = 0.3) -> list[ExportWaypoint]:
    """Waypoints along ``trajectory`` dense enough that the polyline between them stays within
    ``tolerance`` [m] of it (see the module docstring).

    Args:
        scenario: the scenario planned (its waypoint types and camera modes per leg).
        trajectory: the planned trajectory (segment i reaches waypoint i + 1).
        t_samples, heading_deg, elevation_deg: the camera references (samples.csv).
        tolerance: chord tolerance and acceptance radius [m], at least ``TOLERANCE_MIN_M``; at
            most half the narrowest corridor radius of the scenario (lowered to that).

    Returns:
        The waypoints, the first the start; the last a stop.
    """
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise MissionError(f"--tolerance: expected a distance > 0 m, got {tolerance!r}")
    if tolerance < TOLERANCE_MIN_M:
        raise MissionError(f"--tolerance: expected at least {TOLERANCE_MIN_M:g} m (the missions hold heights and radii "
                           f"to the millimetre), got {tolerance:g} m")
    wps = scenario.plan.waypoints
    corridors = [w.corridor for w in wps[1:] if w.corridor is not None]
    if corridors:  # the polyline and the balls about it stay inside the narrowest corridor
        tolerance = min(tolerance, 0.5 * min(corridors))
    if trajectory.n_segments != len(wps) - 1:
        raise MissionError(f"the trajectory has {trajectory.n_segments} segments but the scenario {len(wps) - 1} legs: "
                           "they are not from the same plan")
    knots = np.asarray(trajectory.knots)

    def leg_poi(seg: int):
        hb = wps[seg + 1].heading
        return hb.poi_position if hb is not None and hb.mode is AngleMode.POI else None

    # time grid: every segment sampled, knots included
    ts, segs = [], []
    for i in range(trajectory.n_segments):
        n = max(2, int(math.ceil(trajectory.durations[i] / SAMPLE_DT_S)) + 1)
        tt = np.linspace(knots[i], knots[i + 1], n)[:-1]
        ts.append(tt)
        segs.append(np.full(tt.size, i))
    ts.append(knots[-1:])
    segs.append(np.array([trajectory.n_segments - 1]))
    t = np.concatenate(ts)
    seg = np.concatenate(segs)
    P = np.asarray(trajectory.evaluate(t))
    V = np.asarray(trajectory.evaluate(t, derivative=1))
    # indices that must be waypoints: the start, the stops, where the leg's POI changes, the end
    knot_idx = np.searchsorted(t, knots[1:-1] - 1e-12)
    must = {0, len(t) - 1}
    for i, k in enumerate(knot_idx):  # knot i+1: between segment i and i+1
        a, b = leg_poi(i), leg_poi(i + 1)
        change = (a is None) != (b is None) or (a is not None and np.linalg.norm(a - b) > 1e-9)
        if wps[i + 1].type is WaypointType.STOP or change:
            must.add(int(k))
    must = sorted(must)
    stops = {0, len(t) - 1} | {int(k) for i, k in enumerate(knot_idx) if wps[i + 1].type is WaypointType.STOP}

    chosen = [0]
    for a0, b0 in zip(must[:-1], must[1:]):
        a = a0
        while a < b0:
            j = _farthest(P, a, b0, tolerance)
            if np.linalg.norm(P[j] - P[chosen[-1]]) > 1e-3:
                chosen.append(j)
            elif j == b0 and chosen[-1] != 0:  # a must-point where the last one is: it replaces it
                chosen[-1] = j
            a = j
    hd = np.interp(t, t_samples, np.unwrap(np.radians(heading_deg)))
    el = np.interp(t, t_samples, elevation_deg)
    out: list[ExportWaypoint] = []
    for n, j in enumerate(chosen):
        if n == 0:
            out.append(ExportWaypoint(P[0], True, tolerance, 0.0, float(hd[0]), False, float(el[0]), None, float(t[0])))
            continue
        i = chosen[n - 1]
        speed = max(float(np.max(np.linalg.norm(V[i:j + 1], axis=1))), 0.2)
        s = int(seg[(i + j) // 2]) if j > i + 1 else int(seg[j - 1] if j > 0 else 0)
        s = int(np.clip(s, 0, trajectory.n_segments - 1))
        hb = wps[s + 1].heading
        tangent = hb is not None and hb.mode is AngleMode.TANGENT
        out.append(ExportWaypoint(P[j], j in stops, tolerance, speed, float(hd[j]), tangent,
                                  float(el[j]), leg_poi(s), float(t[j])))
    return out


def _read_samples(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as e:
        raise MissionError(f"cannot read: {e}", file=str(path)) from None
    if not rows:
        raise MissionError("empty", file=str(path))
    head = rows[0]
    try:
        ci = [head.index(c) for c in ("t", "heading_ref_deg", "elevation_ref_deg")]
    except ValueError:
        raise MissionError("expected columns t, heading_ref_deg, elevation_ref_deg", file=str(path), field="line 1") from None
    vals = np.empty((len(rows) - 1, 3))
    for n, r in enumerate(rows[1:], start=2):
        try:
            vals[n - 2] = [float(r[c]) for c in ci]
        except (ValueError, IndexError):
            raise MissionError("expected numbers in t, heading_ref_deg, elevation_ref_deg", file=str(path),
                               field=f"line {n}") from None
    return vals[:, 0], vals[:, 1], vals[:, 2]


def export_mission(out_dir: str | Path, fmt: str, out_file: str | Path, scenario, *, home: GeoHome | None = None,
                   tolerance: float = 0.3) -> list[ExportWaypoint]:
    """Write the flight planned in ``out_dir`` as a ``qgc`` or ``litchi`` mission.

    Args:
        out_dir: the output folder of ``longtake plan`` or ``run``.
        fmt: ``qgc`` or ``litchi``.
        out_file: the mission file to write (atomically).
        scenario: the scenario planned there (a :class:`longtake.scenario.Scenario`; the folder
            records it: :func:`longtake.scenario.writer.recorded_scenario`).
        home: the geodetic home (None: the scenario's ``geo.home``).
        tolerance: chord tolerance and acceptance radius [m].

    Returns:
        The exported waypoints.

    Raises:
        MissionError: a missing or unreadable file, no geodetic home.
    """
    from ..outputs import atomic_write_text
    from .litchi import write_litchi
    from .qgc import write_qgc

    if fmt not in ("qgc", "litchi"):
        raise MissionError(f"--format: expected qgc or litchi, got {fmt!r}")
    d = Path(out_dir)
    if not d.is_dir():
        raise MissionError("not a folder (expected the output folder of longtake plan or run)", file=str(out_dir))
    scn = scenario
    tj = d / "trajectory.json"
    try:
        doc = json.loads(read_limited(tj).decode("utf-8"))
        segs = doc.get("segments") if isinstance(doc, dict) else None
        if not isinstance(segs, list) or not segs or not all(isinstance(sg, dict) for sg in segs):
            raise MissionError('not a trajectory.json of longtake plan: expected {"segments": [{"duration", '
                               '"coefficients"}, ...]} with at least one segment', file=str(tj))
        traj = PiecewisePolynomial.from_json(doc)
    except MissionError:
        raise
    except RecursionError:
        raise MissionError("not a trajectory.json of longtake plan: nested too deeply", file=str(tj)) from None
    except (ValueError, KeyError, TypeError, IndexError, UnicodeDecodeError) as e:
        raise MissionError(f"not a trajectory.json of longtake plan: {e}", file=str(tj)) from None
    t, hd, el = _read_samples(d / "samples.csv")
    if home is None:
        if scn.geo_home is None:
            raise MissionError("the scenario has no geo: {home: [lat, lon, alt]}; pass --home LAT,LON,ALT",
                               file=str(scn.path) if getattr(scn, "path", None) else None, field="geo.home")
        home = GeoHome(*scn.geo_home)
    legs = export_waypoints(scn, traj, t, hd, el, tolerance)
    if fmt == "qgc":
        text = write_qgc(legs, home, cruise_speed=float(np.median([w.speed for w in legs[1:]])))
    else:
        text = write_litchi(legs, home)
    atomic_write_text(out_file, text)
    return legs
