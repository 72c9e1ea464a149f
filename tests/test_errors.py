"""One error root: every user-facing error class is a LongtakeError with its exit code; errors
about a leg name it as the user counts it; budgets refuse oversized plans in one line; the
command line's exit codes and ``--debug``, through subprocesses."""
from __future__ import annotations

import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from longtake.errors import EXIT_RUN_FAILED, EXIT_USER_ERROR, BudgetError, LongtakeError, leg_label

ROOT = Path(__file__).resolve().parent.parent
SCN = ROOT / "scenarios"


def _cli(*argv, cwd=None):
    return subprocess.run([sys.executable, "-m", "longtake.commands.main", *map(str, argv)], capture_output=True, text=True,
                          cwd=cwd or ROOT)


def test_every_error_class_derives_from_the_root():
    from longtake.control.virtual_model import HeadingControlError
    from longtake.planning.flight_plan import PlanError
    from longtake.planning.min_jerk.problem import MinJerkError
    from longtake.qp.errors import InfeasibleError, QPError
    from longtake.run import FlightFailed
    from longtake.sim.errors import FlightError, RateError
    from longtake.sim.gimbal import GimbalError
    from longtake.sim.renderer import RenderBackendError
    from longtake.sim.video import VideoError

    classes = [PlanError, MinJerkError, QPError, InfeasibleError, HeadingControlError, RateError, GimbalError,
               RenderBackendError, VideoError, FlightError, FlightFailed]
    assert all(issubclass(c, LongtakeError) for c in classes)
    # the old bases stay, for callers that catch them
    assert issubclass(PlanError, ValueError) and issubclass(FlightError, RuntimeError)
    run_failed = {c.__name__ for c in classes if c.exit_code == EXIT_RUN_FAILED}
    assert run_failed == {"VideoError", "FlightError", "FlightFailed"}
    assert all(c.exit_code == EXIT_USER_ERROR for c in classes if c.__name__ not in run_failed)
    # picklable across worker processes, whatever the subclass's __init__
    e = pickle.loads(pickle.dumps(FlightError("contact", 1.5, [1, 2, 3], "hit the ground")))
    assert e.kind == "contact" and e.t == 1.5 and "hit the ground" in str(e)
    p = pickle.loads(pickle.dumps(PlanError("no way", leg=3).located(file="f.yaml")))
    assert (p.leg, p.file, str(p)) == (3, "f.yaml", "f.yaml: no way")


def test_leg_label_counts_as_the_user_does():
    assert leg_label(3, ["W0", "W1", "W2", "W3", "W4"]) == "leg 4 (W3 -> W4)"
    assert leg_label(0, ["A", "B"]) == "leg 1 (A -> B)"
    assert leg_label(7, ["A", "B"]) == "leg 8"


def test_plan_errors_name_the_leg_of_the_plan_not_of_the_window(monkeypatch):
    """A window's leg index is offset by the window's first leg (plan_window), and the pipeline
    names it with the waypoints' names."""
    from longtake import planned as pipeline
    from longtake.planning import receding_horizon
    from longtake.planning.flight_plan import PlanError
    from longtake.scenario import load_scenario

    def fail(*a, **k):
        raise PlanError("no feasible times of flight", leg=1)

    monkeypatch.setattr(receding_horizon, "optimise_times_of_flight", fail)
    scn = load_scenario(SCN / "example2.yaml")
    speeds = np.full(scn.plan.n_legs, 3.0)
    with pytest.raises(PlanError) as info:
        receding_horizon.plan_window(scn.plan, 2, scn.plan.n_legs, speeds, np.zeros(scn.plan.n_legs))
    assert info.value.leg == 3

    def fail_plan(plan, **k):
        raise PlanError("no feasible times of flight", leg=2)

    monkeypatch.setattr(pipeline, "plan_trajectory", fail_plan)
    with pytest.raises(PlanError) as info:
        pipeline.plan_scenario(scn)
    names = [w.name for w in scn.plan.waypoints]
    assert str(info.value) == f"{SCN / 'example2.yaml'}: leg 3 ({names[2]} -> {names[3]}): no feasible times of flight"


def _long_leg(tmp_path, speed=1.0, length=100_000.0) -> Path:
    doc = {"name": "far", "waypoints": [
        {"position": [0, 0, 5]},
        {"position": [length, 0, 5], "speed": speed, "heading": "tangent", "elevation": {"mode": "constant", "deg": 0}},
    ]}
    p = tmp_path / "far.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def test_budget_refuses_at_check_time_and_a_flag_raises_it(tmp_path):
    """A 100 km leg at 1 m/s: at least 100,000 s, 5 million rows of samples.csv."""
    p = _long_leg(tmp_path)
    r = _cli("check", "-q", p)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    [line] = r.stderr.splitlines()
    assert line.startswith(f"{p}: budget.samples_max: the flight lasts at least 100,000 s; the longest, "
                           "leg 1 (W0 -> W1), at least 100,000 s: samples.csv would take at least 5,000,002 rows")
    assert "leg 1 (W0 -> W1)" in line and "--budget samples_max=N" in line
    r = _cli("check", "-q", p, "--budget", "samples_max=6000000")
    assert (r.returncode, r.stderr) == (0, "")
    r = _cli("check", "-q", p, "--budget", "samples=5")
    assert r.returncode == 2 and ": --budget: expected KEY=N with KEY one of samples_max" in r.stderr


def test_budget_after_planning_counts_the_planned_duration():
    from longtake.budget import check_budget, plan_needs
    from longtake.scenario import load_scenario

    scn = load_scenario(SCN / "outdoor_flight.yaml")
    needs = plan_needs(scn, 40.0, run=True, video=True)
    assert needs.samples_rows == 2002 and needs.flight_rows == 8401 and needs.physics_steps == 42000
    assert needs.frames == 1261
    check_budget(scn, needs)  # fits the defaults
    import dataclasses

    small = dataclasses.replace(scn, budget=dataclasses.replace(scn.budget, frames_max=1000))
    with pytest.raises(BudgetError, match=r"onboard.mp4 would take 1,261 frames, above the budget of 1,000") as info:
        check_budget(small, needs, legs=np.array([10.0, 30.0]))
    assert info.value.field == "budget.frames_max" and "leg 2" in str(info.value)


def test_output_folder_of_the_users_is_refused_before_planning(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    r = _cli("plan", SCN / "example1.yaml", "--out", tmp_path, "--no-plot")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().startswith(f"{tmp_path}: the folder holds files longtake did not write (notes.txt)")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_debug_shows_the_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("waypoints: 3\n")
    r = _cli("plan", bad, "--out", tmp_path / "o")
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.splitlines()) == 1
    r = _cli("plan", bad, "--out", tmp_path / "o", "--debug")
    assert r.returncode == 2 and "Traceback (most recent call last)" in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith(f"{bad}: waypoints: expected a list of waypoints")


def test_a_malformed_tuning_file_is_refused_by_check(tmp_path):
    (tmp_path / "tuned.json").write_bytes(b"\xff\xfe not json")
    p = tmp_path / "s.yaml"
    p.write_text("camera_control: {tuning: tuned.json}\nwaypoints:\n- position: [0, 0, 5]\n"
                 "- {position: [10, 0, 5], speed: 1.0}\n")
    r = _cli("check", "-q", p)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    [line] = r.stderr.splitlines()
    assert line.startswith(f"{p}: camera_control.tuning: tuned settings file ") and "malformed" in line
