"""Framing error, pinhole projection, marker detection, phase correlation and jolt scores."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial.transform import Rotation

from longtake.scoring.jolts import (angular_motion, image_jolt_score, image_motion, jolt_score,
                            phase_correlation, resample_rotations)
from longtake.scoring.framing import (angles_from_axis, axis_from_angles, camera_axis, desired_axes,
                              detect_markers, find_marker, focal_length_px, framing_error,
                              project_point, score_flight)
from longtake.sim.gimbal import look_rotation

W, H = 640, 360
FOVY = math.radians(50.0)


# ---- framing -----------------------------------------------------------------------------------

def test_axis_from_angles_known_values():
    np.testing.assert_allclose(axis_from_angles(0.0, 0.0), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(axis_from_angles(math.pi / 2, 0.0), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(axis_from_angles(-math.pi / 2, 0.0), [0, -1, 0], atol=1e-15)
    np.testing.assert_allclose(axis_from_angles(1.0, -math.pi / 2), [0, 0, -1], atol=1e-15)
    h, e = np.array([0.3, -2.0, 3.0]), np.array([0.1, -0.5, 1.2])
    h2, e2 = angles_from_axis(axis_from_angles(h, e))
    np.testing.assert_allclose(h2, h, atol=1e-12)
    np.testing.assert_allclose(e2, e, atol=1e-12)


def test_framing_error_of_a_known_rotation_is_its_angle():
    rng = np.random.default_rng(3)
    for angle in [1e-7, 1e-3, 0.02, 0.5, 2.0, math.pi - 1e-6]:
        h, e = rng.uniform(-3, 3), rng.uniform(-1, 1)
        R = look_rotation(axis_from_angles(h, e))
        # rotate the camera by `angle` about an axis perpendicular to its view axis
        perp = np.cross(camera_axis(R), rng.standard_normal(3))
        Rr = Rotation.from_rotvec(angle * perp / np.linalg.norm(perp)).as_matrix() @ R
        err = framing_error(camera_axis(Rr), camera_axis(R))
        assert err == pytest.approx(angle, rel=1e-7, abs=1e-12)
    # a roll about the view axis is not a framing error
    Rroll = Rotation.from_rotvec(0.7 * camera_axis(R)).as_matrix() @ R
    assert framing_error(camera_axis(Rroll), camera_axis(R)) < 1e-12


def test_desired_axes_point_at_the_poi_where_given():
    T = 4
    cam = np.array([[0, 0, 2.0]] * T)
    poi = np.array([[10, 0, 2.0], [np.nan] * 3, [0, 5, 7.0], [np.nan] * 3])
    d = desired_axes(np.full(T, math.pi), np.zeros(T), cam, poi)
    np.testing.assert_allclose(d[0], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(d[1], [-1, 0, 0], atol=1e-15)   # reference heading 180 deg
    np.testing.assert_allclose(d[2], [0, 1 / math.sqrt(2), 1 / math.sqrt(2)], atol=1e-15)
    with pytest.raises(ValueError, match="cam_pos"):
        desired_axes(np.zeros(T), np.zeros(T), None, poi)


def test_pinhole_projection_known_points():
    R = look_rotation(np.array([1.0, 0, 0]))   # looking east, level
    c = np.array([1.0, 2.0, 3.0])
    f = focal_length_px(FOVY, H)
    assert f == pytest.approx(180.0 / math.tan(math.radians(25.0)))
    np.testing.assert_allclose(project_point(c + [10, 0, 0], c, R, FOVY, W, H), [W / 2, H / 2])
    # half the vertical field of view above the axis: the top edge; to the right (south): u > W/2
    top = c + [10, 0, 10 * math.tan(FOVY / 2)]
    np.testing.assert_allclose(project_point(top, c, R, FOVY, W, H), [W / 2, 0.0], atol=1e-9)
    right = c + [10, -10 * (W / 2) / f, 0]
    np.testing.assert_allclose(project_point(right, c, R, FOVY, W, H), [W, H / 2], atol=1e-9)
    assert np.all(np.isnan(project_point(c - [10, 0, 0], c, R, FOVY, W, H)))
    pts = np.stack([c + [10, 0, 0], c + [5, 1, -1]])
    assert project_point(pts, c, R, FOVY, W, H).shape == (2, 2)


# ---- the marker in the image --------------------------------------------------------------------

def _disc_image(centres, radius=20.0, shade=True):
    img = np.full((H, W, 3), (60, 120, 60), np.uint8)
    yy, xx = np.mgrid[0:H, 0:W] + 0.5
    for (u, v) in centres:
        r2 = ((xx - u) ** 2 + (yy - v) ** 2) / radius ** 2
        inside = r2 <= 1.0
        # shading from bright top-left to dark bottom-right, as a lit sphere
        k = np.clip(1.0 - 0.45 * ((xx - u) + (yy - v)) / radius, 0.15, 1.0) if shade else 1.0
        img[inside, 0] = (255 * np.broadcast_to(k, inside.shape)[inside]).astype(np.uint8)
        img[inside, 1] = 0
        img[inside, 2] = (235 * np.broadcast_to(k, inside.shape)[inside]).astype(np.uint8)
    return img


def test_marker_centroid_of_a_shaded_disc():
    img = _disc_image([(200.3, 150.7)])
    m = find_marker(img)
    assert m is not None and not m.touches_border
    assert math.hypot(m.u - 200.3, m.v - 150.7) < 0.3   # shaded side still counted
    assert m.n_pixels == pytest.approx(math.pi * 20 ** 2, rel=0.05)


def test_marker_absent_partial_and_several():
    assert find_marker(np.full((H, W, 3), (40, 120, 200), np.uint8)) is None
    edge = find_marker(_disc_image([(5.0, 100.0)]))
    assert edge is not None and edge.touches_border   # partly out of view: flagged
    img = _disc_image([(100.0, 100.0), (500.0, 250.0)])
    assert len(detect_markers(img)) == 2
    near = find_marker(img, near=(480.0, 240.0))
    assert near.u == pytest.approx(500.0, abs=0.5)
    assert find_marker(img, near=(300.0, 30.0), max_distance_px=50.0) is None


# ---- phase correlation -------------------------------------------------------------------------

def _texture(shape, seed=0):
    rng = np.random.default_rng(seed)
    return ndimage.gaussian_filter(rng.standard_normal(shape), 2.0)


def _fourier_shift(img, dx, dy):
    ky = np.fft.fftfreq(img.shape[0])[:, None]
    kx = np.fft.fftfreq(img.shape[1])[None, :]
    return np.real(np.fft.ifft2(np.fft.fft2(img) * np.exp(-2j * np.pi * (kx * dx + ky * dy))))


@pytest.mark.parametrize("dx, dy", [(3.0, -2.0), (0.5, 0.25), (-1.3, 2.7), (7.75, 0.0), (0.1, -0.4)])
def test_phase_correlation_recovers_known_shifts(dx, dy):
    big = _texture((300, 400))
    moved = _fourier_shift(big, dx, dy)
    # a crop: the content moves, the borders do not (as in a real frame)
    a, b = big[60:150, 80:240], moved[60:150, 80:240]
    sx, sy, peak = phase_correlation(a, b)
    assert sx == pytest.approx(dx, abs=0.1)
    assert sy == pytest.approx(dy, abs=0.1)
    assert peak > 0.2
    # integer shift of a whole periodic image: exact
    sx, sy, _ = phase_correlation(big[:90, :160], np.roll(big[:90, :160], (-2, 5), axis=(0, 1)),
                                  window=False)
    assert (sx, sy) == (pytest.approx(5.0, abs=1e-9), pytest.approx(-2.0, abs=1e-9))


def test_image_motion_of_an_rgb_sequence_in_full_pixels():
    big = _texture((400, 700), seed=1)
    frames = []
    for k in range(4):
        g = _fourier_shift(big, 4.0 * k, -2.0 * k)[40:400, 30:670]
        g = (g - g.min()) / (g.max() - g.min()) * 255
        frames.append(np.repeat(g[..., None], 3, axis=2).astype(np.uint8))
    s = image_motion(frames, factor=4)
    np.testing.assert_allclose(s, [[4.0, -2.0]] * 3, atol=0.4)   # 0.1 px at 1/4 scale


# ---- jolts from the angular motion ---------------------------------------------------------------

def _rotations_about(axis, angles):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return Rotation.from_rotvec(np.outer(angles, axis)).as_matrix() @ look_rotation([1.0, 0, 0])


def test_angular_motion_known_answers():
    fps = 30.0
    t = np.arange(60) / fps
    # constant-rate pan: zero acceleration and jerk
    m = angular_motion(_rotations_about([0, 0, 1], 0.5 * t), 1 / fps)
    np.testing.assert_allclose(m.omega, [[0, 0, 0.5]] * 59, atol=1e-9)
    np.testing.assert_allclose(m.jerk, 0.0, atol=1e-6)
    # theta = c t^3 about a fixed axis: third differences are exact, jerk = 6 c
    c = 0.2
    score, m = jolt_score(t, _rotations_about([0, 1, 1], c * t ** 3), fps)
    np.testing.assert_allclose(np.linalg.norm(m.jerk, axis=1), 6 * c, rtol=1e-6)
    assert score == pytest.approx(math.degrees(6 * c), rel=1e-6)


def test_jolt_score_is_measured_at_the_video_rate():
    # the same cubic sampled at 500 Hz gives the same score: resampled to 30 Hz first
    t = np.arange(0, 2.0 + 1e-9, 0.002)
    R = _rotations_about([1, 0, 0], 0.2 * t ** 3)
    score, _ = jolt_score(t, R, 30.0)
    # slerp between 2 ms samples is linear there: O(h^2) error, amplified by differencing: 1e-3
    assert score == pytest.approx(math.degrees(1.2), rel=1e-3)
    t_s, R_s = resample_rotations(t, R, 30.0)
    assert t_s.size == 61 and R_s.shape == (61, 3, 3)


def test_score_flight_known_offsets():
    T = 90
    t = np.arange(T) / 30.0
    h = 0.3 * t
    d = axis_from_angles(h, np.full(T, -0.1))
    err = math.radians(2.0)
    # the camera looks 2 deg above the desired axis, all along
    R = np.stack([look_rotation(axis_from_angles(hk, -0.1 + err)) for hk in h])
    s = score_flight(t, R, d, clamped=np.arange(T) < 9)
    assert s.framing_rms_deg == pytest.approx(2.0, abs=1e-9)
    assert s.framing_max_deg == pytest.approx(2.0, abs=1e-9)
    assert s.framing_rms_px is None
    assert s.clamped_fraction == pytest.approx(0.1)
    assert s.jolt_score < 1e-3                 # constant-rate pan
    # a POI straight along the desired axis appears 2 deg below the centre: f tan(2 deg) px
    cam = np.zeros((T, 3))
    poi = 20.0 * d
    s = score_flight(t, R, desired_axes(h, np.full(T, -0.1), cam, poi), cam_pos=cam,
                     poi_world=poi, fovy=FOVY, width=W, height=H)
    assert s.framing_rms_px == pytest.approx(focal_length_px(FOVY, H) * math.tan(err), rel=1e-6)
    assert np.all(s.poi_offset_px[:, 1] > 0)    # below the centre (v grows downwards)
    assert set(s.summary()) >= {"framing_rms_deg", "framing_max_deg", "framing_rms_px", "jolt_score"}


def test_image_jolt_score_known_answer():
    # image motion 5, 5, 8, 5, 5 px/frame: accelerations 0, 3, -3, 0 px/frame^2
    s = np.array([[5, 0], [5, 0], [8, 0], [5, 0], [5, 0]], float)
    fps, f = 30.0, 400.0
    score, acc = image_jolt_score(s, fps, f)
    np.testing.assert_allclose(acc, np.degrees(np.array([0, 3, 3, 0]) * fps ** 2 / f))
    assert score == pytest.approx(math.degrees(3 * fps ** 2 / f) * math.sqrt(0.5))


# ---- a rendered video with an injected jolt ------------------------------------------------------

def _fly_pan(jolt: bool, tmp_path, W_=320, H_=180, fps=30.0, n=45):
    """Render a smooth 40 deg pan (quintic ease) from a fixed point; optionally jolt frames 20-21.

    Returns the angular jolt score, the image one (from the decoded mp4) and the RMS angular
    acceleration [deg/s^2].
    """
    from longtake.sim.renderer import OnboardRenderer
    import mujoco
    from longtake.sim.gimbal import VirtualGimbal
    from longtake.sim.video import VideoWriter, read_video
    from scene_fixture import scene_xml, set_pose

    m = mujoco.MjModel.from_xml_string(scene_xml())
    d = mujoco.MjData(m)
    gimbal = VirtualGimbal(m, "onboard")
    path = tmp_path / ("jolt.mp4" if jolt else "smooth.mp4")
    Rs = []
    with OnboardRenderer(m, "onboard", W_, H_) as r, VideoWriter(path, fps, W_, H_, crf=18) as video:
        for k in range(n):
            s = min(k / fps / 1.4, 1.0)
            h = math.radians(-20.0 + 40.0 * s ** 3 * (10 - 15 * s + 6 * s * s))
            e = math.radians(-12.0)
            if jolt and k in (20, 21):   # a sudden 1.5 deg / 0.8 deg kick for two frames
                h += math.radians(1.5)
                e += math.radians(0.8)
            set_pose(m, d, [0, 0, 2], [math.cos(h / 2), 0, 0, math.sin(h / 2)])
            Rs.append(gimbal.apply(d, h, e).R_world_cam)
            video.write(r.render(d))
        focal = r.focal_px
    frames, fps_read = read_video(path)
    assert frames.shape == (n, H_, W_, 3) and fps_read == pytest.approx(fps)
    t = np.arange(n) / fps
    ang, motion = jolt_score(t, np.stack(Rs), fps)
    img, _ = image_jolt_score(image_motion(frames, factor=2), fps, focal)
    acc = math.degrees(float(np.sqrt(np.mean(np.sum(motion.alpha ** 2, axis=1)))))
    return ang, img, acc


def test_injected_jolt_raises_angular_and_image_scores(tmp_path):
    ang0, img0, acc0 = _fly_pan(False, tmp_path)
    ang1, img1, acc1 = _fly_pan(True, tmp_path)
    assert ang1 > 10 * ang0       # angular jerk: the jolt dominates
    assert img1 > 3 * img0        # image-motion acceleration, measured on the decoded video
    # the video shows the motion the simulator made: image vs angular acceleration within 25 %
    assert img1 == pytest.approx(acc1, rel=0.25)
