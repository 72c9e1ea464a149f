"""Plots a person would rather look at than read: the plan and the flight.

matplotlib (Agg) writes PNGs; every figure is saved atomically next to the other outputs.
plan.png is drawn by :mod:`longtake.reports.plan_figure` from plain numbers, which this module takes
from the planner's result (:func:`plan_sketch`, :func:`plan_curves`).
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from longtake.reports.plan_figure import (
    PLOT_SAMPLES,
    FlownCurves,
    OfflineCurves,
    PlanCurves,
    PlanFigure,
    PlanSketch,
    pyplot,
    save_figure,
)

__all__ = ["plot_plan", "plan_sketch", "plan_curves", "plot_flight", "format_leg_table", "summarise_active"]


def plan_sketch(plan) -> PlanSketch:
    """What plan.png shows of the flight plan ``plan`` alone (planning.FlightPlan)."""
    wps = plan.waypoints
    return PlanSketch(name=plan.name, n_legs=plan.n_legs, positions=np.asarray(plan.positions, dtype=float),
                      types=tuple(w.type.value for w in wps), names=tuple(w.name for w in wps),
                      radii=tuple(w.radius for w in wps), corridors=tuple(w.corridor for w in wps),
                      pois=tuple((name, np.asarray(poi)) for name, poi in plan.pois.items()))


def plan_curves(result, camera, flown: dict | None = None, label: str | None = None, offline=None) -> PlanCurves:
    """What plan.png shows of the plan ``result`` (planning.PlanResult) and its camera
    references: the trajectory and references at up to PLOT_SAMPLES times (``flown``,
    ``label``, ``offline``: as :func:`plot_plan`)."""
    plan, traj = result.plan, result.trajectory
    lim = plan.limits
    dur = max(traj.duration, 1e-3)
    t = np.linspace(0.0, traj.duration, int(min(PLOT_SAMPLES, max(2, math.ceil(dur * max(50.0, 2000.0 / dur))))) + 1)
    p, v, a, j = (traj.evaluate(t, k) for k in range(4))
    seg = traj.segment_index(t)
    off = None
    if offline is not None:
        to = np.linspace(0.0, offline.duration, t.size)
        off = OfflineCurves(path=offline.evaluate(offline.sample(min(50.0, PLOT_SAMPLES / max(offline.duration, 1e-3)))),
                            t=to, speed=np.linalg.norm(offline.evaluate(to, 1), axis=1), duration=offline.duration)
    fl = None
    if flown is not None:
        fp, ft = flown["position"], flown["t"]
        step, step_t = max(1, len(fp) // PLOT_SAMPLES), max(1, len(ft) // PLOT_SAMPLES)
        fl = FlownCurves(position=fp[::step], t=ft[::step_t], heading_deg=np.degrees(flown["cam_heading"][::step_t]),
                         elevation_deg=np.degrees(flown["cam_elevation"][::step_t]))
    return PlanCurves(duration=traj.duration, t=t, p=p, speed=np.linalg.norm(v, axis=1),
                      acc=np.linalg.norm(a + lim.drag * (v - plan.wind), axis=1), jerk=np.linalg.norm(j, axis=1),
                      vlim=np.array([leg.speed_limit for leg in result.legs])[seg],
                      heading_deg=np.degrees(camera.heading(t)), elevation_deg=np.degrees(camera.elevation(t)),
                      knots=np.asarray(traj.knots), validation=np.asarray(result.validation_positions),
                      acc_max=lim.acc_max, jerk_max=lim.jerk_max, label=label, offline=off, flown=fl)


def plot_plan(path, result, camera, flown: dict | None = None, label: str | None = None, offline=None) -> Path:
    """plan.png: 3-D path with waypoints, autonext balls and corridors; speed, drag-aware
    acceleration and jerk against their limits; heading and elevation references.

    ``flown`` (optional): {"t", "position", "cam_heading", "cam_elevation"} from a flight, drawn
    over the plan. ``label``: what the plan is, in the title and the legends (``run --online``:
    the trajectory flown online); ``offline``: the offline plan's trajectory, drawn thin for
    comparison (path and speed).

    In one go: the :class:`PlanFigure` of :func:`plan_sketch`, finished with :func:`plan_curves`
    (``longtake plan``'s worker makes the figure while the plan is computed and finishes it after).
    """
    return PlanFigure(plan_sketch(result.plan)).finish(path, plan_curves(result, camera, flown, label, offline))


def plot_flight(path, log: dict) -> Path:
    """flight.png: tracking error, camera reference vs response, framing error and jolts over time.

    ``log`` keys: t, position, ref_position, cam_heading, heading_ref, cam_elevation,
    elevation_ref, framing_error, and optionally jolt (per-frame angular jerk) and clamped.
    """
    plt = pyplot()
    t = log["t"]
    fig, axs = plt.subplots(4, 1, figsize=(11, 11), sharex=True)
    err = np.linalg.norm(log["position"] - log["ref_position"], axis=1)
    axs[0].plot(t, err * 100)
    axs[0].set_ylabel("position error [cm]")
    axs[0].set_title("tracking")
    axs[1].plot(t, np.degrees(log["heading_ref"]), label="heading ref")
    axs[1].plot(t, np.degrees(log["cam_heading"]), "--", label="camera heading")
    axs[1].plot(t, np.degrees(log["elevation_ref"]), label="elevation ref")
    axs[1].plot(t, np.degrees(log["cam_elevation"]), "--", label="camera elevation")
    axs[1].set_ylabel("[deg]")
    axs[1].legend(fontsize=7, ncol=2)
    axs[2].plot(t, np.degrees(log["framing_error"]))
    if "clamped" in log and np.any(log["clamped"]):
        c = np.asarray(log["clamped"], dtype=bool)
        axs[2].fill_between(t, 0, np.degrees(np.max(log["framing_error"])), where=c, color="tab:red", alpha=0.15, label="gimbal clamped")
        axs[2].legend(fontsize=7)
    axs[2].set_ylabel("framing error [deg]")
    if "jolt" in log:
        tj, j = np.asarray(log.get("jolt_t", t)), np.asarray(log["jolt"])
        axs[3].plot(tj, j, color="tab:blue", lw=0.5, alpha=0.35, label="per frame")
        if tj.size > 3:
            # RMS over a sliding 0.5 s window: the jolt_score's integrand, readable at a glance
            w = max(1, int(round(0.5 / max(float(np.median(np.diff(tj))), 1e-9))))
            rms = np.sqrt(np.convolve(j**2, np.ones(w) / w, mode="same"))
            axs[3].plot(tj, rms, color="tab:blue", lw=1.8, label="RMS over 0.5 s")
            axs[3].legend(fontsize=7)
        axs[3].set_ylabel(log.get("jolt_label", "camera angular jerk [deg/s³]"))
    axs[3].set_xlabel("t [s]")
    fig.tight_layout()
    return save_figure(fig, path)


#: a leg's active labels naming other legs ("acc@leg12") are listed up to this many per
#: constraint, and summarised beyond ("acc@82 legs")
LABELS_LISTED = 2


def summarise_active(names) -> str:
    """The active constraints of a leg, readable: its own listed, and those of other legs
    ("name@legK") grouped by constraint, listed up to ``LABELS_LISTED`` and counted beyond
    (``acc@82 legs``)."""
    own, others = [], {}
    for n in names:
        m = re.fullmatch(r"(.+)@leg(\d+)", n)
        if m is None:
            own.append(n)
        else:
            others.setdefault(m.group(1), []).append(int(m.group(2)))
    out = list(own)
    for name, legs in others.items():
        legs = sorted(set(legs))
        if len(legs) <= LABELS_LISTED:
            out.extend(f"{name}@leg{k}" for k in legs)
        else:
            out.append(f"{name}@{len(legs)} legs")
    return ",".join(out) or "-"


def format_leg_table(result) -> str:
    """One row per leg: type, time of flight, active constraints (summarised), maxima."""
    rows = [("leg", "to", "type", "dt [s]", "active", "max |v|", "v~", "max acc", "max jerk", "corr exc [m]")]
    for leg in result.legs:
        rows.append((
            str(leg.index), leg.name, leg.type, f"{leg.duration_s:.2f}", summarise_active(leg.active),
            f"{leg.max_speed:.2f}", f"{leg.speed_limit:.2f}", f"{leg.max_acc:.2f}", f"{leg.max_jerk:.2f}",
            f"{leg.corridor_excursion_m:.3f}",
        ))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) if k == 4 else c.rjust(w) for k, (c, w) in enumerate(zip(r, widths))) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
