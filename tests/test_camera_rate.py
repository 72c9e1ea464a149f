"""The camera-rate limit as a constraint of (2) in every mode (issue 12): a plan written without a
warning meets every limit, exactly; the tangent heading has no jumps on steep legs; steps the plan
asks for are reported."""
from __future__ import annotations

import math

import numpy as np
import pytest

from longtake.planning import AngleBehaviour, FlightPlan, Limits, PlanError, Waypoint, plan_trajectory
from longtake.planning.camera import camera_reference, camera_steps, max_rates, plan_camera_steps
from longtake.planning.polynomial_maxima import batch_poly_max, squared_norm_coeffs
from longtake.planning.polynomial import poly_derivative

LIMIT_REL = 1e-6
MODES = ("constant", "ramp", "tangent", "poi", "smooth")


def _behaviour(rng, mode: str, axis: str) -> AngleBehaviour:
    if mode == "constant":
        return AngleBehaviour("constant", value=float(rng.uniform(-math.pi, math.pi) if axis == "heading"
                                                      else rng.uniform(-0.6, 0.2)))
    if mode == "ramp":
        end = float(rng.uniform(-math.pi, math.pi) if axis == "heading" else rng.uniform(-0.6, 0.2))
        return AngleBehaviour("ramp", end=end)
    if mode == "poi":
        return AngleBehaviour("poi", poi="p", poi_position=np.array([20.0, 15.0, 0.0]))
    if mode == "smooth":
        return AngleBehaviour("smooth", end=None if rng.uniform() < 0.5 else float(rng.uniform(-1.0, 1.0)))
    return AngleBehaviour(mode)


def random_camera_plan(seed: int, n_legs: int = 4, *, steep: bool = False) -> FlightPlan:
    """A seeded random 3-D plan whose legs take every camera mode (heading and elevation)."""
    rng = np.random.default_rng(seed)
    p = np.array([0.0, 0.0, 5.0])
    pts = [p.copy()]
    for k in range(n_legs):
        L = rng.uniform(6.0, 20.0)
        az = rng.uniform(-math.pi, math.pi)
        climb = rng.uniform(1.2, 1.5) if (steep and k % 2 == 1) else rng.uniform(-0.3, 0.3)
        q = p + L * np.array([math.cos(az) * math.cos(climb), math.sin(az) * math.cos(climb), math.sin(climb)])
        q[2] = abs(q[2] - 2.0) + 2.0
        pts.append(q)
        p = q
    types = ["stop"] + [str(rng.choice(["stop", "lock", "autonext"])) for _ in range(n_legs - 1)] + ["stop"]
    wps = [Waypoint("W0", pts[0], "stop", heading=None)]
    for i in range(1, n_legs + 1):
        hm = "tangent" if steep else str(rng.choice(MODES))
        em = str(rng.choice(MODES))
        wps.append(Waypoint(f"W{i}", pts[i], types[i], radius=1.5 if types[i] == "autonext" else None,
                            speed=float(rng.uniform(2.0, 6.0)), heading=_behaviour(rng, hm, "heading"),
                            elevation=_behaviour(rng, em, "elevation")))
    lim = Limits(camera_rate_max=math.radians(float(rng.uniform(20.0, 60.0))))
    return FlightPlan(tuple(wps), limits=lim, pois={"p": np.array([20.0, 15.0, 0.0])},
                      initial_heading=float(rng.uniform(-math.pi, math.pi)))


def _assert_meets_every_limit(plan: FlightPlan, res) -> None:
    traj, lim = res.trajectory, plan.limits
    c, T = traj.coefficients, traj.durations
    vc, ac, jc = (poly_derivative(c, k) for k in (1, 2, 3))
    ac = ac + lim.drag * vc
    for q, bound in ((vc, np.array([leg.speed_limit for leg in res.legs])), (ac, lim.acc_max), (jc, lim.jerk_max)):
        m = np.sqrt(np.maximum(batch_poly_max(squared_norm_coeffs(q), T)[0], 0.0))
        assert np.all(m <= bound * (1 + LIMIT_REL)), (m, bound)
    ref = camera_reference(plan, traj)
    exact = max_rates(ref, per_axis=True)
    assert np.all(exact <= lim.camera_rate_max * (1 + LIMIT_REL)), (np.degrees(exact), np.degrees(lim.camera_rate_max))
    # and the exact maxima are the sampled ones' upper envelope (1 kHz inside every leg)
    for i in range(plan.n_legs):
        t = np.linspace(ref.knots[i], ref.knots[i + 1], max(200, int((T[i]) * 1000)))[1:-1]
        for a, f in enumerate((ref.heading, ref.elevation)):
            sampled = float(np.max(np.abs(f(t, 1))))
            assert sampled <= exact[i, a] * (1 + 1e-7) + 1e-9 * lim.camera_rate_max  # rounding of a zero rate
            assert sampled >= exact[i, a] * (1 - 2e-3) - 1e-9


@pytest.mark.parametrize("horizon", [None, 2])
def test_a_plan_without_warning_meets_every_limit_on_random_plans_of_every_mode(horizon):
    checked, modes = 0, set()
    for seed in range(8):
        plan = random_camera_plan(seed)
        try:
            res = plan_trajectory(plan, horizon=horizon)
        except PlanError as e:  # no times of flight meet a limit: said so, naming the leg
            assert "leg " in str(e)
            continue
        assert res.violations == ()
        _assert_meets_every_limit(plan, res)
        for w in plan.waypoints[1:]:
            modes |= {w.heading.mode.value, w.elevation.mode.value}
        checked += 1
    assert checked >= 6
    assert modes == set(MODES)


def test_tangent_heading_has_no_jumps_on_steep_random_plans():
    # issue 12: the tangent heading turned 100-170 deg in one 20 ms sample where the horizontal
    # speed was 0.1-0.4 m/s on steep legs; it is now blended and within the limit, at 50 Hz and
    # in continuous time
    checked = 0
    for seed in range(6):
        plan = random_camera_plan(100 + seed, n_legs=4, steep=True)
        res = plan_trajectory(plan, horizon=None)
        assert res.violations == ()
        ref = camera_reference(plan, res.trajectory)
        lim = plan.limits.camera_rate_max
        for i in range(plan.n_legs):
            t = np.arange(ref.knots[i], ref.knots[i + 1], 0.02)[1:]
            if t.size < 2:
                continue
            assert np.max(np.abs(np.diff(ref.heading(t)))) <= lim * 0.02 * (1 + LIMIT_REL) + 1e-12
        steep = any(abs(b[2] - a[2]) > 2.0 * np.hypot(*(b[:2] - a[:2])) for a, b in zip(plan.positions, plan.positions[1:]))
        assert steep
        _assert_meets_every_limit(plan, res)
        checked += 1
    assert checked == 6


def _plan_two(h1, h2, kind="lock"):
    wps = (Waypoint("W0", [0, 0, 3], heading=None),
           Waypoint("W1", [10, 0, 3], kind, speed=3.0, heading=h1, elevation=AngleBehaviour("constant", value=0.0)),
           Waypoint("W2", [20, 5, 3], "stop", speed=3.0, heading=h2, elevation=AngleBehaviour("constant", value=0.0)))
    return FlightPlan(wps)


def test_steps_the_plan_asks_for_are_found_before_and_after_planning():
    plan = _plan_two(AngleBehaviour("constant", value=0.0), AngleBehaviour("constant", value=math.radians(90)))
    before = plan_camera_steps(plan)
    assert [(s.name, s.axis) for s in before] == [("W1", "heading")]
    assert before[0].jump == pytest.approx(math.radians(90))
    assert "smooth" in before[0].line() and "W1" in before[0].line()
    res = plan_trajectory(plan)
    after = camera_steps(plan, camera_reference(plan, res.trajectory))
    assert [(s.name, s.axis) for s in after] == [("W1", "heading")]
    assert res.camera_steps == tuple(after)
    # a smooth leg instead: no step
    smooth = _plan_two(AngleBehaviour("constant", value=0.0), AngleBehaviour("smooth", end=math.radians(90)))
    assert plan_camera_steps(smooth) == []
    assert plan_trajectory(smooth).camera_steps == ()


def test_no_times_of_flight_names_the_leg_and_allow_violations_plans_anyway():
    # a 90 deg tangent turn at a lock corner at 0.2 deg/s: with no re-plan rounds, the search
    # of (2) (each leg capped at 60 first guesses) finds no point, nor do the lower bounds alone
    lim = Limits(camera_rate_max=math.radians(0.2))
    t = AngleBehaviour("tangent")
    wps = (Waypoint("W0", [0, 0, 3], heading=None), Waypoint("W1", [100, 0, 3], "lock", speed=8.0, heading=t),
           Waypoint("W2", [100, 100, 3], "stop", speed=8.0, heading=t))
    plan = FlightPlan(wps, limits=lim)
    with pytest.raises(PlanError, match=r"the camera turns at .* camera_rate_max 0.2 deg/s") as err:
        plan_trajectory(plan, camera_rounds=0)
    assert err.value.leg in (0, 1)  # the glue names it as the user counts it (leg 2 (W1 -> W2))
    res = plan_trajectory(plan, camera_rounds=0, allow_violations=True)
    assert len(res.violations) == 1 and "camera_rate_max" in res.violations[0]


def test_window_ratios_skip_only_axes_that_do_not_move():
    # a window of smooth legs without targets from rest eases to rest at the same angle: rate 0,
    # not built; with a start rate it moves, and the ratio is the window reference's exact one
    from types import SimpleNamespace

    from longtake.planning.camera import camera_ratio_function, joint_max_rates
    from longtake.planning.camera import window_reference

    plan = random_camera_plan(3)
    plan = FlightPlan(tuple(w if i == 0 else Waypoint(w.name, w.position, w.type, radius=w.radius, speed=w.speed)
                            for i, w in enumerate(plan.waypoints)), limits=plan.limits)
    res = plan_trajectory(plan, horizon=None)
    sol = SimpleNamespace(trajectory=res.trajectory)
    assert np.all(camera_ratio_function(plan)(sol) == 0.0)
    start = {"heading": (0.3, 0.2, 0.0), "elevation": (0.0, 0.0, 0.0)}
    moving = camera_ratio_function(plan, 0, start)(sol)
    assert np.all(moving > 0.0)
    want = joint_max_rates(window_reference(plan, res.trajectory, 0, start)) / plan.limits.camera_rate_max
    np.testing.assert_allclose(moving, want, rtol=1e-12)
    # told the window's size, the still window has no constraint at all (None), the moving one
    # the same function
    S = res.trajectory.n_segments
    assert camera_ratio_function(plan, legs=S) is None
    np.testing.assert_array_equal(camera_ratio_function(plan, 0, start, legs=S)(sol), moving)
