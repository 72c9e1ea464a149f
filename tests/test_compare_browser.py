"""``longtake compare``'s page in a real browser (Debian's headless Chromium through Playwright, as
tests/test_report_browser.py): on a Litchi, a QGroundControl and a WPML mission, both videos
play in sync, a click on a curve seeks both, and compare.json holds the numbers of both flights."""
from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright

from test_report_browser import CHROMIUM, CHROMIUM_ARGS, _Watch

FIX = Path(__file__).parent / "fixtures" / "missions"
FPS = 15


def _mission(name: str, tmp: Path) -> Path:
    src = FIX / name
    if not src.is_dir():
        return src
    dst = tmp / f"{name}.kmz"
    with zipfile.ZipFile(dst, "w") as z:
        for f in sorted(src.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(src).as_posix())
    return dst


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.mark.parametrize("name, app", [
    ("poi_orbit.csv", "litchi"),
    pytest.param("orbit_roi.plan", "px4", marks=pytest.mark.slow),
    pytest.param("wpml_relative", "dji", marks=pytest.mark.slow),
])
def test_compare_page_plays_both_videos_in_sync(browser, tmp_path, name, app):
    from longtake.missions.apps.compare import compare_mission
    from longtake.run import RunOptions

    made = tmp_path / "made"
    doc = compare_mission(_mission(name, tmp_path), made, None,
                          RunOptions(video=True, width=160, height=90, fps=FPS, progress=False, max_duration_s=3.0))
    assert doc["apps"] == [app] and set(doc["flights"]) == {app, "longtake"}
    on_disk = json.loads((made / "compare.json").read_text())
    for fl in on_disk["flights"].values():
        for k in ("duration_s", "framing_rms_deg", "framing_max_deg", "framing_rms_deg_poi", "jolt_score", "tracking_rms_m",
                  "poi_in_frame_fraction", "image_jolt_score"):
            assert k in fl
        assert fl["flown_s"] == pytest.approx(3.0, abs=0.01) and fl["tracking_rms_m"] < 0.2
    assert on_disk["flights"][app]["model"] == f"app {app}" and on_disk["flights"]["longtake"]["model"] == "longtake plan"
    shutil.copytree(made, tmp_path / "elsewhere" / "cmp")
    shutil.rmtree(made)
    folder = tmp_path / "elsewhere" / "cmp"

    page = browser.new_page(viewport={"width": 1280, "height": 1000})
    watch = _Watch(page)
    page.goto(folder.joinpath("report.html").as_uri())
    page.wait_for_function("() => [...document.querySelectorAll('video.sync')].every(v => v.readyState >= 2)", timeout=30000)
    assert page.evaluate("() => window.longtakeCompare.videos") == 2
    durations = page.evaluate("() => [...document.querySelectorAll('video.sync')].map(v => v.duration)")
    assert all(d == pytest.approx(3.0, abs=2.0 / FPS) for d in durations)
    # a click at 60 % of the framing chart's axis seeks both videos there
    box = page.locator("#chart-framing").bounding_box()
    W = page.evaluate("() => document.getElementById('chart-framing').viewBox.baseVal.width")
    x_svg = 52 + 0.6 * (W - 52 - 10)
    page.mouse.click(box["x"] + x_svg * box["width"] / W, box["y"] + box["height"] / 2)
    t_click = 0.6 * page.evaluate("() => window.longtakeCompare.duration")
    page.wait_for_function("() => [...document.querySelectorAll('video.sync')].every(v => !v.seeking)", timeout=10000)
    times = page.evaluate("() => window.longtakeCompare.times()")
    assert times == [pytest.approx(t_click, abs=0.05)] * 2
    # playing: both advance on one clock
    page.evaluate("() => { window.longtakeCompare.seek(0); return window.longtakeCompare.play(); }")
    page.wait_for_function("() => window.longtakeCompare.times()[0] > 1.2", timeout=20000)
    a, b = page.evaluate("() => { window.longtakeCompare.pause(); return window.longtakeCompare.times(); }")
    assert a > 1.2 and b == pytest.approx(a, abs=0.1)
    assert page.evaluate("() => window.longtakeCompare.cursor()") == pytest.approx(a, abs=0.1)
    assert not watch.errors, watch.errors
    assert all(u.startswith(folder.as_uri()) or u.startswith(("data:", "blob:")) for u in watch.urls)
    page.close()
