"""Low plans flown as users fly them (``longtake run --online --planner-slowdown 100``): the
drone keeps off the ground (metrics.json ``flight.ground_contact``, ``flight.min_height_m``).

Before QP (1) had ground rows (main 8510577) tests/fixtures/low_pass.yaml went 0.93 m below the
ground under N_H = 5, and every one of these flights stopped on a contact of the hull with the
ground at t = 5.4 s (bench/results/ground.md: low flights)."""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from longtake.online import planner as online
from longtake.planning.flight_plan import TRAJECTORY_CLEARANCE_M
from longtake.run import FlightFailed, RunOptions, run_scenario
from longtake.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
LOW_PASS = ROOT / "tests" / "fixtures" / "low_pass.yaml"
#: the lowest the hull may come [m]: the legs' floor (TRAJECTORY_CLEARANCE_M, 0.3 m, for the body
#: origin's reference) less the hull's reach below the body origin at 30 deg of tilt in the worst
#: direction (half sizes 0.17 x 0.2 x 0.035 m, 0.01 m down: 0.262 sin 30 + 0.045 cos 30 = 0.17 m;
#: these flights tilt less than 20 deg) less 1 cm of tracking error (measured: under 3 mm)
MIN_HEIGHT_M = TRAJECTORY_CLEARANCE_M - 0.17 - 0.01


class TickClock:
    """A wall clock that advances ``tick`` [s] at every reading: a window's budget is then spent
    after a known number of steps of its search, whatever the machine's load."""

    def __init__(self, tick: float) -> None:
        self.tick, self.now = tick, 0.0

    def __call__(self) -> float:
        self.now += self.tick
        return self.now


def _run(scn, tmp_path, monkeypatch, *, online_k: float | None, tick: float | None = None) -> dict:
    """metrics.json of ``longtake run --no-video`` (``--online --planner-slowdown online_k``),
    through run_scenario (the CLI's path, without the plots); the planner on a tick clock if given."""
    if tick is not None:
        real = online.OnlinePlanner
        monkeypatch.setattr(online, "OnlinePlanner", lambda *a, **kw: real(*a, clock=TickClock(tick), **kw))
    opts = RunOptions(video=False, progress=False, plots=False, online=online_k is not None,
                      planner_slowdown=online_k or 1.0)
    try:
        res = run_scenario(scn, tmp_path / f"run_{online_k}_{tick}", opts)
    except FlightFailed as e:
        pytest.fail(f"{scn.name}: {e}")
    return res.metrics


def _assert_clear(metrics: dict) -> None:
    f = metrics["flight"]
    assert f["ground_contact"] is False
    assert f["min_height_m"] >= MIN_HEIGHT_M, f"the hull came {f['min_height_m']:.3f} m above the ground"


@pytest.mark.parametrize("tick", [None, 0.01], ids=["wall_clock", "tick_clock"])
def test_the_low_fixture_flown_online_at_k100_keeps_off_the_ground(tmp_path, monkeypatch, tick):
    """The low fixture (lowest waypoint 0.4 m) flown online at K = 100, on this machine's clock as
    a user's run is, and on a tick clock (10 ms a reading: 1 s of simulated planning per step of
    the search; three of four windows interrupted, three late, deterministic): the whole flight
    is flown, without a contact, the hull at least MIN_HEIGHT_M above the ground (0.22 m here)."""
    metrics = _run(load_scenario(LOW_PASS), tmp_path, monkeypatch, online_k=100.0, tick=tick)
    _assert_clear(metrics)
    on = metrics["plan"]["online"]
    assert metrics["plan"]["source"] == "online" and on["slowdown"] == 100.0
    assert metrics["flight"]["flown_s"] >= on["duration_s"]     # flown to the end of the reference
    if tick is not None:  # the windows the tick clock interrupts, every one planned from a moving state
        assert on["interrupted"] >= 2 and len(on["windows"]) == 4


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
def test_random_low_plans_flown_offline_and_online_keep_off_the_ground(tmp_path, monkeypatch, seed):
    """bench_ground.low_plan(8, seed) (lowest waypoint 0.4 m, lock / autonext at random), N_H = 5,
    flown offline and online at K = 100 on a tick clock (10 ms a reading): no contact, the hull
    at least MIN_HEIGHT_M above the ground (0.20 m the least over seeds 0-9, bench/results/ground.md)."""
    spec = importlib.util.spec_from_file_location("bench_low_flights", ROOT / "bench" / "bench_low_flights.py")
    bench = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_low_flights", bench)
    spec.loader.exec_module(bench)
    path = tmp_path / f"low_8_{seed}.yaml"
    path.write_text(bench.scenario_yaml(bench.bench_ground.low_plan(8, seed)))
    scn = load_scenario(path)
    assert np.min(scn.plan.positions[:, 2]) == pytest.approx(0.4)
    for k, tick in ((None, None), (100.0, 0.01)):
        _assert_clear(_run(scn, tmp_path, monkeypatch, online_k=k, tick=tick))


def test_without_the_ground_rows_the_same_flight_touches_the_ground(tmp_path, monkeypatch):
    """The test above can fail: with every leg's floor nan (QP (1) and (2) without the ground, as
    at 8510577) and the planner's check of the offline plan waived (``allow_violations``: it
    refuses the plan, 0.93 m under the ground), the fixture's flight online at K = 100 stops on a
    contact of the hull with the ground (t = 5.4 s, the first window's dip), and metrics.json,
    written for what was flown, says so."""
    import functools

    from longtake import run
    from longtake.planning.min_jerk import problem as min_jerk_problem

    monkeypatch.setattr(min_jerk_problem, "leg_floors", lambda za, zb: np.full(np.shape(za), np.nan))
    monkeypatch.setattr(run, "plan_scenario", functools.partial(run.plan_scenario, allow_violations=True))
    real = online.OnlinePlanner
    monkeypatch.setattr(online, "OnlinePlanner", lambda *a, **kw: real(*a, clock=TickClock(0.01), **kw))
    out = tmp_path / "crash"
    with pytest.raises(FlightFailed, match=r"contact: vehicle geom 'hull' touched 'ground'"):
        run_scenario(load_scenario(LOW_PASS), out, RunOptions(video=False, progress=False, plots=False, online=True,
                                                              planner_slowdown=100.0))
    f = json.loads((out / "metrics.json").read_text())["flight"]
    assert f["ground_contact"] is True and 0.0 <= f["min_height_m"] < 0.02
