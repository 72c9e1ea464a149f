"""Virtual gimbal (Sec. IV-A): level horizon, cone limits, the MuJoCo camera it drives."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import mujoco

from longtake.sim.gimbal import (GimbalError, GimbalLimits, VirtualGimbal, camera_orientation,
                                 look_rotation, mat_to_quat_wxyz)
from scene_fixture import scene_xml, set_pose

LIM = GimbalLimits()
RNG_SEED = 1234


def _axis(h, e):
    return np.array([math.cos(e) * math.cos(h), math.cos(e) * math.sin(h), math.sin(e)])


def _body(roll, pitch, yaw):
    # FLU body, ZYX (yaw, pitch, roll) intrinsic; a positive pitch about +y tilts the nose down.
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()


def test_camera_looking_east_has_the_documented_quaternion():
    # MuJoCo cameras look along -z with +y up: east-looking, z up is quat (0.5, 0.5, -0.5, -0.5).
    R = look_rotation(np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(R, [[0, 0, -1], [-1, 0, 0], [0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(mat_to_quat_wxyz(R), [0.5, 0.5, -0.5, -0.5], atol=1e-12)


def test_horizon_level_and_upright_for_any_body_attitude():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(300):
        roll, pitch = rng.uniform(-0.6, 0.6, size=2)
        yaw = rng.uniform(-math.pi, math.pi)
        R_wb = _body(roll, pitch, yaw)
        h = yaw + rng.uniform(-1.2, 1.2)
        e = rng.uniform(-1.4, 0.6)
        res = camera_orientation(R_wb, h, e, LIM)
        R = res.R_world_cam
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        assert abs(R[2, 0]) < 1e-12            # image x (right) axis horizontal: no roll
        assert R[2, 1] >= -1e-12               # image up axis points up: not upside down
        # the quaternion reproduces R (camera hangs directly from the body here)
        Rq = Rotation.from_quat(np.roll(res.cam_quat_body, -1)).as_matrix()
        np.testing.assert_allclose(R_wb @ Rq, R, atol=1e-9)


def test_within_cone_actual_equals_desired():
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(200):
        R_wb = _body(*rng.uniform(-0.3, 0.3, size=2), rng.uniform(-3, 3))
        # a desired direction inside the cone (5 % margin), built in the body frame
        pan = rng.uniform(-LIM.pan_max, LIM.pan_max) * 0.95
        tilt = rng.uniform(LIM.tilt_min, LIM.tilt_max) * 0.95
        d_body = np.array([math.cos(tilt) * math.cos(pan), math.cos(tilt) * math.sin(pan),
                           math.sin(tilt)])
        d = R_wb @ d_body
        h_des = math.atan2(d[1], d[0]) + 2 * math.pi * rng.integers(-2, 3)  # any winding
        e_des = math.asin(d[2])
        res = camera_orientation(R_wb, h_des, e_des, LIM)
        assert not res.clamped
        np.testing.assert_allclose(res.axis_world, d, atol=1e-12)
        assert res.heading == pytest.approx(h_des, abs=1e-9)   # keeps the reference's winding
        assert res.elevation == pytest.approx(e_des, abs=1e-9)
        assert res.pan == pytest.approx(pan, abs=1e-9)
        assert res.tilt == pytest.approx(tilt, abs=1e-9)


@pytest.mark.parametrize("pan_deg, tilt_deg, want_pan_deg, want_tilt_deg", [
    (50.0, 0.0, 35.0, 0.0),
    (-60.0, -10.0, -35.0, -10.0),
    (10.0, 30.0, 10.0, 17.0),
    (0.0, -88.0, 0.0, -83.0),
    (120.0, 40.0, 35.0, 17.0),
])
def test_outside_cone_clamped_to_the_bound(pan_deg, tilt_deg, want_pan_deg, want_tilt_deg):
    R_wb = _body(0.1, -0.15, 0.7)
    p, t = math.radians(pan_deg), math.radians(tilt_deg)
    d = R_wb @ np.array([math.cos(t) * math.cos(p), math.cos(t) * math.sin(p), math.sin(t)])
    res = camera_orientation(R_wb, math.atan2(d[1], d[0]), math.asin(d[2]), LIM)
    assert res.clamped
    assert math.degrees(res.pan) == pytest.approx(want_pan_deg, abs=1e-9)
    assert math.degrees(res.tilt) == pytest.approx(want_tilt_deg, abs=1e-9)
    a_body = R_wb.T @ res.axis_world
    assert math.degrees(math.atan2(a_body[1], a_body[0])) == pytest.approx(want_pan_deg, abs=1e-9)
    assert math.degrees(math.asin(a_body[2])) == pytest.approx(want_tilt_deg, abs=1e-9)
    assert abs(res.R_world_cam[2, 0]) < 1e-12  # still level


def test_level_body_pan_is_heading_difference():
    # Level body: the pan is the wrapped heading difference, tilt the elevation.
    yaw = math.radians(170.0)
    res = camera_orientation(_body(0, 0, yaw), math.radians(-170.0), math.radians(-20.0), LIM)
    assert math.degrees(res.pan) == pytest.approx(20.0, abs=1e-9)
    assert math.degrees(res.tilt) == pytest.approx(-20.0, abs=1e-9)
    assert not res.clamped


def test_limits_validated():
    with pytest.raises(GimbalError, match="tilt_min"):
        GimbalLimits(tilt_min=0.5, tilt_max=0.1)
    with pytest.raises(GimbalError, match="pan_max"):
        GimbalLimits(pan_max=-0.1)
    lim = GimbalLimits.from_deg(30, -60, 10)
    assert lim.pan_max == pytest.approx(math.radians(30))


def test_virtual_gimbal_drives_the_mujoco_camera():
    m = mujoco.MjModel.from_xml_string(scene_xml(n_boxes=0))
    d = mujoco.MjData(m)
    gimbal = VirtualGimbal(m, "onboard")
    assert m.body(gimbal.body_id).name == "drone"
    # Neutral: identity cam_quat in the rotated mount looks along body +x with body +z up.
    set_pose(m, d, [0, 0, 2], [1, 0, 0, 0])
    np.testing.assert_allclose(d.cam_xmat[0].reshape(3, 3), look_rotation([1.0, 0, 0]), atol=1e-12)
    rng = np.random.default_rng(RNG_SEED + 2)
    for _ in range(20):
        q = Rotation.from_euler("ZYX", [rng.uniform(-3, 3), *rng.uniform(-0.4, 0.4, 2)]).as_quat()
        set_pose(m, d, rng.uniform(-5, 5, 3), np.roll(q, 1))
        res = gimbal.apply(d, rng.uniform(-4, 4), rng.uniform(-1.0, 0.3))
        np.testing.assert_allclose(d.cam_xmat[0].reshape(3, 3), res.R_world_cam, atol=1e-9)
        mujoco.mj_forward(m, d)  # a later forward pass (as in mj_step) keeps it
        np.testing.assert_allclose(d.cam_xmat[0].reshape(3, 3), res.R_world_cam, atol=1e-9)
    gimbal.reset()
    np.testing.assert_allclose(m.cam_quat[0], [1, 0, 0, 0])


def test_virtual_gimbal_errors():
    m = mujoco.MjModel.from_xml_string(scene_xml(n_boxes=0))
    with pytest.raises(GimbalError, match="no camera"):
        VirtualGimbal(m, "nope")
    with pytest.raises(GimbalError, match="no body"):
        VirtualGimbal(m, "onboard", body="nope")
    xml = scene_xml(n_boxes=0).replace('mode="fixed"', 'mode="track"')
    with pytest.raises(GimbalError, match="fixed"):
        VirtualGimbal(mujoco.MjModel.from_xml_string(xml), "onboard")


def test_straight_down_keeps_the_horizon_on_the_body_axes():
    # Nose 10 deg down, camera 80 deg down relative to the body: the axis is vertical, where the
    # horizon is undefined; the image right axis is then the body's right (-y) axis.
    R_wb = _body(0.0, math.radians(10.0), math.radians(40.0))
    res = camera_orientation(R_wb, 0.3, -math.pi / 2, LIM)
    assert not res.clamped
    np.testing.assert_allclose(res.axis_world, [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(res.R_world_cam[:, 0], -R_wb[:, 1], atol=1e-12)
    np.testing.assert_allclose(res.R_world_cam.T @ res.R_world_cam, np.eye(3), atol=1e-12)
