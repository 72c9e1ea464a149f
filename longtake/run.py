"""``longtake run``: plan, fly, film and score one scenario (docs/design.md "Data flow").

``run_scenario`` is build -> fly -> score -> write:

1. plan the trajectory and camera references (:func:`~longtake.planned.plan_scenario`) and write
   the plan's files;
2. build the flight (:func:`~longtake.flight.setup.build_flight`): world, vehicle, controllers
   and the hooks of the one flight loop (:mod:`longtake.flight.loop`);
3. fly it: at every control step T_S the heading chain of Fig. 7 (MPC every T_MPC on model (8),
   FOH (6), oversampled virtual model (7)) gives psi_ref, r_ref, r_dot_ref, the NMFC stage the
   yaw torque (Sec. IV-A), the cascaded position/attitude controller and the mixer the rotor
   thrusts, and MuJoCo steps T_S / physics step times with drag and wind; on frame steps (video
   rate, on the simulation clock) the virtual gimbal points the camera and the onboard view is
   rendered and piped to ffmpeg;
4. score the record (:func:`~longtake.flight.score.score_record`: the same numbers with and
   without video) and write flight.csv, the plots and metrics.json, each atomically.
"""
from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path

from longtake.budget import RunShape
from longtake.errors import EXIT_RUN_FAILED, LongtakeError
from longtake.flight.setup import CONTROLLER_VARIANTS, Flight, FlightOptions, build_flight
from longtake.outputs import output_set, write_csv, write_metrics_json
from longtake.planned import PlannedScenario, plan_scenario, write_plan_outputs
from longtake.scenario import Scenario

__all__ = ["FlightFailed", "RunOptions", "RunResult", "run_scenario", "flight_options", "fly_and_score",
           "CONTROLLER_VARIANTS"]


class FlightFailed(LongtakeError):
    """The simulated flight diverged or crashed; what was logged before is kept on disk."""

    exit_code = EXIT_RUN_FAILED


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
    rerun: also write flight.rrd, the run as a Rerun recording (``longtake.reports.rerun``).
    online: plan the receding windows in the loop as the flight goes (Sec. III-C,
    ``longtake.online.planner``); planner_slowdown: K, a window's simulated cost is its wall planning
    time times K (an onboard CPU K times slower than this machine).
    keep_clear: more paths the world's buildings keep clear of (``FlightOptions.keep_clear``).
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
    rerun: bool = False
    online: bool = False
    planner_slowdown: float = 1.0
    camera: str | None = None
    keep_clear: tuple = dataclasses.field(default=(), compare=False)

    def __post_init__(self) -> None:
        import math

        if not (math.isfinite(self.planner_slowdown) and self.planner_slowdown > 0):
            raise LongtakeError(f"the planner slowdown must be a number > 0, got {self.planner_slowdown}",
                                field="--planner-slowdown")
        if self.controller is not None and self.controller not in CONTROLLER_VARIANTS:
            raise LongtakeError(f"unknown controller {self.controller!r}: choose one of "
                                f"{', '.join(CONTROLLER_VARIANTS)}", field="--controller")
        from longtake.sim.camera import CAMERA_MODELS

        if self.camera is not None and self.camera not in CAMERA_MODELS:
            raise LongtakeError(f"unknown camera model {self.camera!r}: choose one of {', '.join(CAMERA_MODELS)}",
                                field="--camera")
        if self.rerun:  # before the flight, not after it
            import importlib.util

            if importlib.util.find_spec("rerun") is None:
                raise LongtakeError("needs rerun-sdk: pip install 'longtake[rerun]'", field="--rerun")
        from longtake.errors import ScenarioError
        from longtake.scenario.specs import RenderSpec

        for name in ("width", "height", "fps"):  # the scenario file's render: rules, before any work
            value = getattr(self, name)
            if value is not None:
                try:
                    RenderSpec(**{name: value})
                except ScenarioError as e:
                    raise LongtakeError(e.message, field=f"--{name}") from None


@dataclasses.dataclass
class RunResult:
    """metrics: metrics.json's content; out_dir: the output folder; planned: the plan; log: the
    series the flight plot shows (t, position, ref_position, camera angles, framing error, ...)."""

    metrics: dict
    out_dir: Path
    planned: PlannedScenario
    log: dict


def flight_options(scn: Scenario, options: RunOptions = RunOptions(), video_path: Path | None = None,
                   **overrides) -> FlightOptions:
    """The flight options of a run: ``options`` over the scenario's file, then ``overrides``."""
    render = scn.render
    return dataclasses.replace(FlightOptions(
        controller=options.controller or scn.camera.controller,
        video=render.enabled if options.video is None else options.video,
        video_path=video_path,
        width=render.width if options.width is None else options.width,
        height=render.height if options.height is None else options.height,
        fps=render.fps if options.fps is None else options.fps,
        quality=render.quality if options.quality is None else options.quality,
        max_duration_s=options.max_duration_s,
        progress=options.progress,
        camera=options.camera,
        rolling_shutter_s=render.rolling_shutter_s,
        exposure_s=render.exposure_s,
        keep_clear=tuple(options.keep_clear),
    ), **overrides)


def fly_and_score(flight: Flight):
    """Fly a built flight through its loop and score it: ``(record, ScoredFlight, failure)``,
    failure being the FlightError that stopped it or None."""
    from longtake.flight.score import score_record
    from longtake.sim.errors import FlightError

    flight.reset()
    failure = None
    wall0 = time.perf_counter()
    try:
        record = flight.loop.fly(n_steps=flight.n_steps)
    except FlightError as err:
        failure, record = err, err.log
    wall = time.perf_counter() - wall0
    scored = score_record(record, flight.targets, heading_compute_s=flight.heading_compute_s, wall_s=wall,
                          camera=flight.camera, failure=failure, estimator=flight.estimator)
    return record, scored, failure


def run_scenario(scn: Scenario, out_dir: str | os.PathLike, options: RunOptions = RunOptions()) -> RunResult:
    """Plan, simulate, (render,) score and write every output of ``longtake run`` under ``out_dir``.

    The outputs are written as one set (``longtake.outputs.output_set``): they appear under
    ``out_dir`` together when all are written, and on an error or an interrupt nothing does.
    The budget (``scn.budget``) is checked before planning and again before flying.

    Raises:
        FlightFailed: the flight crashed or diverged (flight.csv and metrics.json of what was
            flown are still written, as a whole set).
        BudgetError: the run needs more samples, steps, frames or bytes than the budget allows.
        ScenarioError: a setting of the flight that cannot be flown (``Scenario.check_flight``).
    """
    scn.check_flight()  # before anything is planned
    out_dir = Path(out_dir)
    fo = flight_options(scn, options)
    shape = RunShape(video=fo.video, fps=fo.fps, width=fo.width, height=fo.height)
    with output_set(out_dir) as tmp:
        metrics, planned, plot_log, failure = _run_into(tmp, scn, options, shape)
    if failure is not None:
        raise FlightFailed(f"flight failed: {failure} (flight.csv and metrics.json hold what was flown)",
                           file=str(scn.path) if scn.path else None) from failure
    return RunResult(metrics, out_dir, planned, plot_log)


def _run_into(out_dir: Path, scn: Scenario, options: RunOptions, shape: RunShape):
    """build -> fly -> score -> write into ``out_dir`` (the output set's temporary folder)."""
    from longtake.flight.score import flight_csv

    planned = plan_scenario(scn, options.horizon, restarts=options.restarts, progress=options.progress, run=shape)
    metrics = write_plan_outputs(out_dir, planned, plot=options.plots, report=False)
    flight = build_flight(planned, flight_options(scn, options, out_dir / "onboard.mp4"))
    # the plan the outputs show (plan.png, trajectory.json, samples.csv, metrics' plan, flight.rrd):
    # online, the trajectory flown, i.e. the kept pieces published in flight, and their camera references
    shown, offline, label = planned, None, None
    if options.online:
        from longtake.online.planner import fly_and_score_online, online_planner

        planner = online_planner(flight, options)
        record, scored, failure, report = fly_and_score_online(flight, options, planner)
        online_plan = planner.as_planned()
        if online_plan is not None:  # else cut short: the offline plan's outputs stay
            metrics["plan"] = _write_online_plan(out_dir, online_plan, metrics["plan"])
            shown, offline = online_plan, planned.result.trajectory
            label = (f"flown online (K = {options.planner_slowdown:g}, the kept pieces of "
                     f"{len(report['windows'])} windows)")
        metrics["plan"]["online"] = report
    else:
        record, scored, failure = fly_and_score(flight)
    metrics["flight"] = scored.metrics

    header, cols = flight_csv(record, flight.targets, scored.track, flight.estimator)
    write_csv(out_dir / "flight.csv", header, cols)
    if flight.camera is not None and failure is None and len(flight.camera.frames) >= 3 \
            and (out_dir / "onboard.mp4").is_file():
        _score_video(out_dir, flight, scored, metrics["flight"])
    m, tr, tg = len(record), scored.track, flight.targets
    plot_log = {
        "t": record.t, "position": record.position, "ref_position": record.ref_position,
        "cam_heading": tr.heading, "heading_ref": tg.heading[:m], "cam_elevation": tr.elevation,
        "elevation_ref": tg.elevation[:m], "framing_error": tr.framing_error, "clamped": tr.clamped,
    }
    if scored.jolt_series is not None:
        plot_log["jolt_t"], plot_log["jolt"] = scored.jolt_series
    if options.plots and m > 2:
        from longtake.reports.plots import plot_flight, plot_plan

        plot_flight(out_dir / "flight.png", plot_log)
        plot_plan(out_dir / "plan.png", shown.result, shown.camera,
                  flown={"t": record.t, "position": record.position, "cam_heading": tr.heading,
                         "cam_elevation": tr.elevation}, label=label, offline=offline)
    write_metrics_json(out_dir / "metrics.json", metrics)
    if options.rerun:
        from longtake.reports.rerun import RRD_NAME, write_rerun_recording

        video = out_dir / "onboard.mp4" if scored.metrics.get("video") and failure is None else None
        write_rerun_recording(out_dir / RRD_NAME, shown, record, scored, flight.targets, video_path=video,
                              label=label, offline=offline)
    from longtake.reports.run_page import write_run_report

    write_run_report(out_dir)  # last: built from the files above
    return metrics, planned, plot_log, failure


def _score_video(out_dir: Path, flight, scored, flight_metrics: dict) -> None:
    """The onboard video scored from its pixels after the flight (``flight.image``, motion.csv):
    :func:`longtake.video_score.flight_image.score_flight_video` against the camera at each frame."""
    import numpy as np

    from longtake.video_score.flight_image import MOTION_RUN_HEADER, score_flight_video

    steps = np.array([f.step for f in flight.camera.frames])
    r = flight.camera.renderer
    image, cols = score_flight_video(out_dir / "onboard.mp4", scored.track.R_world_cam[steps], r.fovy,
                                     flight.targets.fps)
    flight_metrics["image"] = {**(flight_metrics.get("image") or {}), **image}
    write_csv(out_dir / "motion.csv", MOTION_RUN_HEADER, cols)


def _write_online_plan(out_dir: Path, online_plan: PlannedScenario, offline_metrics: dict) -> dict:
    """trajectory.json and samples.csv of the trajectory flown online (over the offline plan's),
    and metrics.json's ``plan`` for it: ``source: online``, the offline plan's under ``offline``."""
    from longtake.outputs import iter_plan_samples, write_samples_csv, write_trajectory_json
    from longtake.budget import SAMPLES_RATE_HZ
    from longtake.planned import plan_metrics

    traj = online_plan.result.trajectory
    write_trajectory_json(out_dir / "trajectory.json", traj)
    write_samples_csv(out_dir / "samples.csv", iter_plan_samples(traj, online_plan.camera, SAMPLES_RATE_HZ))
    return {**plan_metrics(online_plan), "source": "online", "offline": offline_metrics}
