"""QGroundControl .plan reader: hand-written fixtures in both item forms, and bad files."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from longtake.missions import GeoHome, MissionError, read_mission
from longtake.missions.geodesy import to_enu
from longtake.missions.mission import DEFAULT_RADIUS_M, GROUND_CLEARANCE_M
from longtake.planning.flight_plan import AngleMode, WaypointType
from longtake.scenario.writer import mission_scenario_yaml
from longtake.scenario import parse_scenario

FIX = Path(__file__).parent / "fixtures" / "missions"


def _by_name(m):
    return {w.name: w for w in m.waypoints}


def test_orbit_roi_plan():
    """Take-off, speed change, ROI orbit with hold, ROI none + gimbal pitch + yaw, RTL; the camera
    trigger and the survey are skipped with one warning line each."""
    m = read_mission(FIX / "orbit_roi.plan")
    assert m.format == "qgc"
    assert [w.name for w in m.waypoints] == ["J1", "J4", "J6", "J7", "J10", "J12"]
    w = _by_name(m)
    home = GeoHome(47.3977420, 8.5455940, 488.0)
    assert m.home == home
    np.testing.assert_allclose(w["J1"].position, [0, 0, 6], atol=1e-6)  # take-off: straight up, its altitude
    np.testing.assert_allclose(w["J4"].position, to_enu(home, 47.3977420, 8.5458940, 7.0), atol=1e-9)
    assert w["J4"].type is WaypointType.AUTONEXT and w["J4"].radius == 1.5
    assert w["J6"].type is WaypointType.AUTONEXT and w["J6"].radius == DEFAULT_RADIUS_M  # param2 = 0
    assert w["J7"].type is WaypointType.STOP  # hold 2 s
    assert w["J12"].type is WaypointType.STOP and np.allclose(w["J12"].position[:2], 0)  # RTL above home
    assert w["J12"].position[2] == pytest.approx(w["J10"].position[2])
    assert all(x.speed == 3.0 for x in m.waypoints[1:])  # DO_CHANGE_SPEED 3 m/s before the first leg
    for n in ("J4", "J6", "J7"):
        assert w[n].heading.mode is AngleMode.POI and w[n].elevation.mode is AngleMode.POI
        assert w[n].heading.poi == "roi_J3"
    np.testing.assert_allclose(m.pois["roi_J3"], to_enu(home, 47.3978420, 8.5457440, 1.5), atol=1e-9)
    # after ROI_NONE: yaw 180 (south) and pitch -20 eased to
    assert w["J10"].heading.mode is AngleMode.SMOOTH and w["J10"].heading.end == pytest.approx(-math.pi / 2)
    assert w["J10"].elevation.end == pytest.approx(math.radians(-20))
    assert w["J12"].elevation.mode is AngleMode.CONSTANT
    # W0 faces the POI the first leg frames
    d = m.pois["roi_J3"] - w["J1"].position
    assert m.initial_heading == pytest.approx(math.atan2(d[1], d[0]))
    assert len(m.warnings) == 2
    assert any("DO_SET_CAM_TRIGG_DIST (206)" in x and "J5" in x for x in m.warnings)
    assert any("ComplexItem survey" in x and "items[10]" in x for x in m.warnings)
    scn = parse_scenario(mission_scenario_yaml(m), "orbit.yaml")
    assert scn.geo_home == (47.397742, 8.545594, 488.0)
    assert [x.name for x in scn.plan.waypoints] == [w.name for w in m.waypoints]


def test_scenario_yaml_comments_name_each_source_item():
    text = mission_scenario_yaml(read_mission(FIX / "orbit_roi.plan"))
    lines = [ln for ln in text.splitlines() if ln.lstrip().startswith("- {name:")]
    assert len(lines) == 6
    assert "# items[0] NAV_TAKEOFF (22), doJumpId 1" in lines[0]
    assert "# items[11] NAV_RETURN_TO_LAUNCH (20), doJumpId 12" in lines[-1]


def test_older_item_form_coordinate_and_param1_4():
    """Mission version 1: items with coordinate and param1..param4, plannedHomePosition as an item."""
    m = read_mission(FIX / "legacy_items.plan")
    assert [w.name for w in m.waypoints] == ["J1", "J2", "J4", "J5", "J6"]
    w = _by_name(m)
    assert m.home.alt_m == 584 and m.home.lat_deg == pytest.approx(-35.363262)
    assert w["J2"].type is WaypointType.AUTONEXT and w["J2"].radius == 3
    assert w["J5"].type is WaypointType.STOP  # autoContinue false
    # NAV_LAND at lat/lon 0: lands where it is, on the ground
    np.testing.assert_allclose(w["J6"].position, [w["J5"].position[0], w["J5"].position[1], GROUND_CLEARANCE_M])
    assert w["J4"].elevation.end == pytest.approx(math.radians(-30))  # DO_MOUNT_CONTROL pitch
    assert w["J4"].heading.end == pytest.approx(math.radians(-180))   # yaw 270 (west)
    assert all(x.speed == 5 for x in m.waypoints[1:])  # hoverSpeed


def test_amsl_frames_condition_yaw_loiter_legacy_roi_and_clamp():
    m = read_mission(FIX / "amsl_yaw.plan")
    w = _by_name(m)
    assert [x.name for x in m.waypoints] == ["J1", "J3", "J4", "J7", "J9"]
    assert w["J1"].position[2] == pytest.approx(6.0)  # 40 m AMSL, home at 34 m
    assert w["J3"].position[2] == pytest.approx(8.0, abs=1e-3)
    assert m.initial_heading == pytest.approx(0.0)  # take-off yaw 90 = east
    assert w["J3"].heading.end == pytest.approx(-math.pi / 2)  # CONDITION_YAW 180 absolute = south
    assert w["J4"].type is WaypointType.STOP and w["J4"].heading.mode is AngleMode.CONSTANT
    assert w["J7"].heading.mode is AngleMode.POI  # DO_SET_ROI mode 3
    assert m.pois["roi_J6"][2] == pytest.approx(0.0, abs=1e-3)
    assert w["J9"].position[2] == GROUND_CLEARANCE_M
    assert all(x.speed == 8.0 for x in m.waypoints[1:])  # hoverSpeed 11 clamped to speed_max 8
    clamp = [x for x in m.warnings if "clamped" in x]
    assert len(clamp) == 1 and "4 leg speeds" in clamp[0]
    assert any("IMAGE_START_CAPTURE (2000)" in x and "J5, J8" in x for x in m.warnings)


def test_home_override():
    home = GeoHome(47.3976420, 8.5455940, 480.0)
    m = read_mission(FIX / "orbit_roi.plan", home=home)
    assert m.home == home
    assert m.waypoints[1].position[1] == pytest.approx(11.12, abs=0.05)  # 0.0001 deg further north


def _plan(tmp_path, mutate):
    doc = json.loads((FIX / "orbit_roi.plan").read_text())
    mutate(doc)
    p = tmp_path / "bad.plan"
    p.write_text(json.dumps(doc))
    return p


@pytest.mark.parametrize("mutate, field, words", [
    (lambda d: d["mission"]["items"][3].update(frame=10), "mission.items[3].frame", "terrain"),
    (lambda d: d.update(fileType="Fence"), "fileType", "Plan"),
    (lambda d: d["mission"]["items"][5]["params"].__setitem__(4, "north"), "mission.items[5].params[4]", "number"),
    (lambda d: d["mission"]["items"][5].update(params=[0, 0]), "mission.items[5].params", "7 numbers"),
    (lambda d: d["mission"].pop("plannedHomePosition"), "mission.plannedHomePosition", "--home"),
    (lambda d: d["mission"]["items"][0].pop("command"), "mission.items[0].command", "missing"),
    (lambda d: d["mission"].update(items={}), "mission.items", "list"),
])
def test_bad_plan_names_the_json_path(tmp_path, mutate, field, words):
    p = _plan(tmp_path, mutate)
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert e.value.file == str(p) and e.value.field == field
    assert words in e.value.message and "\n" not in str(e.value)


def test_json_syntax_error_names_the_line(tmp_path):
    p = tmp_path / "broken.plan"
    p.write_text('{"fileType": "Plan",\n "mission": {"items": [}\n}')
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert e.value.field == "line 2" and "JSON syntax error" in e.value.message


def test_a_plan_over_the_waypoint_budget_is_refused_before_its_items_are_read(tmp_path, monkeypatch):
    """10,001 NAV_WAYPOINT items (and as many DO_ items, which are not waypoints): refused in one
    line naming the budget and the count before any item is walked (a 200,000-item plan took
    24 s to read and then failed on the size of the scenario written from it); 10,000 waypoint
    items pass the count."""
    from longtake.budget import WAYPOINTS_MAX
    from longtake.missions import qgc

    def plan(n):
        wp = {"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": True,
              "params": [0, 2, 0, None, 47.3977, 8.5456, 10]}
        speed = {"type": "SimpleItem", "command": 178, "frame": 2, "params": [1, 5, -1, 0, 0, 0, 0]}
        doc = {"fileType": "Plan", "version": 1,
               "mission": {"version": 2, "plannedHomePosition": [47.3977, 8.5456, 488.0],
                           "items": [wp, speed] * n}}
        p = tmp_path / f"n{n}.plan"
        p.write_text(json.dumps(doc))
        return p

    walked = []
    monkeypatch.setattr(qgc, "_Walk", lambda *a: walked.append(a) or pytest.fail("walked"))
    with pytest.raises(MissionError) as e:
        read_mission(plan(WAYPOINTS_MAX + 1))
    assert e.value.field == "mission.items" and walked == []
    assert e.value.message == (f"{WAYPOINTS_MAX + 1:,} waypoint items (NAV_WAYPOINT, NAV_TAKEOFF, NAV_LOITER_TIME, "
                               f"NAV_RTL, NAV_LAND), over the budget of {WAYPOINTS_MAX:,} waypoints in one plan; "
                               "split the mission into several")

    class Walked(Exception):
        pass

    def walk(*a):
        raise Walked

    monkeypatch.setattr(qgc, "_Walk", walk)
    with pytest.raises(Walked):  # at the budget: counted, then read
        read_mission(plan(WAYPOINTS_MAX))
