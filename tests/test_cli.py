"""The command line: `plan`, `run`, `tune` write the files other programs read (docs/design.md
"Outputs"), and user mistakes give one line on stderr and exit code 2."""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from longtake.commands.main import main
from longtake.planning.polynomial import PiecewisePolynomial

SCN = Path(__file__).resolve().parents[1] / "scenarios"
SAMPLES = "t,x,y,z,vx,vy,vz,ax,ay,az,jx,jy,jz,heading_ref_deg,elevation_ref_deg,segment"
FLIGHT = ("t,x,y,z,vx,vy,vz,qw,qx,qy,qz,p,q,r,cam_heading_deg,cam_elevation_deg,heading_ref_deg,"
          "elevation_ref_deg,framing_error_deg")


def test_plan_writes_the_documented_files(tmp_path, capsys):
    out = tmp_path / "ex2"
    assert main(["plan", str(SCN / "example2.yaml"), "--out", str(out), "--horizon", "0"]) == 0
    printed = capsys.readouterr().out
    for name in ("W1", "W2", "W3", "W4"):
        assert f" {name} " in printed  # one row per leg
    doc = json.loads((out / "trajectory.json").read_text())
    assert doc["basis"] == "power, local time from 0, lowest order first"
    traj = PiecewisePolynomial.from_json(doc)
    assert traj.n_segments == 4
    rows = list(csv.reader((out / "samples.csv").read_text().splitlines()))
    assert ",".join(rows[0]) == SAMPLES
    data = np.array(rows[1:], dtype=float)
    # samples.csv is the trajectory.json evaluated at a fixed rate (6 decimals written)
    t = np.minimum(data[:, 0], traj.duration)  # the last time, rounded to 6 decimals, may pass the end
    np.testing.assert_allclose(data[:, 1:4], traj.evaluate(t), atol=2e-6)
    np.testing.assert_allclose(data[:, 10:13], traj.evaluate(t, 3), atol=2e-6)
    assert np.allclose(np.diff(data[:-1, 0]), data[1, 0] - data[0, 0])
    m = json.loads((out / "metrics.json").read_text())["plan"]
    for key in ("duration_s", "max_speed", "max_acc", "max_jerk", "corridor_excursion_m", "compute_s"):
        assert isinstance(m[key], float)
    assert m["duration_s"] == pytest.approx(traj.duration)
    assert m["horizon"] is None  # --horizon 0: the whole plan
    assert (out / "plan.png").stat().st_size > 20_000
    import os
    import stat

    mask = os.umask(0)
    os.umask(mask)
    for f in ("trajectory.json", "samples.csv", "metrics.json", "plan.png"):
        assert stat.S_IMODE((out / f).stat().st_mode) == 0o666 & ~mask, f  # not mkstemp's 0600


def test_plan_horizon_override_changes_the_plan(tmp_path):
    assert main(["plan", str(SCN / "example1.yaml"), "--out", str(tmp_path / "a"), "--horizon", "2", "--no-plot"]) == 0
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())["plan"]
    assert m["horizon"] == 2
    assert not (tmp_path / "a" / "plan.png").exists()


def test_plan_restarts_flag_never_lengthens_the_flight(tmp_path):
    # --restarts: a second search of (2) where the first leaves a leg far longer than its guess,
    # the shorter kept per problem; on the 55-leg plan, whole, it is no longer (measured shorter)
    d = {}
    for flag in ([], ["--restarts"]):
        out = tmp_path / ("r" if flag else "n")
        assert main(["plan", str(SCN / "long_plan.yaml"), "--out", str(out), "--horizon", "0", "--no-plot"] + flag) == 0
        d[bool(flag)] = json.loads((out / "metrics.json").read_text())["plan"]["duration_s"]
    assert d[True] <= d[False] + 1e-9


def test_camera_rate_through_a_sharp_corner_is_met_by_the_times_of_flight(tmp_path, capsys):
    # example2 with N_H = 2: a tangent heading through a sharp lock corner turned at ~81 deg/s
    # (limit 30) in session 1, and stretching the leg by a lower bound turned it faster; the
    # camera rate is now a constraint of (2), exact on the reference: the plan meets it, no warning
    out = tmp_path / "ex2h2"
    assert main(["plan", str(SCN / "example2.yaml"), "--out", str(out), "--horizon", "2", "--no-plot"]) == 0
    assert "warning" not in capsys.readouterr().err
    m = json.loads((out / "metrics.json").read_text())["plan"]
    assert m["duration_s"] < 60.0  # session 1 stretched it to 330 s
    rates = [leg["camera_rate_deg_s"] for leg in m["legs"]]
    assert max(rates) == pytest.approx(m["max_camera_rate_deg_s"])
    assert m["max_camera_rate_deg_s"] <= 30.0 * (1 + 1e-6) and m["violations"] == []


CORNER = """name: corner
limits: {camera_rate_max_deg: 0.2}
waypoints:
  - {name: W0, position: [0, 0, 3], type: stop, heading_deg: 0}
  - {name: W1, position: [100, 0, 3], type: lock, speed: 8, heading: {mode: tangent}}
  - {name: W2, position: [100, 100, 3], type: stop, speed: 8, heading: {mode: tangent}}
"""

STEP = """name: step
waypoints:
  - {name: W0, position: [0, 0, 3], type: stop}
  - {name: W1, position: [10, 0, 3], type: lock, speed: 3, heading: {mode: constant, deg: 0}}
  - {name: W2, position: [20, 5, 3], type: stop, speed: 3, heading: {mode: constant, deg: 90}}
"""


def _cli(*argv):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "longtake.commands.main", *map(str, argv)], capture_output=True, text=True,
                          timeout=600)


def test_no_times_of_flight_exit_2_naming_the_leg_or_allow_violations(tmp_path):
    f = tmp_path / "corner.yaml"
    f.write_text(CORNER)
    out = tmp_path / "o"
    r = _cli("plan", f, "--out", out, "--no-plot", "--camera-rounds", "0")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    err = r.stderr.strip().splitlines()
    import re

    assert len(err) == 1 and re.search(r"leg (\d) \(W(\d) -> W(\d)\)", err[0]) and "camera_rate_max 0.2 deg/s" in err[0]
    k, a, b = map(int, re.search(r"leg (\d) \(W(\d) -> W(\d)\)", err[0]).groups())
    assert (a, b) == (k - 1, k)  # legs as the user counts them
    assert "--allow-violations" in err[0]
    assert not out.exists()
    r = _cli("plan", f, "--out", out, "--no-plot", "--camera-rounds", "0", "--allow-violations")
    assert r.returncode == 0, r.stderr
    warn = [ln for ln in r.stderr.splitlines() if "warning" in ln]
    assert len(warn) == 1 and f"leg {k} (W{k - 1} -> W{k})" in warn[0]
    m = json.loads((out / "metrics.json").read_text())["plan"]
    assert len(m["violations"]) == 1 and m["max_camera_rate_deg_s"] > 0.2


def test_check_and_plan_name_a_step_the_plan_asks_for(tmp_path):
    f = tmp_path / "step.yaml"
    f.write_text(STEP)
    r = _cli("check", f)
    assert r.returncode == 0
    notes = [ln for ln in r.stdout.splitlines() if "note" in ln]
    assert len(notes) == 1 and "W1" in notes[0] and "+90.0 deg" in notes[0] and "smooth" in notes[0]
    r = _cli("plan", f, "--out", tmp_path / "o", "--no-plot")
    assert r.returncode == 0
    notes = [ln for ln in r.stderr.splitlines() if "note" in ln]
    assert len(notes) == 1 and "W1" in notes[0] and "smooth" in notes[0]


def test_run_headless_writes_flight_outputs(tmp_path, capsys):
    out = tmp_path / "orbit"
    assert main(["run", str(SCN / "orbit_short.yaml"), "--out", str(out), "--no-video", "--no-progress"]) == 0
    assert "framing RMS" in capsys.readouterr().out
    header = (out / "flight.csv").read_text().splitlines()[0]
    assert header.startswith(FLIGHT)
    m = json.loads((out / "metrics.json").read_text())
    for key in ("framing_rms_deg", "framing_max_deg", "framing_rms_px", "jolt_score", "tracking_rms_m",
                "real_time_factor"):
        assert isinstance(m["flight"][key], float), key
    assert not (out / "onboard.mp4").exists()
    for f in ("trajectory.json", "samples.csv", "plan.png", "flight.png"):
        assert (out / f).exists()


@pytest.mark.parametrize("argv, expect", [
    (["plan", "missing.yaml"], "missing.yaml"),
    (["run", "missing.yaml", "--no-video"], "missing.yaml"),
    (["plan", str(SCN / "example1.yaml"), "--horizon", "-1"], "--horizon"),
    (["run", str(SCN / "example1.yaml"), "--controller", "lqr"], "--controller"),
    (["tune", "--hp", "x"], "--hp"),
])
def test_user_errors_are_one_line_exit_2(argv, expect, tmp_path):
    """Through a subprocess: an exception escaping ``main`` would show as a traceback there."""
    argv = argv + (["--out", str(tmp_path / "o")] if argv[0] != "tune" else [])
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", *argv], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    err = r.stderr.strip()
    assert expect in err
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing half-written


def test_tune_writes_settings_and_figures(tmp_path, capsys):
    from longtake.control.tuning import load_tuned_settings

    out = tmp_path / "tuned.json"
    rc = main(["tune", "--hp", "6", "--hu", "2", "--particles", "6", "--iterations", "3", "--workers", "1",
               "--out", str(out), "--figures", str(tmp_path / "fig"), "--no-progress"])
    assert rc == 0
    s = load_tuned_settings(out)
    assert (s.hp, s.hu) == (6, 2)
    assert {p.name for p in (tmp_path / "fig").glob("*.png")} == {"fig8_foh_oversampling.png", "fig9_ramp_response.png"}
    out3 = tmp_path / "tuned3.json"
    assert main(["tune", "--hp", "6", "--hu", "2", "--particles", "6", "--iterations", "2", "--workers", "1",
                 "--order", "3", "--out", str(out3), "--no-progress"]) == 0
    assert load_tuned_settings(out3).model.order == 3


def test_a_command_line_builds_only_its_own_command_the_same_parser():
    """`longtake plan ...` registers the plan command alone (the other commands' modules are not
    imported); each command's own parser is the one of the full parser, help text for help
    text, and a line that does not start with a command's name gets the full parser."""
    from longtake.commands.main import _COMMANDS, _command_of, build_parser

    def sub_help(parser, name):
        action = next(a for a in parser._actions if a.dest == "command")
        return action.choices[name].format_help()

    full = build_parser()
    for name in _COMMANDS:
        assert sub_help(build_parser(name), name) == sub_help(full, name), name
    assert _command_of(["--debug", "plan", "x.yaml"]) == "plan"
    assert _command_of(["plan", "--help"]) == "plan"
    for argv in (["--help", "plan"], ["-h"], ["bogus", "plan"], [], ["x.yaml"]):
        assert _command_of(argv) is None, argv
    code = ("import sys; from longtake.commands.main import main; rc = main(sys.argv[1:]); "
            "print(sorted(m for m in sys.modules if m.startswith(('longtake.sweep', 'longtake.commands.report', "
            "'longtake.commands.import_mission', 'longtake.commands.export_mission', 'longtake.commands.sweep', "
            "'longtake.commands.plan', 'longtake.commands.run', 'longtake.commands.tune', 'multiprocessing.pool')))); "
            "sys.exit(rc)")
    r = subprocess.run([sys.executable, "-c", code, "check", "-q", str(SCN / "example1.yaml")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "[]", (r.stdout, r.stderr)


def test_the_command_ends_without_teardown_but_with_its_exit_handlers_and_output(tmp_path):
    """exit_process: the exit code, what was printed (not yet flushed into a pipe), the atexit
    handlers; a non-daemon thread still running is waited for, as by a normal exit."""
    code = ("import atexit, sys, threading, time; from longtake.commands.main import exit_process\n"
            "atexit.register(lambda: print('handler', flush=True))\n"
            "if sys.argv[1] == 'thread':\n"
            "    threading.Thread(target=lambda: (time.sleep(0.3), print('thread', flush=True))).start()\n"
            "print('printed', end=' '); exit_process(3)")
    for mode, expected in (("plain", "printed handler\n"), ("thread", "printed thread\nhandler\n")):
        r = subprocess.run([sys.executable, "-c", code, mode], capture_output=True, text=True, timeout=60)
        assert (r.returncode, r.stdout, r.stderr) == (3, expected, ""), mode
    # the command itself: its lines and exit code through `python -m longtake.commands.main`
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "check", str(SCN / "example1.yaml"),
                        str(tmp_path / "missing.yaml")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout.startswith(f"{SCN / 'example1.yaml'}: ok")
    assert r.stderr.strip().endswith("missing.yaml: file not found") and len(r.stderr.splitlines()) == 1
