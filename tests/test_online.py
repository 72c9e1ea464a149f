"""Online planning in the loop (Sec. III-C, ``longtake.online.planner``): the windows planned in flight."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from longtake.planning.camera import leg_min_durations
from longtake.planning.planner import _segment_maxima
from longtake.planning.preprocess import clamp_leg_speeds
from longtake.planning.receding_horizon import plan_receding_horizon

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE1 = ROOT / "scenarios" / "example1.yaml"


class TickClock:
    """A wall clock that advances ``tick`` [s] at every reading: the planner's budget is then
    spent after a known number of steps of the search, whatever the machine's load."""

    def __init__(self, tick: float) -> None:
        self.tick, self.now = tick, 0.0

    def __call__(self) -> float:
        self.now += self.tick
        return self.now


def _fly_online(slowdown: float, clock):
    from longtake.online import planner as online
    from longtake.flight.setup import FlightOptions, build_flight
    from longtake.planned import plan_scenario
    from longtake.run import RunOptions
    from longtake.scenario import load_scenario

    scn = load_scenario(EXAMPLE1)
    planned = plan_scenario(scn)
    flight = build_flight(planned, FlightOptions(controller=scn.camera.controller))
    made = []
    real = online.OnlinePlanner

    def planner(*a, **kw):  # the run's own planner, on the test's clock
        made.append(real(*a, clock=clock, **kw))
        return made[-1]

    online.OnlinePlanner = planner
    try:
        record, scored, failure, report = online.fly_and_score_online(
            flight, RunOptions(online=True, planner_slowdown=slowdown, video=False, progress=False))
    finally:
        online.OnlinePlanner = real
    assert failure is None
    return scn, made[0], record, report


def _assert_c2_within_limits(plan, traj) -> None:
    """One piece per leg, C2 at the joins (p, v, a of one piece's end equal the next one's start
    to 1e-9), within the speed, drag-aware acceleration and jerk bounds by the exact maxima."""
    assert traj.n_segments == plan.n_legs
    for k in range(1, traj.n_segments):
        for d in range(3):
            left = np.asarray(traj.segment(k - 1).evaluate(float(traj.durations[k - 1]), d))
            right = np.asarray(traj.segment(k).evaluate(0.0, d))
            assert np.allclose(left, right, rtol=0, atol=1e-9 * max(1.0, float(np.abs(left).max()))), (k, d)
    vmax, amax, jmax = _segment_maxima(traj, plan.limits.drag, plan.wind)
    assert np.all(vmax <= clamp_leg_speeds(plan) * (1 + 1e-6))
    assert np.all(amax <= plan.limits.acc_max * (1 + 1e-6))
    assert np.all(jmax <= plan.limits.jerk_max * (1 + 1e-6))


def test_interrupted_windows_give_a_c2_reference_within_every_limit():
    """K = 1000 on a clock of 2 ms per reading: every window after the first runs out of budget
    and returns its first feasible point; the flown trajectory (every kept piece) is C2 at the
    joins (p, v, a of one piece's end equal the next one's start to 1e-9) and within the speed,
    the drag-aware acceleration and the jerk bounds, by the exact maxima."""
    scn, planner, record, report = _fly_online(1000.0, TickClock(2e-3))
    plan = scn.plan
    inflight = report["windows"][1:]
    assert len(inflight) >= 2 and all(w["interrupted"] for w in inflight)
    assert report["interrupted"] == len(inflight)
    traj = planner.trajectory()
    knots = traj.knots
    _assert_c2_within_limits(plan, traj)
    for w in inflight:  # the paper's bound: the first piece lasts at least the cost so far + margin
        assert w["first_piece_s"] >= w["first_piece_bound_s"] * (1 - 1e-9)
    # the loop flew exactly that reference, row by row, to its end (no hold, no jump)
    assert record.t[-1] >= knots[-1]
    rows = np.asarray(record.t) <= knots[-1]
    assert np.allclose(np.asarray(record.ref_position)[rows], traj.evaluate(np.asarray(record.t)[rows]),
                       rtol=0, atol=1e-9)
    assert report["deadline_misses"] == sum(w["cost_s"] > w["budget_s"] for w in inflight)
    # the camera references published at each window's switch are C2 there (angle, rate and
    # acceleration of both axes equal on both sides; longtake.online.camera), one switch per
    # window after the first, and the heading chain's preview is those references
    cam = planner.camera
    assert len(cam.splices) == len(report["windows"]) == len(report["camera_switches"]) + 1
    for before, after in zip(cam.splices[:-1], cam.splices[1:]):
        tt = np.array([after.t_s])
        for axis in ("heading", "elevation"):
            assert np.allclose(before.state(axis, tt), after.state(axis, tt), rtol=0, atol=1e-9), (after.t_s, axis)
    grid = np.arange(len(record)) * scn.sim.control_dt
    assert np.allclose(planner.chain_hook.ref_fn(grid), cam.heading_state(grid), rtol=0, atol=1e-12)


def test_without_slowdown_the_online_legs_are_the_offline_receding_plan():
    """K = 1 on this machine: no window is interrupted, no deadline is missed, and the legs are
    those of the offline receding horizon for the same N_H (3, the default: example1 names
    none), the online first-piece bounds (planning time + 0.5 s) being inactive."""
    scn, planner, record, report = _fly_online(1.0, __import__("time").perf_counter)
    plan = scn.plan
    assert report["horizon"] == 3 and report["offline_horizon"] is None
    assert not any(w["interrupted"] for w in report["windows"]) and report["deadline_misses"] == 0
    off = plan_receding_horizon(plan, 3, clamp_leg_speeds(plan), leg_min_durations(plan))
    assert off.windows == len(report["windows"])
    assert np.allclose(report["leg_durations_s"], off.durations, rtol=1e-9, atol=0)
    assert report["duration_ratio"] == pytest.approx(float(np.sum(off.durations)) / report["offline_duration_s"])


def test_run_online_writes_plan_online(tmp_path):
    """``longtake run --online --no-video --rerun`` through a subprocess: exit 0, no traceback,
    metrics.json's plan.online with one record per window, and the plan the outputs show is
    the trajectory flown online, labelled so: metrics.json's plan (the offline plan's under
    plan.offline), trajectory.json, samples.csv, report.html and flight.rrd's planned path."""
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "longtake.commands.main", "run", str(EXAMPLE1), "--online", "--no-video",
                        "--no-progress", "--planner-slowdown", "2", "--rerun", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr
    plan = json.loads((out / "metrics.json").read_text())["plan"]
    # the summary's plan duration is what was flown (the windows' kept pieces), the offline plan's beside it
    flown = re.search(r"plan duration\s+([0-9.]+) s \(flown online\)\s+planned in\s+(\d+) ms \(the windows\)", p.stdout)
    offline = re.search(r"offline plan\s+([0-9.]+) s, planned in (\d+) ms\s+online / offline\s+([0-9.]+) x", p.stdout)
    assert flown and offline, p.stdout
    assert float(flown.group(1)) == pytest.approx(plan["duration_s"], abs=0.006)
    assert int(flown.group(2)) == round(plan["compute_s"] * 1e3)
    assert float(offline.group(1)) == pytest.approx(plan["offline"]["duration_s"], abs=0.006)
    assert int(offline.group(2)) == round(plan["offline"]["compute_s"] * 1e3)
    assert float(offline.group(3)) == pytest.approx(plan["duration_s"] / plan["offline"]["duration_s"], abs=6e-4)
    assert abs(plan["duration_s"] - plan["offline"]["duration_s"]) > 0.01   # K = 2: the two differ, the test tells them apart
    o = json.loads((out / "metrics.json").read_text())["plan"]["online"]
    assert o["slowdown"] == 2.0 and o["horizon"] == 3
    assert len(o["windows"]) >= 3
    for w in o["windows"]:
        assert set(w) >= {"compute_s", "budget_s", "interrupted", "first_piece_s", "deadline_miss"}
        assert w["compute_s"] > 0 and w["first_piece_s"] > 0
    assert o["windows"][0]["budget_s"] is None and all(w["budget_s"] >= 0 for w in o["windows"][1:])
    assert o["deadline_misses"] == sum(w["deadline_miss"] for w in o["windows"])
    assert o["duration_ratio"] == pytest.approx(o["duration_s"] / o["offline_duration_s"])
    plan = json.loads((out / "metrics.json").read_text())["plan"]
    assert plan["source"] == "online" and plan["horizon"] == 3
    assert plan["duration_s"] == pytest.approx(o["duration_s"], rel=1e-12)
    assert plan["offline"]["duration_s"] == pytest.approx(o["offline_duration_s"], rel=1e-12)
    assert plan["offline"]["horizon"] is None and "source" not in plan["offline"]
    assert [leg["duration_s"] for leg in plan["legs"]] == pytest.approx(o["leg_durations_s"], rel=1e-12)
    segs = json.loads((out / "trajectory.json").read_text())["segments"]
    assert [sg["duration"] for sg in segs] == pytest.approx(o["leg_durations_s"], rel=1e-12)
    from longtake.reports.run_page import read_csv_columns

    assert read_csv_columns(out / "samples.csv")["t"][-1] == pytest.approx(o["duration_s"], abs=1e-6)
    html = (out / "report.html").read_text()
    assert "flown online (K = 2, the kept pieces of" in html and "offline plan" in html
    pytest.importorskip("rerun")
    from rerun.chunk import RrdReader

    labels = {}
    for chunk in RrdReader(out / "flight.rrd").stream():
        batch = chunk.to_record_batch()
        if "LineStrips3D:labels" in batch.schema.names:
            labels[chunk.entity_path.lstrip("/")] = batch.column("LineStrips3D:labels").to_pylist()[0]
    assert labels["world/plan/trajectory"][0].startswith("flown online (K = 2")
    assert labels["world/plan/offline"] == ["offline plan"]


def test_run_online_refuses_a_bad_slowdown():
    p = subprocess.run([sys.executable, "-m", "longtake.commands.main", "run", str(EXAMPLE1), "--online",
                        "--planner-slowdown", "0"], capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and "--planner-slowdown" in p.stderr and "Traceback" not in p.stderr


def test_an_interrupted_search_returns_a_feasible_point_no_shorter_than_the_full_search():
    """(2) stopped at its first feasible point (``stop`` always True): interrupted, every exact
    ratio <= 1, and no shorter than the search run to its end (which is not interrupted)."""
    from longtake.planning.receding_horizon import plan_window
    from longtake.scenario import load_scenario

    plan = load_scenario(EXAMPLE1).plan
    vl, cam = clamp_leg_speeds(plan), leg_min_durations(plan)
    calls = []

    def stop():
        calls.append(1)
        return True

    cut, _ = plan_window(plan, 0, 3, vl, cam, stop=stop)
    full, _ = plan_window(plan, 0, 3, vl, cam)
    assert cut.interrupted and not full.interrupted and len(calls) == 1
    assert np.all(cut.ratios <= 1.0) and np.all(cut.durations >= cam[:3] * (1 - 1e-12))
    assert cut.total_s >= full.total_s * (1 - 1e-9) and cut.iterations < full.iterations


class _Loop:
    """What the online planner uses of the flight loop: the reference it swaps."""

    reference = None


def test_a_first_piece_bound_that_leaves_no_feasible_window_is_dropped():
    """example1 at N_H = 2, the window from W1 asked for a first piece of at least 25 s (the mean
    planning cost so far set to 24.5 s, + the 0.5 s margin): the drone is at 3.9 m/s at W1's
    validation, and one leg held 25 s from there cannot keep the 2.5 m corridor to W2 (the QP
    (1) is infeasible from 20 to 30 s). The window is planned without the online bound
    (``receding_windows``' fallback), so the flight still has a reference: every piece C2 and
    within the limits, and the window's record says the bound was dropped (25 s asked, the
    camera rate's 9.07 s had). No flight: the planner is driven window by window, its budget
    never reached (K = 1e-9)."""
    from longtake.online.planner import OnlinePlanner
    from longtake.planned import plan_scenario
    from longtake.scenario import load_scenario

    planned = plan_scenario(load_scenario(EXAMPLE1))
    plan = planned.scenario.plan
    cam = leg_min_durations(plan)
    planner = OnlinePlanner(planned, horizon=2, slowdown=1e-9)
    planner.reset(_Loop())
    planner._costs.append(25.0 - planner.margin_s)
    planner._plan_next(planner._next_start())
    w = planner.windows[1]
    assert w["first_leg"] == 2 and w["bound_dropped"]
    assert w["first_piece_requested_s"] == pytest.approx(25.0)
    assert w["first_piece_bound_s"] == pytest.approx(cam[1], rel=1e-12)
    assert cam[1] * (1 - 1e-9) <= w["first_piece_s"] < 20.0
    while planner.result is None:
        planner._plan_next(planner._next_start())
    _assert_c2_within_limits(plan, planner.trajectory())
    rep = planner.report()
    for w in rep["windows"]:  # dropped exactly where the bound had is below the one asked for
        assert w["bound_dropped"] == (w["first_piece_bound_s"] < w["first_piece_requested_s"])
    assert rep["bound_drops"] == sum(w["bound_dropped"] for w in rep["windows"]) >= 1
    assert planner.result.first_piece_bounds[1] == pytest.approx(cam[1], rel=1e-12)


def test_the_drone_takes_off_facing_the_first_windows_camera_heading():
    """example1's first leg has a tangent heading from a stop: the reference at t = 0 holds the
    first direction of motion, which depends on the first legs' durations, so window 0's
    (13.50 deg offline, 14.23 deg in window 0). The drone and the heading chain start at window
    0's, the heading commanded at take-off is the published reference, and the flight's framing
    error starts at zero (it was 0.73 deg there, the flight's largest, against example1's
    expected 0.7); the offline start heading is the flight's own again afterwards."""
    from longtake.online import planner as online
    from longtake.flight.score import score_record
    from longtake.flight.setup import FlightOptions, build_flight
    from longtake.planned import plan_scenario
    from longtake.run import RunOptions
    from longtake.scenario import load_scenario

    scn = load_scenario(EXAMPLE1)
    planned = plan_scenario(scn)
    flight = build_flight(planned, FlightOptions(controller=scn.camera.controller))
    psi_offline = flight.chain_hook.psi0
    planner = online.online_planner(flight, RunOptions(online=True, planner_slowdown=2.0, video=False, progress=False))
    planner.clock = TickClock(0.002)
    record, scored, failure, _ = online.fly_and_score_online(
        flight, RunOptions(online=True, planner_slowdown=2.0, video=False, progress=False), planner)
    assert failure is None
    psi_window0 = float(planner.camera.heading(0.0))
    assert abs(psi_window0 - psi_offline) > np.radians(0.5)  # the case this test is about
    assert record.yaw_measured[0] == pytest.approx(psi_window0, abs=1e-9)
    assert record.heading_cmd[0] == pytest.approx(psi_window0, abs=1e-6)
    assert scored.metrics["framing_max_deg"] <= scn.expect.bounds()["framing_max_deg"]
    assert flight.chain_hook.psi0 == psi_offline


def test_a_start_heading_set_for_the_next_reset_holds_for_that_reset_only():
    """``HeadingChainHook.start_next_at`` (what the online planner calls for its take-off heading)
    moves the next reset's start and no later one: an offline flight after an online one starts
    the virtual model at the plan's own psi0 again, with nothing to restore."""
    from longtake.flight.hooks import HeadingChainHook

    starts = []

    class Chain:
        def reset(self, psi, r, r_dot):
            starts.append((psi, r, r_dot))

    hook = HeadingChainHook(Chain(), lambda t: np.zeros((np.size(t), 3)), psi0=0.25)
    hook.reset(None)
    hook.start_next_at(-1.5)
    hook.reset(None)
    hook.reset(None)
    assert starts == [(0.25, 0.0, 0.0), (-1.5, 0.0, 0.0), (0.25, 0.0, 0.0)]
    assert hook.psi0 == 0.25
