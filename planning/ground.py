"""The ground as a constraint of QP (1) and of (2) (beyond the paper): a floor per leg, the exact
minimum of z(t) on each segment, and the cutting planes that keep the trajectory above its floor.

A minimum-jerk leg between low lock or autonext waypoints overshoots downwards (QP (1) chooses
the knot velocities and accelerations freely), and seeded random plans whose lowest waypoint is
0.4 m above the ground went up to 0.9 m below it (bench/README.md). As the corridors are
(:mod:`.corridor`), the ground is held by cutting planes found by an exact check: after a round
of QP (1), the minimum of each segment's z(t), a quintic, is found from the real roots of its
derivative (:func:`ground_depths`), and where it lies below the leg's floor a row
``z(tau*) >= floor + margin`` at the argmin ``tau*`` (linear in the Hermite knot variables of
the segment; :func:`ground_cut_levels`) is added and the QP solved again, until no segment is
deeper than :data:`GROUND_CUT_TOL_M` (:class:`.min_jerk.MinJerkSolver`). A leg still below its
floor after that (the cut could not hold: the states that fix it are fixed) is a violation of
the ground constraint of (2) (:data:`GROUND_TOL_M`, ``times_of_flight.all_ratios``) and of the
planner's final check.

The floor of a leg (:func:`leg_floors`) is ``min(GROUND_Z_M + TRAJECTORY_CLEARANCE_M, z_a, z_b)``
for its waypoints' heights z_a, z_b, and never below ``GROUND_Z_M``: nothing dips below the
clearance between waypoints above it, a leg to or from a take-off or landing point lower than the
clearance does not go below that point, and nothing goes below the ground. What users expect
of a low shot: a trajectory that never dips under the lower of its two waypoints near the ground
(a dip the camera operator did not ask for, and the drone's first contact), and a take-off or
landing point at 0.1 m that is still allowed. The clearance (0.3 m) is the airframe's bottom
when tilted plus the tracking error (``flight_plan.TRAJECTORY_CLEARANCE_M``).
"""
from __future__ import annotations

import numpy as np

from .flight_plan import GROUND_Z_M, TRAJECTORY_CLEARANCE_M, FlightPlan
from .polynomial import hermite_matrices
from .polynomial_maxima import batch_poly_max, bernstein_matrix

__all__ = ["CUTS_PER_SEGMENT_MAX", "GROUND_CUT_MARGIN_M", "GROUND_CUT_TOL_M", "GROUND_TOL_M", "add_ground_cuts",
           "ground_cut_levels", "ground_depths", "leg_floors", "plan_floors"]

#: QP (1) adds a cut on a segment whose exact minimum of z(t) is deeper than this below its
#: floor [m] (the cuts hold to the QP's tolerance, 1e-9 of the row)
GROUND_CUT_TOL_M = 1e-7
#: a leg deeper than this below its floor [m] after the cuts violates the ground constraint of
#: (2) and the planner's check
GROUND_TOL_M = 1e-6
#: a cut holds z this far above the floor [m] where the leg's fixed heights leave room (half the
#: gap at most): the trajectory bulges a little between a cut and its neighbourhood's new
#: minimum, and without the margin each cut needed another round (lowest waypoint 0.4 m, N_H = 5:
#: 1512 QP (1) solves where 933 were needed without the ground; 972 with the margin)
GROUND_CUT_MARGIN_M = 1e-3
#: the most ground cuts (and corridor checkpoints) a segment holds: a cut's index is a field of
#: its row key of this many values (``min_jerk.assembly.GROUND_KEY``, ``CORRIDOR_KEY``); one more
#: would take the key of the next segment's first cut
CUTS_PER_SEGMENT_MAX = 4096


_Z_VARS = np.array([2, 5, 8, 11, 14, 17])  # z of (p0, v0, a0, p1, v1, a1) from a segment's first knot


def leg_floors(z_a, z_b) -> np.ndarray:
    """The floor [m] of legs from height ``z_a`` to ``z_b`` [m] (arrays): the lower of the clearance
    ``GROUND_Z_M + TRAJECTORY_CLEARANCE_M`` and both waypoints' heights, at least ``GROUND_Z_M``."""
    z = np.minimum(np.asarray(z_a, dtype=float), np.asarray(z_b, dtype=float))
    return np.maximum(np.minimum(GROUND_Z_M + TRAJECTORY_CLEARANCE_M, z), GROUND_Z_M)


def plan_floors(plan: FlightPlan) -> np.ndarray:
    """(N,) the floor of each leg of ``plan`` [m] (:func:`leg_floors` of its waypoints)."""
    z = plan.positions[:, 2]
    return leg_floors(z[:-1], z[1:])


def ground_cut_levels(problem) -> np.ndarray:
    """(S,) the height [m] a ground cut holds on each segment of ``problem`` (a
    :class:`.min_jerk.problem.MinJerkProblem`): its floor plus :data:`GROUND_CUT_MARGIN_M`, or
    plus half the gap between the floor and the lower of the heights that bound the leg (its
    knots' waypoints, a constrained start's) where that is less; nan where there is no floor.

    A cut is kept for later durations (as a corridor checkpoint is), so it must never exclude
    every trajectory: with the margin under half that gap, z(t) >= floor + margin has room
    between any fixed heights (a take-off or landing point at its own leg's floor: no margin)."""
    fl = np.asarray(problem.ground_floor_m, dtype=float)
    z = problem.positions[:, 2]
    low = np.minimum(z[:-1], z[1:])
    if problem.start_state is not None:
        low[0] = min(low[0], float(problem.start_state[0, 2]))
    return fl + np.clip(0.5 * (low - fl), 0.0, GROUND_CUT_MARGIN_M)


def ground_depths(coef: np.ndarray, durations: np.ndarray, floors: np.ndarray,
                  segments: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``(depth_m (S,), argmin_tau (S,))``: how far each segment's z(t) goes below its floor
    (0 where it does not, or where the floor is nan) and where its minimum is [s, local time].

    coef: (S, 3, K) the segments' power coefficients (lowest order first, local time);
    durations: (S,) [s]; floors: (S,) [m], nan for none; segments: (S,) bool, only these are
    checked (the others get 0). A segment whose Bernstein coefficients of z (in its scaled time)
    are all at or above the floor lies above it (the convex-hull property): no root-finding, so a
    plan high above the ground costs one small matrix product per round.
    """
    S, _, K = coef.shape
    depth = np.zeros(S)
    tau = np.zeros(S)
    fl = np.asarray(floors, dtype=float)
    T = np.asarray(durations, dtype=float)
    # the Bernstein coefficients of z on [0, 1] (they sum the basis to 1: those of z - floor are
    # these minus the floor); a nan floor compares False
    bern = (coef[:, 2, :] * T[:, None] ** np.arange(K)) @ bernstein_matrix(K).T
    low = bern.min(axis=1) < fl
    if segments is not None:
        low &= np.asarray(segments, dtype=bool)
    if not low.any():
        return depth, tau
    idx = np.flatnonzero(low)
    c = -coef[idx, 2, :]
    c[:, 0] += fl[idx]  # floor - z(t)
    top, arg = batch_poly_max(c, T[idx], screen=False)
    depth[idx] = np.maximum(top, 0.0)
    tau[idx] = arg
    return depth, tau


def add_ground_cuts(cuts: list[np.ndarray], depth: np.ndarray, tau: np.ndarray, durations: np.ndarray,
                    free: np.ndarray) -> list[int]:
    """Append a cut at the argmin (as a fraction of its segment) of every segment deeper than
    :data:`GROUND_CUT_TOL_M` below its floor whose z there can move: ``cuts[s]`` (C,) fractions.

    free: (9 K,) bool, which knot variables are free (knot-major: ``9 k + 3 d + axis``). A point
    whose weights on the free variables all vanish (the end of a segment at a fixed position,
    any point of a leg between two stops) cannot be moved by a cut: none is added there, and its
    depth is left to (2) and the planner's check, as on a segment that holds
    :data:`CUTS_PER_SEGMENT_MAX` cuts already. Returns the segments cut.
    """
    out = []
    for s_ in np.flatnonzero(depth > GROUND_CUT_TOL_M).tolist():
        if cuts[s_].size >= CUTS_PER_SEGMENT_MAX:
            continue
        frac = float(np.clip(tau[s_] / durations[s_], 0.0, 1.0))
        w = (frac * durations[s_]) ** np.arange(6) @ hermite_matrices(durations[s_ : s_ + 1])[0]
        if not np.any(free[9 * s_ + _Z_VARS] & (np.abs(w) > 1e-12 * max(1.0, float(np.max(np.abs(w)))))):
            continue
        if np.any(np.abs(cuts[s_] - frac) < 1e-12):
            continue  # already a row (held to the QP's tolerance): nothing a new one would add
        cuts[s_] = np.append(cuts[s_], frac)  # appended: row keys stay stable
        out.append(s_)
    return out
