"""Score any video from its pixels: the camera's inter-frame motion and the shot's stability.

One concept per module:

- :mod:`.intrinsics`: the pinhole camera the rates are measured with (``--hfov-deg`` or a file);
- :mod:`.video_file`: a video's frames with their timestamps (variable frame rate);
- :mod:`.interframe`: tracked corners, a RANSAC homography per frame pair and the inter-frame
  rotation ``R = K^-1 H K`` (pure rotation), as yaw, pitch and roll rates;
- :mod:`.metrics`: the stability score (Liu et al. 2013 on fixed windows), ITF, the image's
  angular acceleration and jerk;
- :mod:`.video_scorer`: a whole video scored, frame by frame, into ``motion.csv`` rows and
  ``score.json``.

Conventions (every module): rates about the camera's own axes, yaw positive to the left, pitch
positive up, roll positive when the camera turns clockwise about its viewing axis as seen by a
viewer looking through it (the picture then turns anticlockwise on the screen). In MuJoCo's
camera frame (x image right, y image up, z backwards) that is ``(yaw, pitch, roll) =
(omega_y, omega_x, -omega_z)`` of the body angular velocity.
"""
from longtake.video_score.intrinsics import Intrinsics, intrinsics_from_file
from longtake.video_score.interframe import InterFrameTracker, PairMotion
from longtake.video_score.metrics import (StabilityWindows, image_angular_motion, itf_db, psnr_db,
                                          stability_score)
from longtake.video_score.video_file import VideoError, VideoInfo, open_video
from longtake.video_score.video_scorer import ScoreSettings, VideoScore, score_frames, score_video

__all__ = ["Intrinsics", "intrinsics_from_file", "InterFrameTracker", "PairMotion", "StabilityWindows",
           "image_angular_motion", "itf_db", "psnr_db", "stability_score", "VideoError", "VideoInfo",
           "open_video", "ScoreSettings", "VideoScore", "score_frames", "score_video"]
