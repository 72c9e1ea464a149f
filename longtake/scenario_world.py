"""The world a scenario is flown in, built from the scenario alone.

:func:`scenario_world_spec` is the one place that turns a scenario into the MuJoCo world
(``longtake.sim.world``): its POIs (each with its subject), its seed, the render settings that
change the model (markers, quality), and the region kept clear of seeded buildings, trees and
furniture: the polyline through the waypoints. The world does not depend on the plan, so
``check`` and ``plan`` measure the planned trajectory's clearance against the very world ``run``
flies in (on the shipped scenarios the planned path stays within 2.7 m of that polyline
horizontally, well inside the 6 m the seeded objects keep from it).
"""
from __future__ import annotations

import numpy as np

__all__ = ["waypoint_polyline", "scenario_subjects", "scenario_world_spec", "build_scenario_world",
           "scenario_sight_lines"]


def waypoint_polyline(scn) -> np.ndarray:
    """(K, 3) the waypoints' positions [m], in order."""
    return np.array([w.position for w in scn.plan.waypoints], dtype=float).reshape(-1, 3)


def scenario_subjects(scn) -> dict:
    """POI name -> the ``SubjectSpec`` standing there (a statue where ``world.subjects`` says
    nothing; none where it says ``model: none``)."""
    from longtake.sim.world import SubjectSpec

    given = getattr(scn.world, "subjects", None) or {}
    out = {}
    for name in scn.plan.pois:
        model, scale = given.get(name, ("statue", 1.0))
        if model != "none":
            out[name] = SubjectSpec(model, scale)
    return out


def site_meshes(scn) -> list:
    """(name, vertices in the world [m], faces, material) of each of ``world.meshes``: geoms
    ``site_<i>_<file stem>`` (read again from their files, which ``check`` read first)."""
    from longtake.sim.world.meshes import placed_vertices, read_mesh

    out = []
    for i, m in enumerate(getattr(scn.world, "meshes", ()) or ()):
        V, F = read_mesh(m.file)
        out.append((f"site_{i}_{m.file.stem}"[:60], placed_vertices(V, m.position, m.rotation, m.scale), F, m.texture))
    return out


#: the look of every scenario's world (True: the park; False: the plain test-pattern world, which
#: bench/bench_world.py sets to time the two side by side)
DRESSING = True


def scenario_world_spec(scn, *, quality: bool | None = None, markers: bool | None = None, keep_clear=()):
    """The scenario's world as an ``MjSpec`` (quality/markers: None takes the scenario's render
    settings; keep_clear: more (K, 3) polylines [m] the seeded objects keep clear of, such as the
    path another app's flight model flies: ``run --as``)."""
    from longtake.sim.world import world_spec

    render = scn.render
    w = scn.world
    seeded = w is None or w.buildings == "seeded"
    counts = {} if seeded else {"n_buildings": 0, "n_trees": 0, "n_benches": 0, "n_lamps": 0, "n_paths": 0}
    return world_spec(scn.plan.pois, quality=render.quality if quality is None else quality, seed=scn.seed,
                      keep_clear=[waypoint_polyline(scn), *keep_clear],
                      markers=render.markers if markers is None else markers, dressing=DRESSING,
                      subjects=scenario_subjects(scn), ground_size=150.0 if w is None else w.ground_size_m,
                      site_meshes=site_meshes(scn), **counts)


def build_scenario_world(scn, *, quality: bool | None = None, markers: bool | None = None, keep_clear=()):
    """The scenario's world compiled (``MjModel``); see :func:`scenario_world_spec`."""
    return scenario_world_spec(scn, quality=quality, markers=markers, keep_clear=keep_clear).compile()


def scenario_sight_lines(scn, model):
    """The lines of sight to the scenario's subjects in ``model`` (its world, compiled)."""
    from longtake.sim.world.visibility import SightLines

    return SightLines(model, scn.plan.pois, scenario_subjects(scn))
