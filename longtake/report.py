"""Plots a person would rather look at than read: the plan and the flight.

matplotlib (Agg) writes PNGs; every figure is saved atomically next to the other outputs.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from longtake.outputs import atomic_path
from longtake.planning.flight_plan import WaypointType

__all__ = ["plot_plan", "PlanFigure", "plot_flight", "format_leg_table", "summarise_active", "save_figure", "pyplot"]

_TYPE_COLOUR = {WaypointType.STOP: "tab:red", WaypointType.LOCK: "tab:blue", WaypointType.AUTONEXT: "tab:green"}


#: plan.png draws waypoint names, autonext balls and corridor cylinders up to this many legs
#: (beyond, the path and the waypoints by type only: hundreds of 3-D surfaces cost seconds)
DETAIL_MAX_LEGS = 40
#: plan.png evaluates the trajectory and camera references at most at this many times
PLOT_SAMPLES = 4000


def pyplot():
    """matplotlib.pyplot on the Agg backend, imported on first use (``longtake plan --no-plot``
    and the leg table do not pay for it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: zlib level of the PNGs: 1 rather than Pillow's 6 (the same pixels; plan.png of a 200-leg plan
#: 0.41 MB instead of 0.38 MB, encoded in 0.03 s instead of 0.05 s)
PNG_COMPRESS_LEVEL = 1


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Save ``fig`` as a PNG at ``path`` atomically (temporary file, then moved) and close it."""
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    pyplot().close(fig)
    return Path(path)


def _knot_lines(ax, knots) -> None:
    """The leg boundaries as faint vertical lines, one collection."""
    ax.vlines(knots, 0.0, 1.0, transform=ax.get_xaxis_transform(), color="0.85", lw=0.6, zorder=0)



def _set_equal_3d(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, r = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 1.0)
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(max(0.0, c[2] - r), c[2] + r)


def _cylinder(ax, p0, p1, radius, **kw) -> None:
    d = np.asarray(p1) - np.asarray(p0)
    L = np.linalg.norm(d)
    if L < 1e-9:
        return
    d /= L
    a = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(d, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    th = np.linspace(0, 2 * math.pi, 24)
    s = np.linspace(0, L, 2)
    TH, S = np.meshgrid(th, s)
    pts = (np.asarray(p0)[:, None, None] + d[:, None, None] * S + radius * (e1[:, None, None] * np.cos(TH) + e2[:, None, None] * np.sin(TH)))
    ax.plot_surface(pts[0], pts[1], pts[2], **kw)


def _sphere(ax, c, r, **kw) -> None:
    u, v = np.mgrid[0 : 2 * np.pi : 16j, 0 : np.pi : 9j]
    ax.plot_wireframe(c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v), c[2] + r * np.cos(v), **kw)


def plot_plan(path, result, camera, flown: dict | None = None, label: str | None = None, offline=None) -> Path:
    """plan.png: 3-D path with waypoints, autonext balls and corridors; speed, drag-aware
    acceleration and jerk against their limits; heading and elevation references.

    ``flown`` (optional): {"t", "position", "cam_heading", "cam_elevation"} from a flight, drawn
    over the plan. ``label``: what the plan is, in the title and the legends (``run --online``:
    the trajectory flown online); ``offline``: the offline plan's trajectory, drawn thin for
    comparison (path and speed).

    In one go: :class:`PlanFigure` of ``result.plan``, finished at once (``longtake plan``'s
    worker makes the figure while the plan is computed and finishes it after).
    """
    return PlanFigure(result.plan).finish(path, result, camera, flown=flown, label=label, offline=offline)


class PlanFigure:
    """plan.png in two steps: what the flight plan alone fixes, then what its trajectory adds.

    The constructor makes the figure from the flight plan (parsed before the planner runs):
    the four axes and their labels, the waypoints by type, names, autonext balls, corridors and
    POIs; :meth:`finish` adds the trajectory, the validation points, the limits, titles and
    legends in the order :func:`plot_plan` always added them, and saves; :meth:`make_ticks` makes
    the tick objects beforehand. The figure is not drawn before it is finished: a 3-D axis drawn
    once keeps its tick labels' places, and the ``tight_layout`` of other limits reads them (the
    figure lost its top half). (Drawing a throwaway figure first, for the process's fonts and
    caches, gained nothing measurable: 0.36 s either way for lock200's first figure.)
    """

    def __init__(self, plan) -> None:
        plt = pyplot()
        self.plan = plan
        self.detail = detail = plan.n_legs <= DETAIL_MAX_LEGS
        self.fig = fig = plt.figure(figsize=(14, 9))
        self.ax3 = ax3 = fig.add_subplot(2, 2, 1, projection="3d")
        # (the trajectory's line, added by finish, draws under these whatever the order: a 3-D
        # axes draws its lines first and then its collections sorted by depth)
        wps = plan.waypoints
        P = plan.positions
        for kind, colour in _TYPE_COLOUR.items():
            m = np.array([w.type is kind for w in wps])
            if np.any(m):
                ax3.scatter(P[m, 0], P[m, 1], P[m, 2], color=colour, s=30 if detail else 8)
        if detail:
            for i, w in enumerate(wps):
                ax3.text(*w.position, f" {w.name}", fontsize=8)
                if w.type is WaypointType.AUTONEXT:
                    _sphere(ax3, w.position, w.radius, color="tab:green", lw=0.3, alpha=0.5)
                if i > 0 and w.corridor is not None:
                    _cylinder(ax3, wps[i - 1].position, w.position, w.corridor, color="tab:gray", alpha=0.08,
                              linewidth=0)
        for name, poi in plan.pois.items():
            ax3.scatter(*poi, color="magenta", marker="*", s=80)
            ax3.text(*poi, f" {name}", color="magenta", fontsize=8)
        ax3.set_xlabel("x east [m]")
        ax3.set_ylabel("y north [m]")
        ax3.set_zlabel("z up [m]")
        self.axk = axk = fig.add_subplot(2, 2, 2)
        axk.set_xlabel("t [s]")
        axk.set_title("speed, drag-aware acceleration, jerk against limits (dotted)")
        self.axes_angle = {}
        for slot, axis in ((3, "heading"), (4, "elevation")):
            ax = self.axes_angle[axis] = fig.add_subplot(2, 2, slot)
            ax.set_ylabel(f"{axis} [deg]")
            ax.set_xlabel("t [s]")

    def make_ticks(self, n: int = 12) -> "PlanFigure":
        """Make ``n`` tick objects on each axis now (about 1 ms each, made while the figure is
        first laid out otherwise; the layout uses as many as it needs, the others are not drawn)."""
        for ax in self.fig.axes:
            for axis in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None)):
                if axis is not None:
                    axis.get_major_ticks(n)
        return self

    def close(self) -> None:
        """Drop the figure unsaved."""
        pyplot().close(self.fig)

    def finish(self, path, result, camera, flown: dict | None = None, label: str | None = None,
               offline=None) -> Path:
        """Add ``result``'s trajectory and ``camera``'s references (``flown``, ``label``,
        ``offline``: as :func:`plot_plan`) and save the figure at ``path``; the figure is closed."""
        try:
            self._add_plan(result, camera, flown, label, offline)
        except BaseException:
            self.close()
            raise
        self.fig.tight_layout()
        return save_figure(self.fig, path)

    def _add_plan(self, result, camera, flown, label, offline) -> None:
        plan, traj = self.plan, result.trajectory
        detail, ax3, axk = self.detail, self.ax3, self.axk
        lim = plan.limits
        dur = max(traj.duration, 1e-3)
        t = np.linspace(0.0, traj.duration, int(min(PLOT_SAMPLES, max(2, math.ceil(dur * max(50.0, 2000.0 / dur))))) + 1)
        p, v, a, j = (traj.evaluate(t, k) for k in range(4))
        speed = np.linalg.norm(v, axis=1)
        acc = np.linalg.norm(a + lim.drag * (v - plan.wind), axis=1)
        jerk = np.linalg.norm(j, axis=1)

        ax3.plot(p[:, 0], p[:, 1], p[:, 2], "k-", lw=1.5, label="planned" if label is None else label)
        if offline is not None:
            po = offline.evaluate(offline.sample(min(50.0, PLOT_SAMPLES / max(offline.duration, 1e-3))))
            ax3.plot(po[:, 0], po[:, 1], po[:, 2], "-", color="0.6", lw=0.8, label="offline plan")
        if flown is not None:
            fp = flown["position"]
            step = max(1, len(fp) // PLOT_SAMPLES)
            ax3.plot(fp[::step, 0], fp[::step, 1], fp[::step, 2], "m--", lw=1.0, label="flown")
        ax3.scatter(*result.validation_positions.T, color="k", marker="x", s=15 if detail else 4, label="validation")
        _set_equal_3d(ax3, np.vstack([p, plan.positions]))
        ax3.set_title(f"{plan.name}" + ("" if label is None else f", {label}") + f": {traj.duration:.1f} s, {plan.n_legs} legs"
                      + ("" if offline is None else f" (offline plan {offline.duration:.1f} s)")
                      + ("" if detail else f" (names, balls, corridors drawn up to {DETAIL_MAX_LEGS} legs)"),
                      fontsize=9 if label else None)
        ax3.legend(loc="upper left", fontsize=7)

        knots = traj.knots
        axk.plot(t, speed, label="|v| [m/s]")
        if offline is not None:
            to = np.linspace(0.0, offline.duration, t.size)
            axk.plot(to, np.linalg.norm(offline.evaluate(to, 1), axis=1), "-", color="0.6", lw=0.8,
                     label="offline plan |v| [m/s]")
        seg = traj.segment_index(t)
        vlim = np.array([leg.speed_limit for leg in result.legs])[seg]
        axk.plot(t, vlim, "C0:", lw=1, label="clamped speed v~_i")
        axk.plot(t, acc, label="|a + λ(v - v_w)| [m/s²]")
        axk.axhline(lim.acc_max, color="C1", ls=":", lw=1)
        axk.plot(t, jerk, label="|j| [m/s³]")
        axk.axhline(lim.jerk_max, color="C2", ls=":", lw=1)
        _knot_lines(axk, knots)
        axk.legend(fontsize=7, loc="upper right")

        for axis, ax in self.axes_angle.items():
            ax.plot(t, np.degrees(getattr(camera, axis)(t)),
                    label=f"{axis} ref" + ("" if label is None else " (published online)"))
            if flown is not None:
                step = max(1, len(flown["t"]) // PLOT_SAMPLES)
                ax.plot(flown["t"][::step], np.degrees(flown[f"cam_{axis}"][::step]), "--", label=f"camera {axis}")
            _knot_lines(ax, knots)
            ax.legend(fontsize=7)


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
