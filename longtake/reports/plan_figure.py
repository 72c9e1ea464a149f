"""plan.png drawn from plain numbers: what the flight plan fixes, then the curves of its plan.

:func:`longtake.reports.plots.plot_plan` takes a plan's result and camera references; it turns them
into a :class:`PlanSketch` (the flight plan's waypoints, names, corridors, POIs) and
:class:`PlanCurves` (the trajectory and camera references sampled for the figure), and this
module draws those. Arrays, strings and numbers only: ``longtake plan``'s worker process
(:mod:`longtake.reports.plot_worker`) receives them pickled and imports matplotlib, numpy and this
module, not the planner (scipy and the planning modules).

:class:`PlanFigure` makes the figure in two steps: the constructor draws what the sketch alone
fixes (while the plan is computed, in the worker), :meth:`PlanFigure.finish` adds the curves and
saves; :func:`longtake.reports.plots.plot_plan` does both at once, the same pixels.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from longtake.outputs import atomic_path

__all__ = ["PlanSketch", "PlanCurves", "OfflineCurves", "FlownCurves", "PlanFigure", "DETAIL_MAX_LEGS",
           "PLOT_SAMPLES", "PLAN_DPI", "PNG_COMPRESS_LEVEL", "pyplot", "save_figure"]

#: waypoint type (``WaypointType.value``) -> colour, in the order the scatters are drawn
_TYPE_COLOUR = {"stop": "tab:red", "lock": "tab:blue", "autonext": "tab:green"}

#: plan.png draws waypoint names, autonext balls and corridor cylinders up to this many legs
#: (beyond, the path and the waypoints by type only: hundreds of 3-D surfaces cost seconds)
DETAIL_MAX_LEGS = 40
#: plan.png evaluates the trajectory and camera references at most at this many times
PLOT_SAMPLES = 4000
#: plan.png's resolution [dots per inch]: 1540 x 990 pixels
PLAN_DPI = 110
#: zlib level of the PNGs: 1 rather than Pillow's 6 (the same pixels, a slightly larger file,
#: encoded faster)
PNG_COMPRESS_LEVEL = 1


def pyplot():
    """matplotlib.pyplot on the Agg backend, imported on first use (``longtake plan --no-plot``
    and the leg table do not pay for it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Save ``fig`` as a PNG at ``path`` atomically (temporary file, then moved) and close it."""
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    pyplot().close(fig)
    return Path(path)


@dataclass(frozen=True)
class PlanSketch:
    """What plan.png shows of a flight plan alone (``longtake.reports.plots.plan_sketch``).

    Attributes:
        name: the plan's name.
        n_legs: its legs.
        positions: (N, 3) waypoint positions [m], ENU.
        types: each waypoint's type (``stop``, ``lock``, ``autonext``).
        names: each waypoint's name.
        radii: each waypoint's autonext ball radius [m] (None: none).
        corridors: each waypoint's corridor radius on the leg into it [m] (None: none).
        pois: (name, (3,) position [m]) of each point of interest, in the plan's order.
    """

    name: str
    n_legs: int
    positions: np.ndarray
    types: tuple[str, ...]
    names: tuple[str, ...]
    radii: tuple[float | None, ...]
    corridors: tuple[float | None, ...]
    pois: tuple[tuple[str, np.ndarray], ...]

    @property
    def detail(self) -> bool:
        """Names, balls and corridors drawn (up to DETAIL_MAX_LEGS legs)."""
        return self.n_legs <= DETAIL_MAX_LEGS


@dataclass(frozen=True)
class OfflineCurves:
    """The offline plan drawn thin beside a plan flown online: its path (K, 3) [m], its speed
    ``speed`` [m/s] at times ``t`` [s], its duration [s]."""

    path: np.ndarray
    t: np.ndarray
    speed: np.ndarray
    duration: float


@dataclass(frozen=True)
class FlownCurves:
    """A flight drawn over the plan: positions (M, 3) [m]; camera heading and elevation [deg] at
    times ``t`` [s] (each at most PLOT_SAMPLES-ish, decimated)."""

    position: np.ndarray
    t: np.ndarray
    heading_deg: np.ndarray
    elevation_deg: np.ndarray


@dataclass(frozen=True)
class PlanCurves:
    """What plan.png shows of a plan (``longtake.reports.plots.plan_curves``): at times ``t`` [s] the
    positions ``p`` (n, 3) [m], the speed [m/s], the drag-aware acceleration [m/s^2] and jerk
    [m/s^3] norms, the clamped speed of each time's leg ``vlim`` [m/s] and the camera's heading
    and elevation references [deg]; the leg boundaries ``knots`` [s], the validation positions
    (M, 3) [m], the acceleration and jerk limits, the duration [s]; ``label``: what the plan is
    (None: the plan; ``run --online``: the trajectory flown online)."""

    duration: float
    t: np.ndarray
    p: np.ndarray
    speed: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray
    vlim: np.ndarray
    heading_deg: np.ndarray
    elevation_deg: np.ndarray
    knots: np.ndarray
    validation: np.ndarray
    acc_max: float
    jerk_max: float
    label: str | None = None
    offline: OfflineCurves | None = None
    flown: FlownCurves | None = None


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


class PlanFigure:
    """plan.png in two steps: what the flight plan alone fixes, then what its plan adds.

    The constructor makes the figure from the :class:`PlanSketch` (known before the planner
    runs): the four axes and their labels, the waypoints by type, names, autonext balls,
    corridors and POIs; :meth:`finish` adds the :class:`PlanCurves`, the validation points, the
    limits, titles and legends in the order plan.png always had them, and saves;
    :meth:`make_ticks` makes the tick objects beforehand. The figure is not drawn before it is
    finished: a 3-D axis drawn once keeps its tick labels' places, and the ``tight_layout`` of
    other limits reads them (the figure would lose its top half).
    """

    def __init__(self, sketch: PlanSketch) -> None:
        plt = pyplot()
        self.sketch = sketch
        detail = sketch.detail
        # made at the dpi it is saved at: laid out (tight_layout) and drawn with one renderer, whose
        # text metrics it reuses (the layout moves by less than a pixel against another dpi)
        self.fig = fig = plt.figure(figsize=(14, 9), dpi=PLAN_DPI)
        self.ax3 = ax3 = fig.add_subplot(2, 2, 1, projection="3d")
        # (the trajectory's line, added by finish, draws under these whatever the order: a 3-D
        # axes draws its lines first and then its collections sorted by depth)
        P = sketch.positions
        for kind, colour in _TYPE_COLOUR.items():
            m = np.array([t == kind for t in sketch.types])
            if np.any(m):
                ax3.scatter(P[m, 0], P[m, 1], P[m, 2], color=colour, s=30 if detail else 8)
        if detail:
            for i, (kind, name) in enumerate(zip(sketch.types, sketch.names)):
                ax3.text(*P[i], f" {name}", fontsize=8)
                if kind == "autonext":
                    _sphere(ax3, P[i], sketch.radii[i], color="tab:green", lw=0.3, alpha=0.5)
                if i > 0 and sketch.corridors[i] is not None:
                    _cylinder(ax3, P[i - 1], P[i], sketch.corridors[i], color="tab:gray", alpha=0.08, linewidth=0)
        for name, poi in sketch.pois:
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
        """Make ``n`` tick objects on each axis now (else made while the figure is first laid out,
        after the plan is in; the layout uses as many as it needs, the others are not drawn)."""
        for ax in self.fig.axes:
            for axis in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None)):
                if axis is not None:
                    axis.get_major_ticks(n)
        return self

    def close(self) -> None:
        """Drop the figure unsaved."""
        pyplot().close(self.fig)

    def finish(self, path, curves: PlanCurves) -> Path:
        """Add ``curves`` and save the figure at ``path``; the figure is closed."""
        try:
            self._add(curves)
        except BaseException:
            self.close()
            raise
        self.fig.tight_layout()
        return save_figure(self.fig, path, dpi=PLAN_DPI)

    def _add(self, c: PlanCurves) -> None:
        sk, ax3, axk = self.sketch, self.ax3, self.axk
        detail, label, offline, flown = sk.detail, c.label, c.offline, c.flown
        p = c.p
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], "k-", lw=1.5, label="planned" if label is None else label)
        if offline is not None:
            po = offline.path
            ax3.plot(po[:, 0], po[:, 1], po[:, 2], "-", color="0.6", lw=0.8, label="offline plan")
        if flown is not None:
            fp = flown.position
            ax3.plot(fp[:, 0], fp[:, 1], fp[:, 2], "m--", lw=1.0, label="flown")
        ax3.scatter(*c.validation.T, color="k", marker="x", s=15 if detail else 4, label="validation")
        _set_equal_3d(ax3, np.vstack([p, sk.positions]))
        ax3.set_title(f"{sk.name}" + ("" if label is None else f", {label}") + f": {c.duration:.1f} s, {sk.n_legs} legs"
                      + ("" if offline is None else f" (offline plan {offline.duration:.1f} s)")
                      + ("" if detail else f" (names, balls, corridors drawn up to {DETAIL_MAX_LEGS} legs)"),
                      fontsize=9 if label else None)
        ax3.legend(loc="upper left", fontsize=7)

        t = c.t
        axk.plot(t, c.speed, label="|v| [m/s]")
        if offline is not None:
            axk.plot(offline.t, offline.speed, "-", color="0.6", lw=0.8, label="offline plan |v| [m/s]")
        axk.plot(t, c.vlim, "C0:", lw=1, label="clamped speed v~_i")
        axk.plot(t, c.acc, label="|a + λ(v - v_w)| [m/s²]")
        axk.axhline(c.acc_max, color="C1", ls=":", lw=1)
        axk.plot(t, c.jerk, label="|j| [m/s³]")
        axk.axhline(c.jerk_max, color="C2", ls=":", lw=1)
        _knot_lines(axk, c.knots)
        axk.legend(fontsize=7, loc="upper right")

        for axis, ax in self.axes_angle.items():
            ax.plot(t, c.heading_deg if axis == "heading" else c.elevation_deg,
                    label=f"{axis} ref" + ("" if label is None else " (published online)"))
            if flown is not None:
                ax.plot(flown.t, flown.heading_deg if axis == "heading" else flown.elevation_deg, "--",
                        label=f"camera {axis}")
            _knot_lines(ax, c.knots)
            ax.legend(fontsize=7)
