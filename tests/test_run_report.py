"""report.html of run and plan folders, checked in Python (the browser test is test_report_browser.py)."""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from longtake.errors import LongtakeError
from longtake.reports.series import MAX_POINTS
from longtake.reports.run_page import (build_run_report, camera_jerk_series, decimate_minmax,
                                 read_csv_columns, write_run_report)

ROOT = Path(__file__).resolve().parents[1]
SCN = ROOT / "scenarios"


def _data(html: str) -> dict:
    m = re.search(r'<script type="application/json" id="report-data">(.*?)</script>', html, re.S)
    assert m, "the page embeds its data"
    return json.loads(m.group(1))


@pytest.fixture(scope="module")
def headless_run(tmp_path_factory):
    """orbit_short flown headless for 5 s (the flight part of a run folder without video)."""
    from longtake.run import RunOptions, run_scenario
    from longtake.scenario import load_scenario

    out = tmp_path_factory.mktemp("run") / "orbit"
    run_scenario(load_scenario(SCN / "orbit_short.yaml"), out,
                 RunOptions(video=False, progress=False, plots=False, max_duration_s=5.0))
    return out


def test_decimate_minmax_keeps_every_bucket_extreme():
    """Randomised: the decimated curve has at most max_points samples, in time order, and keeps
    the series' global maximum and minimum (a one-sample spike survives)."""
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(40):
        n = int(rng.integers(10, 20000))
        t = np.cumsum(rng.uniform(0.001, 0.01, n))
        y = rng.normal(size=n)
        y[rng.integers(n)] = 50.0  # a spike
        m = int(rng.integers(4, 3000))
        td, yd = decimate_minmax(t, y, m)
        assert td.size <= max(m, n if n <= m else m)
        assert np.all(np.diff(td) >= 0)
        assert yd.max() == 50.0 and yd.min() == y.min()
        assert set(td).issubset(set(t))
        checked += 1
    assert checked == 40


def test_camera_jerk_from_the_csv_is_the_jolt_score(headless_run):
    """The page's jerk curve, rebuilt from flight.csv, has the RMS that metrics.json reports as
    jolt_score (same definition, longtake/scoring/jolts.py; the CSV's 6 decimals of a degree cost < 0.1 %)."""
    flight = read_csv_columns(headless_run / "flight.csv")
    metrics = json.loads((headless_run / "metrics.json").read_text())
    fps = metrics["flight"]["fps"]
    assert fps == 30
    t, j = camera_jerk_series(flight, fps)
    assert t.size > 100
    assert math.sqrt(float(np.mean(j ** 2))) == pytest.approx(metrics["flight"]["jolt_score"], rel=1e-3)
    # one frame's jerk is 1/fps^3-sensitive to the CSV's rounding (1.7e-8 rad): 0.1 deg/s^3 at 30 fps
    assert float(np.max(j)) == pytest.approx(metrics["flight"]["jolt_peak"], abs=0.1)


def test_run_report_content(headless_run):
    """run_scenario writes report.html last; it holds the name, description, expect table, legs,
    the three synchronised curves (decimated) and no video element when there is no video."""
    html = (headless_run / "report.html").read_text()
    metrics = json.loads((headless_run / "metrics.json").read_text())
    assert metrics["description"] and metrics["description"] in html
    assert "<h1>orbit_short" in html
    assert "<video" not in html
    n_legs = len(metrics["plan"]["legs"])
    legs = re.search(r'<table id="legs">.*?<tbody>(.*?)</tbody>', html, re.S).group(1)
    assert legs.count("<tr>") == n_legs
    expect = re.search(r'<table id="expect">.*?<tbody>(.*?)</tbody>', html, re.S).group(1)
    assert expect.count("<tr>") == len(metrics["expect"]) == 4
    data = _data(html)
    assert [c["id"] for c in data["charts"]] == ["framing", "jerk", "speed"]
    for c in data["charts"]:
        assert c["knots"][-1]["t1"] == pytest.approx(metrics["plan"]["duration_s"], abs=1e-3)
        for s in c["series"]:
            assert 10 < len(s["t"]) <= MAX_POINTS and len(s["t"]) == len(s["y"])
    fr = data["charts"][0]["series"][0]
    assert max(fr["y"]) == pytest.approx(metrics["flight"]["framing_max_deg"], abs=1e-5)
    # nothing fetched from a network: every src/href is relative (the SVG namespace is only a name)
    links = re.findall(r'(?:src|href)="([^"]*)"', html)  # headless, plots=False: no image, no video
    assert links == ["flight.csv", "samples.csv", "trajectory.json", "metrics.json", "scenario.yaml"]
    assert all((headless_run / link).is_file() for link in links)
    assert "://" not in html.replace("'http://www.w3.org/2000/svg'", "")
    # deterministic: rebuilt from the files it is the same page
    assert build_run_report(headless_run) == html


def test_expect_verdicts_follow_the_metrics(headless_run, tmp_path):
    """A bound the flight breaks shows FAIL (and the page's badge), one it meets pass."""
    d = tmp_path / "copy"
    shutil.copytree(headless_run, d)
    m = json.loads((d / "metrics.json").read_text())
    m["expect"] = {"framing_rms_deg": m["flight"]["framing_rms_deg"] * 0.5, "tracking_rms_m": 1.0,
                   "real_time_factor_min": 0.0}
    (d / "metrics.json").write_text(json.dumps(m))
    html = write_run_report(d).read_text()
    rows = re.search(r'<table id="expect">.*?<tbody>(.*?)</tbody>', html, re.S).group(1).split("</tr>")
    verdicts = [re.findall(r">(pass|FAIL|missing)</td>", r) for r in rows if r.strip()]
    assert verdicts == [["FAIL"], ["pass"], ["pass"]]
    assert "expect: FAIL" in html


def test_plan_folder_report(tmp_path):
    """`longtake plan` writes a report with the legs and planned curves, no video, and the flight
    bounds marked as not flown (not as failures)."""
    out = tmp_path / "plan"
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "plan", str(SCN / "example1.yaml"), "--out", str(out),
                        "--no-plot"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    html = (out / "report.html").read_text()
    assert "<video" not in html and "<img" not in html  # --no-plot: no plan.png to show
    assert html.count(">not flown</td>") == 4 and "FAIL" not in html and "expect: not flown</span>" in html
    assert [c["id"] for c in _data(html)["charts"]] == ["speed", "jerk"]


def test_report_command(headless_run, tmp_path):
    """`longtake report DIR` rebuilds the page; a folder that is neither kind is one line, exit 2."""
    d = tmp_path / "copy"
    shutil.copytree(headless_run, d)
    (d / "report.html").unlink()
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "report", str(d)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert (d / "report.html").read_text() == (headless_run / "report.html").read_text()
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "report", str(tmp_path / "nothing")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == f"{tmp_path / 'nothing'}: no such folder"
    (tmp_path / "empty").mkdir()
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "report", str(tmp_path / "empty")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "metrics.json" in r.stderr


def test_bad_metrics_name_the_file(tmp_path):
    (tmp_path / "metrics.json").write_text("{not json")
    with pytest.raises(LongtakeError, match=r"metrics.json: not valid JSON"):
        build_run_report(tmp_path)
    (tmp_path / "metrics.json").write_text(json.dumps({"scenario": "x"}))
    with pytest.raises(LongtakeError, match=r"metrics.json: plan: expected"):
        build_run_report(tmp_path)
