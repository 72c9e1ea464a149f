"""Composed framing (issue 24, Part 6): the angles that put a POI at an image point, against
MuJoCo's own camera and the pinhole projection, and their derivatives against differences."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from longtake.planning.composition import (ONBOARD_FOVY, composed_angles, elevation_terms, frame_offset,
                                           heading_terms)
from longtake.scoring.framing import project_point
from longtake.sim.world import VEHICLE_XML


def test_onboard_fovy_is_the_model_s():
    m = mujoco.MjModel.from_xml_path(str(VEHICLE_XML))
    assert math.radians(float(m.cam_fovy[m.camera("onboard").id])) == pytest.approx(ONBOARD_FOVY)


@pytest.mark.parametrize("u, v", [(1 / 3, 1 / 3), (2 / 3, 0.5), (0.5, 0.7), (0.2, 0.85), (0.5, 0.5)])
def test_composed_angles_put_the_poi_at_the_target(u, v):
    """The POI projects (pinhole, the scoring's project_point) to (u W, v H) within 1e-6 px."""
    W, H = 640, 360
    a, b = frame_offset(u, v, W, H)
    rng = np.random.default_rng(3)
    for _ in range(20):
        cam = rng.uniform(-20, 20, 3)
        poi = cam + rng.uniform(-1, 1, 3) * [30, 30, 8]
        d = (poi - cam) / np.linalg.norm(poi - cam)
        psi, theta = composed_angles(math.atan2(d[1], d[0]), math.asin(d[2]), a, b)
        fwd = np.array([math.cos(theta) * math.cos(psi), math.cos(theta) * math.sin(psi), math.sin(theta)])
        right = np.array([math.sin(psi), -math.cos(psi), 0.0])
        up = np.cross(right, fwd)
        R = np.column_stack([right, up, -fwd])      # MuJoCo's camera: x right, y up, looks along -z
        uv = project_point(poi, cam, R, ONBOARD_FOVY, W, H)
        np.testing.assert_allclose(uv, [u * W, v * H], atol=1e-6)


def test_terms_derivatives_match_differences():
    a, b = frame_offset(1 / 3, 1 / 3, 640, 360)
    al = np.linspace(-1.0, 1.0, 41)
    eps = 1e-5
    for terms in (elevation_terms, heading_terms):
        f, f1, f2 = terms(al, a, b)
        fp, fp1, _ = terms(al + eps, a, b)
        fm, fm1, _ = terms(al - eps, a, b)
        np.testing.assert_allclose(f1, (fp - fm) / (2 * eps), atol=1e-7)
        np.testing.assert_allclose(f2, (fp1 - fm1) / (2 * eps), atol=1e-6)
    f, f1, f2 = elevation_terms(al, 0.0, 0.0)                  # the centre: the identity
    np.testing.assert_allclose(f, al, atol=1e-12)
    np.testing.assert_allclose(heading_terms(al, 0.0, 0.0)[0], 0.0, atol=1e-12)


def test_frame_at_puts_the_subject_at_its_image_point_in_flight(tmp_path):
    """orbit_short with the fountain composed on the thirds (frame_at [1/3, 1/3]) flown with
    video at 320 x 180: the magenta marker found in each frame lies within 2 % of the image
    width of the target point (RMS, and the geometric projection too), and the framing error is
    measured to that point (as small as the centred orbit's)."""
    import dataclasses
    from pathlib import Path

    from longtake.run import RunOptions, run_scenario
    from longtake.scenario import load_scenario

    src = Path(__file__).resolve().parents[1] / "scenarios" / "orbit_short.yaml"
    text = src.read_text().replace("heading: {mode: poi, poi: fountain}",
                                   "heading: {mode: poi, poi: fountain, frame_at: [0.3333, 0.3333]}").replace(
        "heading_deg: 90, elevation_deg: -14", "heading_deg: 74.24, elevation_deg: -23.40")   # W0 composed too
    f = tmp_path / "thirds.yaml"
    f.write_text(text)
    scn = load_scenario(f)
    w = scn.plan.waypoints[1]
    assert w.heading.frame_at == w.elevation.frame_at == (0.3333, 0.3333)   # the leg's point, on both axes
    scn = dataclasses.replace(scn, render=dataclasses.replace(scn.render, markers=True))
    opts = RunOptions(video=True, width=320, height=180, fps=15, plots=False, progress=False)
    m = run_scenario(scn, tmp_path / "run", opts).metrics["flight"]
    img = m["image"]
    assert img["marker_frames"] >= 0.9 * img["poi_frames"] > 50
    assert img["framing_rms_px_measured"] < 0.02 * 320, img
    assert m["framing_rms_px"] < 0.02 * 320
    assert m["framing_rms_deg"] < 0.5                     # orbit_short's own bound, centred
