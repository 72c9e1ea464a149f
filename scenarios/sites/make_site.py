"""Writes the site meshes of scenarios/site_flight.yaml (run from anywhere; files land beside it):

- ``hall.obj``: a hall 24 m x 12 m, 9 m high, with a pitched roof (a convex prism), centred on
  its footprint at the origin;
- ``wall.stl``: a garden wall 14 m long, 0.5 m thick, 3 m high (binary STL);
- ``kiosk.glb``: a kiosk 3 m x 3 m x 2.6 m (glTF binary).

Every mesh is convex (MuJoCo collides with a mesh's convex hull, and the plan's clearance is
measured to it). ``.venv/bin/python scenarios/sites/make_site.py`` writes them again.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).resolve().parent


def hall(length=24.0, width=12.0, eaves=7.0, ridge=9.0) -> trimesh.Trimesh:
    x, y = length / 2, width / 2
    v = np.array([[-x, -y, 0], [x, -y, 0], [x, y, 0], [-x, y, 0],
                  [-x, -y, eaves], [x, -y, eaves], [x, y, eaves], [-x, y, eaves],
                  [-x, 0, ridge], [x, 0, ridge]], dtype=float)
    return trimesh.convex.convex_hull(v)


def box(extents, base_z=0.0) -> trimesh.Trimesh:
    b = trimesh.creation.box(extents=extents)
    b.apply_translation([0.0, 0.0, base_z + extents[2] / 2])
    return b


def main() -> None:
    hall().export(HERE / "hall.obj")
    box([14.0, 0.5, 3.0]).export(HERE / "wall.stl")
    box([3.0, 3.0, 2.6]).export(HERE / "kiosk.glb")
    for name in ("hall.obj", "wall.stl", "kiosk.glb"):
        print(HERE / name, (HERE / name).stat().st_size, "bytes")


if __name__ == "__main__":
    main()
