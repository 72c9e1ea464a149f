"""`longtake check`: a summary per valid file, one stderr line and exit code 2 per bad one,
never a traceback."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from longtake.commands.main import main

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
ALL = sorted(SCENARIOS.glob("*.yaml"))

GOOD = """\
name: tiny
pois: {tree: [10, 5, 1]}
waypoints:
  - {position: [0, 0, 2], heading_deg: 0}
  - {position: [8, 0, 3], type: autonext, radius: 1.5, speed: 3, heading: tangent, elevation: {mode: constant, deg: -5}}
  - {position: [12, 6, 3], speed: 2, heading: {mode: poi, poi: tree}, elevation: {mode: poi, poi: tree}}
"""


@pytest.fixture
def good(tmp_path) -> Path:
    p = tmp_path / "tiny.yaml"
    p.write_text(GOOD)
    return p


def test_check_valid_file_prints_a_summary(good, capsys):
    assert main(["check", str(good)]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert f"{good}: ok" in out
    assert "tiny: 3 waypoints, 2 legs" in out
    assert "straight-line length 15.3 m" in out  # 8.06 + 7.21
    assert "POIs: tree" in out


@pytest.mark.parametrize(
    "text,expected",
    [
        (GOOD.replace("radius: 1.5", "radius: -1"), "waypoints[1].radius: an autonext waypoint needs a radius > 0, got -1"),
        (GOOD.replace("poi: tree}, elev", "poi: tre}, elev"), "waypoints[2].heading.poi: no POI named 'tre'"),
        (GOOD.replace("speed: 2,", "sped: 2,"), "waypoints[2].sped: unknown key (did you mean 'speed'?)"),
        (GOOD.replace("[12, 6, 3]", "[12, 6, .nan]"), "waypoints[2].position[2]: expected a finite number"),
        (GOOD.replace("- {position: [0, 0, 2],", "- {position: [0, 0, 2]"), "line "),
    ],
)
def test_check_bad_file_one_stderr_line_exit_2(tmp_path, text, expected):
    """Through a subprocess: an exception escaping ``main`` would show as a traceback there."""
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "check", str(p)], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"{p}: ")
    assert expected in lines[0]
    assert "Traceback" not in r.stderr


def test_check_missing_file_and_mixed_files(tmp_path, good, capsys):
    missing = tmp_path / "missing.yaml"
    assert main(["check", str(missing)]) == 2
    out, err = capsys.readouterr()
    assert err.strip() == f"{missing}: file not found"
    # a bad file among good ones: all checked, exit 2, the good one still summarised
    assert main(["check", str(good), str(missing)]) == 2
    out, err = capsys.readouterr()
    assert f"{good}: ok" in out and len(err.splitlines()) == 1


def test_usage_errors_exit_2(capsys):
    assert main([]) == 2
    assert main(["check"]) == 2
    assert main(["no-such-command"]) == 2
    capsys.readouterr()


def test_every_scenario_passes_check(capsys):
    assert main(["check", *map(str, ALL)]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.count(": ok") == len(ALL) >= 5


def test_real_process_prints_no_traceback(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text(GOOD.replace("type: autonext", "type: autonxt"))
    r = subprocess.run([sys.executable, "-m", "longtake", "check", str(p)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr.strip() == (
        f"{p}: waypoints[1].type: unknown waypoint type 'autonxt' (a string) (did you mean 'autonext'?); "
        "expected one of stop, lock, autonext"
    )


def test_the_scenario_loader_does_not_import_mujoco():
    # `longtake check` validates files without the simulator (MuJoCo costs ~0.3 s to import)
    code = "import sys, longtake.scenario; sys.exit(1 if 'mujoco' in sys.modules else 0)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_check_on_a_sweep_file_says_so_in_one_line_and_points_to_sweep(capsys):
    """A study is not a scenario: `check` (and `plan`, `run`) say so and name `longtake sweep`,
    where they listed the scenario keys its keys are not."""
    study = Path(__file__).resolve().parents[1] / "scenarios" / "studies" / "wind_robustness.yaml"
    assert main(["check", str(study)]) == 2
    assert capsys.readouterr().err.splitlines() == [
        f"{study}: a sweep file (a study of scenarios: x axes:), not a scenario: fly it with longtake sweep FILE --out DIR"]
