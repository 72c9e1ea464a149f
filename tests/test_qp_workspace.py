"""longtake.qp.QPWorkspace on QPs of its own (the cascade and its warm-start key) and the one
Goldfarb-Idnani loop on both working sets.

Tolerances: solutions against the unwarmed dual active set within 1e-9 of their size (both exact
methods on the same QP); a polish from a kept KKT solution gives the same solution bit for bit.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from longtake.qp import (BandedKKT, InfeasibleError, InterleavedKKT, KKTWorkingSet, QPWorkspace, QuadraticProgram,
                         dual_active_set, dual_active_set_banded, solve_dual_active_set)
from longtake.qp.interleaved_kkt import BandedWorkingSet


class _DenseQP:
    """The QP a workspace takes, on dense arrays (row keys 0..m-1)."""

    def __init__(self, P, q, G, h):
        self.P_full, self.q, self.G, self.h = P, q, G, h
        self.row_keys = np.arange(h.size, dtype=np.int64)
        self.P_band = None
        self._values: dict = {}

    def p_values(self) -> dict:
        return self._values

    def sparse(self):
        Pc = sp.csc_matrix(self.P_full)
        qp = _DenseQP(Pc, self.q, sp.csc_matrix(self.G), self.h)
        qp.P = sp.triu(Pc, format="csc")
        return qp


def _random_qp(seed: int, n: int = 8, m: int = 14) -> _DenseQP:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    P = A @ A.T + np.eye(n)
    q = rng.normal(size=n)
    G = rng.normal(size=(m, n))
    x_free = np.linalg.solve(P, -q)
    x_feasible = x_free + 2.0 * rng.normal(size=n)  # every row holds there: the QP is feasible
    h = G @ x_feasible + rng.uniform(0.0, 0.5, m)  # and some of them cut the free minimum off
    return _DenseQP(P, q, G, h)


@pytest.mark.parametrize("seed", range(5))
def test_the_cascade_gives_the_exact_solution_and_a_kept_polish_under_its_key(seed):
    qp = _random_qp(seed)
    x0 = np.linalg.solve(qp.P_full, -qp.q)
    assert np.any(qp.G @ x0 > qp.h)  # the free minimum violates a row: the cascade has work to do
    want = solve_dual_active_set(QuadraticProgram(qp.P_full, qp.q, qp.G, qp.h))
    ws = QPWorkspace()
    ws.new_epoch()
    groups = np.arange(qp.h.size)
    x, W = ws.solve(qp, x0, None, None, groups)
    scale = 1.0 + np.abs(want.x).max()
    assert np.max(np.abs(x - want.x)) <= 1e-9 * scale
    assert np.all(qp.G @ x <= qp.h + 1e-9 * (1 + np.abs(qp.h)))
    assert ws.total_active_set == 1 and ws.total_polish == 1 and ws.total_osqp == 0
    # the same QP again from its active set: the warm polish finishes, from the kept KKT solution
    assert ws._kept_solution(qp, W) is not None
    x2, W2 = ws.solve(qp, x0, None, W, groups)
    assert np.array_equal(x2, x) and np.array_equal(W2, W) and ws.total_warm_polish == 1
    # a new epoch (other values of P, q) or rows changed under their keys: nothing kept applies
    ws.rows_changed()
    assert ws._kept_solution(qp, W) is None
    ws.solve(qp, x0, None, W, groups)
    assert ws._kept_solution(qp, W) is not None
    ws.new_epoch()
    assert ws._kept_solution(qp, W) is None and ws.key[1] == 1


def test_an_infeasible_qp_is_certified():
    # x_0 >= 1 and x_0 <= -1 cannot both hold
    P = np.eye(2)
    G = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    h = np.array([-1.0, -1.0, 5.0])
    qp = _DenseQP(P, np.zeros(2), G, h)
    ws = QPWorkspace()
    with pytest.raises(InfeasibleError):
        ws.solve(qp, np.zeros(2), None, None, np.arange(3))
    # the blocks' form reports it as not converged instead, for the caller's fallbacks
    x, W, ok = ws.active_set(P, np.zeros(2), G, h, np.zeros(3, dtype=bool), certify=False)
    assert not ok and ws.total_active_set == 1


def _chain(seed: int, knots: int = 25, nv: int = 4, rows_per_segment: int = 3):
    """A block-tridiagonal P (bandwidth 2 nv - 1) and rows local to a segment, some violated."""
    rng = np.random.default_rng(seed)
    n = nv * knots
    L = np.zeros((n, n))
    for d in range(nv):  # L lower-banded: P = L L^T has bandwidth 2 nv - 2, positive definite
        L[np.arange(d, n), np.arange(0, n - d)] = rng.normal(scale=0.3, size=n - d) if d else 2.0 + rng.random(n)
    P = L @ L.T
    bw = 2 * nv - 1
    band = np.zeros((bw + 1, n))  # the upper band, solveh_banded's storage
    for d in range(bw + 1):
        band[bw - d, d:] = np.diag(P, d)
    q = rng.normal(size=n)
    rows = []
    for s in range(knots - 1):
        for _ in range(rows_per_segment):
            g = np.zeros(n)
            g[s * nv : (s + 2) * nv] = rng.normal(size=2 * nv)
            rows.append(g)
    G = np.array(rows)
    x0 = np.linalg.solve(P, -q)
    h = G @ x0 - rng.uniform(-0.3, 1.0, G.shape[0])
    return P, band, q, G, h


@pytest.mark.parametrize("seed", range(3))
def test_one_loop_on_both_working_sets_takes_the_same_steps(seed):
    # the Schur-complement and the banded KKT working sets under the one loop: the same number
    # of steps, the same final working set, the same x to the rounding of two factorisations
    P, band, q, G, h = _chain(seed)
    f = BandedKKT.from_band(band, sp.csc_matrix(P))
    W0 = np.zeros(h.size, dtype=bool)
    xa, Wa, oka, sa = dual_active_set(P, q, G, h, W0)
    kkt = InterleavedKKT(band, sp.csc_matrix(P), sp.csr_matrix(G))
    xb, Wb, okb, sb = dual_active_set_banded(kkt, q, h, W0, quad=f.quad)
    assert oka and okb and sa == sb and np.array_equal(Wa, Wb)
    assert np.max(np.abs(xa - xb)) <= 1e-8 * (1.0 + np.abs(xa).max())
    # the banded working set's interface: a row's direction is a KKT solve on the set
    ws = BandedWorkingSet(KKTWorkingSet(kkt, np.flatnonzero(Wb)), f.quad, 32)
    assert ws.w == int(Wb.sum()) and ws.ok
    p = int(np.flatnonzero(~Wb)[0])
    row, apzp = ws.row(p)
    z, r = ws.direction(row)
    assert apzp > 0 and np.isclose(float(ws.row_dot(row, z)), -(G[p] @ np.linalg.solve(P, G[p]))
                                   + float(G[p] @ np.linalg.solve(P, G[Wb].T @ r)), rtol=1e-6, atol=1e-9)
