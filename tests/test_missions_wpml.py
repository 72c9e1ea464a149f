"""DJI WPML reader: KMZ files zipped from hand-written waylines.wpml / template.kml, and the
guards against bad, huge and entity-laden files."""
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

from longtake.missions import GeoHome, MissionError, read_mission
from longtake.missions import wpml as wpml_mod
from longtake.missions.geodesy import to_enu
from longtake.missions.mission import DEFAULT_RADIUS_M, GROUND_CLEARANCE_M
from longtake.planning.flight_plan import AngleMode, WaypointType

from support import make_kmz

FIX = Path(__file__).parent / "fixtures" / "missions"





def test_relative_heights_turns_headings_gimbal(tmp_path):
    m = read_mission(make_kmz(FIX / "wpml_relative", tmp_path / "rel.kmz"))
    assert m.format == "wpml"
    assert [w.name for w in m.waypoints] == ["I0", "I1", "I2", "I3", "home"]
    w = {x.name: x for x in m.waypoints}
    assert m.home == GeoHome(43.77, 11.25, 0.0)  # no takeOffRefPoint: the first waypoint on the ground
    np.testing.assert_allclose(w["I0"].position, [0, 0, 6], atol=1e-9)
    np.testing.assert_allclose(w["I2"].position, to_enu(m.home, 43.77018, 11.25025, 8.0), atol=1e-9)
    assert w["I1"].type is WaypointType.AUTONEXT and w["I1"].radius == 2  # coordinateTurn, damping 2 m
    assert w["I2"].type is WaypointType.LOCK  # toPointAndPass, damping 0: through the point
    assert w["I3"].type is WaypointType.STOP
    assert [x.speed for x in m.waypoints[1:4]] == [3, 4, 3]  # the leg leaving each waypoint
    assert w["I1"].heading.mode is AngleMode.TANGENT  # I0 followWayline
    assert w["I2"].heading.mode is AngleMode.SMOOTH and w["I2"].heading.end == pytest.approx(math.pi / 2)  # fixed north
    assert m.initial_elevation == pytest.approx(math.radians(-15))  # gimbalRotate at I0
    assert w["I1"].elevation.mode is AngleMode.CONSTANT and w["I1"].elevation.value == pytest.approx(math.radians(-15))
    assert w["I3"].elevation.mode is AngleMode.RAMP and w["I3"].elevation.end == pytest.approx(math.radians(-40))
    assert np.allclose(w["home"].position[:2], 0) and w["home"].position[2] == pytest.approx(7.0, abs=1e-3)  # goHome, at I3's height
    assert any("startRecord" in x and "I0" in x for x in m.warnings)


def test_wgs84_heights_take_off_point_poi_hover_land(tmp_path):
    m = read_mission(make_kmz(FIX / "wpml_wgs84", tmp_path / "abs.kmz"))
    w = {x.name: x for x in m.waypoints}
    assert [x.name for x in m.waypoints] == ["I0", "I1", "I2", "I3", "land"]
    assert m.home == GeoHome(-33.857, 151.215, 52.0)  # template.kml's takeOffRefPoint
    assert w["I0"].position[2] == pytest.approx(6.0)  # ellipsoid 58 m, take-off at 52 m
    assert w["I1"].type is WaypointType.AUTONEXT and w["I1"].radius == DEFAULT_RADIUS_M
    assert w["I2"].type is WaypointType.STOP  # hover action
    assert w["I1"].heading.mode is AngleMode.POI and w["I2"].heading.mode is AngleMode.POI
    np.testing.assert_allclose(m.pois["poi_I0"], to_enu(m.home, -33.8569, 151.2152, 1.5), atol=1e-9)
    assert w["I3"].speed == 8.0 and any("clamped" in x and "I3 15" in x for x in m.warnings)
    assert w["land"].position[2] == GROUND_CLEARANCE_M and np.allclose(w["land"].position[:2], w["I3"].position[:2])


def test_wgs84_without_a_reference_needs_home(tmp_path):
    src = tmp_path / "src"
    (src / "wpmz").mkdir(parents=True)
    (src / "wpmz" / "waylines.wpml").write_text((FIX / "wpml_wgs84" / "wpmz" / "waylines.wpml").read_text())
    kmz = make_kmz(src, tmp_path / "noref.kmz")
    with pytest.raises(MissionError) as e:
        read_mission(kmz)
    assert "takeOffRefPoint" in e.value.field and "--home" in e.value.message
    m = read_mission(kmz, home=GeoHome(-33.857, 151.215, 50.0))
    assert m.waypoints[0].position[2] == pytest.approx(8.0)


@pytest.mark.parametrize("old, new, field, words", [
    ("<wpml:executeHeightMode>relativeToStartPoint", "<wpml:executeHeightMode>realTimeFollowSurface",
     "Folder/wpml:executeHeightMode", "terrain"),
    ("<coordinates>11.2502500,43.7700000</coordinates>", "<coordinates>east</coordinates>",
     "Folder/Placemark[2]/Point/coordinates", "comma-separated"),
    ("<wpml:waypointSpeed>4</wpml:waypointSpeed>", "<wpml:waypointSpeed>fast</wpml:waypointSpeed>",
     "Folder/Placemark[2]/wpml:waypointSpeed", "number"),
    ("<wpml:waypointTurnMode>coordinateTurn", "<wpml:waypointTurnMode>loop",
     "Folder/Placemark[2]/wpml:waypointTurnParam/wpml:waypointTurnMode", "turn mode"),
    ("</Folder>", "</Folder", "wpmz/waylines.wpml", "XML syntax error"),
])
def test_bad_elements_are_named(tmp_path, old, new, field, words):
    kmz = make_kmz(FIX / "wpml_relative", tmp_path / "bad.kmz", **{old: new})
    with pytest.raises(MissionError) as e:
        read_mission(kmz)
    assert e.value.file == str(kmz) and field in e.value.field and words in e.value.message


def test_dtd_is_refused(tmp_path):
    """An entity-expansion bomb needs a DTD; WPML never has one, so any DTD is refused."""
    bomb = '<?xml version="1.0"?>\n<!DOCTYPE kml [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;">]>\n'
    text = (FIX / "wpml_relative" / "wpmz" / "waylines.wpml").read_text().replace('<?xml version="1.0" encoding="UTF-8"?>\n', bomb)
    p = tmp_path / "bomb.kmz"
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("wpmz/waylines.wpml", text)
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert "DTD" in e.value.message


def test_zip_bomb_stops_at_the_cap(tmp_path, monkeypatch):
    """An entry inflating past MAX_XML_BYTES is refused before it is read whole, whether its
    header says so or lies."""
    monkeypatch.setattr(wpml_mod, "MAX_XML_BYTES", 100_000)
    p = tmp_path / "big.kmz"
    with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("wpmz/waylines.wpml", "<kml>" + " " * 5_000_000 + "</kml>")  # 5 MB of spaces, ~5 kB zipped
    assert p.stat().st_size < 50_000
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert "inflates to" in e.value.message and e.value.field == "wpmz/waylines.wpml"


def test_too_many_entries_and_missing_waylines(tmp_path, monkeypatch):
    p = tmp_path / "many.kmz"
    with zipfile.ZipFile(p, "w") as z:
        for k in range(20):
            z.writestr(f"wpmz/res/{k}.txt", "x")
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert "wpmz/waylines.wpml" in e.value.message
    monkeypatch.setattr(wpml_mod, "MAX_ENTRIES", 10)
    with pytest.raises(MissionError) as e:
        read_mission(p)
    assert "20 entries" in e.value.message
