"""The wind observer (control/wind_observer.py): known answers on the drag model, then closed loop
in MuJoCo, where the controller is told no wind and must find it."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import math  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from longtake.control.flight_controller import FlightController, FlightControllerParams, HeadingCommand  # noqa: E402
from longtake.control.wind_observer import WindObserver, WindObserverParams  # noqa: E402
from longtake.flight.loop import FlightLoop, HeadingSchedule, SampledReference, demo_trajectory  # noqa: E402
from longtake.flight.step import Hook  # noqa: E402
from longtake.sim.vehicle import Vehicle, VehicleParams  # noqa: E402
from longtake.sim.wind import Wind, WindParams  # noqa: E402

G = 9.81


def _point_mass(obs: WindObserver, wind_fn, t_end: float, mass_true: float = 0.5):
    """Integrate m v' = f b3 - m g e3 - m lambda (v - w(t)) finely (100 substeps per T_S) under a
    thrust that hovers and pushes sideways: its magnitude held over each control step, its
    direction turning linearly from one step's to the next (as the body turns); feed the
    observer; return (t, w_hat) rows."""
    P = obs.params
    dt, lam = P.dt, P.drag

    def thrust(t):  # a tilted thrust that varies in time (the observer must not mistake it for wind)
        F = np.array([0.3 * math.sin(0.7 * t), 0.2 * math.cos(0.4 * t), P.mass * G])
        return float(np.linalg.norm(F)), F / np.linalg.norm(F)

    v = np.zeros(3)
    out_t, out_w = [], []
    f_applied = 0.0
    for k in range(int(round(t_end / dt)) + 1):
        t = k * dt
        f, b3 = thrust(t)
        _, b3_next = thrust(t + dt)
        out_t.append(t)
        out_w.append(list(obs.step(v, b3, f_applied)))
        f_applied = f
        h = dt / 100
        for i in range(100):
            s = (i + 0.5) / 100
            w = np.asarray(wind_fn(t + (i + 0.5) * h))
            b = (1 - s) * b3 + s * b3_next
            v = v + h * (f * b / mass_true - G * np.array([0, 0, 1.0]) - lam * (v - w))
    return np.array(out_t), np.array(out_w)


def test_params_validate():
    with pytest.raises(ValueError, match="drag"):
        WindObserverParams(drag=0.0)
    with pytest.raises(ValueError, match="time_constant_s"):
        WindObserverParams(time_constant_s=0.005, dt=0.005)
    with pytest.raises(ValueError, match="mass"):
        WindObserverParams(mass=float("nan"))
    with pytest.raises(ValueError, match="wind_observer_s"):
        FlightControllerParams(wind_observer_s=0.001)
    with pytest.raises(ValueError, match="drag > 0"):
        FlightControllerParams(drag=0.0, wind_observer_s=0.5)


def test_converges_to_a_constant_wind_as_a_first_order_lag():
    """Constant wind (4, -2, 0.5) m/s, tau = 0.5 s: after 3 tau the estimate is within
    e^-3 (5 %) of it (plus discretisation, < 1 %), after 10 tau within 1 mm/s."""
    tau = 0.5
    obs = WindObserver(WindObserverParams(time_constant_s=tau))
    w = np.array([4.0, -2.0, 0.5])
    t, wh = _point_mass(obs, lambda t: w, 6.0)
    err = np.linalg.norm(wh - w, axis=1)
    at = lambda s: err[np.searchsorted(t, s)]  # noqa: E731
    assert at(3 * tau) <= (math.exp(-3) + 0.01) * np.linalg.norm(w)
    assert at(1 * tau) >= 0.25 * np.linalg.norm(w)  # a lag, not a jump: e^-1 = 37 % left at tau
    assert np.max(err[t >= 10 * tau]) < 1e-3


def test_tracks_a_wind_step_and_a_slow_ramp():
    """Wind steps from 0 to (0, 3, 0) at t = 2 s: 95 % of the step by 2 + 3 tau; then a ramp of
    0.5 m/s^2 is followed with the lag tau (error ~ rate * tau = 0.1 m/s)."""
    tau = 0.2
    obs = WindObserver(WindObserverParams(time_constant_s=tau))

    def wind(t):
        if t < 2.0:
            return (0.0, 0.0, 0.0)
        if t < 4.0:
            return (0.0, 3.0, 0.0)
        return (0.5 * (t - 4.0), 3.0, 0.0)

    t, wh = _point_mass(obs, wind, 6.0)
    assert np.max(np.abs(wh[t < 2.0])) < 1e-4        # no wind, no estimate: the model is exact
    k = np.searchsorted(t, 2.0 + 3 * tau)
    assert wh[k, 1] == pytest.approx(3.0, abs=0.05 * 3 + 0.03)
    late = (t > 5.0)
    ramp_err = 0.5 * (t[late] - 4.0) - wh[late, 0]
    assert np.all(np.abs(ramp_err - 0.5 * tau) < 0.02)


def test_a_mass_error_shows_as_a_vertical_disturbance():
    """The vehicle is 10 % heavier than believed: the vertical estimate settles where
    lambda w_z equals the missing acceleration, -g * 0.1 / 1.1, so the drag feedforward
    cancels it (the wind axes stay at zero)."""
    obs = WindObserver(WindObserverParams(time_constant_s=0.5, mass=0.5))
    t, wh = _point_mass(obs, lambda t: (0.0, 0.0, 0.0), 8.0, mass_true=0.55)
    expect_z = -G * (1 - 0.5 / 0.55) / 0.25
    assert wh[-1, 2] == pytest.approx(expect_z, rel=0.02)
    assert np.max(np.abs(wh[-1, :2])) < 0.05 * abs(expect_z)


def test_reset_forgets():
    obs = WindObserver(WindObserverParams(time_constant_s=0.1))
    _point_mass(obs, lambda t: (5.0, 0.0, 0.0), 1.0)
    assert obs.wind[0] > 4.0
    obs.reset()
    assert obs.wind == [0.0, 0.0, 0.0]
    obs.reset(wind=(1.0, 2.0, 0.0))
    assert obs.wind == pytest.approx([1.0, 2.0, 0.0])


def _fly(model, *, wind, observer_s, wind_estimate=(0.0, 0.0, 0.0), mass_error=0.0):
    traj = demo_trajectory(speed=4.0)
    v = Vehicle(model, mujoco.MjData(model), VehicleParams(drag=0.25), Wind(wind))
    params = FlightControllerParams(mass=v.mass * (1 + mass_error), wind_observer_s=observer_s)
    fc = FlightController(params)
    seen = []

    class WindSeen(Hook):   # the wind the controller used in each step
        def after_step(self, step):
            seen.append(list(fc.wind_used))

    loop = FlightLoop(v, fc, wind_estimate=wind_estimate,
                      reference=SampledReference(traj, 0.005, traj.duration + 2.0),
                      hooks=[HeadingSchedule(lambda t: HeadingCommand(0.0)), WindSeen()])
    loop.reset(traj.evaluate(0.0))
    log = loop.fly(traj.duration + 2.0)
    return log, np.array(seen)


def test_closed_loop_finds_the_wind_the_controller_is_not_told(world):
    """MuJoCo, a 4 m/s min-jerk flight in a steady 4 m/s wind. Told nothing and without the
    observer, the integral term alone leaves a tracking error; with the observer (tau 0.5 s) the
    estimate converges to the true wind (within 0.1 m/s after 3 s) and tracks as well as being
    told the true wind (within 1 cm RMS of it)."""
    w = WindParams(mean=(3.0, -2.6, 0.0))
    told, _ = _fly(world, wind=w, observer_s=None, wind_estimate=w.mean)
    blind, _ = _fly(world, wind=w, observer_s=None)
    obs, seen = _fly(world, wind=w, observer_s=0.5)
    t = obs.t[1:len(seen) + 1]
    late = t > 3.0
    assert late.sum() > 1000
    assert np.max(np.abs(seen[late, :2] - np.array(w.mean[:2]))) < 0.1
    assert abs(np.mean(seen[late, 2])) < 0.1
    assert obs.tracking_rms() < told.tracking_rms() + 0.01
    assert blind.tracking_rms() > 2 * obs.tracking_rms()


# ------------------------------------------------------------------------------ in the scenario
def test_scenario_field_wind_estimate_is_validated():
    from longtake.errors import ScenarioError
    from longtake.scenario import parse_scenario

    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "scenarios" / "orbit_short.yaml").read_text()
    assert parse_scenario(text).sim.wind_estimate == "observer"    # the default: no true wind is given
    assert parse_scenario(text + "sim: {wind_estimate: true_mean}\n").sim.wind_estimate == "true_mean"
    with pytest.raises(ScenarioError, match=r"^x.yaml: sim.wind_estimate: expected one of observer, true_mean, none "
                                            r"\(did you mean 'none'\?\)"):
        parse_scenario(text + "sim: {wind_estimate: nne}\n", file="x.yaml")
    with pytest.raises(ScenarioError, match=r"^x.yaml: sim.wind_observer_s: must be at least 2 sim.control_dt"):
        parse_scenario(text + "sim: {wind_observer_s: 0.004}\n", file="x.yaml")



def test_with_no_drag_the_default_wind_estimate_is_none_and_only_a_flight_refuses_the_observer(tmp_path, capsys):
    """limits.drag: 0 (the wind does not act on the model): the default estimate is none, which
    `check` says; the observer asked for is refused by `check` and `run` in one line naming
    sim.wind_estimate, while `plan`, which flies nothing, plans it."""
    from pathlib import Path

    from longtake.commands.main import main
    from longtake.errors import ScenarioError
    from longtake.scenario import parse_scenario

    text = (Path(__file__).resolve().parents[1] / "scenarios" / "orbit_short.yaml").read_text()
    assert "limits:\n" in text and "sim:" not in text
    no_drag = text.replace("limits:\n", "limits:\n  drag: 0.0\n", 1)
    scn = parse_scenario(no_drag, file="x.yaml")
    assert scn.plan.limits.drag == 0.0 and scn.sim.wind_estimate == "none"
    scn.check_flight()  # flies
    assert parse_scenario(no_drag + "sim: {wind_estimate: true_mean}\n").sim.wind_estimate == "true_mean"
    asked = parse_scenario(no_drag + "sim: {wind_estimate: observer}\n", file="x.yaml")
    assert asked.sim.wind_estimate == "observer"
    with pytest.raises(ScenarioError, match=r"^x.yaml: sim.wind_estimate: the wind observer needs limits.drag > 0"):
        asked.check_flight()
    (tmp_path / "none.yaml").write_text(no_drag)
    (tmp_path / "observer.yaml").write_text(no_drag + "sim: {wind_estimate: observer}\n")
    assert main(["check", str(tmp_path / "none.yaml")]) == 0
    assert "wind estimate: none (limits.drag is 0: the wind does not act on the model" in capsys.readouterr().out
    assert main(["check", str(tmp_path / "observer.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{tmp_path / 'observer.yaml'}: sim.wind_estimate: the wind observer needs limits.drag > 0 (with no "
                   "drag the wind does not act on the model, so there is nothing to observe); leave "
                   "sim.wind_estimate out or set it to none or true_mean"]
    assert main(["run", str(tmp_path / "observer.yaml"), "--no-video", "--no-progress", "--out",
                 str(tmp_path / "run")]) == 2
    assert "sim.wind_estimate: the wind observer needs" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()
    assert main(["plan", str(tmp_path / "observer.yaml"), "--no-plot", "--out", str(tmp_path / "plan")]) == 0
    assert (tmp_path / "plan" / "trajectory.json").is_file()


def test_run_scenario_uses_the_wind_estimate_it_is_given(tmp_path):
    """orbit_short in a steady 4 m/s wind, 6 s. Told nothing (``none``) the integral term alone
    fights the drag; the observer starts from zero too, so the vehicle drifts while the estimate
    converges (the first second), then tracks within a few millimetres: after t = 3 s its RMS is
    under a third of ``none``'s and within 5 mm of being told the true mean (``true_mean``)."""
    from pathlib import Path

    from longtake.run import RunOptions, run_scenario
    from longtake.scenario import parse_scenario

    text = (Path(__file__).resolve().parents[1] / "scenarios" / "orbit_short.yaml").read_text()
    text = text.replace("wind: [0.0, 0.0, 0.0]", "wind: [4.0, 0.0, 0.0]")
    assert "wind: [4.0, 0.0, 0.0]" in text
    opts = RunOptions(video=False, plots=False, progress=False, max_duration_s=6.0)
    rms, late = {}, {}
    for mode in ("observer", "true_mean", "none"):
        scn = parse_scenario(text + f"sim: {{wind_estimate: {mode}}}\n")
        res = run_scenario(scn, tmp_path / mode, opts)
        rms[mode] = res.metrics["flight"]["tracking_rms_m"]
        e = np.linalg.norm(res.log["position"] - res.log["ref_position"], axis=1)
        late[mode] = float(np.sqrt(np.mean(e[res.log["t"] > 3.0] ** 2)))
        assert np.allclose(np.genfromtxt(tmp_path / mode / "flight.csv", delimiter=",", names=True)["wind_x"], 4.0)
    assert rms["observer"] < 0.5 * rms["none"]
    assert late["observer"] < late["none"] / 3
    assert late["observer"] < late["true_mean"] + 0.005
    assert rms["true_mean"] < rms["observer"]          # knowing the truth from t = 0 is the ideal
