"""Benchmark of the predictive camera control (issue 4), all figures measured in this process.

1. MPC compute per second of flight: undersampled FOH MPC against full-rate MPC with the same
   1 s horizon (unconstrained gain and constrained OSQP), with the heading tracking RMS of both.
2. Smoothness: RMS jerk of the heading reference (the oversampled virtual output) with FOH
   against ZOH undersampling on the same references.
3. Wall time of one full PSO tuning run for one (H_p, H_u) with the default swarm.
Run: .venv/bin/python bench/bench_camera_control.py
"""
from __future__ import annotations

import os
import time

import numpy as np

from longtake.control.baselines import PDHeadingTracker
from longtake.control.heading import HeadingController, run_chain
from longtake.control.mpc import HeadingConstraints
from longtake.control.pso import PSOParams
from longtake.control.tuning import load_tuned_settings
from longtake.tune import tune_one

T_S = 0.005


def camera_reference(duration=30.0):
    """A heading reference with the paper's ingredients: hold, ramp, smooth transition, POI, smooth end."""
    t = np.arange(-2.0, duration + 5.0, 0.001)
    psi = np.zeros_like(t)
    ramp = (t >= 3) & (t < 8)
    psi[ramp] = 0.5 * (t[ramp] - 3)
    after = t >= 8
    psi[after] = 2.5
    sm = (t >= 8) & (t < 11)        # smooth (cubic) transition 2.5 -> 1.5 with zero end rates
    s = (t[sm] - 8) / 3
    psi[sm] = 2.5 - 1.0 * (3 * s ** 2 - 2 * s ** 3)
    poi = t >= 11                   # POI passing at 6 m/s, 8 m off the path, closest at t = 15 s
    psi[poi] = 1.5 + np.arctan2(6.0 * (t[poi] - 15.0), 8.0) + np.arctan2(24.0, 8.0)
    end = t >= 20
    p20 = 1.5 + np.arctan2(30.0, 8.0) + np.arctan2(24.0, 8.0)
    s = np.clip((t[end] - 20) / 4, 0, 1)
    psi[end] = p20 + (-np.pi / 2 - p20) * (3 * s ** 2 - 2 * s ** 3)
    r = np.gradient(psi, t)
    r_dot = np.gradient(r, t)

    def ref(tt):
        tt = np.asarray(tt, dtype=float)
        return np.stack([np.interp(tt, t, psi), np.interp(tt, t, r), np.interp(tt, t, r_dot)], axis=1)
    return ref


class Timed:
    """Wrap an MPC's solve to accumulate its time."""

    def __init__(self, mpc):
        self.mpc, self.solve, self.seconds, self.calls = mpc, mpc.solve, 0.0, 0
        mpc.solve = self

    def __call__(self, *a):
        t0 = time.perf_counter()
        out = self.solve(*a)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return out


def run_variant(settings, variant, ref, t, constraints=None):
    c = HeadingController(settings.with_variant(variant), constraints)
    timer = Timed(c.mpc)
    t0 = time.perf_counter()
    out = run_chain(c, t, ref)
    wall = time.perf_counter() - t0
    flight = t[-1] - t[0] + T_S
    rms = float(np.sqrt(np.mean((out["psi"] - ref(t)[:, 0]) ** 2)))
    jerk = np.diff(out["r_dot"]) / T_S
    return dict(mpc_s_per_s=timer.seconds / flight, chain_s_per_s=wall / flight, calls=timer.calls,
                rms_deg=np.degrees(rms), jerk_rms=float(np.sqrt(np.mean(jerk ** 2))), out=out,
                qp=c.mpc.qp_solves, qp_fail=c.mpc.qp_failures)


def main():
    s = load_tuned_settings()
    ref = camera_reference()
    t = np.arange(0.0, 30.0, T_S)
    print(f"tuned settings: H_p={s.hp}, H_u={s.hu}, mu=({s.mu_psi:.3g}, {s.mu_r:.3g}, {s.mu_rdot:.3g}, {s.mu_u:.3g}),"
          f" T_MPC={s.t_mpc} s, T_S={s.t_s} s; cores: {os.cpu_count()}")
    print("\n1. MPC compute per second of flight (30 s heading reference), unconstrained gain")
    res = {v: run_variant(s, v, ref, t) for v in ("foh", "zoh", "full_rate")}
    pd = run_chain(PDHeadingTracker(s.model, s.t_s), t, ref)
    pd_rms = np.degrees(np.sqrt(np.mean((pd["psi"] - ref(t)[:, 0]) ** 2)))
    for v, r in res.items():
        print(f"  {v:9s}: MPC {r['mpc_s_per_s'] * 1e3:8.3f} ms/s ({r['calls']} solves), whole chain "
              f"{r['chain_s_per_s'] * 1e3:7.2f} ms/s, tracking RMS {r['rms_deg']:.3f} deg")
    print(f"  pd       : tracking RMS {pd_rms:.3f} deg (no preview)")
    hp_full = s.hp * s.n
    flops_foh = 2 * (3 + 3 * s.hp) / s.t_mpc
    flops_full = 2 * (3 + 3 * hp_full) / s.t_s
    f, fr = res["foh"], res["full_rate"]
    print(f"  FOH vs full rate: {fr['mpc_s_per_s'] / f['mpc_s_per_s']:.1f}x less MPC time (measured), "
          f"{flops_full / flops_foh:.0f}x fewer flops for the gain law ({flops_foh:.0f} vs {flops_full:.0f} flop/s); "
          f"tracking RMS ratio FOH/full-rate {f['rms_deg'] / fr['rms_deg']:.3f} (target <= 1.10)")

    print("\n1b. constrained (OSQP, |r| <= 0.45 rad/s camera-rate limit, |r_dot| <= 2 rad/s^2), 10 s with the ramp")
    c = HeadingConstraints(r_max=0.45, r_dot_max=2.0)
    tc = np.arange(0.0, 10.0, T_S)
    cres = {v: run_variant(s, v, ref, tc, c) for v in ("foh", "full_rate")}
    for v, r in cres.items():
        print(f"  {v:9s}: MPC {r['mpc_s_per_s'] * 1e3:9.2f} ms/s, {r['qp']} OSQP solves ({r['qp_fail']} not converged), "
              f"max|r| {np.max(np.abs(r['out']['r'])):.4f} rad/s, tracking RMS {r['rms_deg']:.3f} deg")
    print(f"  FOH vs full rate: {cres['full_rate']['mpc_s_per_s'] / cres['foh']['mpc_s_per_s']:.0f}x less MPC time")

    print("\n2. smoothness: heading-reference jerk RMS on the same references")
    print(f"  FOH {res['foh']['jerk_rms']:.3g} rad/s^3, ZOH {res['zoh']['jerk_rms']:.3g} rad/s^3, full rate "
          f"{res['full_rate']['jerk_rms']:.3g} rad/s^3: ZOH/FOH = {res['zoh']['jerk_rms'] / res['foh']['jerk_rms']:.1f}x (target >= 3)")
    print(f"  max |r_dot| step between T_S samples: FOH {np.max(np.abs(np.diff(res['foh']['out']['r_dot']))):.4f}, "
          f"ZOH {np.max(np.abs(np.diff(res['zoh']['out']['r_dot']))):.4f} rad/s^2")

    print("\n3. PSO tuning run for one (H_p, H_u) = (10, 5), default swarm (32 particles, 60 iterations), 2 workers")
    t0 = time.perf_counter()
    g = tune_one(10, 5, PSOParams(32, 60), seed=0, workers=2)
    print(f"  {time.perf_counter() - t0:.2f} s (target < 60 s), cost {g.cost:.3g}")


if __name__ == "__main__":
    main()
