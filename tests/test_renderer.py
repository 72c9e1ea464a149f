"""Off-screen renders of the onboard camera checked against the pinhole projection."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from longtake.sim.renderer import FrameClock, OnboardRenderer, ensure_gl_backend
import mujoco  # noqa: E402  (after the renderer module chose MUJOCO_GL)

from longtake.scoring.framing import check_marker, find_marker, project_point
from longtake.sim.errors import RateError
from longtake.sim.gimbal import VirtualGimbal
from scene_fixture import MARKER_POS, scene_xml, set_pose

W, H = 640, 360


@pytest.fixture(scope="module")
def scene():
    m = mujoco.MjModel.from_xml_string(scene_xml())
    d = mujoco.MjData(m)
    r = OnboardRenderer(m, "onboard", W, H)
    yield m, d, r
    r.close()


def test_backend_is_off_screen():
    assert ensure_gl_backend() in ("egl", "osmesa")


def _pose_towards_marker(m, d, gimbal, rng, off_h, off_e):
    pos = np.array([0.0, 0.0, 2.0]) + rng.uniform(-1.5, 1.5, 3)
    rel = MARKER_POS - pos
    h = math.atan2(rel[1], rel[0])
    e = math.asin(rel[2] / np.linalg.norm(rel))
    yaw = h + rng.uniform(-0.3, 0.3)
    roll, pitch = rng.uniform(-0.35, 0.35, 2)
    q = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat()
    set_pose(m, d, pos, np.roll(q, 1))
    return gimbal.apply(d, h + off_h, e + off_e)


def test_render_is_nontrivial(scene):
    m, d, r = scene
    set_pose(m, d, [0, 0, 2], [1, 0, 0, 0])
    img = r.render(d)
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    assert img.std() > 10.0                      # not a uniform (e.g. black) frame
    assert len(np.unique(img.reshape(-1, 3)[::37], axis=0)) > 50


def test_marker_centroid_matches_projection(scene):
    """The whole pipeline: gimbal -> cam_quat -> render agrees with the pinhole model (<3 px)."""
    m, d, r = scene
    gimbal = VirtualGimbal(m, "onboard")
    rng = np.random.default_rng(7)
    offsets = [(0.0, 0.0), (0.25, 0.1), (-0.3, -0.12), (0.2, -0.15), (-0.15, 0.17)]
    far_from_centre = 0
    for off_h, off_e in offsets:
        res = _pose_towards_marker(m, d, gimbal, rng, off_h, off_e)
        assert not res.clamped
        img = r.render(d)
        uv = project_point(MARKER_POS, d.cam_xpos[0], d.cam_xmat[0].reshape(3, 3), r.fovy, W, H)
        det = find_marker(img, near=uv)
        assert det is not None, f"marker not found near {uv}"
        assert not det.touches_border
        assert det.n_pixels > 100
        err = math.hypot(det.u - uv[0], det.v - uv[1])
        assert err < 3.0, f"detected {det.u:.1f},{det.v:.1f} vs projected {uv}: {err:.2f} px"
        far_from_centre += math.hypot(uv[0] - W / 2, uv[1] - H / 2) > 60
    assert far_from_centre >= 3   # the check is off-axis, not only at the image centre


def test_marker_absent_when_looking_away(scene):
    m, d, r = scene
    gimbal = VirtualGimbal(m, "onboard")
    rel = MARKER_POS - np.array([0, 0, 2.0])
    h_away = math.atan2(rel[1], rel[0]) + math.pi
    q = Rotation.from_euler("Z", h_away).as_quat()
    set_pose(m, d, [0, 0, 2], np.roll(q, 1))
    gimbal.apply(d, h_away, 0.0)
    img = r.render(d)
    assert find_marker(img) is None
    chk = check_marker(img, MARKER_POS, d.cam_xpos[0], d.cam_xmat[0].reshape(3, 3), r.fovy)
    assert chk.detected is None and math.isnan(chk.error_px)
    uv = project_point(MARKER_POS, d.cam_xpos[0], d.cam_xmat[0].reshape(3, 3), r.fovy, W, H)
    assert np.all(np.isnan(uv))   # behind the camera


def test_quality_mode_and_model_left_unchanged():
    m = mujoco.MjModel.from_xml_string(scene_xml(n_boxes=10))
    d = mujoco.MjData(m)
    set_pose(m, d, [0, 0, 2], [1, 0, 0, 0])
    before = (m.vis.global_.offwidth, m.vis.global_.offheight, m.vis.quality.offsamples,
              m.vis.quality.shadowsize)
    with OnboardRenderer(m, "onboard", 320, 180, quality=False) as fast, \
            OnboardRenderer(m, "onboard", 320, 180, quality=True) as nice:
        a, b = fast.render(d), nice.render(d)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            assert not fast.scene.flags[flag] and nice.scene.flags[flag]
    assert (m.vis.global_.offwidth, m.vis.global_.offheight, m.vis.quality.offsamples,
            m.vis.quality.shadowsize) == before
    # shadows/reflections/multisampling change the image, but not what it shows
    diff = np.abs(a.astype(int) - b.astype(int)).mean()
    assert 0.0 < diff < 30.0
    # a size above the model's off-screen buffer works (the buffer is enlarged for the context)
    with OnboardRenderer(m, "onboard", 800, 450) as big:
        assert big.render(d).shape == (450, 800, 3)
    assert m.vis.global_.offwidth == before[0]


def test_renderer_errors():
    m = mujoco.MjModel.from_xml_string(scene_xml(n_boxes=0))
    with pytest.raises(ValueError, match="no camera"):
        OnboardRenderer(m, "nope")
    r = OnboardRenderer(m, "onboard", 64, 36)
    r.close()
    with pytest.raises(RuntimeError, match="after close"):
        r.render(mujoco.MjData(m))


@pytest.mark.parametrize("fps, dt", [(30.0, 0.01), (30.0, 1 / 300), (25.0, 0.004), (24.0, 0.005),
                                     (30.0, 1 / 30)])
def test_frame_clock_on_the_simulation_clock(fps, dt):
    clock = FrameClock(fps, dt)
    n_steps = 2000
    due = [k for k in range(n_steps) if clock.is_due(k)]
    assert len(due) == clock.n_frames(n_steps)
    assert due[0] == 0
    # frame i is taken on the step nearest to its nominal time, within half a control step
    for i, k in enumerate(due):
        assert clock.frame_index(k) == i
        assert abs(k * dt - i / fps) <= 0.5 * dt + 1e-12
        assert abs(k * dt - i / fps) <= clock.max_jitter_s + 1e-12
    # the frame count is that of the duration at the video rate
    assert len(due) == pytest.approx(n_steps * dt * fps, abs=1.0)


def test_frame_clock_rate_checks():
    assert FrameClock(30.0, 1 / 300, strict=True).steps_per_frame == pytest.approx(10.0)
    assert FrameClock(30.0, 1 / 300).max_jitter_s == 0.0
    with pytest.raises(RateError, match="longer than the frame period"):
        FrameClock(30.0, 0.05)
    with pytest.raises(RateError, match="whole multiple"):
        FrameClock(30.0, 0.01, strict=True)
    with pytest.raises(RateError, match="positive"):
        FrameClock(0.0, 0.01)


@pytest.mark.parametrize("W, H", [(640, 360), (320, 180)])
def test_world_model_marker_matches_projection(W, H):
    """Integration with the project's world (models/bebop2.xml + sim/world.py)."""
    from longtake.sim import world

    poi = np.array([25.0, 12.0, 3.0])
    m = world.build_world({"statue": poi}, n_buildings=8)
    d = mujoco.MjData(m)
    gimbal = VirtualGimbal(m, "onboard")
    with OnboardRenderer(m, "onboard", W, H) as r:
        for pos, dh, de in [([0, 0, 2], 0.1, -0.05), ([10, 0, 4], -0.2, 0.08), ([18, 20, 5], 0.0, 0.0)]:
            rel = poi - np.array(pos, float)
            h = math.atan2(rel[1], rel[0])
            e = math.asin(rel[2] / np.linalg.norm(rel))
            d.qpos[:3] = pos
            d.qpos[3:7] = [math.cos(h / 2), 0, 0, math.sin(h / 2)]
            mujoco.mj_forward(m, d)
            assert not gimbal.apply(d, h + dh, e + de).clamped
            img = r.render(d)
            uv = project_point(poi, d.cam_xpos[gimbal.cam_id],
                               d.cam_xmat[gimbal.cam_id].reshape(3, 3), r.fovy, W, H)
            chk = check_marker(img, poi, d.cam_xpos[gimbal.cam_id],
                               d.cam_xmat[gimbal.cam_id].reshape(3, 3), r.fovy)
            np.testing.assert_allclose(chk.projected, uv)
            assert chk.detected is not None and chk.error_px < 3.0
            np.testing.assert_allclose(chk.offset_px, [chk.detected.u - W / 2,
                                                       chk.detected.v - H / 2])


def test_renders_even_when_mujoco_was_imported_first(tmp_path):
    """MuJoCo reads MUJOCO_GL at import; the renderer makes its own context, so order is free."""
    import os
    import subprocess
    import sys

    code = ("import mujoco, numpy as np\n"
            "from longtake.sim.renderer import OnboardRenderer\n"
            "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><light pos=\"0 0 3\"/>"
            "<geom type=\"sphere\" size=\"1\" rgba=\"1 0 1 1\"/><camera name=\"onboard\" "
            "pos=\"0 0 5\"/></worldbody></mujoco>')\n"
            "d = mujoco.MjData(m); mujoco.mj_forward(m, d)\n"
            "img = OnboardRenderer(m, 'onboard', 64, 48).render(d)\n"
            "print(int(img[24, 32, 0]), int(img[24, 32, 1]))\n")
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    red, green = map(int, out.stdout.split())
    assert red - green > 100     # the magenta sphere fills the image centre (not black)
