"""Litchi CSV reader: a POI mission (metric), an imperial one with interpolated pitch, bad rows."""
import math
from pathlib import Path

import numpy as np
import pytest

from longtake.missions import GeoHome, MissionError, read_mission
from longtake.missions.geodesy import to_enu
from longtake.missions.litchi import LITCHI_HEADER
from longtake.planning.flight_plan import AngleMode, WaypointType

FIX = Path(__file__).parent / "fixtures" / "missions"
FT = 0.3048


def test_header_has_46_columns():
    assert len(LITCHI_HEADER) == 46 and LITCHI_HEADER[8:10] == ["actiontype1", "actionparam1"]


def test_poi_mission():
    """gimbalmode 1: heading and elevation on the row's POI; origin the first waypoint on the
    ground; curvesize 0 stops, > 0 autonext with it; a row's speed is the leg leaving it, 0 the
    cruise speed."""
    m = read_mission(FIX / "poi_orbit.csv")
    assert m.format == "litchi"
    assert [w.name for w in m.waypoints] == ["R1", "R2", "R3", "R4", "R5"]
    assert m.home == GeoHome(45.5, 6.0, 0.0)
    np.testing.assert_allclose(m.waypoints[0].position, [0, 0, 5], atol=1e-9)
    np.testing.assert_allclose(m.waypoints[2].position, to_enu(m.home, 45.5002, 6.0002, 7.0), atol=1e-9)
    assert [w.type for w in m.waypoints] == [WaypointType.STOP] + [WaypointType.AUTONEXT] * 3 + [WaypointType.STOP]
    assert [w.radius for w in m.waypoints[1:4]] == [3, 3, 3]
    assert [w.speed for w in m.waypoints[1:]] == [3, 3, 4, 3]
    assert list(m.pois) == ["poi_R1"]  # the same POI on every row: one
    for w in m.waypoints[1:]:
        assert w.heading.mode is AngleMode.POI and w.elevation.mode is AngleMode.POI and w.heading.poi == "poi_R1"
    d = m.pois["poi_R1"] - m.waypoints[0].position
    assert m.initial_heading == pytest.approx(math.atan2(d[1], d[0]))
    assert m.initial_elevation == pytest.approx(math.atan2(d[2], math.hypot(d[0], d[1])))
    assert sum("Litchi action" in x for x in m.warnings) == 3  # start recording, take photo, stop recording


def test_imperial_headings_pitch_and_stay():
    """Feet to metres; compass headings to ENU ramps in rotationdir; interpolated pitch ramps,
    gimbalmode 0 holds it; a 'stay for' action stops; speed 0 rows fly the cruise speed."""
    m = read_mission(FIX / "feet_interpolate.csv", cruise_speed=2.5)
    w = {x.name: x for x in m.waypoints}
    assert w["R1"].position[2] == pytest.approx(16.4 * FT)
    assert w["R2"].radius == pytest.approx(9.8 * FT)
    assert w["R3"].type is WaypointType.STOP  # curvesize 0 (and stay for 2 s)
    assert w["R2"].speed == 2.5 and w["R3"].speed == 4 and w["R4"].speed == 2.5 and w["R5"].speed == 5
    assert m.initial_heading == pytest.approx(math.pi / 2)  # compass 0: north
    h3 = w["R3"].heading  # north -> west counter-clockwise: +90 deg in ENU
    assert h3.mode is AngleMode.RAMP
    assert (h3.start, h3.end) == (pytest.approx(math.pi / 2), pytest.approx(math.pi))
    h4 = w["R4"].heading  # west -> south counter-clockwise
    assert h4.end - h4.start == pytest.approx(math.pi / 2)
    e = [w[n].elevation for n in ("R2", "R3", "R4", "R5")]
    assert [x.mode for x in e] == [AngleMode.RAMP, AngleMode.RAMP, AngleMode.CONSTANT, AngleMode.RAMP]
    assert [math.degrees(x.end if x.mode is AngleMode.RAMP else x.value) for x in e] == pytest.approx([-20, -30, -30, -10])
    assert any("altitudemode 1" in x and "R4" in x for x in m.warnings)


def test_clockwise_rotation_takes_the_long_way_when_asked(tmp_path):
    rows = (FIX / "poi_orbit.csv").read_text().splitlines()
    hdr = rows[0].split(",")
    out = [rows[0]]
    for k, (hdg, rot) in enumerate([(10, 0), (350, 0), (20, 1)]):
        r = rows[k + 1].split(",")
        r[hdr.index("gimbalmode")] = "0"
        r[hdr.index("heading(deg)")] = str(hdg)
        r[hdr.index("rotationdir")] = str(rot)
        out.append(",".join(r))
    p = tmp_path / "turns.csv"
    p.write_text("\n".join(out) + "\n")
    m = read_mission(p)
    h2, h3 = m.waypoints[1].heading, m.waypoints[2].heading
    # compass 10 -> 350 clockwise: 340 deg to the right, -340 deg in ENU (counter-clockwise positive)
    assert math.degrees(h2.end - h2.start) == pytest.approx(-340)
    # compass 350 -> 20 counter-clockwise: 330 deg to the left, +330 deg in ENU
    assert math.degrees(h3.end - h3.start) == pytest.approx(330)
    m2 = read_mission(p, heading="tangent")
    assert all(w.heading.mode is AngleMode.TANGENT for w in m2.waypoints[1:])


def _bad(tmp_path, line, col, value):
    rows = (FIX / "poi_orbit.csv").read_text().splitlines()
    r = rows[line - 1].split(",")
    r[col - 1] = value
    rows[line - 1] = ",".join(r)
    p = tmp_path / "bad.csv"
    p.write_text("\n".join(rows) + "\n")
    return p


@pytest.mark.parametrize("line, col, value, field, words", [
    (3, 1, "north", "line 3, column 1 (latitude)", "number"),
    (4, 7, "5", "line 4, column 7 (gimbalmode)", "0, 1, 2"),
    (2, 2, "200", "line 2, column 2 (longitude)", "[-180, 180]"),
    (5, 5, "-1", "line 5, column 5 (curvesize)", ">= 0"),
])
def test_bad_rows_name_line_and_column(tmp_path, line, col, value, field, words):
    p = _bad(tmp_path, line, col, value)
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert e.value.file == str(p) and e.value.field == field and words in e.value.message


def test_not_a_litchi_header(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("latitude,longitude,altitude(m),heading(deg)\n45,6,5,0\n")
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert e.value.field == "line 1" and "curvesize" in e.value.message


def test_rows_over_the_waypoint_budget_are_refused_before_their_values_are_read(tmp_path):
    """One row more than the waypoint budget: one line naming the budget and the count (the
    rows' values, here not even numbers, are not read)."""
    from longtake.budget import WAYPOINTS_MAX

    p = tmp_path / "big.csv"
    p.write_text(",".join(LITCHI_HEADER) + "\n" + "x\n" * (WAYPOINTS_MAX + 1))
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert e.value.field == f"line {WAYPOINTS_MAX + 2}"
    assert e.value.message == (f"{WAYPOINTS_MAX + 1:,} waypoint rows, over the budget of {WAYPOINTS_MAX:,} "
                               "waypoints in one plan; split the mission into several")
