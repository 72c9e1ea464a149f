"""The camera models in the flight loop: residuals grow with the gusts under eis and gimbal and
are 0 under ideal; the ideal camera is the virtual gimbal (no hook, the record rebuilt as before);
the rendered camera is what is scored; a rendered flight with EIS, rolling shutter and blur."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from longtake.flight.score import camera_track, score_record
from longtake.flight.setup import FlightOptions, build_flight
from longtake.planned import plan_scenario
from longtake.scenario import load_scenario
from longtake.scenario.specs import WindSpec

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def orbit():
    return plan_scenario(load_scenario(ROOT / "scenarios" / "orbit_short.yaml"))


def _fly(planned, camera: str, gusts: float = 0.0, seconds: float = 4.0, **kw):
    scn = planned.scenario
    wind = WindSpec(mean=scn.wind.mean, gust_intensity=gusts, gust_time_constant=1.0, seed=3)
    p = dataclasses.replace(planned, scenario=dataclasses.replace(scn, wind=wind))
    flight = build_flight(p, FlightOptions(max_duration_s=seconds, camera=camera, **kw))
    flight.reset()
    record = flight.loop.fly(n_steps=flight.n_steps)
    return flight, record, score_record(record, flight.targets, camera=flight.camera)


def test_residuals_grow_with_gust_intensity_under_eis_and_gimbal_and_are_zero_under_ideal(orbit):
    """orbit_short, 4 s, gusts 0, 0.75 and 1.5 m/s RMS (no sensor noise): the residual RMS rises
    with the gusts under eis (the latency times the body's rates) and gimbal (the motors' finite
    stiffness against the body's rates, and the IMU noise), and is 0 under ideal."""
    res = {}
    for model in ("ideal", "eis", "gimbal"):
        res[model] = [_fly(orbit, model, g)[2].metrics["stabilisation"]["residual_rms_deg"] for g in (0.0, 0.75, 1.5)]
    assert res["ideal"] == [0.0, 0.0, 0.0]
    for model in ("eis", "gimbal"):
        r = res[model]
        assert 0.0 < r[0] < r[1] < r[2], (model, r)
    assert res["eis"][2] > 1.5 * res["eis"][0]


def test_the_ideal_camera_is_the_virtual_gimbal_and_the_others_are_scored_as_rendered(orbit):
    f_ideal, rec_ideal, sc_ideal = _fly(orbit, "ideal", 0.75, seconds=3.0)
    assert rec_ideal.cam_R is None                     # no hook: the virtual gimbal rebuilt per row
    assert not any(type(h).__name__ == "CameraModelHook" for h in f_ideal.loop.hooks)
    f_eis, rec_eis, sc_eis = _fly(orbit, "eis", 0.75, seconds=3.0)
    np.testing.assert_array_equal(rec_eis.position, rec_ideal.position)   # the camera does not fly the drone
    tr = camera_track(rec_eis, f_eis.targets)
    np.testing.assert_array_equal(tr.R_world_cam, rec_eis.cam_R)
    assert sc_eis.metrics["stabilisation"]["model"] == "eis"
    assert sc_eis.metrics["framing_rms_deg"] != sc_ideal.metrics["framing_rms_deg"]


def test_a_rendered_eis_flight_with_rolling_shutter_and_blur(orbit, tmp_path):
    """160 x 90 at 10 fps, 1.5 s: the frames are made (rolling shutter 30 ms, exposure 10 ms) and
    differ from the same flight without the effects, where the camera turns."""
    def frames(**kw):
        flight, _, _ = _fly(orbit, "eis", 0.75, seconds=1.5, video=True, width=160, height=90, fps=10, **kw)
        return flight.camera.last_frame, len(flight.camera.frames)
    plain, n = frames()
    shaken, n2 = frames(rolling_shutter_s=0.03, exposure_s=0.01)
    assert n == n2 == 16
    assert plain.shape == shaken.shape == (90, 160, 3)
    assert np.abs(plain.astype(int) - shaken.astype(int)).mean() > 0.05


SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.parametrize("model", ["ideal", "gimbal"])
@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_shipped_scenario_flies_under_the_other_models(path, model, tmp_path):
    """The default model (eis) flies them in test_scenarios; here ideal and gimbal fly them whole,
    framing within 1.5x their expect: bound (those are eis's) and the residual 0 under ideal."""
    from longtake.run import RunOptions, run_scenario

    scn = load_scenario(path)
    m = run_scenario(scn, tmp_path, RunOptions(video=False, plots=False, progress=False, camera=model)).metrics
    f = m["flight"]
    assert f["flown_s"] >= m["plan"]["duration_s"]
    assert f["stabilisation"]["model"] == model
    assert f["framing_rms_deg"] <= 1.5 * scn.expect.framing_rms_deg
    if model == "ideal":
        assert f["stabilisation"]["residual_max_deg"] == 0.0
