"""Online planning in the loop (Sec. III-C): the receding windows planned as the flight goes.

The paper plans each window of the receding waypoint horizon when a waypoint is validated, from
the constrained state P_i (p, v, a at the end of the piece kept so far), keeps its first piece,
bounds that piece below by the planning time plus a margin (so that the next window is ready
before it is flown), and interrupts the search of (2) to send a feasible trajectory when the
waypoint comes first. :class:`OnlinePlanner` does this as a hook of the one flight loop
(:mod:`longtake.flight.loop`):

- window 0 is planned before take-off (no budget; its first piece bounded by the margin alone);
- the window from W_n (n pieces kept so far) is started on the simulation clock at the
  validation of W_{n-1}, the start of the last kept piece (the plan's own validation time: that
  piece's start knot; or later, when the planner is still busy), and is planned while that piece
  is flown. Its compute budget is the rest of that piece minus the margin, in SIMULATED time:
  the measured wall planning time times ``slowdown`` K (an onboard CPU K times slower than this
  machine) is what the window costs. The search of (2) is asked to stop once its elapsed wall
  time times K reaches the budget, and returns its best feasible point (``interrupted``);
- the new window's first piece is bounded below by the mean planning cost so far (wall time
  times K) plus the margin (the paper's bound);
- the kept pieces are published on the simulation clock when the window's cost has elapsed:
  ``loop.reference`` becomes the concatenated kept pieces (C2 at every join, each window
  starting from the previous piece's end state exactly), and the heading chain's preview the
  camera reference (``planning.camera.window_reference``) of the kept pieces followed
  by the newest window's unkept legs, joined C2 at the switch to what was published before,
  which it never changes (``longtake.online.camera.PublishedCamera``: a smooth leg aims at the
  next leg's start, which the next window moves). The search is stopped when its next step would overrun
  the budget; a window whose cost still exceeds it (its first feasible point of (2) came too
  late) is a deadline miss: its pieces are published when the kept ones end all the same (the
  flight cannot wait, and the reference stays C2) and ``deadline_misses`` counts it: on the
  modelled CPU that window would have been late. The next window starts when the planner is
  free, and never after the kept pieces end (with no budget left it returns its first feasible
  point).

Without interruption the windows are those of the offline receding horizon
(``planning.receding_horizon.receding_windows``, the same generator) with the first-piece bounds
of the online measurements: where no bound is active, the legs equal the offline plan's for the
same N_H (the offline plan's camera-rate re-plans aside, which an online planner cannot make).
A scenario without ``horizon`` is planned online with :data:`DEFAULT_ONLINE_HORIZON`.
"""
from __future__ import annotations

import math
import time

import numpy as np

from longtake.control.flight_controller import TrajectoryReference
from longtake.errors import LongtakeError
from longtake.flight.step import Hook, Step

__all__ = ["DEFAULT_ONLINE_HORIZON", "ONLINE_MARGIN_S", "OnlineReference", "OnlinePlanner", "fly_online",
           "online_targets", "online_planner", "fly_and_score_online"]

DEFAULT_ONLINE_HORIZON = 3  # N_H online where the scenario names none
ONLINE_MARGIN_S = 0.5  # the margin of the first-piece bound and of the budget [s]


class OnlineReference:
    """``t -> TrajectoryReference`` on the kept pieces published so far; past their end (a
    deadline miss, or the flight's end) a hold at their end position."""

    def __init__(self, trajectory) -> None:
        self.trajectory = trajectory
        self._hold = TrajectoryReference.hold(np.asarray(trajectory.evaluate(trajectory.duration), dtype=float))

    def __call__(self, t: float) -> TrajectoryReference:
        if t > self.trajectory.duration:
            return self._hold
        return TrajectoryReference.from_trajectory(self.trajectory, t)


class OnlinePlanner(Hook):
    """The online planner of Sec. III-C as a flight hook (see the module docstring).

    Args:
        planned: the planned scenario (its plan, and its offline result for the report).
        horizon: N_H (None: :data:`DEFAULT_ONLINE_HORIZON`; 0: the whole plan, one window per
            stop-to-stop part).
        slowdown: K > 0: a window's simulated cost is its wall planning time times K.
        margin_s: the margin [s] of the budget and of the first-piece bound.
        chain_hook: the heading chain hook whose preview follows the online trajectory (or None).
        camera_hook: the camera hook whose elevation command and POIs follow it (or None).
        clock: the wall clock the planning time is measured on (``time.perf_counter``).
    """

    def __init__(self, planned, horizon: int | None = None, slowdown: float = 1.0,
                 margin_s: float = ONLINE_MARGIN_S, chain_hook=None, camera_hook=None, controller: str = "foh_mpc",
                 clock=time.perf_counter, model_hook=None) -> None:
        if not (math.isfinite(slowdown) and slowdown > 0):
            raise LongtakeError(f"the planner slowdown must be > 0, got {slowdown}", field="--planner-slowdown")
        self.planned = planned
        self.plan = planned.scenario.plan
        self.horizon = DEFAULT_ONLINE_HORIZON if horizon is None else (None if int(horizon) == 0 else int(horizon))
        self.slowdown = float(slowdown)
        self.margin_s = float(margin_s)
        self.chain_hook, self.camera_hook, self.controller = chain_hook, camera_hook, controller
        self.model_hook = model_hook  # the camera model's hook (eis, gimbal), whose elevation follows too
        self.clock = clock
        self.dt = planned.scenario.sim.control_dt

    # ------------------------------------------------------------------ planning
    def reset(self, loop) -> None:
        from longtake.planning.camera import leg_min_durations
        from longtake.planning.preprocess import clamp_leg_speeds
        from longtake.planning.receding_horizon import WindowControl, receding_windows

        self.loop = loop
        self.windows: list[dict] = []
        self.pieces: list = []
        self.pending: list = []  # (ready time [s], WindowPlanned) not yet published
        self.result = None  # the HorizonResult once the last window is planned
        self.busy_until = 0.0  # the planner's simulated clock
        self.camera = None  # the published camera references (online_camera.PublishedCamera)
        self._costs: list[float] = []
        plan = self.plan
        self._gen = receding_windows(plan, self.horizon, clamp_leg_speeds(plan), leg_min_durations(plan), online=True,
                                     margin_s=self.margin_s)
        next(self._gen)
        c0 = self.clock()
        ev = self._gen.send(WindowControl(self.margin_s, None))  # before take-off: no budget
        self._note(ev, 0.0, None, self.clock() - c0, self.margin_s)
        self.pieces.extend(ev.pieces)
        self._publish(ev, 0.0)
        self._face_first_window(loop)
        self._finish_if_done()
        self._control = WindowControl

    def _face_first_window(self, loop) -> None:
        """The drone takes off facing the camera heading window 0 publishes at t = 0, and the
        heading chain starts there: the offline plan's heading at t = 0, which the loop was reset
        to, differs where it depends on the first legs' durations (a tangent heading from a stop
        holds the first direction of motion: example1's offline 13.50 deg against window 0's
        14.23 deg, a framing error of 0.73 deg from take-off, the flight's largest, against an
        expected 0.7). This hook resets before the heading chain's (it is first in the loop)."""
        psi0 = float(self.camera.heading(0.0))
        if self.chain_hook is not None:
            self.chain_hook.start_next_at(psi0)  # this flight only: the next reset is the offline psi0 again
        st, vehicle = getattr(loop, "state", None), getattr(loop, "vehicle", None)
        if st is not None and vehicle is not None:  # a flight loop (not a planner driven alone)
            loop.state = vehicle.reset(st.position, psi0, st.velocity)

    def _note(self, ev, t_start: float, budget: float | None, compute: float, requested: float) -> None:
        """The window's record in ``plan.online.windows``; ``requested``: the first-piece bound
        sent [s] (``first_piece_bound_s`` is the one it had: the camera rate's where the sent one
        left no feasible times of flight, ``bound_dropped``)."""
        cost = compute * self.slowdown
        self.windows.append({
            "first_leg": ev.first + 1, "t_start_s": t_start, "compute_s": compute, "cost_s": cost,
            "budget_s": budget, "interrupted": bool(ev.interrupted), "first_piece_s": float(ev.pieces[0].duration),
            "first_piece_bound_s": ev.first_piece_bound_s, "first_piece_requested_s": float(requested),
            "bound_dropped": bool(ev.bound_dropped),
            "deadline_miss": budget is not None and cost > budget})

    def _finish_if_done(self) -> None:
        if self.result is None and len(self.pieces) == self.plan.n_legs:
            try:
                self._gen.send(None)
            except StopIteration as done:
                self.result = done.value

    def _plan_next(self, t: float) -> None:
        """Plan the window from W_n during the last kept piece, started at ``t`` [s]."""
        from longtake.planning.polynomial import PiecewisePolynomial

        knots = PiecewisePolynomial.concatenate(self.pieces).knots
        budget = max(float(knots[-1]) - t - self.margin_s, 0.0)
        est = float(np.mean(self._costs)) if self._costs else 0.0
        K = self.slowdown
        c0 = self.clock()
        last = [c0, 0.0]  # the previous reading, the longest step between readings

        def stop() -> bool:
            # stop when the next step of the search would overrun the budget (its steps are
            # timed by the readings; the longest so far is the estimate)
            now = self.clock()
            last[1] = max(last[1], now - last[0])
            last[0] = now
            return (now - c0 + last[1]) * K >= budget

        ev = self._gen.send(self._control(est + self.margin_s, stop))
        compute = self.clock() - c0
        self._note(ev, t, budget, compute, est + self.margin_s)
        cost = compute * K
        self._costs.append(cost)
        self.pieces.extend(ev.pieces)
        # published when its cost has elapsed, and at the latest when the kept pieces end (a
        # deadline miss: the flight cannot wait; the reference stays C2, the miss is counted);
        # the planner is free from then on (a late window never delays the next one past the
        # end of the pieces kept, which would leave the flight without a reference)
        ready = min(t + cost, float(knots[-1]))
        self.busy_until = ready
        self.pending.append((ready, ev))
        self._finish_if_done()

    def _next_start(self) -> float:
        """When the next window starts: the validation of W_{n-1} (n pieces kept), or when the
        planner is free, whichever is later."""
        start = float(sum(p.duration for p in self.pieces[:-1]))
        return max(start, self.busy_until)

    # ------------------------------------------------------------------ publishing
    def _publish(self, ev, t: float) -> None:
        """Swap the loop's reference for the kept pieces known at ``t``, and the camera preview
        for those followed by ``ev``'s unkept legs."""
        from longtake.flight.setup import heading_reference, poi_rows
        from longtake.online.camera import PublishedCamera
        from longtake.planning.camera import window_reference
        from longtake.planning.polynomial import PiecewisePolynomial

        n_pub = ev.first + ev.keep
        kept = PiecewisePolynomial.concatenate(self.pieces[:n_pub])
        self.published = kept
        self.loop.reference = OnlineReference(kept)
        rest = [ev.window.segment(j) for j in range(ev.keep, ev.window.n_segments)]
        preview = PiecewisePolynomial.concatenate(self.pieces[:n_pub] + rest)
        ref = window_reference(self.plan, preview, 0, None)
        if self.camera is None:
            self.camera = PublishedCamera(ref, self.plan.limits.camera_rate_max)
        else:  # from t on, C2: what was published before t stands (longtake.online.camera)
            self.camera.publish(t, ref)
        cam = self.camera
        t_end = preview.duration + self.planned.scenario.sim.duration_margin_s + 5.0
        if self.chain_hook is not None:
            self.chain_hook.ref_fn = heading_reference(self.planned, self.controller, t_end, camera=cam)
        if self.camera_hook is not None or self.model_hook is not None:
            from longtake.control.elevation import zero_phase_lowpass

            grid = np.arange(int(math.ceil(t_end / self.dt)) + 1) * self.dt
            elev = np.asarray(cam.elevation(grid), dtype=float)
            elev_cmd = zero_phase_lowpass(grid, elev) if grid.size > 20 else elev
            if self.model_hook is not None:
                self.model_hook.set_elevation(elev_cmd)
            if self.camera_hook is not None:
                self.camera_hook.elevation_cmd = elev_cmd
                # legs past the preview count as its last one (its POI, if any)
                self.camera_hook.poi_rows = poi_rows(self.planned, grid, trajectory=preview)

    def before_step(self, step: Step) -> None:
        t = step.t
        swapped = False
        while self.pending and self.pending[0][0] <= t + 1e-9:
            _, ev = self.pending.pop(0)
            self._publish(ev, t)
            swapped = True
        if self.result is None and t >= self._next_start() - 1e-9:
            self._plan_next(t)
            while self.pending and self.pending[0][0] <= t + 1e-9:
                _, ev = self.pending.pop(0)
                self._publish(ev, t)
                swapped = True
        if swapped:
            step.reference = self.loop.reference(t)

    # ------------------------------------------------------------------ report
    @property
    def done(self) -> bool:
        """Every window planned and published."""
        return self.result is not None and not self.pending

    def end_s(self) -> float:
        """The end of the flown trajectory [s] (every piece)."""
        return float(sum(p.duration for p in self.pieces))

    def trajectory(self):
        """The flown trajectory: every kept piece, concatenated (C2 at the joins)."""
        from longtake.planning.polynomial import PiecewisePolynomial

        return PiecewisePolynomial.concatenate(self.pieces)

    def as_planned(self):
        """The online flight as a plan (``longtake.planned.PlannedScenario``): the kept pieces (the
        ``HorizonResult`` of the windows planned in flight, reported leg by leg as a plan is:
        ``planning.planner.horizon_plan_result``) and the published camera references; None
        while a window is still unplanned (a flight cut short)."""
        if self.result is None:
            return None
        from longtake.planned import PlannedScenario
        from longtake.planning.planner import horizon_plan_result

        res = horizon_plan_result(self.plan, self.result, compute_s=float(sum(w["compute_s"] for w in self.windows)),
                                  qp_solves=self.result.qp_solves, horizon=self.horizon)
        return PlannedScenario(self.planned.scenario, res, self.camera)

    def report(self) -> dict:
        """metrics.json's ``plan.online``."""
        offline = float(self.planned.result.duration_s)
        dur = self.end_s()
        return {
            "horizon": self.horizon, "slowdown": self.slowdown, "margin_s": self.margin_s,
            "windows": self.windows,
            "deadline_misses": int(sum(w["deadline_miss"] for w in self.windows)),
            "interrupted": int(sum(w["interrupted"] for w in self.windows)),
            "bound_drops": int(sum(w["bound_dropped"] for w in self.windows)),
            "duration_s": dur, "offline_duration_s": offline, "duration_ratio": dur / offline,
            "offline_horizon": self.planned.result.horizon,
            "leg_durations_s": [float(p.duration) for p in self.pieces],
            "camera_switches": self.camera.report(),
            "camera_deviation": self.camera_deviation(),
        }

    def camera_deviation(self) -> dict:
        """The published camera references against Sec. II's rules applied afterwards to the
        whole flown trajectory (``window_reference`` on every kept piece), on the T_S grid of
        the flight: per axis RMS and max [deg]."""
        from longtake.planning.camera import window_reference

        rules = window_reference(self.plan, self.trajectory(), 0, None)
        return self.camera.deviation(rules, np.arange(int(self.end_s() / self.dt) + 1) * self.dt)


def fly_online(loop, planner: OnlinePlanner, margin_s: float, max_s: float):
    """Fly ``loop`` until every window is published and the trajectory's end plus ``margin_s``
    [s] is reached (at most ``max_s`` [s]); returns the record (``FlightLoop.fly``'s contract:
    a FlightError carries the rows flown in ``.log``)."""
    from longtake.sim.errors import FlightError

    try:
        while True:
            t = loop.time
            if (planner.done and t >= planner.end_s() + margin_s) or t >= max_s:
                break
            loop.before_step()
            loop.physics_step()
            loop.after_step()
        return loop.finish()
    except FlightError as err:
        loop.close(failed=True)
        err.log = loop.record
        raise
    except BaseException:
        loop.close(failed=True)
        raise


def online_targets(flight, planner: OnlinePlanner, n_rows: int):
    """The flight's targets (``FlightTargets``) on ``n_rows`` rows of the T_S grid, from the
    camera references the online planner published (``online_camera.PublishedCamera``: C2
    across the switches; what the heading chain was given) instead of the offline plan's."""
    import dataclasses

    from longtake.control.elevation import zero_phase_lowpass
    from longtake.flight.setup import poi_rows

    traj = planner.trajectory()  # every leg, unless the flight was cut short (max_duration_s)
    cam = planner.camera
    grid = np.arange(n_rows) * planner.dt
    elev = np.asarray(cam.elevation(grid), dtype=float)
    return dataclasses.replace(flight.targets, heading=np.asarray(cam.heading(grid), dtype=float), elevation=elev,
                               elevation_cmd=zero_phase_lowpass(grid, elev) if grid.size > 20 else elev,
                               poi=poi_rows(planner.planned, grid, trajectory=traj))


def online_planner(flight, options) -> OnlinePlanner:
    """The online planner of a run (``RunOptions``) for a built flight: N_H ``--horizon``, else
    the scenario's; K ``--planner-slowdown``; the flight's heading chain and camera hooks."""
    horizon = options.horizon if options.horizon is not None else flight.planned.scenario.plan.horizon
    return OnlinePlanner(flight.planned, horizon, options.planner_slowdown, chain_hook=flight.chain_hook,
                         camera_hook=flight.camera, controller=flight.options.controller,
                         model_hook=flight.camera_model)


def fly_and_score_online(flight, options, planner: OnlinePlanner | None = None):
    """``run.fly_and_score`` with the online planner in the loop (``planner``, default
    :func:`online_planner`): ``(record, ScoredFlight, failure, plan.online report)``;
    ``flight.targets`` becomes the online trajectory's (what is scored)."""
    from longtake.flight.score import score_record
    from longtake.sim.errors import FlightError

    scn = flight.planned.scenario
    planner = planner if planner is not None else online_planner(flight, options)
    loop = flight.loop
    loop.hooks.insert(0, planner)  # first: the hooks after it see the swapped reference and preview
    margin = scn.sim.duration_margin_s
    max_s = options.max_duration_s if options.max_duration_s is not None else \
        20.0 * float(flight.planned.result.duration_s) + 60.0
    flight.reset()
    failure = None
    wall0 = time.perf_counter()
    try:
        record = fly_online(loop, planner, margin, max_s)
    except FlightError as err:
        failure, record = err, err.log
    wall = time.perf_counter() - wall0
    flight.targets = online_targets(flight, planner, len(record))
    scored = score_record(record, flight.targets, heading_compute_s=flight.heading_compute_s, wall_s=wall,
                          camera=flight.camera, failure=failure, estimator=flight.estimator)
    return record, scored, failure, planner.report()
