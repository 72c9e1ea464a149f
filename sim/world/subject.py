"""The subject at a point of interest: a figure whose head is the POI, on a plinth if need be.

The figure is built from primitives (two legs, a torso, two arms: capsules; a head: a sphere)
for a standing adult of ``FIGURE_HEIGHT_M`` x ``scale``, the head's centre at
``HEAD_HEIGHT_M`` x ``scale`` above its feet. The head is put at the POI: where the POI is higher
than that, the figure stands on a stone plinth (a statue on its pedestal; a person on a stage);
where it is lower, the figure is scaled down to fit (a child, a small statue). It faces the
world's origin (the scenarios start near it).

Geoms (other code finds the subject by these names, see :func:`subject_geom_names`):
``subject_<poi>_head``, ``_torso``, ``_leg_l``, ``_leg_r``, ``_arm_l``, ``_arm_r``, and
``plinth_<poi>``; all are solid (the vehicle can hit them; the plan's clearance counts them).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["SUBJECT_MODELS", "FIGURE_HEIGHT_M", "HEAD_HEIGHT_M", "HEAD_RADIUS_M", "SubjectSpec", "add_subject",
           "subject_geom_prefix", "subject_geom_names", "subject_points", "plinth_geom_name"]

#: the figures a subject can be: model -> materials of (head, torso, legs, arms)
SUBJECT_MODELS = {
    "statue": ("stone", "stone", "stone", "stone"),
    "person": ("skin", "cloth", "trousers", "cloth"),
}
FIGURE_HEIGHT_M = 1.75   # a standing adult [m]
HEAD_HEIGHT_M = 1.62     # the head's centre above the feet [m]
HEAD_RADIUS_M = 0.11
PARTS = ("head", "torso", "leg_l", "leg_r", "arm_l", "arm_r")


@dataclass(frozen=True)
class SubjectSpec:
    """What stands at a POI. model: one of :data:`SUBJECT_MODELS`; scale: the figure's size
    against a 1.75 m adult (> 0, at most 20)."""

    model: str = "statue"
    scale: float = 1.0

    def __post_init__(self) -> None:
        if self.model not in SUBJECT_MODELS:
            raise ValueError(f"subject model must be one of {', '.join(SUBJECT_MODELS)}, got {self.model!r}")
        if not (math.isfinite(self.scale) and 0.0 < self.scale <= 20.0):
            raise ValueError(f"subject scale must be in (0, 20], got {self.scale!r}")


def subject_geom_prefix(poi: str) -> str:
    """The prefix of the names of the subject's figure geoms at POI ``poi``."""
    return f"subject_{poi}_"


def plinth_geom_name(poi: str) -> str:
    return f"plinth_{poi}"


def subject_geom_names(poi: str) -> tuple[str, ...]:
    """The names of the figure's geoms at POI ``poi`` (not the plinth)."""
    return tuple(subject_geom_prefix(poi) + p for p in PARTS)


def _frame(poi_pos: np.ndarray, spec: SubjectSpec):
    """(scale, feet position (3,), forward (2,), left (2,)) of the figure at ``poi_pos``."""
    p = np.asarray(poi_pos, dtype=float)
    s = float(spec.scale)
    if p[2] < HEAD_HEIGHT_M * s:
        s = max(p[2], 0.05) / HEAD_HEIGHT_M
    feet = np.array([p[0], p[1], p[2] - HEAD_HEIGHT_M * s])
    to_origin = -p[:2]
    n = float(np.hypot(*to_origin))
    fwd = to_origin / n if n > 1e-9 else np.array([1.0, 0.0])
    left = np.array([-fwd[1], fwd[0]])
    return s, feet, fwd, left


def subject_points(poi_pos, spec: SubjectSpec = SubjectSpec()) -> np.ndarray:
    """(5, 3) points of the figure a line of sight aims at [m]: head, chest, belly, knees."""
    s, feet, fwd, left = _frame(poi_pos, spec)
    up = np.array([0.0, 0.0, 1.0])
    pts = [feet + HEAD_HEIGHT_M * s * up, feet + 1.30 * s * up, feet + 1.00 * s * up,
           feet + 0.50 * s * up + np.r_[0.1 * s * left, 0.0], feet + 0.50 * s * up - np.r_[0.1 * s * left, 0.0]]
    return np.array(pts)


def add_subject(world: mujoco.MjsBody, poi: str, poi_pos, spec: SubjectSpec = SubjectSpec(),
                dressing: bool = True) -> None:
    """Add the figure (and its plinth) at ``poi_pos`` to ``world`` (the world body of an MjSpec).

    dressing: False (the plain world has no stone texture) paints the figure in flat grey.
    """
    from .build import rounded as r

    s, feet, fwd, left = _frame(poi_pos, spec)
    head_m, torso_m, legs_m, arms_m = SUBJECT_MODELS[spec.model] if dressing else ("post",) * 4
    plinth_m = "stone" if dressing else "post"
    prefix = subject_geom_prefix(poi)
    cap, sph = mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_SPHERE

    def at(side: float, height: float) -> np.ndarray:
        return feet + np.r_[side * s * left, height * s]

    def limb(name, a, b, radius, material):
        world.add_geom(name=prefix + name, type=cap, size=[r(radius * s)[0], 0, 0],
                       fromto=[*r(a), *r(b)], material=material)

    world.add_geom(name=prefix + "head", type=sph, size=[r(HEAD_RADIUS_M * s)[0], 0, 0],
                   pos=r(feet + np.r_[0.0, 0.0, HEAD_HEIGHT_M * s]), material=head_m)
    limb("torso", at(0.0, 0.98), at(0.0, 1.34), 0.17, torso_m)
    limb("leg_l", at(0.10, 0.08), at(0.10, 0.82), 0.075, legs_m)
    limb("leg_r", at(-0.10, 0.08), at(-0.10, 0.82), 0.075, legs_m)
    limb("arm_l", at(0.25, 1.40), at(0.30, 0.88), 0.05, arms_m)
    limb("arm_r", at(-0.25, 1.40), at(-0.30, 0.88), 0.05, arms_m)
    if feet[2] > 0.01:
        half = r([0.5 * max(s, 1.0), 0.5 * max(s, 1.0), feet[2] / 2])
        g = world.add_geom(name=plinth_geom_name(poi), type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
                           pos=r([feet[0], feet[1], feet[2] / 2]), material=plinth_m)
        g.alt.type = mujoco.mjtOrientation.mjORIENTATION_EULER
        g.alt.euler = [0.0, 0.0, r(math.atan2(fwd[1], fwd[0]))[0]]
