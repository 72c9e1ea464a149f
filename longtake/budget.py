"""Resource budgets: what a plan or a run will cost, known before it is sampled, flown or written.

A plan's size follows from its duration: samples.csv holds one row every 1/50 s, a flight one
log row every T_S and one MuJoCo step every physics step, the video one frame every 1/fps. So
the costs are computed from the duration (a lower bound from the straight-line geometry at
``check`` time, the planned duration after planning) and compared with the scenario's
:class:`~longtake.scenario.BudgetSpec` before anything big is allocated; a plan beyond it is
refused in one line naming the budget key, the cost, the leg that costs most and the fix.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from longtake.errors import BudgetError, leg_label

__all__ = ["Needs", "RunShape", "plan_needs", "scenario_needs", "duration_lower_bound", "check_budget", "parse_budget_overrides",
           "SAMPLES_RATE_HZ", "WAYPOINTS_MAX"]

#: most waypoints in one plan: a scenario's ``waypoints``, the waypoint items of a mission file
WAYPOINTS_MAX = 10_000
#: rate of samples.csv [1/s]
SAMPLES_RATE_HZ = 50.0
# estimated bytes per row or frame (measured on the shipped scenarios' outputs, rounded up)
_SAMPLES_ROW_BYTES = 200      # samples.csv, 16 columns
_FLIGHT_ROW_BYTES = 360       # flight.csv, 29 columns
_FLIGHT_ROW_MEMORY = 1_000    # the flight log and its reference tables while flying and scoring
_VIDEO_BYTES_PER_PIXEL = 0.1  # H.264 at crf 23, generously


@dataclasses.dataclass(frozen=True)
class Needs:
    """What a plan (and a run) of ``duration_s`` costs.

    samples_rows: rows of samples.csv; flight_rows: rows of flight.csv (0: plan only);
    physics_steps: MuJoCo steps; frames: video frames; bytes: files plus the flight log in memory.
    """

    duration_s: float
    samples_rows: int
    flight_rows: int = 0
    physics_steps: int = 0
    frames: int = 0
    bytes: int = 0


@dataclasses.dataclass(frozen=True)
class RunShape:
    """What a run adds to a plan's costs: the flight, and the video when ``video``
    (``fps``, ``width``, ``height``: None takes the scenario's render settings)."""

    video: bool = False
    fps: int | None = None
    width: int | None = None
    height: int | None = None


def _count(x: float) -> int:
    """A count that may be astronomically large (a float beyond int range stays a huge int)."""
    if not math.isfinite(x):
        return 2**63
    return int(math.ceil(x - 1e-9))


def plan_needs(scenario, duration_s: float, *, run: bool = False, video: bool = False,
               fps: int | None = None, width: int | None = None, height: int | None = None) -> Needs:
    """The costs of planning (and, with ``run``, flying) ``scenario`` for ``duration_s``.

    Args:
        scenario: a :class:`~longtake.scenario.Scenario` (its sim rates and render settings).
        duration_s: the flight's planned duration [s] (or a lower bound of it).
        run: include the flight (log rows, physics steps) and, with ``video``, the frames.
        fps, width, height: video overrides (None: the scenario's render settings).
    """
    d = float(duration_s)
    samples = _count(d * SAMPLES_RATE_HZ) + 2
    nbytes = samples * _SAMPLES_ROW_BYTES
    if not run:
        return Needs(d, samples, bytes=nbytes)
    sim, render = scenario.sim, scenario.render
    flown = d + sim.duration_margin_s
    rows = _count(flown / sim.control_dt) + 1
    steps = _count(flown / sim.physics_dt)
    frames = 0
    nbytes += rows * (_FLIGHT_ROW_BYTES + _FLIGHT_ROW_MEMORY)
    if video:
        f = fps or render.fps
        frames = _count(flown * f) + 1
        nbytes += int(frames * (width or render.width) * (height or render.height) * _VIDEO_BYTES_PER_PIXEL)
    return Needs(d, samples, rows, steps, frames, nbytes)


def scenario_needs(scenario, duration_s: float, run: RunShape | None = None) -> Needs:
    """:func:`plan_needs` for a plan (``run`` None) or a run of the given shape."""
    if run is None:
        return plan_needs(scenario, duration_s)
    return plan_needs(scenario, duration_s, run=True, video=run.video, fps=run.fps, width=run.width, height=run.height)


def duration_lower_bound(plan) -> np.ndarray:
    """A lower bound of each leg's time of flight [s], (N,), from the straight-line geometry.

    A leg is at least as long as the segment between its waypoints less the autonext radii at
    its two ends, and is flown no faster than its reference speed (nor than the lateral and
    vertical speed limits together); the camera-rate bound (Sec. III-B) is a lower bound of its
    own. Computed from the waypoints alone, without allocating anything by duration.
    """
    from longtake.planning.camera import leg_min_durations

    P = plan.positions
    wps = plan.waypoints
    lim = plan.limits
    vmax = math.hypot(lim.speed_max, max(lim.climb_max, lim.descent_max))
    out = np.zeros(plan.n_legs)
    for i in range(plan.n_legs):
        length = math.dist(P[i], P[i + 1])
        cut = sum(w.radius or 0.0 for w in (wps[i], wps[i + 1]) if w.radius is not None)
        out[i] = max(0.0, length - cut) / min(wps[i + 1].speed, vmax)
    with np.errstate(all="ignore"):
        return np.maximum(out, np.asarray(leg_min_durations(plan), dtype=float))


def _secs(x: float) -> str:
    x = float(x)
    if not math.isfinite(x) or x >= 1e9:
        return f"{x:.3g} s"
    return f"{x:,.0f} s" if x >= 100 else f"{x:.3g} s"


def _fmt(n: float) -> str:
    if n >= 1e15:
        return f"{float(n):.3g}"
    return f"{int(n):,}"


def check_budget(scenario, needs: Needs, *, lower_bound: bool = False, legs: np.ndarray | None = None) -> None:
    """Refuse, in one line, ``needs`` beyond the scenario's budget.

    Args:
        scenario: the :class:`~longtake.scenario.Scenario` (its ``budget`` and waypoint names).
        needs: from :func:`plan_needs`.
        lower_bound: ``needs`` come from a lower bound of the duration (the message says "at least").
        legs: each leg's duration [s], to name the longest in the message, or None.

    Raises:
        BudgetError: naming the budget key (``budget.samples_max``) as the field.
    """
    b = scenario.budget
    checks = (
        ("samples_max", max(needs.samples_rows, needs.flight_rows),
         "samples.csv" if needs.samples_rows >= needs.flight_rows else "flight.csv", "rows"),
        ("physics_steps_max", needs.physics_steps, "the flight", "MuJoCo steps"),
        ("frames_max", needs.frames, "onboard.mp4", "frames"),
        ("bytes_max", needs.bytes, "the outputs and the flight log", "bytes"),
    )
    for key, value, what, unit in checks:
        limit = getattr(b, key)
        if value <= limit:
            continue
        least = "at least " if lower_bound else ""
        where = ""
        if legs is not None and len(legs):
            k = int(np.argmax(legs))
            names = [w.name for w in scenario.plan.waypoints]
            where = f"; the longest, {leg_label(k, names)}, {least}{_secs(legs[k])}"
        raise BudgetError(
            f"the flight lasts {least}{_secs(needs.duration_s)}{where}: {what} would take {least}{_fmt(value)} {unit}, "
            f"above the budget of {_fmt(limit)}; fly faster or shorter legs (reference speed, camera rate), or raise "
            f"budget.{key} in the scenario or with --budget {key}=N",
            file=str(scenario.path) if scenario.path else None, field=f"budget.{key}")


def parse_budget_overrides(items: list[str] | None, budget):
    """``["samples_max=2000000", ...]`` (the ``--budget`` flag) applied to ``budget``.

    Raises:
        BudgetError: an unknown key or a value that is no whole number >= 1 (field ``--budget``).
    """
    if not items:
        return budget
    known = [f.name for f in dataclasses.fields(budget)]
    kw = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in known:
            raise BudgetError(f"expected KEY=N with KEY one of {', '.join(known)}, got {item!r}", field="--budget")
        try:
            n = int(value.replace("_", "").strip())
        except ValueError:
            n = 0
        if not 1 <= n <= 2**53:
            raise BudgetError(f"{key}: expected a whole number >= 1, got {value!r}", field="--budget")
        kw[key] = n
    return dataclasses.replace(budget, **kw)
