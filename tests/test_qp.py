"""longtake.qp: every backend on shared known problems, against quadprog (an outside reference).

quadprog (Goldfarb-Idnani in C, a test-only dependency) solves
``min 1/2 x^T G x - a^T x  s.t.  C^T x >= b`` with the first ``meq`` rows equalities.
Tolerances: the exact backends (KKT, dual active set, DAQP) agree with it to 1e-8 relative (float64
factorisations of well-conditioned problems); OSQP, run here at eps 1e-9 with polishing, to 1e-6.
"""
import numpy as np
import pytest
import quadprog
import scipy.sparse as sp

from longtake.qp import (InfeasibleError, ProblemError, QPError, QuadraticProgram, SolverError, solve_daqp,
                         solve_dual_active_set, solve_kkt, solve_osqp)
from longtake.qp.kkt import BandedKKT, bandwidth, kkt_on_active_set

BACKENDS = {"kkt": (solve_kkt, 1e-8), "dual_active_set": (solve_dual_active_set, 1e-8), "daqp": (solve_daqp, 1e-8),
            "osqp": (solve_osqp, 1e-6)}


def _spd(rng, n, cond=10.0):
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return Q @ np.diag(np.geomspace(1.0, cond, n)) @ Q.T


def _known_problems():
    """name -> QuadraticProgram: equality-only, inequality-active, degenerate (dependent active rows),
    mixed equality + inequality, and a sparse banded one."""
    rng = np.random.default_rng(1)
    out = {}
    n = 8
    P = _spd(rng, n)
    out["equality_only"] = QuadraticProgram(P, rng.normal(size=n), A=rng.normal(size=(3, n)), b=rng.normal(size=3))
    # the unconstrained minimum x* = -P^-1 q violates half of the rows (they are placed through it)
    q = rng.normal(size=n)
    xs = np.linalg.solve(P, -q)
    G = rng.normal(size=(10, n))
    h = G @ xs + np.where(np.arange(10) % 2 == 0, -1.0, 1.0)
    out["inequality_active"] = QuadraticProgram(P, q, G, h)
    # degenerate: in 2-D, three rows through the optimum (1, 1) of min |x - (2, 2)|^2 s.t. x1 <= 1,
    # x2 <= 1, x1 + x2 <= 2 (the third is implied, its multiplier not unique), plus a duplicate row
    G2 = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    out["degenerate"] = QuadraticProgram(2 * np.eye(2), [-4.0, -4.0], G2, [1.0, 1.0, 2.0, 1.0])
    out["mixed"] = QuadraticProgram(P, q, G[:6], G[:6] @ xs - 0.5, A=rng.normal(size=(2, n)), b=rng.normal(size=2))
    # banded (a chain, like the knot-major min-jerk Hessian), sparse
    m = 80
    B = sp.diags([np.full(m, 4.0), np.full(m - 1, -1.0), np.full(m - 1, -1.0)], [0, 1, -1], format="csc")
    qb = rng.normal(size=m)
    xb = sp.linalg.spsolve(B, -qb)
    Gb = sp.csc_matrix(np.eye(m)[::7])
    out["banded"] = QuadraticProgram(B, qb, Gb, Gb @ xb - 0.2)
    return out


PROBLEMS = _known_problems()


def _quadprog(pr: QuadraticProgram) -> np.ndarray:
    d = pr.dense()
    C = np.vstack([d.A, -d.G]).T
    b = np.concatenate([d.b, -d.h])
    return quadprog.solve_qp(np.array(d.P), -np.array(d.q), C, b, d.n_eq)[0]


@pytest.mark.parametrize("backend", sorted(BACKENDS))
@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_backend_matches_quadprog(backend, name):
    solve, tol = BACKENDS[backend]
    pr = PROBLEMS[name]
    ref = _quadprog(pr)
    sol = solve(pr)
    scale = 1.0 + np.max(np.abs(ref))
    np.testing.assert_allclose(sol.x, ref, rtol=0, atol=tol * scale)
    assert pr.violation(sol.x) <= tol * scale
    assert pr.objective(sol.x) <= pr.objective(ref) + tol * scale * (1 + abs(pr.objective(ref)))
    if name != "equality_only":
        assert pr.violation(-np.linalg.solve(pr.dense().P, pr.q)) > 0.1  # the constraints matter
    if backend != "osqp" and pr.n_ineq:  # exact backends: stationarity with their multipliers
        d = pr.dense()
        assert np.all(sol.z >= 0)
        stat = d.P @ sol.x + d.q + d.G.T @ sol.z + d.A.T @ sol.y
        assert np.max(np.abs(stat)) <= 1e-7 * (1 + np.max(np.abs(d.q)))


def test_infeasible_problems_raise_typed_errors():
    # x <= -1 and -x <= -1 (x >= 1): no point; quadprog agrees
    pr = QuadraticProgram(np.eye(1), [0.0], [[1.0], [-1.0]], [-1.0, -1.0])
    with pytest.raises(ValueError, match="inconsistent"):
        _quadprog(pr)
    with pytest.raises(InfeasibleError):
        solve_dual_active_set(pr)
    with pytest.raises(InfeasibleError):
        solve_osqp(pr)
    with pytest.raises(InfeasibleError):
        solve_daqp(pr)
    with pytest.raises(SolverError):  # a primal polish cannot certify infeasibility: it gives up
        solve_kkt(pr)
    # inconsistent equalities
    pe = QuadraticProgram(np.eye(2), [0.0, 0.0], A=[[1.0, 1.0], [2.0, 2.0]], b=[1.0, 3.0])
    with pytest.raises(InfeasibleError, match="equality"):
        solve_dual_active_set(pe)


def test_dual_active_set_warm_start_from_the_optimal_set_takes_fewer_steps():
    pr = PROBLEMS["inequality_active"]
    cold = solve_dual_active_set(pr)
    warm = solve_dual_active_set(pr, working=cold.active)
    np.testing.assert_allclose(warm.x, cold.x, atol=1e-10)
    assert warm.iterations < cold.iterations and cold.active.sum() >= 2


@pytest.mark.parametrize("kwargs, match", [
    (dict(P=[[1.0, 2.0], [0.0, 1.0]], q=[0.0, 0.0]), "symmetric"),
    (dict(P=np.eye(2), q=[0.0]), "q must have 2"),
    (dict(P=np.eye(2), q=[0.0, np.nan]), "q must be finite"),
    (dict(P=np.eye(2), q=[0.0, 0.0], G=[[1.0, 0.0]]), "G and h"),
    (dict(P=np.eye(2), q=[0.0, 0.0], G=[[1.0, 0.0, 0.0]], h=[1.0]), "G must have 2 columns"),
    (dict(P=np.eye(2), q=[0.0, 0.0], G=[[1.0, 0.0]], h=[-np.inf]), "h must be finite or \\+inf"),
    (dict(P=np.eye(2), q=[0.0, 0.0], A=[[1.0, 0.0]], b=[np.inf]), "b must be finite"),
    (dict(P=np.ones((2, 3)), q=[0.0, 0.0]), "square"),
])
def test_quadratic_program_is_validated_on_construction(kwargs, match):
    with pytest.raises(ProblemError, match=match):
        QuadraticProgram(**kwargs)
    assert issubclass(ProblemError, QPError) and issubclass(QPError, ValueError)


def test_a_row_that_never_binds_may_be_plus_inf():
    pr = QuadraticProgram(np.eye(2), [-1.0, -1.0], [[1.0, 0.0], [0.0, 1.0]], [0.5, np.inf])
    for solve, tol in BACKENDS.values():
        np.testing.assert_allclose(solve(pr).x, [0.5, 1.0], atol=tol)


def test_banded_kkt_matches_dense_kkt_with_dependent_rows():
    """The banded Schur-complement KKT solve (large polishes) gives the dense LU's solution."""
    rng = np.random.default_rng(3)
    n, bw = 90, 8
    B = np.zeros((n, n))
    for d in range(bw + 1):
        B += np.diag(rng.normal(size=n - d), d)
    P = B @ B.T + n * np.eye(n)  # banded (bandwidth bw: B is upper banded), SPD
    assert bandwidth(sp.csc_matrix(P)) == bw == bandwidth(P)
    q = rng.normal(size=n)
    G = rng.normal(size=(6, n))
    G[5] = G[0] + G[1]  # a dependent row (as several faces at a polyhedron's vertex)
    h = G @ rng.normal(size=n)
    h[5] = h[0] + h[1]
    idx = np.array([0, 1, 3, 5])
    kb = BandedKKT(P, bw)
    assert kb.ok
    xb, lb = kb.solve(q, G, h, idx)
    xd, _ = kkt_on_active_set(P, q, G, h, idx)
    assert np.allclose(xb, xd, rtol=0, atol=1e-9 * np.max(np.abs(xd)))
    assert np.allclose(G[idx] @ xb, h[idx], atol=1e-9 * (1 + np.max(np.abs(h))))
    assert np.max(np.abs(P @ xb + q + G[idx].T @ lb)) < 1e-8 * (1 + np.max(np.abs(q)))


def test_workspaces_are_set_up_once_then_updated():
    """OSQP: a second QP of the same pattern updates the set-up problem (the same solver object),
    a new pattern sets up anew; DAQP: updated f and bounds give the new exact solution."""
    from longtake.qp import DaqpWorkspace, OsqpWorkspace

    pr = PROBLEMS["inequality_active"]
    d = pr.dense()
    P = sp.triu(sp.csc_matrix(d.P), format="csc")
    G = sp.csc_matrix(d.G)
    lo = np.full(d.n_ineq, -np.inf)
    ws = OsqpWorkspace(eps_abs=1e-9, eps_rel=1e-9, polishing=True, max_iter=20000)
    daqp_ws = DaqpWorkspace()
    daqp_ws.setup(d.P, d.q, d.G, d.h, lo)
    rng = np.random.default_rng(4)
    solvers = []
    for i in range(4):
        q = d.q + (0.0 if i == 0 else rng.normal(size=d.n))
        ref = _quadprog(QuadraticProgram(d.P, q, d.G, d.h))
        res = ws.solve_data(P, q, G, lo, d.h)
        solvers.append(ws._solver)
        np.testing.assert_allclose(res.x, ref, atol=1e-6 * (1 + np.abs(ref).max()))
        daqp_ws.update(f=q, upper=d.h, lower=lo)
        np.testing.assert_allclose(daqp_ws.solve().x, ref, atol=1e-8 * (1 + np.abs(ref).max()))
    assert all(o is solvers[0] for o in solvers) and ws.calls == 4 and daqp_ws.calls == 4
    ws.solve_data(P, d.q, G[:5], lo[:5], d.h[:5])  # fewer rows: another pattern
    assert ws._solver is not solvers[0]


def test_dense_kkt_of_a_working_set_from_the_whole_layout_is_bit_for_bit():
    # polish_active_set's dense solves lay out the KKT matrix of every row once and take each
    # working set's from it: the same numbers as assembling that system alone (_dense_kkt)
    from longtake.qp.kkt import _dense_kkt, _DenseKKT

    rng = np.random.default_rng(11)
    n, m = 12, 9
    A = rng.normal(size=(n, n))
    P = A @ A.T + n * np.eye(n)
    q, G, h = rng.normal(size=n), rng.normal(size=(m, n)), rng.normal(size=m)
    kkt = _DenseKKT(P, q, G, h)
    for idx in (np.zeros(0, dtype=np.int64), np.array([3]), np.array([0, 4, 8]), np.arange(m)):
        z = _dense_kkt(P, q, G[idx], h[idx], n, idx.size, 1e-10, 3)
        x, lam = kkt.solve(idx)
        assert np.array_equal(x, z[:n]) and np.array_equal(lam, z[n:])
        if idx.size:  # the rows of W hold with equality
            np.testing.assert_allclose(G[idx] @ x, h[idx], atol=1e-9)


@pytest.mark.parametrize("sparse", [False, True])
def test_a_warm_start_of_contradictory_dependent_rows_still_gives_the_optimum(sparse):
    """Rows 0 and 1 are parallel (x0 <= 1, 2 x0 <= 4): as a warm-start set their equalities
    contradict each other. The start on that set took least squares (x0 = 1.8, off both) and
    the method returned it as converged, violating row 0; it now starts from the empty set:
    the optimum (1, 1, 2), as quadprog and the cold start give it, whatever the warm start."""
    from longtake.qp import dual_active_set

    P, q = np.eye(3), -2.0 * np.ones(3)
    G, h = np.array([[1.0, 0, 0], [2.0, 0, 0], [0, 1.0, 0]]), np.array([1.0, 4.0, 1.0])
    want = quadprog.solve_qp(P, -q, -G.T, -h, 0)[0]
    np.testing.assert_allclose(want, [1.0, 1.0, 2.0], atol=1e-12)
    for warm in ([1, 1, 0], [1, 1, 1], [0, 1, 1], [0, 0, 0]):
        args = (sp.csc_matrix(P), q, sp.csr_matrix(G)) if sparse else (P, q, G)
        x, W, ok, _ = dual_active_set(*args, h, np.array(warm, dtype=bool))
        assert ok, warm
        np.testing.assert_allclose(x, want, atol=1e-12, err_msg=str(warm))
        assert np.all(G @ x <= h + 1e-12)
