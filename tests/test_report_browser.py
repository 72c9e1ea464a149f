"""report.html in a real browser: Debian's headless Chromium driven by Playwright.

The run folder is copied elsewhere (and the original removed) before the page is opened through
file://, so the page shows everything from its own folder and nothing else. Playwright never
downloads a browser here: it launches /usr/bin/chromium (``make test`` installs it when missing).
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright

from support import make_sweep_dir

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
FPS = 15


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def copied_run(tmp_path_factory):
    """orbit_short flown 4 s with video (320 x 180, 15 fps), its folder moved elsewhere."""
    from longtake.run import RunOptions, run_scenario
    from longtake.scenario import load_scenario

    base = tmp_path_factory.mktemp("browser")
    run_scenario(load_scenario(ROOT / "scenarios" / "orbit_short.yaml"), base / "made",
                 RunOptions(video=True, width=320, height=180, fps=FPS, progress=False, max_duration_s=4.0))
    shutil.copytree(base / "made", base / "elsewhere" / "orbit")
    shutil.rmtree(base / "made")
    return base / "elsewhere" / "orbit"


class _Watch:
    """Console errors, page errors, failed requests and every URL the page asks for."""

    def __init__(self, page):
        self.errors, self.urls = [], []
        page.on("console", lambda m: self.errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(f"page error: {e}"))
        page.on("requestfailed", lambda r: self.errors.append(f"request failed: {r.url} {r.failure}"))
        page.on("request", lambda r: self.urls.append(r.url))


def _open(browser, path: Path):
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    watch = _Watch(page)
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    return page, watch


def test_run_report_in_chromium(browser, copied_run, tmp_path):
    """No console error; every image decoded; the video as long as the flight within a frame;
    a click on a curve seeks the video to the clicked time; playback moves the cursor; the
    screenshot is not blank; every request stayed inside the folder."""
    check_run_report(browser, copied_run, tmp_path / "report.png")


def check_run_report(browser, folder: Path, shot: Path) -> None:
    """The checks of :func:`test_run_report_in_chromium` on the report of a rendered run ``folder``
    (also run by hand on `make run`'s: ``python tests/test_report_browser.py renders/outdoor_flight``)."""
    copied_run = folder.resolve()
    metrics = json.loads((copied_run / "metrics.json").read_text())
    flown_s = metrics["flight"]["flown_s"]
    fps = metrics["flight"]["fps"]
    page, watch = _open(browser, copied_run / "report.html")
    page.wait_for_function("() => document.getElementById('onboard').readyState >= 1", timeout=20000)

    images = page.evaluate("() => [...document.images].map(i => [i.getAttribute('src'), i.complete, i.naturalWidth, i.naturalHeight])")
    assert sorted(i[0] for i in images) == ["flight.png", "plan.png"]
    assert all(ok and w > 0 and h > 0 for _, ok, w, h in images), images

    duration = page.evaluate("() => document.getElementById('onboard').duration")
    assert abs(duration - flown_s) <= 1.0 / fps + 1e-6, (duration, flown_s)

    # the curves are drawn: four charts, each with its series paths (the last: the camera's yaw and
    # pitch rates from the video's pixels and from the simulator, motion.csv)
    n_paths = page.evaluate("() => [...document.querySelectorAll('svg.chart')].map(s => s.querySelectorAll('path.series').length)")
    assert n_paths == [1, 2, 2, 4]

    # click at 70 % of the framing chart's time axis: the video seeks there, the cursor follows
    box = page.locator("#chart-framing").bounding_box()
    t_end = page.evaluate("() => window.longtakeReport.duration")
    assert t_end == pytest.approx(flown_s)  # the time axis is the video's clock
    left, right = 58, 12  # the chart margins of run_report._SCRIPT
    t_click = 0.7 * t_end
    x = left + (box["width"] - left - right) * t_click / t_end
    page.evaluate("() => { window.__seeked = false; document.getElementById('onboard').addEventListener('seeked', () => { window.__seeked = true; }); }")
    page.mouse.click(box["x"] + x, box["y"] + box["height"] / 2)
    page.wait_for_function("() => window.__seeked", timeout=10000)
    now = page.evaluate("() => document.getElementById('onboard').currentTime")
    assert now == pytest.approx(t_click, abs=0.05), (now, t_click)
    assert page.evaluate("() => window.longtakeReport.cursor()") == pytest.approx(t_click, abs=0.05)
    cursor_x = page.evaluate("() => +document.querySelector('#chart-speed line.cursor').getAttribute('x1')")
    assert cursor_x == pytest.approx(x, abs=1.5)  # every chart's cursor, not only the clicked one

    # playback: the cursor follows the video's clock
    page.evaluate("() => { const v = document.getElementById('onboard'); v.currentTime = 0; return v.play(); }")
    page.wait_for_function("() => document.getElementById('onboard').currentTime > 0.6", timeout=20000)
    video_t, cursor_t = page.evaluate(
        "() => { const v = document.getElementById('onboard'); v.pause(); return [v.currentTime, window.longtakeReport.cursor()]; }")
    assert 0.6 < video_t and cursor_t == pytest.approx(video_t, abs=0.3)

    page.screenshot(path=str(shot), full_page=True)
    import imageio.v3 as iio

    px = iio.imread(shot).astype(float)
    assert px.shape[0] > 900 and px.std() > 20.0, px.std()  # a blank page has std 0
    video_box = page.locator("#onboard").bounding_box()
    frame = page.screenshot(clip=video_box)
    vpx = iio.imread(frame, extension=".png").astype(float)
    assert vpx.std() > 10.0  # the video frame itself is painted (not a black box)

    assert watch.errors == []
    folder = copied_run.as_uri()
    outside = [u for u in watch.urls if not (u.startswith(folder + "/") or u.startswith("data:"))]
    assert outside == []
    page.close()


def test_sweep_report_in_chromium(browser, copied_run, tmp_path):
    """The sweep page loads without errors, its plots decode, a run's link opens that run's report
    and sorting by a column reorders the rows."""
    from longtake.reports.sweep_page import write_sweep_report

    d = make_sweep_dir(tmp_path, run_dirs={"d4e5f6": copied_run})
    write_sweep_report(d)
    page, watch = _open(browser, d / "report.html")
    images = page.evaluate("() => [...document.images].map(i => i.naturalWidth)")
    assert len(images) == 2 and min(images) > 0
    col = page.evaluate("() => [...document.querySelectorAll('#runs th')].findIndex(h => h.textContent === 'flight.framing_rms_deg')")
    page.locator("#runs th").nth(col).click()
    order = page.evaluate(f"() => [...document.querySelectorAll('#runs tbody tr')].map(r => r.cells[{col}].textContent)")
    assert order == ["0.25", "1.91", "-"]
    page.locator("#runs tbody tr", has_text="d4e5f6").locator("a").click()
    page.wait_for_load_state("load")
    assert page.url.endswith("/runs/d4e5f6/report.html")
    assert page.locator("h1").inner_text().startswith("orbit_short")
    assert watch.errors == []
    page.close()


if __name__ == "__main__":  # python tests/test_report_browser.py RUN_FOLDER [SCREENSHOT.png]
    import sys

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        import tempfile

        # not into the run folder: the next run would refuse a folder holding files it did not write
        out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(tempfile.mkdtemp()) / "report_check.png"
        check_run_report(b, Path(sys.argv[1]), out)
        b.close()
    print(f"{sys.argv[1]}/report.html: every browser check passed (screenshot {out})")
