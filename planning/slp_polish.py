"""Phase 4 of the search of (2) (:mod:`.times_of_flight`): a trust-region sequential linear
program on the log-durations, for small problems.

    min sum_s dt_s e^{u_s}  s.t.  r(u) + J du <= target,  |du_s| <= rho,  lo <= dt e^u <= hi

with ``J`` the forward-difference Jacobian of every exact ratio (value / limit) of (2) with
respect to ``u = log dt``; only feasible steps are accepted, so the point stays feasible. It
trades one leg's growth for other legs' shrinking, which the shrink-only phase 3 cannot do.
"""
from __future__ import annotations

import numpy as np

__all__ = ["slp_polish"]


def slp_polish(dt, sol, r, evaluate, evaluate_many, lo, hi, target, tol, *, iterations: int = 8, h: float = 1e-4):
    """Trust-region SLP on (2) in u = log(dt): min sum dt e^u s.t. r(u) <= target, feasible steps only
    (a generator, as ``times_of_flight._search``: the Jacobian's S points are asked for at once;
    ``evaluate`` / ``evaluate_many`` are its sub-generators, returning ``(solution, ratios, worst per leg)``).

    Returns ``(dt, solution, ratios, J)``, J the last Jacobian (None if none was computed)."""
    from scipy.optimize import linprog

    S = dt.size
    NC = r.shape[1]  # the constraints per leg (times_of_flight.CONSTRAINT_NAMES)
    rho = 0.2
    J = None
    for _ in range(iterations):
        # forward-difference Jacobian of the (S, NC) ratios w.r.t. log dt_s
        J = np.zeros((S * NC, S))
        pts = []
        for s_ in range(S):
            d = dt.copy()
            d[s_] *= np.exp(h)
            pts.append(d)
        for s_, (_, rs, _) in enumerate((yield from evaluate_many(pts))):
            J[:, s_] = (rs - r).reshape(-1) / h
        rv = r.reshape(-1)
        rows = rv >= 0.2
        lb = np.maximum(np.log(lo / dt), -rho)
        ub = np.minimum(np.log(hi / dt), rho)
        res = linprog(dt, A_ub=J[rows], b_ub=target - rv[rows], bounds=list(zip(lb, np.maximum(ub, lb))),
                      method="highs")
        if res.status != 0:
            rho /= 3.0
            if rho < 1e-3:
                break
            continue
        step = res.x
        if float(dt @ step) > -1e-5 * dt.sum():
            break  # no first-order decrease left: a KKT point of the linearisation
        prop = np.minimum(np.maximum(dt * np.exp(step), lo), hi)
        psol, pr_, prmax = yield from evaluate(prop)
        if np.all(prmax <= 1.0) and prop.sum() < dt.sum():
            dt, sol, r = prop, psol, pr_
            rho = min(rho * 1.5, 0.3)
        else:
            rho /= 3.0
            if rho < 1e-3:
                break
    return dt, sol, r, J
