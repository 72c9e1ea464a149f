"""The export's waypoint placement: on the trajectory, chords within the tolerance, the
tolerance within the corridors, stops kept, speeds and camera per leg."""
import json
from pathlib import Path

import numpy as np
import pytest

from longtake.missions import GeoHome, read_mission
from longtake.missions.export import export_mission
from longtake.scenario.writer import recorded_scenario
from longtake.planned import plan_scenario, write_plan_outputs
from longtake.planning.flight_plan import WaypointType
from longtake.scenario import load_scenario

from support import dense_path, dist_to_polyline

ROOT = Path(__file__).parents[1]


@pytest.fixture(scope="module")
def planned_example1(tmp_path_factory):
    out = tmp_path_factory.mktemp("ex1")
    planned = plan_scenario(load_scenario(ROOT / "scenarios" / "example1.yaml"))
    write_plan_outputs(out, planned, plot=False)
    return out, planned


def test_waypoints_on_the_trajectory_and_chords_within_tolerance(planned_example1, tmp_path):
    out, planned = planned_example1
    traj = planned.result.trajectory
    legs = export_mission(out, "qgc", tmp_path / "m.plan", recorded_scenario(out), home=GeoHome(45.5, 6.0, 300.0), tolerance=0.2)
    P = np.array([w.position for w in legs])
    np.testing.assert_allclose(P, np.asarray(traj.evaluate(np.array([w.t for w in legs]))), atol=1e-12)
    dense = dense_path(traj, 0.01)
    assert dist_to_polyline(dense, P).max() <= 0.2 + 1e-9
    # the plan's stops (W0 and W5) are the export's only stops, at the same places
    assert [w.stop for w in legs].count(True) == 2 and legs[0].stop and legs[-1].stop
    np.testing.assert_allclose(legs[-1].position, planned.scenario.plan.waypoints[-1].position, atol=1e-6)
    # each leg's speed is the largest on it; the leg reference speeds are 3 .. 4 m/s
    assert all(0.2 <= w.speed <= 4.0 + 1e-6 for w in legs[1:])
    # POI legs (W3, W4 on the fountain) carry the POI; the tangent leg (W1) no yaw
    fountain = planned.scenario.plan.pois["fountain"]
    assert any(w.poi_position is not None and np.allclose(w.poi_position, fountain) for w in legs)
    doc = json.loads((tmp_path / "m.plan").read_text())
    cmds = [it["command"] for it in doc["mission"]["items"]]
    assert cmds[0] == 22 and 195 in cmds and 197 in cmds and 178 in cmds and 1000 in cmds
    assert doc["mission"]["plannedHomePosition"] == [45.5, 6.0, 300.0]
    back = read_mission(tmp_path / "m.plan")
    assert len(back.waypoints) == len(legs)
    assert [w.type for w in back.waypoints].count(WaypointType.STOP) == 2


def test_tolerance_at_most_half_the_narrowest_corridor(tmp_path):
    text = (ROOT / "scenarios" / "example1.yaml").read_text().replace("corridor: 2.5", "corridor: 0.3")
    assert "corridor: 0.3" in text
    src = tmp_path / "narrow.yaml"
    src.write_text(text)
    out = tmp_path / "o"
    planned = plan_scenario(load_scenario(src))
    write_plan_outputs(out, planned, plot=False)
    legs = export_mission(out, "litchi", tmp_path / "m.csv", recorded_scenario(out), home=GeoHome(45.5, 6.0), tolerance=1.0)
    assert all(w.radius == pytest.approx(0.15) for w in legs)
    P = np.array([w.position for w in legs])
    assert dist_to_polyline(dense_path(planned.result.trajectory, 0.01), P).max() <= 0.15 + 1e-9
    rows = (tmp_path / "m.csv").read_text().splitlines()
    assert len(rows) == len(legs) + 1 and len(rows[0].split(",")) == 46
