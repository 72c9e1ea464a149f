"""Whether the camera sees the subject: rays from the camera to a few points of the subject.

:class:`SightLines` holds a copy of the world's static geometry (the vehicle moved out of the
way, 1 km below the ground, so that it blocks nothing) and, per POI, the points of its subject
a line of sight aims at (``subject.subject_points``: head, chest, belly, both knees; the POI
alone where it has no subject) and the geoms that are the subject (its figure and its POI
marker: hitting them is seeing the subject). :meth:`SightLines.visible_fraction` casts, with
``mujoco.mj_multiRay`` from the camera's position, one ray per point and counts those that reach
it, or the subject, first: the fraction of the subject in view (0..1). A line of sight counts as
blocked where the fraction is below one half.

Rays see what the camera sees (every visible geom, contact or not: trees, lamps, buildings,
the ground), so a step is scored exactly from the camera's position; no rendering is needed.
:func:`occluded_spans` turns per-step flags into [start, end] spans [s].
"""
from __future__ import annotations

import mujoco
import numpy as np

from .subject import subject_geom_names, subject_points

__all__ = ["BLOCKED_BELOW", "SightLines", "occluded_spans"]

#: a line of sight is blocked where less than this fraction of the subject's points is seen
BLOCKED_BELOW = 0.5
_FAR_M = 1e4


class SightLines:
    """Lines of sight to the subjects of ``pois`` (name -> position (3,) [m]) in ``model``.

    subjects: name -> :class:`~.subject.SubjectSpec` of the POIs that have a subject (others:
    the POI's point alone). The model is the flight's (a copy of its data is made here).
    """

    def __init__(self, model: mujoco.MjModel, pois: dict, subjects: dict | None = None) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        if model.nq >= 3 and model.njnt and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE:
            self.data.qpos[2] = -1000.0                 # the vehicle out of every line of sight
        mujoco.mj_kinematics(model, self.data)
        subjects = {} if subjects is None else dict(subjects)
        self.names = list(pois)
        self.positions = np.array([np.asarray(pois[n], dtype=float) for n in self.names]).reshape(-1, 3)
        self.points: dict[str, np.ndarray] = {}
        self.own: dict[str, set[int]] = {}
        for n in self.names:
            spec = subjects.get(n)
            self.points[n] = subject_points(pois[n], spec) if spec is not None else np.asarray(pois[n], float)[None]
            ids = set()
            for g in (*subject_geom_names(n), f"poi_{n}"):
                gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g)
                if gid >= 0:
                    ids.add(gid)
            self.own[n] = ids
        self._geomid = np.zeros(8, dtype=np.int32)
        self._dist = np.zeros(8)
        self._groups = np.array([1, 1, 1, 1, 1, 0], dtype=np.uint8)   # group 5: helpers (probe, sites)

    def poi_at(self, p) -> str | None:
        """The name of the POI at position ``p`` (3,) (within 1 mm), or None."""
        if not self.names:
            return None
        d = np.linalg.norm(self.positions - np.asarray(p, dtype=float), axis=1)
        i = int(np.argmin(d))
        return self.names[i] if d[i] < 1e-3 else None

    def visible_fraction(self, cam_pos, poi: str) -> tuple[float, int]:
        """The fraction of ``poi``'s subject points seen from ``cam_pos`` (3,) [m], and the geom
        that blocks the first blocked ray (-1 when none is blocked)."""
        pts = self.points[poi]
        n = len(pts)
        if len(self._geomid) < n:
            self._geomid = np.zeros(n, dtype=np.int32)
            self._dist = np.zeros(n)
        c = np.asarray(cam_pos, dtype=float)
        vec = pts - c
        length = np.linalg.norm(vec, axis=1)
        unit = vec / np.maximum(length, 1e-12)[:, None]
        geomid, dist = self._geomid[:n], self._dist[:n]
        mujoco.mj_multiRay(self.model, self.data, c, unit.ravel(), self._groups, 1, -1, geomid, dist, None, n,
                           float(length.max()) + 1.0)
        own = self.own[poi]
        seen, blocker = 0, -1
        for k in range(n):
            g = int(geomid[k])
            if g < 0 or dist[k] < 0 or dist[k] >= length[k] - 1e-6 or g in own:
                seen += 1
            elif blocker < 0:
                blocker = g
        return seen / n, blocker

    def along(self, cam_pos, poi_rows) -> tuple[np.ndarray, np.ndarray]:
        """Per row (N of them): the visible fraction (NaN where ``poi_rows`` is NaN or names no
        POI) and the blocking geom (-1 where none) from ``cam_pos`` (N, 3)."""
        C = np.asarray(cam_pos, dtype=float).reshape(-1, 3)
        P = np.asarray(poi_rows, dtype=float).reshape(-1, 3)
        frac = np.full(len(C), np.nan)
        geom = np.full(len(C), -1, dtype=int)
        last, name = None, None
        for k in range(len(C)):
            if not np.all(np.isfinite(P[k])):
                continue
            if last is None or not np.array_equal(P[k], last):
                last, name = P[k], self.poi_at(P[k])
            if name is None:
                continue
            frac[k], geom[k] = self.visible_fraction(C[k], name)
        return frac, geom


def occluded_spans(t, blocked) -> list[tuple[float, float]]:
    """The [first, last] times [s] of each run of ``blocked`` rows (``t`` (N,), ``blocked`` (N,) bool)."""
    t = np.asarray(t, dtype=float)
    b = np.asarray(blocked, dtype=bool)
    if not b.any():
        return []
    edges = np.diff(np.r_[0, b.astype(int), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[s]), float(t[e])) for s, e in zip(starts, ends)]

