"""Times of flight (2): limits in continuous time, active constraints, known answers, pre-processing."""
import math

import numpy as np
import pytest

from longtake.planning import plan_trajectory
from longtake.planning.flight_plan import AngleBehaviour, FlightPlan, Limits, Waypoint
from longtake.planning.min_jerk import problem_from_plan
from longtake.planning.preprocess import clamp_leg_speeds
from longtake.planning.times_of_flight import SearchSettings, optimise_times_of_flight

LIMIT_REL = 1e-6  # limits hold in continuous time up to this relative tolerance (exact maxima)


def _plan(points, types, *, speeds=4.0, radius=2.0, corridor=None, limits=Limits(), wind=(0, 0, 0)):
    speeds = np.broadcast_to(speeds, (len(points) - 1,))
    wps = [Waypoint("W0", points[0])]
    for i, (p, t) in enumerate(zip(points[1:], types), start=1):
        wps.append(Waypoint(f"W{i}", p, t, radius=radius if t == "autonext" else None, speed=float(speeds[i - 1]),
                            corridor=corridor))
    return FlightPlan(tuple(wps), limits=limits, wind=np.array(wind, float))


OUTDOOR = dict(points=[[0, 0, 2], [15, 0, 4], [25, 5, 5], [30, 20, 5], [20, 30, 3]],
               types=["autonext", "autonext", "lock", "stop"], speeds=[5.0, 4.0, 3.0, 3.0], corridor=3.0)


def test_clamp_leg_speeds_known_answers():
    lim = Limits(speed_max=5.0, climb_max=1.0, descent_max=0.5)
    plan = _plan([[0, 0, 0], [10, 0, 0], [10, 0, 10], [10, 0, 0], [13, 4, 5]], ["lock"] * 3 + ["stop"],
                 speeds=[8.0, 3.0, 3.0, 3.0], limits=lim)
    v = clamp_leg_speeds(plan)
    assert v[0] == pytest.approx(5.0)   # horizontal: lateral bound
    assert v[1] == pytest.approx(1.0)   # straight up: climb bound
    assert v[2] == pytest.approx(0.5)   # straight down: descent bound
    u = np.array([3, 4, 5]) / math.sqrt(50)
    assert v[3] == pytest.approx(min(3.0, 1.0 / u[2], 5.0 / math.hypot(u[0], u[1])))


def test_single_leg_speed_bound_gives_the_scaling_law_answer():
    # rest to rest, only the speed binds: peak speed of the classic min jerk is 1.875 L / T
    lim = Limits(acc_max=100.0, jerk_max=1000.0, drag=0.0, speed_max=8.0)
    plan = _plan([[0, 0, 5], [12, 0, 5]], ["stop"], speeds=[3.0], limits=lim)
    tof = optimise_times_of_flight(problem_from_plan(plan), clamp_leg_speeds(plan), lim)
    assert tof.active == (("speed",),)
    assert tof.durations[0] == pytest.approx(1.875 * 12 / 3.0, rel=0.01)
    assert tof.durations[0] >= 1.875 * 12 / 3.0 * (1 - 1e-9)   # feasible side


def test_single_leg_jerk_bound_known_answer():
    # peak jerk of the rest-to-rest min jerk is 60 L / T^3 (at both ends)
    lim = Limits(acc_max=100.0, jerk_max=2.0, drag=0.0, speed_max=50.0)
    plan = _plan([[0, 0, 5], [10, 0, 5]], ["stop"], speeds=[50.0], limits=lim)
    tof = optimise_times_of_flight(problem_from_plan(plan), clamp_leg_speeds(plan), lim)
    assert "jerk" in tof.active[0]
    assert tof.durations[0] == pytest.approx((60 * 10 / 2.0) ** (1 / 3), rel=0.01)


@pytest.mark.parametrize("wind", [(0.0, 0.0, 0.0), (2.0, -1.0, 0.0)])
def test_every_limit_holds_in_continuous_time_and_every_leg_is_active(wind):
    plan = _plan(**OUTDOOR, wind=wind)
    res = plan_trajectory(plan, horizon=None, camera_min_durations=np.zeros(plan.n_legs))
    tr = res.trajectory
    lim = plan.limits
    vmax = tr.speed_maxima().values          # PiecewisePolynomial's own exact maxima
    amax = tr.acceleration_maxima(lim.drag, plan.wind).values
    jmax = tr.jerk_maxima().values
    vlim = clamp_leg_speeds(plan)
    assert np.all(vmax <= vlim * (1 + LIMIT_REL))
    assert np.all(amax <= lim.acc_max * (1 + LIMIT_REL))
    assert np.all(jmax <= lim.jerk_max * (1 + LIMIT_REL))
    assert res.max_acc == pytest.approx(amax.max(), rel=1e-9)
    for leg in res.legs:
        assert leg.active, f"leg {leg.index} has no active constraint"
        own = [a for a in leg.active if "@" not in a]
        # an own constraint named active is within 1 % of its bound
        for a in own:
            value = {"speed": leg.max_speed / leg.speed_limit, "acc": leg.max_acc / lim.acc_max,
                     "jerk": leg.max_jerk / lim.jerk_max}.get(a)
            if value is not None:
                assert value >= 0.99 - 1e-9


def test_every_leg_active_through_blocking_is_real():
    # a leg named as blocked by another leg's constraint cannot shrink by 1 % without violating
    plan = _plan(**OUTDOOR)
    pr = problem_from_plan(plan)
    vl = clamp_leg_speeds(plan)
    tof = optimise_times_of_flight(pr, vl, plan.limits)
    from longtake.planning.min_jerk import MinJerkSolver
    from longtake.planning.times_of_flight import constraint_ratios
    for s, act in enumerate(tof.active):
        assert act
        if all("@" in a for a in act):
            d = np.array(tof.durations)
            d[s] *= 0.99
            r = constraint_ratios(MinJerkSolver(pr).solve(d), vl, plan.limits)
            assert np.max(r) > 1.0


def test_panorama_lower_bound_from_camera_rate():
    # the paper: a 120 deg heading panorama at 5 deg/s between close waypoints takes >= 24 s
    lim = Limits(camera_rate_max=math.radians(5.0))
    ramp = AngleBehaviour("ramp", start=0.0, end=math.radians(120.0))
    wps = (Waypoint("W0", [0, 0, 3]),
           Waypoint("W1", [1.0, 0, 3], "stop", speed=2.0, heading=ramp,
                    elevation=AngleBehaviour("constant", value=0.0)))
    plan = FlightPlan(wps, limits=lim)
    res = plan_trajectory(plan, camera_min_durations=np.array([24.0]))
    assert res.legs[0].duration_s >= 24.0 * (1 - 1e-12)
    assert res.legs[0].duration_s == pytest.approx(24.0, rel=1e-9)
    assert res.legs[0].active == ("camera_rate",)
    # and through the camera-reference module's own bound
    from longtake.planning.camera import leg_min_durations

    assert leg_min_durations(plan)[0] == pytest.approx(24.0, rel=1e-9)
    res2 = plan_trajectory(plan)
    assert res2.legs[0].duration_s >= 24.0 * (1 - 1e-12)


def test_deterministic():
    plan = _plan(**OUTDOOR)
    a = plan_trajectory(plan, camera_min_durations=np.zeros(4))
    b = plan_trajectory(plan, camera_min_durations=np.zeros(4))
    np.testing.assert_array_equal(a.trajectory.coefficients, b.trajectory.coefficients)


def test_infeasible_wind_is_a_plan_error():
    from longtake.planning.flight_plan import PlanError
    plan = _plan(**OUTDOOR, wind=(13.0, 0.0, 0.0))  # drag 0.25 * 13 > acc_max 3
    with pytest.raises(PlanError, match="wind"):
        plan_trajectory(plan, camera_min_durations=np.zeros(4))


def test_stop_separated_blocks_and_cached_ratios_equal_a_fresh_computation():
    # an interior stop splits QP (1) into independent blocks; changing the second block's
    # durations leaves the first block's segments bit-identical, and the cached maxima equal
    # the fresh ones exactly
    from longtake.planning.min_jerk import MinJerkSolver
    from longtake.planning.times_of_flight import constraint_ratios
    pts = [[0, 0, 2], [10, 2, 3], [18, 10, 4], [20, 20, 5], [10, 26, 4], [0, 24, 2]]
    plan = _plan(pts, ["autonext", "stop", "lock", "autonext", "stop"], radius=0.5)
    pr = problem_from_plan(plan)
    vl = clamp_leg_speeds(plan)
    solver = MinJerkSolver(pr)
    cache: dict = {}
    T1 = np.array([4.0, 3.5, 3.0, 4.0, 3.5])
    T2 = T1 * np.array([1, 1, 0.8, 1.1, 0.9])
    a = solver.solve(T1)
    constraint_ratios(a, vl, plan.limits, cache=cache)
    b = solver.solve(T2)
    np.testing.assert_array_equal(a.trajectory.coefficients[:2], b.trajectory.coefficients[:2])
    assert b.solves >= 1
    r_cached = constraint_ratios(b, vl, plan.limits, cache=cache)
    np.testing.assert_array_equal(r_cached, constraint_ratios(b, vl, plan.limits))
    # the blocks' solution equals the one-piece solution of the same QP (no corridors, so no
    # checkpoint sets that depend on the history of the solver)
    ref = MinJerkSolver(pr, split_at_stops=False)  # the undivided path (same QP)
    assert ref.n_blocks == 2
    c = ref.solve(T2)
    np.testing.assert_allclose(b.knot_states, c.knot_states, rtol=0, atol=1e-8)
    assert b.cost == pytest.approx(c.cost, rel=1e-9)


# ---- vertical speed bounds (climb_max / descent_max) in continuous time -------------------------

SCENARIO_DIR = __import__("pathlib").Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module")
def planned_scenarios():
    from longtake.scenario import load_scenario
    out = {}
    for path in sorted(SCENARIO_DIR.glob("*.yaml")):
        plan = load_scenario(path).plan
        out[path.stem] = (plan, plan_trajectory(plan))
    return out


def _random_vertical_plan(n_legs, seed):
    # steep climbs and dives between lock / autonext waypoints: the curve's v_z overshoots the leg's.
    # The walk is raised so that its lowest waypoint is 2 m up (it went to 4.7 m below the ground,
    # which the planner now refuses; the shape, and so what the test checks, is the same)
    rng = np.random.default_rng(seed)
    P = [np.array([0.0, 0.0, 10.0])]
    types = []
    for i in range(n_legs):
        step = rng.uniform(-1, 1, 3) * np.array([12.0, 12.0, 10.0])
        P.append(P[-1] + step)
        types.append("stop" if i == n_legs - 1 else str(rng.choice(["lock", "autonext"])))
    P = np.array(P)
    P[:, 2] += max(0.0, 2.0 - P[:, 2].min())
    lim = Limits(climb_max=float(rng.uniform(0.8, 2.0)), descent_max=float(rng.uniform(0.6, 1.5)))
    return _plan(P, types, speeds=rng.uniform(3.0, 8.0, n_legs), limits=lim)


def _assert_vertical_bounds(plan, res):
    vz_max, vz_min = res.trajectory.axis_extrema(1, 2)
    assert np.max(vz_max) <= plan.limits.climb_max * (1 + LIMIT_REL)
    assert -np.min(vz_min) <= plan.limits.descent_max * (1 + LIMIT_REL)


def test_vertical_speed_bounds_hold_on_every_scenario(planned_scenarios):
    assert planned_scenarios
    for plan, res in planned_scenarios.values():
        _assert_vertical_bounds(plan, res)


@pytest.mark.parametrize("seed", range(4))
def test_vertical_speed_bounds_hold_on_random_plans(seed):
    plan = _random_vertical_plan(6, seed)
    for horizon in (None, 2):
        res = plan_trajectory(plan, horizon=horizon, camera_min_durations=np.zeros(plan.n_legs))
        _assert_vertical_bounds(plan, res)
    # the bounds bite: at least one leg is limited by its vertical speed
    assert any(("climb" in leg.active or "descent" in leg.active) for leg in res.legs)


def test_camera_rate_verified_on_every_scenario(planned_scenarios):
    # the straight-line camera bounds are verified on the actual references and re-planned
    from longtake.planning.camera import camera_reference, max_rates
    from longtake.planning.planner import CAMERA_RATE_SLACK
    for name, (plan, res) in planned_scenarios.items():
        rates = max_rates(camera_reference(plan, res.trajectory))
        assert np.max(rates) <= plan.limits.camera_rate_max * (1 + CAMERA_RATE_SLACK), name
        if res.camera_replans:
            assert any("camera_rate" in leg.active for leg in res.legs), name


def test_knot_speed_cuts_hold_the_bound_exactly_and_a_slow_leg_between_fast_ones_is_not_stretched():
    # a slow leg (1.5 m/s) between two fast ones (6 m/s), lock waypoints: QP (1) alone would pick
    # knot speeds near the fast legs' and (2) could only answer by stretching the slow leg
    lim = Limits(acc_max=3.0, jerk_max=4.0, drag=0.25, speed_max=8.0)
    pts = [[0, 0, 5], [30, 0, 5], [42, 0, 5], [72, 0, 5]]
    plan = _plan(pts, ["lock", "lock", "stop"], speeds=[6.0, 1.5, 6.0], limits=lim)
    vl = clamp_leg_speeds(plan)
    pr = problem_from_plan(plan, speed_limits=vl)
    assert np.allclose(pr.knot_speed_max, [np.nan, 1.5, 1.5, np.nan], equal_nan=True)
    tof = optimise_times_of_flight(pr, vl, lim)
    ks = np.linalg.norm(tof.solution.knot_states[:, 1], axis=1)
    assert np.all(ks[1:3] <= 1.5 * (1 + 1e-9))              # the cuts hold the knot speeds exactly
    assert np.all(tof.ratios <= 1.0 + LIMIT_REL)            # every limit in continuous time
    # the slow leg: 12 m at 1.5 m/s is 8 s at its bound; min jerk carries the fast legs' knot
    # accelerations into it (a speed bulge), so it takes longer, but stays within 60 % of that
    # (measured 12.5 s, its speed active)
    assert 12 / 1.5 <= tof.durations[1] <= 1.6 * 12 / 1.5 and "speed" in tof.active[1]
    # without the knot bounds (2) stretched every leg: 91 s in all against 29 s (measured)
    tof0 = optimise_times_of_flight(problem_from_plan(plan), vl, lim)
    assert tof0.total_s > 2.5 * tof.total_s and tof0.durations[1] > 2.5 * tof.durations[1]


def test_whole_plan_parts_between_stops_are_independent():
    # an interior stop separates (1) and (2): the whole plan equals its two parts planned alone
    lim = Limits()
    pts = [[0, 0, 3], [12, 2, 4], [20, 10, 5], [28, 4, 5], [40, 0, 4], [48, 8, 3]]
    types = ["autonext", "lock", "stop", "autonext", "stop"]
    plan = _plan(pts, types, speeds=[5.0, 3.0, 6.0, 4.0, 5.0], limits=lim)
    whole = plan_trajectory(plan, horizon=None, camera_min_durations=np.zeros(5))
    first = plan_trajectory(_plan(pts[:4], types[:3], speeds=[5.0, 3.0, 6.0], limits=lim), horizon=None,
                            camera_min_durations=np.zeros(3))
    second = plan_trajectory(_plan(pts[3:], types[3:], speeds=[4.0, 5.0], limits=lim), horizon=None,
                             camera_min_durations=np.zeros(2))
    d = np.array([leg.duration_s for leg in whole.legs])
    assert np.allclose(d[:3], [leg.duration_s for leg in first.legs], rtol=1e-9)
    assert np.allclose(d[3:], [leg.duration_s for leg in second.legs], rtol=1e-9)
    for leg in whole.legs:   # no leg is held by a constraint of the other part
        held = [int(a.split("@leg")[1]) for a in leg.active if "@leg" in a]
        assert all((k <= 3) == (leg.index <= 3) for k in held), (leg.index, leg.active)


def _zigzag(n_legs, stops, *, seed=3, corridor=4.0, wind=(0, 0, 0)):
    """A seeded zig-zag of ``n_legs`` legs (5-20 m, speeds 2-7 m/s), stops at ``stops``, else
    alternating autonext / lock, a corridor on every leg; from 8 m up, so that the walk's +-1.5 m
    steps stay above the ground (from 5 m, seed 27 went to 0.78 m below it)."""
    rng = np.random.default_rng(seed)
    p = [np.array([0.0, 0.0, 8.0])]
    heading = 0.0
    for _ in range(n_legs):
        heading += rng.uniform(-1.8, 1.8)
        L = rng.uniform(5.0, 20.0)
        p.append(p[-1] + [L * math.cos(heading), L * math.sin(heading), rng.uniform(-1.5, 1.5)])
    types = ["stop" if i in stops or i == n_legs else ("autonext" if i % 2 else "lock") for i in range(1, n_legs + 1)]
    return _plan([list(q) for q in p], types, speeds=rng.uniform(2.0, 7.0, n_legs), radius=1.5, corridor=corridor,
                 wind=wind)


@pytest.mark.parametrize("wind,restart", [((0, 0, 0), 0.0), ((3.0, -1.5, 0.0), 0.0), ((0, 0, 0), 2.0)])
def test_lockstep_parts_equal_each_part_planned_alone(wind, restart):
    # the whole plan's parts advance in lockstep, one QP (1) of the whole plan per round: each
    # part's result is the one its own search gets alone (same steps, same answers), and the
    # rounds number the longest part's evaluations, not their sum
    from longtake.planning.min_jerk import MinJerkSolver
    from longtake.planning.times_of_flight_parts import optimise_times_of_flight_parts

    plan = _zigzag(16, stops={5, 11}, wind=wind)
    vl = clamp_leg_speeds(plan)
    pr = problem_from_plan(plan, speed_limits=vl)
    parts = [(0, 5), (5, 11), (11, 16)]
    solver = MinJerkSolver(pr, split_at_stops=False)
    assert solver.n_blocks == 3
    calls = []
    solve = solver.solve
    solver.solve = lambda T: calls.append(1) or solve(T)
    tofs = optimise_times_of_flight_parts(pr, parts, vl, plan.limits, wind=plan.wind, solver=solver,
                                          settings=SearchSettings(restart_factor=restart))
    for (a, b), tof in zip(parts, tofs):
        alone = optimise_times_of_flight(problem_from_plan(plan, a, b, speed_limits=vl[a:b]), vl[a:b], plan.limits,
                                         wind=plan.wind, settings=SearchSettings(restart_factor=restart))
        np.testing.assert_allclose(tof.durations, alone.durations, rtol=1e-7)
        assert tof.active == alone.active and tof.iterations == alone.iterations
        np.testing.assert_allclose(tof.solution.knot_states, alone.solution.knot_states, rtol=0, atol=1e-6)
        assert np.all(tof.ratios <= 1.0 + LIMIT_REL)
        assert tof.solution.max_corridor_excursion_m <= 1e-6
        assert tof.solution.cost == pytest.approx(tof.solution.trajectory.jerk_cost(), rel=1e-12)
    its = [t.iterations for t in tofs]
    assert len(calls) == max(its) < sum(its)
    # plan_trajectory takes this path for a whole plan of more than 12 legs
    res = plan_trajectory(plan, horizon=None, camera_min_durations=np.zeros(16), restarts=restart > 0)
    np.testing.assert_allclose([leg.duration_s for leg in res.legs], np.concatenate([t.durations for t in tofs]),
                               rtol=1e-7)


def test_lockstep_parts_reject_bad_part_boundaries():
    from longtake.planning.flight_plan import PlanError
    from longtake.planning.times_of_flight_parts import optimise_times_of_flight_parts

    plan = _zigzag(8, stops={4})
    vl = clamp_leg_speeds(plan)
    pr = problem_from_plan(plan, speed_limits=vl)
    with pytest.raises(PlanError, match="not a stop"):
        optimise_times_of_flight_parts(pr, [(0, 3), (3, 8)], vl, plan.limits)
    with pytest.raises(PlanError, match="cover"):
        optimise_times_of_flight_parts(pr, [(0, 4), (5, 8)], vl, plan.limits)


def test_restart_with_long_legs_back_at_their_guess_shortens_the_flight():
    # (2) is not convex: where the first search leaves a leg over twice its first guess, a second
    # search starts from the first result with those legs back at their guess, and the shorter
    # result is kept (this plan: 61.7 s -> 55.9 s, measured); it is as valid as the first
    # (limits, labels)
    from longtake.planning.times_of_flight import RESTART_FACTOR, first_guess

    plan = _zigzag(10, stops=set(), seed=27, corridor=None)
    vl = clamp_leg_speeds(plan)
    pr = problem_from_plan(plan, speed_limits=vl)
    first = optimise_times_of_flight(pr, vl, plan.limits)
    g = first_guess(np.linalg.norm(np.diff(plan.positions, axis=0), axis=1), vl, plan.limits)
    assert np.any(first.durations > RESTART_FACTOR * g)  # the case the restart is for
    both = optimise_times_of_flight(pr, vl, plan.limits, settings=SearchSettings(restart_factor=RESTART_FACTOR))
    assert both.total_s < 0.95 * first.total_s
    assert both.iterations > first.iterations  # the second search's evaluations are counted too
    assert np.all(both.ratios <= 1.0 + LIMIT_REL) and all(both.active)
    # no restart where no leg is that long: the same result, the same evaluations
    calm = _zigzag(6, stops=set(), seed=1, corridor=None)
    vc = clamp_leg_speeds(calm)
    pc = problem_from_plan(calm, speed_limits=vc)
    a = optimise_times_of_flight(pc, vc, calm.limits)
    b = optimise_times_of_flight(pc, vc, calm.limits, settings=SearchSettings(restart_factor=2.0))
    gc = first_guess(np.linalg.norm(np.diff(calm.positions, axis=0), axis=1), vc, calm.limits)
    assert np.all(a.durations <= 2.0 * gc)
    np.testing.assert_array_equal(a.durations, b.durations)
    assert a.iterations == b.iterations


def test_phase_2b_grows_only_the_neighbours_of_a_violated_leg():
    """Phase 2b of (2) on a long problem: the legs within ``reach`` of a violated leg, not the
    leg itself, slow down by the square of the factor it asks for under the scaling law
    (clipped to 1.02-1.5); nothing to grow (every neighbour at its bound) gives None."""
    from longtake.planning.times_of_flight_search import NC, leg_factor, neighbours_grown

    S = 7
    r = np.full((S, NC), 0.5)
    r[3, 0] = 1.05  # leg 3's speed: factor 1.05 / 0.996 under the law (speed ~ 1 / duration)
    rmax = r.max(axis=1)
    dt = np.arange(1.0, S + 1.0)
    k = float(leg_factor(r, 0.996)[3]) ** 2
    ident = lambda d: d  # noqa: E731 - no bounds
    np.testing.assert_allclose(neighbours_grown(dt, r, rmax, 1, ident, 0.996),
                               dt * np.array([1, 1, k, 1, k, 1, 1]), rtol=1e-15)
    np.testing.assert_allclose(neighbours_grown(dt, r, rmax, 2, ident, 0.996),
                               dt * np.array([1, k, k, 1, k, k, 1]), rtol=1e-15)
    r[3, 0] = 1.001  # a small violation still grows them by 2 %
    np.testing.assert_allclose(neighbours_grown(dt, r, r.max(axis=1), 1, ident, 0.996)[[2, 4]], dt[[2, 4]] * 1.02)
    assert neighbours_grown(dt, r, r.max(axis=1), 1, lambda d: np.minimum(d, dt), 0.996) is None


def _bench_planning():
    """bench/bench_planning.py as a module (its seeded random plans)."""
    import importlib.util
    import sys
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("bench_planning", Path(__file__).resolve().parents[1] / "bench" /
                                                  "bench_planning.py")
    bench = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_planning", bench)
    spec.loader.exec_module(bench)
    return bench


def test_a_long_all_lock_plan_is_not_stretched_for_a_slow_leg_between_fast_ones():
    """bench_planning's random all-lock plan of 100 legs (seed 7): phase 2a leaves a slow leg
    between fast ones at 1.05 of its speed bound, which no duration of its own fixes. The common
    factor that settled it stretched the whole plan, and phase 3 gave back only part of it: the
    whole plan flew 1144 s where the receding horizon N_H = 5 flies 677 s. Growing the
    neighbours first (phase 2b) gives a whole plan within 10 % of the receding horizon's, inside
    every limit."""
    bench = _bench_planning()
    fp = bench.random_plan(100, 7, mixed=False)
    whole = plan_trajectory(fp, horizon=None, camera_min_durations=np.zeros(fp.n_legs))
    receding = plan_trajectory(fp, horizon=5, camera_min_durations=np.zeros(fp.n_legs))
    assert not whole.violations and not receding.violations
    assert whole.trajectory.duration < 1.1 * receding.trajectory.duration


def test_a_long_search_stops_when_its_steps_gain_less_than_a_tenth_of_a_percent(monkeypatch):
    """Phase 3 of a long problem (> LOCAL_MIN_LEGS legs) ends after two accepted steps in a row
    that each shorten the flight by less than LONG_STOP_GAIN: fewer evaluations of (2), and a
    flight within a few of those steps of the search run to the end (a 60-leg all-lock plan:
    48 against 58 evaluations, 441.81 against 441.73 s)."""
    from longtake.planning import times_of_flight_search as tof

    bench = _bench_planning()
    fp = bench.random_plan(60, 3, mixed=False)
    short = plan_trajectory(fp, horizon=None, camera_min_durations=np.zeros(fp.n_legs))
    gain = tof.LONG_STOP_GAIN
    monkeypatch.setattr(tof, "LONG_STOP_GAIN", 0.0)
    full = plan_trajectory(fp, horizon=None, camera_min_durations=np.zeros(fp.n_legs))
    assert short.evaluations < full.evaluations
    assert full.trajectory.duration <= short.trajectory.duration < full.trajectory.duration * (1 + 4 * gain)


@pytest.mark.parametrize("field,value", [("tol", 0.0), ("tol", 1.0), ("target", 1.5), ("max_iter", -1),
                                         ("floor_s", 0.0), ("hi_factor", 0.5), ("restart_factor", -1.0),
                                         ("focus", -1)])
def test_search_settings_refuse_a_value_out_of_range_naming_the_field(field, value):
    from longtake.planning.flight_plan import PlanError

    with pytest.raises(PlanError, match=f"SearchSettings.{field} must be"):
        SearchSettings(**{field: value})
    assert SearchSettings().tol == 0.01 and SearchSettings(restart_factor=2.0).restart_factor == 2.0
