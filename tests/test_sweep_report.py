"""report.html of a sweep folder, on a folder built by hand in the file formats of issue 13."""
from __future__ import annotations

import re
import subprocess
import sys

import pytest

from longtake.errors import LongtakeError
from longtake.reports.sweep_page import build_sweep_report, failed_rows, is_sweep_dir, read_results, write_sweep_report

from support import make_sweep_dir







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
