"""Fly an app's reference through longtake's one flight loop, and write a run folder of it.

:func:`app_planned` reads a mission, asks the app model for its reference and wraps it as the
planned scenario the flight set-up builds from (the mission imported as a scenario gives the
world, the wind, the seed, the vehicle's settings; the app's reference replaces the plan).
:func:`fly_app` builds the flight with :class:`AppHeadingHook` in place of longtake's heading
chain, so the app's commanded yaw (after its autopilot's yaw limits) is what the NMFC yaw stage
tracks, flies it and scores it as any flight. :func:`run_app` is ``longtake run MISSION --as
APP``: the usual run folder (samples.csv, flight.csv, onboard.mp4, flight.png, metrics.json,
report.html), its metrics saying which model flew (``plan.source: app``, ``plan.app``,
``flight.controller: app:<name>``).
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from longtake.flight.step import Hook, Step

from .reference import AppReference

__all__ = ["AppHeadingHook", "AppPlanResult", "app_planned", "fly_app", "app_plan_metrics", "run_app"]


class AppHeadingHook(Hook):
    """``step.heading_ref`` = the app's heading state (psi, r, r_dot) at ``step.t``: its commanded
    yaw after the autopilot's rate and acceleration limits (no prediction, as the app's own
    autopilot has none)."""

    def __init__(self, reference: AppReference) -> None:
        self.table = reference.heading
        self.dt = reference.dt
        self.compute_s = 0.0

    def before_step(self, step: Step) -> None:
        k = min(int(round(step.t / self.dt)), self.table.shape[0] - 1)
        psi, r, r_dot = self.table[k]
        step.heading_ref = (float(psi), float(r), float(r_dot))


@dataclasses.dataclass(frozen=True)
class AppPlanResult:
    """What stands for a plan in an app's flight: ``trajectory`` (its reference's view) and the
    reference itself."""

    trajectory: object
    reference: AppReference


def app_planned(path, app: str | None = None, params=None, *, mission=None, scenario=None):
    """``(PlannedScenario, mission)`` for flying the mission file ``path`` as ``app`` (default:
    the app of its format) with ``params`` (default the app's defaults)."""
    from longtake.missions import read_mission
    from longtake.planned import PlannedScenario
    from longtake.scenario.parser import parse_scenario
    from longtake.scenario.writer import mission_scenario_yaml

    from . import app_reference

    if mission is None:
        mission = read_mission(path)
    if scenario is None:
        scenario = parse_scenario(mission_scenario_yaml(mission), file=str(path), base_dir=Path(path).parent)
    ref = app_reference(mission, app, params, dt=scenario.sim.control_dt)
    return PlannedScenario(scenario, AppPlanResult(ref.trajectory, ref), ref.camera), mission


def fly_app(planned, options=None):
    """Build, fly and score an app's flight: ``(flight, record, scored, failure)``."""
    from longtake.flight.setup import FlightOptions, build_flight
    from longtake.run import fly_and_score

    ref = planned.result.reference
    options = options or FlightOptions()
    flight = build_flight(planned, options, heading_hook=AppHeadingHook(ref))
    record, scored, failure = fly_and_score(flight)
    scored.metrics["controller"] = f"app:{ref.app}"
    return flight, record, scored, failure


def app_plan_metrics(planned, mission) -> dict:
    """metrics.json's ``plan`` for an app's reference: ``source: app``, the app, its parameters,
    the duration, the per-leg maxima, the notes."""
    ref: AppReference = planned.result.reference
    lim = planned.scenario.plan.limits
    speed = np.linalg.norm(ref.v, axis=1)
    acc = np.linalg.norm(ref.a, axis=1)
    jerk = np.linalg.norm(ref.j, axis=1)
    legs = []
    ends = np.append(ref.leg_start_t[1:], ref.duration)
    for i, (t0, t1) in enumerate(zip(ref.leg_start_t, ends)):
        sel = (ref.t >= t0) & (ref.t <= t1)
        w = mission.waypoints[i + 1]
        legs.append({"index": i + 1, "name": w.name, "type": w.type.value, "duration_s": float(t1 - t0),
                     "active": [], "max_speed": float(speed[sel].max()), "speed_limit": float(w.speed),
                     "max_acc": float(acc[sel].max()), "max_jerk": float(jerk[sel].max()),
                     "corridor_excursion_m": None, "autonext_distance_m": None})
    params = {k: (math.degrees(v) if ("yaw" in k and isinstance(v, float) and k != "mpc_yaw_mode") else v)
              for k, v in dataclasses.asdict(ref.params).items()}
    return {
        "source": "app", "app": ref.app, "params": params, "params_yaw_unit": "deg (yaw rates deg/s, deg/s^2)",
        "duration_s": ref.duration, "n_legs": len(legs), "max_speed": float(speed.max()), "max_acc": float(acc.max()),
        "max_jerk": float(jerk.max()), "legs": legs, "notes": list(ref.notes),
        "limits": {"speed_max": lim.speed_max, "acc_max": lim.acc_max, "jerk_max": lim.jerk_max,
                   "camera_rate_max_deg": math.degrees(lim.camera_rate_max)},
    }


def run_app(path, app: str | None, out_dir, options=None, params=None, *, mission=None, scenario=None) -> dict:
    """``longtake run MISSION --as APP``: fly the mission as the app would, write the run folder
    ``out_dir`` as one set (nothing under it after an error), return its metrics.

    Raises:
        FlightFailed: the flight crashed (what was flown is still written).
    """
    from longtake.budget import RunShape
    from longtake.outputs import output_set
    from longtake.run import FlightFailed, RunOptions, flight_options

    options = options or RunOptions()
    out_dir = Path(out_dir)
    planned, mission = app_planned(path, app, params, mission=mission, scenario=scenario)
    fo = flight_options(planned.scenario, options)
    _check_budget(planned, RunShape(video=fo.video, fps=fo.fps, width=fo.width, height=fo.height))
    with output_set(out_dir) as tmp:
        metrics, failure = _write_run(tmp, planned, mission, options)
    if failure is not None:
        raise FlightFailed(f"flight failed: {failure} (flight.csv and metrics.json hold what was flown)",
                           file=str(path)) from failure
    return metrics


def _check_budget(planned, shape) -> None:
    from longtake.budget import check_budget, scenario_needs

    ref = planned.result.reference
    check_budget(planned.scenario, scenario_needs(planned.scenario, ref.duration, shape),
                 legs=np.diff(np.append(ref.leg_start_t, ref.duration)))


def _write_run(out_dir: Path, planned, mission, options):
    from longtake.budget import SAMPLES_RATE_HZ
    from longtake.flight.score import flight_csv
    from longtake.outputs import iter_plan_samples, write_csv, write_metrics_json, write_samples_csv
    from longtake.run import flight_options
    from longtake.reports.run_page import write_run_report

    scn = planned.scenario
    ref = planned.result.reference
    write_samples_csv(out_dir / "samples.csv", iter_plan_samples(ref.trajectory, ref.camera, SAMPLES_RATE_HZ))
    fo = flight_options(scn, options, out_dir / "onboard.mp4")
    flight, record, scored, failure = fly_app(planned, fo)
    metrics = {"scenario": scn.name, "description": f"{scn.description}, flown as {ref.app} would",
               "expect": scn.expect.bounds(), "plan": app_plan_metrics(planned, mission), "flight": scored.metrics}
    header, cols = flight_csv(record, flight.targets, scored.track)
    write_csv(out_dir / "flight.csv", header, cols)
    m, tr, tg = len(record), scored.track, flight.targets
    if options.plots and m > 2:
        from longtake.reports.plots import plot_flight

        log = {"t": record.t, "position": record.position, "ref_position": record.ref_position,
               "cam_heading": tr.heading, "heading_ref": tg.heading[:m], "cam_elevation": tr.elevation,
               "elevation_ref": tg.elevation[:m], "framing_error": tr.framing_error, "clamped": tr.clamped}
        if scored.jolt_series is not None:
            log["jolt_t"], log["jolt"] = scored.jolt_series
        plot_flight(out_dir / "flight.png", log)
    write_metrics_json(out_dir / "metrics.json", metrics)
    write_run_report(out_dir)
    return metrics, failure
