"""plan.png drawn by a spawned process beside the planning (longtake.plot_worker, issue 12 part
5): the same file, byte for byte, as drawn in the command's own process, and a single core
(or no worker) draws it in-process as before."""
from __future__ import annotations

from pathlib import Path

import pytest

from longtake.errors import LongtakeError
from longtake.pipeline import plan_to
from longtake.plot_worker import Drawing, PlotWorker
from longtake.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "example1.yaml"


def test_the_worker_draws_the_plan_png_the_command_would(tmp_path, monkeypatch):
    scn = load_scenario(SCENARIO)
    submitted = []
    real_submit = PlotWorker.submit

    def spy(self, *args):
        fut = real_submit(self, *args)
        submitted.append(fut)
        return fut

    monkeypatch.setattr(PlotWorker, "submit", spy)
    plan_to(tmp_path / "worker", scn)
    assert len(submitted) == 1 and isinstance(submitted[0], Drawing)  # drawn by the worker
    monkeypatch.setattr("os.cpu_count", lambda: 1)  # one core: no worker, drawn here
    plan_to(tmp_path / "here", scn)
    assert len(submitted) == 2 and submitted[1] is None
    a, b = ((tmp_path / d / "plan.png").read_bytes() for d in ("worker", "here"))
    assert a[:8] == b"\x89PNG\r\n\x1a\n" and a == b
    assert "plan.png" in (tmp_path / "worker" / "report.html").read_text()
    # report.html is written while the worker draws (plan.png linked as coming): the page the
    # finished folder gives, byte for byte
    from longtake.run_report import build_run_report

    html = (tmp_path / "worker" / "report.html").read_text()
    assert html == build_run_report(tmp_path / "worker")


def test_an_error_while_drawing_is_raised_and_leaves_nothing(tmp_path, monkeypatch):
    # the worker fails (here: a figure path that cannot be written); the command fails with it
    # and, as for any error, no half-written output set appears
    scn = load_scenario(SCENARIO)

    def bad_submit(self, path, result, camera):
        return real_submit(self, Path("/proc/no/such/dir/plan.png"), result, camera)

    real_submit = PlotWorker.submit
    monkeypatch.setattr(PlotWorker, "submit", bad_submit)
    # (atomic_path names the figure and why: its folder cannot be made)
    with pytest.raises(LongtakeError, match=r"/proc/no/such/dir/plan\.png: cannot create its folder"):
        plan_to(tmp_path / "out", scn)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
