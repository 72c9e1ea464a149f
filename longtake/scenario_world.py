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

__all__ = ["waypoint_polyline", "scenario_world_spec", "build_scenario_world"]


def waypoint_polyline(scn) -> np.ndarray:
    """(K, 3) the waypoints' positions [m], in order."""
    return np.array([w.position for w in scn.plan.waypoints], dtype=float).reshape(-1, 3)


#: the look of every scenario's world (True: the park; False: the plain test-pattern world, which
#: bench/bench_world.py sets to time the two side by side)
DRESSING = True


def scenario_world_spec(scn, *, quality: bool | None = None, markers: bool | None = None):
    """The scenario's world as an ``MjSpec`` (quality/markers: None takes the scenario's render settings)."""
    from longtake.sim.world import world_spec

    render = scn.render
    return world_spec(scn.plan.pois, quality=render.quality if quality is None else quality, seed=scn.seed,
                      keep_clear=[waypoint_polyline(scn)],
                      markers=render.markers if markers is None else markers, dressing=DRESSING)


def build_scenario_world(scn, *, quality: bool | None = None, markers: bool | None = None):
    """The scenario's world compiled (``MjModel``); see :func:`scenario_world_spec`."""
    return scenario_world_spec(scn, quality=quality, markers=markers).compile()
