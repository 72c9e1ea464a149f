"""``longtake score VIDEO --out DIR``: score any video from its pixels (:mod:`longtake.video_score`).

Writes DIR/motion.csv (the camera's inter-frame rates), DIR/score.json (stability score, ITF,
the image's angular acceleration and jerk, frames, failed pairs, the settings), DIR/rates.png
and DIR/report.html, as one output set (all or nothing). A file that is not a video, has fewer
than 2 frames or more than the frame budget is refused in one line (exit code 2).
"""
from __future__ import annotations

import argparse
import math

from longtake.commands.args import output_path, positive_float

__all__ = ["register", "run", "score_to"]


def score_to(video, out_dir, *, hfov_deg: float | None = None, intrinsics=None, mask=None, fps: float | None = None,
             max_frames: int | None = None, progress: bool = False) -> dict:
    """Score ``video`` and write the outputs into ``out_dir``; return score.json's content.

    ``video`` may be a ``longtake run`` folder: its onboard.mp4 is scored with the camera the run
    rendered with (unless intrinsics are given), and held to the simulator's rates of its
    motion.csv and its state-based scores (score.json's ``simulator``: how far apart they are).

    Raises:
        LongtakeError: the video, the intrinsics or the mask cannot be used; the folder cannot be written.
    """
    from pathlib import Path

    from longtake.outputs import check_writable, output_set
    from longtake.video_score import score_video
    from longtake.video_score.outputs import write_score_outputs

    check_writable(out_dir, folder=True, option="--out")
    run_dir = Path(video) if Path(video).is_dir() else None
    run = _run_folder(run_dir) if run_dir is not None else None
    if run is not None:
        video = run_dir / "onboard.mp4"
        if hfov_deg is None and intrinsics is None and run["vfov_deg"] is not None:
            from longtake.video_score.intrinsics import Intrinsics
            from longtake.video_score.video_file import open_video

            with open_video(video) as v:
                hfov_deg = math.degrees(Intrinsics.from_vfov(math.radians(run["vfov_deg"]), v.info.width,
                                                             v.info.height).hfov)
    sc = score_video(video, hfov=None if hfov_deg is None else math.radians(hfov_deg), intrinsics_file=intrinsics,
                     mask_file=mask, fps=fps, max_frames=max_frames, progress=progress)
    comparison = truth = None
    if run is not None:
        comparison, truth = _compare_with_run(sc, run)
    with output_set(out_dir) as tmp:
        return write_score_outputs(tmp, sc, comparison=comparison, truth=truth)


def _run_folder(d):
    """What a run folder holds for the comparison: its flight metrics, the camera's vertical field
    of view, motion.csv's true rates (None where the run wrote none)."""
    import json

    import numpy as np

    from longtake.errors import LongtakeError

    if not (d / "onboard.mp4").is_file() or not (d / "metrics.json").is_file():
        raise LongtakeError("a folder to score must be a `longtake run` folder with onboard.mp4 and metrics.json",
                            file=str(d))
    try:
        flight = json.loads((d / "metrics.json").read_text()).get("flight") or {}
    except (OSError, ValueError, AttributeError) as e:
        raise LongtakeError(f"metrics.json cannot be read ({type(e).__name__})", file=str(d)) from None
    true = None
    if (d / "motion.csv").is_file():
        from longtake.reports.run_page import read_csv_columns

        cols = read_csv_columns(d / "motion.csv", ("t", "true_yaw_rate_deg_s", "true_pitch_rate_deg_s",
                                                   "true_roll_rate_deg_s"))
        true = (cols["t"], np.column_stack([cols["true_yaw_rate_deg_s"], cols["true_pitch_rate_deg_s"],
                                            cols["true_roll_rate_deg_s"]]))
    img = flight.get("image") or {}
    return {"flight": flight, "vfov_deg": img.get("vfov_deg"), "true_rates": true}


def _compare_with_run(sc, run):
    """score.json's ``simulator``: the image's rates against the run's, its scores beside the state-based."""
    import numpy as np

    from longtake.video_score.truth import compare_rates

    f = run["flight"]
    s = sc.summary
    out = {
        "jolt_score": f.get("jolt_score"),
        "image_angular_jerk_rms_deg_s3": s["image_angular_jerk_rms_deg_s3"],
        "angular_acc_rms_deg_s2": f.get("angular_acc_rms_deg_s2"),
        "image_angular_acc_rms_deg_s2": s["image_angular_acc_rms_deg_s2"],
    }
    for a, b in (("jolt_score", "image_angular_jerk_rms_deg_s3"), ("angular_acc_rms_deg_s2", "image_angular_acc_rms_deg_s2")):
        out[f"{b}_over_{a}"] = (out[b] / out[a]) if out[a] and out[b] is not None else None
    truth = None
    if run["true_rates"] is not None:
        t, rates = run["true_rates"]
        fps = s["fps_median"]
        c = compare_rates(sc.angles, np.radians(rates) / fps, fps)
        out.update({"rate_rms_error_deg_s": c["rms_error_deg_s"], "rate_range_deg_s": c["range_deg_s"],
                    "rate_error_fraction_of_range": max(c["rms_error_fraction_of_range"].values()),
                    "pairs_compared": c["pairs"]})
        truth = (sc.t_mid[:len(t)], rates[:len(sc.t_mid)])
    return out, truth


def _hfov_deg(text: str) -> float:
    v = positive_float(text)
    if not v < 180:
        raise argparse.ArgumentTypeError(f"expected a field of view in (0, 180) deg, got {text!r}")
    return v


def _frames(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        v = 0
    if v < 2:
        raise argparse.ArgumentTypeError(f"expected a whole number of frames >= 2, got {text!r}")
    return v


def run(args: argparse.Namespace) -> int:
    doc = score_to(args.video, args.out, hfov_deg=args.hfov_deg, intrinsics=args.intrinsics, mask=args.mask,
                   fps=args.fps, max_frames=args.max_frames, progress=not args.no_progress)
    from longtake.reports.html import fmt_value

    print(f"{args.video}: {doc['frames']} frames, {doc['frames_failed']} failed pairs; stability "
          f"{fmt_value(doc['stability_score'])}, ITF {fmt_value(doc['itf_db'])} dB, image angular jerk RMS "
          f"{fmt_value(doc['image_angular_jerk_rms_deg_s3'])} deg/s^3, acceleration RMS "
          f"{fmt_value(doc['image_angular_acc_rms_deg_s2'])} deg/s^2")
    sim = doc.get("simulator")
    if sim and sim.get("rate_rms_error_deg_s"):
        e = sim["rate_rms_error_deg_s"]
        print(f"against the run's simulator: rates off by {e['yaw']:.2f}/{e['pitch']:.2f}/{e['roll']:.2f} deg/s RMS "
              f"(yaw/pitch/roll; {100 * sim['rate_error_fraction_of_range']:.1f} % of the range); image jerk "
              f"{fmt_value(sim['image_angular_jerk_rms_deg_s3'])} against jolt_score {fmt_value(sim['jolt_score'])} deg/s^3")
    print(f"wrote {args.out}/report.html (motion.csv, score.json, rates.png)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Register ``longtake score`` on the CLI's subparsers."""
    from longtake.video_score.video_file import DEFAULT_MAX_FRAMES
    from longtake.video_score.video_scorer import DEFAULT_HFOV_DEG

    p = sub.add_parser(
        "score", help="score any video from its pixels (camera rates, stability, ITF, image jerk)",
        description="Measure the camera's inter-frame rotation from the pixels of any video (tracked corners, a "
        "RANSAC fit per frame pair; pinhole intrinsics from --hfov-deg or --intrinsics) and score the shot: "
        "stability score (Liu et al. 2013 on fixed 2.1 s windows), ITF (mean PSNR of consecutive frames), "
        "the image's angular acceleration and jerk RMS (as flight.jolt_score defines them).")
    p.add_argument("video", metavar="VIDEO", help="the video file (any FFmpeg reads; variable frame rate kept), or a "
                   "`longtake run` folder (its onboard.mp4, compared with the run's simulator)")
    p.add_argument("--out", required=True, type=output_path, metavar="DIR", help="output folder")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--hfov-deg", type=_hfov_deg, metavar="D",
                   help=f"horizontal field of view of a centred pinhole with square pixels [deg] "
                        f"(default: {DEFAULT_HFOV_DEG:g}, assumed)")
    g.add_argument("--intrinsics", metavar="FILE", help="JSON/YAML with fx, fy, cx, cy [px] (optionally width, height)")
    p.add_argument("--mask", metavar="FILE", help="image of the video's size: corners are taken where it is not black")
    p.add_argument("--fps", type=positive_float, metavar="F", help="time frames at F per second, not by their timestamps")
    p.add_argument("--max-frames", type=_frames, default=None, metavar="N",
                   help=f"the frame budget: a longer video is refused (default {DEFAULT_MAX_FRAMES})")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
