"""The sensors and the EKF on the flight loop (issue 26, parts 1-2): the scenario fields, a
flight on the estimate, its flight.csv columns and metrics.json ``flight.estimation``."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import csv  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from longtake.errors import ScenarioError  # noqa: E402
from longtake.run import RunOptions, run_scenario  # noqa: E402
from longtake.scenario import load_scenario, parse_scenario  # noqa: E402
from longtake.sim.sensors.suite import SensorsParams  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ORBIT = ROOT / "scenarios" / "orbit_short.yaml"
HEADLESS = RunOptions(video=False, plots=False, progress=False)
BASE = ("name: s\nwaypoints:\n  - {name: A, position: [0, 0, 2], type: stop, heading_deg: 0}\n"
        "  - {name: B, position: [5, 0, 2], type: stop, speed: 2.0}\n")


def test_scenario_fields():
    sim = parse_scenario(BASE, file="s.yaml").sim
    assert sim.sensors == SensorsParams() and sim.estimator is None and sim.estimator_used == "truth"
    sim = parse_scenario(BASE + "sim: {sensor_noise: {position_m: 0.1}}\n", file="s.yaml").sim
    assert sim.estimator_used == "noisy_state"
    sim = parse_scenario(BASE + "sim: {estimator: ekf, sensors: {gps: {sigma_h_m: 0.5, rate_hz: 10}, "
                                "optical_flow: none, magnetometer: {field_world: [0, 0.2, -0.4]}}}\n",
                         file="s.yaml").sim
    assert sim.estimator_used == "ekf" and sim.sensors.optical_flow is None
    assert sim.sensors.gps.sigma_h_m == 0.5 and sim.sensors.gps.rate_hz == 10.0
    assert sim.sensors.magnetometer.field_world == (0.0, 0.2, -0.4)
    assert parse_scenario(BASE + "sim: {sensors: none}\n", file="s.yaml").sim.sensors is None
    # the sensors' rates count when they fly (any control period flies the truth)
    assert parse_scenario(BASE + "sim: {control_dt: 0.004}\n", file="s.yaml").sim.control_dt == 0.004
    for bad, where in (("{estimator: ekf, sensors: none}", r"sim\.estimator: ekf needs sensors"),
                       ("{estimator: kalman}", r"sim\.estimator: expected one of ekf, truth, noisy_state"),
                       ("{estimator: ekf, sensors: {gps: {rate_hz: 3}}}", r"sim\.sensors\.gps\.rate_hz: its period"),
                       ("{sensors: {gps: {sigma_h_m: -1}}}", r"sim\.sensors\.gps"),
                       ("{sensors: {gps: {speed: 1}}}", r"sim\.sensors\.gps"),
                       ("{sensors: {imu: none}}", r"sim\.sensors\.imu: the IMU is required"),
                       ("{sensors: {sonar: {}}}", r"sim\.sensors")):
        with pytest.raises(ScenarioError, match=r"^s\.yaml: " + where):
            parse_scenario(BASE + f"sim: {bad}\n", file="s.yaml")


def test_orbit_flies_on_the_ekf_estimate(tmp_path):
    """orbit_short on the EKF's estimate (GPS, barometer, magnetometer, range finder, optical
    flow at their rates): the whole plan flown, the estimate within a GPS-class error of the
    truth (position under 0.5 m RMS, attitude under 1 deg RMS, yaw under 1.5 deg), flight.csv
    holding it beside the truth, and the truth-fed flight unchanged by the sensors' presence."""
    text = ORBIT.read_text() + "sim: {estimator: ekf}\n"
    path = tmp_path / "orbit_ekf.yaml"
    path.write_text(text)
    res = run_scenario(load_scenario(path), tmp_path / "ekf", HEADLESS)
    f = res.metrics["flight"]
    assert "error" not in f
    assert f["flown_s"] >= res.metrics["plan"]["duration_s"]
    est = f["estimation"]
    assert est["position_rms_m"] < 0.5 and est["attitude_rms_deg"] < 1.0 and est["yaw_rms_deg"] < 1.5, est
    assert est["fused"]["gps"] > 50 and est["fused"]["mag"] > 500
    assert sum(est["rejected"].values()) < 0.02 * sum(est["fused"].values())
    on_disk = json.loads((tmp_path / "ekf" / "metrics.json").read_text())["flight"]["estimation"]
    assert on_disk["position_rms_m"] == pytest.approx(est["position_rms_m"])
    with open(tmp_path / "ekf" / "flight.csv") as fh:
        rows = list(csv.DictReader(fh))
    x = np.array([float(r["x"]) for r in rows])
    ex = np.array([float(r["est_x"]) for r in rows])
    assert len(rows) > 100 and 0.0 < np.sqrt(np.mean((x - ex) ** 2)) < 0.5
    # the framing pays for the estimate, within reason (a GPS-class error at 10 m from the POI)
    assert f["framing_rms_deg"] < 5.0
    truth = run_scenario(load_scenario(ORBIT), tmp_path / "truth", HEADLESS).metrics["flight"]
    assert "estimation" not in truth and truth["framing_rms_deg"] < f["framing_rms_deg"]
