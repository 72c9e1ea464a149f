"""Malformed inputs to every command, beyond the scenario files tests/test_fuzz.py mutates: output
paths that are folders, files or under a file; mission and trajectory files of the wrong shape or
nested too deeply; a metrics.json, samples.csv or tuned settings file that is not what longtake
writes; video sizes and horizons out of range; sweeps too large to expand. Each was a crash
(exit 70, a traceback's last line), a hang or silently ignored before; each must now be one line
on stderr naming the file or the option and the field, exit 2, and nothing written.

The command line runs in this process (``main``: an exception that is no LongtakeError returns
70 there, so exit 2 tells a refusal from a crash); the two cases whose symptom was a warning on
stderr run in a subprocess.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from longtake.commands.main import main

ROOT = Path(__file__).resolve().parents[1]
SCN = ROOT / "scenarios"
FIX = Path(__file__).parent / "fixtures" / "missions"


def _refused(capsys, argv, *expect: str, absent=()) -> str:
    """Run ``longtake argv``: exit 2, one stderr line holding every ``expect``, nothing at ``absent``."""
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2, (rc, err)
    assert len(err.splitlines()) == 1, err
    for e in expect:
        assert e in err, (e, err)
    for p in absent:
        assert not Path(p).exists(), p
    return err


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> Path:
    """example1 planned (no plot): trajectory.json, samples.csv, metrics.json, scenario.yaml."""
    out = tmp_path_factory.mktemp("planned") / "example1"
    assert main(["plan", str(SCN / "example1.yaml"), "--out", str(out), "--no-plot"]) == 0
    return out


@pytest.fixture
def copy_of(planned, tmp_path):
    def make(name: str = "cor") -> Path:
        dst = tmp_path / name
        shutil.copytree(planned, dst)
        return dst
    return make


# ------------------------------------------------------------------------------ output paths
def test_a_file_output_that_is_a_folder_or_under_a_file_is_one_line(tmp_path, capsys, planned):
    """import, export and tune write one file each (atomically): a folder there, or a file where
    its folder should be, was an OSError escaping as exit 70."""
    folder = tmp_path / "folder"
    folder.mkdir()
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    plan = FIX / "legacy_items.plan"
    _refused(capsys, ["import", plan, "--out", folder], f"{folder}: is a folder; expected the path of a file")
    _refused(capsys, ["import", plan, "--out", a_file / "s.yaml"], f"{a_file} is a file, not a folder",
             absent=[a_file / "s.yaml"])
    _refused(capsys, ["export", planned, "--format", "litchi", "--home", "45,6,0", "--out", folder], "is a folder")
    assert list(folder.iterdir()) == []  # no temporary left beside
    tune = ["tune", "--hp", "6", "--hu", "2", "--particles", "2", "--iterations", "1", "--workers", "1", "--no-progress"]
    _refused(capsys, [*tune, "--out", folder], f"{folder}: --out: is a folder")
    _refused(capsys, [*tune, "--out", a_file / "t.json"], "--out:", f"{a_file} is a file, not a folder")
    # --figures checked before the search: no settings file written when the figures cannot be
    _refused(capsys, [*tune, "--out", tmp_path / "t.json", "--figures", a_file], f"{a_file}: --figures: exists and is not a folder",
             absent=[tmp_path / "t.json"])


def test_an_empty_out_is_refused_not_taken_for_the_default(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _refused(capsys, ["plan", SCN / "example1.yaml", "--out", ""], "--out: expected a path, got an empty one",
             absent=[tmp_path / "renders"])


def test_a_sweep_into_a_file_is_refused_before_any_run_flies(tmp_path, capsys):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"scenarios: [{SCN / 'orbit_short.yaml'}]\n")
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    _refused(capsys, ["sweep", sweep, "--out", a_file, "--workers", "1", "--no-progress"],
             f"{a_file}: --out: exists and is not a folder")
    assert a_file.read_text() == "x"


# ------------------------------------------------------------------------------ run options
@pytest.mark.parametrize("flag, value, message", [
    ("--width", "0", "--width: must be an even whole number of pixels in [16, 7680], got 0"),    # was ignored
    ("--width", "3", "--width: must be an even whole number of pixels in [16, 7680], got 3"),    # was exit 3, late
    ("--height", "-2", "--height: must be an even whole number of pixels in [16, 7680], got -2"),  # was exit 70
    ("--fps", "0", "--fps: must be a whole number of frames per second in [1, 240], got 0"),    # was ignored
])
def test_run_video_options_follow_the_scenario_files_render_rules(flag, value, message, tmp_path, capsys):
    _refused(capsys, ["run", SCN / "example1.yaml", flag, value, "--out", tmp_path / "o", "--no-progress"],
             str(SCN / "example1.yaml"), message, absent=[tmp_path / "o"])


# ------------------------------------------------------------------------------ mission and trajectory files
def test_mission_json_with_a_huge_integer_or_deep_nesting_is_one_line(tmp_path, capsys):
    item = '{"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, 0, 47, 8, 10]}'
    big = tmp_path / "big.plan"
    big.write_text('{"fileType": "Plan", "mission": {"version": 2, "plannedHomePosition": [47, 8, 1' + "0" * 400
                   + f'], "items": [{item}]}}}}')
    deep = tmp_path / "deep.plan"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    for cmd in (["import", big, "--out", tmp_path / "b.yaml"], ["check", big]):
        _refused(capsys, cmd, f"{big}: mission.plannedHomePosition[2]: expected a finite number, got an integer of 401 "
                              "digits", absent=[tmp_path / "b.yaml"])
    for cmd in (["import", deep, "--out", tmp_path / "d.yaml"], ["check", deep]):
        _refused(capsys, cmd, f"{deep}: JSON nested too deeply", absent=[tmp_path / "d.yaml"])


def test_a_mission_height_near_the_float_range_is_one_line(tmp_path):
    """In a subprocess: numpy's "overflow encountered in dot" (the distance to the previous
    waypoint) was printed above the refusal."""
    item = '{"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, 0, %s, 8, %s]}'
    plan = tmp_path / "high.plan"
    plan.write_text('{"fileType": "Plan", "mission": {"version": 2, "plannedHomePosition": [47, 8, 400], "items": ['
                    + item % (47, 10) + ", " + item % (47.001, "1e308") + "]}}")
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "check", str(plan)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip() == (f"{plan}: waypoints[2].position: lies 1e+308 m from the first waypoint; the world is "
                                "100 km in radius around the first waypoint (a typo in a coordinate?)")


def test_export_refuses_a_trajectory_json_of_the_wrong_shape(copy_of, tmp_path, capsys):
    """A JSON list there was an AttributeError (exit 70)."""
    d = copy_of()
    (d / "trajectory.json").write_text("[]")
    _refused(capsys, ["export", d, "--format", "litchi", "--home", "45,6,0", "--out", tmp_path / "m.csv"],
             f"{d / 'trajectory.json'}: not a trajectory.json of longtake plan", absent=[tmp_path / "m.csv"])


# ------------------------------------------------------------------------------ report
@pytest.mark.parametrize("metrics, field", [
    ({"plan": {"legs": "x"}}, "plan.legs: expected a list of legs, got 'x'"),
    ({"plan": {"legs": [1]}}, "plan.legs[0]: expected a mapping, got 1"),
    ({"plan": {"legs": [{"duration_s": "a"}]}}, "plan.legs[0].duration_s: expected a number or null, got 'a'"),
    ({"plan": {"legs": [{"active": [1]}]}}, "plan.legs[0].active: expected a list of constraint names"),
    ({"plan": {"limits": "x"}}, "plan.limits: expected a mapping or null, got 'x'"),
    ({"plan": {"duration_s": "x"}, "flight": {}}, "plan.duration_s: expected a number or null"),
    ({"plan": {}, "flight": []}, "flight: expected a mapping or null, got []"),
    ({"plan": {}, "flight": {"video": True, "fps": "x"}}, "flight.fps: expected a number or null"),
    ({"plan": {}, "expect": {"framing_rms_deg": None}}, "expect.framing_rms_deg: expected a number, got None"),
    ({"plan": {}, "expect": []}, "expect: expected a mapping or null"),
])
def test_report_names_the_field_of_a_malformed_metrics_json(metrics, field, tmp_path, capsys):
    d = tmp_path / "rep"
    d.mkdir()
    (d / "metrics.json").write_text(json.dumps(metrics))
    _refused(capsys, ["report", d], f"{d / 'metrics.json'}: {field}", absent=[d / "report.html"])


def test_report_refuses_a_metrics_json_nested_too_deeply(tmp_path, capsys):
    d = tmp_path / "rep"
    d.mkdir()
    (d / "metrics.json").write_text('{"plan": ' + "[" * 100_000 + "]" * 100_000 + "}")
    _refused(capsys, ["report", d], f"{d / 'metrics.json'}: nested too deeply", absent=[d / "report.html"])


@pytest.mark.parametrize("text, missing", [("", "missing t, vx, vy, vz, jx, jy, jz"), ("t,x\n0,1\n", "missing vx,")])
def test_report_names_the_columns_a_samples_csv_lacks_in_one_line(text, missing, copy_of):
    """In a subprocess: the empty file also printed numpy's "input contained no data" warning."""
    d = copy_of()
    (d / "samples.csv").write_text(text)
    (d / "report.html").unlink()
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "report", str(d)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == (f"{d / 'samples.csv'}: header: expected the columns t, vx, vy, vz, jx, jy, jz; "
                                f"{missing}" + ("" if text == "" else " vy, vz, jx, jy, jz"))
    assert not (d / "report.html").exists()


# ------------------------------------------------------------------------------ tuned settings and horizons
@pytest.mark.parametrize("doc, message", [
    ('{"settings": []}', "expected a mapping of MPC settings, got list"),            # was accepted: the defaults
    ('{"settings": {"model": 3}}', "model must be the virtual model's parameters"),  # was accepted
    ('{"settings": {"hp": 100000000000}}', "hp must be a whole number of MPC steps in [1, 100]"),  # a hang in run
    ("[" * 100_000 + "]" * 100_000, "maximum recursion depth"),                      # was exit 70
])
def test_check_refuses_a_malformed_tuned_settings_file(doc, message, tmp_path, capsys):
    tuning = tmp_path / "tuned.json"
    tuning.write_text(doc)
    scn = tmp_path / "s.yaml"
    scn.write_text((SCN / "example1.yaml").read_text() + f"\ncamera_control: {{tuning: {tuning}}}\n")
    _refused(capsys, ["check", scn], f"{scn}: camera_control.tuning: tuned settings file {tuning} is malformed",
             message)


def test_tune_refuses_a_horizon_past_hp_max_before_searching(tmp_path, capsys):
    """``--hp 1000`` built prediction matrices of 1000 steps for every particle (a hang for 1e20)."""
    from longtake.control.mpc import HP_MAX, MPCSettings
    from longtake.control.virtual_model import HeadingControlError

    _refused(capsys, ["tune", "--hp", "6,1000", "--hu", "2", "--workers", "1", "--no-progress", "--out", tmp_path / "t.json"],
             f"hp must be a whole number of MPC steps in [1, {HP_MAX}], got 1000", absent=[tmp_path / "t.json"])
    assert MPCSettings(hp=HP_MAX, hu=1).hp == HP_MAX
    with pytest.raises(HeadingControlError):
        MPCSettings(hp=HP_MAX + 1, hu=1)


# ------------------------------------------------------------------------------ sweeps
@pytest.mark.parametrize("body, message", [
    ("repeats: 1000000000\n", "repeats: the sweep expands into 1,000,000,000 runs (1 scenarios x 1 axis combinations x "
                              "1,000,000,000 repeats), above the 100,000"),
    ("axes: {sim.mass_error: [%s], limits.speed_max: [%s]}\n" % (", ".join(f"{i * 1e-4:g}" for i in range(1000)),
                                                                 ", ".join(str(i) for i in range(1, 201))),
     "axes: the sweep expands into 200,000 runs"),
    ("random: {sim.mass_error: {uniform: [-1.0e308, 1.0e308]}}\n",  # was an OverflowError in numpy, exit 70
     "random.sim.mass_error.uniform: expected a range high - low within the float range"),
    ("base_seed: 99999999999999999999999\n", "base_seed: expected a whole number <= 9223372036854775807"),
])
def test_sweeps_too_large_or_out_of_range_are_refused_at_once(body, message, tmp_path, capsys):
    """The runs were expanded (and each validated, 2 ms) before: 1e9 repeats never returned."""
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"scenarios: [{SCN / 'orbit_short.yaml'}]\n" + body)
    _refused(capsys, ["sweep", sweep, "--out", tmp_path / "o", "--workers", "1", "--no-progress"],
             f"{sweep}: {message}", absent=[tmp_path / "o"])
    if "repeats" in body:  # --repeats replaces the file's after parsing: refused the same
        sweep.write_text(f"scenarios: [{SCN / 'orbit_short.yaml'}]\n")
        _refused(capsys, ["sweep", sweep, "--out", tmp_path / "o", "--repeats", "1000000000", "--no-progress"],
                 "repeats: the sweep expands into 1,000,000,000 runs", absent=[tmp_path / "o"])


def test_a_result_json_not_of_longtake_is_run_again_not_a_crash(tmp_path):
    """A finished run's result.json is read back to skip it; one that is JSON but not a result
    (a list, a mapping without status) raised a KeyError in the rows; now the run flies again."""
    from longtake.sweep import Engine, parse_sweep, run_sweep
    from longtake.sweep.runner import RESULT_FILE
    from longtake.sweep.spec import expand_runs

    class Recording(Engine):
        name = "recording"

        def __init__(self):
            self.items = []

        def unordered(self, fn, items):
            for i, (run, _) in enumerate(items):
                self.items.append(run.run_id)
                yield i, True, {"run_id": run.run_id, "status": "ok", "error": "", "wall_s": 0.0,
                                "metrics": {"flight.flown_s": 1.0}}

    spec = parse_sweep(f"scenarios: [{SCN / 'orbit_short.yaml'}]\nrepeats: 3\n", file=str(tmp_path / "s.yaml"))
    ids = [r.run_id for r in expand_runs(spec)]
    for rid, text in zip(ids, ["[]", '{"status": "ok"}', '{"run_id": "x", "status": "ok", "error": "", '
                                                          '"wall_s": 1.0, "metrics": {}}']):
        (tmp_path / "o" / "runs" / rid).mkdir(parents=True)
        (tmp_path / "o" / "runs" / rid / RESULT_FILE).write_text(text)
    engine = Recording()
    res = run_sweep(spec, tmp_path / "o", engine, progress=False, write=False)
    assert engine.items == ids[:2]                 # the two that are not results fly again
    assert (res.ran, res.skipped, res.failed, len(res.rows)) == (2, 1, 0, 3)
    assert json.loads((tmp_path / "o" / "runs" / ids[0] / RESULT_FILE).read_text())["status"] == "ok"


def test_a_sweep_of_a_binary_file_a_folder_or_a_mission_file_is_one_line(tmp_path, capsys):
    """A scenario that is not UTF-8 was a UnicodeDecodeError and a glob matching a folder an
    IsADirectoryError (exit 70); a mission file was read as YAML ("fileType: unknown key")."""
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"name: x\n\x80\x81\n")
    (tmp_path / "a_folder.yaml").mkdir()
    sweep = tmp_path / "s.yaml"
    cases = [(f"[{binary}]", f"{binary}: line 2: byte 0x80 at column 1 is not UTF-8"),
             (f"['{tmp_path}/a_folder*']", f"{sweep}: scenarios[0]: no scenario file matches"),
             (f"[{FIX / 'legacy_items.plan'}]", f"{sweep}: scenarios: {FIX / 'legacy_items.plan'} is a QGroundControl "
                                                ".plan mission; a sweep sets the fields of scenario YAML files")]
    for scenarios, message in cases:
        sweep.write_text(f"scenarios: {scenarios}\n")
        _refused(capsys, ["sweep", sweep, "--out", tmp_path / "o", "--workers", "1", "--no-progress"], message,
                 absent=[tmp_path / "o"])


def test_run_rerun_without_rerun_sdk_is_refused_before_the_flight(monkeypatch, tmp_path, capsys):
    """The missing extra was found only when flight.rrd was written, after the whole flight."""
    import longtake.run
    from longtake.errors import LongtakeError
    from longtake.run import RunOptions

    monkeypatch.setitem(sys.modules, "rerun", None)   # `import rerun` fails, find_spec finds none
    with pytest.raises(LongtakeError, match="needs rerun-sdk"):
        RunOptions(rerun=True)

    def no_planning(*a, **k):
        raise AssertionError("planned although --rerun cannot be honoured")

    monkeypatch.setattr(longtake.run, "plan_scenario", no_planning)
    _refused(capsys, ["run", SCN / "example1.yaml", "--no-video", "--rerun", "--out", tmp_path / "o"],
             "--rerun: needs rerun-sdk: pip install 'longtake[rerun]'", absent=[tmp_path / "o"])


def test_a_southern_home_after_a_space_is_a_value_not_an_option(planned, tmp_path, capsys):
    """``--home -33.86,151.21,0`` was refused ("expected one argument"): argparse took the value
    for an option; only ``--home=-33.86,...`` worked."""
    out = tmp_path / "m.csv"
    assert main(["export", str(planned), "--format", "litchi", "--home", "-33.86,151.21,0", "--out", str(out)]) == 0, \
        capsys.readouterr().err
    first = out.read_text().splitlines()[1].split(",")
    assert abs(float(first[0]) + 33.86) < 1e-3 and abs(float(first[1]) - 151.21) < 1e-3


def test_file_names_that_are_not_utf8_are_written_as_escapes(tmp_path):
    """A mission and a scenario whose file names are Latin-1 bytes (kept by Python as lone
    surrogates) import and plan: the names, descriptions and comment lines derived from them
    show the bytes as \\xe9 escapes (they crashed, exit 70, where UTF-8 text was written).
    Through the command itself: its stderr escapes such names as Python's does."""
    import os

    mission = os.fsdecode(bytes(tmp_path) + b"/m\xe9.csv")
    shutil.copy(FIX / "poi_orbit.csv", mission)
    imported = tmp_path / "imported.yaml"
    cmd = [sys.executable, "-m", "longtake"]
    p = subprocess.run(cmd + ["import", mission, "--out", str(imported)], capture_output=True, timeout=300)
    assert p.returncode == 0, p.stderr
    text = imported.read_text(encoding="utf-8")
    assert "/m\\xe9.csv (Litchi CSV)" in text and "name: m\\xe9" in text
    scenario = os.fsdecode(bytes(tmp_path) + b"/sc\xe9.yaml")
    shutil.copy(imported, scenario)
    p = subprocess.run(cmd + ["plan", scenario, "--out", str(tmp_path / "out")], capture_output=True, timeout=300)
    assert p.returncode == 0, p.stderr
    first = (tmp_path / "out" / "scenario.yaml").read_text(encoding="utf-8").splitlines()[0]
    assert first.endswith("/sc\\xe9.yaml")


def test_export_refuses_a_tolerance_below_what_the_missions_hold(tmp_path, capsys, planned):
    """--tolerance 1e-300 was accepted: radii are written to the millimetre (0.0004 m became
    radius 0) and waypoints within 1 mm merged, so the export claimed a precision it cannot hold.
    Under 1 cm it is one line, exit 2, no file; 1 cm itself writes a mission."""
    from longtake.missions import GeoHome, read_mission
    from longtake.missions.export import TOLERANCE_MIN_M

    out = tmp_path / "m.csv"
    for tol in ("1e-300", "0.0004", "0.009"):
        _refused(capsys, ["export", planned, "--format", "litchi", "--home", "45,6,0", "--out", out, "--tolerance", tol],
                 "--tolerance: expected at least 0.01 m", absent=[out])
    assert main(["export", str(planned), "--format", "litchi", "--home", "45,6,0", "--out", str(out),
                 "--tolerance", str(TOLERANCE_MIN_M)]) == 0
    back = read_mission(out, home=GeoHome(45.0, 6.0))
    assert len(back.waypoints) > 2
