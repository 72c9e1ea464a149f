"""The phases of the search of (2) (:mod:`.times_of_flight`, Sec. III-B), each a generator.

A phase asks for the points it needs through :class:`Evaluations` (``yield from``: the caller is
sent each point's exact ratios) and returns its last point. :func:`jacobi` is phase 1,
:func:`feasible_point` phase 2 (2a :func:`local_feasibility`, 2b :func:`neighbours_grown`, then
a common factor), :func:`shrink` phase 3 and :func:`active_names` names what holds each leg. The
durations' bounds are one :class:`Bounds` (its upper bound grows in phase 2 for a leg held by the
camera rate alone).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["CAMERA_HI_FACTOR", "CONSTRAINT_NAMES", "LAW_EXPONENTS", "LOCAL_GROWTH_ROUNDS", "LOCAL_MIN_LEGS",
           "LOCAL_REACH", "LOCAL_ROUNDS", "LOCAL_STALLS", "LONG_STOP_GAIN", "NC", "Bounds", "Evaluations",
           "Stopper", "active_names", "feasible_point", "jacobi", "leg_factor", "local_feasibility",
           "neighbours_grown", "shrink", "unchanged"]

CONSTRAINT_NAMES = ("speed", "junction_speed", "acc", "jerk", "climb", "descent", "camera_rate", "corridor", "ground")
# value ~ duration^-e under a common time scaling (the corridor and the ground have no such law: never tight)
LAW_EXPONENTS = np.array([1.0, 1.0, 2.0, 3.0, 1.0, 1.0, 1.0, 1.0, 1.0])
NC = len(CONSTRAINT_NAMES)
#: a leg held by the camera rate alone may last up to this many times its first guess (others:
#: ``hi_factor``, 6)
CAMERA_HI_FACTOR = 60.0
#: problems of more legs than this look for a feasible point leg by leg first (phase 2a)
LOCAL_MIN_LEGS = 12
LOCAL_ROUNDS = 10
#: phase 2b (:func:`neighbours_grown`): the first reach [legs each side] of a violated leg's
#: neighbourhood (one more leg each time the worst violation does not fall), and the rounds, or
#: the rounds without a fall, after which the common factor takes over from where 2b began
LOCAL_REACH = 1
LOCAL_GROWTH_ROUNDS = 15
LOCAL_STALLS = 3
#: phase 3 of a long problem ends after two accepted steps in a row that each shorten the flight
#: by less than this fraction (lock200 whole: 82 -> 66 evaluations of (2) for 1364.9 -> 1365.6 s;
#: windows and other problems of at most LOCAL_MIN_LEGS legs go on until every leg is tight)
LONG_STOP_GAIN = 1e-3


def unchanged(new: np.ndarray, dt: np.ndarray) -> bool:
    """``np.allclose(new, dt, rtol=1e-9)`` for finite durations (the same test, without its wrappers)."""
    return bool((np.abs(new - dt) <= 1e-8 + 1e-9 * np.abs(dt)).all())


def leg_factor(r: np.ndarray, target: float) -> np.ndarray:
    """Per-leg duration factor from the time-scaling law (v, v_z ~ 1/k, a ~ 1/k^2, j ~ 1/k^3); the
    corridor and the ground (columns 7, 8) have no such law (a leg from a moving start wanders
    further the longer it lasts) and ask for no factor: their violations are left to the searches
    over durations."""
    f = r[:, :7] / target
    np.sqrt(f[:, 2], out=f[:, 2])
    np.cbrt(f[:, 3], out=f[:, 3])
    return f.max(axis=1)


class Bounds:
    """The durations' bounds [s]: ``lo`` (S,) and ``hi`` (S,), which phase 2 may raise."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray) -> None:
        self.lo, self.hi = lo, hi

    def clip(self, d: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(d, self.lo), self.hi)


class Stopper:
    """The search's ``stop`` (None: never), asked only at a feasible point; once True, stays True."""

    def __init__(self, stop: Callable[[], bool] | None) -> None:
        self._stop = stop
        self.interrupted = False

    def __call__(self, rmax_now: np.ndarray) -> bool:
        if not self.interrupted and self._stop is not None and bool(np.all(rmax_now <= 1.0)) and self._stop():
            self.interrupted = True
        return self.interrupted


class Evaluations:
    """The points of one search and their answers: each point is asked for once (the searches
    revisit points); ``it`` counts the points asked for.

    start_use: (NC,) what a constrained start state already uses of each bound (its ratios are
    divided by it on leg 0); capped: QP (1) bounds every interior knot's speed, so tightness is
    judged by each leg's interior speed maximum (:meth:`tightness`)."""

    def __init__(self, start_use: np.ndarray, capped: bool) -> None:
        self.start_use, self.capped = start_use, capped
        self.it = 0
        self._seen: dict = {}  # durations -> (solution, ratios)
        self._tight: dict = {}  # durations -> the ratios that decide tightness

    def evaluate_many(self, ds):
        """(solution, ratios, worst ratio per leg) for each of ``ds``; new points are yielded."""
        seen = self._seen
        keys = [np.asarray(d, dtype=float).tobytes() for d in ds]
        ask, asked = [], set()
        for d, key in zip(ds, keys):
            if key not in seen and key not in asked:
                ask.append(np.asarray(d, dtype=float).copy())
                asked.add(key)
        if ask:
            answers = yield ask
            start_use = self.start_use
            for d, (so, rr, inner) in zip(ask, answers):
                self.it += 1
                rr = np.array(rr, dtype=float)
                rr[0] /= start_use
                rt = rr.copy()
                if self.capped:
                    rt[:, 0] = inner
                    rt[0, 0] /= start_use[0]
                    rt[:, 1] = 0.0
                key = d.tobytes()
                seen[key] = (so, rr)
                self._tight[key] = rt
        out = []
        for key in keys:
            so, rr = seen[key]
            out.append((so, rr.copy(), rr.max(axis=1)))
        return out

    def evaluate(self, d):
        return (yield from self.evaluate_many([d]))[0]

    def tightness(self, d) -> np.ndarray:
        return self._tight[np.asarray(d, dtype=float).tobytes()]


def jacobi(ev: Evaluations, dt, bounds: Bounds, stopped: Stopper, steps: int, target: float, tol: float):
    """Phase 1: every leg follows the scaling law of its own worst ratio, ``steps`` damped steps
    from ``dt``; the QP couples the legs, so this only brings them near. Returns the last point
    ``(dt, solution, ratios, worst per leg)``."""
    sol, r, rmax = yield from ev.evaluate(dt)
    for _ in range(steps):
        if stopped(rmax):
            break
        f = np.minimum(np.maximum(leg_factor(r, target), 0.7), 1.5)  # np.clip's numbers
        if (np.abs(f - 1.0) < tol / 2).all():
            break
        dt = bounds.clip(dt * f)
        sol, r, rmax = yield from ev.evaluate(dt)
    return dt, sol, r, rmax


def local_feasibility(dt, sol, r, rmax, evaluate, clip, target):
    """Phase 2a of the search (a generator): each violated leg moves by the factor its worst ratio
    asks for under the scaling law, its neighbours growing with it (a short leg whose own growth
    only widens its loop needs slower neighbours); a leg whose ratio rose as it grew shrinks
    instead (a slow leg between fast ones: its interior speed bulges more the longer it lasts).
    At most ``LOCAL_ROUNDS`` evaluations; returns the last point."""
    direction = np.ones(dt.size)
    for _ in range(LOCAL_ROUNDS):
        viol = rmax > 1.0
        if not np.any(viol):
            break
        fv = np.where(viol, np.clip(leg_factor(r, target), 1.0 + 1e-3, 2.0) ** direction, 1.0)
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


def neighbours_grown(dt, r, rmax, reach, clip, target):
    """Phase 2b of the search of a long problem: the durations with the legs within
    ``reach`` of a violated leg, not the violated legs themselves, slower by the square of the
    largest factor the violated legs ask for under the scaling law (1.02-1.5).

    What phase 2a leaves violated on a long plan is a slow leg between fast ones whose speed
    bulges under the knot velocities its neighbours bring (random all-lock plans, 100-200 legs:
    a leg of 19 s at 1.05 of its speed bound whose own duration, from half to twice, cannot bring
    it below 1.05): its neighbours must slow down, not the leg, nor every leg of the plan. A
    common factor stretched 200 legs from 1381 to 2856 s of flight for two such legs, and phase 3
    gave back only part of it (bench/README.md, 4d). None where no neighbour can grow (all at
    their upper bound): the common factor takes over."""
    viol = rmax > 1.0
    near = viol.copy()
    for _ in range(reach):
        near[1:] |= near[:-1].copy()
        near[:-1] |= near[1:].copy()
    k = float(np.clip(np.max(leg_factor(r, target)[viol]) ** 2, 1.02, 1.5))
    new = clip(np.where(near & ~viol, dt * k, dt))
    return None if np.allclose(new, dt, rtol=1e-9) else new


def feasible_point(ev: Evaluations, point, bounds: Bounds, guess: np.ndarray, target: float):
    """Phase 2: a feasible point from ``point`` = ``(dt, solution, ratios, worst per leg)``, by a
    common factor (exact for min jerk from rest without drag). A long problem first moves its
    violated legs alone (phase 2a: a common factor stretches every leg for the worst one; 200
    legs: 2.4 times, which phase 3 only partly undid), then grows the neighbours of the legs
    still violated (phase 2b), the common factor only if that does not settle it. Where growing
    stops helping (at the upper bound, or the ratios grow with the durations) a common factor
    is searched downwards for the least violation. Returns the last point (feasible unless no
    step is left)."""
    dt, sol, r, rmax = point
    S = dt.size
    clip = bounds.clip
    if S > LOCAL_MIN_LEGS:
        dt, sol, r, rmax = yield from local_feasibility(dt, sol, r, rmax, ev.evaluate, clip, target)
    searches = 0
    local = S > LOCAL_MIN_LEGS
    local_rounds = stalls = 0
    before_2b = (dt, sol, r, rmax)
    hi_camera = np.maximum(bounds.hi, CAMERA_HI_FACTOR * guess)
    for _ in range(60):
        if (rmax <= 1.0).all():
            break
        # a camera turn scales as 1 / duration (a rest-to-rest path keeps its shape): a leg held
        # at its upper bound by the camera rate alone may grow up to CAMERA_HI_FACTOR guesses
        # (a turn spans the knots, so every leg at its bound grows with it: the path keeps its shape)
        hi = bounds.hi
        at_hi = (dt >= hi * (1 - 1e-9)) & (hi < hi_camera)
        if np.any(at_hi & (r[:, 6] > 1.0)):
            grow = max(1.1, 1.05 * float(np.max(r[at_hi, 6])))
            bounds.hi = np.where(at_hi, np.minimum(hi * grow, hi_camera), hi)
        k = float(leg_factor(r, target).max())
        new = clip(dt * min(max(k, 1.0 + 1e-6), 4.0))
        if local:
            grown = neighbours_grown(dt, r, rmax, LOCAL_REACH + stalls, clip, target)
            local_rounds += 1
            if grown is None:  # no neighbour can grow: the common factor, from where phase 2b began
                local = False
                dt, sol, r, rmax = before_2b
                continue
            new = grown
        if unchanged(new, dt) and searches < 2:
            searches += 1
            cands = [clip(dt * f) for f in np.geomspace(0.2, 1.0, 9)]
            evals = yield from ev.evaluate_many(cands)
            best = min(range(len(cands)), key=lambda i: float(np.max(evals[i][2])))
            dt = cands[best]
            sol, r, rmax = evals[best]
            continue
        if unchanged(new, dt):
            break
        dt = new
        worst_before = float(rmax.max())
        sol, r, rmax = yield from ev.evaluate(dt)
        if local:
            # where the worst violation did not fall, the neighbourhood grows by a leg on each
            # side; after LOCAL_GROWTH_ROUNDS rounds, or LOCAL_STALLS without a fall, the common
            # factor takes over from where phase 2b began (it ends feasible or at its bounds; the
            # neighbours grown for nothing are undone)
            stalls += int(float(np.max(rmax)) >= worst_before)
            if (local_rounds >= LOCAL_GROWTH_ROUNDS or stalls >= LOCAL_STALLS) and not np.all(rmax <= 1.0):
                local = False
                dt, sol, r, rmax = before_2b
    return dt, sol, r, rmax


def shrink(ev: Evaluations, point, bounds: Bounds, stopped: Stopper, *, max_iter: int, focus: int | None,
           target: float, tol: float):
    """Phase 3: shrink the legs that are not tight, from feasible point to feasible point; a leg
    whose shrinking keeps violating a constraint (its own or, through the coupling of the QP,
    another leg's) is damped until it cannot shrink by 1 %: that constraint blocks it (recorded
    as "name@segment"). ``focus``: only the first legs shrink (None: all). Returns ``(point,
    blocked_by, converged)``."""
    dt, sol, r, rmax = point
    S = dt.size
    lo = bounds.lo
    alpha = np.ones(S)
    in_focus = np.arange(S) < (S if focus is None else int(focus))
    blocked_by = [set() for _ in range(S)]
    converged = False
    small = 0
    for _ in range(0 if stopped.interrupted else max_iter):
        if stopped(rmax):
            break
        at_lo = dt <= lo * (1 + 1e-9)
        rt = ev.tightness(dt)
        tight = (rt.max(axis=1) >= 1.0 - tol) | at_lo
        f = np.minimum(np.maximum(leg_factor(rt, target), 0.8), 1.0)  # np.clip's numbers
        step = np.where(~tight, f**alpha, 1.0)
        movable = (step < 1.0 - tol / 2) & in_focus
        if not movable.any():
            converged = bool(np.all(tight))
            break
        prop = bounds.clip(dt * np.where(movable, step, 1.0))
        accepted = False
        for attempt in range(3 if S <= LOCAL_MIN_LEGS else 5):
            psol, pr_, prmax = yield from ev.evaluate(prop)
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
    return (dt, sol, r, rmax), blocked_by, converged


def active_names(dt: np.ndarray, r: np.ndarray, lo: np.ndarray, cam: np.ndarray, blocked_by: list[set],
                 tol: float) -> tuple[list[tuple[str, ...]], bool]:
    """Per leg, the constraints active within the tolerance in time of flight, the quantity (2)
    minimises: by the scaling law, shrinking a leg by tol reaches a speed bound from
    r >= 1 - tol, an acceleration bound from r >= (1 - tol)^2 and a jerk bound from
    r >= (1 - tol)^3 (a leg at 0.986 of its jerk bound is 0.5 % of its duration from it, and
    phase 3 stops moving it); a leg at its lower bound is held by "camera_rate" (``cam``, the
    camera's part of the bounds) or "min_time"; a leg held by none of these is named by what
    blocked its shrinking (``blocked_by``). Returns ``(names, every leg held)``."""
    S = dt.size
    close = r >= (1.0 - tol) ** LAW_EXPONENTS[None, :]
    own = [[CONSTRAINT_NAMES[k] for k in range(NC) if close[s_, k]] for s_ in range(S)]
    held = bool(np.all(np.any(close, axis=1) | (dt <= lo * (1 + 1e-9))))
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
    return active, held
