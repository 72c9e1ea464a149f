"""Camera models (sim/camera/, docs/camera.md): the Bebop 2's EIS against the ideal virtual
gimbal, its latency and modes, the fisheye's image circle, the mechanical gimbal's response,
limits and disturbance rejection."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from longtake.sim.camera import CameraModelError, make_camera_model
from longtake.sim.camera.eis import EISCamera, crop_corners, image_circle_mask
from longtake.sim.camera.ideal import IdealCamera
from longtake.sim.camera.params import EISParams, GimbalAxisParams, MechanicalGimbalParams
from longtake.sim.camera.gimbal import MechanicalGimbal, euler_zxy
from longtake.sim.gimbal import GimbalLimits, camera_orientation

DT = 0.005


def _body(roll, pitch, yaw):
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()


def _elev(R):
    return math.asin(-R[2, 2])


def _roll(R):
    return math.atan2(R[2, 0], R[2, 1])


def test_eis_without_latency_or_noise_equals_the_ideal_camera_on_the_stabilised_axes():
    """roll_pitch, latency 0, R_est = R_true: the elevation and the (level) horizon are the ideal
    camera's to rounding for any attitude and command inside the cone; the heading is the body's
    yaw (yaw is not stabilised), not the command."""
    rng = np.random.default_rng(7)
    eis = EISCamera(EISParams(latency_s=0.0), DT)
    ideal = IdealCamera()
    for _ in range(300):
        roll, pitch = rng.uniform(-0.5, 0.5, 2)
        yaw = rng.uniform(-math.pi, math.pi)
        R = _body(roll, pitch, yaw)
        h, e = yaw + rng.uniform(-0.3, 0.3), rng.uniform(-1.2, 0.2)
        a, b = eis.step(R, R, h, e), ideal.step(R, R, h, e)
        if b.clamped or a.clamped:
            continue
        assert _elev(a.R_world_cam) == pytest.approx(_elev(b.R_world_cam), abs=1e-12)
        assert _roll(a.R_world_cam) == pytest.approx(0.0, abs=1e-12) and _roll(b.R_world_cam) == pytest.approx(0.0, abs=1e-12)
        ax = -a.R_world_cam[:, 2]
        assert math.atan2(ax[1], ax[0]) == pytest.approx(yaw, abs=1e-9)   # the body's heading
    assert ideal.step(R, R, h, e).R_world_cam.shape == (3, 3)


def test_eis_latency_leaves_rate_times_latency_as_the_horizon_residual():
    """The body rolls at a constant 60 deg/s; with a latency of 2 T_S the rendered horizon is
    turned by exactly rate x latency (R_true R_est(t - tau)^T = Rx(w tau)); at 1.5 T_S the
    interpolated estimate gives it to 1e-6 rad."""
    w = math.radians(60.0)
    for latency in (2 * DT, 1.5 * DT):
        eis = EISCamera(EISParams(latency_s=latency), DT)
        for k in range(10):
            R = _body(w * k * DT, 0.0, 0.3)
            pose = eis.step(R, R, 0.3, 0.0)
        # the camera looks along the body's x axis, the roll axis: the image turns by w tau (a
        # positive roll of the body lowers the camera's right edge)
        assert _roll(pose.R_world_cam) == pytest.approx(-w * latency, abs=1e-6)
        assert _elev(pose.R_world_cam) == pytest.approx(0.0, abs=1e-6)


def test_eis_modes_stabilise_only_their_axes():
    R = _body(0.2, -0.15, 1.0)
    e = -0.3
    def pose(mode):
        return EISCamera(EISParams(latency_s=0.0, mode=mode), DT).step(R, R, 1.0, e)
    full, pitch, roll, none = (pose(m) for m in ("roll_pitch", "pitch", "roll", "none"))
    assert _roll(full.R_world_cam) == pytest.approx(0.0, abs=1e-12)
    assert _elev(full.R_world_cam) == pytest.approx(e, abs=1e-12)
    assert _roll(roll.R_world_cam) == pytest.approx(0.0, abs=1e-12)          # horizon level, tilt not
    assert abs(_elev(roll.R_world_cam) - e) > 0.1
    assert abs(_roll(pitch.R_world_cam)) > 0.15                               # image rolls with the body
    # none: the crop is fixed to the body, whatever its attitude
    cam = EISCamera(EISParams(latency_s=0.0, mode="none"), DT)
    cam.step(np.eye(3), np.eye(3), 0.0, e)
    C0 = cam.last_crop_body.copy()
    cam.step(R, R, 1.0, e)
    np.testing.assert_allclose(cam.last_crop_body, C0, atol=1e-12)
    np.testing.assert_allclose(none.R_world_cam, R @ C0, atol=1e-12)


def test_eis_uses_the_estimate_not_the_truth():
    """An estimate 1 deg off in roll (the body believed rolled right): the crop is turned back
    against it, and the rendered horizon shows the 1 deg error (right edge up)."""
    R = _body(0.0, 0.0, 0.0)
    R_est = _body(math.radians(1.0), 0.0, 0.0)
    pose = EISCamera(EISParams(latency_s=0.0), DT).step(R, R_est, 0.0, 0.0)
    assert _roll(pose.R_world_cam) == pytest.approx(math.radians(1.0), abs=1e-9)


def test_the_crop_leaves_the_fisheye_circle_when_looking_far_from_the_lens_axis():
    """Lens 20 deg down, 180 deg: a crop (50 deg tall, 16:9) is out of image exactly when one of its
    corner rays is more than 90 deg from the lens axis (checked in the world against the body's
    lens axis, for random attitudes and tilts: both cases occur); the mask blacks exactly the pixels
    past 90 deg."""
    cam = EISCamera(EISParams(latency_s=0.0), DT)
    rng = np.random.default_rng(3)
    lens_body = np.array([math.cos(math.radians(-20.0)), 0.0, math.sin(math.radians(-20.0))])
    seen = set()
    for _ in range(400):
        R = _body(*rng.uniform(-0.7, 0.7, 2), rng.uniform(-3, 3))
        pose = cam.step(R, R, 0.0, rng.uniform(-1.45, 0.3))
        corners_world = crop_corners(math.radians(50.0), 16 / 9) @ pose.R_world_cam.T
        worst = math.degrees(math.acos((corners_world @ (R @ lens_body)).min()))
        if abs(worst - 90.0) > 1e-6:
            assert pose.out_of_image == (worst > 90.0)
            seen.add(pose.out_of_image)
    assert seen == {True, False}
    corners = crop_corners(math.radians(50.0), 16 / 9)
    half_diag = math.degrees(math.acos(corners[0] @ np.array([0.0, 0.0, -1.0])))
    assert half_diag == pytest.approx(43.6, abs=0.1)
    # the mask: rays at 89 and 91 deg from an axis along -z
    rays = np.array([[[math.sin(math.radians(a)), 0.0, -math.cos(math.radians(a))] for a in (89.0, 91.0)]])
    np.testing.assert_array_equal(image_circle_mask(rays, np.array([0.0, 0.0, -1.0]), math.pi), [[False, True]])
    with pytest.raises(CameraModelError, match="camera.mode"):
        EISParams(mode="yaw")
    with pytest.raises(CameraModelError, match="latency_s"):
        EISParams(latency_s=-0.001)


def _run_gimbal(g, n, body, heading, elev):
    out = []
    for k in range(n):
        R = body(k * DT)
        out.append(g.step(R, R, heading(k * DT), elev(k * DT)))
    return out


def test_gimbal_step_response_is_rate_limited_and_settles():
    """A level body, the elevation command stepping 0 -> -30 deg at t = 0.5 s: the camera turns at
    no more than the reference's 120 deg/s (plus the loop's overshoot), settles within 0.1 deg by
    1.5 s, and holds the horizon level."""
    g = MechanicalGimbal(MechanicalGimbalParams(imu_angle_noise=0.0, imu_rate_noise=0.0), DT)
    target = math.radians(-30.0)
    poses = _run_gimbal(g, 400, lambda t: np.eye(3), lambda t: 0.0, lambda t: 0.0 if t < 0.5 else target)
    el = np.array([_elev(p.R_world_cam) for p in poses])
    rate = np.abs(np.diff(el)) / DT
    assert rate.max() <= math.radians(130.0)
    assert abs(el[-1] - target) < math.radians(0.1) and np.all(np.abs(el[300:] - target) < math.radians(0.1))
    assert abs(el[110] - target) > math.radians(10.0)   # 50 ms after the step: still on its way
    assert max(abs(_roll(p.R_world_cam)) for p in poses) < 1e-9


def test_gimbal_rejects_the_body_roll_and_stops_at_its_joint_limit():
    """The body rolls at 30 deg/s to 20 deg: the camera's roll stays within 0.5 deg; held at 60 deg
    (past the roll joint's 45 deg) the camera rolls with the body by 15 deg and says clamped."""
    g = MechanicalGimbal(MechanicalGimbalParams(imu_angle_noise=0.0, imu_rate_noise=0.0), DT)
    w = math.radians(30.0)
    body = lambda t: _body(min(w * t, math.radians(20.0)), 0.0, 0.0)
    poses = _run_gimbal(g, 400, body, lambda t: 0.0, lambda t: 0.0)
    roll = np.array([_roll(p.R_world_cam) for p in poses])
    assert np.abs(roll).max() < math.radians(0.5) and np.abs(roll).max() > 1e-5   # finite stiffness
    assert not any(p.clamped for p in poses)
    poses = _run_gimbal(g, 200, lambda t: _body(math.radians(60.0), 0.0, 0.0), lambda t: 0.0, lambda t: 0.0)
    assert poses[-1].clamped
    yaw, r, p = euler_zxy(poses[-1].R_world_cam @ np.linalg.inv(np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0],
                                                                             [0.0, 1.0, 0.0]])))
    assert math.degrees(r) == pytest.approx(15.0, abs=1e-6)


def test_gimbal_tracks_heading_and_its_imu_noise_is_seeded():
    body = lambda t: _body(0.0, 0.0, 0.2 * t)
    poses_a = _run_gimbal(MechanicalGimbal(MechanicalGimbalParams(), DT), 300, body, lambda t: 0.2 * t, lambda t: -0.2)
    poses_b = _run_gimbal(MechanicalGimbal(MechanicalGimbalParams(), DT), 300, body, lambda t: 0.2 * t, lambda t: -0.2)
    np.testing.assert_array_equal(poses_a[-1].R_world_cam, poses_b[-1].R_world_cam)
    ax = -poses_a[-1].R_world_cam[:, 2]
    assert math.atan2(ax[1], ax[0]) == pytest.approx(0.2 * 299 * DT, abs=math.radians(0.3))
    assert math.asin(ax[2]) == pytest.approx(-0.2, abs=math.radians(0.3))
    with pytest.raises(CameraModelError, match="inertia"):
        GimbalAxisParams(1.0, 0.0, 0.0, inertia=0.0)
    with pytest.raises(CameraModelError, match="camera.model"):
        make_camera_model("steadicam")


SCN = """
waypoints:
  - {name: a, position: [0, 0, 2], heading_deg: 0, elevation_deg: 0}
  - {name: b, position: [10, 0, 2], speed: 2}
"""


def test_the_scenario_reads_the_camera_model_and_refuses_bad_values():
    from longtake.errors import ScenarioError
    from longtake.scenario.parser import parse_scenario

    s = parse_scenario(SCN)
    assert s.camera_model.model == "eis" and s.camera_model.eis == EISParams()
    s = parse_scenario(SCN + "camera: {model: gimbal, latency_s: 0.01, mode: pitch, gimbal: {rate_max_deg_s: 60, "
                             "torque_max_n_m: 0.2, imu_delay_samples: 2}}\nrender: {rolling_shutter_s: 0.03, "
                             "exposure_s: 0.01}\n")
    assert s.camera_model.model == "gimbal" and s.camera_model.eis.latency_s == 0.01
    assert s.camera_model.eis.mode == "pitch"
    g = s.camera_model.gimbal
    assert g.rate_max == pytest.approx(math.radians(60)) and g.roll.torque_max == 0.2 and g.imu_delay_samples == 2
    assert g.roll.kp == 0.8                                     # the rest of the axis kept
    assert s.render.rolling_shutter_s == 0.03 and s.render.exposure_s == 0.01
    for bad, where in (("camera: {model: steadicam}", "camera.model"), ("camera: {mode: yaw}", "camera.mode"),
                       ("camera: {latency_s: 2}", "camera.latency_s"), ("camera: {zoom: 2}", "camera"),
                       ("camera: {gimbal: {imu_rate_hz: 0}}", "camera.gimbal.imu_rate_hz"),
                       ("render: {exposure_s: 0.05}", "render.exposure_s")):
        with pytest.raises(ScenarioError) as err:
            parse_scenario(SCN + bad + "\n", file="s.yaml")
        assert where in str(err.value) and "s.yaml" in str(err.value), str(err.value)
