"""QP backends on the QPs the project actually solves: DAQP against the hand-written ones (issue 11).

Run: ``.venv/bin/python bench/bench_qp.py [--quick]`` (needs ``pip install daqp``; not a dependency
unless it wins, see bench/results/qp.md).

1. Dense blocks of the min-jerk QP (1): an N = 200 seeded random plan (bench_planning.random_plan)
   is planned whole and with a receding horizon N_H = 5, and every call the planner makes to the
   dual active-set method on a dense block is logged (its P, q, G, h and warm-start set). Each
   logged block is then solved again, from the same warm start, by the hand-written Goldfarb-Idnani
   method (``longtake.qp.dual_active_set``) and by DAQP (``daqp.solve``, rows of the warm start
   marked active); the figures are the summed best-of-3 times and their ratio, and the largest
   difference of the two solutions.
2. The constrained heading MPC (5): the 30 s reference of bench_camera_control under
   |r| <= 0.45 rad/s, |r_dot| <= 2 rad/s^2 (the FOH variant and full rate); every QP that reaches
   the solver (``l <= A dU <= u``; 5 variables at FOH) is logged and solved again in flight order
   by OSQP as the MPC ran it before (one workspace, updated, warm-started, polished, eps 1e-4,
   max_iter 20000), by DAQP (cold; warm from the previous active set; a workspace set up once and
   updated, as the MPC now runs it) and by the hand-written dual active set (warm from the
   previous active set), each solution compared with the exact one.

Ratios are against the baseline measured in the same process; absolute times depend on the load.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import daqp  # noqa: E402

import longtake.qp.workspace as mj  # noqa: E402  (the dense dual active-set calls of QP (1))
from longtake.qp import DaqpWorkspace, QPError, dual_active_set  # noqa: E402
from longtake.qp.osqp_backend import OsqpWorkspace  # noqa: E402

DAQP_TOL = dict(primal_tol=1e-9)  # the hand-written method's feasibility tolerance (relative 1e-9)


def _best(fn, repeats: int = 3) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _daqp(P, q, G, h, W0=None, lower=None):
    lo = np.full(h.size, -1e30) if lower is None else lower
    sense = np.zeros(h.size, dtype=np.int32)
    if W0 is not None:
        sense[np.asarray(W0, dtype=bool)] = 1
    x, _, flag, info = daqp.solve(P, q, G, h, lo, sense, **DAQP_TOL)
    return np.asarray(x), flag, np.asarray(info["lam"])


# ------------------------------------------------------------------ 1. min-jerk blocks
def _gi_or_none(P, q, G, h, W0, kw):
    try:
        return dual_active_set(P, q, G, h, W0, **kw)
    except QPError:
        return None


def log_min_jerk_blocks(horizon, n_legs: int, seed: int) -> tuple[list, float]:
    """Plan and log every dense dual active-set call: [(P, q, G, h, W0, max_iter), ...], planning s."""
    import bench_planning as bp
    from longtake.planning import plan_trajectory

    log = []
    inner = mj.dual_active_set

    def logging(P, q, G, h, working, **kw):
        if isinstance(P, np.ndarray):
            log.append((P.copy(), q.copy(), np.array(G, dtype=float), h.copy(), np.array(working, bool), kw))
        return inner(P, q, G, h, working, **kw)

    mj.dual_active_set = logging
    try:
        t0 = time.perf_counter()
        plan_trajectory(bp.random_plan(n_legs, seed), horizon=horizon)
        wall = time.perf_counter() - t0
    finally:
        mj.dual_active_set = inner
    return log, wall


def bench_blocks(quick: bool) -> None:
    n_legs = 60 if quick else 200
    print(f"1. dense blocks of the min-jerk QP (1), N = {n_legs} random plan (seed 0)")
    for horizon in (None, 5):
        log, wall = log_min_jerk_blocks(horizon, n_legs, 0)
        sizes = np.array([(b[0].shape[0], b[2].shape[0], int(b[4].sum())) for b in log]).reshape(-1, 3)
        t_gi = t_dq = 0.0
        worst = 0.0
        fails = 0
        infeasible = [0, 0]
        for P, q, G, h, W0, kw in log:
            tg, res = _best(lambda: _gi_or_none(P, q, G, h, W0, kw))
            td, (xd, flag, _) = _best(lambda: _daqp(P, q, G, h, W0))
            t_gi += tg
            t_dq += td
            infeasible[0] += res is None
            infeasible[1] += flag == -1
            if res is None or not res[2] or flag != 1:
                fails += res is not None or flag != -1  # both certified infeasible: agreed
                continue
            xg = res[0]
            worst = max(worst, float(np.max(np.abs(xd - xg))) / (1.0 + float(np.max(np.abs(xg)))))
        name = "whole plan" if horizon is None else f"N_H = {horizon}"
        print(f"  {name}: planning {wall:.2f} s, {len(log)} dense block solves; variables n "
              f"{sizes[:, 0].min()}-{sizes[:, 0].max()} (median {int(np.median(sizes[:, 0]))}), rows m "
              f"{sizes[:, 1].min()}-{sizes[:, 1].max()} (median {int(np.median(sizes[:, 1]))}), warm-start rows "
              f"median {int(np.median(sizes[:, 2]))}")
        print(f"    hand-written dual active set {t_gi * 1e3:8.1f} ms, DAQP {t_dq * 1e3:8.1f} ms: DAQP / hand-written "
              f"= {t_dq / t_gi:.2f}; largest |x_DAQP - x| / (1 + |x|) = {worst:.1e}")
        print(f"    infeasible blocks (the planner then drops its newest cuts): hand-written {infeasible[0]}, DAQP "
              f"{infeasible[1]}; disagreements {fails}")


# ------------------------------------------------------------------ 2. heading MPC
def log_mpc_qps(variant: str, seconds: float):
    """Run the constrained heading chain; log every QP that reaches the solver: H, A, [(q, l, u), ...]."""
    from bench_camera_control import T_S, camera_reference

    from longtake.control.heading import HeadingController, run_chain
    from longtake.control.mpc import HeadingConstraints
    from longtake.control.tuning import load_tuned_settings

    s = load_tuned_settings(None).with_variant(variant)
    c = HeadingController(s, HeadingConstraints(r_max=0.45, r_dot_max=2.0))
    mpc = c.mpc
    ws = mpc._solver
    log = []
    update = ws.update

    def logging_update(**data):
        log.append((data["f"].copy(), data["lower"].copy(), data["upper"].copy()))
        update(**data)

    ws.update = logging_update
    run_chain(c, np.arange(0.0, seconds, T_S), camera_reference())
    from longtake.control.mpc import qp_matrices
    H, _ = qp_matrices(mpc.pred, mpc.shape.q, mpc.shape.mu_u)
    return H, mpc._Ad.copy(), log


def bench_mpc(quick: bool) -> None:
    import scipy.sparse as sp

    seconds = 10.0 if quick else 30.0
    print(f"\n2. constrained heading MPC (5), {seconds:.0f} s reference, |r| <= 0.45 rad/s, |r_dot| <= 2 rad/s^2")
    for variant in ("foh", "full_rate"):
        H, A, log = log_mpc_qps(variant, seconds)
        n, m = A.shape[1], A.shape[0]
        G = np.vstack([A, -A])
        Pu = sp.csc_matrix(np.triu(H))
        Ac = sp.csc_matrix(A)

        def run_osqp():
            ws = OsqpWorkspace(polishing=True, polish_refine_iter=10, alpha=1.0, eps_abs=1e-4, eps_rel=1e-4,
                               max_iter=20000)
            ws.setup(Pu, np.zeros(n), Ac, log[0][1], log[0][2])
            out = []
            for q, l, u in log:
                ws.update(q=q, l=l, u=u)
                out.append(ws.solve())
            return out

        def run_gi():
            W = np.zeros(2 * m, bool)
            out = []
            for q, l, u in log:
                x, W, ok, _ = dual_active_set(H, q, G, np.concatenate([u, -l]), W)
                out.append(x)
            return out

        def run_daqp(warm: bool):
            W = np.zeros(m, bool)
            out = []
            for q, l, u in log:
                x, flag, lam = _daqp(H, q, A, u, W if warm else None, lower=l)
                W = lam != 0.0
                out.append(x)
            return out

        def run_daqp_ws():
            ws = DaqpWorkspace()
            ws.setup(H, log[0][0], A, log[0][2], log[0][1])
            out = []
            for q, l, u in log:
                ws.update(f=q, upper=u, lower=l)
                out.append(ws.solve().x)
            return out

        t_os, res_os = _best(run_osqp)
        t_dm, x_dm = _best(run_daqp_ws)
        t_gi, x_gi = _best(run_gi)
        t_dc, x_dc = _best(lambda: run_daqp(False))
        t_dw, x_dw = _best(lambda: run_daqp(True))
        err = lambda xs: max(float(np.max(np.abs(a - b))) for a, b in zip(xs, x_gi))
        x_os = [r.x for r in res_os]
        iters = np.array([r.iterations for r in res_os])
        k = max(len(log), 1)
        print(f"  {variant}: {len(log)} QPs reached the solver ({n} variables, {m} two-sided rows); OSQP iterations "
              f"median {int(np.median(iters))}, max {iters.max()}")
        print(f"    per QP: OSQP {t_os / k * 1e6:7.1f} us, DAQP cold {t_dc / k * 1e6:6.1f} us, DAQP warm "
              f"{t_dw / k * 1e6:6.1f} us, DAQP workspace {t_dm / k * 1e6:6.1f} us, hand-written dual active set "
              f"{t_gi / k * 1e6:6.1f} us")
        print(f"    ratios to OSQP: DAQP cold {t_dc / t_os:.3f}, DAQP warm {t_dw / t_os:.3f}, DAQP workspace "
              f"{t_dm / t_os:.3f}, hand-written {t_gi / t_os:.3f}; largest |dU - dU_exact| [rad]: OSQP "
              f"{err(x_os):.1e}, DAQP {err(x_dw):.1e}, DAQP workspace {err(x_dm):.1e}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 60 and a 10 s MPC run")
    ap.add_argument("--only", default="blocks,mpc", help="comma-separated parts: blocks, mpc")
    args = ap.parse_args(argv)
    print(f"QP backends; numpy {np.__version__}, daqp {getattr(daqp, '__version__', '0.11')}, BLAS threads 1, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    parts = set(args.only.split(","))
    if "blocks" in parts:
        bench_blocks(args.quick)
    if "mpc" in parts:
        bench_mpc(args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
