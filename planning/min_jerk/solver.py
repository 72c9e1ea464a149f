"""The cutting-plane solver of the minimum-jerk QP (1) for given times of flight (Sec. III-A).

The problem is :class:`~.problem.MinJerkProblem`, its QP in the knot variables is
assembled by :func:`~.assembly.assemble_qp` (fixed variables eliminated, so the
equalities hold exactly): ``min 1/2 x_f^T P x_f + q^T x_f`` s.t. ``G x_f <= h``. Without
inequalities, or when the equality-constrained optimum already satisfies them, it is one banded
Cholesky solve (knot-major ordering: P is block-tridiagonal, bandwidth <= 17), cost linear in N.
Otherwise one :class:`longtake.qp.QPWorkspace` per solver finishes it: the dual active-set
method of Goldfarb and Idnani on the banded KKT systems from the previous solve's active set, or
an exact polish of that set (feasibility and multiplier signs checked, a few set corrections),
or a set found by the dense dual active set or by OSQP (set up once per sparsity pattern, then
updated and warm-started) and polished, the method's Schur-complement form the exact fallback;
the solver keeps the problem's rows and what identifies them (row keys, the generation of rows
changed under their keys, a new epoch per durations). An interior
stop fixes its knot's whole state, so the QP separates there into independent blocks, each
solved alone.

Small problems (a receding window: a few dozen free variables, ``DENSE_MAX_VARS``) are assembled
into dense arrays and solved on them (the same entries and steps; no scipy.sparse object is built
unless OSQP needs one); large ones do their active-set steps through the banded factor of P.

Beyond the paper: after each solve the corridors are checked exactly (the squared distance to
the axis is a polynomial per segment, maximised from its derivative's roots,
:func:`~.corridor.corridor_excursions`) and a checkpoint (cutting plane) is added at every
excursion's argmax, then the QP is solved again, until no excursion above ``corridor_tol_m`` is
left; knots faster than their bound get cutting planes on their velocity the same way, and the
ground (:mod:`.ground`): a row ``z(tau) >= floor`` (and a margin) at every segment's exact minimum
of z(t) below its leg's floor.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from longtake.qp.lazy import lazy_module
spla = lazy_module("scipy.sparse.linalg")

from longtake.qp import BandedKKT, InfeasibleError, NotConvergedError, QPWorkspace
from longtake.qp.kkt import BANDED_KKT_MIN
from longtake.qp.lapack import PBSV

from ..corridor import corridor_excursions
from ..ground import add_ground_cuts, ground_depths
from ..polynomial import PiecewisePolynomial
from .assembly import DenseQP, Layout, QPData, assemble_qp, assemble_qp_dense, hessian_values, infeasible_error
from .cuts import CuttingPlanes
from .hermite import trajectory_from_knots
from .joint import JointBlocks, member
from .problem import KnotKind, MinJerkError, MinJerkProblem, MinJerkSolution, problem_from_plan

__all__ = [
    "DENSE_MAX_VARS", "KnotKind", "MinJerkError", "MinJerkProblem", "MinJerkSolution", "MinJerkSolver", "QPData",
    "assemble_qp", "problem_from_plan", "solve_min_jerk",
]

# A problem (or stop-separated block) with at most this many free variables is assembled into
# dense arrays (:func:`~.assembly.assemble_qp_dense`) and solved on them: a receding
# window of 5 legs has 24-45; below a few hundred, numpy and LAPACK on dense arrays cost less
# than building scipy.sparse matrices (bench/bench_min_jerk_solve.py). Read when a solver is
# built (bench/solver_paths.py sets 0 for the sparse path before the dense one).
DENSE_MAX_VARS = 150
# A sparse problem (above DENSE_MAX_VARS) with a banded P goes from its warm start to the dual
# active-set method on its KKT systems banded in knot order, and only should that fail to the
# polish, OSQP and the method's Schur-complement form, their active-set steps through the banded
# Cholesky factor of P (``QPWorkspace(banded=True)``; read when a solver is built:
# bench/solver_paths.py sets False for the path before).
BANDED_QP = True


def _qp_counter(name: str) -> property:
    def get(self) -> int:
        if self._blocks:
            return sum(getattr(blk, name) for _, _, blk in self._blocks)
        return getattr(self.workspace, name)

    return property(get, doc=f"The workspace's ``{name}`` (summed over the blocks of a split problem).")


class MinJerkSolver(JointBlocks, CuttingPlanes):
    """Stateful solver of QP (1) for one problem: the problem's rows (balls, corridor checkpoints,
    knot-speed and ground cuts) are kept here, the QPs are solved by one
    :class:`~longtake.qp.QPWorkspace` (the cascade of methods and their warm starts).

    The corridor checkpoints it adds are kept (as fractions of their segment) for later calls
    with other durations, which keeps the QP's sparsity, so OSQP is only updated.

    corridor_tol_m: an excursion above this is fixed by a new checkpoint.  max_rounds: limit on
    the checkpoint-insertion rounds per solve.  eps: OSQP's absolute/relative tolerance (its
    solution is then polished, i.e. re-solved exactly on its active set).  corridor_margin: a new
    checkpoint's cut is tangent to the corridor's circle shrunk by this fraction of its radius
    (1 %: less conservative than the 12-gon inscribed in the circle, 3.4 %, used before; one row
    instead of twelve, and the bulge between checkpoints stays inside, so excursions settle in
    fewer rounds).  split_at_stops: a problem with interior stops is solved as one solver per
    stop-to-stop block (True: a block whose durations did not change is not touched), or as one
    QP whose array work spans every block and whose violated blocks are finished alone (False:
    what the lockstep parts of (2) use, one solve per round for all parts; the same solutions).
    A problem of at most :data:`DENSE_MAX_VARS` free variables is assembled and solved on dense
    arrays (the same numbers, the same steps).
    """

    total_active_set = _qp_counter("total_active_set")
    total_osqp = _qp_counter("total_osqp")
    total_polish = _qp_counter("total_polish")
    total_warm_polish = _qp_counter("total_warm_polish")
    total_osqp_polish = _qp_counter("total_osqp_polish")

    def __init__(self, problem: MinJerkProblem, *, corridor_tol_m: float = 1e-6, max_rounds: int = 30,
                 eps: float = 1e-4, initial_checkpoints: int = 0, corridor_margin: float = 0.01,
                 split_at_stops: bool = True) -> None:
        self.problem = problem
        self.corridor_tol_m = float(corridor_tol_m)
        self.max_rounds = int(max_rounds)
        self.eps = float(eps)
        if not 0.0 <= corridor_margin < 0.5:
            raise MinJerkError(f"corridor_margin must be in [0, 0.5), got {corridor_margin}")
        self.corridor_margin = float(corridor_margin)
        self._initial_checkpoints = int(initial_checkpoints)
        # an interior stop fixes the whole state of its knot, so QP (1) separates there into
        # independent blocks: each gets its own solver (small, well-conditioned QPs, warm starts
        # per block), and a block whose durations did not change is not solved again
        K = problem.n_knots
        cuts = [k for k in range(1, K - 1) if problem.kinds[k] is KnotKind.STOP] if split_at_stops else []
        self._blocks: list[tuple[int, int, MinJerkSolver]] = []
        if cuts:
            opts = dict(corridor_tol_m=corridor_tol_m, max_rounds=max_rounds, eps=eps,
                        initial_checkpoints=initial_checkpoints, corridor_margin=corridor_margin)
            for a, b in zip([0] + cuts, cuts + [K - 1]):
                self._blocks.append((a, b, MinJerkSolver(problem.part(a, b), **opts)))
        else:
            self._layout = Layout(problem)
            self.dense = self._layout.nf <= DENSE_MAX_VARS
            self.workspace = QPWorkspace(eps=self.eps, banded=BANDED_QP)
            # solved jointly (split_at_stops=False), the QP still separates at interior stops:
            # the block of each segment and free variable, so that only the blocks the direct
            # solution violates are finished, each alone (_qp_solve_joint)
            stops = np.zeros(K, dtype=np.int64)
            stops[1:-1] = [kind is KnotKind.STOP for kind in problem.kinds[1:-1]]
            self._seg_block = np.cumsum(stops)[:-1]  # segment s starts after the stops at knots 1..s
            self.n_blocks = int(self._seg_block[-1]) + 1 if K > 1 else 1
            knot_block = np.concatenate([[0], self._seg_block])  # knot k >= 1: the block of segment k - 1
            vb = knot_block[self._layout.free // 9]  # non-decreasing: the variables are knot-major
            self._var_block = vb
            self._block_nf = np.bincount(vb, minlength=self.n_blocks).astype(np.int64)
            self._block_v0 = np.concatenate([[0], np.cumsum(self._block_nf)[:-1]]).astype(np.int64)
            # where each entry of P (CSC order, fixed by the problem) goes in its block's dense matrix
            L = self._layout
            pc = np.repeat(np.arange(L.nf), np.diff(L.p_indptr))
            pb = vb[pc]
            self._p_off = np.concatenate([[0], np.cumsum(self._block_nf**2)]).astype(np.int64)
            self._p_flat = (self._p_off[pb] + (L.p_indices - self._block_v0[pb]) * self._block_nf[pb]
                            + (pc - self._block_v0[pb]))
            self._p_size = int(self._p_off[-1])
            bounds = np.searchsorted(self._seg_block, np.arange(self.n_blocks + 1))
            self._block_segs = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        self.reset()

    def reset(self) -> None:
        """Forget checkpoints, cuts and every warm start (the workspace's too)."""
        if self._blocks:
            for _, _, blk in self._blocks:
                blk.reset()
            self._cache: list = [None] * len(self._blocks)
            self._aggregate()
            return
        S = self.problem.n_segments
        base = (np.arange(1, self._initial_checkpoints + 1) / (self._initial_checkpoints + 1))
        self.checkpoints = [np.column_stack([base, np.zeros((base.size, 3))])
                            if np.isfinite(self.problem.corridor_radii[s]) else np.zeros((0, 4))
                            for s in range(S)]
        self.speed_cuts: dict[int, np.ndarray] = {}
        self.ground_cuts = [np.zeros(0) for _ in range(S)]  # per segment: fractions where z >= its floor
        # bumped whenever the checkpoints or speed cuts change (the rows' key; never back to a used value)
        self._cuts_gen = getattr(self, "_cuts_gen", -1) + 1
        self.workspace.reset()
        self._block_active: dict[int, np.ndarray] = {}
        self._block_cache: dict[int, tuple] = {}
        self._ex_key = None
        self._ex = None
        self._active_keys = np.zeros(0, dtype=np.int64)  # the last solve's active rows: the next one's warm start
        self.refused_checkpoints = 0
        self.refused_ground_cuts = 0
        self.total_solves = 0

    # -- linear algebra
    def _direct(self, qp: QPData, factor: "BandedKKT | None" = None) -> np.ndarray:
        """The equality-constrained minimum: one banded Cholesky solve (block-tridiagonal P), O(N)."""
        if qp.free.size == 0:
            return np.zeros(0)
        if factor is not None and factor.ok:
            return factor.psolve(-qp.q)
        band = qp.P_band
        if band.shape[0] > 2:  # LAPACK pbsv, as solveh_banded calls it (ptsv for a tridiagonal band)
            pv = qp.p_values() if isinstance(qp, DenseQP) else None
            if pv is not None and "x0" in pv:  # a later round of the same durations: the same P and q
                return pv["x0"].copy()
            _, x, info = PBSV(band, -qp.q, lower=0, overwrite_ab=0, overwrite_b=1)
            if info == 0:
                if pv is not None:
                    pv["x0"] = x.copy()
                return x
            return self._general_solve(qp)
        try:
            return sla.solveh_banded(band, -qp.q, lower=False, check_finite=False)
        except np.linalg.LinAlgError:
            return self._general_solve(qp)

    @staticmethod
    def _general_solve(qp: "QPData | DenseQP") -> np.ndarray:
        if isinstance(qp, DenseQP):
            return np.linalg.solve(qp.P_full, -qp.q)
        return spla.spsolve(qp.P_full, -qp.q)

    # -- main entry
    def _qp_solve(self, qp: QPData, x0: np.ndarray, factor: "BandedKKT | None" = None,
                  T: np.ndarray | None = None) -> np.ndarray:
        """Exact QP solution when the equality-constrained minimum ``x0`` violates a row: the
        workspace's cascade (:class:`~longtake.qp.QPWorkspace`: the banded dual active set, the
        polish of the previous solve's active set, the dense dual active set or OSQP and the
        polish, the dual active set in its Schur-complement form), warm-started from the active
        rows of the previous solve (the outer iterations of (2) change the durations a little,
        so it is usually still right). A joint QP of several stop-separated blocks
        (``split_at_stops=False``) is finished block by block instead (:meth:`_qp_solve_joint`).
        """
        if self._blocks or self.n_blocks == 1:
            return self._qp_solve_one(qp, x0, factor)
        return self._qp_solve_joint(qp, x0, factor, T)

    def _qp_solve_one(self, qp: QPData, x0: np.ndarray, factor: "BandedKKT | None") -> np.ndarray:
        ak = self._active_keys
        W0 = member(qp.row_keys, ak) if ak.size else None
        x, W = self._finish(qp, x0, factor, W0)
        self._active_keys = qp.row_keys[W]
        return x

    def _finish(self, qp: "QPData | DenseQP", x0: np.ndarray, factor: "BandedKKT | None", W0: np.ndarray | None,
                **options) -> tuple[np.ndarray, np.ndarray]:
        """The workspace's cascade on ``qp`` from the warm-start set ``W0`` (None: none): ``(x, W)``
        (options: :meth:`~longtake.qp.QPWorkspace.solve`'s ``osqp`` and ``polish_first``).

        Raises:
            MinJerkError: the QP is infeasible (naming the rows), or the exact method did not converge.
        """
        try:
            return self.workspace.solve(qp, x0, factor, W0, qp.row_keys // 64, **options)
        except InfeasibleError as err:
            raise infeasible_error(qp, err) from err
        except NotConvergedError as err:
            raise MinJerkError(f"minimum-jerk QP: {err}") from err

    _COUNTERS = ("refused_checkpoints", "refused_ground_cuts", "total_solves")

    def _aggregate(self) -> None:
        for name in self._COUNTERS:
            setattr(self, name, sum(getattr(blk, name) for _, _, blk in self._blocks))
        self.checkpoints = [c for _, _, blk in self._blocks for c in blk.checkpoints]

    def _solve_blocks(self, T: np.ndarray) -> MinJerkSolution:
        sols = []
        solves = osqp_calls = 0
        for i, (a, b, blk) in enumerate(self._blocks):
            Tb = T[a:b]
            hit = self._cache[i]
            if hit is not None and np.array_equal(hit[0], Tb):
                sols.append(hit[1])
                continue
            so = blk.solve(Tb)  # an infeasible QP is in the first block: only a constrained start can make one
            self._cache[i] = (Tb.copy(), so)
            solves += so.solves
            osqp_calls += so.osqp_calls
            sols.append(so)
        self._aggregate()
        traj = PiecewisePolynomial.concatenate([so.trajectory for so in sols])
        knots = np.concatenate([so.knot_states[:-1] for so in sols] + [sols[-1].knot_states[-1:]])
        dist = np.concatenate([so.autonext_distance_m[:-1] for so in sols] + [sols[-1].autonext_distance_m[-1:]])
        exc = np.concatenate([so.corridor_excursion_m for so in sols])
        return MinJerkSolution(traj, knots, exc, dist, int(sum(so.n_checkpoints for so in sols)), solves,
                               osqp_calls, float(sum(so.cost for so in sols)),
                               np.concatenate([so.ground_depth_m for so in sols]))

    def _durations(self, durations) -> np.ndarray:
        T = np.asarray(durations, dtype=float).reshape(-1)
        if T.size != self.problem.n_segments or not (T.min() > 0.0 and T.max() < np.inf):  # no nan either
            raise MinJerkError(f"need {self.problem.n_segments} finite durations > 0, got {T}")
        return T

    def _round(self, qp: QPData, factor: "BandedKKT | None", T: np.ndarray) -> np.ndarray:
        """The free variables of one round: the equality-constrained optimum, the solution when it
        satisfies every inequality, else finished by :meth:`_qp_solve` (MinJerkError: infeasible)."""
        x0 = self._direct(qp, factor)
        if qp.G.shape[0] and (qp.G @ x0 > qp.h + 1e-9 * (1 + np.abs(qp.h))).any():
            return self._qp_solve(qp, x0, factor, T)
        return x0

    def solve(self, durations: np.ndarray) -> MinJerkSolution:
        """Solve QP (1) for the given durations, adding checkpoints and ground cuts until no excursion."""
        pr = self.problem
        T = self._durations(durations)
        if self._blocks:
            return self._solve_blocks(T)
        L = self._layout
        self.workspace.new_epoch()  # new durations: P and q change
        solves = 0
        osqp_calls0 = self.total_osqp
        new_cps: list = []
        new_g: list = []
        cut_retry = False
        last_ok = None  # (qp, x, traj, exc, depths) of the last checked solve; set before any retry uses it
        last_exc = (np.zeros(pr.n_segments),) * 4  # its excursions and their times, ground depths and theirs
        factor = None
        for _ in range(self.max_rounds + 1):
            if self.dense:
                qp = assemble_qp_dense(pr, T, self.checkpoints, speed_cuts=self.speed_cuts, layout=L,
                                       rows_key=self._cuts_gen, ground_cuts=self.ground_cuts)
            else:
                qp = assemble_qp(pr, T, self.checkpoints, speed_cuts=self.speed_cuts, layout=L,
                                 rows_key=self._cuts_gen, ground_cuts=self.ground_cuts)
            if factor is None and L.nf >= BANDED_KKT_MIN and 4 * L.bw <= L.nf:
                # P depends on the durations only: one banded Cholesky factor for every round and polish
                factor = BandedKKT.from_band(qp.P_band, qp.P_full)
            solves += 1  # one QP (1) solve per round: the direct solve, finished by _qp_solve if needed
            try:
                xf = self._round(qp, factor, T)
            except MinJerkError:
                if not new_cps and not new_g:
                    raise
                if new_cps and not cut_retry:
                    # a checkpoint just added cannot hold (e.g. next to a fixed start state
                    # inside the corridor's circle but outside the shrunk one): make them
                    # cuts tangent to the circle itself, which never exclude such a state
                    for s_, nrm_ in new_cps:
                        self.checkpoints[s_][-1, 1:] = nrm_
                    self._cuts_gen += 1
                    self.workspace.rows_changed(factor)
                    cut_retry = True
                    continue
                # still infeasible: drop them, keep the previous solution, report its excursion and depth
                for s_, _ in new_cps:
                    self.checkpoints[s_] = self.checkpoints[s_][:-1]
                for s_ in new_g:
                    self.ground_cuts[s_] = self.ground_cuts[s_][:-1]
                self._cuts_gen += 1
                self.workspace.rows_changed(factor)
                self.refused_checkpoints += len(new_cps)
                self.refused_ground_cuts += len(new_g)
                qp, x, traj, exc, gd = last_ok
                break
            cut_retry = False
            x = qp.x_fixed.copy()
            x[qp.free] = xf
            traj, coef = trajectory_from_knots(x, T, hessian_values(pr, L, T)["M"])
            if last_ok is None:
                exc, taus = corridor_excursions(pr, coef, T, geometry=L.corridor_geometry)
                gd, gt = ground_depths(coef, T, pr.ground_floor_m)
            else:
                # a later round: only the segments whose knots moved can have moved in or out
                moved = (x.reshape(-1, 9) != last_ok[1].reshape(-1, 9)).any(axis=1)
                sel = moved[:-1] | moved[1:]
                e1, t1 = corridor_excursions(pr, coef, T, segments=sel, geometry=L.corridor_geometry)
                exc, taus = np.where(sel, e1, last_exc[0]), np.where(sel, t1, last_exc[1])
                g1, u1 = ground_depths(coef, T, pr.ground_floor_m, sel)
                gd, gt = np.where(sel, g1, last_exc[2]), np.where(sel, u1, last_exc[3])
            last_exc = (exc, taus, gd, gt)
            last_ok = (qp, x, traj, exc, gd)
            new_cps = self._add_corridor_cuts(traj, T, exc, taus)
            new_g = add_ground_cuts(self.ground_cuts, gd, gt, T, L.red >= 0)
            self._cuts_gen += bool(new_g)
            if not self._add_speed_cuts(x) and not new_cps and not new_g:
                break
        self.total_solves += solves
        return self._solution(qp, x, traj, exc, T, solves, self.total_osqp - osqp_calls0, gd)

    def _solution(self, qp: QPData, x: np.ndarray, traj: PiecewisePolynomial, exc: np.ndarray, T: np.ndarray,
                  solves: int, osqp_calls: int, depth: np.ndarray) -> MinJerkSolution:
        pr = self.problem
        K = pr.n_knots
        knots = x.reshape(K, 3, 3)
        dist = np.full(K, np.nan)
        for k, kind in enumerate(pr.kinds):
            if kind is KnotKind.AUTONEXT:
                dist[k] = float(np.linalg.norm(knots[k, 0] - pr.positions[k]))
        xf = x[qp.free]
        cost = float(0.5 * xf @ (qp.P_full @ xf) + qp.q @ xf + self._fixed_cost(T))
        ncp = int(sum(c.shape[0] for c in self.checkpoints))
        return MinJerkSolution(traj, knots.copy(), exc, dist, ncp, solves, osqp_calls, cost, depth)

    def _fixed_cost(self, T: np.ndarray) -> float:
        """Part of x^T H x from fixed-fixed pairs (so that ``cost`` is the full jerk integral)."""
        return hessian_values(self.problem, self._layout, T)["fixed_cost"]


def solve_min_jerk(problem: MinJerkProblem, durations: np.ndarray, **solver_options) -> MinJerkSolution:
    """One-shot QP (1): ``MinJerkSolver(problem, **solver_options).solve(durations)``."""
    return MinJerkSolver(problem, **solver_options).solve(durations)
