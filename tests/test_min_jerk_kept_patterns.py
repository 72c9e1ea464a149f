"""What the sparse QP (1) keeps between assemblies (the whole plan's path, bench/results/horizon.md 4h):
the rows of a checkpoint / cut set kept under the solver's key, G's CSR pattern and its row spans
kept with the rows, P's band entries kept per durations. Each is checked bit for bit against what
a fresh assembly (a new Layout, the set compared by its bytes) and a fresh conversion give, on
every QP (1) a solver assembles over a sequence of durations of a random problem (the rows
growing with checkpoints, speed and ground cuts as the search of (2) makes them grow)."""
import numpy as np
import pytest

import longtake.planning.min_jerk.solver as mj
from longtake.planning.min_jerk import MinJerkSolver, problem_from_plan
from longtake.planning.min_jerk.assembly import Layout, assemble_qp
from longtake.qp import InterleavedKKT, KKTWorkingSet
from longtake.qp.interleaved_kkt import band_upper_entries, csr_row_spans

from support import low_walk_plan  # the same seeded random walks as test_min_jerk_banded


def _same_sparse(a, b):
    assert a.shape == b.shape and a.format == b.format
    for name in ("indptr", "indices", "data"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("seed,autonext", [(0, 0.0), (1, 0.5), (2, 0.3)])
def test_kept_rows_and_patterns_equal_fresh_ones_bit_for_bit(seed, autonext, monkeypatch):
    rng = np.random.default_rng(seed)
    n = 40
    pr = problem_from_plan(low_walk_plan(rng, n, autonext), speed_limits=np.full(n, 4.0))
    seen = {"qps": 0, "rows_sizes": set()}
    assemble0 = mj.assemble_qp

    def checked(problem, T, checkpoints, **kw):
        qp = assemble0(problem, T, checkpoints, **kw)
        assert kw.get("rows_key") is not None  # the solver keys its row sets
        fresh = assemble_qp(problem, T, [c.copy() for c in checkpoints],
                            speed_cuts={k: c.copy() for k, c in kw["speed_cuts"].items()},
                            ground_cuts=[c.copy() for c in kw["ground_cuts"]], layout=Layout(problem))
        for name in ("P_full", "P", "G"):
            _same_sparse(getattr(qp, name), getattr(fresh, name))
        for name in ("q", "h", "row_keys", "P_band", "free", "x_fixed"):
            np.testing.assert_array_equal(getattr(qp, name), getattr(fresh, name))
        # G's CSR from the kept pattern: the conversion's arrays; its row spans: the conversion's
        Gc, spans = qp.g_csr()
        ref = fresh.G.tocsr()
        _same_sparse(Gc, ref)
        for x, y in zip(spans, csr_row_spans(ref.indptr, ref.indices)):
            np.testing.assert_array_equal(x, y)
        # the KKT systems' data from the kept parts: those of a KKT built from scratch
        k_kept = InterleavedKKT(qp.P_band, qp.P_full, Gc, band_entries=band_upper_entries(qp.P_band), row_spans=spans)
        k_new = InterleavedKKT(fresh.P_band, fresh.P_full, fresh.G)
        for name in ("pr", "pc", "pv", "gr", "hi"):
            np.testing.assert_array_equal(getattr(k_kept, name), getattr(k_new, name))
        _same_sparse(k_kept.G, k_new.G)
        seen["qps"] += 1
        seen["rows_sizes"].add(qp.G.shape[0])
        return qp

    monkeypatch.setattr(mj, "assemble_qp", checked)
    solver = MinJerkSolver(pr)
    assert not solver.dense and solver._layout.nf > 150  # the sparse (banded) path
    L = np.linalg.norm(np.diff(pr.positions, axis=0), axis=1)
    T = L / 4.0 * rng.uniform(0.8, 1.3, n)
    for i in range(6):
        solver.solve(T * rng.uniform(0.7, 1.15, n) if i else T * 0.7)
    # several rounds, and row sets that grew (checkpoints or cuts added)
    assert seen["qps"] > 6 and len(seen["rows_sizes"]) > 1


def test_p_band_entries_kept_per_durations():
    # the band entries the workspace's banded solve keeps in the durations' dict are those of that P
    rng = np.random.default_rng(3)
    n = 30
    pr = problem_from_plan(low_walk_plan(rng, n, 0.0), speed_limits=np.full(n, 4.0))
    L = Layout(pr)
    T = np.linalg.norm(np.diff(pr.positions, axis=0), axis=1) / 4.0
    a = assemble_qp(pr, T, None, layout=L)
    b = assemble_qp(pr, T, None, layout=L)
    assert a.p_values() is b.p_values()  # the same durations: one dict
    c = assemble_qp(pr, T * 1.1, None, layout=L)
    assert c.p_values() is not a.p_values()
    r, col, v = band_upper_entries(c.P_band)
    P = c.P_full.toarray()
    np.testing.assert_array_equal(v, P[r, col])
    assert np.all(col >= r) and np.count_nonzero(np.triu(P)) == v.size


def _chain(seed, knots=30, nv=6, rows_per_segment=3):
    """(P, band, G): a random block-tridiagonal P (bandwidth 2 nv - 1) and rows local to a segment."""
    rng = np.random.default_rng(seed)
    n = nv * knots
    L = np.zeros((n, n))
    for d in range(nv):
        L[np.arange(d, n), np.arange(n - d)] = rng.normal(size=n - d) * 0.3
    L[np.arange(n), np.arange(n)] = np.abs(L).sum(axis=1) + 0.5
    P = L @ L.T
    bw = 2 * nv - 1
    band = np.zeros((bw + 1, n))
    for d in range(bw + 1):
        band[bw - d, d:] = np.diagonal(P, d)
    G = np.zeros(((knots - 1) * rows_per_segment, n))
    for s in range(knots - 1):
        G[s * rows_per_segment : (s + 1) * rows_per_segment, nv * s : nv * s + 2 * nv] = \
            rng.normal(size=(rows_per_segment, 2 * nv))
    return P, band, G


@pytest.mark.parametrize("seed", range(4))
def test_bordered_columns_kept_flat_give_each_change_its_own_sequential_sum(seed):
    # V^T u of the changes kept in flat arrays (appended, removed, relabelled) is, bit for bit,
    # each change's own entries summed in their order from 0 (what the columns concatenated in
    # change order gave), through random adds and drops of rows, with undone drops
    P, band, G = _chain(seed)
    kkt = InterleavedKKT(band, P, G)
    rng = np.random.default_rng(50 + seed)
    m = G.shape[0]
    ws = KKTWorkingSet(kkt, rng.choice(m, 20, replace=False), kmax=64)
    checked = 0
    for _ in range(50):
        if ws.w and rng.uniform() < 0.45:
            ws.drop(int(rng.integers(ws.w)))
        else:
            out = np.setdiff1d(np.arange(m), ws.active)
            ws.add(int(rng.choice(out)))
        if not ws.k:
            continue
        b = ws.base
        u = rng.normal(size=b.N)
        ref = np.zeros(ws.k)
        for i, (j, added) in enumerate(zip(ws._crow, ws._cadd)):
            if added:
                cols, vals = kkt.row(j)
                idx, val = b.pos_var[cols], vals
            else:
                idx, val = np.array([b.rowpos[j]]), np.ones(1)
            acc = 0.0
            for a_, v_ in zip(u[idx], val):
                acc += a_ * v_
            ref[i] = acc
        np.testing.assert_array_equal(ws._vt(u), ref)
        checked += 1
    assert checked > 30 and ws.k > 5


def test_g_x_by_the_kernel_equals_the_matrix_product():
    P, band, G = _chain(7)
    kkt = InterleavedKKT(band, P, G)
    x = np.random.default_rng(1).normal(size=P.shape[0])
    np.testing.assert_array_equal(kkt.gx(x), kkt.G @ x)


@pytest.mark.parametrize("seed", range(5))
def test_member_equals_isin(seed):
    from longtake.planning.min_jerk.joint import member

    rng = np.random.default_rng(seed)
    keys = np.unique(rng.integers(0, 1 << 42, 900)).astype(np.int64)
    rng.shuffle(keys)
    for act in (rng.choice(keys, 170, replace=False), np.concatenate([rng.choice(keys, 60), rng.integers(0, 1 << 42, 40)]),
                keys[:3], np.array([keys.max() + 1, keys.min() - 1])):
        np.testing.assert_array_equal(member(keys, act.astype(np.int64)), np.isin(keys, act))


@pytest.mark.parametrize("seed", range(3))
def test_drop_and_refactor_is_the_drops_then_a_refactorisation(seed):
    # the set, its order and its solves bit for bit those of drop() row by row (bordered columns,
    # refactorisations past kmax) followed by refactor(), from a set that already has changes
    P, band, G = _chain(seed)
    rng = np.random.default_rng(80 + seed)
    m = G.shape[0]
    start = rng.choice(m, 40, replace=False)
    extra = rng.choice(np.setdiff1d(np.arange(m), start), 5, replace=False)
    sets = []
    for fast in (False, True):
        ws = KKTWorkingSet(InterleavedKKT(band, P, G), start, kmax=8)
        for j in extra:
            ws.add(int(j))
        ks = sorted(np.random.default_rng(seed).choice(ws.w, 20, replace=False).tolist(), reverse=True)
        if fast:
            ws.drop_and_refactor(ks)
        else:
            for k in ks:
                ws.drop(k)
            ws.refactor()
        sets.append(ws)
    a, b = sets
    assert a.active == b.active and a.k == b.k == 0
    np.testing.assert_array_equal(a.src, b.src)
    r1 = rng.normal(size=P.shape[0])
    r2 = rng.normal(size=a.w)
    for x, y in zip(a.solve(r1, r2), b.solve(r1, r2)):
        np.testing.assert_array_equal(x, y)
