"""The dm_env environment on the flight loop (issue #11, part 2)."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import dm_env  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from longtake.env import JOLT_WEIGHT, controller_policy, load, run_episode  # noqa: E402
from longtake.errors import LongtakeError  # noqa: E402
from longtake.run import RunOptions, run_scenario  # noqa: E402
from longtake.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ORBIT = ROOT / "scenarios" / "orbit_short.yaml"
OUTDOOR = ROOT / "scenarios" / "outdoor_flight.yaml"
TIMING = ("wall_s", "real_time_factor", "compute")   # wall-clock figures: never equal twice


def _same_metrics(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for k in a:
        if k not in TIMING:
            assert a[k] == b[k], k
    assert a["compute"]["frames"] == b["compute"]["frames"]


def test_episode_with_the_built_in_mpc_reproduces_longtake_run(tmp_path):
    """orbit_short: ``longtake run --no-video --controller foh_mpc`` (subprocess) and an episode
    of controller_policy(env, 'foh_mpc') give the same flight metrics and the same flight.csv."""
    cli = subprocess.run([sys.executable, "-m", "longtake.commands.main", "run", str(ORBIT), "--no-video", "--no-progress",
                          "--controller", "foh_mpc", "--out", str(tmp_path / "cli")],
                         capture_output=True, text=True, env={**os.environ, "MUJOCO_GL": "egl"}, timeout=600)
    assert cli.returncode == 0, cli.stderr
    env = load(ORBIT, controller="foh_mpc")
    total, n = run_episode(env, controller_policy(env, "foh_mpc"))
    assert n == env.flight.n_steps + 1
    run_metrics = json.loads((tmp_path / "cli" / "metrics.json").read_text())["flight"]
    env_metrics = env.metrics()
    _same_metrics(json.loads(json.dumps(env_metrics)), run_metrics)
    env.write_flight_csv(tmp_path / "env.csv")
    assert (tmp_path / "env.csv").read_bytes() == (tmp_path / "cli" / "flight.csv").read_bytes()
    # the reward is minus the framing error [deg] minus the weighted commanded jerk
    assert -total / n >= run_metrics["framing_rms_deg"] * 0.5
    assert env_metrics["compute"]["heading_chain_s"] > 0       # the policy's chain time is counted


@pytest.mark.parametrize("name", ["zoh_mpc", "full_rate_mpc", "pd"])
def test_other_controllers_reproduce_the_run_with_noise_and_gusts(tmp_path, name):
    """outdoor_flight (sensor noise, gusts), first 6 s: the episode's flight metrics and log are
    the run's for every built-in controller."""
    run = run_scenario(load_scenario(OUTDOOR), tmp_path / name,
                       RunOptions(video=False, plots=False, progress=False, controller=name, max_duration_s=6.0))
    env = load(OUTDOOR, controller=name, max_duration_s=6.0)
    run_episode(env, controller_policy(env))
    _same_metrics(env.metrics(), run.metrics["flight"])
    env.write_flight_csv(tmp_path / "env.csv")
    assert (tmp_path / "env.csv").read_bytes() == (tmp_path / name / "flight.csv").read_bytes()


def test_specs_rates_reward_and_episode_end():
    env = load(ORBIT, max_duration_s=1.0)
    scn = load_scenario(ORBIT)
    assert env.control_timestep() == pytest.approx(scn.sim.control_dt)
    assert env.flight.loop.n_physics == round(scn.sim.control_dt / scn.sim.physics_dt)
    a = env.action_spec()
    assert a.shape == (3,) and a.dtype == np.float64 and a.name == "heading_ref"
    spec = env.observation_spec()
    ts = env.reset()
    assert ts.step_type == dm_env.StepType.FIRST
    assert set(ts.observation) == set(spec)
    for k, s in spec.items():
        s.validate(ts.observation[k])
    prev = ts.observation["heading_preview"]
    # the preview is the MPC's: i T_MPC ahead, i = 1..H_p
    chain = env.flight.chain
    np.testing.assert_allclose(prev, env.flight.heading_ref(chain.mpc.preview_times(0.0)))
    assert np.diff(chain.mpc.preview_times(0.0)) == pytest.approx(chain.mpc.period)
    # Hold the start heading with a jerk step at the second action: known reward terms.
    psi0 = env.flight.psi0
    ts1 = env.step(np.array([psi0, 0.0, 0.0]))
    assert ts1.observation["time"] == pytest.approx(scn.sim.control_dt)
    ts2 = env.step(np.array([psi0, 0.0, 0.2]))
    rec = env.flight.loop.record
    from longtake.flight.score import camera_track

    err = np.degrees(camera_track(rec, env.flight.targets).framing_error)
    assert ts1.reward == pytest.approx(-err[0], abs=1e-9)
    assert ts2.reward == pytest.approx(-err[1] - JOLT_WEIGHT * math.degrees(0.2 / scn.sim.control_dt), abs=1e-9)
    n = 2
    while not ts2.last():
        ts2 = env.step(np.array([psi0, 0.0, 0.0]))
        n += 1
    assert n == env.flight.n_steps + 1 == 201 and ts2.discount == 1.0
    assert len(env.flight.loop.record) == n
    assert env.step(np.zeros(3)).first()         # dm_env: a step after LAST starts over
    with pytest.raises(LongtakeError, match="unknown override"):
        load(ORBIT, wind=3)


def test_a_crash_ends_the_episode_with_discount_zero(tmp_path):
    text = ORBIT.read_text().replace("position: [10, 0, 5]\n    type: autonext\n    radius: 2.5",
                                     "position: [10, 0, 0]\n    type: lock")
    bad = tmp_path / "underground.yaml"
    bad.write_text(text)
    env = load(bad)
    policy = controller_policy(env)
    ts = env.reset()
    n = 0
    while not ts.last():
        ts = env.step(policy(ts))
        n += 1
    assert ts.discount == 0.0 and n < env.flight.n_steps
    m = env.metrics()
    assert "ground" in m["error"] and m["flown_s"] == pytest.approx((n - 1) * 0.005, abs=1e-9)


def test_frames_override_adds_the_onboard_frame():
    env = load(ORBIT, frames=True, width=64, height=36, fps=10, max_duration_s=0.5)
    assert env.observation_spec()["frame"].shape == (36, 64, 3)
    policy = controller_policy(env)
    ts = env.reset()
    assert ts.observation["frame"].dtype == np.uint8
    ts = env.step(policy(ts))          # row 0 is a frame step: rendered
    f = ts.observation["frame"]
    assert f.shape == (36, 64, 3) and f.std() > 5.0   # a real image (sky, ground), not a blank
    run_episode(env, policy)
    assert env.metrics()["compute"]["frames"] == 5 + 1
    first = env.metrics()["framing_rms_deg"]
    run_episode(env, policy)                      # a second episode renders again, the same flight
    assert env.metrics()["compute"]["frames"] == 6 and env.metrics()["framing_rms_deg"] == first
    env.close()
