"""Jerk-limited ("double S") motion along a path: the speed profile an autopilot flies.

:func:`double_s` is the seven-phase jerk-limited profile from speed ``v0`` to ``v1`` over a
distance ``h``, at most ``v_max``, ``a_max`` and ``j_max``, with zero acceleration at both
ends (Biagiotti and Melchiorri, *Trajectory Planning for Automatic Machines and Robots*,
Sec. 3.4, Eq. (3.30)-(3.32)): a constant jerk on each phase, so the distance is a piecewise
cubic in time. Where the distance is too short to reach ``v1`` the caller lowers ``v1``
(:func:`reachable_speed`), as an autopilot slows down early.

:func:`along_path_profile` strings such profiles over the straight parts of a path and
holds the speed constant over its turns: it returns the distance s, speed, acceleration and
jerk along the path on a time grid.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["DoubleS", "double_s", "reachable_speed", "along_path_profile", "ProfilePiece"]


@dataclass(frozen=True)
class DoubleS:
    """A double-S profile: phase durations (Tj1, Ta - 2 Tj1, Tj1, Tv, Tj2, Td - 2 Tj2, Tj2) and
    the jerk of each phase; ``v0`` the speed at the start, ``h`` the distance [m]."""

    durations: tuple[float, ...]
    jerks: tuple[float, ...]
    v0: float
    h: float

    @property
    def duration(self) -> float:
        return float(sum(self.durations))

    def state(self, t: np.ndarray) -> np.ndarray:
        """(len(t), 4): distance, speed, acceleration, jerk at times ``t`` from the start
        (clamped to the profile's span)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        out = np.zeros((t.size, 4))
        s, v, a, t0 = 0.0, self.v0, 0.0, 0.0
        for T, j in zip(self.durations, self.jerks):
            m = (t >= t0) & (t <= t0 + T)
            tau = t[m] - t0
            out[m, 0] = s + v * tau + a * tau**2 / 2 + j * tau**3 / 6
            out[m, 1] = v + a * tau + j * tau**2 / 2
            out[m, 2] = a + j * tau
            out[m, 3] = j
            s, v, a = s + v * T + a * T**2 / 2 + j * T**3 / 6, v + a * T + j * T**2 / 2, a + j * T
            t0 += T
        return out


def reachable_speed(v0: float, h: float, a_max: float, j_max: float) -> float:
    """The highest speed reachable (or the lowest a fall from ``v0`` can reach) over ``h``
    metres, starting at ``v0`` with zero acceleration and ending with zero acceleration:
    the bound ``v1`` must keep for :func:`double_s` to exist (Biagiotti and Melchiorri, Eq. (3.17)
    and (3.18), solved for v1 by bisection)."""
    def feasible(v1: float) -> bool:
        dv = abs(v1 - v0)
        tj = min(math.sqrt(dv / j_max), a_max / j_max)
        if tj >= a_max / j_max - 1e-12:
            return h >= 0.5 * (v0 + v1) * (tj + dv / a_max) - 1e-12
        return h >= tj * (v0 + v1) - 1e-12

    lo, hi = 0.0, v0 + math.sqrt(2.0 * a_max * h) + a_max**2 / j_max + 1.0
    if feasible(hi):
        return hi
    # the set of feasible v1 is an interval around v0; the bound sought is its upper end
    lo = v0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return lo


def double_s(h: float, v0: float, v1: float, v_max: float, a_max: float, j_max: float) -> DoubleS:
    """The time-optimal jerk-limited profile over ``h`` [m] from ``v0`` to ``v1`` [m/s] (Biagiotti
    and Melchiorri, Sec. 3.4.1-3.4.2), speeds at most ``v_max``; ``v1`` must be reachable
    (:func:`reachable_speed`) or it is lowered to what is."""
    h = max(float(h), 0.0)
    v0, v_max = float(v0), float(v_max)
    v1 = min(float(v1), reachable_speed(v0, h, a_max, j_max), v_max)
    v0 = min(v0, max(v_max, v0))
    if h <= 1e-12:
        return DoubleS((0.0,) * 7, (0.0,) * 7, v0, 0.0)

    def ramp(dv: float, a: float) -> tuple[float, float]:  # (Tj, T) of a change of speed dv >= 0
        if dv * j_max < a * a:
            tj = math.sqrt(max(dv, 0.0) / j_max)
            return tj, 2.0 * tj
        return a / j_max, a / j_max + dv / a

    tj1, ta = ramp(max(v_max - v0, 0.0), a_max)
    tj2, td = ramp(max(v_max - v1, 0.0), a_max)
    tv = h / v_max - ta / 2 * (1 + v0 / v_max) - td / 2 * (1 + v1 / v_max)
    if tv < 0:  # v_max is not reached (Eq. (3.26)-(3.27)), with a_lim lowered until both ramps fit
        tv, a = 0.0, a_max
        for _ in range(200):
            tj = a / j_max
            delta = a**4 / j_max**2 + 2 * (v0**2 + v1**2) + a * (4 * h - 2 * a / j_max * (v0 + v1))
            ta = (a * a / j_max - 2 * v0 + math.sqrt(delta)) / (2 * a)
            td = (a * a / j_max - 2 * v1 + math.sqrt(delta)) / (2 * a)
            tj1 = tj2 = tj
            if ta < 0 or td < 0:
                break
            if ta >= 2 * tj and td >= 2 * tj:
                break
            a *= 0.99
        if ta < 0:  # only a deceleration
            ta, tj1 = 0.0, 0.0
            td = 2 * h / (v1 + v0)
            tj2 = (j_max * h - math.sqrt(max(j_max * (j_max * h * h + (v1 + v0) ** 2 * (v1 - v0)), 0.0))) / (j_max * (v1 + v0))
        elif td < 0:  # only an acceleration
            td, tj2 = 0.0, 0.0
            ta = 2 * h / (v1 + v0)
            tj1 = (j_max * h - math.sqrt(max(j_max * (j_max * h * h - (v1 + v0) ** 2 * (v1 - v0)), 0.0))) / (j_max * (v1 + v0))
        elif ta < 2 * tj or td < 2 * tj:  # no constant-acceleration phase fits at any a
            tj1 = min(tj1, ta / 2)
            tj2 = min(tj2, td / 2)
    durs = (tj1, max(ta - 2 * tj1, 0.0), tj1, max(tv, 0.0), tj2, max(td - 2 * tj2, 0.0), tj2)
    jerks = (j_max, 0.0, -j_max, 0.0, -j_max, 0.0, j_max)
    prof = DoubleS(durs, jerks, v0, h)
    # the phases' end distance differs from h by the rounding of the cases above: rescale the
    # constant-speed (or, without one, the whole) profile's distance in time so it ends at h
    end = prof.state(np.array([prof.duration]))[0]
    if abs(end[0] - h) > 1e-9 * max(1.0, h) and end[0] > 0:
        k = h / end[0]
        if durs[3] > 0 and v_max > 0:
            extra = (h - end[0]) / v_max
            durs = durs[:3] + (max(durs[3] + extra, 0.0),) + durs[4:]
            prof = DoubleS(durs, jerks, v0, h)
        else:  # scale time: distance by k at fixed speeds needs durations * k, jerks / k^2
            prof = DoubleS(tuple(T * k for T in durs), tuple(j / (k * k) for j in jerks), v0, h)
    return prof


@dataclass(frozen=True)
class ProfilePiece:
    """One part of the path for the speed profile: ``length`` [m]; ``turn``: flown at the
    constant ``speed`` (a curve; speed > 0), else a straight part whose top speed is ``speed``;
    ``dwell_s``: a stop of that long after it (at rest)."""

    length: float
    speed: float
    turn: bool = False
    dwell_s: float = 0.0
    stop_after: bool = False


def along_path_profile(pieces: list[ProfilePiece], a_max: float, j_max: float, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distance, speed, acceleration, jerk along a path of ``pieces`` on the grid ``k dt``.

    Turns are flown at constant speed; a straight part joins the speed of the turn (or stop)
    before it to that of the one after it with :func:`double_s`. Where a straight part is too
    short for the change, the faster side is lowered (a backward, then a forward pass), the
    way an autopilot brakes early for a slow corner. Returns ``(t, state, piece_start_t)``:
    ``state`` (n, 4) s, v, a, j; ``piece_start_t`` the time each piece starts.
    """
    n = len(pieces)
    # the speed at each junction: entering piece i (junction i), leaving the last (junction n)
    vj = np.zeros(n + 1)
    for i in range(1, n):
        prev, cur = pieces[i - 1], pieces[i]
        if prev.stop_after or prev.dwell_s > 0:
            vj[i] = 0.0
        elif cur.turn:
            vj[i] = cur.speed
        elif prev.turn:
            vj[i] = prev.speed
        else:
            vj[i] = min(prev.speed, cur.speed)
    vt = np.array([p.speed if p.turn else math.inf for p in pieces])
    for _ in range(3):  # backward then forward passes of what each straight part can change
        for i in range(n - 1, -1, -1):
            p = pieces[i]
            if p.turn:
                v = min(vj[i], vj[i + 1], vt[i])
                vj[i] = vj[i + 1] = vt[i] = v
            else:
                vj[i] = min(vj[i], reachable_speed(vj[i + 1], p.length, a_max, j_max))
        for i in range(n):
            p = pieces[i]
            if p.turn:
                v = min(vj[i], vj[i + 1], vt[i])
                vj[i] = vj[i + 1] = vt[i] = v
            else:
                vj[i + 1] = min(vj[i + 1], reachable_speed(vj[i], p.length, a_max, j_max))
    segs = []  # (duration, fn(tau) -> (m, 4) with s relative to the piece start)
    for i, p in enumerate(pieces):
        if p.turn:
            v = max(vt[i], 1e-3)
            T = p.length / v
            segs.append((T, lambda tau, v=v: np.stack([v * tau, np.full_like(tau, v), 0 * tau, 0 * tau], axis=1)))
        else:
            prof = double_s(p.length, vj[i], vj[i + 1], max(p.speed, vj[i], vj[i + 1], 1e-3), a_max, j_max)
            segs.append((prof.duration, prof.state))
        if p.dwell_s > 0:
            segs.append((p.dwell_s, lambda tau, L=0.0: np.zeros((tau.size, 4))))
    starts, t0, s0 = [], 0.0, []
    piece_start = []
    offsets = []
    s_acc = 0.0
    k = 0
    for i, p in enumerate(pieces):
        piece_start.append(t0)
        offsets.append((t0, s_acc, segs[k]))
        t0 += segs[k][0]
        k += 1
        s_acc += p.length
        if p.dwell_s > 0:
            offsets.append((t0, s_acc, segs[k]))
            t0 += segs[k][0]
            k += 1
    del starts, s0
    total = t0
    m = int(math.ceil(total / dt - 1e-9)) + 1
    t = np.arange(m) * dt
    state = np.zeros((m, 4))
    state[:, 0] = s_acc
    for (ts, ss, (T, fn)) in offsets:
        sel = (t >= ts - 1e-12) & (t <= ts + T + 1e-12)
        if not np.any(sel):
            continue
        st = fn(np.clip(t[sel] - ts, 0.0, T))
        st[:, 0] += ss
        state[sel] = st
    state[t > total, 1:] = 0.0
    return t, state, np.array(piece_start)
