"""A plan that knows the scene: the clearance of the planned trajectory to the world's geoms.

``plan`` (and ``run``, which plans first) samples the planned trajectory every
``SPACING_M`` of path at most and measures, with MuJoCo's distance query
(:mod:`longtake.sim.world.obstacles`), each sample's signed distance to the nearest solid geom
of the scenario's world (buildings, roofs, trees, benches, lamps, the subjects and their
plinths, the site's meshes; not the ground, which the ground check keeps). A plan whose
clearance anywhere falls below ``limits.clearance_m`` (default: the vehicle's radius, 0.27 m
for the Bebop 2's collision box, plus ``CLEARANCE_MARGIN_M``) is refused naming the leg, the geom
and the distance; ``--allow-violations`` writes it with the same line as a warning. Between
samples the distance can be at most ``SPACING_M / 2`` lower (it is 1-Lipschitz in the point).

``check`` (before planning) refuses a waypoint closer than the limit to a geom, and a corridor
that a geom blocks: a point of the straight leg whose signed distance is below
``clearance_m - corridor``; as the trajectory passes within ``corridor`` of every point of the
leg's segment, and the distance changes by at most the distance moved, every plan of that leg
comes closer than the limit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from longtake.errors import ScenarioError, leg_label
from longtake.planning.flight_plan import PlanError

__all__ = ["CLEARANCE_MARGIN_M", "SPACING_M", "PlanClearance", "scene_obstacles", "clearance_limit",
           "plan_clearance", "check_scene"]

#: the default clearance beyond the vehicle's radius [m] (gusts, tracking error, a margin)
CLEARANCE_MARGIN_M = 0.5
#: the largest path length between two clearance samples [m]
SPACING_M = 0.1


def scene_obstacles(scn):
    """The obstacles of the scenario's world (``longtake.sim.world.obstacles``)."""
    from longtake.scenario_world import scenario_world_spec
    from longtake.sim.world.obstacles import obstacle_model, obstacles

    return obstacles(obstacle_model(scenario_world_spec(scn, quality=False, markers=False)))


def clearance_limit(scn, obs) -> float:
    """``limits.clearance_m``, or the vehicle's radius plus ``CLEARANCE_MARGIN_M`` [m]."""
    from longtake.sim.world.obstacles import vehicle_radius

    lim = scn.plan.limits.clearance_m
    return float(lim) if lim is not None else vehicle_radius(obs.model) + CLEARANCE_MARGIN_M


@dataclass(frozen=True)
class PlanClearance:
    """The planned trajectory's clearance: ``limit_m``; ``min_m`` and where (``t_s``, ``leg``
    0-based, ``geom``, ``position``); per leg its minimum and geom (``legs``); the sample spacing
    ``spacing_m``; and a line per leg below the limit (``violations``)."""

    limit_m: float
    min_m: float
    t_s: float | None
    leg: int | None
    geom: str | None
    position: tuple[float, float, float] | None
    spacing_m: float
    legs: list = field(default_factory=list)
    violations: tuple[str, ...] = ()
    first_violation: tuple[int, str] | None = None   # (leg 0-based, what), the line without its leg

    def metrics(self) -> dict:
        """metrics.json's ``plan.clearance`` object."""
        return {"limit_m": self.limit_m, "min_m": None if math.isinf(self.min_m) else self.min_m, "t_s": self.t_s,
                "leg": None if self.leg is None else self.leg + 1, "geom": self.geom,
                "position": None if self.position is None else list(self.position), "spacing_m": self.spacing_m,
                "legs": self.legs}


def _samples(trajectory, spacing_m: float) -> np.ndarray:
    """Times [s] at most ``spacing_m`` of path apart (from each segment's exact top speed) and
    every segment's ends."""
    speeds = np.asarray(trajectory.speed_maxima().values, dtype=float)
    ts = []
    t0 = 0.0
    for T, v in zip(np.asarray(trajectory.durations, dtype=float), speeds):
        n = max(2, int(math.ceil(T * max(v, 1e-6) / spacing_m)) + 1)
        ts.append(t0 + np.linspace(0.0, T, n))
        t0 += T
    return np.unique(np.concatenate(ts))


def plan_clearance(scn, trajectory, obs=None) -> PlanClearance:
    """The clearance of ``trajectory`` (the plan of ``scn``) to the scenario's world."""
    from longtake.sim.world.obstacles import nearest_per_group

    obs = scene_obstacles(scn) if obs is None else obs
    limit = clearance_limit(scn, obs)
    t = _samples(trajectory, SPACING_M)
    P = np.asarray(trajectory.evaluate(t), dtype=float)
    seg = np.asarray(trajectory.segment_index(t), dtype=int)
    dist, where, geoms = nearest_per_group(obs, P, seg)
    names = [w.name for w in scn.plan.waypoints]
    legs, lines, first = [], [], None
    for i, (d, j, g) in enumerate(zip(dist, where, geoms)):
        if j < 0:
            legs.append({"leg": i + 1, "min_m": None, "geom": None, "t_s": None})
            continue
        name = obs.name(g)
        legs.append({"leg": i + 1, "min_m": float(d), "geom": name, "t_s": float(t[j])})
        if d < limit:
            how = f"runs {-d:.2f} m deep into" if d < 0 else f"passes {d:.2f} m from"
            what = (f"the trajectory {how} {name!r} at t = {t[j]:.2f} s (position {_fmt(P[j])} m), closer than "
                    f"limits.clearance_m = {limit:.2f} m")
            first = first or (i, what)
            lines.append(f"{leg_label(i, names)}: {what}")
    if not np.any(where >= 0):
        return PlanClearance(limit, math.inf, None, None, None, None, SPACING_M, legs, tuple(lines), first)
    i = int(np.argmin(dist))
    j = int(where[i])
    return PlanClearance(limit, float(dist[i]), float(t[j]), i, obs.name(geoms[i]),
                         tuple(float(x) for x in P[j]), SPACING_M, legs, tuple(lines), first)


def refuse(report: PlanClearance) -> None:
    """Raise the PlanError of the first leg below the limit (``plan`` without ``--allow-violations``);
    the pipeline names the leg (``leg 2 (W1 -> W2)``) in front."""
    if report.first_violation is not None:
        leg, what = report.first_violation
        raise PlanError(what + "; move the waypoints or the site, or narrow the corridor; --allow-violations "
                        "writes the plan anyway", leg=leg)


def _fmt(p) -> str:
    return "(" + ", ".join(f"{float(x):.2f}" for x in p) + ")"


def check_scene(scn, obs=None) -> None:
    """Refuse (:class:`~longtake.errors.ScenarioError`) a waypoint within the clearance limit of
    a geom, or a corridor a geom blocks (see the module docstring)."""
    from longtake.sim.world.obstacles import clearance_of_points, nearest_per_group

    obs = scene_obstacles(scn) if obs is None else obs
    limit = clearance_limit(scn, obs)
    wps = scn.plan.waypoints
    P = np.array([w.position for w in wps], dtype=float)
    c = clearance_of_points(obs, P)
    for i, d in enumerate(c.distance):
        if d < limit:
            g = obs.name(c.geom[i])
            what = f"inside {g!r} ({-d:.2f} m deep)" if d < 0 else f"{d:.2f} m from {g!r}"
            raise ScenarioError(f"waypoint {wps[i].name} is {what}, closer than limits.clearance_m = {limit:.2f} m",
                                field=f"waypoints[{i}].position")
    names = [w.name for w in wps]
    legs = [i for i in range(1, len(wps)) if wps[i].corridor is not None]
    if not legs:
        return
    Q, group = [], []
    for k, i in enumerate(legs):
        a, b = P[i - 1], P[i]
        n = max(2, int(math.ceil(np.linalg.norm(b - a) / SPACING_M)) + 1)
        Q.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
        group.append(np.full(n, k))
    Q = np.concatenate(Q)
    dist, where, geoms = nearest_per_group(obs, Q, np.concatenate(group))
    for k, i in enumerate(legs):
        corridor = wps[i].corridor
        if where[k] >= 0 and dist[k] < limit - corridor:
            raise ScenarioError(f"{leg_label(i - 1, names)}: its corridor ({corridor:g} m) is blocked by "
                                f"{obs.name(geoms[k])!r}: the leg's line passes {dist[k]:.2f} m from it at "
                                f"{_fmt(Q[where[k]])} m, so every trajectory within the corridor comes closer than "
                                f"limits.clearance_m = {limit:.2f} m", field=f"waypoints[{i}].corridor")
