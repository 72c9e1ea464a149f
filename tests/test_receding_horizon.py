"""Receding waypoint horizon (Sec. III-C) and plan_trajectory end to end."""
import numpy as np
import pytest

from longtake.planning import plan_trajectory
from longtake.planning.flight_plan import FlightPlan, Waypoint
from longtake.planning.preprocess import clamp_leg_speeds
from longtake.planning.receding_horizon import plan_receding_horizon

LIMIT_REL = 1e-6   # limits in continuous time (exact maxima)
C2_REL = 1e-9      # continuity at junctions, relative to the magnitude

PTS8 = [[0, 0, 2], [12, 3, 3], [22, 10, 4], [28, 20, 5], [24, 32, 5], [14, 38, 4], [2, 36, 3], [-6, 28, 2]]
TYPES8 = ["autonext", "autonext", "lock", "autonext", "autonext", "autonext", "stop"]


def _plan(points, types, *, horizon=None, wind=(0, 0, 0)):
    wps = [Waypoint("W0", points[0])]
    for i, (p, t) in enumerate(zip(points[1:], types), start=1):
        wps.append(Waypoint(f"W{i}", p, t, radius=2.0 if t == "autonext" else None, speed=4.0, corridor=3.0))
    return FlightPlan(tuple(wps), horizon=horizon, wind=np.array(wind, float))


def _zeros(plan):
    return np.zeros(plan.n_legs)


def _assert_c2(traj):
    for i in range(traj.n_segments - 1):
        for d in range(3):
            a = traj.segment_end_state(i, d)
            b = traj.evaluate(traj.knots[i + 1], d)
            assert np.allclose(a, b, rtol=C2_REL, atol=C2_REL * (1 + np.abs(a).max())), (i, d, a, b)


def test_horizon_covering_the_plan_gives_the_whole_plan_trajectory():
    plan = _plan(PTS8[:6], TYPES8[:4] + ["stop"])
    whole = plan_trajectory(plan, horizon=None, camera_min_durations=_zeros(plan))
    assert whole.horizon is None
    for h in (plan.n_legs, plan.n_legs + 3):  # N + 1 < N_H + 2: one window, the whole plan
        r = plan_trajectory(plan, horizon=h, camera_min_durations=_zeros(plan))
        assert r.horizon is None
        np.testing.assert_array_equal(r.trajectory.durations, whole.trajectory.durations)
        np.testing.assert_array_equal(r.trajectory.coefficients, whole.trajectory.coefficients)


def test_example2_two_windows_constrained_start_and_continuity():
    # the paper's Example 2: 5 waypoints, N_H = 3 -> windows W0..W3 and P1..W4
    plan = _plan(PTS8[:5], ["autonext", "lock", "autonext", "stop"], horizon=3)
    vl = clamp_leg_speeds(plan)
    hr = plan_receding_horizon(plan, 3, vl, _zeros(plan))
    assert hr.windows == 2
    traj = hr.trajectory
    assert traj.n_segments == plan.n_legs
    _assert_c2(traj)
    # starts at rest at W0, ends at rest at W4, lock passed exactly, autonext within its ball
    np.testing.assert_allclose(traj.evaluate(0.0, 0), plan.positions[0], atol=1e-12)
    for d in (1, 2):
        np.testing.assert_allclose(traj.evaluate(0.0, d), 0.0, atol=1e-12)
        np.testing.assert_allclose(traj.segment_end_state(3, d), 0.0, atol=1e-9)
    np.testing.assert_allclose(traj.segment_end_state(3, 0), plan.positions[4], atol=1e-9)
    np.testing.assert_allclose(hr.knot_states[2, 0], plan.positions[2], atol=1e-9)
    assert hr.autonext_distance_m[1] <= 2.0 * (1 + 1e-9)
    assert hr.autonext_distance_m[3] <= 2.0 * (1 + 1e-9)
    # P1 is not stopped at: the first window's forced stop at W3 is not kept
    assert np.linalg.norm(hr.knot_states[1, 1]) > 0.5


def test_receding_result_respects_every_limit_in_continuous_time():
    plan = _plan(PTS8, TYPES8, horizon=3, wind=(1.5, -0.5, 0.0))
    r = plan_trajectory(plan, camera_min_durations=_zeros(plan))
    assert r.horizon == 3
    tr = r.trajectory
    lim = plan.limits
    assert np.all(tr.speed_maxima().values <= clamp_leg_speeds(plan) * (1 + LIMIT_REL))
    assert tr.acceleration_maxima(lim.drag, plan.wind).max <= lim.acc_max * (1 + LIMIT_REL)
    assert tr.jerk_maxima().max <= lim.jerk_max * (1 + LIMIT_REL)
    assert r.corridor_excursion_m <= 1e-6
    _assert_c2(tr)
    for leg in r.legs:
        assert leg.active, f"leg {leg.index} has no active constraint"
        if leg.autonext_distance_m is not None:
            assert leg.autonext_distance_m <= 2.0 * (1 + 1e-9)


def test_optimality_loss_shrinks_as_the_horizon_grows():
    # Fig. 5: total duration against N_H. The shortest horizon (every waypoint a stop) loses
    # most, the whole plan least. Each window's times of flight come from a local method, so
    # the trend is checked with a tolerance of 2.5 % of the whole-plan duration.
    plan = _plan(PTS8, TYPES8)
    whole = plan_trajectory(plan, horizon=None, camera_min_durations=_zeros(plan)).duration_s
    totals = [plan_trajectory(plan, horizon=h, camera_min_durations=_zeros(plan)).duration_s
              for h in range(1, plan.n_legs + 1)]
    loss = np.array(totals) / whole - 1.0
    assert loss[-1] == pytest.approx(0.0, abs=1e-12)     # N_H = N is the whole plan
    assert np.all(loss >= -1e-9)                          # no horizon beats the whole plan
    assert loss[0] == pytest.approx(loss.max())           # N_H = 1 loses most
    assert loss[0] > 0.2
    assert np.all(np.diff(loss) <= 0.025)


def test_online_margin_bounds_every_first_piece():
    plan = _plan(PTS8, TYPES8)
    vl = clamp_leg_speeds(plan)
    margin = 9.0  # large enough to bind on these 10-15 m legs
    hr = plan_receding_horizon(plan, 3, vl, _zeros(plan), online=True, margin_s=margin)
    n_first = hr.windows  # each window's first piece carries the bound
    b = hr.first_piece_bounds[:n_first]
    assert np.all(b >= margin)
    # the bound is the margin plus the mean of the window times measured before it
    means = [0.0] + [float(np.mean(hr.window_compute_s[:k])) for k in range(1, n_first)]
    np.testing.assert_allclose(b, margin + np.array(means), rtol=1e-12)
    assert np.all(hr.durations[:n_first] >= b * (1 - 1e-12))
    assert any("camera_rate" in a or "min_time" in a for a in hr.active[:n_first])
    off = plan_receding_horizon(plan, 3, vl, _zeros(plan))
    assert hr.durations.sum() > off.durations.sum()


def test_plan_result_report_is_consistent():
    plan = _plan(PTS8[:5], ["autonext", "lock", "autonext", "stop"])
    r = plan_trajectory(plan, camera_min_durations=_zeros(plan))
    assert [leg.index for leg in r.legs] == [1, 2, 3, 4]
    assert [leg.type for leg in r.legs] == ["autonext", "lock", "autonext", "stop"]
    np.testing.assert_allclose([leg.duration_s for leg in r.legs], r.trajectory.durations)
    assert r.validation_positions.shape == (5, 3)
    np.testing.assert_allclose(r.validation_positions[2], plan.positions[2], atol=1e-9)
    assert r.max_speed == pytest.approx(r.trajectory.speed_maxima().max, rel=1e-9)
    assert r.max_jerk == pytest.approx(r.trajectory.jerk_maxima().max, rel=1e-9)
    assert r.legs[1].autonext_distance_m is None and r.legs[0].autonext_distance_m is not None
    assert r.compute_s > 0 and r.qp_solves > 0


def test_bad_camera_bounds_and_horizon_are_plan_errors():
    from longtake.planning.flight_plan import PlanError
    plan = _plan(PTS8[:3], ["autonext", "stop"])
    with pytest.raises(PlanError, match="camera_min_durations"):
        plan_trajectory(plan, camera_min_durations=np.array([1.0]))
    with pytest.raises(PlanError, match="horizon"):
        plan_trajectory(plan, horizon=0, camera_min_durations=_zeros(plan))


def test_mixed_speeds_whole_plan_beats_stopping_everywhere():
    # fast and slow legs alternating through lock waypoints: QP (1) alone chose knot speeds of
    # the fast legs, (2) then stretched the slow ones (session 1: the whole plan flew longer than
    # stopping at every waypoint). With the knot-speed bound in (1) the whole plan must be the
    # shorter, and every slow leg close to its length / speed.
    pts = [[0, 0, 5], [25, 0, 5], [35, 4, 5], [60, 4, 6], [70, 0, 6], [95, 0, 5], [104, 5, 5]]
    speeds = [6.0, 1.5, 6.0, 1.5, 6.0, 1.5]
    wps = [Waypoint("W0", pts[0])] + [Waypoint(f"W{i}", p, "lock" if i < 6 else "stop", speed=v)
                                       for i, (p, v) in enumerate(zip(pts[1:], speeds), start=1)]
    plan = FlightPlan(tuple(wps))
    whole = plan_trajectory(plan, horizon=None, camera_min_durations=_zeros(plan))
    stops = plan_trajectory(plan, horizon=1, camera_min_durations=_zeros(plan))
    assert whole.duration_s < 0.95 * stops.duration_s
    L = np.linalg.norm(np.diff(np.array(pts, float), axis=0), axis=1)
    slow = [1, 3, 5]
    d = np.array([leg.duration_s for leg in whole.legs])
    assert np.all(d[slow] <= 1.6 * L[slow] / 1.5), d[slow] / (L[slow] / 1.5)
    assert all(leg.max_speed <= leg.speed_limit * (1 + LIMIT_REL) for leg in whole.legs)


@pytest.mark.parametrize("horizon", [None, 1, 2, 3, 5])
def test_every_leg_ends_with_an_active_constraint(horizon):
    # issue 2: every leg ends with at least one constraint active within 1 % (of its time of
    # flight, by the scaling law), or is named as held by another leg's constraint
    for plan in (_plan(PTS8, TYPES8), _plan(PTS8, TYPES8, wind=(2.0, -1.0, 0.0))):
        res = plan_trajectory(plan, horizon=horizon, camera_min_durations=_zeros(plan))
        for leg in res.legs:
            assert leg.active, (horizon, leg.index)


@pytest.mark.parametrize("horizon,legs", [(None, 6), (3, 6), (None, 16)])
def test_progress_reports_the_legs_planned(horizon, legs):
    # plan_receding_horizon reports the legs whose times of flight are final: from 0, never
    # backwards, ending at N, for the whole plan (6 legs: one problem; 16 legs with interior
    # stops: the lockstep parts, reported as each part's search ends) and a receding horizon
    pts = [[12.0 * i, 8.0 * (i % 2), 3.0 + (i % 3)] for i in range(legs + 1)]
    types = ["stop" if (i in (5, 11) and legs > 12) or i == legs else ("autonext" if i % 2 else "lock")
             for i in range(1, legs + 1)]
    plan = _plan(pts, types)
    seen = []
    hr = plan_receding_horizon(plan, horizon, clamp_leg_speeds(plan), _zeros(plan), progress=seen.append)
    assert seen[0] == 0 and seen[-1] == plan.n_legs
    assert all(b >= a for a, b in zip(seen, seen[1:]))
    if horizon is not None:
        assert len(seen) == hr.windows + 1  # one report per window kept
    if legs == 16:
        assert len(set(seen)) == 4  # 0 and one per stop-to-stop part (3 parts)
    calls = []
    plan_trajectory(plan, horizon=horizon, progress=lambda d, n, k: calls.append((d, n, k)))
    assert calls[0] == (0, plan.n_legs, 0) and calls[-1][0] == plan.n_legs
    assert all(n == plan.n_legs for _, n, _ in calls)


def _corridor_window_plan():
    from pathlib import Path

    from longtake.scenario import load_scenario

    return load_scenario(Path(__file__).parent / "fixtures" / "corridor_window.yaml").plan


def test_receding_windows_keep_every_corridor():
    # issue 12: a receding window from a moving start left a 4.4 m corridor by 0.54 m (QP (1)
    # refused the checkpoint that could not hold for those durations) and the plan was written
    # without a word; the corridor is now a constraint of (2), so the search picks durations
    # that keep it, and every leg of the plan is inside its corridor
    from longtake.planning.times_of_flight import CORRIDOR_TOL_M

    plan = _corridor_window_plan()
    assert sum(w.corridor is not None for w in plan.waypoints) >= 10
    res = plan_trajectory(plan, horizon=5, camera_min_durations=np.zeros(plan.n_legs))
    assert res.violations == ()
    assert max(leg.corridor_excursion_m for leg in res.legs) <= CORRIDOR_TOL_M


def test_a_plan_leaving_its_corridor_is_refused_naming_the_leg(monkeypatch):
    # the planner's own check on what it returns, as for the camera rate: with the corridor
    # column of (2) blanked and windows not inheriting their QP's rows (the planner of before),
    # the plan leaves a corridor, and planning stops naming the leg, or writes the plan with the
    # warning under allow_violations
    import longtake.planning.times_of_flight as tof
    from longtake.planning import PlanError
    from longtake.planning.min_jerk import MinJerkSolver

    monkeypatch.setattr(MinJerkSolver, "inherit_from", lambda self, prev: 0)

    real = tof.all_ratios

    def blind(ratios, camera, solution, radii):
        out = real(ratios, camera, solution, radii)
        out[:, 7] = 0.0
        return out

    monkeypatch.setattr(tof, "all_ratios", blind)
    plan = _corridor_window_plan()
    with pytest.raises(PlanError, match="leaves its corridor by") as err:
        plan_trajectory(plan, horizon=5, camera_min_durations=np.zeros(plan.n_legs))
    assert err.value.leg is not None and plan.waypoints[err.value.leg + 1].corridor is not None
    res = plan_trajectory(plan, horizon=5, camera_min_durations=np.zeros(plan.n_legs), allow_violations=True)
    assert len(res.violations) == 1 and "leaves its corridor by" in res.violations[0]
