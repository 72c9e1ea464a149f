"""The world around the vehicle: textured ground, sky, seeded buildings, POI markers, drag.

Built with MuJoCo's model-editing API (``mujoco.MjSpec``): ``models/scene.xml`` (which includes
the vehicle, ``models/bebop2.xml``, and holds the world's look: sky, ground and facade textures,
materials, sun, haze) is loaded, its standalone landmarks are removed, the ground is sized, and
the seeded buildings, the POI markers on their posts, the drag reference site and the three drag
actuators are added as spec elements before compiling. Values are rounded to 6 significant
digits, as the MJCF text that built the world before did, so a seed gives the very same world.

Rendering-speed defaults (docs/design.md; the speed-up is in bench/README.md): no shadows, no
multisampling, no reflections; ``quality=True`` turns them on.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

__all__ = ["MODELS_DIR", "VEHICLE_XML", "SCENE_XML", "SCENE_LANDMARKS", "DRAG_ACTUATORS", "world_spec",
           "build_world", "poi_geom_name"]

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
VEHICLE_XML = MODELS_DIR / "bebop2.xml"
SCENE_XML = MODELS_DIR / "scene.xml"
#: the standalone scene's own geoms, not part of a scenario world
SCENE_LANDMARKS = ("building_0", "building_1", "poi_marker")

EXTENT = 20.0            # model extent [m] (MuJoCo scales znear/zfar and the free camera by it)
ZNEAR = 0.05             # near clipping distance [m]
POI_RADIUS = 0.5         # POI marker sphere radius [m]
POST_RADIUS = 0.05       # POI post radius [m]
DRAG_ACTUATORS = ("drag_x", "drag_y", "drag_z")


def poi_geom_name(name: str) -> str:
    """Name of the marker sphere geom of point of interest ``name``."""
    return f"poi_{name}"


def _r(x) -> list[float]:
    """Rounded to 6 significant digits (the precision the world always had)."""
    return [float(f"{float(v):.6g}") for v in np.atleast_1d(x)]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Horizontal (x, y) distance from point ``p`` to segment ``a``-``b``."""
    p, a, b = p[:2], a[:2], b[:2]
    ab = b - a
    L2 = float(ab @ ab)
    s = 0.0 if L2 == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / L2))
    return float(np.linalg.norm(p - (a + s * ab)))


def _keep_clear_distance(p: np.ndarray, keep_clear) -> float:
    d = np.inf
    for item in keep_clear:
        arr = np.asarray(item, dtype=float)
        if arr.ndim == 1:
            d = min(d, _segment_distance(p, arr, arr))
        else:
            for a, b in zip(arr[:-1], arr[1:]):
                d = min(d, _segment_distance(p, a, b))
    return d


def _buildings(rng: np.random.Generator, n_buildings: int, ground_size: float, clear: list, clearance: float):
    """Seeded boxes (half sizes, centre, yaw [rad], material) kept clear of the flight region."""
    out, tries = [], 0
    while len(out) < n_buildings and tries < 50 * n_buildings:
        tries += 1
        c = rng.uniform(-0.8 * ground_size, 0.8 * ground_size, size=2)
        half = rng.uniform([2.0, 2.0, 3.0], [6.0, 6.0, 15.0])
        centre = np.array([c[0], c[1], half[2]])
        if clear and _keep_clear_distance(centre, clear) < clearance + float(np.hypot(half[0], half[1])):
            continue
        yaw = rng.uniform(0, np.pi)
        mat = "building" if rng.random() < 0.7 else "building_b"
        out.append((half, centre, yaw, mat))
    return out


def _add_drag_actuators(spec: mujoco.MjSpec) -> None:
    """Three Cartesian actuators on the vehicle's IMU site (at the centre of mass) along the world
    axes (``refsite`` fixed in the world), with affine bias: force = c ctrl - c v_axis. With
    ``c = m lambda`` and ``ctrl = v_wind`` this is the first-order drag ``-m lambda (v - v_wind)``,
    evaluated by MuJoCo at every physics step. :class:`~longtake.sim.vehicle.Vehicle` sets ``c``
    from its parameters; here it is 0 (no drag until a Vehicle configures it)."""
    for i, name in enumerate(DRAG_ACTUATORS):
        gear = [0.0] * 6
        gear[i] = 1.0
        spec.add_actuator(name=name, trntype=mujoco.mjtTrn.mjTRN_SITE, target="imu", refsite="drag_ref",
                          gear=gear, gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[0.0] * 10,
                          biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0.0] * 10,
                          ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE)


def world_spec(pois: dict[str, np.ndarray] | None = None, *, quality: bool = False,
               ground_size: float = 150.0, seed: int = 0, n_buildings: int = 24,
               keep_clear=None, clearance: float = 6.0, scene_xml: Path | str = SCENE_XML) -> mujoco.MjSpec:
    """The world as an editable ``MjSpec`` (:func:`build_world` compiles it).

    Args:
        pois: points of interest, name -> world position (3,) [m]: each gets a magenta sphere
            (geom ``poi_<name>``, radius 0.5 m, no contact) on a thin grey post down to the ground.
        quality: shadows (4096), 4x multisampling and ground reflectance when True.
        ground_size: half side of the square ground [m].
        seed: seed of the building placement (numpy Generator).
        n_buildings: number of boxes ("buildings") placed at random in the ground area.
        keep_clear: points (3,) or polylines (K, 3) [m] that buildings keep ``clearance`` [m]
            away from horizontally (e.g. the planned path and the POIs); POIs are always kept clear.
        clearance: horizontal clearance of buildings from ``keep_clear`` and POIs [m].
        scene_xml: the scene file the world starts from (it includes the vehicle).

    Raises:
        ValueError: a POI that is not a finite position (3,), or ground_size <= 0.
    """
    pois = {} if pois is None else {k: np.asarray(v, dtype=float) for k, v in pois.items()}
    for k, v in pois.items():
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ValueError(f"POI {k!r} must be a finite position (3,) [m], got {v!r}")
    if ground_size <= 0:
        raise ValueError(f"ground_size must be > 0 [m], got {ground_size!r}")
    clear = list(keep_clear or []) + list(pois.values())
    rng = np.random.default_rng(seed)

    spec = mujoco.MjSpec.from_file(str(scene_xml))
    spec.modelname = "longtake_world"
    for name in SCENE_LANDMARKS:
        spec.delete(spec.geom(name))
    spec.stat.center = [0.0, 0.0, 2.0]
    spec.stat.extent = EXTENT
    spec.visual.quality.shadowsize = 4096 if quality else 0
    spec.visual.quality.offsamples = 4 if quality else 0
    spec.visual.map.znear = _r(ZNEAR / EXTENT)[0]
    spec.visual.map.zfar = _r(4 * ground_size / EXTENT)[0]
    ground = spec.material("ground")
    ground.texrepeat = _r([ground_size / 2, ground_size / 2])
    ground.reflectance = 0.15 if quality else 0.0
    spec.light("sun").castshadow = bool(quality)
    spec.geom("ground").size = [*_r([ground_size, ground_size]), 0.1]

    world = spec.worldbody
    for i, (half, centre, yaw, mat) in enumerate(_buildings(rng, n_buildings, ground_size, clear, clearance)):
        g = world.add_geom(name=f"building_{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=_r(half), pos=_r(centre),
                           material=mat)
        g.alt.type = mujoco.mjtOrientation.mjORIENTATION_EULER   # resolved at compile, as MJCF euler is
        g.alt.euler = [0.0, 0.0, _r(yaw)[0]]
    for name, p in pois.items():
        world.add_geom(name=poi_geom_name(name), type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[POI_RADIUS, 0, 0],
                       pos=_r(p), material="poi", contype=0, conaffinity=0)
        if p[2] > POI_RADIUS:
            h = _r((p[2] - POI_RADIUS) / 2.0)[0]
            world.add_geom(name=f"post_{name}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[POST_RADIUS, h, 0],
                           pos=[*_r(p[:2]), h], material="post", contype=0, conaffinity=0)
    world.add_site(name="drag_ref", pos=[0.0, 0.0, 0.0], group=5)
    _add_drag_actuators(spec)
    return spec


def build_world(pois: dict[str, np.ndarray] | None = None, *, quality: bool = False,
                ground_size: float = 150.0, seed: int = 0, n_buildings: int = 24,
                keep_clear=None, clearance: float = 6.0) -> mujoco.MjModel:
    """Compile the world (see :func:`world_spec` for the arguments) into an ``MjModel``."""
    return world_spec(pois, quality=quality, ground_size=ground_size, seed=seed, n_buildings=n_buildings,
                      keep_clear=keep_clear, clearance=clearance).compile()
