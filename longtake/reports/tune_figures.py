"""Figures 8 and 9 of the paper, reproduced from the heading reference chain (PNG, Agg).

* Fig. 8: an undersampled signal (T_MPC), the same filtered by the causal FOH (6), and the
  oversampled signal at T_S.
* Fig. 9: the heading ramp response with the tuned settings: reference, undersampled control
  u_MPC, resampled control u_S, oversampled heading psi (the filtered reference of the
  physical controller) and the ideal response of the tuning.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from longtake.control.heading import HeadingController, run_chain
from longtake.control.mpc import MPCSettings
from longtake.control.tuning import TuningSpec, ideal_ramp, load_tuned_settings
from longtake.control.virtual_model import foh_interpolate


def _finish(fig, ax, path: Path) -> Path:
    """Legend, grid, layout, and an atomic PNG save (longtake.reports.plots's)."""
    from longtake.reports.plan_figure import save_figure

    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, dpi=120)


def make_figures(out_dir: Path | str, settings: MPCSettings | None = None) -> list[Path]:
    """Write fig8_foh_oversampling.png and fig9_ramp_response.png into out_dir; return the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s = settings or load_tuned_settings()
    n, t_s, t_mpc = s.n, s.t_s, s.t_mpc
    paths = []

    # Fig. 8: an undersampled signal, its causal FOH and the oversampled signal.
    k = np.arange(12)
    u_mpc = np.sin(0.6 * k) + 0.3 * np.cos(1.7 * k)
    u_prev = np.concatenate([[u_mpc[0]], u_mpc[:-1]])
    u_s = np.concatenate([foh_interpolate(a, b, n) for a, b in zip(u_prev, u_mpc)])
    t_fast = np.arange(len(u_s)) * t_s
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.step(k * t_mpc, u_mpc, where="post", color="tab:red", label="undersampled $u_{MPC}[k]$ (held)")
    ax.plot(k * t_mpc, u_mpc, "o", color="tab:red")
    ax.plot((k + 1) * t_mpc, u_mpc, color="tab:green",
            label="causal FOH (6), continuous")
    ax.plot(t_fast, u_s, ".", ms=2.5, color="tab:blue", label="oversampled $u_S[l]$ at $T_S$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("u [rad]")
    ax.set_title(f"Fig. 8: undersampling (T_MPC = {t_mpc:.2f} s), FOH and oversampling (T_S = {t_s * 1e3:.0f} ms)")
    paths.append(_finish(fig, ax, out / "fig8_foh_oversampling.png"))

    # Fig. 9: heading ramp response with the tuned settings.
    spec = TuningSpec(t_s=t_s, n=n, model=s.model)
    slope = spec.ramp_rad_s
    t = np.arange(0.0, 3.0, t_s)
    ref = lambda tt: np.stack([slope * np.maximum(tt, 0), slope * (tt >= 0), 0.0 * tt], axis=1)
    res = run_chain(HeadingController(s.with_variant("foh")), t, ref)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, np.degrees(ref(t)[:, 0]), color="tab:red", label="reference")
    ax.step(t[::n], np.degrees(res["u_mpc"][::n]), where="post", color="tab:blue", label="undersampled control $u_{MPC}$")
    ax.plot(t, np.degrees(res["u_ff"]), color="deepskyblue", lw=1, label="resampled control $u_S$ (FOH)")
    ax.plot(t, np.degrees(res["psi"]), color="deepskyblue", lw=2.5, alpha=0.6, label="oversampled heading $\\psi$")
    ax.plot(t, np.degrees(ideal_ramp(spec, t)), "--", color="tab:green", label="ideal response")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("heading [deg]")
    ax.set_title(f"Fig. 9: heading ramp response, H_p = {s.hp}, H_u = {s.hu}, model order {s.model.order}")
    paths.append(_finish(fig, ax, out / "fig9_ramp_response.png"))
    return paths
