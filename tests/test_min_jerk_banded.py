"""A sparse QP (1) by the banded dual active set (step 0 of longtake.qp.QPWorkspace) against the
path before it (OSQP, the polish and sparse LU factorisations: ``BANDED_QP = False``), solve after solve.

Tolerance: knot states within 1e-9 of the larger one (both exact methods on the same QP; the
measured differences are 1e-13 to 1e-11, the rounding of two factorisations).
"""
import numpy as np
import pytest

from longtake.planning.min_jerk import MinJerkSolver, problem_from_plan
from longtake.planning.min_jerk import solver as mjs
from longtake.qp import QPWorkspace

from support import low_walk_plan


@pytest.mark.parametrize("seed,autonext", [(0, 0.0), (1, 0.5), (2, 0.3)])
def test_banded_path_gives_the_solutions_of_the_path_before(seed, autonext, monkeypatch):
    rng = np.random.default_rng(seed)
    n = 40
    plan = low_walk_plan(rng, n, autonext)
    pr = problem_from_plan(plan, speed_limits=np.full(n, 4.0))
    calls = {"solves": 0, "rebound": 0}
    next0 = QPWorkspace._kept_set

    def counted(*a):
        ws = next0(*a)
        calls["rebound"] += ws is not None
        calls["solves"] += 1
        return ws

    monkeypatch.setattr(QPWorkspace, "_kept_set", counted)
    with monkeypatch.context() as m:
        m.setattr(mjs, "BANDED_QP", False)
        old = MinJerkSolver(pr)
    new = MinJerkSolver(pr)
    assert new._layout.nf > 150 and not new.dense  # the sparse path
    L = np.linalg.norm(np.diff(pr.positions, axis=0), axis=1)
    T = L / 4.0 * rng.uniform(0.8, 1.3, n)
    for i in range(6):
        Ti = T * rng.uniform(0.85, 1.15, n) if i else T
        a, b = old.solve(Ti), new.solve(Ti)
        scale = 1.0 + np.abs(a.knot_states).max()
        assert np.max(np.abs(b.knot_states - a.knot_states)) <= 1e-9 * scale
        assert b.n_checkpoints == a.n_checkpoints and b.solves == a.solves
        assert abs(b.cost - a.cost) <= 1e-9 * (1.0 + abs(a.cost))
    # the banded path ran, rounds after the first went on from the last round's factor, and the
    # path before solved with OSQP (the two paths are different code)
    assert calls["solves"] > 6 and calls["rebound"] > 0 and new.total_osqp == 0 and old.total_osqp > 0
