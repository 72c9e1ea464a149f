"""The README's table of `longtake compare`: each shipped mission fixture, and one POI orbit written
as each app's mission, flown as its app would and as longtake plans it (no video: the geometric
scores, which are the same with and without it).

    MUJOCO_GL=egl .venv/bin/python bench/app_compare.py [--out renders/app_compare] [--only NAME ...]

Prints one row per flight (duration of the reference to rest, framing RMS and max against the
flight's own aim, framing RMS against the POI and the POI's share in frame, jolt score at 30 fps,
tracking RMS) and the notes of what the video shows; writes the orbit missions into
tests/fixtures/missions/orbit/ when asked (``--write-missions``).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIX = ROOT / "tests" / "fixtures" / "missions"
ORBIT = FIX / "orbit"

#: the POI orbit: 8 waypoints on a 15 m circle, 6 m up, around a POI 1.5 m up, 3 m/s, turns of 4 m
HOME = (45.5, 6.0, 0.0)
RADIUS_M, HEIGHT_M, POI_Z_M, SPEED, TURN_M, N_WP = 15.0, 6.0, 1.5, 3.0, 4.0, 8


def orbit_points() -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, N_WP + 1)  # closed: back to the start
    return np.column_stack([RADIUS_M * np.cos(a), RADIUS_M * np.sin(a), np.full(a.size, HEIGHT_M)])


def write_orbit_missions(folder: Path) -> dict[str, Path]:
    """The orbit as a Litchi CSV (focus POI on every row, curvesize 4 m), a QGroundControl plan
    (ROI, acceptance radius 4 m) and a WPML wayline (towardPOI, coordinateTurn 4 m)."""
    from longtake.missions.geodesy import GeoHome, to_geodetic
    from longtake.missions.litchi import LITCHI_HEADER

    folder.mkdir(parents=True, exist_ok=True)
    home = GeoHome(*HOME)
    P = orbit_points()
    geo = [to_geodetic(home, p) for p in P]
    plat, plon, _ = to_geodetic(home, np.array([0.0, 0.0, POI_Z_M]))
    # Litchi
    rows = [",".join(LITCHI_HEADER)]
    for k, (lat, lon, h) in enumerate(geo):
        end = k in (0, len(geo) - 1)
        row = [f"{lat:.9f}", f"{lon:.9f}", f"{h:.3f}", "0", "0" if end else f"{TURN_M:g}", "0", "1", "0"]
        row += ["-1", "0"] * 15
        row += ["0", f"{SPEED:g}", f"{plat:.9f}", f"{plon:.9f}", f"{POI_Z_M:g}", "0", "-1", "-1"]
        rows.append(",".join(row))
    (folder / "orbit_litchi.csv").write_text("\n".join(rows) + "\n")
    # QGroundControl (PX4)
    items = [{"autoContinue": True, "command": 22, "doJumpId": 1, "frame": 3,
              "params": [0, 0, 0, None, round(geo[0][0], 9), round(geo[0][1], 9), HEIGHT_M], "type": "SimpleItem"},
             {"autoContinue": True, "command": 195, "doJumpId": 2, "frame": 3,
              "params": [0, 0, 0, 0, round(plat, 9), round(plon, 9), POI_Z_M], "type": "SimpleItem"}]
    for k, (lat, lon, h) in enumerate(geo[1:], start=1):
        items.append({"autoContinue": True, "command": 16, "doJumpId": len(items) + 1, "frame": 3,
                      "params": [0, TURN_M, 0, None, round(lat, 9), round(lon, 9), HEIGHT_M], "type": "SimpleItem"})
    plan = {"fileType": "Plan", "geoFence": {"circles": [], "polygons": [], "version": 2}, "groundStation": "longtake",
            "mission": {"cruiseSpeed": SPEED, "firmwareType": 12, "globalPlanAltitudeMode": 1, "hoverSpeed": SPEED,
                        "items": items, "plannedHomePosition": list(HOME), "vehicleType": 2, "version": 2},
            "rallyPoints": {"points": [], "version": 2}, "version": 1}
    (folder / "orbit_px4.plan").write_text(json.dumps(plan, indent=2) + "\n")
    # WPML (DJI)
    pms = []
    for k, (lat, lon, h) in enumerate(geo):
        end = k in (0, len(geo) - 1)
        turn = "toPointAndStopWithDiscontinuityCurvature" if end else "coordinateTurn"
        pms.append(
            f"<Placemark><Point><coordinates>{lon:.9f},{lat:.9f}</coordinates></Point><wpml:index>{k}</wpml:index>"
            f"<wpml:executeHeight>{HEIGHT_M:g}</wpml:executeHeight><wpml:waypointSpeed>{SPEED:g}</wpml:waypointSpeed>"
            "<wpml:waypointHeadingParam><wpml:waypointHeadingMode>towardPOI</wpml:waypointHeadingMode>"
            f"<wpml:waypointPoiPoint>{plat:.9f},{plon:.9f},{POI_Z_M:g}</wpml:waypointPoiPoint></wpml:waypointHeadingParam>"
            f"<wpml:waypointTurnParam><wpml:waypointTurnMode>{turn}</wpml:waypointTurnMode>"
            f"<wpml:waypointTurnDampingDist>{0 if end else TURN_M:g}</wpml:waypointTurnDampingDist></wpml:waypointTurnParam>"
            "</Placemark>")
    xml = ('<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2" '
           'xmlns:wpml="http://www.dji.com/wpmz/1.0.2"><Document>\n'
           '<wpml:missionConfig><wpml:finishAction>noAction</wpml:finishAction></wpml:missionConfig>\n'
           f'<Folder><wpml:executeHeightMode>relativeToStartPoint</wpml:executeHeightMode>'
           f'<wpml:autoFlightSpeed>{SPEED:g}</wpml:autoFlightSpeed>\n' + "\n".join(pms) + "\n</Folder></Document></kml>\n")
    (folder / "orbit_dji.wpml").write_text(xml)
    return {"litchi": folder / "orbit_litchi.csv", "px4": folder / "orbit_px4.plan", "dji": folder / "orbit_dji.wpml"}


def _kmz(src: Path, dst: Path) -> Path:
    with zipfile.ZipFile(dst, "w") as z:
        for f in sorted(src.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(src).as_posix())
    return dst


def missions(tmp: Path) -> dict[str, Path]:
    out = {n: FIX / n for n in ("poi_orbit.csv", "feet_interpolate.csv", "orbit_roi.plan", "amsl_yaw.plan",
                                 "legacy_items.plan")}
    for d in ("wpml_relative", "wpml_wgs84"):
        out[d] = _kmz(FIX / d, tmp / f"{d}.kmz")
    for app, p in write_orbit_missions(ORBIT if ORBIT.exists() else tmp / "orbit").items():
        out[p.name] = p
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "renders" / "app_compare"))
    ap.add_argument("--only", nargs="*", help="mission names to fly (default: all)")
    ap.add_argument("--write-missions", action="store_true", help=f"write the orbit missions into {ORBIT}")
    args = ap.parse_args()
    if args.write_missions:
        for p in write_orbit_missions(ORBIT).values():
            print(f"wrote {p}")
        return 0
    from longtake.missions.apps.compare import compare_mission
    from longtake.run import RunOptions

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ms = missions(out)
    keys = ("duration_s", "framing_rms_deg", "framing_max_deg", "framing_rms_deg_poi", "poi_in_frame_fraction",
            "jolt_score", "tracking_rms_m")
    print("| mission | flight | " + " | ".join(keys) + " |")
    print("|---|---|" + "---|" * len(keys))
    notes = []
    for name, path in ms.items():
        if args.only and name not in args.only:
            continue
        w0 = time.perf_counter()
        doc = compare_mission(path, out / Path(name).stem, None, RunOptions(video=False, progress=False, plots=True))
        for fl_name, fl in doc["flights"].items():
            cells = ["-" if fl.get(k) is None else f"{fl[k]:.3g}" for k in keys]
            print(f"| {name} | {fl_name} | " + " | ".join(cells) + " |")
            notes += [f"{name} / {fl_name}: {n}" for n in fl.get("notes", [])]
        print(f"<!-- {name}: {time.perf_counter() - w0:.0f} s wall -->", file=sys.stderr)
        sys.stdout.flush()
    print()
    for n in notes:
        print(f"- {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
