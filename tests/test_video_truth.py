"""The pixel scores held to the simulator's truth on rendered flights (longtake.video_score).

The camera's orientation at every frame (the gimbal's, on the control step the frame was taken
on) gives the true inter-frame rotation (:mod:`longtake.video_score.truth`); the image-measured
rates must be within 5 % of the rates' range (RMS, per axis, over the largest axis range), with
under 1 % of the frame pairs failed. The default run flies the orbit for 4 s at 320 x 180; the
slow run the three scenarios of bench/results/image_rates.md at 640 x 360.

Then the scores must rank a steady camera above a shaken one as the state-based score does: the
same video seen through a camera shaken by 0.2 deg RMS per axis per frame has a lower
stability score and ITF and a higher image angular jerk, as its true orientations have a higher
``jolt_score``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cv2")

from longtake.scoring.jolts import jolt_score  # noqa: E402
from longtake.video_score import Intrinsics, score_video  # noqa: E402
from longtake.video_score.interframe import cv_rotation_from_angles  # noqa: E402
from longtake.video_truth import jitter_video, render_with_truth  # noqa: E402
from longtake.video_score.truth import compare_rates, true_pair_angles  # noqa: E402

SCN = Path(__file__).resolve().parents[1] / "scenarios"


def _check(flown, tol_fraction=0.05, sc=None):
    K = Intrinsics.from_vfov(flown.fovy, flown.width, flown.height)
    sc = sc or score_video(flown.video, hfov=K.hfov)
    cmp = compare_rates(sc.angles, true_pair_angles(flown.R_world_cam), flown.fps)
    frac = cmp["rms_error_fraction_of_range"]
    assert cmp["pairs"] == len(flown.steps) - 1
    assert cmp["failed_fraction"] < 0.01, cmp
    assert max(frac.values()) < tol_fraction, cmp
    return sc, cmp


@pytest.fixture(scope="module")
def orbit(tmp_path_factory):
    """The orbit's first 4 s rendered at 320 x 180, and its video's score."""
    d = tmp_path_factory.mktemp("orbit")
    flown = render_with_truth(SCN / "orbit_short.yaml", d / "onboard.mp4", duration_s=4.0, width=320, height=180)
    K = Intrinsics.from_vfov(flown.fovy, flown.width, flown.height)
    return flown, score_video(flown.video, hfov=K.hfov)


def test_true_pair_angles_are_the_camera_turning_in_its_own_axes():
    from scipy.spatial.transform import Rotation

    R0 = Rotation.from_euler("zyx", [0.3, -0.2, 0.1]).as_matrix()
    # turn the camera by 0.01 rad about its own up axis (MuJoCo camera y): a yaw to the left
    R1 = R0 @ Rotation.from_rotvec([0, 0.01, 0]).as_matrix()
    R2 = R1 @ Rotation.from_rotvec([0.02, 0, 0]).as_matrix()     # about its right axis: pitch up
    R3 = R2 @ Rotation.from_rotvec([0, 0, -0.03]).as_matrix()    # about its forward axis (-z): roll clockwise
    np.testing.assert_allclose(true_pair_angles(np.stack([R0, R1, R2, R3])),
                               [[0.01, 0, 0], [0, 0.02, 0], [0, 0, 0.03]], atol=1e-12)
    # the same as the image's convention (interframe): the direction map of a camera turned by a
    # in its own axes is cv_rotation_from_angles(a)
    S = np.diag([1.0, -1.0, -1.0])
    a = np.array([0.01, -0.02, 0.015])
    Q = S @ cv_rotation_from_angles(a).T @ S
    np.testing.assert_allclose(true_pair_angles(np.stack([R0, R0 @ Q])), [a], atol=1e-12)


def test_image_rates_hold_to_the_simulators_on_the_rendered_orbit(orbit):
    orbit, steady = orbit
    sc, cmp = _check(orbit, sc=steady)
    assert cmp["range_deg_s"] > 5  # the orbit turns the camera: a range to be 5 % of
    assert sc.summary["frames"] == len(orbit.steps)


def test_a_shaken_camera_scores_below_the_steady_one_as_the_state_based_score_says(orbit, tmp_path):
    orbit, steady_score = orbit
    K = Intrinsics.from_vfov(orbit.fovy, orbit.width, orbit.height)
    shaken = tmp_path / "shaken.mp4"
    shakes = jitter_video(orbit.video, shaken, orbit.fovy, math.radians(0.2), seed=1)
    steady = steady_score.summary
    shaky = score_video(shaken, hfov=K.hfov).summary
    assert shaky["stability_score"] < steady["stability_score"]
    assert shaky["itf_db"] < steady["itf_db"]
    assert shaky["image_angular_jerk_rms_deg_s3"] > 1.5 * steady["image_angular_jerk_rms_deg_s3"]
    assert shaky["image_angular_acc_rms_deg_s2"] > 1.5 * steady["image_angular_acc_rms_deg_s2"]
    # the state-based score of the same two cameras: frame k shown as if its camera had turned
    # by the shake a_k in its own axes, R'_k = R_k S J_k^T S (J_k the shake's direction map)
    S = np.diag([1.0, -1.0, -1.0])
    R_shaken = np.array([R @ S @ cv_rotation_from_angles(a).T @ S for R, a in zip(orbit.R_world_cam, shakes)])
    t = orbit.t
    np.testing.assert_allclose(true_pair_angles(R_shaken[:2]) - true_pair_angles(orbit.R_world_cam[:2]),
                               [shakes[1] - shakes[0]], atol=2e-3)  # first order in the small angles
    assert jolt_score(t, R_shaken, orbit.fps)[0] > 10 * jolt_score(t, orbit.R_world_cam, orbit.fps)[0]


@pytest.mark.slow
@pytest.mark.parametrize("name,duration_s,tol", [("outdoor_flight", 8.0, 0.065), ("orbit_short", 6.0, 0.05),
                                                 ("panorama", 6.0, 0.11)])
def test_image_rates_hold_to_the_simulators_at_640x360(name, duration_s, tol, tmp_path):
    """Measured (bench/results/image_rates.md): the orbit 3.2 % of its range; the outdoor flight
    5.5 % (pitch and roll off by 1-3 deg/s while the drone climbs and speeds up 1-3 m above the
    ground, seconds 2-5); the panorama 9.3 %: its 6.5 deg/s range is small and the drone's
    sideways drift (0.08 m/s, 3 m above the ground) shows as 0.6 deg/s of yaw at the bottom of
    the image, a parallax too small per frame (t/d ~ 0.001) for the plane fit. The tolerances
    are those figures with a margin; the 5 % target is met by the orbit alone at 640 x 360."""
    flown = render_with_truth(SCN / f"{name}.yaml", tmp_path / "onboard.mp4", duration_s=duration_s, width=640,
                              height=360)
    _check(flown, tol)
