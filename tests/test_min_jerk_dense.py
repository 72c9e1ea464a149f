"""The dense fast path of QP (1) (small problems), the banded path of large ones and inherit_from:
the same QP and the same solutions as the sparse path, solve after solve."""
import numpy as np
import pytest

from longtake.planning.corridor import corridor_excursions
from longtake.planning.min_jerk import MinJerkSolver, problem_from_plan
from longtake.planning.min_jerk import solver as mjs
from longtake.planning.min_jerk.assembly import DenseQP, Layout, assemble_qp, assemble_qp_dense

from support import random_walk_plan

SPARSE = dict(DENSE_MAX_VARS=0, BANDED_QP=False)  # the path before the dense one


def _built(pr, monkeypatch, **constants):
    """A MinJerkSolver of ``pr`` built with these module constants (read when a solver is built)."""
    with monkeypatch.context() as m:
        for name, value in constants.items():
            m.setattr(mjs, name, value)
        return MinJerkSolver(pr)


def _durations(pr, rng):
    L = np.linalg.norm(np.diff(pr.positions, axis=0), axis=1)
    return L / 4.0 * rng.uniform(0.8, 1.3, L.size)


def test_dense_assembly_has_the_entries_of_the_sparse_one():
    # the same P, q, G, h, keys and band, bit for bit (the same sums in the same order), with
    # ball rows, corridor checkpoints (cuts and an inscribed polygon) and knot-speed cuts
    rng = np.random.default_rng(0)
    plan = random_walk_plan(rng, 5, corridor_every=1)
    start = np.array([[0.2, -0.1, 5.1], [1.0, 0.4, 0.1], [0.3, 0.0, -0.2]])
    pr = problem_from_plan(plan, start_state=start, speed_limits=np.full(5, 5.0))
    T = _durations(pr, rng)
    cps = [np.array([[0.3, 0.0, 0.0, 0.0], [0.6, 0.5, -0.5, 0.0]]), np.zeros((0, 4)),
           np.array([[0.5, 0.0, 0.6, 0.8]]), np.zeros((0, 4)), np.array([[0.2, 1.0, 0.0, 0.0]])]
    cuts = {2: np.array([[0.6, 0.8, 0.0]]), 3: np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])}
    L = Layout(pr)
    a = assemble_qp(pr, T, cps, speed_cuts=cuts, layout=L)
    b = assemble_qp_dense(pr, T, cps, speed_cuts=cuts, layout=Layout(pr))
    assert isinstance(b, DenseQP) and a.G.shape[0] > 20
    np.testing.assert_array_equal(b.P_full, a.P_full.toarray())
    np.testing.assert_array_equal(b.G, a.G.toarray())
    for name in ("q", "h", "row_keys", "P_band", "free", "x_fixed"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
    s = b.sparse()  # what OSQP gets: the sparse QPData of the same numbers, the same patterns
    for name in ("P_full", "P", "G"):
        np.testing.assert_array_equal(getattr(s, name).indptr, getattr(a, name).indptr)
        np.testing.assert_array_equal(getattr(s, name).indices, getattr(a, name).indices)
        np.testing.assert_array_equal(getattr(s, name).data, getattr(a, name).data)


@pytest.mark.parametrize("seed", range(6))
def test_dense_path_gives_the_sparse_solutions(seed, monkeypatch):
    # random windows of 5 legs (autonext balls, tight corridors the direct solution leaves,
    # a constrained start in half of them), each solved over a sequence of durations as the
    # search of (2) asks: the rows, checkpoints and active sets evolve in both solvers; the
    # knot states agree to 1e-9 of their size, the checkpoints are the same
    rng = np.random.default_rng(100 + seed)
    plan = random_walk_plan(rng, 5)
    start = None
    if seed % 2:
        start = np.array([[0.1, 0.2, 5.0], rng.normal(size=3), 0.3 * rng.normal(size=3)])
    pr = problem_from_plan(plan, start_state=start, speed_limits=np.full(5, 4.0))
    dense, sparse = MinJerkSolver(pr), _built(pr, monkeypatch, **SPARSE)
    assert dense.dense and not sparse.dense
    T = _durations(pr, rng)
    # the equality-constrained optimum (no rows) leaves a corridor: checkpoints are needed
    free = MinJerkSolver(pr, max_rounds=0).solve(T)
    exc0, _ = corridor_excursions(pr, free.trajectory.coefficients, T)
    n_active = 0
    for i in range(8):
        Ti = T * rng.uniform(0.85, 1.15, T.size) if i else T
        a, b = sparse.solve(Ti), dense.solve(Ti)
        scale = 1.0 + np.abs(a.knot_states).max()
        np.testing.assert_allclose(b.knot_states, a.knot_states, rtol=0, atol=1e-9 * scale)
        assert b.cost == pytest.approx(a.cost, rel=1e-9)
        assert b.n_checkpoints == a.n_checkpoints and b.solves == a.solves
        assert b.max_corridor_excursion_m <= 1e-6
        n_active += dense._active_keys.size
    assert np.max(exc0) > 1e-3 and dense.total_solves > 8 and n_active > 0
    # cold starts: OSQP in the sparse path, the dual active-set method in the dense one
    assert sparse.total_osqp > 0 and dense.total_osqp == 0 and dense.total_active_set > 0
    for ca, cb in zip(sparse.checkpoints, dense.checkpoints):
        np.testing.assert_allclose(cb, ca, rtol=0, atol=1e-9)


def test_banded_active_set_of_a_large_problem_gives_the_sparse_solutions(monkeypatch):
    # a problem treated as large (no OSQP: the warm polish, then the dual active-set method):
    # through the banded factor of P instead of sparse LU factorisations, the same solutions
    rng = np.random.default_rng(7)
    plan = random_walk_plan(rng, 16)
    pr = problem_from_plan(plan, speed_limits=np.full(16, 4.0))
    a_s, b_s = _built(pr, monkeypatch, **SPARSE), _built(pr, monkeypatch, DENSE_MAX_VARS=0)
    for s in (a_s, b_s):
        s.workspace.osqp_max_vars = 10
    assert b_s._layout.nf > 60 and b_s.workspace.banded and not a_s.workspace.banded
    T = _durations(pr, rng)
    for i in range(5):
        Ti = T * rng.uniform(0.85, 1.15, T.size) if i else T
        a, b = a_s.solve(Ti), b_s.solve(Ti)
        np.testing.assert_allclose(b.knot_states, a.knot_states, rtol=0, atol=1e-9 * (1 + np.abs(a.knot_states).max()))
        assert b.max_corridor_excursion_m <= 1e-6
    assert b_s.total_active_set > 0 and a_s.total_active_set == b_s.total_active_set


def test_inherit_from_takes_the_shared_legs_rows():
    # the next receding window (one waypoint on) takes the previous window's checkpoints on the
    # legs both hold, at their new segment index; its first QP holds them, and its solution
    # stays inside the corridors
    rng = np.random.default_rng(3)
    plan = random_walk_plan(rng, 7, corridor_every=1, autonext=0.0)
    vl = np.full(7, 4.0)
    prev_pr = problem_from_plan(plan, 0, 5, speed_limits=vl[0:5])
    prev = MinJerkSolver(prev_pr)
    T = _durations(prev_pr, rng)
    so = prev.solve(T)
    start = np.stack([so.trajectory.segment_end_state(0, d) for d in range(3)])
    pr = problem_from_plan(plan, 1, 6, start_state=start, speed_limits=vl[1:6])
    nxt = MinJerkSolver(pr)
    taken = nxt.inherit_from(prev)
    shared = sum(prev.checkpoints[s].shape[0] for s in range(1, 5))
    assert taken == shared > 0
    for s in range(4):
        np.testing.assert_array_equal(nxt.checkpoints[s], prev.checkpoints[s + 1])
    assert nxt.checkpoints[4].shape[0] == 0  # leg 6 was in no earlier window
    T2 = np.concatenate([T[1:], [T[-1]]])
    sol = nxt.solve(T2)
    qp = assemble_qp(pr, T2, nxt.checkpoints, speed_cuts=nxt.speed_cuts)
    assert np.all(qp.G @ sol.knot_states.reshape(-1)[qp.free] <= qp.h + 1e-9 * (1 + np.abs(qp.h)))
    assert sol.max_corridor_excursion_m <= 1e-6


def test_layouts_of_the_same_knot_kinds_share_a_pattern_and_keep_their_own_values():
    # the receding windows of a plan: the Hessian pattern of a 5-leg problem is built once per
    # fixed-variable pattern (min_jerk.assembly._hessian_pattern) and shared, read only; what
    # depends on the problem's values (q, the fixed cost) stays its own: a layout made after
    # the cache holds its pattern assembles the same QP, bit for bit, as one made from scratch
    from longtake.planning.min_jerk import assembly as mja
    rng = np.random.default_rng(3)
    probs = []
    for _ in range(2):
        plan = random_walk_plan(rng, 5, corridor_every=1, autonext=0.0)  # all lock: the same kinds
        start = np.array([[0.2, -0.1, 5.1], rng.uniform(-1, 1, 3), rng.uniform(-0.3, 0.3, 3)])
        probs.append(problem_from_plan(plan, start_state=start, speed_limits=np.full(5, 5.0)))
    assert probs[0].kinds == probs[1].kinds and not np.array_equal(probs[0].positions, probs[1].positions)
    T = _durations(probs[1], rng)
    mja._hessian_pattern.cache_clear()
    fresh = assemble_qp_dense(probs[1], T, layout=Layout(probs[1]))
    L0, L1 = Layout(probs[0]), Layout(probs[1])
    assert mja._hessian_pattern.cache_info().hits >= 1
    assert L0.p_inv is L1.p_inv and not L1.p_inv.flags.writeable  # shared, read only
    shared = assemble_qp_dense(probs[1], T, layout=L1)
    other = assemble_qp_dense(probs[0], T, layout=L0)
    for name in ("P_full", "q", "G", "h", "P_band", "x_fixed"):
        np.testing.assert_array_equal(getattr(shared, name), getattr(fresh, name))
    assert shared.fixed_cost == fresh.fixed_cost
    assert not np.array_equal(other.q, shared.q)  # the fixed positions enter q: not shared
    np.testing.assert_array_equal(other.P_full, shared.P_full)  # P depends on the durations alone


@pytest.mark.parametrize("seed", range(4))
def test_a_later_round_starts_from_the_last_rounds_kkt_solution_bit_for_bit(seed, monkeypatch):
    # a later round of the same durations (checkpoints added) polishes from the working set the
    # last round ended on: its KKT system is the same, so its first solve is the kept solution
    # (QPWorkspace._kept_solution). Solved with and without it, over a search-like sequence of
    # durations, every solution is the same bit for bit, with fewer KKT factorisations
    from longtake.qp import QPWorkspace
    from longtake.qp import kkt
    rng = np.random.default_rng(100 + seed)  # the plans of test_dense_path_gives_the_sparse_solutions
    plan = random_walk_plan(rng, 5)
    start = np.array([[0.1, 0.2, 5.0], rng.normal(size=3), 0.3 * rng.normal(size=3)])
    pr = problem_from_plan(plan, start_state=start, speed_limits=np.full(5, 4.0))
    T = _durations(pr, rng)
    seq = [T] + [T * rng.uniform(0.85, 1.15, T.size) for _ in range(9)]
    n = [0]
    solve0 = kkt._DenseKKT.solve

    def counted(self, idx, *a, **k):
        n[0] += 1
        return solve0(self, idx, *a, **k)

    monkeypatch.setattr(kkt._DenseKKT, "solve", counted)
    runs = {}
    for reuse in (True, False):
        if not reuse:
            monkeypatch.setattr(QPWorkspace, "_kept_solution", lambda self, qp, w: None)
        n[0] = 0
        solver = MinJerkSolver(pr)
        sols = [solver.solve(Ti) for Ti in seq]
        runs[reuse] = (sols, n[0], sum(so.solves for so in sols) - len(seq))
    (a, na, later), (b, nb, _) = runs[True], runs[False]
    for sa, sb in zip(a, b):
        assert np.array_equal(sa.knot_states, sb.knot_states) and sa.n_checkpoints == sb.n_checkpoints
        assert np.array_equal(sa.trajectory.coefficients, sb.trajectory.coefficients)
    assert later > 0 and na < nb  # later rounds happened, and some started from the kept solution


def test_rows_of_a_changed_set_equal_the_rows_built_from_scratch():
    # a layout keeps the ball and speed-cut rows and the checkpoint rows of its last set
    # (Layout.rows: a set changes by one kind at a time); the rows of each set in a sequence
    # (a checkpoint added, a speed cut added, a checkpoint changed in place under a new key,
    # both changed) are those of a fresh layout, bit for bit
    rng = np.random.default_rng(0)
    plan = random_walk_plan(rng, 5, corridor_every=1)
    start = np.array([[0.2, -0.1, 5.1], [1.0, 0.4, 0.1], [0.3, 0.0, -0.2]])
    pr = problem_from_plan(plan, start_state=start, speed_limits=np.full(5, 5.0))
    T = _durations(pr, rng)
    cps = [np.array([[0.3, 0.0, 0.0, 0.0]]), np.zeros((0, 4)), np.array([[0.5, 0.0, 0.6, 0.8]]), np.zeros((0, 4)),
           np.zeros((0, 4))]
    cuts = {2: np.array([[0.6, 0.8, 0.0]])}
    sets = [(cps, cuts)]
    cps2 = list(cps)
    cps2[4] = np.array([[0.2, 1.0, 0.0, 0.0]])
    sets.append((cps2, cuts))
    cuts3 = {**cuts, 3: np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])}
    sets.append((cps2, cuts3))
    sets.append((None, cuts3))  # cps2 with a checkpoint changed in place (the solver's retry at the circle)
    sets.append((cps, cuts))
    L = Layout(pr)
    for i, (c, k) in enumerate(sets):
        if c is None:
            cps2[2][0, 1:] = [0.8, 0.0, 0.6]  # the same array object as in the last set: only its contents moved
            c = cps2
        a = assemble_qp_dense(pr, T, c, speed_cuts=k, layout=L, rows_key=i)
        b = assemble_qp_dense(pr, T, c, speed_cuts=k, layout=Layout(pr))
        for name in ("G", "h", "row_keys"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.G.shape[0] != assemble_qp_dense(pr, T, cps2, speed_cuts=cuts3, layout=L, rows_key=99).G.shape[0]
