"""Minimum-jerk QP (1): Hermite algebra, boundary conditions, optimality, corridors, balls."""
import numpy as np
import pytest
import scipy.sparse as sp

from longtake.planning.flight_plan import FlightPlan, Waypoint
from longtake.planning.corridor import ball_polyhedron, corridor_excursions
from longtake.planning.min_jerk import KnotKind, MinJerkError, MinJerkProblem, MinJerkSolver, problem_from_plan, solve_min_jerk
from longtake.planning.min_jerk.assembly import assemble_qp
from longtake.planning.min_jerk.hermite import hermite_jerk_hessians, hermite_position_weights
from longtake.planning.polynomial_maxima import batch_poly_max, bernstein_matrix, squared_norm_coeffs
from longtake.qp import dual_active_set, kkt_on_active_set
from longtake.planning.polynomial import PiecewisePolynomial, poly_max_on_interval, quintic_hermite

REL = 1e-9  # continuity / boundary tolerance, relative to the magnitude (float64 linear solves)


def _plan(points, types, radius=2.0, corridor=None, speed=4.0):
    wps = [Waypoint("W0", points[0])]
    for i, (p, t) in enumerate(zip(points[1:], types), start=1):
        wps.append(Waypoint(f"W{i}", p, t, radius=radius if t == "autonext" else None, speed=speed,
                            corridor=corridor))
    return FlightPlan(tuple(wps))


def test_jerk_hessian_equals_jerk_cost():
    rng = np.random.default_rng(0)
    for T in (0.3, 1.0, 4.7):
        s = rng.normal(size=(6, 3))
        pp = PiecewisePolynomial([T], quintic_hermite(*s, T)[None])
        H = hermite_jerk_hessians([T])[0]
        assert np.allclose(H, H.T)
        assert sum(s[:, a] @ H @ s[:, a] for a in range(3)) == pytest.approx(pp.jerk_cost(), rel=1e-11)


def test_position_weights_reproduce_the_quintic():
    rng = np.random.default_rng(1)
    s = rng.normal(size=(6, 3))
    T = 2.3
    pp = PiecewisePolynomial([T], quintic_hermite(*s, T)[None])
    tau = np.linspace(0, T, 7)
    W = hermite_position_weights(tau, np.full(7, T))
    np.testing.assert_allclose(W @ s, pp(tau), rtol=1e-12, atol=1e-12)


def test_batch_poly_max_equals_scalar_version():
    rng = np.random.default_rng(2)
    c = rng.normal(size=(40, 9))
    T = rng.uniform(0.1, 20.0, size=40)
    v, tau = batch_poly_max(c, T)
    for i in range(40):
        v1, _ = poly_max_on_interval(c[i], T[i])
        assert v[i] == pytest.approx(v1, rel=1e-9, abs=1e-9 * (1 + abs(v1)))
        assert 0.0 <= tau[i] <= T[i]


def test_ball_polyhedron_is_inscribed():
    rng = np.random.default_rng(3)
    for nf in (6, 14, 26):
        N, f = ball_polyhedron(nf)
        assert N.shape == (nf, 3)
        # random points of the polyhedron {N x <= f} (R = 1) lie in the unit ball; vertices reach it
        x = rng.normal(size=(20000, 3))
        x = x / np.max(N @ x.T, axis=0)[:, None] * f  # radial projection onto the boundary
        assert np.max(np.linalg.norm(x, axis=1)) <= 1.0 + 1e-12
        assert np.max(np.linalg.norm(x, axis=1)) > 0.99


def test_single_rest_to_rest_segment_is_the_classic_min_jerk():
    # known answer: p(s) = p0 + (p1 - p0)(10 s^3 - 15 s^4 + 6 s^5), s = t / T
    plan = _plan([[0, 0, 1], [4, -2, 3]], ["stop"])
    T = 3.0
    sol = solve_min_jerk(problem_from_plan(plan), [T])
    t = np.linspace(0, T, 11)
    s = t / T
    p = plan.positions[0] + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, plan.positions[1] - plan.positions[0])
    np.testing.assert_allclose(sol.trajectory(t), p, atol=1e-10)
    assert sol.osqp_calls == 0


def _check_c2(traj):
    for i in range(traj.n_segments - 1):
        for d in range(3):
            end = traj.segment_end_state(i, d)
            start = traj.evaluate(traj.knots[i + 1], d)
            assert np.allclose(end, start, rtol=REL, atol=REL * (1 + np.abs(end).max()))


def test_waypoint_types_boundary_conditions_and_continuity():
    pts = [[0, 0, 2], [10, 2, 3], [18, 10, 4], [20, 20, 5], [10, 26, 4], [0, 24, 2]]
    plan = _plan(pts, ["autonext", "lock", "stop", "autonext", "stop"], radius=1.5)
    pr = problem_from_plan(plan)
    sol = solve_min_jerk(pr, [4.0, 4.0, 4.0, 4.0, 4.0])
    X = sol.knot_states
    P = plan.positions
    for k, kind in enumerate(pr.kinds):
        scale = 1 + np.abs(P[k]).max()
        if kind is KnotKind.STOP:
            assert np.allclose(X[k, 0], P[k], atol=REL * scale)
            assert np.allclose(X[k, 1:], 0.0, atol=REL)
        elif kind is KnotKind.LOCK:
            assert np.allclose(X[k, 0], P[k], atol=REL * scale)
            assert np.linalg.norm(X[k, 1]) > 0.1  # passed, not stopped at
        elif kind is KnotKind.AUTONEXT:
            d = np.linalg.norm(X[k, 0] - P[k])
            assert sol.autonext_distance_m[k] == pytest.approx(d, abs=1e-12)
            assert d <= 1.5 * (1 + 1e-9)
    # the trajectory's knots are the knot states
    for k in range(pr.n_knots):
        for d in range(3):
            assert np.allclose(sol.trajectory.evaluate(sol.trajectory.knots[k], d) if k < pr.n_segments
                               else sol.trajectory.segment_end_state(k - 1, d), X[k, d], atol=1e-9 * (1 + np.abs(X[k, d]).max()))
    _check_c2(sol.trajectory)


def test_constrained_start_is_exact():
    pts = [[0, 0, 2], [10, 2, 3], [18, 10, 4]]
    plan = _plan(pts, ["autonext", "stop"])
    start = np.array([[0.3, -0.2, 2.1], [1.5, 0.5, 0.2], [0.4, -0.3, 0.0]])
    pr = problem_from_plan(plan, start_state=start)
    assert pr.kinds[0] is KnotKind.CONSTRAINED
    sol = solve_min_jerk(pr, [4.0, 4.0])
    for d in range(3):
        np.testing.assert_allclose(sol.trajectory.evaluate(0.0, d), start[d], atol=1e-12)


def _dense_kkt(pr, T):
    """Independent dense solve: all 9K knot variables, equalities as KKT rows."""
    K = pr.n_knots
    n = 9 * K
    H = np.zeros((n, n))
    Hs = hermite_jerk_hessians(T)
    for s in range(pr.n_segments):
        for a in range(3):
            idx = [9 * (s + j // 3) + 3 * (j % 3) + a for j in range(6)]
            H[np.ix_(idx, idx)] += Hs[s]
    rows, rhs = [], []
    for k, kind in enumerate(pr.kinds):
        nfix = {KnotKind.STOP: 9, KnotKind.LOCK: 3}.get(kind, 0)
        vals = np.concatenate([pr.positions[k], np.zeros(6)])
        for j in range(nfix):
            e = np.zeros(n)
            e[9 * k + j] = 1.0
            rows.append(e)
            rhs.append(vals[j])
    A = np.array(rows)
    KKT = np.block([[2 * H, A.T], [A, np.zeros((len(rows), len(rows)))]])
    z = np.linalg.solve(KKT, np.concatenate([np.zeros(n), rhs]))
    return z[:n], H


def test_equality_only_qp_equals_dense_kkt_and_is_minimal():
    pts = [[0, 0, 2], [10, 2, 3], [18, 10, 4], [20, 20, 5], [10, 26, 4]]
    plan = _plan(pts, ["lock", "lock", "stop", "lock"])
    pr = problem_from_plan(plan)
    T = np.array([3.0, 2.5, 4.0, 3.5])
    sol = solve_min_jerk(pr, T)
    assert sol.osqp_calls == 0
    x_ref, H = _dense_kkt(pr, T)
    np.testing.assert_allclose(sol.knot_states.reshape(-1), x_ref, rtol=1e-8, atol=1e-8)
    assert sol.cost == pytest.approx(sol.trajectory.jerk_cost(), rel=1e-10)
    # perturbing any free variable raises the exact jerk cost
    rng = np.random.default_rng(7)
    free = [9 * k + j for k, kind in enumerate(pr.kinds) for j in range(9)
            if (kind is KnotKind.LOCK and j >= 3)]
    for _ in range(10):
        x = x_ref.copy()
        x[free] += 1e-2 * rng.normal(size=len(free))
        X = x.reshape(-1, 3, 3)
        coef = np.stack([quintic_hermite(*X[s], *X[s + 1], T[s]) for s in range(len(T))])
        assert PiecewisePolynomial(T, coef).jerk_cost() > sol.cost


def test_active_set_solution_satisfies_kkt_against_random_feasible_points():
    pts = [[0, 0, 2], [10, 2, 3], [18, 10, 4], [20, 20, 5], [10, 26, 4]]
    plan = _plan(pts, ["autonext", "autonext", "autonext", "stop"], radius=1.0)
    pr = problem_from_plan(plan)
    T = np.array([3.0, 2.5, 4.0, 3.5])
    qp = assemble_qp(pr, T, [np.zeros(0)] * 4)
    x, W, ok, _ = dual_active_set(qp.P_full, qp.q, qp.G, qp.h, np.zeros(qp.G.shape[0], bool))
    assert ok
    assert np.all(qp.G @ x <= qp.h + 1e-9)
    f = lambda z: 0.5 * z @ (qp.P_full @ z) + qp.q @ z
    # convexity: every feasible point on a segment towards a random feasible point costs more
    rng = np.random.default_rng(3)
    for _ in range(20):
        y = x + rng.normal(size=x.size) * 0.05
        if np.all(qp.G @ y <= qp.h):
            assert f(y) >= f(x) - 1e-9 * abs(f(x))


def test_corridor_checkpoints_remove_every_excursion():
    # a tight zig-zag of locks: the unconstrained minimum-jerk path overshoots the corners
    pts = [[0, 0, 2], [10, 0, 2], [10, 10, 2], [0, 10, 2], [0, 20, 2]]
    T = np.full(4, 3.0)
    free = solve_min_jerk(problem_from_plan(_plan(pts, ["lock", "lock", "lock", "stop"])), T)
    plan = _plan(pts, ["lock", "lock", "lock", "stop"], corridor=0.3)
    pr = problem_from_plan(plan)
    # the unconstrained solution leaves the 0.3 m corridor
    exc0, _ = corridor_excursions(pr, free.trajectory.coefficients, T)
    assert exc0.max() > 0.05
    sol = solve_min_jerk(pr, T)
    assert sol.n_checkpoints > 0 and sol.max_corridor_excursion_m <= 1e-6
    # independent check by dense sampling of the distance to each leg's axis
    for s in range(4):
        A, B = plan.positions[s], plan.positions[s + 1]
        u = (B - A) / np.linalg.norm(B - A)
        t = sol.trajectory.knots[s] + np.linspace(0, T[s], 4001)
        r = sol.trajectory(t) - A
        dist = np.linalg.norm(r - np.outer(r @ u, u), axis=1)
        assert dist.max() <= 0.3 + 1e-6


def test_solver_reuse_with_new_durations_matches_a_fresh_solve():
    pts = [[0, 0, 2], [10, 2, 3], [18, 10, 4], [20, 20, 5], [10, 26, 4]]
    plan = _plan(pts, ["autonext", "lock", "autonext", "stop"], radius=1.5, corridor=2.0)
    pr = problem_from_plan(plan)
    solver = MinJerkSolver(pr)
    solver.solve(np.full(4, 3.0))
    T = np.array([2.5, 3.5, 3.0, 4.0])
    a = solver.solve(T)
    b = MinJerkSolver(pr).solve(T)
    # same optimum (checkpoint sets may differ; both are corridor-feasible minimisers)
    assert a.max_corridor_excursion_m <= 1e-6 and b.max_corridor_excursion_m <= 1e-6
    assert a.cost == pytest.approx(b.cost, rel=1e-3)


def test_bad_inputs_raise_typed_errors():
    with pytest.raises(MinJerkError, match="knot 0"):
        MinJerkProblem(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], ("lock", "stop"), [np.nan] * 2, [np.nan],
                       np.zeros((1, 2, 3)))
    plan = _plan([[0, 0, 2], [10, 2, 3]], ["stop"])
    with pytest.raises(MinJerkError, match="durations"):
        solve_min_jerk(problem_from_plan(plan), [0.0])


def test_osqp_solves_an_inequality_constrained_qp_and_the_polish_is_exact(monkeypatch):
    # small autonext balls: the equality-constrained optimum leaves them, so the balls bind
    pts = [[0, 0, 2], [10, 2, 3], [18, 10, 4], [20, 20, 5], [10, 26, 4]]
    plan = _plan(pts, ["autonext", "autonext", "autonext", "stop"], radius=0.5)
    pr = problem_from_plan(plan)
    T = np.array([3.0, 2.5, 4.0, 3.5])
    from longtake.planning.min_jerk import solver as mjs

    monkeypatch.setattr(mjs, "DENSE_MAX_VARS", 0)  # the sparse path (a dense one has no OSQP step)
    solver = MinJerkSolver(pr)
    sol = solver.solve(T)
    # a fresh solver has no previous active set: OSQP found it, the polish finished, no fallback
    assert sol.osqp_calls == 1 and solver.total_osqp_polish == 1 and solver.total_active_set == 0
    qp = assemble_qp(pr, T, solver.checkpoints)
    x = sol.knot_states.reshape(-1)[qp.free]
    assert np.any(qp.G @ x > qp.h - 1e-9)  # some ball binds
    # reference 1: the dual active-set method from a cold start (independent exact solver)
    x_ref, W, ok, _ = dual_active_set(qp.P_full, qp.q, qp.G, qp.h, np.zeros(qp.G.shape[0], bool))
    assert ok
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-9 * (1 + np.abs(x_ref).max()))
    # reference 2: KKT conditions on the true active set, multipliers >= 0, all rows hold
    xk, lam = kkt_on_active_set(qp.P_full, qp.q, sp.csr_matrix(qp.G), qp.h, np.flatnonzero(W))
    np.testing.assert_allclose(x, xk, rtol=0, atol=1e-9 * (1 + np.abs(xk).max()))
    assert np.all(lam >= -1e-9) and np.all(qp.G @ x <= qp.h + 1e-9)
    stat = qp.P_full @ x + qp.q + qp.G[np.flatnonzero(W)].T @ lam
    assert np.abs(stat).max() <= 1e-8 * (1 + np.abs(qp.q).max())


def test_batch_poly_max_interior_maximum():
    # -(t - 0.3)^2 on [0, 1]: interior maximum 0 at 0.3; t on [0, 2]: none inside (max at the end)
    c = np.array([[-0.09, 0.6, -1.0], [0.0, 1.0, 0.0]])
    vals, arg, inner = batch_poly_max(c, np.array([1.0, 2.0]), interior=True)
    assert vals == pytest.approx([0.0, 2.0]) and arg == pytest.approx([0.3, 2.0])
    assert inner[0] == pytest.approx(0.0, abs=1e-12) and inner[1] == -np.inf


def test_corridor_screen_by_control_points_agrees_with_root_finding():
    # random quintic segments around a corridor: the excursion with the convex-hull screen equals
    # the one from root-finding on every segment (the screen only skips certified-inside ones)
    rng = np.random.default_rng(3)
    S = 200
    T = rng.uniform(0.5, 5.0, S)
    coef = rng.normal(0.0, 0.4, (S, 3, 6)) / T[:, None, None] ** np.arange(6)
    coef[:, 0, 0] += rng.uniform(0, 10, S)
    axes = np.stack([np.zeros((S, 3)), np.tile([1.0, 0.0, 0.0], (S, 1))], axis=1)
    radii = rng.uniform(0.3, 1.5, S)
    pr = MinJerkProblem(np.zeros((S + 1, 3)) + np.arange(S + 1)[:, None] * [1.0, 0, 0], ("stop",) * (S + 1),
                        [np.nan] * (S + 1), radii, axes)
    exc, _ = corridor_excursions(pr, coef, T)
    # reference: exact maxima of the squared distance without any screen
    r = coef.copy()
    d2 = squared_norm_coeffs(r[:, 1:, :])
    ref = np.maximum(np.sqrt(np.maximum(batch_poly_max(d2, T)[0], 0.0)) - radii, 0.0)
    assert np.allclose(exc, ref, atol=1e-12)
    assert 0 < np.count_nonzero(ref) < S   # both kinds of segment are present


def test_subdivided_bernstein_pieces_reproduce_the_polynomial():
    # piece i of subdivided_bernstein_matrix(K, n): the Bernstein form of p on [i / n, (i + 1) / n]
    from math import comb

    from longtake.planning.corridor import subdivided_bernstein_matrix
    rng = np.random.default_rng(4)
    c = rng.normal(size=6)
    n = 5
    M = subdivided_bernstein_matrix(6, n)
    assert M.shape == (30, 6) and not M.flags.writeable
    for i in range(n):
        b = M[6 * i : 6 * i + 6] @ c
        for s_ in (0.0, 0.37, 1.0):
            basis = np.array([comb(5, j) * s_**j * (1 - s_) ** (5 - j) for j in range(6)])
            assert basis @ b == pytest.approx(np.polyval(c[::-1], (i + s_) / n), abs=1e-12)


def test_corridor_screen_certifies_an_arch_near_the_wall_without_roots(monkeypatch):
    # an arch up to 0.98 r from the axis: the whole segment's control points bulge out of the
    # cylinder (the root-finding was needed), each of the pieces' control points stay in: 0 m,
    # as the exact maximum says, and no root-finding
    import longtake.planning.corridor as corridor_mod

    T = np.array([4.0])
    sig = np.linspace(0.0, 1.0, 41)
    y = 0.98 * 4.0 * sig * (1.0 - sig)  # the peak 0.98 at sigma = 1/2
    ys = np.polynomial.polynomial.polyfit(sig, y, 5)
    coef = np.zeros((1, 3, 6))
    coef[0, 0, :2] = [0.0, 10.0 / T[0]]
    coef[0, 1] = ys / T[0] ** np.arange(6)
    axes = np.array([[[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]]])
    pr = MinJerkProblem(np.array([[0.0, 0, 0], [10.0, 0, 0]]), ("stop", "stop"), [np.nan, np.nan], [1.0], axes)
    ctrl_y = bernstein_matrix(6) @ ys
    assert np.max(np.abs(ctrl_y)) > 1.0  # the whole segment's screen cannot certify it
    exact = np.sqrt(batch_poly_max(squared_norm_coeffs(coef[:, 1:, :]), T)[0][0])
    assert 0.97 < exact < 1.0
    calls = []
    monkeypatch.setattr(corridor_mod, "batch_poly_max", lambda *a, **k: calls.append(a) or batch_poly_max(*a, **k))
    exc, _ = corridor_excursions(pr, coef, T)
    assert exc[0] == 0.0 and not calls
    # pushed out by 1 %: found by the roots, the exact excursion
    coef[0, 1] *= 1.0 / 0.97
    exc, _ = corridor_excursions(pr, coef, T)
    assert calls and exc[0] == pytest.approx(exact / 0.97 - 1.0, rel=1e-9)


def test_joint_solve_of_stop_separated_blocks_equals_the_split_solve():
    # split_at_stops=False: one QP (1) of the whole problem, the blocks the direct solution
    # violates finished alone by the warm dual active-set method, unchanged blocks cached. Over
    # a sequence of durations (the rows and active sets change: balls, corridor checkpoints,
    # knot-speed cuts), it gives the split solver's solution, block by block
    pts = [[0, 0, 3], [9, 3, 4], [16, -2, 5], [24, 4, 5], [30, -3, 4], [38, 2, 4], [44, -4, 3], [52, 3, 3]]
    types = ["autonext", "lock", "stop", "autonext", "autonext", "stop", "stop"]
    plan = _plan(pts, types, radius=1.2, corridor=1.5, speed=5.0)
    pr = problem_from_plan(plan, speed_limits=np.full(7, 5.0))
    split, joint = MinJerkSolver(pr), MinJerkSolver(pr, split_at_stops=False)
    assert joint.n_blocks == 3  # the last block, stop to stop, has no free variable
    rng = np.random.default_rng(7)
    T = np.array([2.5, 2.0, 2.2, 2.0, 1.8, 2.4, 2.6])
    for i in range(8):
        T = T * rng.uniform(0.8, 1.2, 7) if i % 3 else T.copy()
        if i == 5:
            T[:2] = [2.5, 2.0]  # a block back at earlier durations
        a, b = split.solve(T), joint.solve(T)
        np.testing.assert_allclose(b.knot_states, a.knot_states, rtol=0, atol=1e-7)
        np.testing.assert_allclose(b.corridor_excursion_m, a.corridor_excursion_m, atol=1e-7)
        assert b.cost == pytest.approx(a.cost, rel=1e-8)
        assert b.max_corridor_excursion_m <= 1e-6
    assert joint.total_active_set > 0  # the blocks were finished, not only solved directly
    assert sum(c.shape[0] for c in joint.checkpoints) > 0


def test_batch_poly_max_bernstein_screen_gives_the_root_finding_answers():
    # rows certified by their Bernstein coefficients (maximum at an end; with interior,
    # monotone) skip the root-finding: the answers are those of the roots on every row
    rng = np.random.default_rng(11)
    c = rng.normal(size=(400, 9))
    c[:150, 1:] *= 0.05          # near-linear rows: mostly certified
    c[150:200, 2:] = 0.0          # straight lines: monotone
    T = rng.uniform(0.2, 5.0, 400)
    for interior in (False, True):
        a = batch_poly_max(c, T, interior=interior)
        b = batch_poly_max(c, T, interior=interior, screen=False)
        np.testing.assert_allclose(a[0], b[0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(a[1], b[1], rtol=1e-9, atol=1e-9)
        if interior:
            np.testing.assert_array_equal(np.isfinite(a[2]), np.isfinite(b[2]))
            f = np.isfinite(a[2])
            np.testing.assert_allclose(a[2][f], b[2][f], rtol=1e-12, atol=1e-12)
    # the screen was used: the certified rows exist on both criteria
    B = (c * T[:, None] ** np.arange(9)) @ bernstein_matrix(9).T
    assert np.sum(np.max(B[:, 1:-1], axis=1) <= np.maximum(B[:, 0], B[:, -1])) > 100
    assert np.sum(np.all(np.diff(B, axis=1) >= 0, axis=1) | np.all(np.diff(B, axis=1) <= 0, axis=1)) >= 50


def test_the_assembled_qp_as_a_quadratic_program_matches_quadprog():
    """QPData.program() is a valid QuadraticProgram; quadprog (an outside Goldfarb-Idnani) and the
    cutting-plane solver's result agree on it when balls and corridor checkpoints bind."""
    import quadprog

    pts = [[0, 0, 2], [10, 2, 3], [18, 10, 4], [20, 20, 5], [10, 26, 4]]
    plan = _plan(pts, ["autonext", "lock", "autonext", "stop"], radius=0.5, corridor=0.8)
    pr = problem_from_plan(plan)
    T = np.array([3.0, 2.5, 4.0, 3.5])
    solver = MinJerkSolver(pr)
    sol = solver.solve(T)
    qp = assemble_qp(pr, T, solver.checkpoints, speed_cuts=solver.speed_cuts)
    prog = qp.program().dense()
    assert prog.n_ineq > 0 and prog.n == qp.free.size
    ref = quadprog.solve_qp(np.array(prog.P), -np.array(prog.q), -np.array(prog.G).T, -np.array(prog.h), 0)[0]
    x = sol.knot_states.reshape(-1)[qp.free]
    assert np.any(prog.G @ x > prog.h - 1e-9)  # some row binds
    np.testing.assert_allclose(x, ref, rtol=0, atol=1e-8 * (1 + np.abs(ref).max()))


def test_an_infeasible_qp_names_the_leg_whose_rows_cannot_hold():
    # a receding window from a state moving at 10 m/s across a 0.3 m corridor on its first leg:
    # the corridor's checkpoints cannot hold; the error names that leg (the window's 0-based
    # index: plan_window adds the window's first leg, and the CLI names it as the user counts it)
    wps = (Waypoint("W0", [0, 0, 5], "stop"), Waypoint("W1", [10, 0, 5], "lock", speed=3.0),
           Waypoint("W2", [20, 0, 5], "lock", speed=3.0, corridor=0.3), Waypoint("W3", [30, 0, 5], "stop", speed=3.0))
    plan = FlightPlan(wps)
    start = np.array([[10.0, 0, 5], [3.0, 10.0, 0], [0, 10.0, 0]])
    pr = problem_from_plan(plan, 1, 3, start_state=start)
    with pytest.raises(MinJerkError, match="infeasible.*of this leg") as err:
        MinJerkSolver(pr, initial_checkpoints=5).solve(np.array([0.5, 3.0]))
    assert err.value.leg == 0
