"""A scenario planned: the plan and the camera references (:class:`PlannedScenario`), their
metrics and their files.

``plan_scenario`` and ``write_plan_outputs`` serve ``longtake plan`` (:func:`plan_to` does both
into an output set that appears whole or not at all); ``longtake run`` plans through
``plan_scenario`` too, then flies (:mod:`longtake.run`). ``plan_scenario`` checks the scenario's budget twice: on the
straight-line lower bound of the duration before planning, and on the planned duration before
anything is sampled.
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

from longtake.budget import SAMPLES_RATE_HZ, RunShape, check_budget, duration_lower_bound, scenario_needs
from longtake.errors import LongtakeError, leg_label
from longtake.outputs import iter_plan_samples, output_set, write_metrics_json, write_samples_csv, write_trajectory_json
from longtake.planning import plan_trajectory
from longtake.planning.camera import CameraReference, camera_reference, max_rates
from longtake.scenario import Scenario
from longtake.scenario.schema import limits_in_file_units
from longtake.scenario.writer import SCENARIO_FILE, record_scenario


__all__ = ["PlannedScenario", "plan_scenario", "plan_metrics", "write_plan_outputs", "plan_to", "check_scenario_budget"]


@dataclasses.dataclass(frozen=True)
class PlannedScenario:
    scenario: Scenario
    result: object  # planning.PlanResult
    camera: CameraReference


def check_scenario_budget(scenario: Scenario, run: RunShape | None = None) -> None:
    """Refuse (:class:`~longtake.errors.BudgetError`) a scenario whose straight-line lower bound
    of the duration already breaks its budget: before planning, and at ``check`` time."""
    legs = duration_lower_bound(scenario.plan)
    check_budget(scenario, scenario_needs(scenario, float(legs.sum()), run), lower_bound=True, legs=legs)


def _locate(err: LongtakeError, scenario: Scenario) -> LongtakeError:
    """Name the file, and a leg as the user counts it (``leg 4 (W3 -> W4)``), in ``err``."""
    field = None
    if err.leg is not None:
        field = leg_label(err.leg, [w.name for w in scenario.plan.waypoints])
    return err.located(file=str(scenario.path) if scenario.path else None, field=field)


def plan_scenario(scenario: Scenario, horizon: int | None = None, *, restarts: bool = False,
                  progress: bool = False, run: RunShape | None = None, allow_violations: bool = False,
                  camera_rounds: int | None = None) -> PlannedScenario:
    """Plan the trajectory (Sec. III) and its camera references (Sec. II), within the budget.

    Args:
        scenario: the validated scenario.
        horizon: overrides the scenario's receding waypoint horizon N_H (0 means the whole plan).
        restarts: a second start of the times of flight where the first leaves a leg far longer
            than its first guess (``plan_trajectory``).
        progress: a progress bar of the legs planned on stderr (shown only on a terminal; a
            camera-rate re-plan starts it again, and says so).
        run: the run this plan is for (its flight and video count in the budget), or None.
        allow_violations: where no times of flight meet a limit, plan anyway (the result's
            ``violations`` say what breaks); else a PlanError names the leg and the limit.
        camera_rounds: re-plans after the exact camera-rate check (None: ``plan_trajectory``'s).

    Returns:
        The plan and its camera references.

    Raises:
        BudgetError: the plan needs more than ``scenario.budget`` allows.
        PlanError: no feasible plan (the message names the leg as the user counts it).
    """
    try:
        return _plan_scenario(scenario, horizon, restarts=restarts, progress=progress, run=run,
                              allow_violations=allow_violations, camera_rounds=camera_rounds)
    except LongtakeError as e:
        raise _locate(e, scenario)


def _on_terminal(stream) -> bool:
    try:
        return bool(stream is not None and stream.isatty())
    except (ValueError, OSError):  # closed
        return False


def _plan_scenario(scenario: Scenario, horizon: int | None, *, restarts: bool, progress: bool,
                   run: RunShape | None, allow_violations: bool = False,
                   camera_rounds: int | None = None) -> PlannedScenario:
    check_scenario_budget(scenario, run)
    plan = scenario.plan
    kw = {"restarts": bool(restarts), "allow_violations": bool(allow_violations), "camera_rounds": camera_rounds}
    if horizon is not None:
        kw["horizon"] = None if horizon == 0 else int(horizon)
    bar = None
    # the bar shows on a terminal only (tqdm's disable=None): elsewhere tqdm is not imported,
    # which would delay the planning
    if progress and _on_terminal(sys.stderr):
        from tqdm import tqdm

        bar = tqdm(total=plan.n_legs, unit="leg", desc=f"{scenario.name}: planning", leave=False, disable=None)

        state = {"pass": 0, "done": 0}

        def report(done: int, n_legs: int, k: int) -> None:
            if k != state["pass"]:  # a camera-rate re-plan starts over
                state.update({"pass": k, "done": 0})
                bar.set_description_str(f"{scenario.name}: camera re-plan {k}", refresh=False)
                bar.reset(total=n_legs)
            if done > state["done"]:
                bar.update(done - state["done"])
                state["done"] = done

        kw["progress"] = report
    try:
        result = plan_trajectory(plan, **kw)
    finally:
        if bar is not None:
            bar.close()
    durations = np.asarray(result.trajectory.durations, dtype=float)
    check_budget(scenario, scenario_needs(scenario, float(result.trajectory.duration), run), legs=durations)
    cam = camera_reference(plan, result.trajectory)
    return PlannedScenario(scenario, result, cam)


def plan_metrics(planned: PlannedScenario) -> dict:
    """The ``plan`` object of metrics.json (docs/design.md keys, plus the per-leg report). The camera
    rates are exact on a plan's CameraReference; a camera with its own ``max_rates`` (the
    references an online flight published, ``longtake.online.camera``) gives them itself."""
    r = planned.result
    lim = planned.scenario.plan.limits
    own = getattr(planned.camera, "max_rates", None)
    cam_rates = np.asarray(own() if own is not None else max_rates(planned.camera))
    vz_max, vz_min = r.trajectory.axis_extrema(1, 2)  # exact vertical speed extrema per leg
    return {
        "duration_s": r.trajectory.duration,
        "max_speed": r.max_speed,
        "max_acc": r.max_acc,
        "max_jerk": r.max_jerk,
        "corridor_excursion_m": r.corridor_excursion_m,
        "compute_s": r.compute_s,
        "qp_solves": r.qp_solves,
        "horizon": r.horizon,
        "n_legs": r.trajectory.n_segments,
        "max_camera_rate_deg_s": float(np.degrees(np.max(cam_rates))) if cam_rates.size else 0.0,
        "violations": list(getattr(r, "violations", ())),
        "camera_steps": [{"waypoint": st.name, "axis": st.axis, "jump_deg": float(np.degrees(st.jump))}
                         for st in getattr(r, "camera_steps", ())],
        "max_climb": float(np.max(vz_max)),
        "max_descent": float(-np.min(vz_min)),
        "limits": limits_in_file_units(lim),
        "margins": {
            "acc": lim.acc_max - r.max_acc,
            "jerk": lim.jerk_max - r.max_jerk,
            "speed": float(min(leg.speed_limit - leg.max_speed for leg in r.legs)),
            "climb": lim.climb_max - float(np.max(vz_max)),
            "descent": lim.descent_max + float(np.min(vz_min)),
            "camera_rate_deg_s": float(np.degrees(lim.camera_rate_max - np.max(cam_rates))) if cam_rates.size else None,
        },
        "legs": [
            {
                "index": leg.index, "name": leg.name, "type": leg.type, "duration_s": leg.duration_s,
                "active": list(leg.active), "max_speed": leg.max_speed, "speed_limit": leg.speed_limit,
                "max_acc": leg.max_acc, "max_jerk": leg.max_jerk,
                "corridor_excursion_m": leg.corridor_excursion_m,
                "autonext_distance_m": leg.autonext_distance_m,
                "camera_rate_deg_s": float(np.degrees(cam_rates[leg.index - 1])) if cam_rates.size == len(r.legs) else None,
            }
            for leg in r.legs
        ],
    }


def write_plan_outputs(out_dir: Path, planned: PlannedScenario, *, plot: bool = True, report: bool = True,
                       plot_worker=None) -> dict:
    """trajectory.json, samples.csv, scenario.yaml (the scenario planned), plan.png, metrics.json
    (plan part) and, last, report.html (``report=False``: not, as when a flight follows); returns
    the metrics. ``plot_worker``: a started :class:`~longtake.reports.plot_worker.PlotWorker` that draws
    plan.png while the other files are written (None: drawn here)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    drawing = plot_worker.submit(out_dir / "plan.png", planned.result, planned.camera) \
        if plot and plot_worker is not None else None
    write_trajectory_json(out_dir / "trajectory.json", planned.result.trajectory)
    samples = None  # the columns report.html draws, as it would read them back from samples.csv
    if report:
        from longtake.reports.run_page import SAMPLES_COLUMNS

        samples = dict.fromkeys(SAMPLES_COLUMNS)
    write_samples_csv(out_dir / "samples.csv", iter_plan_samples(planned.result.trajectory, planned.camera, SAMPLES_RATE_HZ),
                      read_back=samples)
    record_scenario(out_dir / SCENARIO_FILE, planned.scenario)  # scenario.yaml, for `longtake export`
    scn = planned.scenario
    # description and expect bounds travel with the numbers: report.html is rebuilt from the folder alone
    metrics = {"scenario": scn.name, "description": scn.description, "expect": scn.expect.bounds(),
               "plan": plan_metrics(planned)}
    if plot and drawing is None:
        from longtake.reports.plots import plot_plan

        plot_plan(out_dir / "plan.png", planned.result, planned.camera)
    write_metrics_json(out_dir / "metrics.json", metrics)
    if report:
        from longtake.reports.run_page import write_run_report

        # written while the worker finishes plan.png (the figure of a long plan is the last thing
        # `longtake plan` waits for); the output set appears once both are in, or not at all
        write_run_report(out_dir, coming=("plan.png",) if drawing is not None else (),
                         samples=samples if all(v is not None for v in samples.values()) else None)
    if drawing is not None:
        drawing.result()
    return metrics


def plan_to(out_dir: str | Path, scenario: Scenario, horizon: int | None = None, *, restarts: bool = False,
            plot: bool = True, progress: bool = False, **plan_options) -> tuple[PlannedScenario, dict]:
    """``longtake plan``: plan ``scenario`` and write its outputs into ``out_dir`` as one set.

    The folder is checked first (an :class:`~longtake.errors.OutputError` before any planning
    when it holds files of the user's); the outputs are written into a hidden temporary folder
    beside it and put in place whole when all are written (``longtake.outputs.output_set``):
    on an error or an interrupt nothing appears under ``out_dir``.

    plan_options: ``allow_violations``, ``camera_rounds`` (:func:`plan_scenario`).

    Returns:
        The plan and its metrics (the metrics.json object).
    """
    from longtake.reports.plot_worker import PlotWorker

    worker = PlotWorker()
    with output_set(out_dir) as tmp, worker:
        if plot:
            worker.start(scenario.plan)  # matplotlib and the plan's figure made in a process of their own
        planned = plan_scenario(scenario, horizon, restarts=restarts, progress=progress, **plan_options)
        metrics = write_plan_outputs(tmp, planned, plot=plot, plot_worker=worker)
    return planned, metrics
