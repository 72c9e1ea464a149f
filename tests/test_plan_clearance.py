"""A plan that knows the scene (issue 24, Part 4): the clearance of points to the world's geoms
through MuJoCo's distance query against closed forms, and `check` / `plan` refusing a waypoint
inside a plinth, a blocked corridor and a leg through a statue."""
from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from longtake.commands.main import main
from longtake.sim.world import world_spec
from longtake.sim.world.build import building_mesh
from longtake.sim.world.obstacles import (clearance_of_points, nearest_per_group, obstacle_model, obstacles,
                                          point_clearance, vehicle_radius)

G = mujoco.mjtGeom


def _box_distance(p, c, half):
    """Signed distance from p to an axis-aligned box (closed form)."""
    q = np.abs(np.asarray(p) - c) - half
    outside = np.linalg.norm(np.maximum(q, 0.0))
    return outside + min(max(q[0], q[1], q[2]), 0.0)


def _shapes_world():
    spec = world_spec(n_buildings=0, dressing=False)
    w = spec.worldbody
    w.add_geom(name="box", type=G.mjGEOM_BOX, size=[1.0, 2.0, 3.0], pos=[10.0, 0.0, 3.0])
    w.add_geom(name="ball", type=G.mjGEOM_SPHERE, size=[1.5, 0, 0], pos=[-10.0, 0.0, 4.0])
    w.add_geom(name="pole", type=G.mjGEOM_CYLINDER, size=[0.5, 2.0, 0], pos=[0.0, 10.0, 2.0])
    w.add_geom(name="bar", type=G.mjGEOM_CAPSULE, size=[0.3, 0, 0], fromto=[0.0, -10.0, 1.0, 0.0, -10.0, 5.0])
    building_mesh(spec, "wall_mesh", [1.0, 2.0, 3.0])
    w.add_geom(name="mesh_box", type=G.mjGEOM_MESH, meshname="wall_mesh", pos=[20.0, 20.0, 3.0])
    w.add_geom(name="ghost", type=G.mjGEOM_BOX, size=[5, 5, 5], pos=[30, -30, 5], contype=0, conaffinity=0)
    return obstacles(obstacle_model(spec))


def test_point_clearance_matches_closed_forms():
    """Signed distances (negative inside) within 1e-6 m of the closed forms, for each geom type
    and a box mesh (MuJoCo's convex hull of it) against the same box as a primitive."""
    obs = _shapes_world()
    m = obs.model
    names = {obs.name(g) for g in obs.ids}
    assert {"box", "ball", "pole", "bar", "mesh_box"} <= names and "ghost" not in names and "ground" not in names
    rng = np.random.default_rng(4)
    for _ in range(40):
        p = np.array([10.0, 0.0, 3.0]) + rng.uniform(-4, 4, 3)
        assert point_clearance(obs, p, m.geom("box").id) == pytest.approx(
            _box_distance(p, [10, 0, 3], [1, 2, 3]), abs=1e-6)
        q = np.array([20.0, 20.0, 3.0]) + rng.uniform(-4, 4, 3)
        assert point_clearance(obs, q, m.geom("mesh_box").id) == pytest.approx(
            _box_distance(q, [20, 20, 3], [1, 2, 3]), abs=1e-6)
        s = np.array([-10.0, 0.0, 4.0]) + rng.uniform(-4, 4, 3)
        assert point_clearance(obs, s, m.geom("ball").id) == pytest.approx(np.linalg.norm(s - [-10, 0, 4]) - 1.5,
                                                                         abs=1e-6)
    # cylinder: beside it (radial), above it (axial); capsule: beside its segment, past its end
    assert point_clearance(obs, [3.0, 10.0, 2.0], m.geom("pole").id) == pytest.approx(2.5, abs=1e-6)
    assert point_clearance(obs, [0.0, 10.0, 7.0], m.geom("pole").id) == pytest.approx(3.0, abs=1e-6)
    assert point_clearance(obs, [2.0, -10.0, 3.0], m.geom("bar").id) == pytest.approx(1.7, abs=1e-6)
    assert point_clearance(obs, [0.0, -10.0, 8.0], m.geom("bar").id) == pytest.approx(2.7, abs=1e-6)


def test_nearest_per_group_is_the_brute_force_minimum():
    obs = _shapes_world()
    rng = np.random.default_rng(7)
    P = rng.uniform([-15, -15, 0], [25, 25, 8], (300, 3))
    groups = rng.integers(0, 5, 300)
    full = clearance_of_points(obs, P)
    brute = np.array([min(point_clearance(obs, p, g) for g in obs.ids) for p in P])
    np.testing.assert_allclose(full.distance, brute, atol=1e-9)
    best, where, geom = nearest_per_group(obs, P, groups)
    for k in range(5):
        i = np.flatnonzero(groups == k)
        assert best[k] == pytest.approx(brute[i].min(), abs=1e-9)
        assert brute[where[k]] == pytest.approx(best[k], abs=1e-9) and groups[where[k]] == k
    assert 0.2 < vehicle_radius(obs.model) < 0.3        # the Bebop 2's collision box: 0.27 m


def _scenario(tmp_path: Path, waypoints: str, extra: str = "") -> Path:
    f = tmp_path / "statue.yaml"
    f.write_text(f"""name: statue
limits: {{speed_max: 4.0, acc_max: 3.0, jerk_max: 4.0}}
pois: {{statue: [30.0, 18.0, 2.5]}}
seed: 1
{extra}
waypoints:
{waypoints}
""")
    return f


THROUGH = """  - {name: A, position: [20.0, 18.0, 0.5], type: stop}
  - {name: B, position: [40.0, 18.0, 0.5], type: stop, speed: 2.0}
"""


def test_check_refuses_a_waypoint_inside_the_plinth_and_a_blocked_corridor(tmp_path, capsys):
    f = _scenario(tmp_path, """  - {name: A, position: [20.0, 18.0, 1.0], type: stop}
  - {name: B, position: [30.0, 18.2, 0.5], type: stop, speed: 2.0}
""")
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "waypoints[1].position" in err and "inside 'plinth_statue'" in err, err
    f = _scenario(tmp_path, THROUGH.replace("speed: 2.0}", "speed: 2.0, corridor: 0.1}"))
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert "waypoints[1].corridor" in err and "leg 1 (A -> B)" in err and "blocked by" in err, err
    f = _scenario(tmp_path, THROUGH)               # no corridor: the trajectory could go round
    assert main(["check", str(f)]) == 0
    capsys.readouterr()


def test_plan_refuses_a_leg_through_the_statue_and_writes_it_when_allowed(tmp_path, capsys):
    """A stop-to-stop leg is a straight line (min-jerk, Sec. III-A) at 0.5 m height through the
    middle of the statue's plinth (1 m wide, 0.88 m high: the head at 2.5 m is 1.62 m above the
    feet): refused naming the leg and the geom; with --allow-violations written, metrics.json
    saying the clearance (-0.38 m: at the plinth's centre its top is the nearest face) and where."""
    f = _scenario(tmp_path, THROUGH)
    out = tmp_path / "out"
    assert main(["plan", str(f), "--out", str(out), "--no-plot"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "leg 1 (A -> B)" in err and "'plinth_statue'" in err, err
    assert "limits.clearance_m" in err and not out.exists()
    assert main(["plan", str(f), "--out", str(out), "--no-plot", "--allow-violations"]) == 0
    captured = capsys.readouterr()
    assert "warning: leg 1 (A -> B): the trajectory runs 0.38 m deep into 'plinth_statue'" in captured.err
    m = json.loads((out / "metrics.json").read_text())["plan"]
    assert m["clearance_min_m"] == pytest.approx(-0.38, abs=1e-6)   # a sample falls on the flat top's span
    assert m["clearance"]["geom"] == "plinth_statue" and m["clearance"]["leg"] == 1
    np.testing.assert_allclose(m["clearance"]["position"][1:], [18.0, 0.5], atol=1e-6)
    assert abs(m["clearance"]["position"][0] - 30.0) <= 0.5 - 0.38 + 0.05
    assert any("plinth_statue" in v for v in m["violations"])
    # raised above the statue (head 2.61 m high) with a margin, the same leg is written without a word
    f = _scenario(tmp_path, THROUGH.replace("0.5]", "4.0]"), extra="")
    assert main(["plan", str(f), "--out", str(tmp_path / "high"), "--no-plot"]) == 0
    m = json.loads((tmp_path / "high" / "metrics.json").read_text())["plan"]
    assert m["violations"] == [] and m["clearance_min_m"] == pytest.approx(4.0 - 2.5 - 0.11, abs=0.01)
    assert m["clearance"]["geom"] == "subject_statue_head"


def test_clearance_limit_is_the_scenario_s(tmp_path, capsys):
    f = _scenario(tmp_path, THROUGH.replace("0.5]", "4.0]"), extra="")
    text = f.read_text().replace("jerk_max: 4.0}", "jerk_max: 4.0, clearance_m: 1.5}")
    f.write_text(text)
    assert main(["plan", str(f), "--out", str(tmp_path / "o"), "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert "1.39 m from 'subject_statue_head'" in err and "limits.clearance_m = 1.50 m" in err, err
    f.write_text(text.replace("clearance_m: 1.5", "clearance_m: -1"))
    assert main(["check", str(f)]) == 2
    assert "limits.clearance_m" in capsys.readouterr().err
