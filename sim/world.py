"""The world around the vehicle: textured ground, sky, seeded buildings, POI markers.

The scene is assembled as an MJCF string that includes ``models/bebop2.xml`` and compiled
with MuJoCo. Rendering-speed defaults (DESIGN.md, measured: about 10x faster in software
rendering): no shadows, no multisampling, no reflections; ``quality=True`` turns them on.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

__all__ = ["MODELS_DIR", "VEHICLE_XML", "DRAG_ACTUATORS", "world_xml", "build_world", "poi_geom_name"]

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
VEHICLE_XML = MODELS_DIR / "bebop2.xml"

OFFSCREEN_WIDTH = 1920
OFFSCREEN_HEIGHT = 1080
EXTENT = 20.0            # model extent [m] (MuJoCo scales znear/zfar and the free camera by it)
ZNEAR = 0.05             # near clipping distance [m]
POI_RADIUS = 0.5         # POI marker sphere radius [m]
POI_RGBA = "1 0 1 1"     # bright magenta


def poi_geom_name(name: str) -> str:
    """Name of the marker sphere geom of point of interest ``name``."""
    return f"poi_{name}"


def _f(x) -> str:
    return " ".join(f"{float(v):.6g}" for v in np.atleast_1d(x))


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


DRAG_ACTUATORS = ("drag_x", "drag_y", "drag_z")


def _drag_actuators() -> list[str]:
    """Three Cartesian actuators on the vehicle's IMU site (at the centre of mass) along the world
    axes (``refsite`` fixed in the world), with affine bias: force = c ctrl - c v_axis. With
    ``c = m lambda`` and ``ctrl = v_wind`` this is the first-order drag ``-m lambda (v - v_wind)``,
    evaluated by MuJoCo at every physics step. :class:`~longtake.sim.vehicle.Vehicle` sets ``c``
    from its parameters; here it is 0 (no drag until a Vehicle configures it)."""
    out = ['  <actuator>']
    for name, gear in zip(DRAG_ACTUATORS, ("1 0 0 0 0 0", "0 1 0 0 0 0", "0 0 1 0 0 0")):
        out.append(f'    <general name="{name}" site="imu" refsite="drag_ref" gear="{gear}" '
                   'gaintype="fixed" gainprm="0" biastype="affine" biasprm="0 0 0" ctrllimited="false"/>')
    out.append('  </actuator>')
    return out


def world_xml(pois: dict[str, np.ndarray] | None = None, *, quality: bool = False,
              ground_size: float = 150.0, seed: int = 0, n_buildings: int = 24,
              keep_clear=None, clearance: float = 6.0, vehicle_xml: Path | str = VEHICLE_XML) -> str:
    """MJCF text of the world with the vehicle included.

    Args:
        pois: points of interest, name -> world position (3,) [m]: each gets a magenta sphere
            (geom ``poi_<name>``, radius 0.5 m) on a thin grey post down to the ground.
        quality: shadows (4096), 4x multisampling and ground reflectance when True.
        ground_size: half side of the square ground [m].
        seed: seed of the building placement (numpy Generator).
        n_buildings: number of boxes ("buildings") placed at random in the ground area.
        keep_clear: points (3,) or polylines (K, 3) [m] that buildings keep ``clearance`` [m]
            away from horizontally (e.g. the planned path and the POIs); POIs are always kept clear.
        clearance: horizontal clearance of buildings from ``keep_clear`` and POIs [m].
        vehicle_xml: the vehicle MJCF file to include.
    """
    pois = {} if pois is None else {k: np.asarray(v, dtype=float) for k, v in pois.items()}
    for k, v in pois.items():
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ValueError(f"POI {k!r} must be a finite position (3,) [m], got {v!r}")
    if ground_size <= 0:
        raise ValueError(f"ground_size must be > 0 [m], got {ground_size!r}")
    clear = list(keep_clear or []) + list(pois.values())
    rng = np.random.default_rng(seed)

    refl = 0.15 if quality else 0.0
    shadow = 4096 if quality else 0
    samples = 4 if quality else 0
    lines = [
        '<mujoco model="longtake_world">',
        f'  <include file="{Path(vehicle_xml).resolve()}"/>',
        f'  <statistic center="0 0 2" extent="{EXTENT:.6g}"/>',
        '  <visual>',
        f'    <global offwidth="{OFFSCREEN_WIDTH}" offheight="{OFFSCREEN_HEIGHT}" azimuth="-120" elevation="-20"/>',
        f'    <quality shadowsize="{shadow}" offsamples="{samples}"/>',
        f'    <map znear="{ZNEAR / EXTENT:.6g}" zfar="{4 * ground_size / EXTENT:.6g}" haze="0.2"/>',
        '    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0 0 0"/>',
        '    <rgba haze="0.72 0.82 0.95 1"/>',
        '  </visual>',
        '  <asset>',
        '    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.45 0.65 0.95" rgb2="0.95 0.97 1" width="512" height="512"/>',
        '    <texture name="ground" type="2d" builtin="checker" rgb1="0.36 0.52 0.28" rgb2="0.28 0.42 0.22" mark="edge" markrgb="0.75 0.75 0.65" width="512" height="512"/>',
        f'    <material name="ground" texture="ground" texrepeat="{ground_size / 2:.6g} {ground_size / 2:.6g}" reflectance="{refl}"/>',
        '    <texture name="facade" type="2d" builtin="checker" rgb1="0.78 0.74 0.68" rgb2="0.45 0.5 0.58" width="256" height="256"/>',
        '    <material name="building" texture="facade" texrepeat="2 4" texuniform="false" reflectance="0"/>',
        '    <material name="building_b" rgba="0.62 0.36 0.3 1" reflectance="0"/>',
        '    <material name="poi" rgba="' + POI_RGBA + '" emission="0.6" reflectance="0"/>',
        '    <material name="post" rgba="0.55 0.55 0.55 1" reflectance="0"/>',
        '  </asset>',
        '  <worldbody>',
        '    <light name="sun" directional="true" pos="0 0 50" dir="-0.3 -0.4 -1" diffuse="0.6 0.6 0.6" '
        f'castshadow="{"true" if quality else "false"}"/>',
        f'    <geom name="ground" type="plane" size="{ground_size:.6g} {ground_size:.6g} 0.1" material="ground"/>',
    ]
    # Seeded buildings kept away from the flight region and the POIs.
    placed, tries = 0, 0
    while placed < n_buildings and tries < 50 * n_buildings:
        tries += 1
        c = rng.uniform(-0.8 * ground_size, 0.8 * ground_size, size=2)
        half = rng.uniform([2.0, 2.0, 3.0], [6.0, 6.0, 15.0])
        centre = np.array([c[0], c[1], half[2]])
        if clear and _keep_clear_distance(centre, clear) < clearance + float(np.hypot(half[0], half[1])):
            continue
        yaw = rng.uniform(0, np.pi)
        mat = "building" if rng.random() < 0.7 else "building_b"
        lines.append(f'    <geom name="building_{placed}" type="box" size="{_f(half)}" pos="{_f(centre)}" '
                     f'euler="0 0 {yaw:.6g}" material="{mat}"/>')
        placed += 1
    for name, p in pois.items():
        lines.append(f'    <geom name="{poi_geom_name(name)}" type="sphere" size="{POI_RADIUS}" pos="{_f(p)}" '
                     f'material="poi" contype="0" conaffinity="0"/>')
        if p[2] > POI_RADIUS:
            h = (p[2] - POI_RADIUS) / 2.0
            lines.append(f'    <geom name="post_{name}" type="cylinder" size="0.05 {h:.6g}" '
                         f'pos="{p[0]:.6g} {p[1]:.6g} {h:.6g}" material="post" contype="0" conaffinity="0"/>')
    lines.append('    <site name="drag_ref" pos="0 0 0" group="5"/>')
    lines.append('  </worldbody>')
    lines += _drag_actuators()
    lines.append('</mujoco>')
    return "\n".join(lines)


def build_world(pois: dict[str, np.ndarray] | None = None, *, quality: bool = False,
                ground_size: float = 150.0, seed: int = 0, n_buildings: int = 24,
                keep_clear=None, clearance: float = 6.0) -> mujoco.MjModel:
    """Compile the world (see :func:`world_xml` for the arguments) into an ``MjModel``."""
    return mujoco.MjModel.from_xml_string(world_xml(pois, quality=quality, ground_size=ground_size,
                                                    seed=seed, n_buildings=n_buildings,
                                                    keep_clear=keep_clear, clearance=clearance))
