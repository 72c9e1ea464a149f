"""Benchmark of the predictive camera control (issue 4), all figures measured in this process.

1. MPC compute per second of flight: undersampled FOH MPC against full-rate MPC with the same
   1 s horizon (unconstrained gain and constrained QP, DAQP), with the heading tracking RMS of both.
2. Smoothness: RMS jerk of the heading reference (the oversampled virtual output) with FOH
   against ZOH undersampling on the same references.
3. Wall time of one full PSO tuning run for one (H_p, H_u) with the default swarm.
Run: .venv/bin/python bench/bench_camera_control.py [SETTINGS.json]  (default: the tuned file;
give a settings file written by `longtake tune` to bench another one, e.g. a third-order model)
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np

from longtake.control.baselines import PDHeadingTracker
from longtake.control.heading import HeadingController, run_chain
from longtake.control.mpc import HeadingConstraints
from longtake.control.pso import PSOParams
from longtake.control.tuning import load_tuned_settings
from longtake.tune import tune_one

T_S = 0.005


def camera_reference():
    """A heading reference with the paper's ingredients, derivatives exact on each piece (as the
    planner's CameraReference gives them): hold 0-3 s, ramp at 0.5 rad/s 3-8 s, smooth (cubic)
    transition 8-11 s, POI passing 8 m off the path at 6 m/s 11-20 s, smooth turn to south 20-24 s."""
    a = 6.0 / 8.0
    p20 = 1.5 + np.arctan(a * 5.0) + np.arctan(a * 4.0)

    def cubic(tt, t0, dur, p0, p1):
        s = (tt - t0) / dur
        d = p1 - p0
        return np.stack([p0 + d * (3 * s ** 2 - 2 * s ** 3), d * (6 * s - 6 * s ** 2) / dur,
                         d * (6 - 12 * s) / dur ** 2], axis=1)

    def ref(tt):
        tt = np.asarray(tt, dtype=float)
        z = np.zeros((len(tt), 3))
        m = (tt >= 3) & (tt < 8)
        z[m] = np.stack([0.5 * (tt[m] - 3), np.full(m.sum(), 0.5), np.zeros(m.sum())], axis=1)
        m = (tt >= 8) & (tt < 11)
        z[m] = cubic(tt[m], 8.0, 3.0, 2.5, 1.5)
        m = (tt >= 11) & (tt < 20)
        x = a * (tt[m] - 15.0)
        z[m] = np.stack([1.5 + np.arctan(x) + np.arctan(a * 4.0), a / (1 + x * x), -2 * a * a * x / (1 + x * x) ** 2], axis=1)
        m = (tt >= 20) & (tt < 24)
        z[m] = cubic(tt[m], 20.0, 4.0, p20, -np.pi / 2)
        m = tt >= 24
        z[m, 0] = -np.pi / 2
        return z
    return ref


class Timed:
    """Wrap an MPC's solve to accumulate its time (and keep its inputs, for the batched figure)."""

    def __init__(self, mpc):
        self.mpc, self.solve, self.seconds, self.calls = mpc, mpc.solve, 0.0, 0
        self.inputs = []
        mpc.solve = self

    def __call__(self, *a):
        t0 = time.perf_counter()
        out = self.solve(*a)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        x, u_prev, z_ref = a
        self.inputs.append(np.concatenate([x, [u_prev], np.asarray(z_ref).ravel()]))
        return out


def batched_law_s(mpc, inputs, repeats: int = 30) -> float:
    """Seconds for the unconstrained law's arithmetic over a whole flight, without the interpreter's
    cost per call: du_k = K [x_k; u_k-1; r_k] for every call k of the flight as one matrix product
    (the same multiply-adds as the calls, in BLAS; best of ``repeats``)."""
    X = np.ascontiguousarray(np.array(inputs).T)
    K = np.ascontiguousarray(mpc.gain_row[None, :])
    out = K @ X
    assert np.allclose(out[0, :50], [float(mpc.gain_row @ v) for v in inputs[:50]])  # the same law as the calls
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        K @ X
        best = min(best, time.perf_counter() - t0)
    return best


def run_variant(settings, variant, ref, t, constraints=None):
    c = HeadingController(settings.with_variant(variant), constraints)
    timer = Timed(c.mpc)
    preview = [0.0]

    def timed_ref(tt):
        t1 = time.perf_counter()
        z = ref(tt)
        preview[0] += time.perf_counter() - t1
        return z
    t0 = time.perf_counter()
    out = run_chain(c, t, timed_ref)
    wall = time.perf_counter() - t0
    flight = t[-1] - t[0] + T_S
    batched = batched_law_s(c.mpc, timer.inputs) / flight if constraints is None else float("nan")
    rms = float(np.sqrt(np.mean((out["psi"] - ref(t)[:, 0]) ** 2)))
    jerk = np.diff(out["r_dot"]) / T_S
    return dict(mpc_s_per_s=timer.seconds / flight, batched_s_per_s=batched, preview_s_per_s=preview[0] / flight, chain_s_per_s=wall / flight, calls=timer.calls,
                rms_deg=np.degrees(rms), jerk_rms=float(np.sqrt(np.mean(jerk ** 2))), out=out,
                qp=c.mpc.qp_solves, qp_fail=c.mpc.qp_failures)


def main(path=None):
    s = load_tuned_settings(path)
    ref = camera_reference()
    t = np.arange(0.0, 30.0, T_S)
    print(f"tuned settings: H_p={s.hp}, H_u={s.hu}, mu=({s.mu_psi:.3g}, {s.mu_r:.3g}, {s.mu_rdot:.3g}, {s.mu_u:.3g}),"
          f" T_MPC={s.t_mpc} s, T_S={s.t_s} s, virtual model {s.model}; cores: {os.cpu_count()}")
    print("\n1. MPC compute per second of flight (30 s heading reference), unconstrained gain")
    res = {v: run_variant(s, v, ref, t) for v in ("foh", "zoh", "full_rate")}
    pd = run_chain(PDHeadingTracker(s.model, s.t_s), t, ref)
    pd_rms = np.degrees(np.sqrt(np.mean((pd["psi"] - ref(t)[:, 0]) ** 2)))
    for v, r in res.items():
        print(f"  {v:9s}: MPC {r['mpc_s_per_s'] * 1e3:8.3f} ms/s ({r['calls']} solves), + reference preview "
              f"{(r['mpc_s_per_s'] + r['preview_s_per_s']) * 1e3:8.3f} ms/s, whole chain "
              f"{r['chain_s_per_s'] * 1e3:7.2f} ms/s, tracking RMS {r['rms_deg']:.3f} deg")
    print(f"  pd       : tracking RMS {pd_rms:.3f} deg (no preview)")
    hp_full = s.hp * s.n
    flops_foh = 2 * (3 + 3 * s.hp) / s.t_mpc
    flops_full = 2 * (3 + 3 * hp_full) / s.t_s
    f, fr = res["foh"], res["full_rate"]
    both = (fr['mpc_s_per_s'] + fr['preview_s_per_s']) / (f['mpc_s_per_s'] + f['preview_s_per_s'])
    print(f"  FOH vs full rate: {fr['mpc_s_per_s'] / f['mpc_s_per_s']:.1f}x less MPC time (measured; Python-call bound),"
          f" {both:.1f}x with the reference preview, "
          f"{flops_full / flops_foh:.0f}x fewer flops for the gain law ({flops_foh:.0f} vs {flops_full:.0f} flop/s); "
          f"tracking RMS ratio FOH/full-rate {f['rms_deg'] / fr['rms_deg']:.3f} (target <= 1.10)")
    print(f"  the law's arithmetic over the flight as one product (no per-call interpreter cost): FOH "
          f"{f['batched_s_per_s'] * 1e6:.2f} us/s, full rate {fr['batched_s_per_s'] * 1e6:.2f} us/s: "
          f"{fr['batched_s_per_s'] / f['batched_s_per_s']:.0f}x less (target >= 50)")
    per_call = {v: r['mpc_s_per_s'] / (r['calls'] / (t[-1] - t[0] + T_S)) * 1e6 for v, r in (('foh', f), ('full_rate', fr))}
    print(f"  per call: FOH {per_call['foh']:.2f} us, full rate {per_call['full_rate']:.2f} us (the same "
          f"interpreter cost on both sides bounds the measured ratio by the call ratio, {fr['calls'] / f['calls']:.0f}x)")

    print("\n1b. constrained (DAQP, |r| <= 0.45 rad/s camera-rate limit, |r_dot| <= 2 rad/s^2), 10 s with the ramp")
    c = HeadingConstraints(r_max=0.45, r_dot_max=2.0)
    tc = np.arange(0.0, 10.0, T_S)
    cres = {v: run_variant(s, v, ref, tc, c) for v in ("foh", "full_rate")}
    for v, r in cres.items():
        print(f"  {v:9s}: MPC {r['mpc_s_per_s'] * 1e3:9.2f} ms/s, {r['qp']} QP solves ({r['qp_fail']} not converged), "
              f"max|r| {np.max(np.abs(r['out']['r'])):.4f} rad/s, tracking RMS {r['rms_deg']:.3f} deg")
    print(f"  FOH vs full rate: {cres['full_rate']['mpc_s_per_s'] / cres['foh']['mpc_s_per_s']:.0f}x less MPC time")

    print("\n2. smoothness: heading-reference jerk RMS on the same references")
    print(f"  FOH {res['foh']['jerk_rms']:.3g} rad/s^3, ZOH {res['zoh']['jerk_rms']:.3g} rad/s^3, full rate "
          f"{res['full_rate']['jerk_rms']:.3g} rad/s^3: ZOH/FOH = {res['zoh']['jerk_rms'] / res['foh']['jerk_rms']:.1f}x (target >= 3)")
    print(f"  max |r_dot| step between T_S samples: FOH {np.max(np.abs(np.diff(res['foh']['out']['r_dot']))):.4f}, "
          f"ZOH {np.max(np.abs(np.diff(res['zoh']['out']['r_dot']))):.4f} rad/s^2")
    dj = {v: np.max(np.abs(np.diff(np.diff(res[v]['out']['r_dot'])))) / T_S for v in ("foh", "zoh")}
    print(f"  max |jerk| step between T_S samples (finite differences): FOH {dj['foh']:.3g}, ZOH {dj['zoh']:.3g} rad/s^3")

    print("\n3. PSO tuning run for one (H_p, H_u) = (10, 5), default swarm (32 particles, 60 iterations), 2 workers")
    t0 = time.perf_counter()
    from longtake.control.tuning import TuningSpec
    g = tune_one(10, 5, PSOParams(32, 60), seed=0, spec=TuningSpec(t_s=s.t_s, n=s.n, model=s.model), workers=2)
    print(f"  {time.perf_counter() - t0:.2f} s (target < 60 s), cost {g.cost:.3g}")

    print("\n4. NMFC on a rigid yaw axis (I_zz r_dot = tau + d, 0.5 ms integration): 1 rad step reference,")
    print("   0.02 N m yaw-torque step at 2 s")
    tt = np.arange(0.0, 4.0, T_S)
    step = lambda x: np.stack([np.ones_like(x), 0 * x, 0 * x], axis=1)
    z = run_chain(HeadingController(s), tt, step)
    clean, hit = fly_yaw(z, lambda _: 0.0), fly_yaw(z, lambda x: 0.02 if x >= 2.0 else 0.0)
    e = hit - clean
    late = tt >= 2.0
    peak = np.max(np.abs(e[late]))
    t_dist = tt[np.nonzero(late & (np.abs(e) > 0.05 * peak))[0][-1]] - 2.0
    t_ref = tt[np.nonzero(np.abs(z["psi"] - 1.0) > 0.05)[0][-1]]
    print(f"  reference 95 % time {t_ref:.3f} s; disturbance peak error {np.degrees(peak):.3f} deg, back within 5 % "
          f"of it after {t_dist:.3f} s ({t_ref / t_dist:.1f}x faster); nominal-model following error "
          f"{np.degrees(np.max(np.abs(clean - z['psi']))):.4f} deg max")


def fly_yaw(ref, disturbance, sub=10):
    from longtake.control.nmfc import NMFCGains, NMFCYaw
    g = NMFCGains()
    nmfc = NMFCYaw(g, T_S)
    psi = r = 0.0
    out = np.empty(len(ref["psi"]))
    h = T_S / sub
    for l in range(len(out)):
        out[l] = psi
        tau = nmfc.step(ref["psi"][l], ref["r"][l], ref["r_dot"][l], psi, r)
        for k in range(sub):
            acc = (tau + disturbance(l * T_S + k * h)) / g.i_zz
            psi += h * r + 0.5 * h * h * acc
            r += h * acc
    return out


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
