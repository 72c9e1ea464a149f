"""Your own site and the subject's visibility (issue 24, Parts 3 and 5): the world: section's
meshes (OBJ, STL, glTF) placed where they are said to be, bad meshes refused in one line, the
shipped site scenario's leg through its wall refused, and an occluded subject's span measured
in flight within 0.2 s of a hand computation."""
from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh

from longtake.commands.main import main
from longtake.scenario import load_scenario
from longtake.scenario_world import build_scenario_world
from longtake.sim.world import meshes as meshes_mod
from longtake.sim.world.subject import SubjectSpec, subject_points

SCN = Path(__file__).resolve().parents[1] / "scenarios"


def _box_file(folder: Path, name: str, extents=(8.0, 0.4, 6.0)) -> Path:
    b = trimesh.creation.box(extents=list(extents))
    b.apply_translation([0.0, 0.0, extents[2] / 2])
    f = folder / name
    b.export(f)
    return f


def _scenario(folder: Path, mesh: str, *, rotation="[0, 0, 0]", scale="1.0", extra_mesh_keys="",
              a=(10.0, 20.0, 3.0), b=(50.0, 20.0, 3.0)) -> Path:
    f = folder / "site.yaml"
    f.write_text(f"""name: site
limits: {{speed_max: 4.0, acc_max: 3.0, jerk_max: 4.0}}
pois: {{statue: [30.0, 0.0, 2.0]}}
world:
  buildings: none
  meshes:
    - {{file: {mesh}, position: [30.0, 10.0, 0.0], rotation_deg: {rotation}, scale: {scale}{extra_mesh_keys}}}
waypoints:
  - {{name: A, position: {list(a)}, type: stop, heading_deg: 0, elevation_deg: 0}}
  - {{name: B, position: {list(b)}, type: stop, speed: 3.0, heading: {{mode: poi, poi: statue}}, elevation: {{mode: poi, poi: statue}}}}
sim: {{sensor_noise: {{position_m: 0.0, velocity_m_s: 0.0, attitude_deg: 0.0, rate_deg_s: 0.0}}}}
""")
    return f


@pytest.mark.parametrize("suffix", [".obj", ".stl", ".glb"])
def test_site_mesh_lands_where_the_scenario_puts_it(tmp_path, suffix):
    """A 8 x 0.4 x 6 m box, scaled by (1, 2, 0.5), turned 90 deg about z, at (30, 10, 0): its
    world bounding box in the compiled world is x 29.6..30.4, y 6..14, z 0..3 (1e-9 m)."""
    _box_file(tmp_path, "wall" + suffix)
    scn = load_scenario(_scenario(tmp_path, "wall" + suffix, rotation="[0, 0, 90]", scale="[1.0, 2.0, 0.5]"))
    m = build_scenario_world(scn)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    g = m.geom("site_0_wall")
    mid = int(m.geom_dataid[g.id])
    a, n = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
    W = d.geom_xpos[g.id] + m.mesh_vert[a:a + n] @ d.geom_xmat[g.id].reshape(3, 3).T
    np.testing.assert_allclose(W.min(axis=0), [29.6, 6.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(W.max(axis=0), [30.4, 14.0, 3.0], atol=1e-5)
    assert m.geom_contype[g.id] == 1                   # a site mesh is solid
    names = [m.geom(i).name for i in range(m.ngeom)]
    assert not any(nm.startswith(("building_", "tree_", "bench_", "lamp_")) for nm in names)   # buildings: none


def test_bad_meshes_are_one_line_naming_the_field(tmp_path, capsys, monkeypatch):
    (tmp_path / "empty.obj").write_text("# no faces\n")
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 nan\nf 1 2 3\nf 1 2 4\n")
    (tmp_path / "junk.stl").write_bytes(b"\x00\x01junk")
    _box_file(tmp_path, "box.obj")
    cases = {
        "missing.obj": "no such file",
        "empty.obj": "the mesh is empty",
        "nan.obj": "vertex 3 is not finite",
        "junk.stl": "junk.stl",
        "box.txt": "expected a mesh file",
    }
    for mesh, words in cases.items():
        f = _scenario(tmp_path, mesh)
        assert main(["check", str(f)]) == 2, mesh
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "world.meshes[0].file" in err and words in err, (mesh, err)
    f = _scenario(tmp_path, "box.obj", extra_mesh_keys=", texture: chrome")
    assert main(["check", str(f)]) == 2
    assert "world.meshes[0].texture" in capsys.readouterr().err
    monkeypatch.setattr(meshes_mod, "MESH_FACES_MAX", 10)      # a box has 12 triangles
    assert main(["check", str(_scenario(tmp_path, "box.obj"))]) == 2
    err = capsys.readouterr().err
    assert "world.meshes[0].file" in err and "12 triangles, more than the 10" in err


def test_shipped_site_plans_and_a_leg_through_its_wall_is_refused(tmp_path, capsys):
    """scenarios/site_flight.yaml plans clear of its meshes; moved so that leg 2 runs straight
    (stop to stop) through the garden wall (site_1_wall: x 13..27, y 11.75..12.25, 3 m high) at
    2 m height, it is refused naming the leg and the wall."""
    src = SCN / "site_flight.yaml"
    assert main(["plan", str(src), "--out", str(tmp_path / "ok"), "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert "clearance to the world" in out
    text = src.read_text().replace(
        "{name: W1, position: [18, 0, 4], type: autonext, radius: 2.0,", "{name: W1, position: [18, 0, 2], type: stop,"
    ).replace("{name: W2, position: [22, 4, 7],", "{name: W2, position: [20, 20, 2],")
    bad = SCN / "sites" / "_through_wall_test.yaml"   # beside the meshes, which it names relative to itself
    try:
        bad.write_text(text.replace("sites/", ""))
        assert main(["plan", str(bad), "--out", str(tmp_path / "bad"), "--no-plot"]) == 2
    finally:
        bad.unlink()
    err = capsys.readouterr().err.strip()
    assert "leg 2 (W1 -> W2)" in err and "'site_1_wall'" in err and "deep into" in err, err


def _segment_hits_box(p, q, lo, hi) -> bool:
    """The slab test: does the segment p-q meet the axis-aligned box [lo, hi]?"""
    d = q - p
    t0, t1 = 0.0, 1.0
    for k in range(3):
        if abs(d[k]) < 1e-12:
            if not lo[k] <= p[k] <= hi[k]:
                return False
            continue
        a, b = (lo[k] - p[k]) / d[k], (hi[k] - p[k]) / d[k]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
        if t0 > t1:
            return False
    return True


def test_occluded_subject_span_matches_a_hand_computation(tmp_path):
    """A stop-to-stop leg along y = 20 from x = 10 to 50 framing a statue at (30, 0) (head 2 m
    high) behind an 8 m x 0.4 m x 6 m wall at (30, 10): the flight's occluded span (under half
    of the statue's five sight points in view, from the recorded camera positions, MuJoCo's
    rays) against the span where at least three of the segments from the planned trajectory
    to those points cross the wall's box (slab test), within 0.2 s at both ends; and the plan
    warns about the same span."""
    from longtake.planned import plan_scenario
    from longtake.run import RunOptions, run_scenario

    _box_file(tmp_path, "wall.obj")
    scn = load_scenario(_scenario(tmp_path, "wall.obj"))
    planned = plan_scenario(scn)
    traj = planned.result.trajectory
    pts = subject_points(np.array([30.0, 0.0, 2.0]), SubjectSpec())
    lo, hi = np.array([26.0, 9.8, 0.0]), np.array([34.0, 10.2, 6.0])
    t = np.arange(0.0, traj.duration, 0.005)
    P = traj.evaluate(t)
    hidden = np.array([sum(_segment_hits_box(p, q, lo, hi) for q in pts) >= 3 for p in P])
    assert hidden.any() and not hidden[0] and not hidden[-1]
    h0, h1 = float(t[np.argmax(hidden)]), float(t[len(hidden) - 1 - np.argmax(hidden[::-1])])
    assert 2.0 < h1 - h0 < traj.duration - 2.0
    spans, lines = planned.occlusions
    assert len(spans) == 1 and spans[0]["geom"] == "site_0_wall" and spans[0]["leg"] == 1
    assert spans[0]["t0_s"] == pytest.approx(h0, abs=0.2) and spans[0]["t1_s"] == pytest.approx(h1, abs=0.2)
    assert "leg 1 (A -> B): the line of sight to 'statue' is blocked by 'site_0_wall'" in lines[0]
    f = run_scenario(scn, tmp_path / "run", RunOptions(video=False, plots=False, progress=False)).metrics["flight"]
    assert len(f["occluded_spans"]) == 1, f["occluded_spans"]
    span = f["occluded_spans"][0]
    assert span["geom"] == "site_0_wall"
    assert span["t0_s"] == pytest.approx(h0, abs=0.2) and span["t1_s"] == pytest.approx(h1, abs=0.2)
    assert f["occluded_s"] == pytest.approx(h1 - h0, abs=0.2)
    html = (tmp_path / "run" / "report.html").read_text()        # the curves shade the span
    assert f'"occluded":[[{span["t0_s"]!r},{span["t1_s"]!r}]]' in html
    framed_s = traj.duration                                   # the one leg frames the statue throughout
    assert f["subject_visible_fraction"] == pytest.approx(1.0 - (h1 - h0) / framed_s, abs=0.05)
    assert math.isfinite(f["subject_visible_fraction"])
