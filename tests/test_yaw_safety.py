"""No heading command brings the vehicle down (issue 26, part 3).

In the dm_env environment, constant, step, random and adversarial actions within the action spec
(any finite (psi, r, r_dot)) fly the whole episode: no ground contact, no flip, the tilt and the
body's yaw rate bounded by the vehicle's limits. Before the yaw limits, the constant action
(0, 0, 0) on orbit_short (a 90-degree step from the start heading) put the vehicle into the
ground after 3.7 s, its yaw rate at 30 rad/s. The PD and ZOH baselines fly a plan whose heading
reference steps by 160 deg between legs (it crashed the PD tracker at 9.7 s) and every shipped
scenario.
"""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import math  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from longtake.env import load  # noqa: E402
from longtake.run import RunOptions, run_scenario  # noqa: E402
from longtake.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
STEP_160 = ROOT / "tests" / "fixtures" / "heading_step_160.yaml"
HEADLESS = RunOptions(video=False, plots=False, progress=False)


def _yaw(q) -> float:
    w, x, y, z = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class Constant:
    def __init__(self, a) -> None:
        self.a = np.asarray(a, dtype=float)

    def __call__(self, ts, k):
        return self.a


class Step:
    """The start heading for 1 s, then a half turn (unwrapped, no rate given)."""

    def __init__(self, psi0: float) -> None:
        self.psi0 = psi0

    def __call__(self, ts, k):
        return np.array([self.psi0 + (math.pi if k >= 200 else 0.0), 0.0, 0.0])


class Random:
    """A new random action every step, seeded: heading anywhere in +-4 pi, rate and acceleration
    far beyond the vehicle's (sigma 10 rad/s, 1000 rad/s^2)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, ts, k):
        return np.array([self.rng.uniform(-4 * math.pi, 4 * math.pi), 10.0 * self.rng.standard_normal(),
                         1000.0 * self.rng.standard_normal()])


class Adversarial:
    """Always half a turn from the measured yaw, the rate and acceleration at 1e6 in signs that
    flip every 0.1 s (the worst heading for the tilt loop, a bang-bang feedforward near the yaw
    loop's bandwidth)."""

    def __call__(self, ts, k):
        s = 1.0 if (k // 20) % 2 == 0 else -1.0
        return np.array([_yaw(ts.observation["quat_wxyz"]) + math.pi, s * 1e6, -s * 1e6])


def _policies(psi0: float):
    return {"constant_zero": Constant((0.0, 0.0, 0.0)), "constant_far": Constant((1e3, 1e3, -1e3)),
            "step": Step(psi0), "random": Random(7), "adversarial": Adversarial()}


def _fly(env, policy) -> dict:
    """One episode; the worst tilt [rad], yaw rate [rad/s] and height above the ground [m]."""
    ts = env.reset()
    k, tilt, rate, z_min = 0, 0.0, 0.0, math.inf
    while not ts.last():
        ts = env.step(policy(ts, k))
        k += 1
        w, x, y, z = ts.observation["quat_wxyz"]
        tilt = max(tilt, math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y)))))
        rate = max(rate, abs(float(ts.observation["omega_body"][2])))
        z_min = min(z_min, float(ts.observation["position"][2]))
    return {"steps": k, "discount": ts.discount, "tilt": tilt, "rate": rate,
            "z_min": z_min - env.flight.targets.ground_z_m,
            "error": env.metrics().get("error")}


def _check(env, res) -> None:
    lim = env.planned.scenario.sim.yaw_limits
    assert res["error"] is None and res["discount"] == 1.0, res
    assert res["steps"] == env.flight.n_steps + 1
    # the tilt stays that of a normal flight (the plans ask at most ~15 deg), the yaw rate within
    # 15 % of the vehicle's limit (the rate loop's overshoot through the motor lag: 8.4 % measured
    # at most), the vehicle well above the ground
    assert res["tilt"] < math.radians(35.0), res
    assert res["rate"] < 1.15 * lim.rate_max, res
    assert res["z_min"] > 0.5, res


@pytest.mark.parametrize("name", ["constant_zero", "step", "random", "adversarial"])
def test_no_action_brings_the_vehicle_down_on_orbit_short(name):
    """The default run's cheap subset: orbit_short, its first 8 s (the crash was at 3.7 s)."""
    env = load(ROOT / "scenarios" / "orbit_short.yaml", max_duration_s=8.0)
    res = _fly(env, _policies(env.flight.psi0)[name])
    _check(env, res)


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_no_action_brings_the_vehicle_down_on_any_shipped_scenario(path):
    env = load(path)
    for name, policy in _policies(env.flight.psi0).items():
        res = _fly(env, policy)
        _check(env, res)


@pytest.mark.parametrize("controller", ["pd", "zoh_mpc"])
def test_baselines_fly_a_160_degree_heading_step(controller, tmp_path):
    """The plan's heading reference jumps from 60 to -100 deg at t = 5.55 s; the PD tracker
    passed it on whole (its virtual model asked 100 rad/s^2) and the vehicle hit the ground at
    9.7 s. Now the yaw stage turns at the vehicle's rate and the flight ends on the plan."""
    scn = load_scenario(STEP_160)
    m = run_scenario(scn, tmp_path, RunOptions(**{**HEADLESS.__dict__, "controller": controller})).metrics
    f = m["flight"]
    assert "error" not in f or f["error"] is None
    assert f["flown_s"] >= m["plan"]["duration_s"]
    assert f["tracking_rms_m"] < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["pd", "zoh_mpc"])
@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_baselines_fly_every_shipped_scenario(path, controller, tmp_path):
    m = run_scenario(load_scenario(path), tmp_path, RunOptions(**{**HEADLESS.__dict__, "controller": controller}))
    f = m.metrics["flight"]
    assert "error" not in f or f["error"] is None
    assert f["flown_s"] >= m.metrics["plan"]["duration_s"]
