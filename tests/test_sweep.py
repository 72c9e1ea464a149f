"""``longtake sweep``: the sweep file and its errors, the expansion into runs, a small sweep on the
local engine through the CLI (a failed run is a row, a re-run skips finished runs), and the same
sweep on Ray giving the same metrics (slow: Ray is the optional extra ``cluster``)."""
from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from longtake.sweep.spec import SweepError, expand_runs, parse_sweep, run_id, set_field

ROOT = Path(__file__).resolve().parents[1]
ORBIT = ROOT / "scenarios" / "orbit_short.yaml"


def _sweep(tmp_path: Path, body: str, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(body)
    return p


def _cli(*args, cwd=None):
    env = {**os.environ, "MUJOCO_GL": "egl"}
    return subprocess.run([sys.executable, "-m", "longtake.commands.main", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=600)


# ------------------------------------------------------------------------------ field paths
def test_set_field_follows_paths_and_the_wind_shorthand():
    doc = {"wind": [1, 2, 0], "waypoints": [{"speed": 1}, {"speed": 2}], "sim": None}
    set_field(doc, "wind.gusts.intensity", 0.5)
    assert doc["wind"] == {"mean": [1, 2, 0], "gusts": {"intensity": 0.5}}
    set_field(doc, "wind.mean", [3, 1, 0])
    assert doc["wind"]["mean"] == [3, 1, 0]
    set_field(doc, "waypoints[1].speed", 4.0)
    assert doc["waypoints"][1]["speed"] == 4.0 and doc["waypoints"][0]["speed"] == 1
    set_field(doc, "sim.sensor_noise.position_m", 0.01)
    assert doc["sim"] == {"sensor_noise": {"position_m": 0.01}}
    with pytest.raises(KeyError, match=r"waypoints\[5\]: no such list element"):
        set_field(doc, "waypoints[5].speed", 1.0)
    with pytest.raises(KeyError, match="is not a mapping"):
        set_field(doc, "waypoints[0].speed.x", 1.0)


# ------------------------------------------------------------------------------ validation
@pytest.mark.parametrize("body, field, message", [
    ("scenarios: [nowhere.yaml]\n", "scenarios[0]", "no scenario file matches"),
    ("scenarios: [ORBIT]\naxes: {wind.mean: []}\n", "axes.wind.mean", "non-empty list"),
    ("scenarios: [ORBIT]\naxes: {'wind..mean': [1]}\n", "axes.wind..mean", "scenario field path"),
    ("scenarios: [ORBIT]\naxes: {seed: [1, 2]}\n", "axes.seed", "set by repeats"),
    ("scenarios: [ORBIT]\nrepeat: 3\n", "repeat", "did you mean 'repeats'"),
    ("scenarios: [ORBIT]\nrepeats: 0\n", "repeats", "whole number >= 1"),
    ("scenarios: [ORBIT]\nrandom: {sim.mass_error: {uniform: [0.1, -0.1]}}\n", "random.sim.mass_error.uniform",
     "low <= high"),
    ("scenarios: [ORBIT]\nrandom: {sim.mass_error: {beta: [1, 2]}}\n", "random.sim.mass_error", "uniform"),
    ("scenarios: [ORBIT]\naxes: {sim.mass_error: [0]}\nrandom: {sim.mass_error: {normal: [0, 0.1]}}\n",
     "random.sim.mass_error", "already an axis"),
    ("scenarios: [ORBIT]\nvideo: maybe\n", "video", "true or false"),
])
def test_bad_sweep_files_name_the_field(tmp_path, body, field, message):
    body = body.replace("ORBIT", str(ORBIT))
    with pytest.raises(SweepError) as e:
        parse_sweep(body, file="s.yaml", base_dir=tmp_path)
    assert str(e.value).startswith(f"s.yaml: {field}: ")
    assert message in str(e.value)


def test_a_bad_axis_value_names_the_sweep_the_axis_and_the_scenario_field(tmp_path):
    spec = parse_sweep(f"scenarios: [{ORBIT}]\naxes:\n  limits.speed_max: [5.0, -1]\n", file="s.yaml")
    with pytest.raises(SweepError) as e:
        expand_runs(spec)
    assert str(e.value) == f"s.yaml: axes.limits.speed_max[1]: {ORBIT}: limits.speed_max: must be in [0.01, 100] m/s, got -1"
    spec = parse_sweep(f"scenarios: [{ORBIT}]\naxes:\n  camera_control.controler: [pd]\n", file="s.yaml")
    with pytest.raises(SweepError, match=r"^s.yaml: axes.camera_control.controler\[0\]: .*did you mean 'controller'"):
        expand_runs(spec)
    spec = parse_sweep(f"scenarios: [{ORBIT}]\nrandom:\n  sim.mass_error: {{normal: [0, 3]}}\nrepeats: 20\n",
                       file="s.yaml")
    with pytest.raises(SweepError, match=r"^s.yaml: random.sim.mass_error \(repeat \d+: .*\): .*sim.mass_error"):
        expand_runs(spec)


# ------------------------------------------------------------------------------ expansion
def test_expansion_is_the_cartesian_product_with_seeded_repeats(tmp_path):
    text = ORBIT.read_text()
    (tmp_path / "a.yaml").write_text(text)
    (tmp_path / "b.yaml").write_text(text.replace("name: orbit_short", "name: orbit_b"))
    spec = parse_sweep(
        "scenarios: ['*.yaml']\n"
        "axes:\n  camera_control.controller: [foh_mpc, zoh_mpc, pd]\n  wind.gusts.intensity: [0.0, 1.0]\n"
        "random:\n  sim.mass_error: {uniform: [-0.15, 0.15]}\nrepeats: 4\nbase_seed: 7\n",
        file=str(tmp_path / "s.yaml"), base_dir=tmp_path)
    assert [p.name for p in spec.scenarios] == ["a.yaml", "b.yaml"]
    runs = expand_runs(spec)
    assert len(runs) == 2 * 3 * 2 * 4
    assert len({r.run_id for r in runs}) == len(runs)
    import yaml

    draws = {}
    for r in runs:
        doc = yaml.safe_load(r.text)
        assert doc["seed"] == 7 + r.repeat == doc["wind"]["gusts"]["seed"]
        assert doc["render"]["enabled"] is False
        assert doc["camera_control"]["controller"] == dict(r.axis_values)["camera_control.controller"]
        x = dict(r.random_values)["sim.mass_error"]
        assert doc["sim"]["mass_error"] == x and -0.15 <= x <= 0.15
        draws.setdefault(r.repeat, set()).add(x)
        assert r.run_id == run_id(doc, False)
    # the same draw in every combination of a repeat, different draws across repeats
    assert all(len(v) == 1 for v in draws.values()) and len({next(iter(v)) for v in draws.values()}) == 4
    # a run's id depends on its resolved scenario only: the same runs from a reordered sweep
    spec2 = parse_sweep(
        "scenarios: ['b.yaml', 'a.yaml']\n"
        "axes:\n  wind.gusts.intensity: [1.0, 0.0]\n  camera_control.controller: [pd, zoh_mpc, foh_mpc]\n"
        "random:\n  sim.mass_error: {uniform: [-0.15, 0.15]}\nrepeats: 4\nbase_seed: 7\n",
        file=str(tmp_path / "s2.yaml"), base_dir=tmp_path)
    assert {r.run_id for r in expand_runs(spec2)} == {r.run_id for r in runs}


# ------------------------------------------------------------------------------ end to end
def test_sweep_cli_local_engine(tmp_path):
    """Two runs of orbit_short (mass error 0 and 10 %) and two of a plan down to the ground (a
    lock at z = 0, which the planner allows: the hull reaches below the vehicle's centre; they crash): 4 rows, 2 failed with their error, exit 0; a re-run skips all 4 and writes the
    same results.csv; bad sweeps exit 2 with one line and write nothing."""
    scn = tmp_path / "scn"
    scn.mkdir()
    text = ORBIT.read_text()
    (scn / "orbit.yaml").write_text(text)
    bad = text.replace("name: orbit_short", "name: underground").replace(
        "position: [10, 0, 5]\n    type: autonext\n    radius: 2.5", "position: [10, 0, 0]\n    type: lock")
    assert bad != text.replace("name: orbit_short", "name: underground")
    (scn / "underground.yaml").write_text(bad)
    study = tmp_path / "study"
    study.mkdir()
    sweep = _sweep(study, "name: tiny\nscenarios: ['../scn/*.yaml']\naxes:\n  sim.mass_error: [0.0, 0.1]\n")
    out = tmp_path / "out"
    r = _cli("sweep", sweep, "--out", out, "--workers", "2")
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert r.stdout.splitlines()[0] == "4 runs, 2 failed, 0 skipped"
    rows = list(csv.DictReader((out / "results.csv").open()))
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:8] == ["run_id", "scenario", "sim.mass_error", "repeat", "status", "error", "wall_s",
                          "plan.duration_s"]
    assert "flight.framing_rms_deg" in header and "flight.jolt_score" in header
    by = {(row["scenario"], row["sim.mass_error"]): row for row in rows}
    assert set(by) == {("orbit_short", "0.0"), ("orbit_short", "0.1"), ("underground", "0.0"), ("underground", "0.1")}
    for m in ("0.0", "0.1"):
        ok, crash = by[("orbit_short", m)], by[("underground", m)]
        assert ok["status"] == "ok" and ok["error"] == ""
        assert 0 < float(ok["flight.framing_rms_deg"]) < 1.0
        assert crash["status"] == "failed" and crash["error"].startswith("FlightFailed: ") and "ground" in crash["error"]
        assert float(crash["plan.duration_s"]) > 0       # what was planned and flown is kept
        assert (out / "runs" / crash["run_id"] / "flight.csv").is_file()
        assert (out / "runs" / ok["run_id"] / "metrics.json").is_file()
    # the heavier vehicle is tracked less well (the same seed otherwise)
    assert float(by[("orbit_short", "0.1")]["flight.tracking_rms_m"]) != float(by[("orbit_short", "0.0")]["flight.tracking_rms_m"])
    summary = list(csv.DictReader((out / "summary.csv").open()))
    assert len(summary) == 4
    s = next(g for g in summary if g["scenario"] == "underground" and g["sim.mass_error"] == "0.0")
    assert s["runs"] == "1" and s["failures"] == "1" and s["flight.framing_rms_deg.median"] == ""
    s = next(g for g in summary if g["scenario"] == "orbit_short" and g["sim.mass_error"] == "0.1")
    assert float(s["flight.framing_rms_deg.median"]) == float(by[("orbit_short", "0.1")]["flight.framing_rms_deg"])
    assert "| orbit_short | 0.1 | 1 | 0 |" in (out / "summary.md").read_text()
    for name in ("framing_rms_deg_vs_sim.mass_error.png", "jolt_score_vs_sim.mass_error.png"):
        assert (out / "plots" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # report.html: the 4 runs, the 2 failures with their errors, a link to each run's report
    page = (out / "report.html").read_text()
    assert "4 runs, 2 failed" in page and page.count(">FlightFailed: ") == 2
    links = re.findall(r'<a href="(runs/[^"]+)">', page)
    assert sorted(set(links)) == sorted(f"runs/{row['run_id']}/report.html" for row in rows)
    assert all((out / link).is_file() for link in links)
    before = (out / "results.csv").read_bytes()
    r = _cli("sweep", sweep, "--out", out, "--workers", "2")
    assert r.returncode == 0 and r.stdout.splitlines()[0] == "4 runs, 2 failed, 4 skipped"
    assert (out / "results.csv").read_bytes() == before

    # bad input: one line, exit 2, nothing written
    bad_sweep = _sweep(study, "scenarios: ['../scn/orbit.yaml']\naxes:\n  wind.mean: [[0, 0, 0], [1, 2]]\n", "bad.yaml")
    r = _cli("sweep", bad_sweep, "--out", tmp_path / "never")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith(f"{bad_sweep}: axes.wind.mean[1]: ") and "wind.mean" in r.stderr.split(": ", 2)[2]
    assert not (tmp_path / "never").exists()
    r = _cli("sweep", bad_sweep, "--out", tmp_path / "never", "--engine", "local", "--address", "auto")
    assert r.returncode == 2 and not (tmp_path / "never").exists()


@pytest.mark.slow
def test_ray_engine_gives_the_local_engines_metrics(tmp_path):
    """The same sweep (2 controllers x gusts, 4 runs) on the local pool and on a local Ray
    (``ray.init(num_cpus=2)``): the same runs and, run for run, the same metrics to the last
    digit (each run is a function of its resolved scenario only)."""
    import ray

    from longtake.sweep import LocalEngine, RayEngine, load_sweep, run_sweep

    sweep = _sweep(tmp_path, f"scenarios: [{ORBIT}]\naxes:\n  camera_control.controller: [foh_mpc, pd]\n"
                             "  wind.gusts.intensity: [0.0, 0.8]\n")
    spec = load_sweep(sweep)
    with LocalEngine(2) as eng:
        local = run_sweep(spec, tmp_path / "local", eng, progress=False)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        with RayEngine() as eng:
            assert eng.workers == 2
            remote = run_sweep(spec, tmp_path / "ray", eng, progress=False)
    finally:
        ray.shutdown()
    assert local.failed == remote.failed == 0
    a = {r["run_id"]: r for r in local.rows}
    b = {r["run_id"]: r for r in remote.rows}
    assert a.keys() == b.keys() and len(a) == 4
    checked = 0
    for rid, row in a.items():
        for key, value in row.items():
            if key.startswith(("plan.", "flight.")) and "compute" not in key and "wall" not in key \
                    and "real_time" not in key and key != "plan.compute_s":
                assert b[rid][key] == value, (rid, key)
                checked += 1
    assert checked > 4 * 30


def test_tune_on_the_local_engine_matches_the_in_process_swarm():
    """PSO tuning evaluated on a LocalEngine of 2 spawned workers gives, bit for bit, the result
    of the same seed evaluated in this process (the swarm is split and joined in order)."""
    from longtake.sweep import LocalEngine
    from longtake.tune import run_tune

    kw = dict(hp_values=(6,), hu_values=(2,), particles=12, iterations=2, seed=3, out_path=None, show_progress=False)
    alone = run_tune(workers=1, **kw)
    with LocalEngine(2) as engine:
        pooled = run_tune(engine=engine, **kw)
    assert pooled.best_cost == alone.best_cost and pooled.best.to_dict() == alone.best.to_dict()
    assert [g.cost for g in pooled.grid] == [g.cost for g in alone.grid]


def test_tune_cli_on_the_local_engine_writes_the_in_process_result(tmp_path):
    """``longtake tune --workers 2`` evaluates the swarm on the sweep's LocalEngine (2 spawned
    workers kept over the grid) and writes, bit for bit, what ``--workers 1`` computes in its
    own process."""
    import json

    args = ["tune", "--hp", "6", "--hu", "2", "--particles", "12", "--iterations", "2", "--seed", "3", "--no-progress"]
    a = _cli(*args, "--workers", "1", "--out", tmp_path / "alone.json")
    b = _cli(*args, "--workers", "2", "--out", tmp_path / "pool.json")
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    ja, jb = (json.loads((tmp_path / f).read_text()) for f in ("alone.json", "pool.json"))
    assert ja["cost"] == jb["cost"] and ja["settings"] == jb["settings"]


@pytest.mark.slow
def test_tune_cli_on_ray_writes_the_local_result(tmp_path):
    import json

    args = ["tune", "--hp", "6", "--hu", "2", "--particles", "12", "--iterations", "2", "--seed", "3",
            "--no-progress", "--workers", "2"]
    a = _cli(*args, "--out", tmp_path / "local.json")
    b = _cli(*args, "--engine", "ray", "--out", tmp_path / "ray.json")
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    ja, jb = (json.loads((tmp_path / f).read_text()) for f in ("local.json", "ray.json"))
    assert ja["cost"] == jb["cost"] and ja["settings"] == jb["settings"]


def _square_or_die(x):
    if x == 3:
        os._exit(7)          # a crash in native code: the worker process is gone
    if x == 5:
        raise ValueError("five is not allowed")
    return x * x


def test_local_engine_survives_a_dying_worker_and_reports_errors_as_results():
    from longtake.sweep import EngineError, LocalEngine

    with LocalEngine(2) as engine:
        got = {i: (ok, v) for i, ok, v in engine.unordered(_square_or_die, list(range(8)))}
        assert sorted(got) == list(range(8))
        assert got[3][0] is False and "worker process died" in got[3][1]
        assert got[5] == (False, "ValueError: five is not allowed")
        assert {i: v for i, (ok, v) in got.items() if ok} == {i: i * i for i in (0, 1, 2, 4, 6, 7)}
        assert engine.map(_square_or_die, [2, 4]) == [4, 16]       # the pool works again afterwards
        with pytest.raises(EngineError, match="item 1 failed on the local engine: ValueError: five"):
            engine.map(_square_or_die, [1, 5])
    with pytest.raises(EngineError, match="workers >= 1"):
        LocalEngine(0)


def _imported(name):
    import sys

    return name in sys.modules


def test_local_engine_start_preloads_every_worker():
    """``start()`` spawns the workers before any item, each importing ``preload`` first (the sweep
    preloads the run pipeline, so a worker's first run does not pay for its imports); without
    ``preload`` a worker has not imported the module (the control case)."""
    from longtake.sweep import LocalEngine

    with LocalEngine(2, preload=("xml.dom.minidom",)) as engine:
        assert engine.start() is engine
        assert engine.map(_imported, ["xml.dom.minidom"] * 6) == [True] * 6
    with LocalEngine(1) as engine:
        assert engine.map(_imported, ["xml.dom.minidom"]) == [False]


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _blas_threads(_=None) -> dict:
    """What this process runs its numerical libraries with: the thread variables of its
    environment, and each loaded OpenBLAS's own thread count (numpy's and scipy's, by
    ``openblas_get_num_threads`` under the names the wheels export)."""
    import ctypes

    import numpy as np
    import scipy.linalg

    scipy.linalg.cho_factor(np.eye(3))             # scipy's OpenBLAS loaded too
    with open("/proc/self/maps") as f:
        libs = sorted({line.split()[-1] for line in f if "openblas" in line.lower() and ".so" in line})
    counts = {}
    for path in libs:
        lib = ctypes.CDLL(path)
        for sym in ("openblas_get_num_threads", "openblas_get_num_threads64_", "scipy_openblas_get_num_threads",
                    "scipy_openblas_get_num_threads64_"):
            if hasattr(lib, sym):
                counts[os.path.basename(path)] = int(getattr(lib, sym)())
                break
    return {"env": {k: os.environ.get(k) for k in _THREAD_VARS}, "openblas": counts}


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="reads the loaded libraries from /proc")
def test_local_engine_workers_run_one_blas_thread_and_the_parent_keeps_its_environment(monkeypatch):
    """Every worker of the local pool starts with OMP/OPENBLAS/MKL_NUM_THREADS = 1 and each
    OpenBLAS it loads (numpy's, scipy's) runs one thread, although the parent sets none of them
    (OpenBLAS would then take a thread per core: 2 on this machine); the parent's environment is
    the same before and after."""
    from longtake.sweep import LocalEngine

    for k in _THREAD_VARS:
        monkeypatch.delenv(k, raising=False)
    before = dict(os.environ)
    with LocalEngine(2) as engine:
        got = engine.map(_blas_threads, range(4))
    assert dict(os.environ) == before
    for g in got:
        assert g["env"] == {k: "1" for k in _THREAD_VARS}
        assert len(g["openblas"]) >= 1 and set(g["openblas"].values()) == {1}, g["openblas"]


@pytest.mark.slow
def test_ray_engine_workers_run_one_blas_thread(monkeypatch):
    """The Ray engine's tasks get the same thread variables (its runtime environment), on a Ray it
    starts and on one started by the caller without them."""
    ray = pytest.importorskip("ray")
    from ray import cloudpickle

    from longtake.sweep import RayEngine

    cloudpickle.register_pickle_by_value(sys.modules[__name__])   # Ray's workers cannot import this file

    for k in _THREAD_VARS:
        monkeypatch.delenv(k, raising=False)
    with RayEngine(workers=2) as eng:
        own = eng.map(_blas_threads, range(2))
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        with RayEngine() as eng:
            theirs = eng.map(_blas_threads, range(2))
    finally:
        ray.shutdown()
    for g in own + theirs:
        assert g["env"] == {k: "1" for k in _THREAD_VARS}
        assert set(g["openblas"].values()) == {1}, g["openblas"]


def test_summary_statistics_and_flattening_known_answers():
    """summarise: per scenario and axis combination, over the ok runs only: the median, the 90th
    percentile (linear interpolation) and the max; failures counted. flatten_metrics: nested
    scalars by dotted path, lists left out, non-finite numbers as None."""
    from longtake.sweep.results import numeric_axis_value, summarise
    from longtake.sweep.runner import flatten_metrics

    spec = parse_sweep(f"scenarios: [{ORBIT}]\naxes:\n  camera_control.controller: [foh_mpc, pd]\n", file="s.yaml")
    rows = [{"scenario": "o", "camera_control.controller": "pd", "status": "ok", "flight.framing_rms_deg": float(v)}
            for v in range(1, 11)]
    rows.append({"scenario": "o", "camera_control.controller": "pd", "status": "failed", "flight.framing_rms_deg": 99.0})
    rows.append({"scenario": "o", "camera_control.controller": "foh_mpc", "status": "ok", "flight.framing_rms_deg": 0.5})
    g = {x["camera_control.controller"]: x for x in summarise(spec, rows)}
    assert g["pd"]["runs"] == 11 and g["pd"]["failures"] == 1
    assert g["pd"]["flight.framing_rms_deg.median"] == 5.5
    assert g["pd"]["flight.framing_rms_deg.p90"] == pytest.approx(9.1)
    assert g["pd"]["flight.framing_rms_deg.max"] == 10.0
    assert g["foh_mpc"]["flight.framing_rms_deg.p90"] == 0.5 and g["foh_mpc"]["flight.jolt_score.median"] is None
    assert flatten_metrics({"plan": {"duration_s": 3.0, "legs": [{"a": 1}], "limits": {"acc_max": 3}},
                            "flight": {"x": float("nan"), "controller": "pd"}, "other": 1}) == \
        {"plan.duration_s": 3.0, "plan.limits.acc_max": 3, "flight.x": None, "flight.controller": "pd"}
    assert numeric_axis_value([3, 4, 0]) == 5.0 and numeric_axis_value("pd") is None and numeric_axis_value(True) is None


@pytest.mark.slow
def test_an_unreachable_ray_address_is_one_line(tmp_path):
    sweep = _sweep(tmp_path, f"scenarios: [{ORBIT}]\n")
    r = _cli("sweep", sweep, "--out", tmp_path / "out", "--engine", "ray", "--address", "127.0.0.1:1")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == "--address: cannot reach a Ray cluster at 127.0.0.1:1: Connection refused"
    assert not (tmp_path / "out").exists()


def _interrupt_sweep(tmp_path: Path, name: str, wait_for_runs: bool) -> tuple[subprocess.CompletedProcess, Path]:
    """``longtake sweep`` (4 runs, 2 workers) in its own process group, sent SIGINT as Ctrl-C
    sends it: to every process of the group, the workers too."""
    import signal
    import time

    sweep = _sweep(tmp_path, f"scenarios: [{ORBIT}]\naxes:\n  camera_control.controller: [foh_mpc, pd, zoh_mpc, "
                             "full_rate_mpc]\n", name=f"{name}.yaml")
    out = tmp_path / name
    p = subprocess.Popen([sys.executable, "-m", "longtake.commands.main", "sweep", str(sweep), "--out", str(out), "--workers",
                          "2", "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True, env={**os.environ, "MUJOCO_GL": "egl"})
    children = Path(f"/proc/{p.pid}/task/{p.pid}/children")
    t0 = time.monotonic()
    while time.monotonic() - t0 < 60:
        if wait_for_runs and (out / "runs").is_dir() and any((out / "runs").iterdir()):
            break  # a worker is flying a run
        if not wait_for_runs and children.exists() and len(children.read_text().split()) >= 2:
            break  # the workers are spawned, importing the run pipeline
        time.sleep(0.02)
    os.killpg(p.pid, signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    t1 = time.monotonic()
    while time.monotonic() - t1 < 10:   # every worker gone (a zombie is reaped by init once the parent is gone)
        try:
            os.killpg(p.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        pytest.fail("a process of the sweep outlived it")
    return subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr), out


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="finds the workers in /proc")
def test_ctrl_c_during_a_sweep_is_one_line_and_leaves_no_temporaries(tmp_path):
    """Ctrl-C reached the workers too: one still starting printed its KeyboardInterrupt traceback
    ("Exception in initializer:"), and a worker killed in a flight left its output set's hidden
    temporary in runs/. Now the workers ignore it and the command stops them: exit 130, one line,
    no temporary, no empty folders when no run had ended; finished runs are kept (resumable)."""
    for name, wait in (("starting", False), ("flying", True)):
        r, out = _interrupt_sweep(tmp_path, name, wait)
        assert r.returncode == 130, r.stderr
        assert r.stderr.strip() == "interrupted; nothing was written under a final name", r.stderr
        runs = out / "runs"
        left = [p.name for p in runs.iterdir()] if runs.is_dir() else []
        assert not [n for n in left if n.startswith(".")], left
        finished = [n for n in left if (runs / n / "result.json").is_file()]
        assert sorted(finished) == sorted(left)          # every run folder there is a finished run
        if not finished:
            assert not out.exists()
