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

from .flight_plan import TRAJECTORY_CLEARANCE_M, FlightPlan, PlanError, WaypointType
from .polynomial import PiecewisePolynomial, poly_derivative
from .polynomial_maxima import batch_poly_max, squared_norm_coeffs
from .preprocess import clamp_leg_speeds
from .receding_horizon import plan_receding_horizon

__all__ = ["LegReport", "PlanResult", "plan_trajectory", "horizon_plan_result", "CAMERA_RATE_SLACK"]

CAMERA_RATE_SLACK = 1e-6  # the verified camera rate may exceed camera_rate_max by this fraction (rounding)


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
    violations: the limits the plan breaks, one line each (only with ``allow_violations``;
    empty: every limit is met).  camera_steps: ``camera.CameraStep`` where the plan asks
    for a jump of the camera reference between legs.  window_compute_s: the planning time of
    each receding window (of the kept pass) [s] (a whole plan in lockstep: one entry).
    evaluations: the points of (2) evaluated (one QP (1) solve and its exact maxima each) by
    every pass; windows: the windows (or, in lockstep, the stop-to-stop parts) of the kept pass.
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
    violations: tuple[str, ...] = ()
    camera_steps: tuple = ()
    window_compute_s: tuple[float, ...] = ()
    evaluations: int = 0
    windows: int = 0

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
    camera: bool = True,
    allow_violations: bool = False,
) -> PlanResult:
    """Plan ``plan`` (Sec. III).

    horizon: N_H; ``...`` (default) takes ``plan.horizon``; None plans the whole plan at once (as
    does a plan of fewer than N_H + 2 waypoints).  camera_min_durations: (N,) camera-rate lower
    bounds per leg [s]; None computes them with ``camera.leg_min_durations(plan)``.
    online / margin_s: bound each window's first piece below by the planning time + margin [s].
    restarts: a second start of (2) where the first leaves a leg far longer than its first
    guess (``plan_receding_horizon``): shorter flights for more planning time.
    progress: called with (legs planned, N, pass) as the planning goes; pass 0 is the first
    plan, pass k the k-th camera-rate re-plan.
    camera: the camera-rate limit as a constraint of (2) in every mode, exact in continuous
    time on the reference the camera will follow (False: the lower bounds only, the paper's).

    Afterwards the camera reference is built on the planned trajectory and every leg's largest
    rate is computed exactly (``camera.max_rates``). A receding window evaluates a smooth
    transition running past its end as easing to rest there, so a leg may still exceed the
    limit (by more than ``CAMERA_RATE_SLACK``): its lower bound is raised to
    ``duration * rate / limit * 1.02`` and the plan re-planned, at most ``camera_rounds`` rounds
    (None: 4), the plan with the lowest rate kept. Where no times of flight meet a limit (the
    search finds no feasible point, or the rounds leave the camera rate above its bound), a
    :class:`PlanError` names the leg and the limit; with ``allow_violations`` the plan is
    returned anyway and ``PlanResult.violations`` says what it breaks. Where the search with
    the camera constraint finds no point (it caps each leg at ``CAMERA_HI_FACTOR`` first
    guesses), the plan is made with the lower bounds and their rounds alone, and the exact check
    decides.
    """
    from .camera import camera_reference, leg_min_durations, max_rates
    from .times_of_flight import TimesOfFlightInfeasible

    t0 = time.perf_counter()
    N = plan.n_legs
    nh = plan.horizon if horizon is ... else horizon
    if camera_min_durations is None:
        cam = np.asarray(leg_min_durations(plan), dtype=float)
    else:
        cam = np.asarray(camera_min_durations, dtype=float)
    if cam.shape != (N,) or not np.all(np.isfinite(cam)) or np.any(cam < 0):
        raise PlanError(f"camera_min_durations must be {N} finite values >= 0 [s], got {cam}")
    vl = clamp_leg_speeds(plan)

    def run(bounds, k, with_camera=camera):
        return plan_receding_horizon(plan, nh, vl, bounds, online=online, margin_s=margin_s, restarts=restarts,
                                     progress=_pass_progress(progress, N, k), camera=with_camera)

    use_camera = camera
    try:
        hr = run(cam, 0)
    except TimesOfFlightInfeasible as e:
        if not (camera and e.constraint == "camera_rate"):
            raise
        # the search of (2) caps a leg's duration (CAMERA_HI_FACTOR first guesses): plan with the
        # lower bounds alone, raised by the rounds below, and let the exact check decide
        use_camera = False
        hr = run(cam, 0, with_camera=False)
    qp_solves = hr.qp_solves
    evaluations = hr.iterations
    rounds = 4 if camera_rounds is None else int(camera_rounds)
    replans = 0
    lim_rate = plan.limits.camera_rate_max
    best = None  # (largest rate excess, plan, replans): the plan kept if the re-plans stop helping
    while True:
        rates = np.asarray(max_rates(camera_reference(plan, hr.trajectory)), dtype=float)
        over = rates > lim_rate * (1.0 + CAMERA_RATE_SLACK)
        excess = float(np.max(rates)) / lim_rate
        if best is not None and excess > best[0] * (1.0 - 1e-3):
            # stretching did not lower the rate: keep the best plan found
            hr, replans, rates = best[1], best[2], best[3]
            break
        best = (excess, hr, replans, rates)
        if not np.any(over) or replans >= rounds:
            break
        # the rate scales about as 1 / duration: stretch the offending legs, a little beyond
        cam = np.where(over, np.maximum(cam, hr.durations * rates / lim_rate * 1.02), cam)
        try:
            hr = run(cam, replans + 1, with_camera=use_camera)
        except PlanError:
            hr, rates = best[1], best[3]  # the stretched bounds have no feasible times of flight
            break
        qp_solves += hr.qp_solves
        evaluations += hr.iterations
        replans += 1

    violations = _limit_violations(plan, hr, rates, allow_violations)
    whole = nh is None or N + 1 < int(nh) + 2
    return horizon_plan_result(plan, hr, compute_s=time.perf_counter() - t0, qp_solves=qp_solves,
                               horizon=None if whole else int(nh), camera_replans=replans,
                               violations=tuple(violations), evaluations=evaluations)


def _limit_violations(plan: FlightPlan, hr, rates: np.ndarray, allow_violations: bool) -> list[str]:
    """The limits the planned ``hr`` breaks, checked exactly on what is returned: the camera rate
    (``rates``, each leg's largest), the corridors and the ground. The worst leg of a broken
    limit raises :class:`PlanError` naming it, or, with ``allow_violations``, gives a line of
    the returned list."""
    from .ground import GROUND_TOL_M, plan_floors
    from .receding_horizon import leg_label
    from .times_of_flight import CORRIDOR_TOL_M

    violations: list[str] = []
    lim_rate = plan.limits.camera_rate_max

    def broken(values: np.ndarray, bound: float, what, why: str, fix: str) -> None:
        """Legs whose ``values`` exceed ``bound``: PlanError naming the worst (``what(k)``, how
        many more, ``why``), or, with ``allow_violations``, a line in ``violations``."""
        over = np.flatnonzero(values > bound)
        if not over.size:
            return
        k = int(over[np.argmax(values[over])])
        msg = what(k) + (f" (and {over.size - 1} more legs)" if over.size > 1 else "") + why
        if not allow_violations:
            raise PlanError(f"{msg}; {fix} (--allow-violations writes the plan anyway)", leg=k)
        violations.append(f"{leg_label(plan, k)}: {msg}")

    broken(rates, lim_rate * (1.0 + CAMERA_RATE_SLACK),
           lambda k: f"the camera turns at {np.degrees(rates[k]):.1f} deg/s, above camera_rate_max "
                     f"{np.degrees(lim_rate):g} deg/s", ", and no times of flight lower it",
           "`smooth` camera modes turn more slowly")
    # the corridor is a constraint of (2) (times_of_flight.CORRIDOR_TOL_M): every piece kept meets
    # it; checked here on what is returned all the same, as the camera rate is
    exc = np.asarray(hr.corridor_excursion_m, dtype=float)
    broken(exc, CORRIDOR_TOL_M,
           lambda k: f"the trajectory leaves its corridor by {exc[k]:.3f} m", ", and no times of flight keep it in",
           "widen the corridor or lower the reference speeds")
    # the ground likewise (QP (1)'s ground cuts, a constraint of (2): ground.GROUND_TOL_M): the
    # exact minimum of z(t) on every leg against its floor (ground.leg_floors)
    floors = plan_floors(plan)
    zmin = -batch_poly_max(-hr.trajectory.coefficients[:, 2], hr.trajectory.durations, screen=False)[0]
    broken(floors - zmin, GROUND_TOL_M,
           lambda k: f"the trajectory comes down to z = {zmin[k]:.4g} m, {floors[k] - zmin[k]:.3g} m below the leg's "
                     f"floor of {floors[k]:.3g} m (the lower of {TRAJECTORY_CLEARANCE_M:g} m above the ground and its "
                     f"waypoints' heights)",
           ", and no times of flight keep it above", "raise the waypoints near the ground or lower the reference speeds")
    return violations


def horizon_plan_result(plan: FlightPlan, hr, *, compute_s: float, qp_solves: int, horizon: int | None,
                        camera_replans: int = 0, violations: tuple[str, ...] = (),
                        evaluations: int | None = None) -> PlanResult:
    """The :class:`PlanResult` of a receding-horizon result ``hr`` (``HorizonResult``: the plan's
    or, online, the kept pieces of the windows planned in flight): per leg its exact maxima
    against the limits, and the camera steps of Sec. II's references on its trajectory.
    evaluations: the points of (2) evaluated over every pass (None: ``hr``'s own)."""
    from .camera import camera_reference, camera_steps

    N = plan.n_legs
    vl = clamp_leg_speeds(plan)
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
                      compute_s=float(compute_s), qp_solves=int(qp_solves),
                      corridor_excursion_m=float(np.max(hr.corridor_excursion_m)),
                      horizon=horizon, camera_replans=camera_replans,
                      violations=tuple(violations), window_compute_s=tuple(hr.window_compute_s),
                      evaluations=int(hr.iterations if evaluations is None else evaluations),
                      windows=int(hr.windows),
                      camera_steps=tuple(camera_steps(plan, camera_reference(plan, traj))))
