"""What ``longtake score`` writes: motion.csv, score.json, rates.png and report.html.

The page is one self-contained file like the other commands' (:mod:`longtake.reports.html`): the
scores, the settings they were measured with, the plot of the image's angular rates, the video
(linked by its path relative to the folder) and, for a run folder, the image-measured rates
beside the simulator's.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from longtake.video_score.video_scorer import MOTION_HEADER, VideoScore

__all__ = ["MOTION_NAME", "SCORE_NAME", "RATES_PLOT_NAME", "REPORT_NAME", "write_score_outputs", "plot_rates",
           "score_page"]

MOTION_NAME = "motion.csv"
SCORE_NAME = "score.json"
RATES_PLOT_NAME = "rates.png"
REPORT_NAME = "report.html"

_AXES = ("yaw", "pitch", "roll")
_COLOURS = ("#2f62c8", "#17803d", "#c62828")


def plot_rates(path, score: VideoScore, truth: tuple[np.ndarray, np.ndarray] | None = None) -> Path:
    """rates.png: the image's yaw, pitch and roll rates [deg/s] against time, failed pairs marked;
    with ``truth`` ``(t (M,), rates_deg_s (M, 3))``, the simulator's rates dashed beside them."""
    from longtake.reports.plan_figure import pyplot, save_figure

    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(9, 6.2), sharex=True)
    t = score.t_mid
    r = np.degrees(score.rates)
    failed = ~score.ok
    for i, ax in enumerate(axes):
        ax.plot(t, r[:, i], color=_COLOURS[i], lw=1.2, label=f"{_AXES[i]} rate, from the image")
        if truth is not None:
            ax.plot(truth[0], truth[1][:, i], color="#111111", lw=1.0, ls="--", label=f"{_AXES[i]} rate, simulator")
        if failed.any():
            ax.plot(t[failed], np.zeros(int(failed.sum())), "x", color="#a15c00", ms=5, label="failed pair")
        ax.set_ylabel(f"{_AXES[i]} [deg/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[0].set_title("camera angular rates from the image (yaw left, pitch up, roll clockwise positive)", fontsize=10)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return save_figure(fig, path, dpi=100)


def _rows(d: dict, prefix: str = "") -> list[tuple[str, object]]:
    out = []
    for k, v in d.items():
        if isinstance(v, dict):
            out += _rows(v, f"{prefix}{k}.")
        elif isinstance(v, (list, tuple)):
            out.append((prefix + k, ", ".join(str(x) for x in v)))
        else:
            out.append((prefix + k, v))
    return out


def score_page(out_dir: Path, summary: dict, video_path: str | None, comparison: dict | None = None) -> str:
    """The HTML text of report.html."""
    from longtake.reports.html import esc, fmt_value, page, table

    name = Path(video_path).name if video_path else "video"
    head = [f"<header><h1>{esc(name)} <span class=\"badge none\">scored from the pixels</span></h1>",
            f'<div class="meta">{fmt_value(summary.get("frames"))} frames over {fmt_value(summary.get("duration_s"))} s '
            f'(median {fmt_value(summary.get("fps_median"), 3)} fps), {fmt_value(summary.get("frames_failed"))} pairs failed'
            "</div></header>"]
    keys = ["stability_score", "itf_db", "image_angular_jerk_rms_deg_s3", "image_angular_acc_rms_deg_s2",
            "frames", "frames_failed", "pairs_decomposed", "inliers_median", "stability_windows"]
    scores = table(["score", "value"], [(k, summary.get(k)) for k in keys if k in summary], table_id="scores")
    rr = summary.get("image_rate_rms_deg_s") or {}
    rates = table(["axis", "RMS rate [deg/s]"], [(k, v) for k, v in rr.items()])
    parts = head
    video = ""
    if video_path:
        # relative to the folder (its temporary name during the write sits beside it, at the same depth)
        rel = os.path.relpath(Path(video_path).resolve(), Path(out_dir).resolve())
        video = f'<video id="video" src="{esc(rel)}" controls muted preload="metadata" playsinline></video>'
    parts.append(f'<h2>the shot</h2><div class="shot"><div>{video}</div><div>{scores}{rates}</div></div>')
    if comparison:
        rows = [(k, v) for k, v in _rows(comparison)]
        parts.append("<h2>the image against the simulator <span class=\"meta\">(the run's camera orientation at "
                     "every frame)</span></h2>" + table(["quantity", "value"], rows, table_id="comparison"))
    parts.append(f'<h2>plots</h2><div class="plots"><img src="{RATES_PLOT_NAME}" alt="{RATES_PLOT_NAME}"></div>')
    parts.append("<h2>settings</h2>" + table(["setting", "value"], _rows(summary.get("settings", {})), left=(0, 1),
                                             table_id="settings"))
    links = " · ".join(f'<a href="{f}">{f}</a>' for f in (MOTION_NAME, SCORE_NAME, RATES_PLOT_NAME))
    parts.append(f'<h2>files</h2><p class="meta">{links}</p>')
    return page(f"{name} · longtake score", "\n".join(parts))


def write_score_outputs(out_dir, score: VideoScore, *, comparison: dict | None = None,
                        truth: tuple[np.ndarray, np.ndarray] | None = None, plots: bool = True) -> dict:
    """Write the four files into ``out_dir`` (an output set's folder); return score.json's content."""
    from longtake.outputs import atomic_write_text, write_csv, write_metrics_json

    out_dir = Path(out_dir)
    write_csv(out_dir / MOTION_NAME, MOTION_HEADER, score.motion_columns())
    doc = dict(score.summary)
    if comparison is not None:
        doc["simulator"] = comparison
    write_metrics_json(out_dir / SCORE_NAME, doc)
    if plots:
        plot_rates(out_dir / RATES_PLOT_NAME, score, truth)
    atomic_write_text(out_dir / REPORT_NAME, score_page(out_dir, doc, doc.get("video"), comparison))
    return doc
