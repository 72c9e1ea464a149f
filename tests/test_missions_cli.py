"""Missions end to end: `longtake import` / `check` / `plan` / `run` on each format through a
subprocess, short flights, and the planned flight exported and imported back."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from longtake.missions import GeoHome, read_mission
from longtake.missions.export import export_mission
from longtake.scenario.writer import recorded_scenario
from longtake.planned import plan_scenario, write_plan_outputs
from longtake.planning.flight_plan import WaypointType
from longtake.run import RunOptions, run_scenario
from longtake.scenario.writer import mission_scenario_yaml
from longtake.scenario import load_scenario, parse_scenario

from support import dense_path, dist_to_polyline, make_kmz

FIX = Path(__file__).parent / "fixtures" / "missions"
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "longtake.commands.main", *map(str, args)], capture_output=True, text=True,
                          env=ENV, cwd=cwd, timeout=600)


@pytest.fixture(scope="module")
def kmz(tmp_path_factory):
    d = tmp_path_factory.mktemp("kmz")
    return {n: make_kmz(FIX / n, d / f"{n}.kmz") for n in ("wpml_relative", "wpml_wgs84")}


def test_import_writes_an_editable_scenario_for_each_format(tmp_path, kmz):
    for src, n_wp in ((FIX / "legacy_items.plan", 5), (FIX / "poi_orbit.csv", 5), (kmz["wpml_relative"], 5)):
        out = tmp_path / f"{Path(src).stem}.yaml"
        r = cli("import", src, "--out", out)
        assert r.returncode == 0, r.stderr
        assert "Traceback" not in r.stderr
        scn = load_scenario(out)
        assert len(scn.plan.waypoints) == n_wp and scn.geo_home is not None
        text = out.read_text()
        assert text.count("  - {name: ") == n_wp and text.count("   # ") >= n_wp  # a comment per waypoint
    r = cli("check", FIX / "feet_interpolate.csv", FIX / "amsl_yaw.plan", kmz["wpml_wgs84"])
    assert r.returncode == 0, r.stderr
    assert r.stdout.count(": ok") == 3


def test_plan_takes_a_mission_file_directly(tmp_path):
    r = cli("plan", FIX / "poi_orbit.csv", "--out", tmp_path / "o", "--no-plot")
    assert r.returncode == 0, r.stderr
    assert "R5" in r.stdout  # the leg table names the source rows
    for f in ("trajectory.json", "samples.csv", "metrics.json", "scenario.yaml"):
        assert (tmp_path / "o" / f).is_file()
    assert load_scenario(tmp_path / "o" / "scenario.yaml").geo_home == (45.5, 6.0, 0.0)


def test_run_a_plan_file_headless(tmp_path):
    """The README's `longtake run mission.plan`: flown to the end, tracking within centimetres."""
    r = cli("run", FIX / "orbit_roi.plan", "--no-video", "--no-progress", "--out", tmp_path / "f")
    assert r.returncode == 0, r.stderr
    import json

    m = json.loads((tmp_path / "f" / "metrics.json").read_text())
    assert m["flight"]["tracking_rms_m"] < 0.1
    assert m["flight"]["framing_rms_deg"] < 3.0
    assert "skipped 1 ComplexItem survey item" in r.stderr  # the warnings reach the user


@pytest.mark.parametrize("src", ["feet_interpolate.csv", "wpml_wgs84", "legacy_items.plan"])
def test_each_format_flies(tmp_path, kmz, src):
    """A short flight (3 s) of each format under the full controller, without a crash."""
    path = kmz[src] if src in kmz else FIX / src
    scn = load_scenario(path)
    res = run_scenario(scn, tmp_path, RunOptions(video=False, progress=False, plots=False, max_duration_s=3.0))
    f = res.metrics["flight"]
    assert f["tracking_rms_m"] < 0.1 and f["framing_rms_deg"] < 5.0





@pytest.mark.parametrize("fmt", ["qgc", "litchi"])
def test_export_and_import_back_gives_the_same_path(tmp_path, fmt):
    """Planned flight -> mission -> imported and planned again: both trajectories lie within the
    exported waypoint radius plus the chord tolerance of each other, and stop at the same places."""
    scn = load_scenario(FIX / "orbit_roi.plan")
    planned = plan_scenario(scn)
    out = tmp_path / "plan"
    write_plan_outputs(out, planned, plot=False)
    tol = 0.3
    ext = {"qgc": ".plan", "litchi": ".csv"}[fmt]
    legs = export_mission(out, fmt, tmp_path / f"back{ext}", recorded_scenario(out), tolerance=tol)
    assert len(legs) > len(scn.plan.waypoints)  # densified along the curves
    back = read_mission(tmp_path / f"back{ext}", home=GeoHome(*scn.geo_home))
    scn2 = parse_scenario(mission_scenario_yaml(back), "back.yaml")
    traj2 = plan_scenario(scn2).result.trajectory
    P1, P2 = dense_path(planned.result.trajectory), dense_path(traj2)
    bound = tol + tol + 0.05  # waypoint radius + chord tolerance + the planner's own slack
    assert dist_to_polyline(P2[::5], P1).max() < bound
    assert dist_to_polyline(P1[::5], P2).max() < bound
    stops1 = [w.position for w in scn.plan.waypoints if w.type is WaypointType.STOP]
    stops2 = [w.position for w in scn2.plan.waypoints if w.type is WaypointType.STOP]
    assert len(stops1) == len(stops2)
    np.testing.assert_allclose(stops1, stops2, atol=2e-3)
    modes = {w.heading.mode.value for w in scn2.plan.waypoints[1:]}
    assert "poi" in modes  # the ROI legs came back as POI legs


def test_export_cli_and_its_errors(tmp_path):
    r = cli("plan", FIX / "legacy_items.plan", "--out", tmp_path / "o", "--no-plot")
    assert r.returncode == 0, r.stderr
    r = cli("export", tmp_path / "o", "--format", "qgc", "--out", tmp_path / "m.plan")
    assert r.returncode == 0, r.stderr
    assert read_mission(tmp_path / "m.plan").home.alt_m == 584
    (tmp_path / "o" / "scenario.yaml").unlink()
    r = cli("export", tmp_path / "o", "--format", "litchi", "--out", tmp_path / "m.csv")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "scenario" in r.stderr
    assert not (tmp_path / "m.csv").exists()
    # a YAML scenario without geo.home needs --home
    r = cli("plan", Path(__file__).parents[1] / "scenarios" / "example1.yaml", "--out", tmp_path / "e", "--no-plot")
    assert r.returncode == 0, r.stderr
    r = cli("export", tmp_path / "e", "--format", "litchi", "--out", tmp_path / "e.csv")
    assert r.returncode == 2 and "geo.home" in r.stderr and "--home" in r.stderr
    r = cli("export", tmp_path / "e", "--format", "litchi", "--out", tmp_path / "e.csv", "--home", "45.5,6.0,0")
    assert r.returncode == 0, r.stderr
    assert read_mission(tmp_path / "e.csv", home=GeoHome(45.5, 6.0)).waypoints[0].name == "R1"


BAD = [
    ("bad.plan", '{"fileType": "Plan", "mission": {"version": 2, "plannedHomePosition": [47, 8, 400], '
                 '"items": [{"type": "SimpleItem", "command": 16, "frame": 10, "params": [0,0,0,0,47,8,10]}]}}',
     "mission.items[0].frame"),
    ("bad.csv", "latitude,longitude,altitude(m),heading(deg),curvesize(m),rotationdir,gimbalmode,gimbalpitchangle,"
                "altitudemode,speed(m/s),poi_latitude,poi_longitude,poi_altitude(m)\n45,6,5,0,0,0,0,0,0,3,0,0,0\n"
                "45.001,6,x,0,0,0,0,0,0,3,0,0,0\n", "line 3, column 3 (altitude)"),
    ("bad.wpml", '<?xml version="1.0"?><kml xmlns="http://www.opengis.net/kml/2.2" '
                 'xmlns:wpml="http://www.dji.com/wpmz/1.0.2"><Document><Folder></Folder></Document></kml>',
     "Folder/Placemark"),
]


def test_bad_files_one_line_exit_2_nothing_written(tmp_path):
    """import, check and plan on a bad file of each format: one line naming the file and the
    JSON path, CSV line and column or XML element; exit 2; no output left behind."""
    paths = []
    for name, text, where in BAD:
        p = tmp_path / name
        p.write_text(text)
        paths.append(p)
        out = tmp_path / f"{name}.yaml"
        r = cli("import", p, "--out", out)
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and str(p) in lines[0] and where in lines[0] and "Traceback" not in r.stderr
        assert not out.exists()
    r = cli("check", *paths)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 3 and all(str(p) in ln and w in ln for p, ln, (_, _, w) in zip(paths, lines, BAD))
    r = cli("plan", paths[0], "--out", tmp_path / "o")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "frame" in r.stderr
    assert not (tmp_path / "o").exists()
