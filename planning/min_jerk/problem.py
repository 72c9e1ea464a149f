"""The minimum-jerk problem of Sec. III-A: the inputs of QP (1) and what its solution holds.

Knot ``k`` is the validation of waypoint ``k`` of the problem; segment ``s`` joins knot ``s`` to
knot ``s + 1`` in ``durations[s]`` seconds. A knot's kind says which of its position, velocity and
acceleration are fixed (stop, lock, constrained) or bounded (autonext: the ball of the
waypoint's radius); a leg may have a corridor. :mod:`.assembly` builds the QP,
:mod:`.solver` solves it.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..corridor import ball_polyhedron
from ..flight_plan import FlightPlan, PlanError, WaypointType
from ..ground import leg_floors
from ..polynomial import PiecewisePolynomial

__all__ = ["KnotKind", "MinJerkError", "MinJerkProblem", "MinJerkSolution", "problem_from_plan"]


class MinJerkError(PlanError):
    """The minimum-jerk QP could not be solved (infeasible constraints or a solver failure)."""


class KnotKind(str, Enum):
    """What a knot fixes: stop (p, v, a = W, 0, 0), lock (p = W), autonext (p in a ball),
    constrained (p, v, a given: the receding-horizon start P_i, Sec. III-C)."""

    STOP = "stop"
    LOCK = "lock"
    AUTONEXT = "autonext"
    CONSTRAINED = "constrained"


@dataclass(frozen=True)
class MinJerkProblem:
    """Inputs of QP (1) for K knots / K - 1 segments (SI units).

    positions: (K, 3) waypoint positions (stop/lock targets, autonext ball centres).
    kinds: K knot kinds; knot 0 must be stop or constrained.
    radii: (K,) autonext radii [m] (nan elsewhere).
    corridor_radii: (K-1,) corridor radius per segment [m] (nan: no corridor).
    corridor_axes: (K-1, 2, 3) two points on each corridor's axis (the leg's waypoints).
    start_state: (3, 3) rows p, v, a of a constrained knot 0, else None.
    ball_faces: face count of the inscribed ball polyhedron (6, 14, 26).
    corridor_faces: side count of the polygon inscribed in a corridor's circle (>= 4).
    waypoint_index: (K,) index in the flight plan of each knot's waypoint.
    knot_speed_max: (K,) bound on the speed at each knot whose velocity is free (lock, autonext)
    [m/s], nan for none; a knot joins two legs, so the smaller of their reference speeds. Beyond
    the paper: QP (1) alone chooses the knot velocities with no regard for the legs' speeds, and
    for a slow leg between fast ones it chose knot speeds far above the slow leg's bound, which
    (2) could only answer by stretching the slow leg (up to 5 times its length / speed on long
    random plans). Enforced by cutting planes ``n . v_k <= (1 - SPEED_CUT_MARGIN) knot_speed_max[k]``
    along the knot's velocity, added by :class:`MinJerkSolver` where the exact speed comes
    within ``SPEED_CUT_TRIGGER`` of the bound (the exact knot speed stays a constraint of (2),
    "junction_speed").
    ground_floor_m: (K-1,) the lowest z each segment may reach [m], nan for none (the default):
    beyond the paper, held by cutting planes ``z(tau) >= floor`` that :class:`MinJerkSolver` adds
    at the exact minimum of z(t) where it dips below (:mod:`..ground`; ``problem_from_plan`` sets
    :func:`..ground.leg_floors`).
    """

    positions: np.ndarray
    kinds: tuple[KnotKind, ...]
    radii: np.ndarray
    corridor_radii: np.ndarray
    corridor_axes: np.ndarray
    start_state: np.ndarray | None = None
    ball_faces: int = 14
    corridor_faces: int = 12
    waypoint_index: np.ndarray | None = None
    knot_speed_max: np.ndarray | None = None
    ground_floor_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        P = np.array(self.positions, dtype=float)
        K = P.shape[0]
        if P.shape != (K, 3) or K < 2:
            raise MinJerkError(f"positions must be (K>=2, 3), got {P.shape}")
        kinds = tuple(KnotKind(k) for k in self.kinds)
        if len(kinds) != K:
            raise MinJerkError(f"need {K} knot kinds, got {len(kinds)}")
        if kinds[0] not in (KnotKind.STOP, KnotKind.CONSTRAINED):
            raise MinJerkError("knot 0 must be a stop or a constrained state")
        if any(k is KnotKind.CONSTRAINED for k in kinds[1:]):
            raise MinJerkError("only knot 0 may be a constrained state")
        radii = np.array(self.radii, dtype=float).reshape(K)
        for i, k in enumerate(kinds):
            if k is KnotKind.AUTONEXT and not radii[i] > 0:
                raise MinJerkError(f"knot {i}: an autonext knot needs a radius > 0, got {radii[i]}")
        cr = np.array(self.corridor_radii, dtype=float).reshape(K - 1)
        ca = np.array(self.corridor_axes, dtype=float).reshape(K - 1, 2, 3)
        ss = None
        if kinds[0] is KnotKind.CONSTRAINED:
            if self.start_state is None:
                raise MinJerkError("a constrained knot 0 needs a start_state (p, v, a)")
            ss = np.array(self.start_state, dtype=float).reshape(3, 3)
            if not np.all(np.isfinite(ss)):
                raise MinJerkError("start_state must be finite")
        if self.corridor_faces < 4:
            raise MinJerkError(f"corridor_faces must be >= 4, got {self.corridor_faces}")
        ball_polyhedron(self.ball_faces)  # validates
        wi = np.arange(K) if self.waypoint_index is None else np.asarray(self.waypoint_index, dtype=int)
        vk = np.full(K, np.nan) if self.knot_speed_max is None else np.array(self.knot_speed_max, dtype=float)
        if vk.shape != (K,) or np.any(vk[np.isfinite(vk)] <= 0) or np.any(np.isinf(vk)):
            raise MinJerkError(f"knot_speed_max must be {K} values > 0 [m/s] or nan, got {vk}")
        gf = np.full(K - 1, np.nan) if self.ground_floor_m is None else np.array(self.ground_floor_m, dtype=float)
        if gf.shape != (K - 1,) or np.any(np.isinf(gf)):
            raise MinJerkError(f"ground_floor_m must be {K - 1} finite heights [m] or nan, got {gf}")
        for name, v in (("positions", P), ("radii", radii), ("corridor_radii", cr), ("corridor_axes", ca),
                        ("start_state", ss), ("waypoint_index", wi), ("knot_speed_max", vk), ("ground_floor_m", gf)):
            if v is not None:
                v.setflags(write=False)
                object.__setattr__(self, name, v)
        object.__setattr__(self, "kinds", kinds)

    @property
    def n_knots(self) -> int:
        return int(self.positions.shape[0])

    def part(self, a: int, b: int) -> "MinJerkProblem":
        """Knots a..b (segments a..b-1) as a problem of their own: a and b interior stops or the ends."""
        if not 0 <= a < b < self.n_knots:
            raise MinJerkError(f"part {a}..{b} is not inside knots 0..{self.n_knots - 1}")
        return MinJerkProblem(self.positions[a : b + 1], self.kinds[a : b + 1], self.radii[a : b + 1],
                              self.corridor_radii[a:b], self.corridor_axes[a:b], self.start_state if a == 0 else None,
                              self.ball_faces, self.corridor_faces, self.waypoint_index[a : b + 1],
                              self.knot_speed_max[a : b + 1], self.ground_floor_m[a:b])

    @property
    def n_segments(self) -> int:
        return self.n_knots - 1


def problem_from_plan(
    plan: FlightPlan,
    first: int = 0,
    last: int | None = None,
    *,
    start_state: np.ndarray | None = None,
    force_final_stop: bool = True,
    ball_faces: int = 14,
    corridor_faces: int = 12,
    speed_limits: np.ndarray | None = None,
) -> MinJerkProblem:
    """The QP inputs for waypoints ``first..last`` of ``plan`` (a receding-horizon window).

    start_state: (p, v, a) replacing waypoint ``first`` by a constrained state (Sec. III-C).
    force_final_stop: the last waypoint becomes a stop (every receding window, Sec. III-C, and
    the end of the whole plan, where the trajectory ends and the vehicle holds its position).
    The corridor of a leg keeps the axis through the leg's two waypoints, also when its first
    waypoint was replaced by a constrained state.
    speed_limits: (last - first,) the clamped reference speeds of the window's legs [m/s]; each
    interior knot's speed is then bounded by the smaller of its two legs' (``knot_speed_max``).
    Each leg's floor is :func:`..ground.leg_floors` of its waypoints (``ground_floor_m``), the first
    leg's no higher than a ``start_state``'s height (a start the ground rows cannot move).
    """
    wps = plan.waypoints
    last = len(wps) - 1 if last is None else last
    if not 0 <= first < last <= len(wps) - 1:
        raise MinJerkError(f"window {first}..{last} is not inside waypoints 0..{len(wps) - 1}")
    sel = wps[first : last + 1]
    kinds = []
    for j, w in enumerate(sel):
        k = KnotKind(w.type.value)
        if j == 0:
            k = KnotKind.CONSTRAINED if start_state is not None else KnotKind.STOP
        elif j == len(sel) - 1 and force_final_stop:
            k = KnotKind.STOP
        kinds.append(k)
    radii = np.array([w.radius if (w.type is WaypointType.AUTONEXT and w.radius) else np.nan for w in sel])
    cr = np.array([w.corridor if w.corridor is not None else np.nan for w in sel[1:]])
    pos = np.stack([w.position for w in sel])
    axes = np.stack([pos[:-1], pos[1:]], axis=1)
    vk = None
    if speed_limits is not None:
        vl = np.asarray(speed_limits, dtype=float).reshape(-1)
        if vl.size != last - first:
            raise MinJerkError(f"need {last - first} speed limits for window {first}..{last}, got {vl.size}")
        vk = np.full(len(sel), np.nan)
        vk[1:-1] = np.minimum(vl[:-1], vl[1:])
    floors = leg_floors(pos[:-1, 2], pos[1:, 2])
    if start_state is not None:
        floors[0] = min(floors[0], float(np.asarray(start_state, dtype=float).reshape(3, 3)[0, 2]))
    return MinJerkProblem(pos, tuple(kinds), radii, cr, axes, start_state, ball_faces, corridor_faces,
                          np.arange(first, last + 1), vk, floors)


@dataclass(frozen=True)
class MinJerkSolution:
    """Solution of QP (1).

    trajectory: one quintic per segment.  knot_states: (K, 3, 3) rows p, v, a per knot.
    corridor_excursion_m: (S,) largest exact distance outside each segment's corridor (0: none).
    autonext_distance_m: (K,) exact distance of each autonext knot from its waypoint (nan else).
    n_checkpoints: corridor checkpoints in the last QP.  solves: linear/QP solves used.
    osqp_calls: how many of them were OSQP.  cost: int ||jerk||^2 dt.
    ground_depth_m: (S,) how far each segment goes below its floor, exactly (0: not at all;
    ``ground_floor_m``, :func:`.ground.ground_depths`); None: not checked (read as zeros).
    """

    trajectory: PiecewisePolynomial
    knot_states: np.ndarray
    corridor_excursion_m: np.ndarray
    autonext_distance_m: np.ndarray
    n_checkpoints: int
    solves: int
    osqp_calls: int
    cost: float
    ground_depth_m: np.ndarray | None = None

    @property
    def max_corridor_excursion_m(self) -> float:
        return float(np.max(self.corridor_excursion_m)) if self.corridor_excursion_m.size else 0.0
