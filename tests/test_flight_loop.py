"""The one flight loop (issue #11, part 1): ``longtake run`` flies through it, hooks extend it."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from longtake.control.flight_controller import (FlightController, FlightControllerParams,  # noqa: E402
                                                HeadingCommand, TrajectoryReference)
from longtake.control.nmfc import NMFCYaw  # noqa: E402
from longtake.flight.loop import FlightLoop, HeadingSchedule, SampledReference  # noqa: E402
from longtake.flight.step import Hook  # noqa: E402
from longtake.flight.hooks import HeadingChainHook, YawStage  # noqa: E402
from longtake.flight.score import flight_csv, score_record  # noqa: E402
from longtake.flight.setup import FlightOptions, build_flight, heading_chain  # noqa: E402
from longtake.outputs import write_csv  # noqa: E402
from longtake.planned import plan_scenario  # noqa: E402
from longtake.scenario import load_scenario  # noqa: E402
from longtake.sim.vehicle import Vehicle, VehicleParams  # noqa: E402
from longtake.sim.wind import Wind  # noqa: E402
from longtake.sim.world import build_world  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ORBIT = ROOT / "scenarios" / "orbit_short.yaml"


def test_loop_driven_directly_writes_the_cli_flight_csv(tmp_path):
    """orbit_short: the CLI (subprocess, --no-video) and a loop assembled here from the same
    pieces (vehicle in the scenario's world, flight controller, reference table, heading chain,
    NMFC stage, the camera model), stepped by hand before_step / physics_step / after_step, write byte-identical
    flight.csv files."""
    env = {**os.environ, "MUJOCO_GL": "egl"}
    cli = subprocess.run([sys.executable, "-m", "longtake.commands.main", "run", str(ORBIT), "--no-video", "--no-progress",
                          "--out", str(tmp_path / "cli")], capture_output=True, text=True, env=env, timeout=600)
    assert cli.returncode == 0, cli.stderr

    scn = load_scenario(ORBIT)
    assert not scn.sim.sensor_noise.enabled and scn.camera.reference_filter_hz == 0
    planned = plan_scenario(scn)
    built = build_flight(planned, FlightOptions(controller="foh_mpc"))   # world, targets, references
    dt = scn.sim.control_dt
    vehicle = Vehicle(built.model, built.data, VehicleParams(drag=scn.plan.limits.drag), Wind())
    assert scn.sim.wind_estimate == "observer"   # the default: the controller estimates the wind
    fc = FlightController(FlightControllerParams(mass=vehicle.mass * (1 + scn.sim.mass_error),
                                                 drag=scn.plan.limits.drag, dt=dt,
                                                 wind_observer_s=scn.sim.wind_observer_s))
    from longtake.flight.hooks import CameraModelHook
    from longtake.sim.camera import make_camera_model

    camera = make_camera_model(scn.camera_model.model, eis=scn.camera_model.eis, dt=dt, fovy=built.targets.fovy,
                               aspect=built.targets.width / built.targets.height)   # the default: eis
    hooks = [HeadingChainHook(heading_chain(scn, "foh_mpc"), built.heading_ref, built.psi0), YawStage(NMFCYaw(dt=dt)),
             CameraModelHook(camera, built.targets.elevation_cmd)]
    reference = SampledReference(planned.result.trajectory, dt, built.duration_s)
    loop = FlightLoop(vehicle, fc, control_dt=dt, reference=reference, hooks=hooks)
    loop.reset(position=reference(0.0).p, yaw=built.psi0)
    for _ in range(built.n_steps):
        loop.before_step()
        loop.physics_step()
        loop.after_step()
    record = loop.finish()
    assert len(record) == built.n_steps + 1
    scored = score_record(record, built.targets)
    header, cols = flight_csv(record, built.targets, scored.track)
    write_csv(tmp_path / "direct.csv", header, cols)
    direct = (tmp_path / "direct.csv").read_bytes()
    assert direct == (tmp_path / "cli" / "flight.csv").read_bytes()
    assert direct.count(b"\n") == built.n_steps + 2


class _Swap(Hook):
    """Replaces the loop's reference after row ``at`` (what an online re-planner does)."""

    def __init__(self, at, new):
        self.at, self.new = at, new

    def reset(self, loop):
        self.loop = loop

    def after_step(self, step):
        if step.k == self.at:
            self.loop.reference = self.new


def test_a_hook_can_swap_the_reference_mid_flight():
    model = build_world(seed=0, n_buildings=0)
    import mujoco

    v = Vehicle(model, mujoco.MjData(model))
    a, b = TrajectoryReference.hold([0.0, 0.0, 2.0]), TrajectoryReference.hold([0.5, 0.0, 2.0])
    loop = FlightLoop(v, FlightController(), reference=lambda t: a,
                      hooks=[HeadingSchedule(lambda t: HeadingCommand(0.0)), _Swap(99, lambda t: b)])
    loop.reset((0.0, 0.0, 2.0))
    rec = loop.fly(2.0)
    assert len(rec) == 401
    np.testing.assert_array_equal(rec.ref_position[:100, 0], 0.0)
    np.testing.assert_array_equal(rec.ref_position[100:, 0], 0.5)
    assert rec.position[-1, 0] > 0.3      # and the vehicle went after it (a step: it overshoots)
    assert np.all(np.isnan(rec.rotor_cmd[-1])) and np.all(np.isfinite(rec.rotor_cmd[:-1]))


def test_a_loop_without_a_heading_hook_says_so():
    import mujoco

    from longtake.flight.loop import FlightLoopError

    model = build_world(seed=0, n_buildings=0)
    loop = FlightLoop(Vehicle(model, mujoco.MjData(model)), FlightController())
    loop.reset((0.0, 0.0, 2.0))
    with pytest.raises(FlightLoopError, match="heading"):
        loop.fly(0.1)
