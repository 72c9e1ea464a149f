"""Regression tests: every scenario in scenarios/ flies headless within its ``expect:`` bounds,
one short scenario is rendered and its image-measured framing checked against the geometric
one, and the paper's FOH-MPC beats the PD tracker and the ZOH-MPC on the outdoor flight.
"""
from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import pytest

from longtake.run import RunOptions, run_scenario
from longtake.scenario import load_scenario

SCENARIOS = sorted((Path(__file__).resolve().parents[1] / "scenarios").glob("*.yaml"))
HEADLESS = RunOptions(video=False, plots=False, progress=False)


def _fly(path: Path, out: Path, **kw):
    opts = RunOptions(**{**HEADLESS.__dict__, **kw})
    return run_scenario(load_scenario(path), out, opts).metrics


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario_within_its_expect_bounds(path, tmp_path):
    scn = load_scenario(path)
    assert scn.expect.bounds(), f"{path.name} has no expect: bounds"
    metrics = run_scenario(scn, tmp_path, HEADLESS).metrics
    assert scn.expect.violations(metrics) == []
    # The files other programs read are there and agree with the metrics.
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["flight"]["framing_rms_deg"] == pytest.approx(metrics["flight"]["framing_rms_deg"])
    header = (tmp_path / "flight.csv").read_text().splitlines()[0]
    assert header.startswith("t,x,y,z,vx,vy,vz,qw,qx,qy,qz,p,q,r,cam_heading_deg,cam_elevation_deg,"
                             "heading_ref_deg,elevation_ref_deg,framing_error_deg")
    # The whole plan was flown: the flight log reaches the end of the trajectory.
    assert metrics["flight"]["flown_s"] >= metrics["plan"]["duration_s"]


def test_rendered_framing_matches_geometry(tmp_path):
    """orbit_short at 320 x 180, 15 fps: the magenta marker found in each frame lies where the
    geometric projection puts the POI (within 1.5 px RMS, 4 px worst: the marker is ~10 px
    wide, and H.264 is not involved since detection runs on the rendered frames), and the
    measured offset from the image centre agrees with the geometric framing_rms_px."""
    path = next(p for p in SCENARIOS if p.stem == "orbit_short")
    m = _fly(path, tmp_path, video=True, width=320, height=180, fps=15)["flight"]
    img = m["image"]
    video = tmp_path / "onboard.mp4"
    assert video.stat().st_size > 10_000
    mask = os.umask(0)
    os.umask(mask)
    assert video.stat().st_mode & 0o777 == 0o666 & ~mask  # the usual mode, not mkstemp's 0600
    assert img["marker_frames"] >= 0.9 * img["poi_frames"] > 100
    assert img["marker_vs_projection_rms_px"] < 1.5
    assert img["marker_vs_projection_max_px"] < 4.0
    assert img["framing_rms_px_measured"] == pytest.approx(m["framing_rms_px"], abs=1.5)
    # The same flight, headless, gives the same geometric scores (scoring does not depend on video).
    m2 = _fly(path, tmp_path / "headless", fps=15)["flight"]
    assert m2["framing_rms_deg"] == pytest.approx(m["framing_rms_deg"], rel=1e-9)
    assert m2["jolt_score"] == pytest.approx(m["jolt_score"], rel=1e-9)


def test_foh_mpc_frames_better_and_smoother_than_baselines(tmp_path):
    """Outdoor flight, the paper's ideal camera (under the default eis camera the crop follows the
    outdoor flight's noisy attitude estimate, and those jolts, ~14,600 deg/s^3, swamp every
    controller's). FOH-MPC against ZOH-MPC: better framing and at least 3x fewer jolts.
    Against the PD tracker (no preview): at least 2x lower framing error (issue 4's target).

    Jolts against PD: the PD tracker lags the reference by ~3 deg and so low-passes it; the
    FOH-MPC follows it and inherits its jerk (the raw reference scores ~3.3 deg/s^3, the chain
    ~1.6, PD ~1.5). With the zero-phase low-pass of the previewed reference
    (camera_control.reference_filter_hz, 0.3 Hz: no lag, the reference is known ahead) the
    FOH-MPC has fewer jolts than the PD tracker while framing still 20x better; without it, its
    jolts stay within 10 % of PD's."""
    path = next(p for p in SCENARIOS if p.stem == "outdoor_flight")
    res = {c: _fly(path, tmp_path / c, controller=c, camera="ideal")["flight"] for c in ("foh_mpc", "zoh_mpc", "pd")}
    foh, zoh, pd = res["foh_mpc"], res["zoh_mpc"], res["pd"]
    assert foh["framing_rms_deg"] * 2 <= pd["framing_rms_deg"]
    assert foh["framing_rms_deg"] <= zoh["framing_rms_deg"]
    assert foh["jolt_score"] * 3 <= zoh["jolt_score"]
    assert foh["jolt_score"] <= 1.1 * pd["jolt_score"]
    scn = load_scenario(path)
    filtered = dataclasses.replace(scn, camera=dataclasses.replace(scn.camera, reference_filter_hz=0.3))
    ideal = RunOptions(**{**HEADLESS.__dict__, "camera": "ideal"})
    ff = run_scenario(filtered, tmp_path / "foh_filtered", ideal).metrics["flight"]
    assert ff["jolt_score"] < pd["jolt_score"]
    assert ff["framing_rms_deg"] * 10 <= pd["framing_rms_deg"]
    assert ff["framing_rms_deg"] <= zoh["framing_rms_deg"]
    # the PD tracker previews nothing, so the filter option leaves it unchanged
    pf = run_scenario(filtered, tmp_path / "pd_filtered", RunOptions(**{**ideal.__dict__, "controller": "pd"}))
    assert pf.metrics["flight"]["jolt_score"] == pd["jolt_score"]


def test_two_runs_are_identical(tmp_path):
    """Same scenario (with gusts) and seed: bit-identical flight logs."""
    path = next(p for p in SCENARIOS if p.stem == "outdoor_flight")
    a = _fly(path, tmp_path / "a", max_duration_s=8.0)
    b = _fly(path, tmp_path / "b", max_duration_s=8.0)
    assert (tmp_path / "a" / "flight.csv").read_bytes() == (tmp_path / "b" / "flight.csv").read_bytes()
    assert a["flight"]["tracking_rms_m"] == b["flight"]["tracking_rms_m"] > 0


def test_crash_keeps_the_log_and_says_when(tmp_path):
    """A plan through the ground (W1 locked 1 m below the lawn): the flight hits the ground and
    stops with FlightFailed saying when; flight.csv and metrics.json of what was flown are on
    disk, no video is left half-written."""
    from longtake.run import FlightFailed

    text = (SCENARIOS[0].parent / "orbit_short.yaml").read_text()
    text = text.replace("position: [10, 0, 5]\n    type: autonext\n    radius: 2.5", "position: [10, 0, 0]\n    type: lock")
    bad = tmp_path / "underground.yaml"
    bad.write_text(text)
    with pytest.raises(FlightFailed, match=r"at t = [0-9.]+ s, position .*ground"):
        run_scenario(load_scenario(bad), tmp_path / "out", RunOptions(video=True, width=64, height=36,
                                                                      plots=False, progress=False))
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert "error" in m["flight"]
    rows = (tmp_path / "out" / "flight.csv").read_text().splitlines()
    assert len(rows) > 2
    assert not (tmp_path / "out" / "onboard.mp4").exists()
    assert not list((tmp_path / "out").glob(".*partial*"))
    page = (tmp_path / "out" / "report.html").read_text()  # the report says what failed, and shows no video
    assert "<b>flight failed:</b>" in page and "ground" in page and "<video" not in page


def test_reference_filter_option_is_validated():
    from longtake.errors import ScenarioError
    from longtake.scenario import parse_scenario

    text = (SCENARIOS[0].parent / "orbit_short.yaml").read_text()
    assert parse_scenario(text).camera.reference_filter_hz == 0.0     # default: the raw reference
    assert parse_scenario(text + "camera_control: {reference_filter_hz: 0.3}\n").camera.reference_filter_hz == 0.3
    with pytest.raises(ScenarioError, match=r"^x.yaml: camera_control.reference_filter_hz: "):
        parse_scenario(text + "camera_control: {reference_filter_hz: -1}\n", file="x.yaml")
