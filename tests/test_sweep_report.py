"""report.html of a sweep folder, on a folder built by hand in the file formats of issue 13."""
from __future__ import annotations

import csv
import re
import subprocess
import sys
from pathlib import Path

import pytest

from longtake.errors import LongtakeError
from longtake.reports.sweep_page import build_sweep_report, failed_rows, is_sweep_dir, read_results, write_sweep_report

RESULTS_HEADER = ["run_id", "scenario", "camera_control.controller", "wind.mean", "repeat", "status", "error",
                  "wall_s", "plan.duration_s", "flight.framing_rms_deg", "flight.jolt_score"]
RESULTS = [
    ["a1b2c3", "orbit_short", "foh_mpc", "[0, 0, 0]", "0", "ok", "", "3.2", "13.33", "0.25", "2.6"],
    ["d4e5f6", "orbit_short", "pd", "[3, 1, 0]", "0", "ok", "", "3.4", "13.33", "1.91", "8.75"],
    ["0badf1", "orbit_short", "zoh_mpc", "[3, 1, 0]", "1", "failed", "flight failed: diverged <at> t = 2 s & more",
     "0.8", "13.33", "", ""],
]


def make_sweep_dir(root: Path, run_dirs: dict[str, Path] | None = None) -> Path:
    """A sweep folder: results.csv, summary.csv, summary.md, plots/*.png, runs/<id>/ (one with a report)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = root / "sweep"
    (d / "plots").mkdir(parents=True)
    with open(d / "results.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(RESULTS_HEADER)
        w.writerows(RESULTS)
    with open(d / "summary.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["scenario", "camera_control.controller", "runs", "failures", "flight.framing_rms_deg.median",
                    "flight.framing_rms_deg.p90", "flight.framing_rms_deg.max"])
        w.writerow(["orbit_short", "foh_mpc", "1", "0", "0.25", "0.25", "0.25"])
        w.writerow(["orbit_short", "pd", "1", "0", "1.91", "1.91", "1.91"])
        w.writerow(["orbit_short", "zoh_mpc", "1", "1", "", "", ""])
    (d / "summary.md").write_text("# wind_study\n\n1 repeats (seed base_seed + k, base_seed 0); \n\n"
                                  "| scenario | controller |\n|---|---|\n")
    for name in ("framing_rms_deg_vs_wind", "jolt_score_vs_wind"):
        fig, ax = plt.subplots(figsize=(3, 2))
        ax.plot([0, 1, 2], [0.2, 0.5, 1.1])
        fig.savefig(d / "plots" / f"{name}.png", dpi=60)
        plt.close(fig)
    for row in RESULTS:
        (d / "runs" / row[0]).mkdir(parents=True)
    (d / "runs" / "a1b2c3" / "report.html").write_text("<!DOCTYPE html><title>run</title>")
    for run_id, src in (run_dirs or {}).items():
        import shutil

        shutil.rmtree(d / "runs" / run_id)
        shutil.copytree(src, d / "runs" / run_id)
    return d


def test_sweep_report_content(tmp_path):
    """The page holds the summary rows, every plot, the failed run with its (escaped) error, and
    a link per run: to its report where it has one, else to its folder."""
    d = make_sweep_dir(tmp_path)
    assert is_sweep_dir(d) and not is_sweep_dir(tmp_path)
    header, rows = read_results(d)
    assert [r["run_id"] for r in failed_rows(rows)] == ["0badf1"]
    html = write_sweep_report(d).read_text()
    assert "<h1>wind_study " in html and "3 runs, 1 failed" in html and "1 repeats (seed base_seed + k" in html
    summary = re.search(r'<table id="summary">.*?<tbody>(.*?)</tbody>', html, re.S).group(1)
    assert summary.count("<tr>") == 3
    assert re.findall(r'<img src="([^"]+)"', html) == ["plots/framing_rms_deg_vs_wind.png", "plots/jolt_score_vs_wind.png"]
    failed = re.search(r'<table id="failed">.*?<tbody>(.*?)</tbody>', html, re.S).group(1)
    assert failed.count("<tr>") == 1
    assert "flight failed: diverged &lt;at&gt; t = 2 s &amp; more" in failed and "<at>" not in html
    runs = re.search(r'<table id="runs">.*?<tbody>(.*?)</tbody>', html, re.S).group(1)
    assert runs.count("<tr>") == 3
    assert re.findall(r'<td class="(ok|bad)">(\w+)</td>', runs) == [("ok", "ok"), ("ok", "ok"), ("bad", "failed")]
    links = re.findall(r'<a href="([^"]+)">', runs)
    assert links == ["runs/a1b2c3/report.html", "runs/d4e5f6/", "runs/0badf1/"]
    for link in links:
        assert (d / link).exists()
    assert "camera_control.controller" in html and "wind.mean" in html  # the axes are columns
    assert build_sweep_report(d) == html  # rebuilt from the same files: the same page


def test_sweep_report_errors(tmp_path):
    with pytest.raises(LongtakeError, match=r"results.csv: no such file"):
        build_sweep_report(tmp_path)
    (tmp_path / "results.csv").write_text("a,b\n1,2\n")
    with pytest.raises(LongtakeError, match=r"results.csv: header: expected the columns run_id and status"):
        build_sweep_report(tmp_path)


def test_report_command_on_a_sweep(tmp_path):
    """`longtake report DIR` on a sweep folder writes DIR/report.html (detected by results.csv)."""
    d = make_sweep_dir(tmp_path)
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "report", str(d)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == f"wrote {d / 'report.html'}"
    assert "3 runs, 1 failed" in (d / "report.html").read_text()
