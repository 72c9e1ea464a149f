"""longtake.qp.interleaved_kkt and dual_active_set_banded: KKT systems banded in knot order.

The problems are chains like QP (1) in knot-major order: P block-tridiagonal (6 variables per
knot, bandwidth 11), every row of G touching the 12 variables of one segment's two knots.
Tolerances: 1e-10 relative between the banded solves and dense float64 solves of the same
well-conditioned systems (both backward stable; measured 1e-14 to 1e-12), 1e-8 against quadprog
(Goldfarb-Idnani in C, the outside reference of tests/test_qp.py).
"""
import numpy as np
import pytest
import quadprog

from longtake.qp import (InfeasibleError, InterleavedKKT, KKTWorkingSet, dual_active_set, dual_active_set_banded)
from longtake.qp.kkt import BandedKKT

NV = 6  # variables per knot


def _chain_qp(seed: int, knots: int = 30, rows_per_segment: int = 3):
    """(P dense, band, q, G, h): a random chain QP whose unconstrained minimum violates about a
    third of the rows (so that the optimum has many active rows)."""
    rng = np.random.default_rng(seed)
    n = NV * knots
    L = np.zeros((n, n))
    for d in range(NV):
        L[np.arange(d, n), np.arange(n - d)] = rng.normal(size=n - d) * 0.3
    L[np.arange(n), np.arange(n)] = np.abs(L).sum(axis=1) + 0.5  # diagonally dominant: well conditioned
    P = L @ L.T  # bandwidth 2 (NV - 1) = 10 <= 11
    bw = 2 * NV - 1
    band = np.zeros((bw + 1, n))
    for d in range(bw + 1):
        band[bw - d, d:] = np.diagonal(P, d)
    q = rng.normal(size=n) * 5.0
    xs = np.linalg.solve(P, -q)
    rows = []
    for s in range(knots - 1):
        for _ in range(rows_per_segment):
            g = np.zeros(n)
            g[NV * s : NV * s + 2 * NV] = rng.normal(size=2 * NV)
            rows.append(g)
    G = np.array(rows)
    m = G.shape[0]
    h = G @ xs + np.where(rng.uniform(size=m) < 0.35, -1.0, 1.0) * rng.uniform(0.1, 1.0, m)
    return P, band, q, G, h


def _dense_kkt(P, G, idx, r1, r2):
    n, w = P.shape[0], idx.size
    K = np.zeros((n + w, n + w))
    K[:n, :n] = P
    K[n:, :n] = G[idx]
    K[:n, n:] = G[idx].T
    z = np.linalg.solve(K, np.concatenate([r1, r2]))
    return z[:n], z[n:]


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_working_set_solves_match_the_dense_kkt_through_adds_and_drops(seed):
    # a working set changed row by row (bordered updates, refactorised every 8 changes) solves
    # the KKT system of its current rows as a dense LU of that system does
    P, band, q, G, h = _chain_qp(seed)
    m = h.size
    rng = np.random.default_rng(100 + seed)
    kkt = InterleavedKKT(band, P, G)
    ws = KKTWorkingSet(kkt, rng.choice(m, 25, replace=False), kmax=8)
    r1 = rng.normal(size=P.shape[0])
    checked = refactors = 0
    for step in range(40):
        if step % 3 == 2 and ws.w > 5:
            ws.drop(int(rng.integers(ws.w)))
        else:
            ws.add(int(rng.choice(np.setdiff1d(np.arange(m), ws.active))))
        refactors += ws.k == 0
        idx = np.array(ws.active)
        r2 = h[idx]
        x, lam = ws.solve(r1, r2)
        xd, ld = _dense_kkt(P, G, idx, r1, r2)
        assert _rel(x, xd) < 1e-10 and _rel(lam, ld) < 1e-10
        xr, lr, ok = ws.solve_refined(r1, r2)
        assert ok and _rel(xr, xd) < 1e-12 and _rel(lr, ld) < 1e-12
        checked += 1
    assert checked == 40 and refactors >= 3  # the bordered path and the refactorisations both ran


def test_the_interleaved_band_is_narrow():
    # the point of the ordering: the KKT matrix's bandwidth is that of P plus the rows within a
    # row's span, not n
    P, band, q, G, h = _chain_qp(3, knots=60)
    f = InterleavedKKT(band, P, G).factor(np.arange(h.size))
    assert f.ok and f.N == P.shape[0] + h.size
    assert f.kl <= 2 * NV - 1 + 3 * 2 * NV + 2  # P's band, and the rows of about two segments


def _quadprog(P, q, G, h):
    return quadprog.solve_qp(P, -q, -G.T, -h, 0)[0]


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_banded_dual_active_set_is_the_schur_one_and_matches_quadprog(seed):
    # the same method with the same steps: from no warm start, from the optimal set and from a
    # perturbed one, the same x (1e-10), the same working set and step count as dual_active_set
    # (Cholesky factor of P, Schur complement), and quadprog's x (1e-8)
    P, band, q, G, h = _chain_qp(seed)
    m = h.size
    fac = BandedKKT(P, 2 * NV - 1)
    ref = _quadprog(P, q, G, h)
    x0, W0, ok0, s0 = dual_active_set(P, q, G, h, np.zeros(m, dtype=bool))
    assert ok0 and W0.sum() >= 10
    rng = np.random.default_rng(seed)
    flip = W0.copy()
    flip[rng.choice(m, 6, replace=False)] ^= True
    for warm in (np.zeros(m, dtype=bool), W0, flip):
        xa, Wa, oka, sa = dual_active_set(P, q, G, h, warm)
        xb, Wb, okb, sb = dual_active_set_banded(InterleavedKKT(band, P, G), q, h, warm, quad=fac.quad, kmax=8)
        assert oka and okb
        assert _rel(xb, xa) < 1e-10 and _rel(xb, ref) < 1e-8
        assert np.array_equal(Wa, Wb) and sa == sb
        assert np.all(G @ xb <= h + 1e-9 * (1 + np.abs(h)))
    assert sb < s0  # the warm start from a perturbed optimal set takes fewer steps than none


def test_banded_dual_active_set_certifies_infeasibility():
    P, band, q, G, h = _chain_qp(5)
    g = G[7]
    G2, h2 = np.vstack([G, g, -g]), np.concatenate([h, [-1.0, -1.0]])  # g x <= -1 and g x >= 1
    fac = BandedKKT(P, 2 * NV - 1)
    with pytest.raises(InfeasibleError):
        dual_active_set_banded(InterleavedKKT(band, P, G2), q, h2, np.zeros(h2.size, dtype=bool), quad=fac.quad)


def test_dependent_warm_start_rows_are_refused_not_solved_wrongly():
    # a warm start holding the same row twice makes the unregularised KKT matrix singular: the
    # method reports no convergence (its caller falls back to dual_active_set), never a wrong x
    P, band, q, G, h = _chain_qp(6)
    G2, h2 = np.vstack([G, G[3]]), np.concatenate([h, h[3:4]])
    warm = np.zeros(h2.size, dtype=bool)
    warm[[3, h2.size - 1]] = True
    fac = BandedKKT(P, 2 * NV - 1)
    x, W, ok, _ = dual_active_set_banded(InterleavedKKT(band, P, G2), q, h2, warm, quad=fac.quad)
    if ok:  # converged despite it: then it is the optimum
        assert _rel(x, _quadprog(P, q, G, h)) < 1e-8
    else:
        xs, Ws, oks, _ = dual_active_set(P, q, G2, h2, warm)  # the fallback solves it
        assert oks and _rel(xs, _quadprog(P, q, G, h)) < 1e-8


def test_a_working_set_rebound_onto_renumbered_rows_solves_as_a_fresh_one():
    # the next round of QP (1) for the same durations: rows added and the old ones renumbered
    # (their data kept); the rebound set keeps its factor and its changes and solves the KKT
    # system of the same rows as a set factorised anew on the new QP
    P, band, q, G, h = _chain_qp(7)
    m = h.size
    rng = np.random.default_rng(7)
    kkt = InterleavedKKT(band, P, G)
    ws = KKTWorkingSet(kkt, rng.choice(m, 20, replace=False), kmax=16)
    for j in rng.choice(np.setdiff1d(np.arange(m), ws.active), 4, replace=False):
        ws.add(int(j))
    ws.drop(0)
    assert ws.k == 5
    extra = rng.normal(size=(6, P.shape[0])) * (np.arange(P.shape[0]) < 2 * NV)  # local rows (segment 0)
    perm = rng.permutation(m + 6)  # new row i is old row perm[i] (>= m: an added row)
    Gall = np.vstack([G, extra])[perm]
    new_of_old = np.argsort(perm)[:m]
    kkt2 = InterleavedKKT(band, P, Gall)
    assert ws.rebind(kkt2, new_of_old) and ws.k == 5
    fresh = KKTWorkingSet(kkt2, ws.active)
    r1, r2 = rng.normal(size=P.shape[0]), rng.normal(size=ws.w)
    (x, lam), (xf, lf) = ws.solve(r1, r2), fresh.solve(r1, r2)
    assert _rel(x, xf) < 1e-10 and _rel(lam, lf) < 1e-10
    ws.add(int(np.flatnonzero(perm >= m)[0]))  # a row that is new in this round joins
    fresh = KKTWorkingSet(kkt2, ws.active)
    r2 = rng.normal(size=ws.w)
    (x, lam), (xf, lf) = ws.solve(r1, r2), fresh.solve(r1, r2)
    assert _rel(x, xf) < 1e-10 and _rel(lam, lf) < 1e-10
    gone = np.arange(m + 6)
    gone[ws.active[0]] = -1  # a row of the set removed: refused, the set left as it was
    before = list(ws.active)
    assert not ws.rebind(kkt2, gone) and ws.active == before


def test_the_band_patterns_kept_are_bounded_and_read_only():
    # a process planning whole plans of many sizes (a sweep, a fuzz run) kept the band pattern of
    # every size it met (0.2 MB each at 200 lock waypoints); the last few are kept, read only, and
    # a size met again after its pattern was dropped still solves right
    from longtake.qp import interleaved_kkt as ik

    ik._band_entries.cache_clear()
    first = None
    for knots in range(8, 22):
        P, band, q, G, h = _chain_qp(knots, knots=knots)
        InterleavedKKT(band, P, G)  # its band pattern kept
        first = first or (P, band, G, h)
    assert ik._band_entries.cache_info().currsize <= 8
    rows, cols = ik._band_entries(band.shape[0] - 1, band.shape[1])
    assert not rows.flags.writeable and not cols.flags.writeable
    P, band, G, h = first
    idx = np.arange(0, h.size, 3)
    ws = KKTWorkingSet(InterleavedKKT(band, P, G), idx)
    r1 = np.ones(P.shape[0])
    x, lam = ws.solve(r1, h[idx])
    xd, ld = _dense_kkt(P, G, idx, r1, h[idx])
    assert _rel(x, xd) < 1e-10 and _rel(lam, ld) < 1e-10


@pytest.mark.parametrize("seed", [32, 162, 172, 267, 270])
def test_contradictory_dependent_warm_starts_are_not_called_infeasible(seed):
    # chain QPs with scaled copies of a few rows (parallel, other bounds) and a random warm start
    # holding some of both: the KKT matrix of that start is singular, but rounding left tiny
    # pivots (1e-17 of the largest) rather than a zero, and the method went on from its noise to
    # report these feasible QPs infeasible. Such a factor now counts as singular: not converged
    # (the caller's fallback, dual_active_set, then gives quadprog's optimum), never infeasible
    rng = np.random.default_rng(seed)
    P, band, q, G, h = _chain_qp(seed, knots=int(rng.integers(3, 25)), rows_per_segment=int(rng.integers(1, 6)))
    m = h.size
    extra = []
    for _ in range(int(rng.integers(0, 4))):
        j = int(rng.integers(m))
        extra.append((G[j] * rng.uniform(0.5, 2), h[j]))
    G = np.vstack([G] + [g[None] for g, _ in extra])
    h = np.concatenate([h, [b for _, b in extra]])
    warm = rng.uniform(size=h.size) < rng.uniform(0, 0.6)
    kmax = int(rng.integers(2, 33))
    ref = _quadprog(P, q, G, h)
    x, W, ok, _ = dual_active_set_banded(InterleavedKKT(band, P, G), q, h, warm,
                                         quad=BandedKKT(P, 2 * NV - 1).quad, kmax=kmax)
    if ok:
        assert _rel(x, ref) < 1e-8
    xs, Ws, oks, _ = dual_active_set(P, q, G, h, warm)
    assert oks and _rel(xs, ref) < 1e-8
