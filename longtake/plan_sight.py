"""Where the planned camera's line of sight to its POI is blocked (``plan``'s warning).

On every leg whose heading or elevation aims at a POI (``mode: poi``), the planned trajectory is
sampled at ``RATE_HZ`` and the lines of sight from it (the camera sits 0.17 m ahead of the
vehicle's centre: left out) to the POI's subject are cast in the scenario's world
(:class:`longtake.sim.world.visibility.SightLines`). Each run of samples where under half the
subject is in view is one warning line naming the leg, the POI, the geom in the way and the
span; ``metrics.json`` ``plan.occlusions`` lists them. The plan is written all the same: a
hidden subject is a shot to reconsider, not a danger.
"""
from __future__ import annotations

import numpy as np

from longtake.errors import leg_label
from longtake.planning.flight_plan import AngleMode

__all__ = ["RATE_HZ", "plan_occlusions"]

RATE_HZ = 20.0


def _leg_poi(w) -> str | None:
    for b in (w.heading, w.elevation):
        if b is not None and b.mode is AngleMode.POI:
            return b.poi
    return None


def plan_occlusions(scn, trajectory, model) -> tuple[list[dict], list[str]]:
    """(spans, lines): per blocked span ``{"leg", "poi", "t0_s", "t1_s", "geom"}`` (leg counted
    from 1) and its warning line. ``model``: the scenario's world compiled."""
    from longtake.scenario_world import scenario_sight_lines
    from longtake.sim.world.visibility import BLOCKED_BELOW, occluded_spans

    sight = None
    names = [w.name for w in scn.plan.waypoints]
    t_all = np.arange(0.0, trajectory.duration, 1.0 / RATE_HZ)
    seg = np.asarray(trajectory.segment_index(t_all), dtype=int)
    spans, lines = [], []
    for i, w in enumerate(scn.plan.waypoints[1:]):
        poi = _leg_poi(w)
        if poi is None or poi not in scn.plan.pois:
            continue
        t = t_all[seg == i]
        if t.size == 0:
            continue
        sight = sight or scenario_sight_lines(scn, model)
        P = np.asarray(trajectory.evaluate(t), dtype=float)
        frac_geom = [sight.visible_fraction(p, poi) for p in P]
        frac = np.array([f for f, _ in frac_geom])
        for t0, t1 in occluded_spans(t, frac < BLOCKED_BELOW):
            k = int(np.searchsorted(t, t0))
            g = frac_geom[k][1]
            gname = model.geom(g).name if g >= 0 else None
            spans.append({"leg": i + 1, "poi": poi, "t0_s": t0, "t1_s": t1, "geom": gname})
            lines.append(f"{leg_label(i, names)}: the line of sight to {poi!r} is blocked by {gname!r} from "
                         f"t = {t0:.2f} s to {t1:.2f} s")
    return spans, lines
