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
   :func:`_local_feasibility`), then grows the neighbours of the legs still violated (phase
   2b, :func:`_neighbours_grown`), since a common factor stretches every leg for the worst one;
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

__all__ = ["TimesOfFlight", "optimise_times_of_flight", "constraint_ratios",
           "all_ratios", "CONSTRAINT_NAMES", "TimesOfFlightInfeasible"]

CONSTRAINT_NAMES = ("speed", "junction_speed", "acc", "jerk", "climb", "descent", "camera_rate", "corridor", "ground")
# value ~ duration^-e under a common time scaling (the corridor and the ground have no such law: never tight)
LAW_EXPONENTS = np.array([1.0, 1.0, 2.0, 3.0, 1.0, 1.0, 1.0, 1.0, 1.0])
NC = len(CONSTRAINT_NAMES)
#: a leg whose trajectory leaves its corridor by more than this [m] (QP (1) refused the
#: checkpoint that would keep it in: no trajectory of these durations can, e.g. from a
#: receding window's moving start) violates the corridor constraint of (2)
CORRIDOR_TOL_M = 1e-3
#: the planner's second start (``restarts=True``): a problem whose result has a leg longer than
#: this many times its first guess is searched again, those legs back at their guess
RESTART_FACTOR = 2.0
FLOOR_S = 1e-2  # the absolute lower bound on any time of flight [s]
#: a leg held by the camera rate alone may last up to this many times its first guess (others:
#: ``hi_factor``, 6)
CAMERA_HI_FACTOR = 60.0
#: problems of more legs than this look for a feasible point leg by leg first (phase 2a)
LOCAL_MIN_LEGS = 12
LOCAL_ROUNDS = 10
#: phase 2b (:func:`_neighbours_grown`): the first reach [legs each side] of a violated leg's
#: neighbourhood (one more leg each time the worst violation does not fall), and the rounds, or
#: the rounds without a fall, after which the common factor takes over from where 2b began
LOCAL_REACH = 1
LOCAL_GROWTH_ROUNDS = 15
LOCAL_STALLS = 3
#: phase 3 of a long problem ends after two accepted steps in a row that each shorten the flight
#: by less than this fraction (lock200 whole: 82 -> 66 evaluations of (2) for 1364.9 -> 1365.6 s;
#: windows and other problems of at most LOCAL_MIN_LEGS legs go on until every leg is tight)
LONG_STOP_GAIN = 1e-3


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


def _unchanged(new: np.ndarray, dt: np.ndarray) -> bool:
    """``np.allclose(new, dt, rtol=1e-9)`` for finite durations (the same test, without its wrappers)."""
    return bool((np.abs(new - dt) <= 1e-8 + 1e-9 * np.abs(dt)).all())


def _leg_factor(r: np.ndarray, target: float) -> np.ndarray:
    """Per-leg duration factor from the time-scaling law (v, v_z ~ 1/k, a ~ 1/k^2, j ~ 1/k^3); the
    corridor and the ground (columns 7, 8) have no such law (a leg from a moving start wanders
    further the longer it lasts) and ask for no factor: their violations are left to the searches
    over durations."""
    f = r[:, :7] / target
    np.sqrt(f[:, 2], out=f[:, 2])
    np.cbrt(f[:, 3], out=f[:, 3])
    return f.max(axis=1)


def _local_feasibility(dt, sol, r, rmax, evaluate, clip, target):
    """Phase 2a of the search (a generator, as :func:`_search`): each violated leg moves by the
    factor its worst ratio asks for under the scaling law, its neighbours growing with it (a
    short leg whose own growth only widens its loop needs slower neighbours); a leg whose ratio
    rose as it grew shrinks instead (a slow leg between fast ones: its interior speed bulges more
    the longer it lasts). At most ``LOCAL_ROUNDS`` evaluations; returns the last point."""
    direction = np.ones(dt.size)
    for _ in range(LOCAL_ROUNDS):
        viol = rmax > 1.0
        if not np.any(viol):
            break
        fv = np.where(viol, np.clip(_leg_factor(r, target), 1.0 + 1e-3, 2.0) ** direction, 1.0)
        g = np.where(viol & (direction > 0), fv, 1.0)
        f = fv.copy()
        f[1:] = np.where(viol[1:], f[1:], np.maximum(f[1:], g[:-1]))
        f[:-1] = np.where(viol[:-1], f[:-1], np.maximum(f[:-1], g[1:]))
        new = clip(dt * f)
        if np.allclose(new, dt, rtol=1e-9):
            break
        nsol, nr, nrmax = yield from evaluate(new)
        direction = np.where(viol & (nrmax > rmax), -direction, direction)
        dt, sol, r, rmax = new, nsol, nr, nrmax
    return dt, sol, r, rmax


def _neighbours_grown(dt, r, rmax, reach, clip, target):
    """Phase 2b of the search of a long problem: the durations with the legs within
    ``reach`` of a violated leg, not the violated legs themselves, slower by the square of the
    largest factor the violated legs ask for under the scaling law (1.02-1.5).

    What phase 2a leaves violated on a long plan is a slow leg between fast ones whose speed
    bulges under the knot velocities its neighbours bring (random all-lock plans, 100-200 legs:
    a leg of 19 s at 1.05 of its speed bound whose own duration, from half to twice, cannot bring
    it below 1.05): its neighbours must slow down, not the leg, nor every leg of the plan. The
    common factor that did it before stretched 200 legs from 1381 to 2856 s of flight for two
    such legs, and phase 3 gave back only part of it (bench/README.md, 4d). None where no
    neighbour can grow (all at their upper bound): the common factor takes over."""
    viol = rmax > 1.0
    near = viol.copy()
    for _ in range(reach):
        near[1:] |= near[:-1].copy()
        near[:-1] |= near[1:].copy()
    k = float(np.clip(np.max(_leg_factor(r, target)[viol]) ** 2, 1.02, 1.5))
    new = clip(np.where(near & ~viol, dt * k, dt))
    return None if np.allclose(new, dt, rtol=1e-9) else new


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
    tol: float = 0.01,
    target: float = 0.996,
    max_iter: int = 60,
    floor_s: float = FLOOR_S,
    jacobi_steps: int = 3,
    hi_factor: float = 6.0,
    slp_max_legs: int = 0,
    restart_factor: float = 0.0,
    camera: Callable[[MinJerkSolution], np.ndarray] | None = None,
    stop: Callable[[], bool] | None = None,
    focus: int | None = None,
) -> TimesOfFlight:
    """Solve (2) for ``problem``; deterministic (unless ``stop`` depends on the clock).

    speed_limits: (S,) clamped v~_i [m/s].  min_durations: (S,) lower bounds dt_i,min [s] (the
    camera-rate bound, possibly raised by the online margin); ``floor_s`` is an absolute floor.
    camera_durations: (S,) the camera part of min_durations, only used to name an active lower
    bound "camera_rate" (else "min_time"); defaults to min_durations.
    initial: (S,) first guess [s]; default from the leg lengths and the limits.
    solver: a MinJerkSolver for ``problem`` to reuse (its checkpoints and OSQP warm start).
    slp_max_legs: problems of at most this many legs get a final SLP polish (phase 4; S + 1 QP
    solves per iteration), which trades a little growth of one leg for more shrinking elsewhere.
    restart_factor: a result with a leg longer than this many times its first guess gets a
    second search, from the result with those legs back at their guess, and the shorter is
    kept (0: none; :data:`RESTART_FACTOR` is what the planner's ``restarts=True`` uses).
    camera: the camera-rate constraint of (2) in every mode: a function of a QP (1) solution
    returning (S,) the largest camera rate of each leg over its bound, exact in continuous
    time on the reference the camera will follow (``planning.camera_rate``); None: no such
    constraint beyond ``min_durations``.
    stop: asked before each further step once a feasible point is found; True interrupts the
    search, which returns its best feasible point so far (``interrupted``; the online planner's
    compute budget, Sec. III-C). The first feasible point is always reached (phases 1-2).
    focus: phase 3 shrinks only the first ``focus`` legs (None: all). A receding window keeps
    its first piece only, and its later legs are searched again by the windows that keep them
    (from this window's durations, the warm start): shrinking them here as well repeats work,
    which dominated the cost of a window (about 11 of 17 evaluations, bench/README.md).
    """
    solver = solver or MinJerkSolver(problem)
    vlim = np.asarray(speed_limits, dtype=float).reshape(-1)
    w = None if wind is None else np.asarray(wind, dtype=float).reshape(3)
    # the maxima of legs unchanged since the last evaluation are kept: only a problem with an
    # interior stop has such legs (a block of unchanged durations); elsewhere the QP couples them all
    cache = {} if any(k is KnotKind.STOP for k in problem.kinds[1:-1]) else None
    search = search_with_restarts(problem, vlim, limits, wind=wind, min_durations=min_durations,
                              camera_durations=camera_durations, initial=initial, tol=tol, target=target,
                              max_iter=max_iter, floor_s=floor_s, jacobi_steps=jacobi_steps,
                              hi_factor=hi_factor, slp_max_legs=slp_max_legs, restart_factor=restart_factor,
                              stop=stop, focus=focus)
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
                     restart_factor: float = 0.0, **options):
    """:func:`_search`, and where its result has a leg longer than ``restart_factor`` times its
    first guess (not held by its lower bound), a second search from the first result with those
    legs back at their first guess; the shorter result is kept (a generator, as :func:`_search`).
    Over the 27 such parts of five random plans (N = 50, 200): 2295.8 s of flight from the first
    searches, 2048.6 s kept, with 552 more evaluations (639 for the first searches); a second
    start from twice every guess kept 2078.6 s for 630.

    (2) is not convex, and a slow leg between fast ones is where it shows: QP (1) carries the
    fast legs' knot accelerations into it, its interior speed bulges, and not monotonically in
    its duration (measured on one 10-leg part: 1.11 of its bound at 30.6 s, 0.99 at 45 s,
    1.03 at 60 s), so the search can stop at a long local point.
    """
    first = yield from _search(problem, speed_limits, limits, **options)
    if not restart_factor > 0 or first.interrupted:
        return first
    vlim = np.asarray(speed_limits, dtype=float).reshape(-1)
    guess = _problem_guess(problem, vlim, limits)
    _, lo = _lower_bounds(options.get("min_durations"), vlim.size, options.get("floor_s", FLOOR_S))
    d = first.durations
    long_ = (d > restart_factor * guess) & (d > lo * (1 + 1e-6))
    if not np.any(long_):
        return first
    opts = {k: v for k, v in options.items() if k != "initial"}
    try:
        second = yield from _search(problem, speed_limits, limits, initial=np.maximum(np.where(long_, guess, d), lo),
                                    **opts)
    except PlanError:
        return first
    best = second if second.total_s < first.total_s - 1e-9 else first
    return TimesOfFlight(best.durations, best.active, best.solution, first.iterations + second.iterations,
                         best.ratios, best.converged)


def _search(
    problem: MinJerkProblem,
    speed_limits: np.ndarray,
    limits: Limits,
    *,
    wind: np.ndarray | None = None,
    min_durations: np.ndarray | None = None,
    camera_durations: np.ndarray | None = None,
    initial: np.ndarray | None = None,
    tol: float = 0.01,
    target: float = 0.996,
    max_iter: int = 60,
    floor_s: float = FLOOR_S,
    jacobi_steps: int = 3,
    hi_factor: float = 6.0,
    slp_max_legs: int = 0,
    stop: Callable[[], bool] | None = None,
    focus: int | None = None,
):
    """The search of (2) as a generator: it yields lists of durations to evaluate and is sent,
    for each, ``(solution, ratios (S, 9), interior speed ratios (S,))`` of
    :func:`constraint_ratios`; it returns the :class:`TimesOfFlight` (whose ``solution`` is what
    was sent for its durations). Deterministic: the same answers give the same search.
    ``stop()`` is asked at each step once the current point is feasible: True ends the search
    there (``TimesOfFlight.interrupted``; every accepted point of phases 3-4 is feasible)."""
    S = problem.n_segments
    vlim = np.asarray(speed_limits, dtype=float).reshape(-1)
    if vlim.size != S or np.any(~(vlim > 0)):
        raise PlanError(f"need {S} speed limits > 0, got {vlim}")
    w = np.zeros(3) if wind is None else np.asarray(wind, dtype=float).reshape(3)
    if limits.drag * np.linalg.norm(w) >= limits.acc_max:
        raise PlanError(f"wind {np.linalg.norm(w):.2f} m/s needs drag * wind < acc_max: no feasible times of flight")
    given, lo = _lower_bounds(min_durations, S, floor_s)
    cam = given if camera_durations is None else np.asarray(camera_durations, dtype=float).reshape(S)
    guess = _problem_guess(problem, vlim, limits)
    # an upper bound on every duration: a minimum-jerk leg that starts or ends moving wanders
    # further the longer it lasts (its speed can grow with its duration), so no search may
    # run off to long durations; a few times the leg's rest-to-rest time is never binding
    hi = np.maximum(lo, hi_factor * guess)

    def clip(d):
        return np.minimum(np.maximum(d, lo), hi)

    dt = clip(guess if initial is None else np.asarray(initial, dtype=float).reshape(S).copy())
    it = 0

    # a constrained start state (receding horizon) is fixed: what it already uses of the speed
    # and acceleration bounds cannot be changed by any duration, so leg 0 is held to at least that
    start_use = np.ones(NC)
    if problem.start_state is not None:
        v0, a0 = problem.start_state[1], problem.start_state[2]
        start_use[0] = max(1.0, float(np.linalg.norm(v0)) / vlim[0]) * (1 + 1e-9)
        start_use[2] = max(1.0, float(np.linalg.norm(a0 + limits.drag * (v0 - w))) / limits.acc_max) * (1 + 1e-9)
        start_use[4] = max(1.0, float(v0[2]) / limits.climb_max) * (1 + 1e-9)
        start_use[5] = max(1.0, -float(v0[2]) / limits.descent_max) * (1 + 1e-9)

    # where QP (1) bounds the speed of every interior knot (knot_speed_max), a leg whose speed
    # peaks at a knot is not held by it: shrinking the leg cannot raise that knot's speed past
    # the bound, which the QP keeps. Whether a leg is tight (phases 1 and 3) is then judged by
    # its interior speed maximum and the other constraints (phase 3); feasibility always by every ratio.
    K = problem.n_knots
    free_v = [k for k in range(1, K - 1) if problem.kinds[k] in (KnotKind.LOCK, KnotKind.AUTONEXT)]
    capped = bool(free_v) and bool(np.all(np.isfinite(problem.knot_speed_max[free_v])))
    seen: dict = {}  # durations already evaluated (the searches revisit points): no second solve
    tight_of: dict = {}  # durations -> the ratios that decide tightness

    def evaluate_many(ds):
        """(solution, ratios, worst ratio per leg) for each of ``ds``; new points are yielded."""
        nonlocal it
        keys = [np.asarray(d, dtype=float).tobytes() for d in ds]
        ask, asked = [], set()
        for d, key in zip(ds, keys):
            if key not in seen and key not in asked:
                ask.append(np.asarray(d, dtype=float).copy())
                asked.add(key)
        if ask:
            answers = yield ask
            for d, (so, rr, inner) in zip(ask, answers):
                it += 1
                rr = np.array(rr, dtype=float)
                rr[0] /= start_use
                rt = rr.copy()
                if capped:
                    rt[:, 0] = inner
                    rt[0, 0] /= start_use[0]
                    rt[:, 1] = 0.0
                key = d.tobytes()
                seen[key] = (so, rr)
                tight_of[key] = rt
        out = []
        for key in keys:
            so, rr = seen[key]
            out.append((so, rr.copy(), rr.max(axis=1)))
        return out

    def evaluate(d):
        return (yield from evaluate_many([d]))[0]

    def tightness(d):
        return tight_of[np.asarray(d, dtype=float).tobytes()]

    # phase 1 (Jacobi): every leg follows the scaling law of its own worst ratio, a few damped
    # steps from the first guess; the QP couples the legs, so this only brings them near.
    interrupted = False

    def stopped(rmax_now) -> bool:
        nonlocal interrupted
        if not interrupted and stop is not None and bool(np.all(rmax_now <= 1.0)) and stop():
            interrupted = True
        return interrupted

    sol, r, rmax = yield from evaluate(dt)
    for _ in range(jacobi_steps):
        if stopped(rmax):
            break
        f = np.minimum(np.maximum(_leg_factor(r, target), 0.7), 1.5)  # np.clip's numbers
        if (np.abs(f - 1.0) < tol / 2).all():
            break
        dt = clip(dt * f)
        sol, r, rmax = yield from evaluate(dt)
    # phase 2: a feasible point, by a common factor (exact for min jerk from rest without drag).
    # A long problem first moves its violated legs alone (phase 2a): a common factor stretches
    # every leg for the worst one (200 legs: 2.4 times, which phase 3 only partly undid)
    if S > LOCAL_MIN_LEGS:
        dt, sol, r, rmax = yield from _local_feasibility(dt, sol, r, rmax, evaluate, clip, target)
    searches = 0
    # a long problem still infeasible after phase 2a: its violated legs' neighbours grow first
    # (phase 2b, :func:`_neighbours_grown`), the common factor only if that does not settle it
    local = S > LOCAL_MIN_LEGS
    local_rounds = stalls = 0
    before_2b = (dt, sol, r, rmax)
    hi_camera = np.maximum(hi, CAMERA_HI_FACTOR * guess)
    for _ in range(60):
        if (rmax <= 1.0).all():
            break
        # a camera turn scales as 1 / duration (a rest-to-rest path keeps its shape): a leg held
        # at its upper bound by the camera rate alone may grow up to CAMERA_HI_FACTOR guesses
        # (a turn spans the knots, so every leg at its bound grows with it: the path keeps its shape)
        at_hi = (dt >= hi * (1 - 1e-9)) & (hi < hi_camera)
        if np.any(at_hi & (r[:, 6] > 1.0)):
            grow = max(1.1, 1.05 * float(np.max(r[at_hi, 6])))
            hi = np.where(at_hi, np.minimum(hi * grow, hi_camera), hi)
        k = float(_leg_factor(r, target).max())
        new = clip(dt * min(max(k, 1.0 + 1e-6), 4.0))
        if local:
            grown = _neighbours_grown(dt, r, rmax, LOCAL_REACH + stalls, clip, target)
            local_rounds += 1
            if grown is None:  # no neighbour can grow: the common factor, from where phase 2b began
                local = False
                dt, sol, r, rmax = before_2b
                continue
            new = grown
        if _unchanged(new, dt) and searches < 2:
            # growing no longer helps (at the upper bound, or the ratios grow with the
            # durations): search a common factor downwards for the least violation
            searches += 1
            cands = [clip(dt * f) for f in np.geomspace(0.2, 1.0, 9)]
            evals = yield from evaluate_many(cands)
            best = min(range(len(cands)), key=lambda i: float(np.max(evals[i][2])))
            dt = cands[best]
            sol, r, rmax = evals[best]
            continue
        if _unchanged(new, dt):
            break
        dt = new
        worst_before = float(rmax.max())
        sol, r, rmax = yield from evaluate(dt)
        if local:
            # where the worst violation did not fall, the neighbourhood grows by a leg on each
            # side; after LOCAL_GROWTH_ROUNDS rounds, or LOCAL_STALLS without a fall, the common
            # factor takes over from where phase 2b began (it ends feasible or at its bounds; the
            # neighbours grown for nothing are undone)
            stalls += int(float(np.max(rmax)) >= worst_before)
            if (local_rounds >= LOCAL_GROWTH_ROUNDS or stalls >= LOCAL_STALLS) and not np.all(rmax <= 1.0):
                local = False
                dt, sol, r, rmax = before_2b
    if not np.all(rmax <= 1.0):
        worst = int(np.argmax(rmax))
        # ``leg`` is the problem's own index: plan_window and the lockstep parts add their first
        # leg, and the glue names it as the user counts it (``leg 4 (W3 -> W4)``)
        raise TimesOfFlightInfeasible(worst, CONSTRAINT_NAMES[int(np.argmax(r[worst]))], float(rmax[worst]))
    # phase 3: shrink the legs that are not tight, from feasible point to feasible point; a leg
    # whose shrinking keeps violating a constraint (its own or, through the coupling of the QP,
    # another leg's) is damped until it cannot shrink by 1 %: that constraint blocks it.
    alpha = np.ones(S)
    in_focus = np.arange(S) < (S if focus is None else int(focus))
    blocked_by = [set() for _ in range(S)]
    converged = False
    small = 0
    for _ in range(0 if interrupted else max_iter):
        if stopped(rmax):
            break
        at_lo = dt <= lo * (1 + 1e-9)
        rt = tightness(dt)
        tight = (rt.max(axis=1) >= 1.0 - tol) | at_lo
        f = np.minimum(np.maximum(_leg_factor(rt, target), 0.8), 1.0)  # np.clip's numbers
        step = np.where(~tight, f**alpha, 1.0)
        movable = (step < 1.0 - tol / 2) & in_focus
        if not movable.any():
            converged = bool(np.all(tight))
            break
        prop = clip(dt * np.where(movable, step, 1.0))
        accepted = False
        for attempt in range(3 if S <= LOCAL_MIN_LEGS else 5):
            psol, pr_, prmax = yield from evaluate(prop)
            viol = prmax > 1.0
            moved = prop < dt
            if not viol.any():
                accepted = True
                break
            names = {f"{CONSTRAINT_NAMES[k]}@{j}" for j, k in zip(*(x.tolist() for x in (pr_ > 1.0).nonzero()))}
            near = viol.copy()
            for _k in range(attempt + 1):
                near[1:] |= near[:-1].copy()
                near[:-1] |= near[1:].copy()
            for j in np.flatnonzero(near & moved):
                blocked_by[j] |= names
            alpha = np.where(near & moved, alpha * 0.4, alpha)
            prop = np.where(near, dt, prop)
            if not (prop < dt).any():
                break
        if not accepted:
            if S > LOCAL_MIN_LEGS:
                continue  # a long problem: the legs near the violations are damped, the others try again
            # the coupling reaches further than the neighbours: damp every leg that moved
            for j in np.flatnonzero(moved):
                blocked_by[j] |= names
            alpha = np.where(moved, alpha * 0.4, alpha)
            continue
        alpha = np.where(moved, np.minimum(alpha * 1.5, 1.0), alpha)
        gain = float(dt.sum() - prop.sum()) / float(dt.sum())
        dt, sol, r, rmax = prop, psol, pr_, prmax
        if S > LOCAL_MIN_LEGS:
            small = small + 1 if gain < LONG_STOP_GAIN else 0
            if small >= 2:
                break
    # phase 4 (small problems): sequential linear programming on log-durations with a
    # finite-difference Jacobian of every ratio, a trust region, and only feasible steps
    # accepted. It trades one constraint's growth for other legs' shrinking, which the
    # shrink-only phase 3 cannot do.
    if S <= slp_max_legs and not stopped(rmax):
        dt, sol, r, J = yield from slp_polish(dt, sol, r, evaluate, evaluate_many, lo, hi, target, tol)
        rmax = np.max(r, axis=1)
        blocked_by = [set() for _ in range(S)]
        if J is not None:
            # shrinking leg s raises the active constraints c with dr_c / dlog dt_s < 0
            act = np.flatnonzero(r.reshape(-1) >= 1.0 - tol)
            for s_ in range(S):
                for c in act:
                    if J[c, s_] < -1e-6:
                        blocked_by[s_].add(f"{CONSTRAINT_NAMES[c % NC]}@{c // NC}")
        converged = bool(np.all((rmax >= 1.0 - tol) | (dt <= lo * (1 + 1e-9))))
    # active within the tolerance in time of flight, the quantity (2) minimises: by the scaling
    # law, shrinking a leg by tol reaches a speed bound from r >= 1 - tol, an acceleration bound
    # from r >= (1 - tol)^2 and a jerk bound from r >= (1 - tol)^3 (a leg at 0.986 of its jerk
    # bound is 0.5 % of its duration from it, and phase 3 stops moving it)
    close = r >= (1.0 - tol) ** LAW_EXPONENTS[None, :]
    own = [[CONSTRAINT_NAMES[k] for k in range(NC) if close[s_, k]] for s_ in range(S)]
    converged = bool(np.all(np.any(close, axis=1) | (dt <= lo * (1 + 1e-9)))) or converged
    active = []
    for s_ in range(S):
        names = list(own[s_])
        if dt[s_] <= lo[s_] * (1 + 1e-9) + 1e-12:
            bound = "camera_rate" if cam[s_] >= lo[s_] * (1 - 1e-9) and cam[s_] > 0 else "min_time"
            if bound not in names:
                names.append(bound)
        if not names:
            # shrinking this leg by 1 % violated these constraints (name@segment) during phase 3
            names += sorted(n for n in blocked_by[s_] if not n.endswith(f"@{s_}")) or sorted(blocked_by[s_])
        active.append(tuple(names))
    dt = dt.copy()
    dt.setflags(write=False)
    return TimesOfFlight(dt, tuple(active), sol, it, r, converged and not interrupted, interrupted)
