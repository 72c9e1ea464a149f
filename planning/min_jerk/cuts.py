"""The cutting planes of QP (1) that :class:`~.solver.MinJerkSolver` adds and keeps (Sec. III-A,
beyond the paper): corridor checkpoints at the argmax of every excursion, knot-speed cuts along a
knot's velocity near its bound, and the rows a receding window takes from the previous one.

:class:`CuttingPlanes` is a part of :class:`~.solver.MinJerkSolver` (its state: ``problem``,
``_layout``, ``checkpoints``, ``speed_cuts``, ``ground_cuts``, ``corridor_tol_m``,
``corridor_margin``, ``_cuts_gen``, ``_active_keys``, ``_blocks``, ``total_solves``).
"""
from __future__ import annotations

import numpy as np

from ..ground import CUTS_PER_SEGMENT_MAX
from ..polynomial import PiecewisePolynomial
from .assembly import CORRIDOR_KEY, GROUND_KEY, SPEED_KEY, hessian_values, var_index
from .hermite import hermite_position_weights
from .problem import KnotKind

__all__ = ["CuttingPlanes"]


class CuttingPlanes:
    """Adding and inheriting the cutting planes of :class:`~.solver.MinJerkSolver` (module docstring)."""

    def inherit_from(self, prev: "CuttingPlanes") -> int:
        """Start from what ``prev``, a solver of an overlapping problem of the same plan (the
        previous receding window, Sec. III-C), found on the legs and knots the two share: its
        corridor checkpoints, knot-speed cuts, ground cuts and active rows (the first QP's warm start).

        Legs and knots are matched by their plan waypoints (``waypoint_index``); a leg takes the
        checkpoints only where both problems give it the same corridor, a knot its speed cuts
        only where it is of the same kind with the same speed bound in both, a leg its ground cuts
        where both give it the same floor (they hold for any durations). Call it before the
        first solve. This changes the QP this solver solves (the inherited rows hold from its
        first solve on, where a new solver would add a checkpoint only where an excursion
        appears), so its solutions can differ from a fresh solver's, by what those rows exclude.
        Returns the number of checkpoints taken. A problem split at interior stops, or a ``prev``
        of one, takes nothing (0).
        """
        if self._blocks or prev._blocks or self.total_solves:
            return 0
        pr, pp = self.problem, prev.problem
        off = int(pr.waypoint_index[0]) - int(pp.waypoint_index[0])  # prev's knot k is this one's k - off
        taken = 0
        seg_map, ground_map = {}, {}
        for s_ in range(pr.n_segments):
            sp_ = s_ + off
            if not 0 <= sp_ < pp.n_segments or pp.waypoint_index[sp_] != pr.waypoint_index[s_] \
                    or pp.waypoint_index[sp_ + 1] != pr.waypoint_index[s_ + 1]:
                continue
            if pr.ground_floor_m[s_] == pp.ground_floor_m[sp_] and not self.ground_cuts[s_].size:
                self.ground_cuts[s_] = prev.ground_cuts[sp_].copy()
                ground_map[sp_] = s_
            if not (np.isfinite(pr.corridor_radii[s_]) and pr.corridor_radii[s_] == pp.corridor_radii[sp_]
                    and np.array_equal(pr.corridor_axes[s_], pp.corridor_axes[sp_])):
                continue
            cp = prev.checkpoints[sp_]
            if cp.shape[0] and not self.checkpoints[s_].shape[0]:
                self.checkpoints[s_] = cp.copy()
                seg_map[sp_] = s_
                taken += cp.shape[0]
        knot_map = {}
        for k in self._layout.speed_knots:
            kp = k + off
            if 0 <= kp < pp.n_knots and pp.waypoint_index[kp] == pr.waypoint_index[k] \
                    and pp.kinds[kp] is pr.kinds[k] and pp.knot_speed_max[kp] == pr.knot_speed_max[k]:
                knot_map[kp] = k
                if kp in prev.speed_cuts:
                    self.speed_cuts[k] = prev.speed_cuts[kp].copy()
        keys = []
        for key in prev._active_keys.tolist():
            if key >= CORRIDOR_KEY:
                base, segs = (GROUND_KEY, ground_map) if key >= GROUND_KEY else (CORRIDOR_KEY, seg_map)
                ok = (key - base) // (64 * 4096) in segs
                shift = off * 64 * 4096
            elif key >= SPEED_KEY:
                kp = (key - SPEED_KEY) // 64
                ok = kp in knot_map and kp in prev.speed_cuts
                shift = off * 64
            else:
                kp = key // 64
                ok = 0 <= kp - off < pr.n_knots and pp.kinds[kp] is KnotKind.AUTONEXT \
                    and pr.kinds[kp - off] is KnotKind.AUTONEXT and pp.waypoint_index[kp] == pr.waypoint_index[kp - off]
                shift = off * 64
            if ok:
                keys.append(key - shift)
        self._active_keys = np.array(keys, dtype=np.int64)
        self._cuts_gen += 1
        return taken

    def _add_corridor_cuts(self, traj: PiecewisePolynomial, T: np.ndarray, exc: np.ndarray,
                           taus: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """A checkpoint at the argmax of every excursion above the tolerance: [(segment, normal)]."""
        out = (exc > self.corridor_tol_m).nonzero()[0]
        if not out.size:
            return []
        pr, L = self.problem, self._layout
        M = hessian_values(pr, L, T)["M"]
        new_cps = []
        for s_ in out:
            frac = float(np.clip(taus[s_] / T[s_], 0.0, 1.0))
            # a point fixed by the knots cannot move: no checkpoint there
            w = hermite_position_weights(np.array([frac * T[s_]]), T[s_ : s_ + 1], M[s_ : s_ + 1])[0]
            movable = any(L.red[var_index(s_ + j // 3, j % 3, 0)] >= 0 and abs(w[j]) > 1e-9 for j in range(6))
            cp = self.checkpoints[s_]
            A0, B0 = pr.corridor_axes[s_]
            ax = (B0 - A0) / np.linalg.norm(B0 - A0)
            rad = traj.evaluate(traj.knots[s_] + frac * T[s_]) - A0
            rad = rad - (rad @ ax) * ax
            nrm = rad / np.linalg.norm(rad)
            # a cutting plane tangent to the circle shrunk by the margin, n . (p - A) <= r (1 - m),
            # stored as the normal n / (1 - m) (one row; the margin keeps the bulge between
            # checkpoints inside, so one cut usually settles an excursion); where that cannot
            # hold (a fixed state nearby between the two circles), the cut at the radius itself
            entry = np.concatenate([[frac], nrm / (1.0 - self.corridor_margin)])
            if movable and cp.shape[0] < CUTS_PER_SEGMENT_MAX and not np.any(np.all(np.abs(cp - entry) < 1e-9, axis=1)):
                self.checkpoints[s_] = np.vstack([cp, entry])  # appended: row keys stay stable
                self._cuts_gen += 1
                new_cps.append((s_, nrm))
        return new_cps

    def _add_speed_cuts(self, x: np.ndarray) -> bool:
        """A cut along the velocity of every knot near or past its speed bound; whether any was added."""
        skn = self._layout.speed_knots_arr
        if not skn.size:
            return False
        kv = x.reshape(-1, 3, 3)[skn, 1]
        sp_all = np.sqrt((kv * kv).sum(axis=1))
        near = sp_all > self._layout.speed_trigger
        if not near.any():
            return False
        added = False
        for k, v_k, sp_k in zip(skn[near].tolist(), kv[near], sp_all[near].tolist()):
            C = self.speed_cuts.get(k, np.zeros((0, 3)))
            n_k = v_k / sp_k
            if C.shape[0] < 48 and not np.any(C @ n_k > 1.0 - 1e-9):
                self.speed_cuts[k] = np.vstack([C, n_k])
                self._cuts_gen += 1
                added = True
        return added
