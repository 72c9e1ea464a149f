"""The ground (planning/ground.py): each leg's floor, the exact minimum of z(t), QP (1)'s ground
cuts, the ground column of (2), the planner's check, and seeded random low plans kept above."""
from __future__ import annotations

import dataclasses
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from longtake.planning import FlightPlan, PlanError, Waypoint, WaypointType, plan_trajectory
from longtake.planning.min_jerk import problem as min_jerk_problem
from longtake.planning.flight_plan import TRAJECTORY_CLEARANCE_M
from longtake.planning.ground import (CUTS_PER_SEGMENT_MAX, GROUND_CUT_MARGIN_M, GROUND_CUT_TOL_M, GROUND_TOL_M,
                                      add_ground_cuts, ground_cut_levels, ground_depths, leg_floors, plan_floors)
from longtake.planning.min_jerk import MinJerkSolver, problem_from_plan
from longtake.planning.min_jerk.assembly import CORRIDOR_KEY, GROUND_KEY, SPEED_KEY, row_segments
from longtake.planning.polynomial_maxima import batch_poly_max
from longtake.planning.times_of_flight import all_ratios
from longtake.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bench_ground", ROOT / "bench" / "bench_ground.py")
bench_ground = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("bench_ground", bench_ground)
_spec.loader.exec_module(bench_ground)
low_plan = bench_ground.low_plan
LOW_PASS = Path(__file__).parent / "fixtures" / "low_pass.yaml"


def _leg_minima(traj) -> np.ndarray:
    """(S,) the exact minimum of z(t) on each segment [m] (every row by its derivative's roots)."""
    return -batch_poly_max(-traj.coefficients[:, 2], traj.durations, screen=False)[0]


def _no_floors(monkeypatch):
    """QP (1) and (2) without the ground (every leg's floor nan: no row, no column), as before."""
    monkeypatch.setattr(min_jerk_problem, "leg_floors", lambda za, zb: np.full(np.shape(za), np.nan))


def test_leg_floors_known_answers():
    c = TRAJECTORY_CLEARANCE_M
    np.testing.assert_array_equal(leg_floors([1.0, 0.1, 5.0, 0.0, 0.2], [2.0, 3.0, 0.25, 4.0, 0.1]),
                                  [c, 0.1, 0.25, 0.0, 0.1])
    plan = FlightPlan((Waypoint("W0", [0, 0, 0.1]), Waypoint("W1", [5, 0, 2.0], "lock", speed=2.0),
                       Waypoint("W2", [9, 0, 4.0], "stop", speed=2.0)))
    np.testing.assert_array_equal(plan_floors(plan), [0.1, c])
    # a start lower than its leg's floor lowers it (the start cannot move); the cut levels sit
    # GROUND_CUT_MARGIN_M above the floors, or half-way to the lowest fixed height
    pr = problem_from_plan(plan, start_state=np.array([[0, 0, 0.05], [1, 0, -1], [0, 0, 0]]))
    np.testing.assert_array_equal(pr.ground_floor_m, [0.05, c])
    np.testing.assert_allclose(ground_cut_levels(pr), [0.05, c + GROUND_CUT_MARGIN_M], rtol=0, atol=1e-15)
    pr = problem_from_plan(FlightPlan((Waypoint("W0", [0, 0, 0.3004]), Waypoint("W1", [5, 0, 2.0], "stop", speed=2.0))))
    np.testing.assert_allclose(ground_cut_levels(pr), [c + 0.0002], rtol=0, atol=1e-12)


def test_a_waypoint_below_the_ground_is_refused_and_one_on_it_is_not():
    with pytest.raises(PlanError, match=r"waypoint W1: z = -0.01 m is below the ground"):
        Waypoint("W1", [0, 0, -0.01], "lock", speed=2.0)
    assert Waypoint("W1", [0, 0, 0.0], "lock", speed=2.0).position[2] == 0.0


def test_ground_depths_are_the_exact_minima_of_z():
    # random quintics against a dense sampling: the exact depth is never below the sampled one
    # and above it by at most the sampling's second-order error; z(argmin) = floor - depth
    rng = np.random.default_rng(4)
    S = 200
    coef = rng.normal(size=(S, 3, 6)) * np.array([1.0, 1.0, 0.5, 0.2, 0.05, 0.01])
    T = rng.uniform(0.5, 4.0, S)
    floors = rng.uniform(-1.5, 1.5, S)
    floors[::9] = np.nan
    depth, tau = ground_depths(coef, T, floors)
    n = 20001
    sig = np.linspace(0.0, 1.0, n)
    tt = sig[None, :] * T[:, None]
    z = np.zeros_like(tt)
    for k in range(5, -1, -1):
        z = z * tt + coef[:, 2, k : k + 1]
    sampled = np.where(np.isfinite(floors), np.maximum(floors - z.min(axis=1), 0.0), 0.0)
    z2 = np.zeros_like(tt)  # |z''| bounds the sampling error: (dt / 2)^2 / 2 max |z''|
    for k in range(5, 1, -1):
        z2 = z2 * tt + k * (k - 1) * coef[:, 2, k : k + 1]
    err = np.max(np.abs(z2), axis=1) * (T / (n - 1)) ** 2 / 8.0
    assert np.all(depth >= sampled - 1e-12)
    assert np.all(depth <= sampled + err + 1e-12)
    hit = depth > 0
    assert 40 < hit.sum() < S - 40 and not np.any(hit & ~np.isfinite(floors))
    z_at = np.array([np.polyval(coef[s, 2, ::-1], tau[s]) for s in np.flatnonzero(hit)])
    np.testing.assert_allclose(z_at, floors[hit] - depth[hit], rtol=0, atol=1e-9)
    # only the segments asked for
    some = rng.uniform(size=S) < 0.5
    d2, _ = ground_depths(coef, T, floors, some)
    np.testing.assert_array_equal(d2, np.where(some, depth, 0.0))


def _fixture_problem():
    plan = load_scenario(LOW_PASS).plan
    pr = problem_from_plan(plan)
    T = np.linalg.norm(np.diff(plan.positions, axis=0), axis=1) / 3.0  # 3 m/s along every leg
    return plan, pr, T


def test_qp1_ground_cuts_hold_the_floor_exactly_dense_and_sparse(monkeypatch):
    # the fixture's minimum-jerk trajectory at 3 m/s dips below the ground without the rows;
    # with them every leg's exact minimum is at its floor or above, in the dense and the
    # sparse assembly alike (the same rows, the same solution), at a higher jerk cost
    plan, pr, T = _fixture_problem()
    free = MinJerkSolver(dataclasses.replace(pr, ground_floor_m=None)).solve(T)
    assert np.min(_leg_minima(free.trajectory)) < -0.1
    sols = []
    from longtake.planning.min_jerk import solver as mjs

    for dmax in (None, 0):
        with monkeypatch.context() as m:
            if dmax is not None:
                m.setattr(mjs, "DENSE_MAX_VARS", dmax)  # the sparse assembly
            solver = MinJerkSolver(pr)
        assert solver.dense == (dmax is None)
        so = solver.solve(T)
        zmin = _leg_minima(so.trajectory)
        assert np.all(zmin >= pr.ground_floor_m - GROUND_CUT_TOL_M)
        np.testing.assert_allclose(so.ground_depth_m, np.maximum(pr.ground_floor_m - zmin, 0.0), rtol=0, atol=1e-12)
        assert sum(c.size for c in solver.ground_cuts) >= 1 and solver.refused_ground_cuts == 0
        assert so.cost > free.cost
        sols.append(so)
    np.testing.assert_allclose(sols[0].knot_states, sols[1].knot_states, rtol=0, atol=1e-7)


def test_ground_cuts_are_kept_for_other_durations_and_inherited_by_the_next_window():
    plan, pr, T = _fixture_problem()
    solver = MinJerkSolver(pr)
    solver.solve(T)
    kept = [c.copy() for c in solver.ground_cuts]
    so = solver.solve(T * 0.9)  # the same rows first: the kept cuts hold for any durations
    assert all(np.array_equal(c[: k.size], k) for c, k in zip(solver.ground_cuts, kept))
    assert np.all(_leg_minima(so.trajectory) >= pr.ground_floor_m - GROUND_CUT_TOL_M)
    # a receding window (waypoints 0..5, then 1..6 from a moving start): the legs both share
    # take the previous window's cuts and its active ground rows, keys shifted to their legs
    vl = np.full(plan.n_legs, 3.0)
    a = MinJerkSolver(problem_from_plan(plan, 0, 5, speed_limits=vl[0:5]))
    sa = a.solve(T[0:5])
    t1 = 0.6 * T[0]
    start = np.stack([sa.trajectory.evaluate(t1, d) for d in range(3)])
    b = MinJerkSolver(problem_from_plan(plan, 1, 6, start_state=start, speed_limits=vl[1:6]))
    b.inherit_from(a)
    assert sum(a.ground_cuts[s_].size for s_ in range(1, 5)) > 0
    for s_ in range(4):  # b's legs 0..3 are a's legs 1..4
        same = b.problem.ground_floor_m[s_] == a.problem.ground_floor_m[s_ + 1]
        np.testing.assert_array_equal(b.ground_cuts[s_], a.ground_cuts[s_ + 1] if same else [])
    g = b._active_keys[b._active_keys >= GROUND_KEY] - GROUND_KEY
    assert all((k // 64) % 4096 < b.ground_cuts[k // (64 * 4096)].size for k in g.tolist())
    assert np.any(a._active_keys >= GROUND_KEY) and g.size > 0
    sb = b.solve(T[1:6] - np.array([t1, 0, 0, 0, 0]))
    assert np.all(_leg_minima(sb.trajectory) >= b.problem.ground_floor_m - GROUND_CUT_TOL_M)


def test_row_keys_decode_to_their_segments():
    # ball face f of knot k: k * 64 + f (segment k - 1, knot 0's the first); speed cut of knot k:
    # SPEED_KEY + k * 64 + c; corridor and ground rows: KEY + (segment * 4096 + cut) * 64 + face,
    # the ground's above every corridor key (the highest cut index included)
    keys = np.array([3 * 64 + 5, 0 * 64 + 2, SPEED_KEY + 2 * 64 + 1, CORRIDOR_KEY + (4 * 4096 + 7) * 64 + 3,
                     CORRIDOR_KEY + (9 * 4096 + 4095) * 64 + 63, GROUND_KEY + (6 * 4096 + 0) * 64,
                     GROUND_KEY + (6 * 4096 + 4095) * 64, GROUND_KEY + (0 * 4096 + 1) * 64])
    np.testing.assert_array_equal(row_segments(keys), [2, 0, 1, 4, 9, 6, 6, 0])
    assert CORRIDOR_KEY + (10**6 * 4096 + 4095) * 64 + 63 < GROUND_KEY


def test_a_segment_full_of_cuts_takes_no_more():
    # a cut's index is a field of CUTS_PER_SEGMENT_MAX values in its row key: one more ground cut
    # or corridor checkpoint on a segment would take the key of the next segment's first
    plan, pr, T = _fixture_problem()
    S = pr.n_segments
    free = MinJerkSolver(pr)._layout.red >= 0
    cuts = [np.zeros(0) for _ in range(S)]
    cuts[2] = np.linspace(0.0, 0.2, CUTS_PER_SEGMENT_MAX)
    out = add_ground_cuts(cuts, np.ones(S), 0.5 * T, T, free)
    assert 2 not in out and cuts[2].size == CUTS_PER_SEGMENT_MAX
    assert {1, 3} <= set(out) and all(cuts[s_].tolist() == [0.5] for s_ in out)
    keys = GROUND_KEY + (np.array([2, 3]) * 4096 + np.array([CUTS_PER_SEGMENT_MAX - 1, 0])) * 64
    assert row_segments(keys).tolist() == [2, 3]  # the last index a segment holds is still its own
    cplan = FlightPlan((Waypoint("W0", [0, 0, 5.0]), Waypoint("W1", [10, 0, 5.0], "lock", speed=4.0, corridor=1.0),
                        Waypoint("W2", [10, 10, 5.0], "stop", speed=4.0, corridor=1.0)))
    solver = MinJerkSolver(problem_from_plan(cplan))
    Tc = np.array([3.0, 3.0])
    so = solver.solve(Tc)
    full = np.zeros((CUTS_PER_SEGMENT_MAX, 4))
    full[:, 0] = np.linspace(0.0, 0.2, CUTS_PER_SEGMENT_MAX)
    solver.checkpoints[0] = full
    new = solver._add_corridor_cuts(so.trajectory, Tc, np.ones(2), 0.6 * Tc)
    assert [s_ for s_, _ in new] == [1] and solver.checkpoints[0].shape[0] == CUTS_PER_SEGMENT_MAX


def test_the_ground_column_of_2_is_one_plus_the_depth_beyond_its_tolerance():
    plan, pr, T = _fixture_problem()
    so = MinJerkSolver(pr).solve(T)
    S = pr.n_segments
    depth = np.zeros(S)
    depth[[1, 4]] = [0.5 * GROUND_TOL_M, 0.25]
    r = all_ratios(np.zeros((S, 6)), None, dataclasses.replace(so, ground_depth_m=depth), pr.corridor_radii)
    assert r.shape == (S, 9)
    np.testing.assert_array_equal(r[:, 8], np.where(np.arange(S) == 4, 1.25, 0.0))
    assert np.all(all_ratios(np.zeros((S, 6)), None, dataclasses.replace(so, ground_depth_m=None),
                             pr.corridor_radii)[:, 8] == 0.0)


@pytest.mark.parametrize("horizon", [None, 5])
def test_the_low_pass_fixture_stays_above_its_floors(horizon):
    # tests/fixtures/low_pass.yaml went 0.67 m below the ground whole, 0.93 m under N_H = 5
    plan = load_scenario(LOW_PASS).plan
    res = plan_trajectory(plan, horizon=horizon, camera_min_durations=np.zeros(plan.n_legs))
    zmin = _leg_minima(res.trajectory)
    assert np.all(zmin >= plan_floors(plan) - GROUND_TOL_M) and not res.violations
    assert np.min(zmin - plan_floors(plan)) < 1e-3  # the floor binds somewhere (the rows did something)


def test_without_the_ground_rows_the_fixture_goes_underground_and_the_planner_refuses_it(monkeypatch):
    # the planner's own check on what it returns (as for the corridor): with QP (1) and (2)
    # blind to the ground (the planner of before), planning stops naming the deepest leg, or
    # writes the plan with the warning under allow_violations
    _no_floors(monkeypatch)
    plan = load_scenario(LOW_PASS).plan
    with pytest.raises(PlanError, match=r"comes down to z = -0\.\d+ m, 1\.2\d m below the leg's floor of 0\.3 m") as err:
        plan_trajectory(plan, horizon=5, camera_min_durations=np.zeros(plan.n_legs))
    assert "raise the waypoints near the ground" in str(err.value) and err.value.leg is not None
    res = plan_trajectory(plan, horizon=5, camera_min_durations=np.zeros(plan.n_legs), allow_violations=True)
    zmin = _leg_minima(res.trajectory)
    assert err.value.leg == int(np.argmax(plan_floors(plan) - zmin)) and zmin.min() < -0.5
    assert len(res.violations) == 1 and res.violations[0].startswith(f"leg {err.value.leg + 1} (")


def test_a_take_off_and_a_landing_at_10_cm_keep_to_their_own_height():
    # legs from and to waypoints below the clearance may come down to them, no lower (the ground
    # cuts next to a knot at its leg's floor, without a margin, converge on the knot)
    S, L, A = WaypointType.STOP, WaypointType.LOCK, WaypointType.AUTONEXT
    plan = FlightPlan((Waypoint("W0", [0, 0, 0.1], S), Waypoint("W1", [8, 0, 0.1], L, speed=4.0),
                       Waypoint("W2", [16, 5, 2.0], L, speed=5.0), Waypoint("W3", [24, 0, 0.2], A, radius=0.5, speed=5.0),
                       Waypoint("W4", [30, 0, 0.1], L, speed=3.0), Waypoint("W5", [36, 4, 0.1], S, speed=3.0)))
    np.testing.assert_array_equal(plan_floors(plan), [0.1, 0.1, 0.2, 0.1, 0.1])
    for horizon in (None, 3):
        res = plan_trajectory(plan, horizon=horizon, camera_min_durations=np.zeros(plan.n_legs))
        assert np.all(_leg_minima(res.trajectory) >= plan_floors(plan) - GROUND_TOL_M)


@pytest.mark.parametrize("horizon,seeds", [(5, range(40)), (None, range(8)),
                                           pytest.param(None, range(40), marks=pytest.mark.slow)])
def test_random_low_plans_are_kept_above_their_floors_or_refused_naming_a_leg(horizon, seeds):
    # seeded random plans whose lowest waypoint is 0.4 m up (bench/bench_ground.py; before the
    # ground rows, 6 of 40 went below the ground under N_H = 5, down to 0.93 m, 4 whole): each
    # is written with the exact minimum of z(t) on every leg at its floor or above (to
    # GROUND_TOL_M), or refused naming a leg; nearly all are written
    written, bit = 0, 0
    for seed in seeds:
        plan = low_plan(8, seed)
        try:
            res = plan_trajectory(plan, horizon=horizon, camera_min_durations=np.zeros(plan.n_legs))
        except PlanError as e:
            assert e.leg is not None, str(e)
            continue
        margin = _leg_minima(res.trajectory) - plan_floors(plan)
        assert np.all(margin >= -GROUND_TOL_M), (seed, margin.min())
        written += 1
        bit += bool(np.min(margin) < GROUND_CUT_MARGIN_M + 1e-6)
    assert written >= len(seeds) - 1
    assert bit >= len(seeds) // 5  # the floor binds on many of them
