"""Flight plan -> minimum-jerk trajectory: the planner of Sec. III, end to end.

Pre-processing of the reference speeds (Sec. III), the bilevel optimisation (times of flight (2)
over the minimum-jerk QP (1), Secs. III-A, III-B) and the receding waypoint horizon (Sec. III-C).
The plan's final waypoint is always planned as a stop: the trajectory ends there at rest.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from types import EllipsisType

import numpy as np

from .flight_plan import FlightPlan, PlanError, WaypointType
from .polynomial import PiecewisePolynomial, poly_derivative
from .polynomial_maxima import batch_poly_max, squared_norm_coeffs
from .preprocess import clamp_leg_speeds
from .receding_horizon import plan_receding_horizon

__all__ = ["LegReport", "PlanResult", "plan_trajectory", "CAMERA_RATE_SLACK"]

CAMERA_RATE_SLACK = 0.005  # the verified camera rate may exceed camera_rate_max by this fraction


@dataclass(frozen=True)
class LegReport:
    """One leg (index 1..N, reaching waypoint ``name``): its time of flight and exact maxima.

    active: constraints active within 1 % ("speed", "junction_speed", "acc", "jerk", "climb", "descent",
    "camera_rate", "min_time"; "name@legK" when shrinking this leg violated leg K's constraint).
    max_acc is the drag-aware ||a + lambda (v - v_wind)|| [m/s^2].
    """

    index: int
    name: str
    type: str
    duration_s: float
    active: tuple[str, ...]
    max_speed: float
    speed_limit: float
    max_acc: float
    max_jerk: float
    corridor_excursion_m: float
    autonext_distance_m: float | None


@dataclass(frozen=True)
class PlanResult:
    """The planned trajectory and its report.

    trajectory: one segment per leg, segment i joins the validation of W_i to that of W_{i+1}.
    validation_positions: (N+1, 3) where each waypoint is validated.  compute_s: wall time [s].
    qp_solves: QP (1) / linear solves.  corridor_excursion_m: largest excursion over the legs.
    horizon: the N_H used (None: the whole plan at once).  camera_replans: re-plans after which
    the actual camera rate was verified within its bound (0: the first plan already was).
    """

    plan: FlightPlan
    trajectory: PiecewisePolynomial
    legs: tuple[LegReport, ...]
    validation_positions: np.ndarray
    compute_s: float
    qp_solves: int
    corridor_excursion_m: float
    horizon: int | None
    camera_replans: int = 0

    @property
    def duration_s(self) -> float:
        return self.trajectory.duration

    @property
    def max_speed(self) -> float:
        return max(leg.max_speed for leg in self.legs)

    @property
    def max_acc(self) -> float:
        """Largest drag-aware acceleration ||a + lambda (v - v_wind)|| [m/s^2]."""
        return max(leg.max_acc for leg in self.legs)

    @property
    def max_jerk(self) -> float:
        return max(leg.max_jerk for leg in self.legs)


def _segment_maxima(traj: PiecewisePolynomial, drag: float, wind: np.ndarray):
    c = traj.coefficients
    T = traj.durations
    vc = poly_derivative(c, 1)
    ac = poly_derivative(c, 2) + drag * vc
    ac = ac.copy()
    ac[:, :, 0] -= drag * wind
    jc = poly_derivative(c, 3)
    m = [np.sqrt(np.maximum(batch_poly_max(squared_norm_coeffs(q), T)[0], 0.0)) for q in (vc, ac, jc)]
    return m


def _pass_progress(progress, n_legs: int, k: int):
    """The planner's progress callback for pass k, as ``plan_receding_horizon`` calls it."""
    if progress is None:
        return None
    return lambda done: progress(done, n_legs, k)


def plan_trajectory(
    plan: FlightPlan,
    *,
    horizon: int | None | EllipsisType = ...,
    camera_min_durations: np.ndarray | None = None,
    online: bool = False,
    margin_s: float = 0.5,
    camera_rounds: int | None = None,
    restarts: bool = False,
    progress: Callable[[int, int, int], None] | None = None,
) -> PlanResult:
    """Plan ``plan`` (Sec. III).

    horizon: N_H; ``...`` (default) takes ``plan.horizon``; None plans the whole plan at once (as
    does a plan of fewer than N_H + 2 waypoints).  camera_min_durations: (N,) camera-rate lower
    bounds per leg [s]; None computes them with ``camera_reference.leg_min_durations(plan)``.
    online / margin_s: bound each window's first piece below by the planning time + margin [s].
    restarts: a second start of (2) where the first leaves a leg far longer than its first
    guess (``plan_receding_horizon``): shorter flights for more planning time.
    progress: called with (legs planned, N, pass) as the planning goes; pass 0 is the first
    plan, pass k the k-th camera-rate re-plan.

    camera_rounds: the camera-rate bounds per leg are straight-line estimates; after planning,
    the actual camera references (``camera_reference``) are built and every leg whose largest
    rate exceeds ``limits.camera_rate_max`` by more than ``CAMERA_RATE_SLACK`` gets its lower
    bound raised to ``duration * rate / limit * 1.02`` and the plan is re-planned, at most
    this many rounds.  None: 4 when the bounds are computed here, 0 when they are given. A
    re-plan that does not lower the largest rate (or has no feasible times of flight) ends the
    rounds, and the plan with the lowest rate is kept (its rate is in the report).
    """
    t0 = time.perf_counter()
    N = plan.n_legs
    nh = plan.horizon if horizon is ... else horizon
    if camera_min_durations is None:
        try:
            from .camera_reference import leg_min_durations
        except ImportError as e:  # pragma: no cover - depends on the camera module being present
            raise PlanError("camera-rate bounds need planning/camera_reference.py (leg_min_durations); "
                            "pass camera_min_durations explicitly") from e
        cam = np.asarray(leg_min_durations(plan), dtype=float)
    else:
        cam = np.asarray(camera_min_durations, dtype=float)
    if cam.shape != (N,) or not np.all(np.isfinite(cam)) or np.any(cam < 0):
        raise PlanError(f"camera_min_durations must be {N} finite values >= 0 [s], got {cam}")
    vl = clamp_leg_speeds(plan)
    hr = plan_receding_horizon(plan, nh, vl, cam, online=online, margin_s=margin_s, restarts=restarts,
                               progress=_pass_progress(progress, N, 0))
    qp_solves = hr.qp_solves
    rounds = (4 if camera_min_durations is None else 0) if camera_rounds is None else int(camera_rounds)
    replans = 0
    lim_rate = plan.limits.camera_rate_max
    best = None  # (largest rate excess, plan, replans): the plan kept if the re-plans stop helping
    while rounds > 0:
        from .camera_reference import camera_reference, max_rates

        rates = np.asarray(max_rates(camera_reference(plan, hr.trajectory), rate_hz=100.0), dtype=float)
        over = rates > lim_rate * (1.0 + CAMERA_RATE_SLACK)
        excess = float(np.max(rates)) / lim_rate
        if best is not None and excess > best[0] * (1.0 - 1e-3):
            # stretching did not lower the rate (a leg that starts or ends moving wanders, and its
            # tangent heading turns, the longer it lasts): keep the best plan found
            hr, replans = best[1], best[2]
            break
        best = (excess, hr, replans)
        if not np.any(over) or replans == rounds:
            break
        # the rate scales about as 1 / duration: stretch the offending legs, a little beyond
        cam = np.where(over, np.maximum(cam, hr.durations * rates / lim_rate * 1.02), cam)
        # re-planned from scratch: a warm start from the previous durations (found under
        # different bounds, their window ends passed through, not stopped) ends in worse points
        try:
            hr = plan_receding_horizon(plan, nh, vl, cam, online=online, margin_s=margin_s, restarts=restarts,
                                       progress=_pass_progress(progress, N, replans + 1))
        except PlanError:
            hr = best[1]  # the stretched bounds have no feasible times of flight: keep the best plan
            break
        qp_solves += hr.qp_solves
        replans += 1
    whole = nh is None or N + 1 < int(nh) + 2
    traj = hr.trajectory
    vmax, amax, jmax = _segment_maxima(traj, plan.limits.drag, plan.wind)
    legs = []
    for i in range(N):
        w = plan.waypoints[i + 1]
        d = hr.autonext_distance_m[i + 1]
        legs.append(LegReport(
            index=i + 1, name=w.name, type=w.type.value, duration_s=float(hr.durations[i]),
            active=hr.active[i], max_speed=float(vmax[i]), speed_limit=float(vl[i]), max_acc=float(amax[i]),
            max_jerk=float(jmax[i]), corridor_excursion_m=float(hr.corridor_excursion_m[i]),
            autonext_distance_m=float(d) if (w.type is WaypointType.AUTONEXT and i + 1 < N) else None))
    vp = hr.knot_states[:, 0].copy()
    vp.setflags(write=False)
    return PlanResult(plan=plan, trajectory=traj, legs=tuple(legs), validation_positions=vp,
                      compute_s=time.perf_counter() - t0, qp_solves=qp_solves,
                      corridor_excursion_m=float(np.max(hr.corridor_excursion_m)),
                      horizon=None if whole else int(nh), camera_replans=replans)
