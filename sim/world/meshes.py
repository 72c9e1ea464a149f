"""Site meshes: OBJ, STL, glTF / GLB files read with trimesh, checked, placed and put in the world.

:func:`read_mesh` reads a file into vertices (V, 3) and triangles (F, 3) (a glTF scene's meshes
are concatenated with their node transforms applied: trimesh's ``force="mesh"``) and refuses, in
a :class:`MeshError` that says what is wrong, a missing or unreadable file, a mesh with no
triangles, more than ``MESH_FACES_MAX`` of them, or a vertex that is not finite.
:func:`placed_vertices` scales, turns (x, y, z Euler angles, extrinsic, as MuJoCo's default
``eulerseq``) and moves the vertices into the world; :func:`add_site_mesh` adds them to an
``MjSpec`` as a mesh and a geom at the world's origin (MuJoCo recentres a mesh on its centroid
and moves the geom by as much, so a mesh given in world coordinates lands where it is).

A mesh collides, and measures its clearance (``obstacles``), as MuJoCo's convex hull of it:
a site made of several convex parts is best given as several meshes.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

__all__ = ["MESH_SUFFIXES", "MESH_FACES_MAX", "MeshError", "read_mesh", "placed_vertices", "add_site_mesh"]

MESH_SUFFIXES = (".obj", ".stl", ".gltf", ".glb")
#: the most triangles one site mesh may have (the world's render and contact budget)
MESH_FACES_MAX = 200_000


class MeshError(ValueError):
    """A mesh file that cannot be used (the message says why)."""


def read_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3) [file units], faces (F, 3) ints) of the mesh file ``path``."""
    p = Path(path)
    if p.suffix.lower() not in MESH_SUFFIXES:
        raise MeshError(f"{p.name}: expected a mesh file ({', '.join(MESH_SUFFIXES)}), got {p.suffix or 'no suffix'!r}")
    if not p.is_file():
        raise MeshError(f"{p}: no such file")
    import trimesh

    try:
        mesh = trimesh.load(str(p), force="mesh", process=False)
    except Exception as err:  # trimesh raises many kinds on a bad file
        raise MeshError(f"{p.name}: cannot be read as a mesh ({type(err).__name__}: {err})") from None
    V = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float).reshape(-1, 3)
    F = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(F) == 0 or len(V) < 4:
        raise MeshError(f"{p.name}: the mesh is empty (no triangles)")
    if len(F) > MESH_FACES_MAX:
        raise MeshError(f"{p.name}: {len(F):,} triangles, more than the {MESH_FACES_MAX:,} a site mesh may have; "
                        "decimate it")
    if not np.all(np.isfinite(V)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(V), axis=1))[0])
        raise MeshError(f"{p.name}: vertex {bad} is not finite ({V[bad].tolist()})")
    if F.min() < 0 or F.max() >= len(V):
        raise MeshError(f"{p.name}: a triangle refers to a vertex that does not exist")
    return V, F


def placed_vertices(V: np.ndarray, position, rotation, scale) -> np.ndarray:
    """``position + R (scale * V)`` [m], R from the x, y, z Euler angles ``rotation`` [rad]
    (extrinsic: about the world's x, then y, then z); ``scale`` a number or (3,)."""
    ax, ay, az = (float(a) for a in rotation)
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    R = Rz @ Ry @ Rx
    return np.asarray(position, dtype=float) + (np.asarray(V, dtype=float) * np.asarray(scale, dtype=float)) @ R.T


def add_site_mesh(spec: mujoco.MjSpec, name: str, vertices_world: np.ndarray, faces: np.ndarray,
                  material: str) -> mujoco.MjsGeom:
    """Add the mesh ``name`` (vertices already in the world [m]) and its geom (same name, solid)."""
    mesh = spec.add_mesh(name=name)
    mesh.uservert = np.asarray(vertices_world, dtype=float).ravel()
    mesh.userface = np.asarray(faces, dtype=np.int32).ravel()
    return spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name, material=material)
