"""Times of flight (2) on every stop-to-stop part of a whole plan at once, in lockstep.

A stop fixes the whole state of its knot, so QP (1) and problem (2) separate there: each part
is its own problem (2), searched by :mod:`.times_of_flight`'s ``_search`` exactly as it would be
alone, but every round evaluates the next point of every part in one QP (1) solve of the whole
plan and one batched computation of the exact maxima. Beyond the paper's method, for speed
only (bench/README.md, 1c, has the figures).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .flight_plan import Limits, PlanError
from .min_jerk import KnotKind, MinJerkProblem, MinJerkSolution, MinJerkSolver
from .polynomial import PiecewisePolynomial
from .times_of_flight import DEFAULT_SETTINGS, SearchSettings, TimesOfFlight, all_ratios, constraint_ratios, search_with_restarts

__all__ = ["optimise_times_of_flight_parts"]


def optimise_times_of_flight_parts(
    problem: MinJerkProblem,
    parts: list[tuple[int, int]],
    speed_limits: np.ndarray,
    limits: Limits,
    *,
    wind: np.ndarray | None = None,
    min_durations: np.ndarray | None = None,
    camera_durations: np.ndarray | None = None,
    solver: MinJerkSolver | None = None,
    on_part_done: Callable[[int], None] | None = None,
    camera: Callable[[MinJerkSolution], np.ndarray] | None = None,
    settings: SearchSettings = DEFAULT_SETTINGS,
) -> list[TimesOfFlight]:
    """(2) on every stop-to-stop part of ``problem`` at once: one result per part.

    parts: (first segment, end segment) of each part, covering the segments in order, every
    boundary an interior stop of ``problem``. Each part runs the search of
    :func:`optimise_times_of_flight` on its own legs (its own steps, acceptances and
    rejections: the result is the one it gets alone), but the parts advance in lockstep: each
    round evaluates the next point asked for by every part in one QP (1) solve of the whole
    problem (``solver``: a :class:`MinJerkSolver` made with ``split_at_stops=False``, which
    finishes only the parts its direct solution violates) and one batched computation of the
    exact maxima, so the cost per round is one set of array operations over all legs instead of
    one per part. A part
    with nothing to evaluate keeps its last durations (its block of the QP is unchanged).
    on_part_done: called with a part's index when its search has ended (progress reports).
    settings: how each part's search runs, as for :func:`optimise_times_of_flight`.
    """
    S = problem.n_segments
    if not parts or parts[0][0] != 0 or parts[-1][1] != S or any(b != c for (_, b), (c, _) in zip(parts, parts[1:])):
        raise PlanError(f"parts must cover segments 0..{S} in order, got {parts}")
    for a, _ in parts[1:]:
        if problem.kinds[a] is not KnotKind.STOP:
            raise PlanError(f"part boundary at knot {a} is not a stop")
    solver = solver or MinJerkSolver(problem, split_at_stops=False)
    vlim = np.asarray(speed_limits, dtype=float).reshape(S)
    w = None if wind is None else np.asarray(wind, dtype=float).reshape(3)
    lo = np.zeros(S) if min_durations is None else np.asarray(min_durations, dtype=float).reshape(S)
    cam = None if camera_durations is None else np.asarray(camera_durations, dtype=float).reshape(S)
    searches, requests, results, done = [], [], [], [None] * len(parts)
    current = []
    for p, (a, b) in enumerate(parts):
        sub = problem.part(a, b)
        g = search_with_restarts(sub, vlim[a:b], limits, wind=wind, min_durations=lo[a:b],
                             camera_durations=None if cam is None else cam[a:b], settings=settings)
        searches.append(g)
        requests.append(list(next(g)))
        results.append([])
        current.append(np.asarray(requests[-1][0], dtype=float))
    cache: dict = {}
    while any(requests):
        T = np.concatenate([np.asarray(req[0], dtype=float) if req else current[p] for p, req in enumerate(requests)])
        so = solver.solve(T)
        rr, inner = constraint_ratios(so, vlim, limits, w, cache=cache, interior=True)
        rr = all_ratios(rr, camera, so, problem.corridor_radii)
        for p, (a, b) in enumerate(parts):
            if not requests[p]:
                continue
            current[p] = np.asarray(requests[p].pop(0), dtype=float)
            results[p].append((_PartToken(so, a, b), rr[a:b].copy(), inner[a:b].copy()))
            if requests[p]:
                continue
            try:
                requests[p] = list(searches[p].send(results[p]))
                results[p] = []
            except PlanError as e:  # the part's leg index -> the problem's
                if e.leg is not None:
                    e.leg += a
                raise
            except StopIteration as stop:
                done[p] = stop.value
                requests[p] = []
                if on_part_done is not None:
                    on_part_done(p)
    out = []
    for p, (a, b) in enumerate(parts):
        tof = done[p]
        out.append(TimesOfFlight(tof.durations, tof.active, tof.solution.materialise(solver), tof.iterations,
                                 tof.ratios, tof.converged))
    return out


class _PartToken:
    """A part's view of a whole-problem QP (1) solution (materialised only for the part's result;
    its ``n_checkpoints`` counts the part's checkpoints when materialised)."""

    __slots__ = ("so", "a", "b")

    def __init__(self, so: MinJerkSolution, a: int, b: int) -> None:
        self.so, self.a, self.b = so, a, b

    def materialise(self, solver: MinJerkSolver) -> MinJerkSolution:
        so, a, b = self.so, self.a, self.b
        traj = so.trajectory
        part = PiecewisePolynomial(traj.durations[a:b].copy(), traj.coefficients[a:b].copy())
        ncp = int(sum(c.shape[0] for c in solver.checkpoints[a:b]))
        return MinJerkSolution(part, so.knot_states[a : b + 1].copy(), so.corridor_excursion_m[a:b].copy(),
                               so.autonext_distance_m[a : b + 1].copy(), ncp, so.solves, so.osqp_calls,
                               part.jerk_cost(), None if so.ground_depth_m is None else so.ground_depth_m[a:b].copy())
