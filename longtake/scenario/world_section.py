"""The scenario's ``world:`` section: your own site.

    world:
      ground: {size_m: 150}            # half side of the square lawn [m]
      buildings: seeded                # seeded: the park's buildings, trees, benches, lamps, paths; none: the lawn alone
      meshes:                          # site meshes (OBJ, STL, glTF/GLB), paths relative to the scenario file
        - {file: sites/hall.obj, position: [40, 10, 0], rotation_deg: [0, 0, 30], scale: 1.0, texture: brick}
      subjects:                        # what stands at each POI (default: a statue)
        statue: {model: person, scale: 1.0}      # model: statue | person | none

Every mesh is read and checked when the scenario is (``longtake check``): a missing or
unreadable file, an empty mesh, one with more triangles than ``MESH_FACES_MAX`` or a vertex
that is not finite is one line naming ``world.meshes[i].file``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["WORLD_KEYS", "MESH_KEYS", "SUBJECT_KEYS", "MESH_TEXTURES", "MeshSpec", "WorldSpec", "parse_world"]

WORLD_KEYS = ("ground", "buildings", "meshes", "subjects")
GROUND_KEYS = ("size_m",)
MESH_KEYS = ("file", "position", "rotation_deg", "scale", "texture")
SUBJECT_KEYS = ("model", "scale")
BUILDINGS = ("seeded", "none")
#: the materials a site mesh can wear (sim/world/build.py's): plain colours (a mesh file's texture
#: coordinates are not read, and a texture would be stretched over it)
MESH_TEXTURES = ("plaster", "brick", "roof", "wood", "iron", "leaves")
MESHES_MAX = 64
GROUND_RANGE_M = (10.0, 5000.0)


@dataclass(frozen=True)
class MeshSpec:
    """A site mesh: ``file`` (resolved), ``position`` (3,) [m], ``rotation`` (3,) x, y, z Euler
    angles [rad], ``scale`` (3,), ``texture`` (a world material)."""

    file: Path
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    texture: str = "plaster"


@dataclass(frozen=True)
class WorldSpec:
    """The ``world:`` section. subjects: POI -> (model, scale); a POI not named gets a statue;
    model ``none`` leaves the POI empty."""

    ground_size_m: float = 150.0
    buildings: str = "seeded"
    meshes: tuple[MeshSpec, ...] = ()
    subjects: dict = field(default_factory=dict)


def parse_world(r, node: Any, base_dir: Path, pois: dict) -> WorldSpec:
    """Read the ``world:`` section with the scenario's reader ``r`` (files relative to ``base_dir``)."""
    from longtake.sim.world.meshes import MeshError, read_mesh
    from longtake.sim.world.subject import SUBJECT_MODELS

    if node is None:
        return WorldSpec()
    m = r.mapping(node, "world", WORLD_KEYS)
    kw: dict = {}
    if m.get("ground") is not None:
        g = r.mapping(m["ground"], "world.ground", GROUND_KEYS)
        if "size_m" in g:
            kw["ground_size_m"] = r.number(g["size_m"], "world.ground.size_m", ge=GROUND_RANGE_M[0],
                                           le=GROUND_RANGE_M[1], unit="m")
    if "buildings" in m:
        b = m["buildings"]
        if b not in BUILDINGS:
            raise r.error("world.buildings", f"expected one of {', '.join(BUILDINGS)}, got {b!r}")
        kw["buildings"] = b
    meshes = []
    items = m.get("meshes") or []
    if not isinstance(items, list):
        raise r.error("world.meshes", f"expected a list of meshes ({{file, position, ...}}), got {type(items).__name__}")
    if len(items) > MESHES_MAX:
        raise r.error("world.meshes", f"at most {MESHES_MAX} meshes, got {len(items)}")
    for i, item in enumerate(items):
        path = f"world.meshes[{i}]"
        e = r.mapping(item, path, MESH_KEYS, required=("file",))
        f = Path(r.string(e["file"], f"{path}.file", max_len=1000))
        f = f if f.is_absolute() else base_dir / f
        try:
            read_mesh(f)
        except MeshError as err:
            raise r.error(f"{path}.file", str(err)) from None
        pos = tuple(float(x) for x in r.vec3(e["position"], f"{path}.position", bound=1e5)) if "position" in e \
            else (0.0, 0.0, 0.0)
        rot = tuple(math.radians(float(x)) for x in r.vec3(e["rotation_deg"], f"{path}.rotation_deg", unit="deg",
                                                            bound=3600.0)) if "rotation_deg" in e else (0.0, 0.0, 0.0)
        scale = (1.0, 1.0, 1.0)
        if "scale" in e:
            s = e["scale"]
            vals = ([r.number(x, f"{path}.scale[{k}]", gt=0.0, le=1e4) for k, x in enumerate(s)]
                    if isinstance(s, list) and len(s) == 3 else [r.number(s, f"{path}.scale", gt=0.0, le=1e4)] * 3)
            scale = tuple(float(v) for v in vals)
        tex = e.get("texture", "plaster")
        if tex not in MESH_TEXTURES:
            raise r.error(f"{path}.texture", f"expected one of {', '.join(MESH_TEXTURES)}, got {tex!r}")
        meshes.append(MeshSpec(f, pos, rot, scale, tex))
    kw["meshes"] = tuple(meshes)
    subjects = {}
    if m.get("subjects") is not None:
        subj = r.mapping(m["subjects"], "world.subjects", tuple(pois))
        for name, s in subj.items():
            path = f"world.subjects.{name}"
            e = r.mapping(s, path, SUBJECT_KEYS)
            model = e.get("model", "statue")
            if model not in (*SUBJECT_MODELS, "none"):
                raise r.error(f"{path}.model", f"expected one of {', '.join((*SUBJECT_MODELS, 'none'))}, got {model!r}")
            scale = r.number(e["scale"], f"{path}.scale", gt=0.0, le=20.0) if "scale" in e else 1.0
            subjects[name] = (model, scale)
    kw["subjects"] = subjects
    return WorldSpec(**kw)
