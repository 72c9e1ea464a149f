"""The vehicle's clearance above the ground: the lowest point of its collision hull, pose by pose.

Any contact of a vehicle geom stops a flight (:meth:`~longtake.sim.vehicle.Vehicle.check`), so a
contact says only that a flight crashed, not how close a flight that did not came. That is the
height of the collision hull's lowest point above the ground plane, which for a convex geom is
its support function in -z and needs only the pose: with the geom's centre ``c`` and the third
row ``n = R_world_geom[2, :]`` of its orientation (the world z axis in the geom's frame),

- box of half sizes ``h``: ``c_z - sum_j |n_j| h_j``
- sphere of radius ``r``: ``c_z - r``
- capsule (radius ``r``, half length ``l`` along its z): ``c_z - |n_2| l - r``
- cylinder (the same): ``c_z - |n_2| l - r sqrt(1 - n_2^2)``
- ellipsoid of semi-axes ``h``: ``c_z - sqrt(sum_j (n_j h_j)^2)``

with ``c = p + R_world_body c_body`` and ``R_world_geom = R_world_body R_body_geom``: only the
third row of ``R_world_body`` enters, so a whole flight record is scored in a few array
operations after the flight (no work in the loop). :func:`vehicle_hull` reads the vehicle's
collision geoms (``contype`` or ``conaffinity`` set, in the vehicle's rigid subtree) and their
poses in its body frame from the model; ``tests/test_clearance.py`` holds the formulas to MuJoCo's
own ``mj_geomDistance`` between the hull and the ground.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["GROUND_GEOM", "VehicleHull", "vehicle_hull", "ground_height", "hull_lowest_z", "lowest_of_record"]

#: the ground plane's geom in the scene (models/scene.xml) and the worlds built from it
GROUND_GEOM = "ground"

_BOX, _SPHERE, _CAPSULE, _CYLINDER, _ELLIPSOID = (int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_SPHERE),
                                                 int(mujoco.mjtGeom.mjGEOM_CAPSULE),
                                                 int(mujoco.mjtGeom.mjGEOM_CYLINDER),
                                                 int(mujoco.mjtGeom.mjGEOM_ELLIPSOID))
_SUPPORTED = {_BOX: "box", _SPHERE: "sphere", _CAPSULE: "capsule", _CYLINDER: "cylinder",
              _ELLIPSOID: "ellipsoid"}


@dataclass(frozen=True)
class VehicleHull:
    """The vehicle's collision geoms in its body frame (G of them).

    names: the geoms' names; types (G,): MuJoCo geom types; size (G, 3): MuJoCo's geom sizes [m]
    (half sizes, radius and half length); pos_body (G, 3): centres in the body frame [m];
    R_body_geom (G, 3, 3): orientations in the body frame.
    """

    names: tuple[str, ...]
    types: np.ndarray
    size: np.ndarray
    pos_body: np.ndarray
    R_body_geom: np.ndarray

    def __post_init__(self) -> None:
        g = len(self.names)
        if g == 0:
            raise ValueError("VehicleHull needs at least one collision geom")
        shapes = {"types": (g,), "size": (g, 3), "pos_body": (g, 3), "R_body_geom": (g, 3, 3)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"VehicleHull.{name} must have the shape {shape}, got {np.shape(getattr(self, name))}")
        bad = [n for n, t in zip(self.names, self.types) if int(t) not in _SUPPORTED]
        if bad:
            raise ValueError(f"VehicleHull: collision geoms {bad} are of a type without a closed-form lowest point "
                             f"(supported: {', '.join(_SUPPORTED.values())})")


def vehicle_hull(model: mujoco.MjModel, body: str | int) -> VehicleHull:
    """The collision geoms of the rigid subtree of ``body`` (a free body), posed in its frame.

    Raises:
        ValueError: the subtree has a joint of its own (it is not rigid), no collision geom, or
            one of a type other than box, sphere, capsule, cylinder or ellipsoid.
    """
    bid = model.body(body).id
    bodies = [b for b in range(model.nbody) if model.body_rootid[b] == model.body_rootid[bid] and _under(model, b, bid)]
    if any(model.body_jntnum[b] for b in bodies if b != bid):
        raise ValueError(f"body {model.body(bid).name!r}: a joint inside its subtree (not a rigid hull)")
    geoms = [g for g in range(model.ngeom)
             if model.geom_bodyid[g] in bodies and (model.geom_contype[g] or model.geom_conaffinity[g])]
    if not geoms:
        raise ValueError(f"body {model.body(bid).name!r} has no collision geom")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    R_b = data.xmat[bid].reshape(3, 3)
    pos = np.array([R_b.T @ (data.geom_xpos[g] - data.xpos[bid]) for g in geoms])
    rot = np.array([R_b.T @ data.geom_xmat[g].reshape(3, 3) for g in geoms])
    names = tuple(model.geom(g).name or f"geom {g}" for g in geoms)
    return VehicleHull(names, np.array([int(model.geom_type[g]) for g in geoms]),
                       np.array([model.geom_size[g] for g in geoms], dtype=float), pos, rot)


def _under(model: mujoco.MjModel, b: int, root: int) -> bool:
    while b != root and b != 0:
        b = int(model.body_parentid[b])
    return b == root


def ground_height(model: mujoco.MjModel, geom: str = GROUND_GEOM) -> float | None:
    """The height [m] of the horizontal ground plane ``geom``, or None where the model has none.

    Raises:
        ValueError: the geom is not a plane facing +z.
    """
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
    if gid < 0:
        return None
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    if model.geom_type[gid] != mujoco.mjtGeom.mjGEOM_PLANE or data.geom_xmat[gid][8] < 1.0 - 1e-12:
        raise ValueError(f"geom {geom!r} is not a horizontal plane facing +z")
    return float(data.geom_xpos[gid][2])


def hull_lowest_z(hull: VehicleHull, position, R_world_body) -> np.ndarray:
    """The height [m] of the hull's lowest point at each pose (see the module docstring).

    Args:
        hull: the vehicle's collision geoms.
        position: (N, 3) or (3,) the body frame's origin, world [m].
        R_world_body: (N, 3, 3) or (3, 3) the body's orientations.

    Returns:
        (N,) or a float: the lowest world z of any collision geom.
    """
    p = np.asarray(position, dtype=float)
    R = np.asarray(R_world_body, dtype=float)
    single = p.ndim == 1
    p, R = p.reshape(-1, 3), R.reshape(-1, 3, 3)
    up = R[:, 2, :]                                          # (N, 3) world z in the body frame
    cz = p[:, 2:3] + up @ hull.pos_body.T                    # (N, G) the geoms' centres' heights
    n = np.einsum("nj,gjk->ngk", up, hull.R_body_geom)       # (N, G, 3) world z in each geom's frame
    s, t = hull.size, hull.types
    drop = np.empty_like(cz)                                 # (N, G) centre minus lowest point
    for code in np.unique(t):
        k = t == code
        nk, sk = n[:, k, :], s[k]
        if code == _BOX:
            drop[:, k] = np.einsum("ngj,gj->ng", np.abs(nk), sk)
        elif code == _SPHERE:
            drop[:, k] = sk[:, 0]
        elif code == _CAPSULE:
            drop[:, k] = np.abs(nk[:, :, 2]) * sk[:, 1] + sk[:, 0]
        elif code == _CYLINDER:
            n2 = np.minimum(np.abs(nk[:, :, 2]), 1.0)
            drop[:, k] = n2 * sk[:, 1] + sk[:, 0] * np.sqrt(1.0 - n2 * n2)
        else:  # ellipsoid (VehicleHull admits no other type)
            drop[:, k] = np.sqrt(np.einsum("ngj,gj->ng", nk * nk, sk * sk))
    z = np.min(cz - drop, axis=1)
    return float(z[0]) if single else z


def lowest_of_record(hull: VehicleHull, position, R_world_body) -> tuple[float, int]:
    """The hull's lowest height over a record [m] and its row (``math.nan, -1`` for no row)."""
    z = hull_lowest_z(hull, np.asarray(position).reshape(-1, 3), np.asarray(R_world_body).reshape(-1, 3, 3))
    if z.size == 0:
        return math.nan, -1
    i = int(np.argmin(z))
    return float(z[i]), i
