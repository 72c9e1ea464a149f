"""Receding waypoint horizon, Sec. III-C.

For a horizon N_H and a plan of at least N_H + 2 waypoints, the trajectory is computed on the
window W_i..W_{i+N_H} (times of flight (2) on the minimum-jerk QP (1)), with the window's last
waypoint forced to stop and, from the second window on, its first waypoint replaced by the
constrained state P_i (position, velocity and acceleration at the end of the piece kept so far).
Only the window's first piece is kept; the window then moves by one waypoint, until it holds the
plan's final waypoint, when the whole window is kept. A window ends at the first interior stop
of the plan, and one that ends there is also kept whole (the stop separates the problem: nothing
beyond it could change these legs; a departure from the paper, which re-plans them). Continuity at each junction holds by
construction (the constrained state is the previous piece's end state, exactly).

Online option: the first piece of every window must last at least the measured planning time
(the running mean of the window computation times so far; nothing is measured before the first
window) plus ``margin_s``, so that the next window is ready before the piece is flown. The
windows are a generator (:func:`receding_windows`): the planner in the flight loop
(``longtake.online.planner``, ``longtake run --online``) drives it one window per validated waypoint,
sending each window its first-piece bound and the budget (``stop``) of its search of (2).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .flight_plan import AngleMode, FlightPlan, PlanError, WaypointType
from .camera.rate import camera_ratio_function, with_lead
from .camera.reference import build_axis
from .min_jerk import MinJerkSolver, problem_from_plan
from .polynomial import PiecewisePolynomial
from .times_of_flight import (RESTART_FACTOR, SearchSettings, TimesOfFlight, TimesOfFlightInfeasible, first_guess,
                              optimise_times_of_flight)
from .times_of_flight_parts import optimise_times_of_flight_parts

#: a window that keeps one piece shrinks its first WINDOW_FOCUS legs (receding_windows' focus)
WINDOW_FOCUS = 3

__all__ = ["HorizonResult", "WindowControl", "WindowPlanned", "plan_window", "plan_receding_horizon",
           "receding_windows"]


@dataclass(frozen=True)
class HorizonResult:
    """Trajectory over the whole plan assembled from receding windows (or one window).

    trajectory: N segments, segment i joins the validation of W_i to that of W_{i+1}.
    durations: (N,) [s].  active: per leg, its active constraints ("name@legK" names a
    constraint of plan leg K, 1-based, that blocked this leg).  corridor_excursion_m: (N,).
    autonext_distance_m: (N+1,) exact distance of each autonext validation point (nan else).
    knot_states: (N+1, 3, 3) p, v, a at each validation.  windows: number of windows solved (a
    whole plan in lockstep: its stop-to-stop parts).  qp_solves: QP (1) / linear solves in total
    (in lockstep: rounds of the whole plan's QP).  iterations: outer iterations of (2) in total.
    first_piece_bounds: (N,) the lower bound imposed on each piece when it was a window's first
    piece [s] (camera rate and, online, planning time + margin).  window_compute_s: per window
    [s] (in lockstep one entry: the parts are computed together).
    fallback_stops: windows where no times of flight were found from the constrained state, so
    that the piece kept before was re-planned to end at rest on its waypoint (0 normally).
    """

    trajectory: PiecewisePolynomial
    durations: np.ndarray
    active: tuple[tuple[str, ...], ...]
    corridor_excursion_m: np.ndarray
    autonext_distance_m: np.ndarray
    knot_states: np.ndarray
    windows: int
    qp_solves: int
    iterations: int
    first_piece_bounds: np.ndarray
    window_compute_s: tuple[float, ...]
    fallback_stops: int = 0


def _relabel(names: tuple[str, ...], first: int) -> tuple[str, ...]:
    """Window-local "name@j" (segment j of the window) -> "name@legK" (plan leg K = first + j + 1)."""
    out = []
    for n in names:  # re.sub(r"@(\d+)$", ...) without a regular expression per name (4730 per whole lock200)
        head, at, tail = n.rpartition("@")
        out.append(f"{head}@leg{first + int(tail) + 1}" if at and tail.isascii() and tail.isdigit() else n)
    return tuple(out)


def plan_window(plan: FlightPlan, first: int, last: int, speed_limits: np.ndarray, min_durations: np.ndarray,
                *, start_state: np.ndarray | None = None, camera_durations: np.ndarray | None = None,
                initial: np.ndarray | None = None, slp_max_legs: int = 0, restart_factor: float = 0.0,
                camera=None, stop=None, focus: int | None = None, inherit: MinJerkSolver | None = None,
                **problem_options) -> tuple[TimesOfFlight, MinJerkSolver]:
    """Times of flight (2) on waypoints first..last, the last forced to stop (plan legs first+1..last).

    camera: the camera-rate constraint of (2) for these legs (``camera.camera_ratio_function``).
    stop: interrupts the search of (2) at its best feasible point (``optimise_times_of_flight``).
    inherit: the previous window's solver: its corridor checkpoints, knot-speed cuts and active
    rows on the legs both windows share start this one's QP (1) (``MinJerkSolver.inherit_from``;
    lock200 under N_H = 5: 0.78 of the planning time, bench/README.md).
    A window with no feasible times of flight raises :class:`TimesOfFlightInfeasible` naming
    the plan's leg as the user counts it (``leg 4 (W3 -> W4)``)."""
    pr = problem_from_plan(plan, first, last, start_state=start_state, force_final_stop=True,
                           speed_limits=speed_limits[first:last], **problem_options)
    solver = MinJerkSolver(pr)
    if inherit is not None:
        solver.inherit_from(inherit)
    sl = slice(first, last)
    try:
        tof = optimise_times_of_flight(
            pr, speed_limits[sl], plan.limits, wind=plan.wind, min_durations=min_durations[sl],
            camera_durations=None if camera_durations is None else camera_durations[sl],
            initial=initial, solver=solver, camera=camera, stop=stop,
            settings=SearchSettings(slp_max_legs=slp_max_legs, restart_factor=restart_factor, focus=focus))
    except PlanError as e:  # the window's leg index -> the plan's
        if e.leg is not None:
            e.leg += first
        raise
    return tof, solver


def leg_label(plan: FlightPlan, leg: int) -> str:
    """``leg 4 (W3 -> W4)`` for the 0-based leg 3: legs as the user counts them."""
    return f"leg {leg + 1} ({plan.waypoints[leg].name} -> {plan.waypoints[leg + 1].name})"


def _chain_starts(plan: FlightPlan) -> dict:
    """Per axis, (N,) per leg the first leg whose camera reference it depends on through a smooth
    transition (the transition's first leg, for its legs and for the leg right after it, which
    the transition aims at); the leg itself otherwise."""
    from .camera.reference import behaviours

    N = plan.n_legs
    out = {}
    for axis in ("heading", "elevation"):
        bs = behaviours(plan, axis)
        cs = np.arange(N)
        for k in range(1, N):
            if bs[k - 1].mode is AngleMode.SMOOTH and bs[k - 1].end is None:
                cs[k] = cs[k - 1]
        out[axis] = cs
    return out


@dataclass(frozen=True)
class WindowControl:
    """What the online planner (Sec. III-C) sends :func:`receding_windows` for its next window.

    min_first_s: lower bound on the window's first piece [s] (the planning time of the window
    that will be planned while it is flown, plus a margin).  stop: asked by the search of (2)
    once it holds a feasible point; True returns that point (the compute budget ran out).
    """

    min_first_s: float = 0.0
    stop: Callable[[], bool] | None = None


@dataclass(frozen=True)
class WindowPlanned:
    """One window of :func:`receding_windows`, as it is planned.

    first: its first leg (0-based); keep: the pieces it kept (legs first..first+keep-1);
    pieces: those pieces (one-segment PiecewisePolynomials, from the kept state at W_first);
    window: the whole window's trajectory (its legs after the kept ones are a preview);
    compute_s: wall planning time [s]; interrupted: the search was stopped by its budget;
    first_piece_bound_s: the lower bound its first piece had [s]; bound_dropped: the online
    bound sent (``WindowControl.min_first_s``) left no feasible times of flight, and the window
    was planned without it (its first piece bounded by the camera rate alone).
    """

    first: int
    keep: int
    pieces: tuple
    window: PiecewisePolynomial
    compute_s: float
    interrupted: bool
    first_piece_bound_s: float
    bound_dropped: bool = False


def plan_receding_horizon(plan: FlightPlan, horizon: int | None, speed_limits: np.ndarray,
                          camera_min_durations: np.ndarray, **options) -> HorizonResult:
    """Sec. III-C, every window at once (:func:`receding_windows` driven to its end); the options
    are those of :func:`receding_windows`."""
    gen = receding_windows(plan, horizon, speed_limits, camera_min_durations, **options)
    try:
        next(gen)
        while True:
            gen.send(None)
    except StopIteration as done:
        return done.value


def _check_windows(horizon: int | None, focus: int | None, online: bool, margin_s: float) -> None:
    """:func:`receding_windows`' options in range (PlanError naming the one that is not)."""
    if horizon is not None and int(horizon) < 1:
        raise PlanError(f"horizon must be >= 1, got {horizon}")
    if focus is not None and int(focus) < 1:
        raise PlanError(f"focus must be >= 1 (legs a window shrinks) or None, got {focus}")
    if online and not (np.isfinite(margin_s) and margin_s >= 0):
        raise PlanError(f"margin_s must be >= 0, got {margin_s}")


def _next_stops(is_stop: list[bool]) -> np.ndarray:
    """(N + 1,) the first stop (or the end, N) after each waypoint."""
    N = len(is_stop) - 1
    next_stop = np.full(N + 1, N)
    for j in range(N - 1, 0, -1):
        next_stop[j - 1] = j if is_stop[j] else next_stop[j]
    return next_stop


def _plan_bounded(plan: FlightPlan, i: int, last: int, vl: np.ndarray, lo: np.ndarray, bounds: np.ndarray,
                  cam: np.ndarray, ctl, problem_options: dict, *, inherit, **window):
    """The window from waypoint ``i`` under its first piece's bound ``lo[i]``: ``(tof, solver,
    dropped)``. Online (``ctl``), a first piece held long from a moving state can wander out of
    its corridor; where the bound is above the camera's, the window is then planned without it
    rather than not at all (``dropped``; ``lo[i]`` and ``bounds[i]`` set back: the window record
    shows the bound it had, its first piece may then be shorter)."""
    try:
        tof, solver = plan_window(plan, i, last, vl, lo, camera_durations=cam, stop=None if ctl is None else ctl.stop,
                                  inherit=inherit, **window, **problem_options)
        return tof, solver, False
    except PlanError:
        if ctl is None or not lo[i] > cam[i]:
            raise
        lo[i] = bounds[i] = cam[i]
        tof, solver = plan_window(plan, i, last, vl, lo, camera_durations=cam, stop=ctl.stop, **window,
                                  **problem_options)
        return tof, solver, True


def _first_piece_bound(cam: np.ndarray, i: int, ctl, online_s: float | None) -> np.ndarray:
    """The window's lower bounds: the camera's, the first piece's raised to the online planner's
    ``ctl.min_first_s`` (in the loop) or, planning offline as online, to ``online_s`` (the mean
    planning time so far plus the margin; None: not online)."""
    lo = cam.copy()
    if ctl is not None:
        lo[i] = max(lo[i], float(ctl.min_first_s))
    elif online_s is not None:
        lo[i] = max(lo[i], online_s)
    return lo


class _Kept:
    """What the receding windows kept so far (Sec. III-C): the pieces, their durations, active
    constraints and corridor excursions, the knot states and autonext distances, and the QP (1)
    solves and evaluations of (2) it took."""

    def __init__(self, plan: FlightPlan) -> None:
        N = plan.n_legs
        self.pieces: list[PiecewisePolynomial] = []
        self.durations: list[float] = []
        self.active: list[tuple[str, ...]] = []
        self.exc: list[float] = []
        self.dist = np.full(N + 1, np.nan)
        self.knots = np.zeros((N + 1, 3, 3))
        self.knots[0, 0] = plan.positions[0]
        self.qp_solves = self.iterations = 0

    def count(self, tof: TimesOfFlight, solver: MinJerkSolver) -> None:
        self.qp_solves += solver.total_solves
        self.iterations += tof.iterations

    def keep(self, tof: TimesOfFlight, i: int, keep: int) -> None:
        """The first ``keep`` legs of a window from waypoint ``i``."""
        sol = tof.solution
        for j in range(keep):
            self.pieces.append(sol.trajectory.segment(j))
            self.durations.append(float(tof.durations[j]))
            self.active.append(_relabel(tof.active[j], i))
            self.exc.append(float(sol.corridor_excursion_m[j]))
            self.knots[i + j + 1] = sol.knot_states[j + 1]
            self.dist[i + j + 1] = sol.autonext_distance_m[j + 1]

    def replace_last(self, tof1: TimesOfFlight, i: int) -> None:
        """The piece kept last (leg i - 1) replaced by the one-leg window ``tof1`` ending at rest
        on W_i (the fallback)."""
        s1 = tof1.solution
        self.pieces[-1] = s1.trajectory.segment(0)
        self.durations[-1] = float(tof1.durations[0])
        self.active[-1] = _relabel(tof1.active[0], i - 1)
        self.exc[-1] = float(s1.corridor_excursion_m[0])
        self.knots[i] = s1.knot_states[1]
        self.dist[i] = np.nan


def _second_start(plan: FlightPlan, i: int, last: int, vl: np.ndarray, lo: np.ndarray, cam: np.ndarray, slp: int,
                  cam_fn, kept: _Kept, tof: TimesOfFlight, solver: MinJerkSolver, problem_options: dict):
    """(2) is not convex: a second start of the whole plan from the legs' rest-to-rest times (each
    leg alone, from rest to rest: what a horizon of 1 would fly); the shorter flight is kept:
    ``(tof, solver)``."""
    rest = []
    for k in range(i, last):
        tk, sk = plan_window(plan, k, k + 1, vl, lo, camera_durations=cam, **problem_options)
        rest.append(float(tk.durations[0]))
        kept.count(tk, sk)
    try:
        tof2, solver2 = plan_window(plan, i, last, vl, lo, camera_durations=cam, initial=np.array(rest),
                                    slp_max_legs=slp, camera=cam_fn, **problem_options)
    except PlanError:
        return tof, solver
    kept.count(tof2, solver2)
    if float(np.sum(tof2.durations)) < float(np.sum(tof.durations)) - 1e-9:
        return tof2, solver2
    return tof, solver


class _CameraStates:
    """The camera reference kept so far by the receding windows (Sec. III-C): per kept knot, per
    axis its state (angle, rate, acceleration), from which each window's reference starts, and
    the kept legs that share a smooth transition with a window's first leg (evaluated whole,
    those legs fixed). ``durations``: the kept legs' durations (the windows' list, appended to)."""

    def __init__(self, plan: FlightPlan, durations: list[float]) -> None:
        self.plan, self.durations = plan, durations
        self.chain0 = _chain_starts(plan)
        self.states: dict = {0: {}}  # W0: at rest

    def window(self, first: int) -> tuple[dict, dict]:
        """Per axis (the kept prefix sharing a smooth transition with leg ``first``, the state at
        its first knot)."""
        prefixes, starts = {}, {}
        for axis, cs in self.chain0.items():
            c0 = int(cs[first])
            if c0 < first:
                prefixes[axis] = float(np.sum(self.durations[c0:first]))
            if axis in self.states[c0]:
                starts[axis] = self.states[c0][axis]
        return prefixes, starts

    def ratio_function(self, first: int, legs: int):
        """The camera constraint of (2) for a window of ``legs`` legs from ``first`` (None where no
        camera axis moves on those legs)."""
        prefixes, starts = self.window(first)
        return camera_ratio_function(self.plan, first, starts, prefixes, legs=legs)

    def keep(self, first: int, traj: PiecewisePolynomial, keep: int) -> None:
        """The reference's state at the knots just kept (the next windows start from them)."""
        prefixes, starts = self.window(first)
        for j in range(keep):
            self.states.setdefault(first + j + 1, {})
        for axis in self.chain0:
            lead = prefixes.get(axis, 0.0)
            full = with_lead(traj, lead) if lead else traj
            n_pre = 1 if lead else 0
            ps = build_axis(self.plan, full, axis, first, starts.get(axis), lead_s=lead)
            for j in range(keep):
                t = lead + float(traj.knots[j + 1])
                f = ps[n_pre + j].eval_all(np.array([t]))
                self.states[first + j + 1][axis] = tuple(float(x[0]) for x in f)


def _warm_start(plan: FlightPlan, tof: TimesOfFlight, vl: np.ndarray, i: int, keep: int, last: int, nlast: int,
                moving: bool, is_stop: list[bool]) -> np.ndarray | None:
    """The next window's first guess (legs i..nlast, after ``keep`` legs kept from a window that
    ended at ``last``; ``moving``: it starts from a constrained state, not at rest): the
    window's remaining durations, and for new legs the first guess that (2) makes without one; a
    window from a stop has no warm start at all, as a part planned alone (the speed alone, L / v,
    used before for new legs, made the parts of a whole plan after its first stop 2-7 % longer
    on random plans of 50-1000 legs; under N_H = 3, 5 the change is neutral: 3338 -> 3346 s over
    four plans)."""
    N = plan.n_legs
    prev = np.asarray(tof.durations[keep:], dtype=float)[: nlast - i]
    Lnew = np.linalg.norm(plan.positions[i + prev.size + 1 : nlast + 1] - plan.positions[i + prev.size : nlast],
                          axis=1)
    guess_new = first_guess(Lnew, vl[i + prev.size : nlast], plan.limits)
    if prev.size and moving and last < N and not is_stop[last]:
        # a new leg ends the window at a forced stop, as the last leg of this window did:
        # it starts with the stretch that leg needed over its rest-to-rest guess (from a
        # moving state a leg needs more time to stop; the guess alone was 1.5 times too short)
        Lp = float(np.linalg.norm(plan.positions[last] - plan.positions[last - 1]))
        stretch = float(tof.durations[-1]) / float(first_guess(np.array([Lp]), vl[last - 1 : last], plan.limits)[0])
        guess_new = guess_new * min(max(stretch, 1.0), 3.0)
    return None if prev.size == 0 and not moving else np.concatenate([prev, guess_new])


def receding_windows(plan: FlightPlan, horizon: int | None, speed_limits: np.ndarray,
                     camera_min_durations: np.ndarray, *, online: bool = False,
                     margin_s: float = 0.5, slp_max_legs: int = 12, lockstep: bool = True,
                     restarts: bool = False, progress: Callable[[int], None] | None = None,
                     camera: bool = True, focus: int | None = WINDOW_FOCUS, **problem_options):
    """Sec. III-C as a generator: it yields before each window (None before the first, then the
    :class:`WindowPlanned` of the last one, and once more after the last window) and is sent a
    :class:`WindowControl` for the next window, or None (offline: with ``online``, the first piece is bounded by the mean planning
    time so far plus ``margin_s``); it returns the :class:`HorizonResult`. The online planner in
    the loop (``longtake.online.planner``) drives it window by window as the flight validates the
    waypoints; a window that finds no times of flight from the constrained state then raises
    (the fallback re-plans the piece being flown) when a WindowControl was sent.

    Sec. III-C; ``horizon`` None, or a plan of fewer than N_H + 2 waypoints: the whole plan at once.

    slp_max_legs: a whole-plan problem of at most this many legs gets the SLP polish of (2)
    (see :func:`optimise_times_of_flight`); receding windows do not (speed over the last percent).
    lockstep: a whole plan with interior stops (and no SLP polish, not online) advances its
    stop-to-stop parts together (:func:`optimise_times_of_flight_parts`); False solves them one
    after another (the same results to rounding, about twice the time; for comparison).
    restarts: every problem (2) whose result has a leg longer than ``RESTART_FACTOR`` times its
    first guess is searched again from its first result with those legs back at their guess,
    the shorter kept (random plans of N = 200 legs, whole: 5-6 % shorter flights for about 60 %
    more planning time).
    progress: called with the number of legs planned so far (their times of flight final), from
    0 to N, as the windows (or, in lockstep, the parts) are finished.
    camera: the camera-rate limit as a constraint of (2) in every mode, exact, on the reference
    the camera will follow (``camera.camera_ratio_function``): each window's reference
    starts from the state of the reference kept so far, and a smooth transition that began on
    legs already kept is evaluated whole (those legs fixed). False: only the lower bounds
    ``camera_min_durations``.
    focus: a window that keeps only its first piece shrinks (phase 3 of (2)) only its first
    ``focus`` legs; its later legs keep the feasible durations of phases 1-2, and each is
    searched in full by the windows that reach it (``optimise_times_of_flight``'s ``focus``;
    None: every leg of every window, the paper's).
    """
    N = plan.n_legs
    vl = np.asarray(speed_limits, dtype=float).reshape(N)
    cam = np.asarray(camera_min_durations, dtype=float).reshape(N)
    _check_windows(horizon, focus, online, margin_s)
    whole = horizon is None or N + 1 < int(horizon) + 2
    nh = N if whole else int(horizon)
    # a stop waypoint separates the problem: nothing after it changes (1) or (2) before it (the
    # state there is fixed, the costs and constraints are per leg, and the total time is a sum).
    # So a receding window ends at its first interior stop (less work per window), and the whole
    # plan is solved stop to stop, each part its own problem (2): solved together, a violation in
    # one part damped the shrinking of every other (N = 200: 2356 s of flight, most legs not
    # tight; stop to stop every leg is tight). The parts of a whole plan advance in lockstep
    # (_plan_parts_lockstep: one QP (1) of the whole plan per round), unless the plan is small
    # enough for the SLP polish and second start, or online (whose bound is per window).
    is_stop = [w.type is WaypointType.STOP for w in plan.waypoints]
    next_stop = _next_stops(is_stop)
    slp = slp_max_legs if (whole and N <= slp_max_legs) else 0
    kept = _Kept(plan)
    bounds = np.zeros(N)
    times: list[float] = []
    start_state = prev_start = prev_solver = initial = None
    prev_lo = cam
    fallbacks = i = 0
    problem_options = dict(problem_options, restart_factor=RESTART_FACTOR if restarts else 0.0)
    report = progress or (lambda done: None)
    report(0)
    if lockstep and whole and not slp and not online and int(next_stop[0]) < N:
        return _plan_parts_lockstep(plan, vl, cam, next_stop, report,
                                    camera=camera_ratio_function(plan) if camera else None, **problem_options)
    cams = _CameraStates(plan, kept.durations) if camera else None
    camera_for = cams.ratio_function if camera else (lambda first, legs: None)
    keep_camera_states = cams.keep if camera else (lambda first, traj, keep: None)
    event = None
    while True:
        ctl = yield event
        last = int(next_stop[i]) if whole else min(i + nh, int(next_stop[i]))
        lo = _first_piece_bound(cam, i, ctl, (float(np.mean(times)) if times else 0.0) + margin_s if online else None)
        bounds[i] = lo[i]
        keep = last - i if (whole or last == N or is_stop[last]) else 1
        wfocus = None if (focus is None or keep > 1) else int(focus)  # a window kept whole is searched whole
        t0 = time.perf_counter()
        cam_fn = camera_for(i, last - i)
        try:
            tof, solver, dropped = _plan_bounded(plan, i, last, vl, lo, bounds, cam, ctl, problem_options,
                                                 start_state=start_state, initial=initial, slp_max_legs=slp,
                                                 camera=cam_fn, focus=wfocus, inherit=prev_solver)
        except PlanError:
            if i == 0 or start_state is None or ctl is not None:
                raise
            # fallback: no times of flight found from the constrained state P_i. Re-plan the
            # piece kept last as a one-leg window ending at rest on W_i (always feasible), and
            # go on from there as from a stop (reported in ``fallback_stops``).
            tof1, solver1 = plan_window(plan, i - 1, i, vl, prev_lo, start_state=prev_start,
                                        camera_durations=cam, camera=camera_for(i - 1, 1), **problem_options)
            keep_camera_states(i - 1, tof1.solution.trajectory, 1)
            kept.count(tof1, solver1)
            kept.replace_last(tof1, i)
            fallbacks += 1
            start_state = None
            initial = None
            continue
        if whole and slp:
            tof, solver = _second_start(plan, i, last, vl, lo, cam, slp, cam_fn, kept, tof, solver, problem_options)
        times.append(time.perf_counter() - t0)
        prev_solver = solver
        kept.count(tof, solver)
        sol = tof.solution
        keep_camera_states(i, sol.trajectory, keep)
        kept.keep(tof, i, keep)
        event = WindowPlanned(i, keep, tuple(kept.pieces[-keep:]), sol.trajectory, times[-1], tof.interrupted,
                              float(lo[i]), dropped)
        report(i + keep)
        if i + keep == N:
            yield event  # the last window (what is sent back is not used)
            break
        prev_start, prev_lo = start_state, lo
        i += keep
        # from a stop the next window starts at rest; else from the constrained state P_i
        start_state = None if is_stop[i] else sol.knot_states[keep].copy()
        initial = _warm_start(plan, tof, vl, i, keep, last, min(i + nh, int(next_stop[i])), start_state is not None,
                              is_stop)
    return HorizonResult(PiecewisePolynomial.concatenate(kept.pieces), np.array(kept.durations), tuple(kept.active),
                         np.array(kept.exc), kept.dist, kept.knots, len(times), kept.qp_solves, kept.iterations,
                         bounds, tuple(times), fallbacks)


def _plan_parts_lockstep(plan: FlightPlan, vl: np.ndarray, cam: np.ndarray, next_stop: np.ndarray,
                         report: Callable[[int], None], *, restart_factor: float = 0.0, camera=None,
                         **problem_options) -> HorizonResult:
    """The whole plan, stop to stop, every part's problem (2) advanced in lockstep
    (:func:`optimise_times_of_flight_parts`: one QP (1) of the whole plan per round)."""
    N = plan.n_legs
    t0 = time.perf_counter()
    bounds = [0]
    while bounds[-1] < N:
        bounds.append(int(next_stop[bounds[-1]]))
    parts = list(zip(bounds[:-1], bounds[1:]))
    pr = problem_from_plan(plan, 0, N, force_final_stop=True, speed_limits=vl, **problem_options)
    solver = MinJerkSolver(pr, split_at_stops=False)
    done = [0]

    def part_done(p: int) -> None:
        done[0] += parts[p][1] - parts[p][0]
        report(done[0])

    tofs = optimise_times_of_flight_parts(pr, parts, vl, plan.limits, wind=plan.wind, min_durations=cam,
                                          camera_durations=cam, solver=solver,
                                          settings=SearchSettings(restart_factor=restart_factor),
                                          on_part_done=part_done, camera=camera)
    pieces, active = [], []
    knots = np.zeros((N + 1, 3, 3))
    knots[0, 0] = plan.positions[0]
    dist = np.full(N + 1, np.nan)
    exc = np.zeros(N)
    for (a, b), tof in zip(parts, tofs):
        sol = tof.solution
        pieces.append(sol.trajectory)
        active.extend(_relabel(n, a) for n in tof.active)
        knots[a + 1 : b + 1] = sol.knot_states[1:]
        dist[a + 1 : b + 1] = sol.autonext_distance_m[1:]
        exc[a:b] = sol.corridor_excursion_m
    traj = PiecewisePolynomial.concatenate(pieces)
    elapsed = time.perf_counter() - t0
    return HorizonResult(traj, np.asarray(traj.durations, dtype=float).copy(), tuple(active), exc, dist, knots,
                         len(parts), solver.total_solves, int(sum(t.iterations for t in tofs)), cam.copy(),
                         (elapsed,), 0)
