"""A sweep's results: ``results.csv`` (one row per run), ``summary.csv`` and ``summary.md`` (grouped
by the axes) and ``plots/`` (framing RMS, jolt score and tracking RMS against each numeric axis).

``results.csv``: ``run_id``, ``scenario``, one column per axis named by its field path, then one
per random field, ``repeat``, ``status`` (``ok`` / ``failed``), ``error``, ``wall_s``, then every
scalar plan and flight metric of ``metrics.json`` flattened (``plan.duration_s``,
``flight.framing_rms_deg``, ...). A list value (``wind.mean``) is written as ``[3, 1, 0]``.

``plots/``: framing RMS, jolt score and tracking RMS against each numeric axis, one line
(median, 10-90 % band) per controller, one panel per scenario, a log scale where values span
more than a factor 20.

``report.html`` (:mod:`longtake.reports.sweep_page`) shows them, with links to the runs' reports.

``summary.csv``: one row per scenario and combination of the axes (over the repeats): ``runs``,
``failures``, then ``<metric>.median``, ``<metric>.p90``, ``<metric>.max`` for each of
:data:`SUMMARY_METRICS` over the runs that ended ``ok``. ``summary.md``: the same as a table.
"""
from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from longtake.outputs import atomic_path, atomic_write_text

from .spec import SweepSpec

__all__ = ["write_results", "results_columns", "summarise", "SUMMARY_METRICS", "PLOT_METRICS", "numeric_axis_value"]

#: metrics summarised per group (median, p90, max)
SUMMARY_METRICS = ("flight.framing_rms_deg", "flight.framing_max_deg", "flight.jolt_score", "flight.tracking_rms_m",
                   "plan.duration_s")
#: metrics plotted against each numeric axis
PLOT_METRICS = (("flight.framing_rms_deg", "framing RMS [deg]"), ("flight.jolt_score", "jolt score [deg/s^3]"),
                ("flight.tracking_rms_m", "tracking RMS [m]"))
FIXED = ("run_id", "scenario")
AFTER = ("repeat", "status", "error", "wall_s")


def _cell(x: Any) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return repr(x) if math.isfinite(x) else ""
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_cell(v) for v in x) + "]"
    return str(x)


def results_columns(spec: SweepSpec, rows: Sequence[dict]) -> list[str]:
    """The column order of results.csv."""
    head = list(FIXED) + list(spec.axis_paths) + [r.path for r in spec.random] + list(AFTER)
    seen = set(head)
    plan, flight = [], []
    for row in rows:
        for k in row:
            if k not in seen:
                seen.add(k)
                (plan if k.startswith("plan.") else flight).append(k)
    return head + plan + flight


def _csv(columns: list[str], rows: Sequence[dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        w.writerow([_cell(row.get(c)) for c in columns])
    return buf.getvalue()


def _group_key(spec: SweepSpec, row: dict) -> tuple:
    return (row["scenario"],) + tuple(_cell(row.get(p)) for p in spec.axis_paths)


def summarise(spec: SweepSpec, rows: Sequence[dict]) -> list[dict]:
    """One dict per scenario and combination of the axes (first-seen order): ``scenario``, the
    axes, ``runs``, ``failures`` and ``<metric>.median / .p90 / .max`` (None with no value)."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(_group_key(spec, row), []).append(row)
    out = []
    for key, members in groups.items():
        g: dict[str, Any] = {"scenario": key[0]}
        for p in spec.axis_paths:
            g[p] = members[0].get(p)
        g["runs"] = len(members)
        g["failures"] = sum(1 for r in members if r["status"] != "ok")
        for m in SUMMARY_METRICS:
            vals = np.array([float(r[m]) for r in members if r["status"] == "ok" and isinstance(r.get(m), (int, float))
                             and not isinstance(r.get(m), bool) and math.isfinite(r[m])])
            g[f"{m}.median"] = float(np.median(vals)) if vals.size else None
            g[f"{m}.p90"] = float(np.percentile(vals, 90)) if vals.size else None
            g[f"{m}.max"] = float(np.max(vals)) if vals.size else None
        out.append(g)
    return out


def _md(spec: SweepSpec, summary: list[dict]) -> str:
    short = {"flight.framing_rms_deg": "framing RMS [deg]", "flight.framing_max_deg": "framing max [deg]",
             "flight.jolt_score": "jolt [deg/s^3]", "flight.tracking_rms_m": "tracking RMS [m]",
             "plan.duration_s": "duration [s]"}
    head = ["scenario", *spec.axis_paths, "runs", "failed"]
    stats = [("flight.framing_rms_deg", ("median", "p90")), ("flight.framing_max_deg", ("max",)),
             ("flight.jolt_score", ("median", "p90")), ("flight.tracking_rms_m", ("median", "max"))]
    for m, kinds in stats:
        head += [f"{short[m]} {k}" for k in kinds]
    lines = [f"# {spec.name}", ""]
    if spec.description:
        lines += [spec.description, ""]
    extra = [f"random: {', '.join(f'{r.path} {r.distribution}({r.a:g}, {r.b:g})' for r in spec.random)}"] if spec.random else []
    lines += [f"{spec.repeats} repeats (seed base_seed + k, base_seed {spec.base_seed}); " + "; ".join(extra), ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for g in summary:
        cells = [g["scenario"], *(_cell(g[p]) for p in spec.axis_paths), str(g["runs"]), str(g["failures"])]
        for m, kinds in stats:
            for k in kinds:
                v = g[f"{m}.{k}"]
                cells.append("-" if v is None else f"{v:.3g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def numeric_axis_value(x: Any) -> float | None:
    """A number for plotting: the value itself, the norm of a list of numbers, else None."""
    if isinstance(x, bool):
        return None
    if isinstance(x, (int, float)):
        return float(x)
    if isinstance(x, (list, tuple)) and x and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in x):
        return float(np.linalg.norm(np.asarray(x, dtype=float)))
    return None


def _controller(row: dict) -> str:
    return str(row.get("flight.controller") or row.get("camera_control.controller") or "?")


def _plots(out: Path, spec: SweepSpec, rows: Sequence[dict]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok"]
    written = []
    for axis, values in spec.axes:
        xs = [numeric_axis_value(v) for v in values]
        if any(x is None for x in xs) or len(set(xs)) < 2:
            continue
        is_vec = isinstance(values[0], (list, tuple))
        xlabel = f"|{axis}|" if is_vec else axis
        scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
        for metric, label in PLOT_METRICS:
            fig, axs = plt.subplots(1, len(scenarios), figsize=(4.8 * len(scenarios), 3.6), squeeze=False, sharey=True)
            for ax, scn in zip(axs[0], scenarios):
                mine = [r for r in ok if r["scenario"] == scn and isinstance(r.get(metric), (int, float))]
                for ctrl in dict.fromkeys(_controller(r) for r in mine):
                    pts: dict[float, list[float]] = {}
                    for r in mine:
                        if _controller(r) == ctrl:
                            pts.setdefault(numeric_axis_value(r[axis]), []).append(float(r[metric]))
                    x = np.array(sorted(pts))
                    med = np.array([np.median(pts[v]) for v in x])
                    lo = np.array([np.percentile(pts[v], 10) for v in x])
                    hi = np.array([np.percentile(pts[v], 90) for v in x])
                    line, = ax.plot(x, med, marker="o", label=ctrl)
                    ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.15, linewidth=0)
                ax.set_title(scn)
                vals = [float(r[metric]) for r in mine]
                if vals and min(vals) > 0 and max(vals) > 20 * min(vals):
                    ax.set_yscale("log")          # controllers an order of magnitude apart
                ax.set_xlabel(xlabel)
                ax.grid(True, alpha=0.3)
            axs[0][0].set_ylabel(f"{label}\nmedian, 10-90 % band")
            axs[0][-1].legend(fontsize=8)
            fig.tight_layout()
            name = re.sub(r"[^A-Za-z0-9_.-]+", "_", f"{metric.split('.')[-1]}_vs_{axis}") + ".png"
            path = out / "plots" / name
            with atomic_path(path, suffix=".png") as tmp:
                fig.savefig(tmp, dpi=110, format="png")
            plt.close(fig)
            written.append(path)
    return written


def write_results(out_dir: str | Path, spec: SweepSpec, rows: Sequence[dict]) -> list[Path]:
    """Write results.csv, summary.csv, summary.md, plots/*.png and, last, report.html (built from
    them: ``longtake.reports.sweep_page``) under ``out_dir``; return the paths."""
    out = Path(out_dir)
    paths = [atomic_write_text(out / "results.csv", _csv(results_columns(spec, rows), rows))]
    summary = summarise(spec, rows)
    cols = ["scenario", *spec.axis_paths, "runs", "failures"] + [f"{m}.{k}" for m in SUMMARY_METRICS
                                                                for k in ("median", "p90", "max")]
    paths.append(atomic_write_text(out / "summary.csv", _csv(cols, summary)))
    paths.append(atomic_write_text(out / "summary.md", _md(spec, summary)))
    paths += _plots(out, spec, rows)
    from longtake.reports.sweep_page import write_sweep_report

    paths.append(write_sweep_report(out))
    return paths
