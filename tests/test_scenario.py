"""Scenario files: every bad input gives one line naming the file, the field path and what was
expected; valid files load into SI units and radians; every file in scenarios/ loads."""
from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from longtake.errors import LongtakeError, ScenarioError
from longtake.planning import AngleMode, WaypointType
from longtake.scenario import ExpectSpec, SimSpec, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
FILE = "scenarios/x.yaml"

BASE = {
    "name": "t",
    "limits": {"speed_max": 6.0, "camera_rate_max_deg": 20},
    "wind": [1.0, 0.0, 0.0],
    "pois": {"statue": [25.0, 12.0, 3.0]},
    "waypoints": [
        {"name": "W0", "position": [0, 0, 2], "type": "stop", "heading_deg": 90, "elevation_deg": -5},
        {"name": "W1", "position": [15, 0, 4], "type": "autonext", "radius": 2.0, "speed": 5.0,
         "corridor": 3.0, "heading": {"mode": "tangent"}, "elevation": {"mode": "constant", "deg": -10}},
        {"name": "W2", "position": [25, 5, 5], "type": "lock", "speed": 4.0,
         "heading": {"mode": "smooth"}, "elevation": {"mode": "smooth"}},
        {"name": "W3", "position": [30, 20, 5], "type": "stop", "speed": 3.0,
         "heading": {"mode": "poi", "poi": "statue"}, "elevation": {"mode": "poi", "poi": "statue"}},
    ],
}


def doc(**changes) -> dict:
    """A deep copy of BASE with ``changes`` applied: keys are paths like 'waypoints.1.radius';
    a value of ``DEL`` removes the key."""
    d = copy.deepcopy(BASE)
    for path, value in changes.items():
        parts = path.split("__")
        node = d
        for p in parts[:-1]:
            node = node[int(p)] if isinstance(node, list) else node[p]
        last = parts[-1]
        key = int(last) if isinstance(node, list) else last
        if value is DEL:
            del node[key]
        else:
            node[key] = value
    return d


DEL = object()


def error_of(d) -> ScenarioError:
    text = d if isinstance(d, str) else yaml.safe_dump(d, sort_keys=False)
    with pytest.raises(ScenarioError) as ei:
        parse_scenario(text, file=FILE)
    return ei.value


def test_base_document_is_valid():
    s = parse_scenario(yaml.safe_dump(BASE), file=FILE)
    assert s.plan.n_legs == 3


# (changes, field path, message substring)
BAD = [
    # unknown keys, at every level, with the closest known key suggested
    ({"limts": {}}, "limts", "did you mean 'limits'"),
    ({"limits__sped_max": 3.0}, "limits.sped_max", "did you mean 'speed_max'"),
    ({"waypoints__1__radus": 2.0}, "waypoints[1].radus", "did you mean 'radius'"),
    ({"waypoints__1__heading": {"mode": "tangent", "deg": 3}}, "waypoints[1].heading.deg", "belongs to mode constant"),
    ({"waypoints__2__heading": {"mode": "smooth", "too_deg": 3}}, "waypoints[2].heading.too_deg", "did you mean 'to_deg'"),
    ({"wind": {"mean": [0, 0, 0], "gusts": {"intensty": 1.0}}}, "wind.gusts.intensty", "did you mean 'intensity'"),
    ({"wind": {"maen": [0, 0, 0]}}, "wind.maen", "did you mean 'mean'"),
    ({"render": {"widht": 640}}, "render.widht", "did you mean 'width'"),
    ({"sim": {"physics_step": 0.001}}, "sim.physics_step", "unknown key"),
    ({"camera_control": {"controler": "pd"}}, "camera_control.controler", "did you mean 'controller'"),
    ({"expect": {"framing_rms_dg": 1.0}}, "expect.framing_rms_dg", "did you mean 'framing_rms_deg'"),
    # NaN and inf
    ({"waypoints__1__speed": float("nan")}, "waypoints[1].speed", "finite"),
    ({"waypoints__2__position": [25, float("inf"), 5]}, "waypoints[2].position[1]", "finite"),
    ({"limits__jerk_max": float("nan")}, "limits.jerk_max", "finite"),
    ({"pois__statue": [1, float("nan"), 2]}, "pois.statue[1]", "finite"),
    # wrong types
    ({"waypoints__1__speed": "fast"}, "waypoints[1].speed", "expected a number [m/s], got 'fast' (a string)"),
    ({"waypoints__1__speed": True}, "waypoints[1].speed", "(a boolean)"),
    ({"waypoints__2__position": [25, 5]}, "waypoints[2].position", "list of 3 numbers"),
    ({"horizon": 2.5}, "horizon", "expected an integer number of waypoints, got 2.5"),
    ({"render": {"quality": 3}}, "render.quality", "expected true or false"),
    ({"waypoints": {"W0": [0, 0, 0]}}, "waypoints", "expected a list of waypoints"),
    ({"wind": "calm"}, "wind", "expected a mean wind"),
    ({"waypoints__1": [15, 0, 4]}, "waypoints[1]", "expected a mapping"),
    # geometry and references
    ({"waypoints__2__position": [15, 0, 4]}, "waypoints[2].position", "coincides with waypoints[1] (W1)"),
    ({"waypoints__2__position": [25, 5, -0.25]}, "waypoints[2].position",
     "W2 lies 0.25 m below the ground (z = -0.25 m); expected z >= 0 m"),
    ({"waypoints__0__position": [0, 0, -1e-3]}, "waypoints[0].position", "W0 lies 0.001 m below the ground"),
    ({"waypoints__3__heading": {"mode": "poi", "poi": "statu"}}, "waypoints[3].heading.poi",
     "no POI named 'statu' (did you mean 'statue'?); defined: statue"),
    ({"pois": DEL}, "waypoints[3].heading.poi", "no POI is defined"),
    # camera modes missing parameters, unknown modes
    ({"waypoints__1__elevation": {"mode": "constant"}}, "waypoints[1].elevation.deg", "mode 'constant' needs 'deg'"),
    ({"waypoints__1__heading": {"mode": "ramp", "from_deg": 0}}, "waypoints[1].heading.to_deg", "needs 'to_deg'"),
    ({"waypoints__3__heading": {"mode": "poi"}}, "waypoints[3].heading.poi", "needs 'poi'"),
    ({"waypoints__1__heading": "constant"}, "waypoints[1].heading", "needs parameters"),
    ({"waypoints__1__heading": {"deg": 3}}, "waypoints[1].heading.mode", "required, missing"),
    ({"waypoints__1__heading": {"mode": "tangnet"}}, "waypoints[1].heading.mode", "did you mean 'tangent'"),
    ({"waypoints__1__heading": "orbit"}, "waypoints[1].heading", "unknown camera mode 'orbit'"),
    ({"waypoints__1__elevation": {"mode": "constant", "deg": -95}}, "waypoints[1].elevation.deg", "must be in [-90, 90] deg, got -95"),
    # waypoint types and radii
    ({"waypoints__1__type": "autonxt"}, "waypoints[1].type", "did you mean 'autonext'"),
    ({"waypoints__1__radius": DEL}, "waypoints[1].radius", "an autonext waypoint needs a radius > 0"),
    ({"waypoints__1__radius": 0}, "waypoints[1].radius", "an autonext waypoint needs a radius > 0, got 0"),
    ({"waypoints__2__radius": 1.0}, "waypoints[2].radius", "only autonext waypoints take a radius"),
    # negative speeds and limits
    ({"waypoints__1__speed": -2}, "waypoints[1].speed", "must be in [0.01, 100] m/s, got -2"),
    ({"waypoints__2__speed": DEL}, "waypoints[2].speed", "required, missing"),
    ({"waypoints__1__corridor": -1.0}, "waypoints[1].corridor", "must be in [0.01, 100000] m, got -1.0"),
    ({"limits__acc_max": -1}, "limits.acc_max", "must be in [0.01, 100] m/s^2, got -1"),
    ({"limits__camera_rate_max_deg": 0}, "limits.camera_rate_max_deg", "must be in [0.001, 3600] deg/s, got 0"),
    ({"limits__drag": -0.1}, "limits.drag", "must be in [0, 10] 1/s, got -0.1"),
    ({"wind": {"gusts": {"intensity": -1}}}, "wind.gusts.intensity", "must be in [0, 50] m/s"),
    # the start and the plan's size
    ({"waypoints__0__type": "lock"}, "waypoints[0].type", "the start W0 must be a stop waypoint, got 'lock'"),
    ({"waypoints__0__speed": 2.0}, "waypoints[0].speed", "W0 is the start"),
    ({"waypoints__2__heading_deg": 10}, "waypoints[2].heading_deg", "only the start W0 takes heading_deg"),
    ({"waypoints__0__elevation_deg": 120}, "waypoints[0].elevation_deg", "must be in [-90, 90] deg, got 120"),
    ({"waypoints": [BASE["waypoints"][0]]}, "waypoints", "at least 2 waypoints"),
    ({"waypoints": DEL}, "waypoints", "required, missing"),
    ({"waypoints__2__position": DEL}, "waypoints[2].position", "required, missing"),
    ({"waypoints__2__name": "W1"}, "waypoints[2].name", "already the name of waypoints[1]"),
    ({"horizon": 0}, "horizon", "must be an integer number of waypoints in [1, 10000], got 0"),
    # run settings
    ({"sim": {"control_dt": 0.0055}}, "sim.control_dt", "whole multiple of sim.physics_dt"),
    ({"sim": {"mpc_dt": 0.1025, "control_dt": 0.005}}, "sim.mpc_dt", "whole multiple of sim.control_dt"),
    ({"sim": {"physics_dt": -0.001}}, "sim.physics_dt", "must be in [1e-05, 10] s"),
    ({"render": {"width": 641}}, "render.width", "even"),
    ({"camera_control": {"controller": "foh"}}, "camera_control.controller", "expected one of foh_mpc"),
    ({"camera_control": {"tuning": "no_such_tuning.json"}}, "camera_control.tuning", "tuning file not found"),
    ({"expect": {"framing_rms_deg": -1.0}}, "expect.framing_rms_deg", "must be >= 0"),
    ({"seed": -3}, "seed", "in [0, 9223372036854775807], got -3"),
]


@pytest.mark.parametrize("changes,field,substring", BAD, ids=[b[1] + ":" + b[2][:30] for b in BAD])
def test_bad_input_gives_one_line_naming_file_field_and_expectation(changes, field, substring):
    e = error_of(doc(**changes))
    text = str(e)
    assert "\n" not in text
    assert e.file == FILE and e.field == field
    assert text.startswith(f"{FILE}: {field}: ")
    assert substring in e.message, text
    assert isinstance(e, LongtakeError)


def test_issue_example_message_exactly():
    d = doc(waypoints__1__radius=-1)
    assert str(error_of(d)) == "scenarios/x.yaml: waypoints[1].radius: an autonext waypoint needs a radius > 0, got -1"


def test_yaml_nan_and_inf_literals_are_rejected():
    text = yaml.safe_dump(BASE).replace("speed: 5.0", "speed: .nan")
    assert error_of(text).field == "waypoints[1].speed"
    text = yaml.safe_dump(BASE).replace("speed_max: 6.0", "speed_max: .inf")
    e = error_of(text)
    assert e.field == "limits.speed_max" and "finite" in e.message


def test_yaml_syntax_error_names_the_line(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("name: t\nwaypoints:\n  - {name: W0, position: [0, 0, 2]\n  - name: W1\n")
    with pytest.raises(ScenarioError) as ei:
        load_scenario(p)
    e = ei.value
    assert e.file == str(p) and e.field.startswith("line ") and "YAML syntax error" in e.message
    assert "\n" not in str(e)
    assert int(e.field.split()[1]) in (3, 4, 5)


def test_duplicate_key_is_an_error_with_its_line():
    text = "name: t\nhorizon: 2\nhorizon: 3\nwaypoints: []\n"
    e = error_of(text)
    assert e.field == "line 3" and "duplicate key 'horizon'" in e.message


def test_missing_file_and_empty_file(tmp_path):
    with pytest.raises(ScenarioError) as ei:
        load_scenario(tmp_path / "nope.yaml")
    assert str(ei.value) == f"{tmp_path / 'nope.yaml'}: file not found"
    (tmp_path / "empty.yaml").write_text("# nothing\n")
    with pytest.raises(ScenarioError, match="empty"):
        load_scenario(tmp_path / "empty.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match=r"\(top level\): expected a mapping"):
        load_scenario(tmp_path / "list.yaml")


def test_valid_file_converts_degrees_and_applies_defaults():
    d = doc(waypoints__1__heading={"mode": "ramp", "from_deg": 0, "to_deg": 360})
    s = parse_scenario(yaml.safe_dump(d), file=FILE)
    plan = s.plan
    assert s.name == "t" and plan.name == "t"
    assert plan.initial_heading == pytest.approx(math.pi / 2, abs=1e-15)
    assert plan.initial_elevation == pytest.approx(math.radians(-5), abs=1e-15)
    assert [w.type for w in plan.waypoints] == [WaypointType.STOP, WaypointType.AUTONEXT, WaypointType.LOCK, WaypointType.STOP]
    w1 = plan.waypoints[1]
    assert w1.heading.mode is AngleMode.RAMP and w1.heading.start == 0.0
    assert w1.heading.end == pytest.approx(2 * math.pi, abs=1e-15)  # a full turn survives (signed excursion)
    assert w1.elevation.value == pytest.approx(math.radians(-10), abs=1e-15)
    assert plan.waypoints[3].heading.poi == "statue"
    np.testing.assert_array_equal(plan.waypoints[3].heading.poi_position, [25.0, 12.0, 3.0])
    # limits: given ones converted, absent ones from planning's Limits defaults
    assert plan.limits.speed_max == 6.0
    assert plan.limits.camera_rate_max == pytest.approx(math.radians(20), abs=1e-15)
    assert plan.limits.jerk_max == 4.0 and plan.limits.drag == 0.25
    np.testing.assert_array_equal(plan.wind, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(s.wind.mean, [1.0, 0.0, 0.0])
    assert s.wind.gust_intensity == 0.0 and not s.wind.has_gusts
    assert plan.horizon is None and s.seed == 0
    assert (s.render.width, s.render.height, s.render.fps, s.render.quality, s.render.enabled) == (640, 360, 30, False, True)
    assert s.sim == SimSpec() and s.sim.control_steps_per_mpc == 20 and s.sim.physics_steps_per_control == 5
    assert s.camera.controller == "foh_mpc" and s.camera.tuning is None
    assert s.expect.bounds() == {}


def test_wind_mapping_with_gusts_defaults_seed_to_the_scenario_seed():
    d = doc(wind={"mean": [0, 2, 0], "gusts": {"intensity": 0.5, "time_constant_s": 3.0}}, seed=42)
    s = parse_scenario(yaml.safe_dump(d), file=FILE)
    np.testing.assert_array_equal(s.wind.mean, [0, 2, 0])
    assert (s.wind.gust_intensity, s.wind.gust_time_constant, s.wind.seed) == (0.5, 3.0, 42)
    d["wind"]["gusts"]["seed"] = 7
    assert parse_scenario(yaml.safe_dump(d), file=FILE).wind.seed == 7


def test_scientific_notation_reads_as_a_number_and_shorthand_modes():
    text = yaml.safe_dump(doc(sim={"physics_dt": 0.0025})).replace("0.0025", "2.5e-3")
    assert "2.5e-3" in text
    s = parse_scenario(text, file=FILE)
    assert s.sim.physics_dt == 0.0025
    text = yaml.safe_dump(doc(sim={"physics_dt": 0.0025})).replace("0.0025", "25E-4")
    assert parse_scenario(text, file=FILE).sim.physics_dt == 0.0025
    s = parse_scenario(yaml.safe_dump(doc(waypoints__1__heading="tangent")), file=FILE)
    assert s.plan.waypoints[1].heading.mode is AngleMode.TANGENT


def test_missing_leg_behaviour_defaults_to_smooth():
    d = doc(waypoints__2__heading=DEL)
    s = parse_scenario(yaml.safe_dump(d), file=FILE)
    assert s.plan.waypoints[2].heading.mode is AngleMode.SMOOTH


def test_expect_violations_read_the_metrics_paths():
    e = ExpectSpec(framing_rms_deg=1.0, duration_max_s=30.0, real_time_factor_min=1.0, jolt_max=0.5)
    metrics = {"plan": {"duration_s": 31.0}, "flight": {"framing_rms_deg": 0.8, "real_time_factor": 0.5}}
    v = e.violations(metrics)
    assert len(v) == 3
    assert any(m.startswith("plan.duration_s = 31") for m in v)
    assert any(m.startswith("flight.real_time_factor = 0.5, expected >= 1") for m in v)
    assert any("flight.jolt_score: missing" in m for m in v)
    metrics["plan"]["duration_s"] = 29.0
    metrics["flight"].update(real_time_factor=2.0, jolt_score=0.1)
    assert e.violations(metrics) == []


# ------------------------------------------------------------------ the scenarios/ folder
ALL = sorted(SCENARIOS.glob("*.yaml"))


def test_the_scenarios_folder_has_the_five_scenarios():
    names = {p.stem for p in ALL}
    assert {"example1", "example2", "outdoor_flight", "panorama", "long_plan"} <= names


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_every_scenario_loads_and_has_expect_bounds(path):
    s = load_scenario(path)
    assert s.name == path.stem
    assert s.expect.framing_rms_deg is not None and s.expect.framing_max_deg is not None
    for w in s.plan.waypoints:
        assert 0.5 <= w.position[2] <= 30.0  # realistic altitudes


def test_scenarios_follow_the_paper():
    t = lambda name: [w.type.value for w in load_scenario(SCENARIOS / f"{name}.yaml").plan.waypoints]  # noqa: E731
    assert t("example1") == ["stop", "autonext", "lock", "autonext", "autonext", "stop"]
    ex2 = load_scenario(SCENARIOS / "example2.yaml").plan
    assert len(ex2.waypoints) == 5 and ex2.horizon == 3
    out = load_scenario(SCENARIOS / "outdoor_flight.yaml").plan
    assert t("outdoor_flight") == ["stop", "autonext", "autonext", "lock", "stop"]
    modes = [(w.heading.mode.value, w.elevation.mode.value) for w in out.waypoints[1:]]
    assert modes == [("tangent", "constant"), ("smooth", "smooth"), ("poi", "poi"), ("smooth", "smooth")]
    assert out.waypoints[4].heading.end == pytest.approx(-math.pi / 2) and out.waypoints[4].elevation.end == 0.0
    # the POI stays 10 to 40 m away on its leg (straight line), so it can be kept in frame
    poi = out.pois["statue"]
    for k in (2, 3):
        assert 10.0 <= np.linalg.norm(out.waypoints[k].position - poi) <= 40.0
    lp = load_scenario(SCENARIOS / "long_plan.yaml").plan
    assert len(lp.waypoints) >= 50 and lp.horizon == 5
    speeds = [w.speed for w in lp.waypoints[1:]]
    assert 2.0 <= min(speeds) and max(speeds) <= 6.0
    pano = load_scenario(SCENARIOS / "panorama.yaml").plan
    assert pano.n_legs == 1 and pano.waypoints[1].heading.mode is AngleMode.RAMP
    assert pano.limits.camera_rate_max == pytest.approx(math.radians(5))


def test_scenario_error_survives_pickling_for_worker_processes():
    import pickle

    e = error_of(doc(waypoints__1__radius=-1))
    e2 = pickle.loads(pickle.dumps(e))
    assert type(e2) is ScenarioError and (e2.file, e2.field, e2.message) == (e.file, e.field, e.message)


def test_registered_input_format_is_tried_before_yaml(tmp_path, monkeypatch):
    """``load_scenario`` hands a file to the first registered format whose ``detect`` claims it;
    a file no format claims is read as a YAML scenario."""
    from longtake.scenario import formats

    monkeypatch.setattr(formats, "_FORMATS", [])
    seen = []

    def detect(path, data):
        seen.append(path.suffix)
        return path.suffix == ".upper"

    def load(path, data):  # the format: a YAML scenario written in upper case
        return parse_scenario(data.decode().lower(), file=str(path), base_dir=path.parent)

    formats.register_format("upper-case YAML", detect, load)
    with pytest.raises(ValueError, match="already registered"):
        formats.register_format("upper-case YAML", detect, load)
    text = yaml.safe_dump(BASE)
    (tmp_path / "a.upper").write_text(text.upper())
    (tmp_path / "b.yaml").write_text(text)
    a = load_scenario(tmp_path / "a.upper")
    b = load_scenario(tmp_path / "b.yaml")
    assert seen == [".upper", ".yaml"]
    assert [w.name for w in a.plan.waypoints] == ["w0", "w1", "w2", "w3"]
    assert [w.name for w in b.plan.waypoints] == ["W0", "W1", "W2", "W3"]
    assert [f.name for f in formats.input_formats()] == ["upper-case YAML"]


def test_a_document_too_large_says_so_and_blames_aliases_only_where_there_are_some(monkeypatch):
    """Past the values a document may expand to (here lowered to 50), a file without aliases is
    said to be too large for a plan of the waypoint budget, one with them to expand through its
    aliases (it was the alias line for both, about a plan that has none)."""
    from longtake.budget import WAYPOINTS_MAX
    from longtake.scenario import yaml_loader

    monkeypatch.setattr(yaml_loader, "MAX_NODES", 50)
    with pytest.raises(ScenarioError) as e:
        parse_scenario("waypoints: [" + ", ".join(["0"] * 60) + "]\n", file="x.yaml")
    assert e.value.message == (f"holds more than 50 values, far more than a scenario of {WAYPOINTS_MAX:,} waypoints "
                               "(the most in one plan) needs")
    with pytest.raises(ScenarioError, match="aliases repeat what their anchor holds"):
        parse_scenario("a: &a [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]\nb: [*a, *a, *a, *a, *a, *a]\n", file="x.yaml")
