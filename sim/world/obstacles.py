"""Clearance of points to the world's solid geoms: MuJoCo's own distance query, point by point.

A probe, a sphere of radius ``PROBE_RADIUS_M`` that touches nothing (``contype = conaffinity =
0``), is added to the world's spec (:func:`obstacle_model`); to measure the clearance of a point
``p`` the probe's pose in ``MjData`` is set to ``p`` (``geom_xpos``: no kinematics needed) and
``mujoco.mj_geomDistance`` gives the signed distance from the probe to each candidate obstacle
(negative inside it: penetration), surface to surface, to which the probe's radius is added back. That is exact
for boxes, spheres, capsules, cylinders and ellipsoids (MuJoCo's closed forms) and for meshes
to MuJoCo's convex hull of the mesh (what the vehicle collides with).

The obstacles are the world body's geoms that collide (``contype`` or ``conaffinity`` set),
except planes and height fields: the ground is the ground check's (``sim/clearance.py``). A
broad phase keeps the queries few: a geom is queried at a point only when its bounding sphere
(``geom_rbound``) is nearer than the best distance found so far there, in order of that lower
bound.

Between samples the distance, a 1-Lipschitz function of the point, can be lower than at the
samples by at most half the spacing: :func:`clearance_of_path` says the spacing it used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["PROBE_NAME", "PROBE_RADIUS_M", "Obstacles", "obstacle_model", "obstacles", "point_clearance",
           "Clearance", "clearance_of_points", "nearest_per_group", "vehicle_radius"]

PROBE_NAME = "clearance_probe"
PROBE_RADIUS_M = 1e-3


@dataclass(frozen=True)
class Obstacles:
    """A model with the probe and the ids of its obstacle geoms (G of them), their centres (G, 3)
    [m] and bounding radii (G,) [m]."""

    model: mujoco.MjModel
    data: mujoco.MjData
    probe: int
    ids: np.ndarray
    centres: np.ndarray
    rbound: np.ndarray

    def name(self, geom: int) -> str:
        return self.model.geom(int(geom)).name or f"geom {int(geom)}"


def obstacle_model(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Compile ``spec`` (not changed) with the probe added to the world body."""
    spec = spec.copy()
    spec.worldbody.add_geom(name=PROBE_NAME, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[PROBE_RADIUS_M, 0, 0],
                            contype=0, conaffinity=0, group=5)
    return spec.compile()


def obstacles(model: mujoco.MjModel) -> Obstacles:
    """The obstacles of a model made by :func:`obstacle_model`."""
    probe = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, PROBE_NAME)
    if probe < 0:
        raise ValueError(f"the model has no geom {PROBE_NAME!r}: build it with obstacle_model()")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    skip = {int(mujoco.mjtGeom.mjGEOM_PLANE), int(mujoco.mjtGeom.mjGEOM_HFIELD)}
    ids = np.array([g for g in range(model.ngeom) if g != probe and model.geom_bodyid[g] == 0
                    and (model.geom_contype[g] or model.geom_conaffinity[g]) and int(model.geom_type[g]) not in skip],
                   dtype=int)
    return Obstacles(model, data, probe, ids, data.geom_xpos[ids].copy(), model.geom_rbound[ids].copy())


def point_clearance(obs: Obstacles, p, geom: int, distmax: float = 1e4) -> float:
    """Signed distance [m] from point ``p`` (3,) to geom ``geom`` (negative inside; ``distmax``
    where farther)."""
    d = obs.data
    d.geom_xpos[obs.probe] = p
    d.geom_xmat[obs.probe] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    # surface to surface: the probe's centre is its radius farther
    return float(mujoco.mj_geomDistance(obs.model, d, obs.probe, int(geom), distmax, None)) + PROBE_RADIUS_M


@dataclass(frozen=True)
class Clearance:
    """Per point (N of them): the signed distance to the nearest obstacle [m] (inf where the world
    has none) and that obstacle's geom id (-1 where none)."""

    distance: np.ndarray
    geom: np.ndarray


def clearance_of_points(obs: Obstacles, points) -> Clearance:
    """The clearance of each point (N, 3) [m] to the nearest obstacle (see the module docstring)."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    n = len(P)
    dist = np.full(n, math.inf)
    geom = np.full(n, -1, dtype=int)
    if n == 0 or obs.ids.size == 0:
        return Clearance(dist, geom)
    # lower bounds (N, G): the distance to each bounding sphere
    lb = np.linalg.norm(P[:, None, :] - obs.centres[None, :, :], axis=2) - obs.rbound[None, :]
    order = np.argsort(lb, axis=1)
    for i in range(n):
        best, arg = math.inf, -1
        for j in order[i]:
            if lb[i, j] >= best:
                break
            dj = point_clearance(obs, P[i], obs.ids[j], distmax=min(best, 1e4))
            if dj < best:
                best, arg = dj, int(obs.ids[j])
        dist[i], geom[i] = best, arg
    return Clearance(dist, geom)


def nearest_per_group(obs: Obstacles, points, groups) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each group of points (``groups`` (N,) ints 0..K-1): the least clearance [m] of its
    points, the point's index and the geom (inf, -1, -1 for an empty group or no obstacle).

    The same minima as :func:`clearance_of_points`, with fewer queries: the points are visited in
    the order of their lower bound, and a point whose lower bound is not below its group's best
    so far is not queried at all.
    """
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    groups = np.asarray(groups, dtype=int).reshape(-1)
    k = int(groups.max()) + 1 if groups.size else 0
    best = np.full(k, math.inf)
    where = np.full(k, -1, dtype=int)
    geom = np.full(k, -1, dtype=int)
    if P.size == 0 or obs.ids.size == 0:
        return best, where, geom
    lb = np.linalg.norm(P[:, None, :] - obs.centres[None, :, :], axis=2) - obs.rbound[None, :]
    for i in np.argsort(lb.min(axis=1), kind="stable"):
        gi = groups[i]
        row = lb[i]
        for j in np.argsort(row):
            if row[j] >= best[gi]:
                break
            dj = point_clearance(obs, P[i], obs.ids[j], distmax=min(best[gi], 1e4))
            if dj < best[gi]:
                best[gi], where[gi], geom[gi] = dj, int(i), int(obs.ids[j])
    return best, where, geom


def vehicle_radius(model: mujoco.MjModel, body: str = "bebop2") -> float:
    """The radius [m] of the sphere about the body's origin that holds all its collision geoms."""
    from ..clearance import vehicle_hull

    hull = vehicle_hull(model, body)
    ids = [model.geom(n).id for n in hull.names]
    return float(max(np.linalg.norm(hull.pos_body[k]) + model.geom_rbound[g] for k, g in enumerate(ids)))
