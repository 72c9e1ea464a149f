"""Everywhere a shot is scored: ``longtake run`` with video scores its video from the pixels
(metrics.json ``flight.image``, motion.csv with the simulator's rates beside, the report's chart)
and ``longtake score`` on the run folder says how far the two are apart."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cv2")

SCN = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from longtake.run import RunOptions, run_scenario
    from longtake.scenario import load_scenario

    out = tmp_path_factory.mktemp("run") / "orbit"
    run_scenario(load_scenario(SCN / "orbit_short.yaml"), out,
                 RunOptions(video=True, width=320, height=180, progress=False, plots=False, max_duration_s=4.0))
    return out


def test_run_with_video_scores_the_pixels_against_the_simulator(run_dir):
    f = json.loads((run_dir / "metrics.json").read_text())["flight"]
    img = f["image"]
    assert img["frames"] == f["compute"]["frames"] and img["frames_failed"] == 0
    assert 0 < img["stability_score"] <= 1 and img["itf_db"] > 10
    assert img["angular_jerk_rms_deg_s3"] > f["jolt_score"]  # the pixels' noise floor is above the true jerk
    assert img["rate_error_fraction_of_range"] < 0.05
    assert img["vfov_deg"] == pytest.approx(50.0)
    rows = list(csv.DictReader((run_dir / "motion.csv").open()))
    assert len(rows) == img["frames"] - 1
    yaw = np.array([float(r["yaw_rate_deg_s"]) for r in rows])
    true_yaw = np.array([float(r["true_yaw_rate_deg_s"]) for r in rows])
    assert np.sqrt(np.mean((yaw - true_yaw) ** 2)) == pytest.approx(img["rate_rms_error_deg_s"]["yaw"], rel=1e-4)
    html = (run_dir / "report.html").read_text()
    assert "image-rates" in html and "motion.csv" in html


def test_score_on_a_run_folder_says_how_far_the_image_is_from_the_simulator(run_dir, tmp_path, capsys):
    from longtake.commands.main import main

    out = tmp_path / "scored"
    assert main(["score", str(run_dir), "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    doc = json.loads((out / "score.json").read_text())
    sim = doc["simulator"]
    run_img = json.loads((run_dir / "metrics.json").read_text())["flight"]["image"]
    # the camera the run rendered with, so the same rates as the run's own scoring
    assert doc["settings"]["intrinsics"]["assumed"] is False
    assert sim["rate_error_fraction_of_range"] == pytest.approx(run_img["rate_error_fraction_of_range"], rel=1e-6)
    assert sim["jolt_score"] > 0 and sim["image_angular_jerk_rms_deg_s3_over_jolt_score"] > 1
    assert "against the run's simulator" in printed and "% of the range" in printed
    assert "comparison" in (out / "report.html").read_text()


def test_score_refuses_a_folder_that_is_not_a_run(tmp_path, capsys):
    from longtake.commands.main import main

    (tmp_path / "empty").mkdir()
    assert main(["score", str(tmp_path / "empty"), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "onboard.mp4 and metrics.json" in err[0] and str(tmp_path / "empty") in err[0]
