"""The app flight models (longtake/missions/apps) against their documents' rules, by hand-worked
cases, and every shipped mission fixture flown by each model (reference invariants) and, briefly,
through the flight loop both ways (the app's model and longtake's plan)."""
from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

from longtake.errors import LongtakeError
from longtake.missions import read_mission
from longtake.missions.apps import APPS, DJIParams, LitchiParams, PX4Params, app_reference, corner_speed
from longtake.missions.apps.profile import double_s, reachable_speed
from longtake.missions.apps.yaw import limit_yaw
from longtake.missions.geodesy import GeoHome
from longtake.missions.mission import MissionBuilder, MissionWaypoint
from longtake.planning.flight_plan import AngleBehaviour, AngleMode, WaypointType

FIX = Path(__file__).parent / "fixtures" / "missions"


def _mission(points, types, *, speed=5.0, radius=None, heading=None, elevation=None, rule=None, h0=None, e0=None,
             fmt="litchi"):
    """A mission in ENU metres: waypoint i with ``types[i]``, every leg at ``speed``."""
    b = MissionBuilder("test", fmt, GeoHome(0.0, 0.0))
    for i, (p, t) in enumerate(zip(points, types)):
        b.add(MissionWaypoint(f"W{i}", np.asarray(p, float), t, f"row {i}", radius=radius if t is WaypointType.AUTONEXT else None,
                              speed=None if i == 0 else speed, heading=None if i == 0 else heading,
                              elevation=None if i == 0 else elevation, heading_rule=rule))
    b.initial_heading, b.initial_elevation = h0, e0
    return b.build("test")


def _kmz(src: Path, dst: Path) -> Path:
    with zipfile.ZipFile(dst, "w") as z:
        for f in sorted(src.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(src).as_posix())
    return dst


# --------------------------------------------------------------------------- the pieces
@pytest.mark.parametrize("h,v0,v1", [(20.0, 0.0, 0.0), (3.0, 0.0, 0.0), (20.0, 2.0, 1.7), (0.5, 0.0, 0.0), (10.0, 1.0, 4.0)])
def test_double_s_meets_its_ends_and_limits(h, v0, v1):
    p = double_s(h, v0, v1, 5.0, 3.0, 4.0)
    st = p.state(np.linspace(0.0, p.duration, 4001))
    assert st[-1, 0] == pytest.approx(h, abs=1e-9) and st[-1, 1] == pytest.approx(v1, abs=1e-6)
    assert st[0, 1] == pytest.approx(v0) and abs(st[-1, 2]) < 1e-6 and abs(st[0, 2]) < 1e-12
    assert st[:, 1].max() <= 5.0 + 1e-9 and np.abs(st[:, 2]).max() <= 3.0 + 1e-9 and np.abs(st[:, 3]).max() <= 4.0 + 1e-9
    assert np.all(np.diff(st[:, 0]) >= -1e-12)


def test_double_s_rest_to_rest_known_duration():
    # 20 m at 5 m/s, 3 m/s^2, 4 m/s^3: ramps Tj = 0.75 s, Ta = Td = 0.75 + 5/3 s; Tv = 20/5 - Ta = 1.583 s
    p = double_s(20.0, 0.0, 0.0, 5.0, 3.0, 4.0)
    ta = 0.75 + 5.0 / 3.0
    assert p.duration == pytest.approx(2 * ta + (20.0 / 5.0 - ta), abs=1e-9)


def test_reachable_speed_from_rest_short_distance():
    # from rest over h with the jerk limit only (no constant acceleration): h = 2 Tj v1 / 2 ... Tj = sqrt(v1/j),
    # h = Tj (v0 + v1) = v1^1.5 / sqrt(j), so v1 = (h sqrt(j))^(2/3)
    v = reachable_speed(0.0, 0.5, 3.0, 4.0)
    assert v == pytest.approx((0.5 * 2.0) ** (2 / 3), rel=1e-6)


def test_limit_yaw_respects_rate_and_acceleration_and_settles():
    dt = 0.005
    target = np.where(np.arange(2000) * dt < 1.0, 0.0, math.radians(90.0))
    out = limit_yaw(target, dt, math.radians(60.0), math.radians(120.0))
    assert np.abs(out[:, 1]).max() <= math.radians(60.0) + 1e-9
    assert np.abs(out[:, 2]).max() <= math.radians(120.0) + 1e-9
    assert out[-1, 0] == pytest.approx(math.radians(90.0), abs=1e-4)
    # a 90 deg step at 60 deg/s takes at least 1.5 s
    k = np.argmax(out[:, 0] > math.radians(89.0))
    assert k * dt - 1.0 >= 1.5


# --------------------------------------------------------------------------- Litchi
def test_litchi_poi_leg_heading_drift_worked_by_hand():
    """Litchi works the POI heading out at each waypoint and interpolates by distance between them.

    W0 (0, 0), W1 (20, 0), both focusing the POI (5, 10), all at 10 m: at W0 the bearing is
    atan2(10, 5) = 63.435 deg, at W1 atan2(10, -15) = 146.310 deg; at mid-leg (10, 0) Litchi
    points 104.872 deg while the POI is at atan2(10, -5) = 116.565 deg: 11.693 deg of drift.
    """
    poi = np.array([5.0, 10.0, 10.0])
    b = AngleBehaviour(AngleMode.POI, poi="p", poi_position=poi)
    m = _mission([(0, 0, 10), (20, 0, 10)], [WaypointType.STOP] * 2, heading=b, elevation=b,
                 h0=math.atan2(10, 5), e0=0.0)
    ref = app_reference(m, "litchi")
    at_mid = float(np.interp(10.0, ref.s, ref.heading_cmd))
    assert math.degrees(at_mid) == pytest.approx((63.4349488 + 146.3099325) / 2, abs=1e-6)
    k = int(np.argmin(np.abs(ref.s - 10.0)))
    true = math.degrees(math.atan2(poi[1] - ref.p[k, 1], poi[0] - ref.p[k, 0]))
    assert true - math.degrees(ref.heading_cmd[k]) == pytest.approx(116.5650512 - 104.8724407, abs=0.05)
    assert np.all(np.isfinite(ref.poi[ref.t < ref.duration - 3.0]))  # the POI leg frames the POI
    assert any("off the POI" in n for n in ref.notes)


def test_litchi_curve_does_not_pass_the_waypoint():
    """A curvesize of 4 m at a right angle: the quadratic Bezier's nearest point to the waypoint
    is B(1/2) = W + d (b - a) / 4, |d (b - a) / 4| = 4 sqrt(2) / 4 = 1.414 m from it."""
    m = _mission([(0, 0, 5), (20, 0, 5), (20, 20, 5)], [WaypointType.STOP, WaypointType.AUTONEXT, WaypointType.STOP],
                 radius=4.0, heading=AngleBehaviour(AngleMode.TANGENT), h0=0.0, e0=0.0)
    ref = app_reference(m, "litchi")
    d = np.linalg.norm(ref.p - np.array([20.0, 0.0, 5.0]), axis=1)
    assert d.min() == pytest.approx(math.sqrt(2.0), abs=2e-3)
    # the turn is flown at the speed that keeps the centripetal acceleration at turn_acc_max on its
    # tightest point (radius d / sqrt(2) at its middle)
    assert ref.speed_at_waypoint(1) == pytest.approx(math.sqrt(LitchiParams().turn_acc_max * 4.0 / math.sqrt(2.0)), rel=1e-3)


# --------------------------------------------------------------------------- PX4
def test_px4_ninety_degree_corner_speed_from_the_formula():
    """sqrt(MPC_XY_TRAJ_P * MPC_ACC_HOR * R * tan(alpha / 2)) = sqrt(0.5 * 3 * 2 * 1) = 1.732 m/s."""
    assert corner_speed(math.pi / 2, 2.0) == pytest.approx(math.sqrt(3.0), rel=1e-12)
    m = _mission([(0, 0, 5), (20, 0, 5), (20, 20, 5)], [WaypointType.STOP, WaypointType.AUTONEXT, WaypointType.STOP],
                 radius=2.0, heading=AngleBehaviour(AngleMode.TANGENT), h0=0.0, e0=0.0, fmt="qgc")
    ref = app_reference(m, "px4")
    assert ref.speed_at_waypoint(1) == pytest.approx(math.sqrt(3.0), rel=1e-4)
    sp = np.linalg.norm(ref.v, axis=1)
    assert sp.max() == pytest.approx(5.0, rel=1e-6)
    assert np.linalg.norm(ref.a, axis=1).max() <= PX4Params().mpc_acc_hor + 1e-6


def test_px4_yaw_steps_at_the_waypoint_switch():
    """MPC_YAW_MODE 0: towards the current waypoint. Entering W1's 2 m acceptance radius at (18, 0)
    the target becomes W2 (20, 20): the setpoint steps from 0 to atan2(20, 2) = 84.29 deg, and the
    autopilot turns at MPC_YAWRAUTO_MAX (60 deg/s)."""
    m = _mission([(0, 0, 5), (20, 0, 5), (20, 20, 5)], [WaypointType.STOP, WaypointType.AUTONEXT, WaypointType.STOP],
                 radius=2.0, heading=AngleBehaviour(AngleMode.TANGENT), h0=0.0, e0=0.0, fmt="qgc")
    ref = app_reference(m, "px4")
    k = int(np.argmax(np.diff(ref.heading_cmd) > math.radians(30)))
    assert math.degrees(ref.heading_cmd[k]) == pytest.approx(0.0, abs=1e-6)
    assert math.degrees(ref.heading_cmd[k + 1]) == pytest.approx(math.degrees(math.atan2(20, 2)), abs=0.5)
    assert ref.p[k + 1, 0] == pytest.approx(18.0, abs=0.02)
    assert np.abs(ref.heading[:, 1]).max() == pytest.approx(math.radians(60.0), rel=1e-6)
    assert any("steps 84 deg" in n for n in ref.notes)


def test_px4_roi_yaw_is_the_live_bearing():
    poi = np.array([10.0, 10.0, 0.0])
    b = AngleBehaviour(AngleMode.POI, poi="roi", poi_position=poi)
    m = _mission([(0, 0, 5), (20, 0, 5)], [WaypointType.STOP] * 2, heading=b, elevation=b,
                 h0=math.atan2(10, 10), e0=math.atan2(-5, math.hypot(10, 10)), fmt="qgc")
    ref = app_reference(m, "px4")
    d = poi - ref.p
    np.testing.assert_allclose(ref.heading_cmd, np.unwrap(np.arctan2(d[:, 1], d[:, 0])), atol=1e-9)
    np.testing.assert_allclose(ref.elevation, np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1])), atol=1e-9)


# --------------------------------------------------------------------------- DJI
_WPML = """<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2" xmlns:wpml="http://www.dji.com/wpmz/1.0.2"><Document>
<wpml:missionConfig><wpml:finishAction>noAction</wpml:finishAction></wpml:missionConfig>
<Folder><wpml:executeHeightMode>relativeToStartPoint</wpml:executeHeightMode><wpml:autoFlightSpeed>4</wpml:autoFlightSpeed>
{placemarks}
</Folder></Document></kml>
"""
_PM = """<Placemark><Point><coordinates>{lon},{lat}</coordinates></Point><wpml:index>{i}</wpml:index>
<wpml:executeHeight>10</wpml:executeHeight>
<wpml:waypointHeadingParam><wpml:waypointHeadingMode>{mode}</wpml:waypointHeadingMode>
<wpml:waypointHeadingAngle>{angle}</wpml:waypointHeadingAngle></wpml:waypointHeadingParam>
<wpml:waypointTurnParam><wpml:waypointTurnMode>toPointAndStopWithDiscontinuityCurvature</wpml:waypointTurnMode>
<wpml:waypointTurnDampingDist>0</wpml:waypointTurnDampingDist></wpml:waypointTurnParam></Placemark>"""


def test_wpml_smooth_transition_heading_at_mid_leg(tmp_path):
    """smoothTransition "transitions evenly" from I0's angle (compass 0, north: 90 deg in ENU) to
    I1's (compass 90, east: 0 deg in ENU) over the leg: at mid-leg, compass 45 (ENU 45 deg)."""
    pms = [_PM.format(lon=6.0, lat=45.0, i=0, mode="smoothTransition", angle=0),
           _PM.format(lon=6.0003, lat=45.0002, i=1, mode="smoothTransition", angle=90)]
    f = tmp_path / "smooth.wpml"
    f.write_text(_WPML.format(placemarks="\n".join(pms)))
    m = read_mission(f)
    ref = app_reference(m)
    assert ref.app == "dji"
    mid = 0.5 * (ref.path.stations[0] + ref.path.stations[1])
    assert math.degrees(float(np.interp(mid, ref.s, ref.heading_cmd))) == pytest.approx(45.0, abs=1e-6)
    assert math.degrees(ref.heading_cmd[0]) == pytest.approx(90.0, abs=1e-6)


def test_wpml_fixed_heading_is_a_step_and_gimbal_rotate_a_step(tmp_path):
    pms = [_PM.format(lon=6.0, lat=45.0, i=0, mode="fixed", angle=0),
           _PM.format(lon=6.0003, lat=45.0, i=1, mode="fixed", angle=90)]
    f = tmp_path / "fixed.wpml"
    f.write_text(_WPML.format(placemarks="\n".join(pms)))
    ref = app_reference(read_mission(f))
    np.testing.assert_allclose(np.degrees(ref.heading_cmd), 90.0, atol=1e-6)  # fixed at I0's angle all leg


def test_dji_stops_at_stop_waypoints():
    m = _mission([(0, 0, 5), (20, 0, 5), (20, 20, 5)], [WaypointType.STOP] * 3,
                 heading=AngleBehaviour(AngleMode.TANGENT), h0=0.0, e0=0.0, fmt="wpml")
    ref = app_reference(m)
    assert ref.speed_at_waypoint(1) == pytest.approx(0.0, abs=1e-6)
    assert np.linalg.norm(ref.p - [20, 0, 5], axis=1).min() < 1e-6  # it reaches the point


def test_bad_parameters_are_one_line_errors():
    with pytest.raises(LongtakeError, match="PX4Params.mpc_acc_hor: expected a number > 0"):
        PX4Params(mpc_acc_hor=0.0)
    with pytest.raises(LongtakeError, match="LitchiParams.interpolate_by"):
        LitchiParams(interpolate_by="speed")
    with pytest.raises(LongtakeError, match="DJIParams.stop_dwell_s"):
        DJIParams(stop_dwell_s=-1.0)
    m = _mission([(0, 0, 5), (20, 0, 5)], [WaypointType.STOP] * 2, h0=0.0, e0=0.0)
    with pytest.raises(LongtakeError, match="unknown app 'mavic'"):
        app_reference(m, "mavic")


# --------------------------------------------------------------------------- the shipped fixtures
def _fixtures(tmp_path):
    out = [FIX / n for n in ("amsl_yaw.plan", "legacy_items.plan", "orbit_roi.plan", "poi_orbit.csv", "feet_interpolate.csv")]
    out += [_kmz(FIX / d, tmp_path / f"{d}.kmz") for d in ("wpml_relative", "wpml_wgs84")]
    return out


def test_every_fixture_by_every_model_is_a_sound_reference(tmp_path):
    for f in _fixtures(tmp_path):
        m = read_mission(f)
        P = np.array([w.position for w in m.waypoints])
        for app in APPS:
            ref = app_reference(m, app)
            where = f"{f.name} as {app}"
            np.testing.assert_allclose(ref.p[0], P[0], atol=1e-9, err_msg=where)
            np.testing.assert_allclose(ref.p[-1], P[-1], atol=1e-6, err_msg=where)
            sp = np.linalg.norm(ref.v, axis=1)
            assert sp[0] == 0 and sp[-1] < 1e-9, where
            assert sp.max() <= max(w.speed or 0 for w in m.waypoints) + 1e-6, where
            assert np.all(np.isfinite(ref.heading)) and np.all(np.isfinite(ref.elevation)), where
            assert np.all(np.diff(ref.s) >= -1e-9), where
            for i, w in enumerate(m.waypoints):  # each waypoint passed within its turn, stops reached
                d = np.linalg.norm(ref.p - w.position, axis=1).min()
                # a turn of size r comes within r |b - a| / 4 <= r / 2 of its waypoint (PX4: NAV_ACC_RAD where none)
                bound = 1e-6 if w.type is WaypointType.STOP else 0.5 * (w.radius or 2.0) + 1e-6
                assert d <= bound, f"{where} {w.name}: {d}"
            assert ref.trajectory.n_segments == len(m.waypoints) - 1, where


@pytest.mark.parametrize("name", ["orbit_roi.plan", "poi_orbit.csv", "wpml_relative"])
def test_fixture_flown_both_ways_briefly(tmp_path, name):
    """The app's model and longtake's plan of the same mission through the one flight loop (3 s,
    no video): both follow their reference, the app's yaw (not the MPC) drives the heading."""
    from longtake.flight.setup import FlightOptions
    from longtake.scenario.mission_files import load_mission_scenario
    from longtake.missions.apps.flight import app_planned, fly_app
    from longtake.planned import plan_scenario
    from longtake.run import flight_options, fly_and_score, RunOptions
    from longtake.flight.setup import build_flight

    f = FIX / name if not (FIX / name).is_dir() else _kmz(FIX / name, tmp_path / f"{name}.kmz")
    planned, mission = app_planned(f)
    opts = FlightOptions(max_duration_s=3.0)
    flight, record, scored, failure = fly_app(planned, opts)
    assert failure is None and scored.metrics["controller"].startswith("app:")
    assert scored.metrics["tracking_rms_m"] < 0.1
    np.testing.assert_allclose(record.heading_cmd, planned.result.reference.heading[: len(record), 0], atol=1e-12)
    scn = load_mission_scenario(f, f.read_bytes())
    lt = plan_scenario(scn)
    fl = build_flight(lt, flight_options(scn, RunOptions(video=False, progress=False, max_duration_s=3.0)))
    _, sc2, fail2 = fly_and_score(fl)
    assert fail2 is None and sc2.metrics["tracking_rms_m"] < 0.1


# --------------------------------------------------------------------------- the command line
def test_run_as_writes_a_run_folder_saying_which_model_flew(tmp_path, capsys):
    import json

    from longtake.commands.main import main

    mission = tmp_path / "short.csv"
    lines = (FIX / "poi_orbit.csv").read_text().splitlines()
    mission.write_text("\n".join(lines[:3]) + "\n")  # the header and two rows: one 22 m leg
    out = tmp_path / "run"
    assert main(["run", str(mission), "--as", "litchi", "--no-video", "--no-progress", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "[app:litchi]" in text and "flown as" in text and "litchi" in text
    m = json.loads((out / "metrics.json").read_text())
    assert m["plan"]["source"] == "app" and m["plan"]["app"] == "litchi" and m["flight"]["controller"] == "app:litchi"
    assert m["flight"]["framing_rms_deg_poi"] is not None and m["flight"]["tracking_rms_m"] < 0.1
    assert (out / "report.html").exists() and (out / "flight.csv").exists() and (out / "samples.csv").exists()


def test_run_as_flies_the_camera_model_asked_for(tmp_path, capsys):
    """--camera reaches the app's flight (it was dropped: every app flight flew the default eis camera)."""
    import json

    from longtake.commands.main import main

    mission = tmp_path / "short.csv"
    lines = (FIX / "poi_orbit.csv").read_text().splitlines()
    mission.write_text("\n".join(lines[:3]) + "\n")
    models = {}
    for cam in ("ideal", "eis"):
        out = tmp_path / cam
        assert main(["run", str(mission), "--as", "litchi", "--no-video", "--no-progress", "--camera", cam,
                     "--out", str(out)]) == 0
        models[cam] = json.loads((out / "metrics.json").read_text())["flight"]["stabilisation"]
    assert models["ideal"]["model"] == "ideal" and models["ideal"]["residual_max_deg"] == 0.0
    assert models["eis"]["model"] == "eis" and models["eis"]["residual_max_deg"] > 0.0


def test_run_as_refuses_a_scenario_and_options_that_do_not_apply(tmp_path, capsys):
    from longtake.commands.main import main

    root = Path(__file__).resolve().parents[1]
    assert main(["run", str(root / "scenarios" / "example1.yaml"), "--as", "px4", "--no-video",
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--as flies a mission file" in err[0]
    assert main(["run", str(FIX / "poi_orbit.csv"), "--as", "litchi", "--controller", "pd", "--out", str(tmp_path / "y")]) == 2
    assert "--controller: does not apply with --as" in capsys.readouterr().err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_compare_refuses_a_scenario_and_an_app_named_twice(tmp_path, capsys):
    from longtake.commands.main import main

    root = Path(__file__).resolve().parents[1]
    assert main(["compare", str(root / "scenarios" / "example1.yaml"), "--out", str(tmp_path / "c1")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--as flies a mission file" in err[0]
    assert main(["compare", str(FIX / "poi_orbit.csv"), "--as", "dji", "--as", "dji", "--out", str(tmp_path / "c2")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "an app named twice" in err[0]
    assert not (tmp_path / "c1").exists() and not (tmp_path / "c2").exists()
