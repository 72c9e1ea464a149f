"""Times of flight: the upper level of the bilevel optimisation (2), Sec. III-B.

    min sum_i dt_i  s.t.  dt_i >= dt_i,min                       (camera rate, Sec. III-B)
                          ||v(t)|| <= v~_i          on segment i  (clamped reference speed)
                          ||a(t) + lambda (v(t) - v_wind)|| <= a_max   everywhere
                          ||j(t)|| <= j_max                            everywhere
                          -descent_max <= v_z(t) <= climb_max          everywhere
                          z(t) >= floor_i                   on segment i  (beyond the paper: the ground)

where the trajectory is the minimum-jerk solution of QP (1) for ``dt`` (:mod:`.min_jerk`). All
constraints are checked exactly in continuous time (maxima of polynomials from the roots of their
derivatives).

Strategy (docs/design.md). Pure minimum jerk with fixed positions scales exactly with a common time
factor k: v as 1/k, a as 1/k^2, j as 1/k^3 (the drag and wind terms, and a moving start state,
break this). Deterministic phases, each step one QP (1) solve and exact maxima:

1. a few damped Jacobi steps: every leg's duration times the factor its worst ratio (value /
   limit) asks for under that law, aiming just below 1;
2. a feasible point by a common factor (with a two-way search where growing stops helping:
   a leg that starts or ends moving wanders further the longer it lasts, so durations are also
   capped at a few times the leg's rest-to-rest time); a problem of more than
   ``LOCAL_MIN_LEGS`` legs first moves its violated legs alone (phase 2a,
   :func:`.times_of_flight_search.local_feasibility`), then grows the neighbours of the legs
   still violated (phase 2b, :func:`.times_of_flight_search.neighbours_grown`), since a common
   factor stretches every leg for the worst one;
3. feasible descent: legs that are not tight shrink by the law's factor, damped where a
   shrink violates a constraint (their own, or through the QP's coupling another leg's,
   recorded as "name@j"), until every leg is tight (a constraint within ``tol`` = 1 %) or
   cannot shrink by 1 % (on a long problem only the legs near a violation are damped, and the
   phase ends once two steps in a row each gain less than ``LONG_STOP_GAIN``; with
   ``focus``, a receding window's, only its first legs shrink);
4. optionally (small problems) a trust-region SLP on log-durations with a finite-difference
   Jacobian, accepting feasible steps only, which can trade one leg's growth for others'
   shrinking.

The speed at a knot is shared by the two legs that meet there, so the bound of the
neighbouring leg at a shared knot ("junction_speed") counts for both. Where QP (1) itself bounds
every interior knot's speed (``MinJerkProblem.knot_speed_max``, set by the planner: beyond the
paper), a leg whose speed peaks at a knot is not held there (shrinking it cannot raise the
knot's speed past the QP's bound), so phase 3 judges a leg tight by its interior speed maximum
and its other constraints; feasibility is always judged on every exact ratio. Problem (2) is
not convex: the result is a feasible, locally tight point, not a certified global optimum.

The search is written as a generator (:func:`_search`) that asks for the points it needs and
is sent their exact ratios, so that it does not care who evaluates them:
:func:`optimise_times_of_flight` evaluates one problem's points one by one;
:func:`.times_of_flight_parts.optimise_times_of_flight_parts` runs one search per stop-to-stop part of a whole plan
and evaluates the next point of every part in one QP (1) of the whole plan and one batched
computation of the maxima per round (the parts in lockstep; each part's result is the one it
gets alone). Beyond the paper's method, for speed only (bench/README.md, 1c, has the figures).
The phases are :mod:`.times_of_flight_search`'s, how the search runs a :class:`SearchSettings`.
Optionally (``restart_factor``, the planner's ``restarts``), a problem whose
result keeps a leg far longer than its first guess is searched a second time
(:func:`search_with_restarts`).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .flight_plan import Limits, PlanError
from .ground import GROUND_TOL_M
from .min_jerk import KnotKind, MinJerkProblem, MinJerkSolution, MinJerkSolver
from .polynomial_maxima import kinematic_maxima
from .slp_polish import slp_polish
from .times_of_flight_search import (CONSTRAINT_NAMES, NC, Bounds, Evaluations, Stopper, active_names, feasible_point,
                                     jacobi, shrink)

__all__ = ["TimesOfFlight", "SearchSettings", "optimise_times_of_flight", "constraint_ratios",
           "all_ratios", "CONSTRAINT_NAMES", "TimesOfFlightInfeasible"]

#: a leg whose trajectory leaves its corridor by more than this [m] (QP (1) refused the
#: checkpoint that would keep it in: no trajectory of these durations can, e.g. from a
#: receding window's moving start) violates the corridor constraint of (2)
CORRIDOR_TOL_M = 1e-3
#: the planner's second start (``restarts=True``): a problem whose result has a leg longer than
#: this many times its first guess is searched again, those legs back at their guess
RESTART_FACTOR = 2.0
FLOOR_S = 1e-2  # the absolute lower bound on any time of flight [s]


class TimesOfFlightInfeasible(PlanError):
    """No times of flight meet a limit: ``leg`` (0-based, of the problem; the callers add their
    offsets), ``constraint`` (a CONSTRAINT_NAMES entry) and ``ratio`` (its value over its bound
    at the least violation found)."""

    def __init__(self, leg: int, constraint: str, ratio: float) -> None:
        self.constraint, self.ratio = constraint, float(ratio)
        if constraint == "ground":  # its ratio is 1 + the depth [m]
            what = f"the trajectory stays {ratio - 1.0:.3g} m below the leg's floor"
            fix = "raise the waypoints near the ground or lower the reference speeds"
        else:
            what = f"the {constraint} stays at {ratio:.4g} times its bound"
            fix = "loosen that limit, lower the reference speeds or widen the corridor and autonext radii"
        super().__init__(f"no feasible times of flight: {what} however the legs are timed; {fix}", leg=leg)



@dataclass(frozen=True)
class TimesOfFlight:
    """Result of (2).

    durations: (S,) times of flight [s].  active: per leg, the constraints active within the
    tolerance in time of flight (shrinking the leg by ``tol`` would reach them by the scaling law:
    ratio >= 1 - tol for speeds, (1 - tol)^2 for the acceleration, (1 - tol)^3 for the jerk):
    "speed", "junction_speed", "acc", "jerk", "climb", "descent", "camera_rate" or "min_time"
    for the lower bound (a "corridor" or "ground" is never tight: only named as what blocked a leg).
    solution: the QP (1) solution for ``durations``.  iterations: outer iterations
    (one QP (1) solve each).  ratios: (S, 9) value / limit per leg for CONSTRAINT_NAMES.
    converged: every leg active within the tolerance (else the result is feasible, not tight).
    interrupted: the search was stopped (its ``stop`` said so) at this feasible point, the best
    so far (online planning, Sec. III-C).
    """

    durations: np.ndarray
    active: tuple[tuple[str, ...], ...]
    solution: MinJerkSolution
    iterations: int
    ratios: np.ndarray
    converged: bool
    interrupted: bool = False

    @property
    def total_s(self) -> float:
        return float(np.sum(self.durations))


def constraint_ratios(solution: MinJerkSolution, speed_limits: np.ndarray, limits: Limits,
                      wind: np.ndarray | None = None, *, cache: dict | None = None, interior: bool = False):
    """(S, 6) exact ratios value / limit per segment: speed, junction speed, drag-aware acc, jerk,
    climb (max v_z / climb_max) and descent (-min v_z / descent_max).

    cache: a dict kept by the caller across calls with the same limits and wind; the maxima of
    segments whose polynomial and duration are unchanged since the last call are reused.
    interior: also return (S,) the largest interior local maximum of each segment's speed over
    its limit (0 where the speed has none: its maximum is at a knot).
    """
    traj = solution.trajectory
    c_all = traj.coefficients
    T_all = traj.durations
    S = T_all.size
    vlim = np.asarray(speed_limits, dtype=float)
    prev = None if cache is None else cache.get("m")
    if prev is not None and prev.shape == (6, S) and cache["c"].shape == c_all.shape:
        changed = ~((c_all == cache["c"]).all(axis=(1, 2)) & (T_all == cache["T"]))
        m = prev.copy()
        if changed.all():
            m = kinematic_maxima(c_all, T_all, limits.drag, wind)
        elif changed.any():
            m[:, changed] = kinematic_maxima(c_all[changed], T_all[changed], limits.drag, wind)
    else:
        # the exact maxima (speed, its interior critical values, drag-aware acceleration, jerk,
        # signed vertical speed): every family's roots at once (kinematic_maxima)
        m = kinematic_maxima(c_all, T_all, limits.drag, wind)
    if cache is not None:
        cache.update(c=c_all.copy(), T=T_all.copy(), m=m.copy())
    kv = solution.knot_states[:, 1]
    ks = np.sqrt((kv * kv).sum(axis=1))  # knot speeds (np.linalg.norm's sum)
    r = np.empty((S, 6))
    r[:, 0] = m[0] / vlim
    r[:, 1] = 0.0
    if S > 1:
        r[1:, 1] = ks[1:-1] / vlim[:-1]  # start of s vs. leg s-1
        r[:-1, 1] = np.maximum(r[:-1, 1], ks[1:-1] / vlim[1:])  # end of s vs. leg s+1
    r[:, 2:] = (m[1:5] / np.array([limits.acc_max, limits.jerk_max, limits.climb_max, limits.descent_max])[:, None]).T
    return (r, m[5] / vlim) if interior else r


def all_ratios(ratios: np.ndarray, camera, solution: MinJerkSolution, corridor_radii: np.ndarray) -> np.ndarray:
    """(S, 9): the (S, 6) ratios of :func:`constraint_ratios`, the camera-rate ratio of
    ``camera(solution)`` (0 without one), the corridor's: ``1 + excursion / radius`` where
    the trajectory leaves its corridor by more than :data:`CORRIDOR_TOL_M` (QP (1) could not
    keep it in for these durations), else 0 (inside: the corridor never decides tightness), and
    the ground's: ``1 + depth [m]`` where it dips more than :data:`.ground.GROUND_TOL_M` below
    its leg's floor (``solution.ground_depth_m``: QP (1)'s ground cuts could not hold), else 0."""
    S = ratios.shape[0]
    r = np.zeros((S, NC))
    r[:, :6] = ratios
    if camera is not None:
        r[:, 6] = np.asarray(camera(solution), dtype=float).reshape(-1)
    exc = np.asarray(solution.corridor_excursion_m, dtype=float).reshape(-1)
    out = (exc > CORRIDOR_TOL_M).nonzero()[0]
    if out.size:  # the radius is finite where an excursion exists
        r[out, 7] = 1.0 + exc[out] / np.asarray(corridor_radii, dtype=float).reshape(-1)[out]
    if solution.ground_depth_m is not None:
        low = (solution.ground_depth_m > GROUND_TOL_M).nonzero()[0]
        r[low, 8] = 1.0 + solution.ground_depth_m[low]
    return r


def first_guess(lengths: np.ndarray, speed_limits: np.ndarray, limits: Limits) -> np.ndarray:
    """(S,) first guess of the times of flight [s]: the longest of a leg's length over its speed,
    and of the times a rest-to-rest move of that length needs under the acceleration and jerk
    bounds alone (sqrt(2 L / a_max), cbrt(6 L / j_max))."""
    L = np.asarray(lengths, dtype=float)
    return np.maximum.reduce([L / np.asarray(speed_limits, dtype=float), np.sqrt(2.0 * L / limits.acc_max),
                              np.cbrt(6.0 * L / limits.jerk_max)])


def _problem_guess(problem: MinJerkProblem, vlim: np.ndarray, limits: Limits) -> np.ndarray:
    """:func:`first_guess` for the legs of ``problem`` (their lengths along the corridor axes)."""
    return first_guess(np.linalg.norm(problem.corridor_axes[:, 1] - problem.corridor_axes[:, 0], axis=1), vlim, limits)


def _lower_bounds(min_durations: np.ndarray | None, S: int, floor_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(the given lower bounds (S,), validated; the bounds the search keeps, at least ``floor_s``)."""
    lo = np.zeros(S) if min_durations is None else np.asarray(min_durations, dtype=float).reshape(S)
    if np.any(~np.isfinite(lo)) or np.any(lo < 0):
        raise PlanError(f"min_durations must be finite and >= 0, got {lo}")
    return lo, np.maximum(lo, floor_s)


@dataclass(frozen=True)
class SearchSettings:
    """How the search of (2) runs (the same for every problem it is given).

    tol: a leg within this fraction of a bound (in time of flight) is tight.  target: the
    ratio the scaling-law steps aim at (just below 1).  max_iter: phase 3's steps at most.
    floor_s: the absolute lower bound on any time of flight [s].  jacobi_steps: phase 1's steps.
    hi_factor: every duration stays below this many times its first guess (a leg held by the
    camera rate alone: up to ``CAMERA_HI_FACTOR``).  slp_max_legs: problems of at most this many
    legs get the SLP polish (phase 4; S + 1 QP solves per iteration), which trades a little
    growth of one leg for more shrinking elsewhere.  restart_factor: a result with a leg longer
    than this many times its first guess gets a second search, from the result with those legs
    back at their guess, and the shorter is kept (0: none; :data:`RESTART_FACTOR` is what the
    planner's ``restarts=True`` uses).  focus: phase 3 shrinks only the first ``focus`` legs
    (None: all). A receding window keeps its first piece only, and its later legs are searched
    again by the windows that keep them (from this window's durations, the warm start):
    shrinking them here as well repeats work, which dominated the cost of a window (about 11 of
    17 evaluations, bench/README.md).
    """

    tol: float = 0.01
    target: float = 0.996
    max_iter: int = 60
    floor_s: float = FLOOR_S
    jacobi_steps: int = 3
    hi_factor: float = 6.0
    slp_max_legs: int = 0
    restart_factor: float = 0.0
    focus: int | None = None

    def __post_init__(self) -> None:
        checks = (("tol", 0.0 < self.tol < 1.0, "in (0, 1)"), ("target", 0.0 < self.target <= 1.0, "in (0, 1]"),
                  ("max_iter", self.max_iter >= 0, ">= 0"), ("floor_s", self.floor_s > 0.0, "> 0"),
                  ("jacobi_steps", self.jacobi_steps >= 0, ">= 0"), ("hi_factor", self.hi_factor >= 1.0, ">= 1"),
                  ("slp_max_legs", self.slp_max_legs >= 0, ">= 0"), ("restart_factor", self.restart_factor >= 0.0, ">= 0"),
                  ("focus", self.focus is None or self.focus >= 0, "None or >= 0"))
        for name, ok, expected in checks:
            if not ok:
                raise PlanError(f"SearchSettings.{name} must be {expected}, got {getattr(self, name)!r}")


#: the search's defaults
DEFAULT_SETTINGS = SearchSettings()


def optimise_times_of_flight(
    problem: MinJerkProblem,
    speed_limits: np.ndarray,
    limits: Limits,
    *,
    wind: np.ndarray | None = None,
    min_durations: np.ndarray | None = None,
    camera_durations: np.ndarray | None = None,
    initial: np.ndarray | None = None,
    solver: MinJerkSolver | None = None,
    camera: Callable[[MinJerkSolution], np.ndarray] | None = None,
    stop: Callable[[], bool] | None = None,
    settings: SearchSettings = DEFAULT_SETTINGS,
) -> TimesOfFlight:
    """Solve (2) for ``problem``; deterministic (unless ``stop`` depends on the clock).

    speed_limits: (S,) clamped v~_i [m/s].  min_durations: (S,) lower bounds dt_i,min [s] (the
    camera-rate bound, possibly raised by the online margin); ``settings.floor_s`` is an
    absolute floor.  camera_durations: (S,) the camera part of min_durations, only used to name
    an active lower bound "camera_rate" (else "min_time"); defaults to min_durations.
    initial: (S,) first guess [s]; default from the leg lengths and the limits.
    solver: a MinJerkSolver for ``problem`` to reuse (its checkpoints and warm starts).
    camera: the camera-rate constraint of (2) in every mode: a function of a QP (1) solution
    returning (S,) the largest camera rate of each leg over its bound, exact in continuous
    time on the reference the camera will follow (``planning.camera.rate``); None: no such
    constraint beyond ``min_durations``.
    stop: asked before each further step once a feasible point is found; True interrupts the
    search, which returns its best feasible point so far (``interrupted``; the online planner's
    compute budget, Sec. III-C). The first feasible point is always reached (phases 1-2).
    settings: how the search runs (:class:`SearchSettings`).
    """
    solver = solver or MinJerkSolver(problem)
    vlim = np.asarray(speed_limits, dtype=float).reshape(-1)
    w = None if wind is None else np.asarray(wind, dtype=float).reshape(3)
    # the maxima of legs unchanged since the last evaluation are kept: only a problem with an
    # interior stop has such legs (a block of unchanged durations); elsewhere the QP couples them all
    cache = {} if any(k is KnotKind.STOP for k in problem.kinds[1:-1]) else None
    search = search_with_restarts(problem, vlim, limits, wind=wind, min_durations=min_durations,
                                  camera_durations=camera_durations, initial=initial, stop=stop, settings=settings)
    try:
        request = next(search)
        while True:
            out = []
            for d in request:
                so = solver.solve(d)
                rr, inner = constraint_ratios(so, vlim, limits, w, cache=cache, interior=True)
                out.append((so, all_ratios(rr, camera, so, problem.corridor_radii), inner))
            request = search.send(out)
    except StopIteration as stop:
        return stop.value


def search_with_restarts(problem: MinJerkProblem, speed_limits: np.ndarray, limits: Limits, *,
                         settings: SearchSettings = DEFAULT_SETTINGS, initial: np.ndarray | None = None, **data):
    """:func:`_search`, and where its result has a leg longer than ``settings.restart_factor``
    times its first guess (not held by its lower bound), a second search from the first result
    with those legs back at their first guess; the shorter result is kept (a generator, as
    :func:`_search`; ``data``: its ``wind``, ``min_durations``, ``camera_durations`` and ``stop``).
    Over the 27 such parts of five random plans (N = 50, 200): 2295.8 s of flight from the first
    searches, 2048.6 s kept, with 552 more evaluations (639 for the first searches); a second
    start from twice every guess kept 2078.6 s for 630.

    (2) is not convex, and a slow leg between fast ones is where it shows: QP (1) carries the
    fast legs' knot accelerations into it, its interior speed bulges, and not monotonically in
    its duration (measured on one 10-leg part: 1.11 of its bound at 30.6 s, 0.99 at 45 s,
    1.03 at 60 s), so the search can stop at a long local point.
    """
    first = yield from _search(problem, speed_limits, limits, initial=initial, settings=settings, **data)
    restart_factor = settings.restart_factor
    if not restart_factor > 0 or first.interrupted:
        return first
    vlim = np.asarray(speed_limits, dtype=float).reshape(-1)
    guess = _problem_guess(problem, vlim, limits)
    _, lo = _lower_bounds(data.get("min_durations"), vlim.size, settings.floor_s)
    d = first.durations
    long_ = (d > restart_factor * guess) & (d > lo * (1 + 1e-6))
    if not np.any(long_):
        return first
    try:
        second = yield from _search(problem, speed_limits, limits, initial=np.maximum(np.where(long_, guess, d), lo),
                                    settings=settings, **data)
    except PlanError:
        return first
    best = second if second.total_s < first.total_s - 1e-9 else first
    return TimesOfFlight(best.durations, best.active, best.solution, first.iterations + second.iterations,
                         best.ratios, best.converged)


def _start_use(problem: MinJerkProblem, vlim: np.ndarray, limits: Limits, w: np.ndarray) -> np.ndarray:
    """(NC,): what a constrained start state (receding horizon), fixed whatever the durations,
    already uses of the speed, acceleration, climb and descent bounds (at least 1 each): leg 0
    is held to at least that."""
    start_use = np.ones(NC)
    if problem.start_state is not None:
        v0, a0 = problem.start_state[1], problem.start_state[2]
        start_use[0] = max(1.0, float(np.linalg.norm(v0)) / vlim[0]) * (1 + 1e-9)
        start_use[2] = max(1.0, float(np.linalg.norm(a0 + limits.drag * (v0 - w))) / limits.acc_max) * (1 + 1e-9)
        start_use[4] = max(1.0, float(v0[2]) / limits.climb_max) * (1 + 1e-9)
        start_use[5] = max(1.0, -float(v0[2]) / limits.descent_max) * (1 + 1e-9)
    return start_use


def _knot_speeds_capped(problem: MinJerkProblem) -> bool:
    """QP (1) bounds the speed of every interior knot (``knot_speed_max``): a leg whose speed peaks
    at a knot is then not held by it (shrinking the leg cannot raise that knot's speed past the
    bound, which the QP keeps), and whether a leg is tight (phases 1 and 3) is judged by its
    interior speed maximum and the other constraints; feasibility always by every ratio."""
    K = problem.n_knots
    free_v = [k for k in range(1, K - 1) if problem.kinds[k] in (KnotKind.LOCK, KnotKind.AUTONEXT)]
    return bool(free_v) and bool(np.all(np.isfinite(problem.knot_speed_max[free_v])))


def _search(problem: MinJerkProblem, speed_limits: np.ndarray, limits: Limits, *, wind: np.ndarray | None = None,
            min_durations: np.ndarray | None = None, camera_durations: np.ndarray | None = None,
            initial: np.ndarray | None = None, stop: Callable[[], bool] | None = None,
            settings: SearchSettings = DEFAULT_SETTINGS):
    """The search of (2) as a generator: it yields lists of durations to evaluate and is sent,
    for each, ``(solution, ratios (S, 9), interior speed ratios (S,))`` of
    :func:`constraint_ratios`; it returns the :class:`TimesOfFlight` (whose ``solution`` is what
    was sent for its durations). Deterministic: the same answers give the same search.
    ``stop()`` is asked at each step once the current point is feasible: True ends the search
    there (``TimesOfFlight.interrupted``; every accepted point of phases 3-4 is feasible). The
    phases are :mod:`.times_of_flight_search`'s."""
    st = settings
    S = problem.n_segments
    vlim = np.asarray(speed_limits, dtype=float).reshape(-1)
    if vlim.size != S or np.any(~(vlim > 0)):
        raise PlanError(f"need {S} speed limits > 0, got {vlim}")
    w = np.zeros(3) if wind is None else np.asarray(wind, dtype=float).reshape(3)
    if limits.drag * np.linalg.norm(w) >= limits.acc_max:
        raise PlanError(f"wind {np.linalg.norm(w):.2f} m/s needs drag * wind < acc_max: no feasible times of flight")
    given, lo = _lower_bounds(min_durations, S, st.floor_s)
    cam = given if camera_durations is None else np.asarray(camera_durations, dtype=float).reshape(S)
    guess = _problem_guess(problem, vlim, limits)
    # an upper bound on every duration: a minimum-jerk leg that starts or ends moving wanders
    # further the longer it lasts (its speed can grow with its duration), so no search may
    # run off to long durations; a few times the leg's rest-to-rest time is never binding
    bounds = Bounds(lo, np.maximum(lo, st.hi_factor * guess))
    dt = bounds.clip(guess if initial is None else np.asarray(initial, dtype=float).reshape(S).copy())
    ev = Evaluations(_start_use(problem, vlim, limits, w), _knot_speeds_capped(problem))
    stopped = Stopper(stop)
    point = yield from jacobi(ev, dt, bounds, stopped, st.jacobi_steps, st.target, st.tol)  # phase 1
    dt, sol, r, rmax = point = yield from feasible_point(ev, point, bounds, guess, st.target)  # phase 2
    if not np.all(rmax <= 1.0):
        worst = int(np.argmax(rmax))
        # ``leg`` is the problem's own index: plan_window and the lockstep parts add their first
        # leg, and the glue names it as the user counts it (``leg 4 (W3 -> W4)``)
        raise TimesOfFlightInfeasible(worst, CONSTRAINT_NAMES[int(np.argmax(r[worst]))], float(rmax[worst]))
    (dt, sol, r, rmax), blocked_by, converged = yield from shrink(
        ev, point, bounds, stopped, max_iter=st.max_iter, focus=st.focus, target=st.target, tol=st.tol)  # phase 3
    # phase 4 (small problems): sequential linear programming on log-durations with a
    # finite-difference Jacobian of every ratio, a trust region, and only feasible steps
    # accepted. It trades one constraint's growth for other legs' shrinking, which the
    # shrink-only phase 3 cannot do.
    if S <= st.slp_max_legs and not stopped(rmax):
        dt, sol, r, J = yield from slp_polish(dt, sol, r, ev.evaluate, ev.evaluate_many, lo, bounds.hi, st.target,
                                              st.tol)
        rmax = np.max(r, axis=1)
        blocked_by = [set() for _ in range(S)]
        if J is not None:
            # shrinking leg s raises the active constraints c with dr_c / dlog dt_s < 0
            act = np.flatnonzero(r.reshape(-1) >= 1.0 - st.tol)
            for s_ in range(S):
                for c in act:
                    if J[c, s_] < -1e-6:
                        blocked_by[s_].add(f"{CONSTRAINT_NAMES[c % NC]}@{c // NC}")
        converged = bool(np.all((rmax >= 1.0 - st.tol) | (dt <= lo * (1 + 1e-9))))
    active, held = active_names(dt, r, lo, cam, blocked_by, st.tol)
    converged = held or converged
    dt = dt.copy()
    dt.setflags(write=False)
    return TimesOfFlight(dt, tuple(active), sol, ev.it, r, converged and not stopped.interrupted, stopped.interrupted)
