"""plan.png drawn by a worker process beside the planning (longtake.reports.plot_worker, issue 12 part
5): the same file, byte for byte, as drawn in the command's own process, whether the worker
made the flight plan's figure before the plan was in or not; a single core (or no worker)
draws it in-process as before; a worker that fails or dies fails the command with nothing
written."""
from __future__ import annotations

from pathlib import Path

import pytest

import numpy as np

from longtake.errors import LongtakeError
from longtake.planned import plan_scenario, plan_to
from longtake.reports.plot_worker import Drawing, PlotWorker
from longtake.reports.plan_figure import DETAIL_MAX_LEGS, PlanFigure
from longtake.reports.plots import plan_curves, plan_sketch, plot_plan
from longtake.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SCENARIO = SCENARIOS / "example1.yaml"
#: 55 legs: beyond DETAIL_MAX_LEGS (no names, balls, corridors), where a 3-D axes drawn before
#: its limits are set lays the figure out wrong (the reason the early figure is not drawn)
LONG = SCENARIOS / "long_plan.yaml"


def _pixels(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


@pytest.mark.parametrize("scenario", [SCENARIO, LONG], ids=["example1", "long_plan"])
def test_the_worker_draws_the_plan_png_the_command_would(tmp_path, monkeypatch, scenario):
    scn = load_scenario(scenario)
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
    from longtake.reports.run_page import build_run_report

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


@pytest.mark.parametrize("scenario", [SCENARIO, LONG], ids=["example1", "long_plan"])
def test_a_figure_made_before_the_plan_is_in_saves_the_pixels_of_one_made_in_one_go(tmp_path, scenario):
    # the worker's order: the figure made from the flight plan alone (and its tick objects),
    # another figure drawn meanwhile, and only then the trajectory added (PlanFigure.finish)
    planned = plan_scenario(load_scenario(scenario))
    plan = planned.result.plan
    assert (plan.n_legs > DETAIL_MAX_LEGS) == (scenario == LONG)
    plot_plan(tmp_path / "one_go.png", planned.result, planned.camera)
    early = PlanFigure(plan_sketch(plan)).make_ticks()
    plot_plan(tmp_path / "meanwhile.png", planned.result, planned.camera)  # changes nothing of this one
    early.finish(tmp_path / "early.png", plan_curves(planned.result, planned.camera))
    a, b = _pixels(tmp_path / "one_go.png"), _pixels(tmp_path / "early.png")
    assert a.shape == b.shape == (990, 1540, 4)
    assert np.array_equal(a, b), f"{np.count_nonzero(np.any(a != b, axis=-1))} pixels differ"
    assert len(np.unique(a.reshape(-1, 4), axis=0)) > 50  # a figure, not a blank page


def test_the_worker_gets_numbers_and_imports_no_planner():
    """What the worker is sent pickles as numpy arrays, builtins and longtake.reports.plan_figure's
    classes, and report_plan with the worker's module imports neither scipy nor the planner
    (0.3-0.4 s of the worker's start, competing with the planning on a loaded machine)."""
    import pickle
    import pickletools
    import subprocess
    import sys

    planned = plan_scenario(load_scenario(SCENARIO))
    for obj in (plan_sketch(planned.result.plan), plan_curves(planned.result, planned.camera)):
        modules = {arg.split(" ")[0] for op, arg, _ in pickletools.genops(pickle.dumps(obj, protocol=5))
                   if op.name in ("GLOBAL", "STACK_GLOBAL") and isinstance(arg, str)}
        strings = [arg for op, arg, _ in pickletools.genops(pickle.dumps(obj, protocol=5))
                   if op.name in ("SHORT_BINUNICODE", "BINUNICODE")]
        modules |= {m for m in strings if m.startswith(("longtake", "scipy"))}
        assert modules <= {"numpy", "numpy._core.multiarray", "numpy._core.numeric", "builtins",
                           "longtake.reports.plan_figure"}, modules
    code = ("import sys, longtake.reports.plot_worker, longtake.reports.plan_figure; "
            "print(sorted(m for m in sys.modules if m.startswith(('scipy', 'longtake.planning', 'longtake.qp'))))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "[]", (r.stdout, r.stderr)


def test_a_worker_started_on_another_flight_plan_draws_the_planned_one(tmp_path):
    # the figure made early is of the flight plan given to start(); a result of another plan
    # (none of plan_to's, but submit allows it) gets a figure of its own plan
    other = plan_scenario(load_scenario(SCENARIO))
    with PlotWorker().start(load_scenario(LONG).plan) as worker:
        drawing = worker.submit(tmp_path / "w.png", other.result, other.camera)
        assert drawing is not None
        drawing.result()
    plot_plan(tmp_path / "here.png", other.result, other.camera)
    assert (tmp_path / "w.png").read_bytes() == (tmp_path / "here.png").read_bytes()


def test_a_worker_that_dies_fails_the_command_in_one_line_with_nothing_written(tmp_path, monkeypatch):
    # the worker is killed (as by the OOM killer) once plan.png is asked of it: the command
    # fails with one OutputError naming the folder, and no output set nor temporary is left
    import subprocess
    import sys

    real_submit = PlotWorker.submit

    def submit_then_die(self, *args):
        drawing = real_submit(self, *args)
        self._proc.kill()
        return drawing

    monkeypatch.setattr(PlotWorker, "submit", submit_then_die)
    scn = load_scenario(SCENARIO)
    with pytest.raises(LongtakeError, match=r"cannot write the outputs: the process drawing plan\.png ended without it") as e:
        plan_to(tmp_path / "out", scn)
    assert "\n" not in str(e.value)
    assert not (tmp_path / "out").exists() and list(tmp_path.iterdir()) == []
    # and through the command: one line on stderr, exit 2 (an OutputError), nothing written
    code = ("import sys; from longtake.reports.plot_worker import PlotWorker as W; s = W.submit\n"
            "def die(self, *a):\n d = s(self, *a); self._proc.kill(); return d\n"
            "W.submit = die\nfrom longtake.commands.main import main; sys.exit(main(sys.argv[1:]))")
    r = subprocess.run([sys.executable, "-c", code, "plan", str(SCENARIO), "--out", str(tmp_path / "cli")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "the process drawing plan.png ended without it" in lines[0], r.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_worker_started_before_the_scenario_is_read_ends_with_a_bad_scenario(tmp_path):
    # a scenario that fails to load gives one line, exit 2, nothing written, and no process of
    # the command's group left running (plan_to starts the worker only once the scenario is
    # read: the next test is the one of a worker started and then not needed)
    import subprocess
    import sys

    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nwaypoints: [1, 2]\n")
    p = subprocess.Popen([sys.executable, "-m", "longtake.commands.main", "plan", str(bad), "--out", str(tmp_path / "out")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 2 and len(err.strip().splitlines()) == 1 and str(bad) in err, err
    assert sorted(x.name for x in tmp_path.iterdir()) == ["bad.yaml"]
    # at once: the command killed and reaped its worker before it ended (a worker left behind
    # would still be importing matplotlib here, then end by itself on its closed pipe)
    ps = subprocess.run(["ps", "-o", "pid=,stat=", "-g", str(p.pid)], capture_output=True, text=True).stdout
    assert ps.strip() == "", ps


def test_a_plan_that_fails_after_its_worker_started_leaves_no_process(tmp_path):
    # the worker is started with the flight plan, before the planning; planning that then fails
    # (here a PlanError raised by the planner) gives one line, exit 2, nothing written, and the
    # worker killed and reaped before the command ends
    import subprocess
    import sys

    code = ("import sys, longtake.planned as pl\n"
            "from longtake.planning.flight_plan import PlanError\n"
            "def fail(*a, **k):\n"
            "    raise PlanError('no plan today')\n"
            "pl.plan_scenario = fail\n"
            "from longtake.commands.main import main; sys.exit(main(sys.argv[1:]))")
    p = subprocess.Popen([sys.executable, "-c", code, "plan", str(SCENARIO), "--out", str(tmp_path / "out")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 2 and err.strip().splitlines()[-1].endswith("no plan today"), err
    assert len(err.strip().splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []
    ps = subprocess.run(["ps", "-o", "pid=,stat=,args=", "-g", str(p.pid)], capture_output=True, text=True).stdout
    assert ps.strip() == "", ps
