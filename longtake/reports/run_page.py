"""``report.html`` of a run (or plan) folder: the shot beside the curves that explain it.

Built from the folder's files alone (``metrics.json``, ``flight.csv``, ``samples.csv``, the PNG
plots and ``onboard.mp4``), so ``longtake report DIR`` rebuilds it and a copied folder shows the
same page. One self-contained HTML file: CSS and scripts inline, nothing fetched from a network,
the plots and the video referenced by relative path. The framing error, the camera's angular
jerk and the speed are drawn in the page (SVG, from decimated series embedded as JSON) on the
video's clock: a cursor follows playback and a click on a curve seeks the video there. Video
time is simulation time: frame k is taken on the control step at ``k / fps`` (``FrameClock``).

The camera's angular jerk is recomputed from ``flight.csv`` exactly as ``jolt_score`` defines it
(:mod:`longtake.scoring.jolts`): the camera frame rebuilt from its logged heading and elevation (the
virtual gimbal keeps the horizon level), resampled at the video rate, differenced three times.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from longtake.errors import LongtakeError
from longtake.reports.html import esc, fmt_value, json_script, page, table
from longtake.reports.series import (DEFAULT_FPS, FLIGHT_COLUMNS, SAMPLES_COLUMNS, camera_jerk_series,
                                     decimate_minmax, read_csv_columns, video_fps)

__all__ = ["REPORT_NAME", "write_run_report", "build_run_report", "check_metrics", "read_csv_columns", "decimate_minmax",
           "camera_jerk_series", "video_fps", "METRIC_UNITS"]

REPORT_NAME = "report.html"
VIDEO_NAME = "onboard.mp4"
#: the folder's files the page links to, when present
_FILES = ("onboard.mp4", "flight.csv", "motion.csv", "samples.csv", "trajectory.json", "metrics.json", "scenario.yaml", "flight.rrd")

#: the unit of each number of metrics.json the page shows, by its key (docs/metrics.md lists them)
METRIC_UNITS = {
    "duration_s": "s", "max_speed": "m/s", "max_acc": "m/s²", "max_jerk": "m/s³", "corridor_excursion_m": "m",
    "compute_s": "s", "max_camera_rate_deg_s": "deg/s", "max_climb": "m/s", "max_descent": "m/s",
    "flown_s": "s", "framing_rms_deg": "deg", "framing_max_deg": "deg", "framing_rms_px": "px",
    "jolt_score": "deg/s³", "jolt_peak": "deg/s³", "angular_acc_rms_deg_s2": "deg/s²", "tracking_rms_m": "m",
    "tracking_max_m": "m", "yaw_tracking_rms_deg": "deg", "heading_ref_lag_rms_deg": "deg",
    "real_time_factor": "x", "wall_s": "s", "image_jolt_score": "deg/s²", "angular_jerk_rms_deg_s3": "deg/s³", "itf_db": "dB", "heading_chain_s": "s",
    "render_encode_s": "s", "marker_vs_projection_rms_px": "px", "marker_vs_projection_max_px": "px",
    "framing_rms_px_measured": "px", "clamped_fraction": "", "camera_rate_deg_s": "deg/s",
    "min_height_m": "m", "min_height_t_s": "s",
}


def _sliding_rms(y: np.ndarray, width: int) -> np.ndarray:
    if y.size == 0:
        return y
    w = max(1, min(width, y.size))
    return np.sqrt(np.convolve(y ** 2, np.ones(w) / w, mode="same"))


def _series(t, y, label: str, colour: str, dash: str = "", width: float = 1.4) -> dict:
    td, yd = decimate_minmax(np.asarray(t, float), np.asarray(y, float))
    r = lambda a, d: [None if not math.isfinite(v) else round(float(v), d) for v in a]  # noqa: E731
    return {"t": r(td, 4), "y": r(yd, 6), "label": label, "colour": colour, "dash": dash, "width": width}


def _leg_knots(legs: list[dict]) -> list[dict]:
    t0, out = 0.0, []
    for leg in legs:
        d = float(leg.get("duration_s") or 0.0)
        out.append({"t0": round(t0, 4), "t1": round(t0 + d, 4), "name": str(leg.get("name", leg.get("index")))})
        t0 += d
    return out


def _expect_rows(metrics: dict) -> tuple[list, list, bool | None]:
    """Rows of the expect table (bound, metric, value, relation, verdict) and the overall verdict."""
    from longtake.scenario import EXPECT_METRICS

    bounds = metrics.get("expect") or {}
    rows, cls, verdict = [], [], None
    for key, bound in bounds.items():
        path, kind = EXPECT_METRICS.get(key, (key, "max"))
        node = metrics
        for part in path.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        rel = "≤" if kind == "max" else "≥"
        if path.startswith("flight.") and not isinstance(metrics.get("flight"), dict):
            rows.append((key, path, None, f"{rel} {fmt_value(float(bound))}", "not flown"))
            cls.append([""] * 5)
            continue
        if node is None or not math.isfinite(float(node)):
            ok, value = False, None
        else:
            value = float(node)
            ok = value <= bound if kind == "max" else value >= bound
        verdict = ok if verdict is None else (verdict and ok)
        rows.append((key, path, value, f"{rel} {fmt_value(float(bound))}", "pass" if ok else ("missing" if value is None else "FAIL")))
        cls.append(["", "", "", "", "ok" if ok else "bad"])
    return rows, cls, verdict


def _flat(d: dict, prefix: str = "", skip=("legs", "limits", "margins")) -> list[tuple[str, object]]:
    out = []
    for k, v in d.items():
        if k in skip and not prefix:
            continue
        if isinstance(v, dict):
            out += _flat(v, f"{prefix}{k}.", skip)
        elif not isinstance(v, (list, tuple)):
            out.append((f"{prefix}{k}", v))
    return out


_LEG_NUMBERS = ("duration_s", "speed_limit", "max_speed", "max_acc", "max_jerk", "camera_rate_deg_s",
                "corridor_excursion_m", "autonext_distance_m")


def check_metrics(metrics: Any, path: str | os.PathLike) -> None:
    """Refuse a metrics.json the page cannot be built from, naming the field: the parts it reads
    (``plan``, its ``legs`` and ``limits``, ``flight``, ``expect``) of the wrong kind, or a
    number there that is not one.

    Raises:
        LongtakeError: ``path: field: expected ...``.
    """
    def bad(field: str, what: str, got: Any):
        shown = repr(got) if len(repr(got)) <= 40 else repr(got)[:37] + "..."
        return LongtakeError(f"expected {what}, got {shown}", file=str(path), field=field)

    def mapping(node: Any, field: str, optional: bool = True) -> dict:
        if node is None and optional:
            return {}
        if not isinstance(node, dict):
            raise bad(field, "a mapping" + (" or null" if optional else ""), node)
        return node

    def numbers(node: dict, keys, field: str, null: bool = True) -> None:
        for k in keys:
            v = node.get(k)
            if v is None and null:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise bad(f"{field}.{k}", "a number or null" if null else "a number", v)
            try:
                float(v)
            except OverflowError:
                raise bad(f"{field}.{k}", "a number within the float range", v) from None

    if not isinstance(metrics, dict) or not isinstance(metrics.get("plan"), dict):
        raise LongtakeError("expected the plan metrics of longtake plan or run", file=str(path), field="plan")
    plan = metrics["plan"]
    numbers(plan, ("duration_s",), "plan")
    legs = plan.get("legs")
    if legs is not None and not isinstance(legs, list):
        raise bad("plan.legs", "a list of legs", legs)
    for i, leg in enumerate(legs or []):
        numbers(mapping(leg, f"plan.legs[{i}]", optional=False), _LEG_NUMBERS, f"plan.legs[{i}]")
        active = leg.get("active")
        if active is not None and not (isinstance(active, list) and all(isinstance(a, str) for a in active)):
            raise bad(f"plan.legs[{i}].active", "a list of constraint names", active)
    limits = mapping(plan.get("limits"), "plan.limits")
    numbers(limits, list(limits), "plan.limits")
    online = plan.get("online")
    if isinstance(online, dict) and not isinstance(online.get("windows") or [], list):
        raise bad("plan.online.windows", "a list of windows", online.get("windows"))
    numbers(mapping(metrics.get("flight"), "flight"), ("fps", "flown_s"), "flight")
    expect = mapping(metrics.get("expect"), "expect")
    numbers(expect, list(expect), "expect", null=False)


def _metrics_table(d: dict) -> str:
    rows = [(k, v, METRIC_UNITS.get(k.rsplit(".", 1)[-1], "")) for k, v in _flat(d)]
    return table(["metric", "value", "unit"], rows, left=(0, 2))


def _plan_label(plan: dict) -> str:
    """What the plan part is: "planned", or after ``run --online`` the trajectory flown online
    (the kept pieces of the windows planned in flight; metrics.json ``plan.source``)."""
    if plan.get("source") != "online":
        return "planned"
    o = plan.get("online") if isinstance(plan.get("online"), dict) else {}
    return (f"flown online (K = {fmt_value(o.get('slowdown'))}, the kept pieces of {len(o.get('windows') or [])} "
            f"windows)")


def _leg_table(plan: dict) -> str:
    lim = plan.get("limits", {})
    header = ["leg", "to", "type", "time of flight [s]", "active", "max |v| / v~ [m/s]", "max acc / limit [m/s²]",
              "max jerk / limit [m/s³]", "camera rate / limit [deg/s]", "corridor exc. [m]", "autonext dist. [m]"]
    rows, cls = [], []

    def ratio(v, limit):
        if v is None or limit is None:
            return fmt_value(v), ""
        return f"{fmt_value(float(v), 3)} / {fmt_value(float(limit), 3)}", ("bind" if float(v) >= 0.99 * float(limit) else "")

    for leg in plan.get("legs", []):
        cells = [ratio(leg.get("max_speed"), leg.get("speed_limit")), ratio(leg.get("max_acc"), lim.get("acc_max")),
                 ratio(leg.get("max_jerk"), lim.get("jerk_max")),
                 ratio(leg.get("camera_rate_deg_s"), lim.get("camera_rate_max_deg"))]
        rows.append((str(leg.get("index")), str(leg.get("name")), str(leg.get("type")), leg.get("duration_s"),
                     ", ".join(leg.get("active") or []) or "-", *[c[0] for c in cells],
                     leg.get("corridor_excursion_m"), leg.get("autonext_distance_m")))
        cls.append(["", "", "", "", "", *[c[1] for c in cells], "", ""])
    return table(header, rows, left=(1, 2, 4), classes=cls, table_id="legs")


def _charts(out_dir: Path, metrics: dict, flight: dict | None, samples: dict | None, fps: float) -> list[dict]:
    plan = metrics.get("plan", {})
    expect = metrics.get("expect") or {}
    knots = _leg_knots(plan.get("legs", []))
    charts = []
    if flight is not None and flight["t"].size > 1:
        t = flight["t"]
        fr = {"id": "framing", "title": "framing error", "unit": "deg",
              "series": [_series(t, flight["framing_error_deg"], "framing error", "#2f62c8")], "limits": []}
        if "framing_max_deg" in expect:
            fr["limits"].append({"y": float(expect["framing_max_deg"]), "label": "expect framing_max_deg"})
        if "gimbal_clamped" in flight and np.any(flight["gimbal_clamped"] > 0.5):
            fr["series"].append(_series(t, np.where(flight["gimbal_clamped"] > 0.5, flight["framing_error_deg"], np.nan),
                                        "gimbal clamped", "#c62828", width=2.5))
        charts.append(fr)
        tj, jn = camera_jerk_series(flight, fps)
        if tj.size:
            w = int(round(0.5 * fps))
            jc = {"id": "jerk", "title": f"camera angular jerk (at {fmt_value(fps, 3)} fps)", "unit": "deg/s³",
                  "series": [_series(tj, jn, "per frame", "#8fb0e8", width=1.0),
                             _series(tj, _sliding_rms(jn, w), "RMS over 0.5 s", "#1f3f86", width=1.8)],
                  "limits": []}
            if "jolt_max" in expect:
                jc["limits"].append({"y": float(expect["jolt_max"]), "label": "expect jolt_max (on the RMS)"})
            charts.append(jc)
        speed = np.linalg.norm(np.column_stack([flight["vx"], flight["vy"], flight["vz"]]), axis=1)
        sc = {"id": "speed", "title": "speed", "unit": "m/s", "series": [], "limits": []}
        if samples is not None and samples["t"].size:
            ps = np.linalg.norm(np.column_stack([samples["vx"], samples["vy"], samples["vz"]]), axis=1)
            sc["series"].append(_series(samples["t"], ps, _plan_label(plan), "#9aa3b2", dash="4 3"))
        sc["series"].append(_series(t, speed, "flown", "#17803d"))
        sc["steps"] = [{"t0": k["t0"], "t1": k["t1"], "y": float(leg.get("speed_limit"))}
                       for k, leg in zip(knots, plan.get("legs", [])) if leg.get("speed_limit") is not None]
        charts.append(sc)
        if (out_dir / "motion.csv").is_file():  # the onboard video's rates from its pixels, beside the simulator's
            mo = read_csv_columns(out_dir / "motion.csv", ("t", "yaw_rate_deg_s", "true_yaw_rate_deg_s",
                                                            "pitch_rate_deg_s", "true_pitch_rate_deg_s"))
            charts.append({"id": "image-rates", "title": "camera yaw and pitch rates: from the pixels and the simulator",
                           "unit": "deg/s", "limits": [], "series": [
                               _series(mo["t"], mo["yaw_rate_deg_s"], "yaw, image", "#2f62c8"),
                               _series(mo["t"], mo["true_yaw_rate_deg_s"], "yaw, simulator", "#1d2330", dash="4 3"),
                               _series(mo["t"], mo["pitch_rate_deg_s"], "pitch, image", "#17803d"),
                               _series(mo["t"], mo["true_pitch_rate_deg_s"], "pitch, simulator", "#5d6778",
                                       dash="4 3")]})
    elif samples is not None and samples["t"].size:
        ts = samples["t"]
        v = np.linalg.norm(np.column_stack([samples["vx"], samples["vy"], samples["vz"]]), axis=1)
        j = np.linalg.norm(np.column_stack([samples["jx"], samples["jy"], samples["jz"]]), axis=1)
        sc = {"id": "speed", "title": "planned speed", "unit": "m/s", "series": [_series(ts, v, "planned", "#17803d")],
              "limits": [], "steps": [{"t0": k["t0"], "t1": k["t1"], "y": float(leg.get("speed_limit"))}
                                      for k, leg in zip(knots, plan.get("legs", [])) if leg.get("speed_limit") is not None]}
        jc = {"id": "jerk", "title": "planned jerk", "unit": "m/s³", "series": [_series(ts, j, "planned", "#8a4fc8")],
              "limits": [{"y": float(jerk_max), "label": "jerk_max"}]
              if (jerk_max := (plan.get("limits") or {}).get("jerk_max")) is not None else []}
        charts += [sc, jc]
    # the spans where the subject was hidden (flown; else the plan's warnings), shaded on every curve
    spans = (metrics.get("flight") or {}).get("occluded_spans") or plan.get("occlusions") or []
    occluded = [[float(s["t0_s"]), float(s["t1_s"])] for s in spans if isinstance(s, dict) and "t0_s" in s]
    for c in charts:
        c["knots"] = knots
        c["occluded"] = occluded
    return charts


def build_run_report(out_dir: str | os.PathLike, coming: tuple[str, ...] = (),
                     samples: dict[str, np.ndarray] | None = None) -> str:
    """The HTML text of ``out_dir``'s report (a ``longtake run`` or ``longtake plan`` folder).

    coming: files of the folder still being written beside the report, linked as if they were
    there (``longtake plan``'s plan.png, drawn by its worker: the output set appears only once
    it is in, or not at all).
    samples: the columns ``SAMPLES_COLUMNS`` of the folder's samples.csv as
    :func:`read_csv_columns` reads them, from its writer (``read_back`` of
    ``longtake.outputs.write_samples_csv``, which spares parsing the file again), else read here.

    Raises:
        LongtakeError: ``out_dir`` has no readable metrics.json.
    """
    out_dir = Path(out_dir)
    mpath = out_dir / "metrics.json"
    try:
        metrics = json.loads(mpath.read_text())
    except FileNotFoundError:
        raise LongtakeError(f"{mpath}: no such file (not a longtake run or plan folder)") from None
    except json.JSONDecodeError as e:
        raise LongtakeError(f"{mpath}: not valid JSON ({e})") from None
    except RecursionError:
        raise LongtakeError(f"{mpath}: nested too deeply to be the metrics of longtake plan or run") from None
    except UnicodeDecodeError as e:
        raise LongtakeError(f"{mpath}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    check_metrics(metrics, mpath)
    plan, fl = metrics["plan"], metrics.get("flight")
    flight = read_csv_columns(out_dir / "flight.csv", FLIGHT_COLUMNS) \
        if (fl and (out_dir / "flight.csv").exists()) else None
    if samples is None:
        samples = read_csv_columns(out_dir / "samples.csv", SAMPLES_COLUMNS) if (out_dir / "samples.csv").exists() else None
    has_video = bool(fl and fl.get("video")) and (out_dir / VIDEO_NAME).exists()
    # the rate jolts are measured at: the video's ("fps" of the flight metrics), else 30 Hz
    fps = float((fl or {}).get("fps") or (video_fps(out_dir / VIDEO_NAME) if has_video else None) or DEFAULT_FPS)

    name = str(metrics.get("scenario", out_dir.name))
    desc = str(metrics.get("description") or "")
    exp_rows, exp_cls, verdict = _expect_rows(metrics)
    badge = {True: '<span class="badge ok">expect: pass</span>', False: '<span class="badge bad">expect: FAIL</span>',
             None: f'<span class="badge none">{"expect: not flown" if exp_rows else "no expect bounds"}</span>'}[verdict]
    kind = f"run, controller {fl.get('controller', '?')}" if fl else "plan only"
    parts = [f"<header><h1>{esc(name)} {badge}</h1>",
             f'<p class="desc">{esc(desc)}</p>' if desc else "",
             f'<div class="meta">{esc(kind)} · {esc(_plan_label(plan))} {fmt_value(plan.get("duration_s"))} s over '
             f'{esc(plan.get("n_legs", len(plan.get("legs", []))))} legs'
             + (f' (offline plan {fmt_value(plan["offline"].get("duration_s"))} s)'
                if isinstance(plan.get("offline"), dict) else "")
             + (f' · flown {fmt_value(fl.get("flown_s"))} s' if fl else "") + "</div></header>"]
    if fl and fl.get("error"):
        parts.append(f'<p class="desc" style="color:var(--bad)"><b>flight failed:</b> {esc(fl["error"])}</p>')

    charts = _charts(out_dir, metrics, flight, samples, fps)
    expect_html = ("<h2>expect: bounds</h2>" + table(["bound", "metric", "value", "expected", "verdict"], exp_rows,
                                                     left=(0, 1), classes=exp_cls, table_id="expect")) if exp_rows else ""
    if charts:
        video = (f'<video id="onboard" src="{VIDEO_NAME}" controls muted preload="auto" playsinline></video>'
                 if has_video else "")
        chart_divs = "".join(f'<svg class="chart" id="chart-{c["id"]}" data-chart="{i}"></svg>' for i, c in enumerate(charts))
        title = "the shot" if has_video else ("the flight" if flight is not None else "the plan")
        hint = "click a curve to seek the video there" if has_video else "click a curve to move the cursor"
        parts.append(f'<h2>{title} <span class="meta">({hint})</span></h2>'
                     f'<div class="{"shot" if has_video else ""}"><div>{video}<div class="readout" id="readout"></div>'
                     f'{expect_html if has_video else ""}</div><div>{chart_divs}</div></div>')
    if expect_html and not (charts and has_video):  # beside the video when there is one
        parts.append(expect_html)
    parts.append(f"<h2>legs <span class=\"meta\">({esc(_plan_label(plan))}; shaded: within 1 % of a limit)</span></h2>"
                 f'<div class="scroll">{_leg_table(plan)}</div>')
    cols = [f"<div><h2>plan metrics <span class=\"meta\">({esc(_plan_label(plan))})</span></h2>"
            f"{_metrics_table(plan)}</div>"]
    if fl:
        cols.insert(0, f"<div><h2>flight metrics</h2>{_metrics_table(fl)}</div>")
    parts.append(f'<div class="grid2">{"".join(cols)}</div>')
    files = [f for f in _FILES if (out_dir / f).is_file() or f in coming]
    if files:
        links = " · ".join(f'<a href="{f}">{f}</a>' for f in files)
        rrd = ' <span class="meta">(flight.rrd: open it with <code>rerun flight.rrd</code>)</span>' \
            if "flight.rrd" in files else ""
        parts.append(f'<h2>files</h2><p class="meta">{links}{rrd}</p>')
    imgs = [f'<img src="{p}" alt="{p}">' for p in ("flight.png", "plan.png") if (out_dir / p).exists() or p in coming]
    if imgs:
        parts.append(f'<h2>plots</h2><div class="plots">{"".join(imgs)}</div>')
    data = {"charts": charts, "duration": float(fl.get("flown_s") if fl and fl.get("flown_s") else plan.get("duration_s") or 0.0),
            "fps": fps}
    parts.append(json_script("report-data", data))
    return page(f"{name} · longtake report", "\n".join(parts), _SCRIPT)


def write_run_report(out_dir: str | os.PathLike, coming: tuple[str, ...] = (),
                     samples: dict[str, np.ndarray] | None = None) -> Path:
    """Write ``out_dir/report.html`` from the folder's files (atomically) and return its path
    (``coming``, ``samples``: as :func:`build_run_report`)."""
    from longtake.outputs import atomic_write_text

    out_dir = Path(out_dir)
    return atomic_write_text(out_dir / REPORT_NAME, build_run_report(out_dir, coming, samples))


_SCRIPT = r"""
(function () {
  const D = JSON.parse(document.getElementById('report-data').textContent);
  const video = document.getElementById('onboard');
  const readout = document.getElementById('readout');
  const NS = 'http://www.w3.org/2000/svg';
  const M = {l: 58, r: 12, t: 36, b: 22};  // title row at y 13, leg names at y 29
  // the time axis is the flight's (the video's clock), or the plan's when nothing was flown
  const tEnd = D.duration > 0 ? D.duration : 1;
  let cursorT = 0;
  const charts = [];

  function el(name, attrs, parent) {
    const e = document.createElementNS(NS, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function niceTicks(lo, hi, n) {
    const span = hi - lo || 1, step0 = span / n, mag = Math.pow(10, Math.floor(Math.log10(step0)));
    const step = [1, 2, 5, 10].map(f => f * mag).find(s => s >= step0) || 10 * mag;
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) out.push(+v.toFixed(10));
    return out;
  }
  function valueAt(s, t) {
    let lo = 0, hi = s.t.length - 1;
    if (hi < 0 || t < s.t[0] || t > s.t[hi]) return null;
    while (hi - lo > 1) { const m = (lo + hi) >> 1; if (s.t[m] <= t) lo = m; else hi = m; }
    return (t - s.t[lo] < s.t[hi] - t) ? s.y[lo] : s.y[hi];
  }
  function draw(svg, c) {
    while (svg.firstChild) svg.removeChild(svg.firstChild);
    const W = svg.clientWidth || 600, H = svg.clientHeight || 150;
    svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
    let yMax = 0;
    c.series.forEach(s => s.y.forEach(v => { if (v !== null && v > yMax) yMax = v; }));
    (c.limits || []).forEach(l => { yMax = Math.max(yMax, l.y); });
    (c.steps || []).forEach(l => { yMax = Math.max(yMax, l.y); });
    yMax = yMax > 0 ? yMax * 1.08 : 1;
    const x = t => M.l + (W - M.l - M.r) * t / (tEnd || 1);
    const y = v => H - M.b - (H - M.t - M.b) * v / yMax;
    niceTicks(0, yMax, 3).forEach(v => {
      el('line', {x1: M.l, x2: W - M.r, y1: y(v), y2: y(v), class: 'gridline'}, svg);
      el('text', {x: M.l - 5, y: y(v) + 4, 'text-anchor': 'end'}, svg).textContent = +v.toPrecision(3);
    });
    niceTicks(0, tEnd, 8).forEach(t => {
      el('text', {x: x(t), y: H - 6, 'text-anchor': 'middle'}, svg).textContent = t + (t === 0 ? ' s' : '');
    });
    (c.knots || []).filter(k => k.t0 < tEnd).map(k => ({t0: k.t0, t1: Math.min(k.t1, tEnd), name: k.name})).forEach((k, i) => {
      if (i > 0) el('line', {x1: x(k.t0), x2: x(k.t0), y1: M.t - 18, y2: H - M.b, class: 'knot'}, svg);
      if (x(k.t1) - x(k.t0) > 28) el('text', {x: (x(k.t0) + x(k.t1)) / 2, y: M.t - 7, 'text-anchor': 'middle'}, svg).textContent = k.name;
    });
    (c.occluded || []).filter(o => o[0] < tEnd).forEach(o => {
      const r = el('rect', {x: x(o[0]), y: M.t, width: Math.max(1.5, x(Math.min(o[1], tEnd)) - x(o[0])),
                            height: H - M.t - M.b, class: 'occluded'}, svg);
      el('title', {}, r).textContent = `subject hidden ${o[0].toFixed(2)}-${o[1].toFixed(2)} s`;
    });
    el('line', {x1: M.l, x2: M.l, y1: M.t, y2: H - M.b, class: 'axis'}, svg);
    el('line', {x1: M.l, x2: W - M.r, y1: H - M.b, y2: H - M.b, class: 'axis'}, svg);
    (c.limits || []).forEach(l => {
      el('line', {x1: M.l, x2: W - M.r, y1: y(l.y), y2: y(l.y), class: 'limit'}, svg);
      el('text', {x: W - M.r - 4, y: y(l.y) - 4, 'text-anchor': 'end'}, svg).textContent = l.label;
    });
    if (c.steps && c.steps.length) {
      let d = '';
      c.steps.filter(s => s.t0 < tEnd).forEach((s, i) => { d += `${i ? 'L' : 'M'}${x(s.t0)},${y(s.y)}L${x(Math.min(s.t1, tEnd))},${y(s.y)}`; });
      el('path', {d: d, class: 'limit'}, svg);
    }
    c.series.forEach(s => {
      let d = '', pen = false;
      for (let i = 0; i < s.t.length; i++) {
        if (s.y[i] === null || s.t[i] > tEnd) { pen = false; continue; }
        d += `${pen ? 'L' : 'M'}${x(s.t[i]).toFixed(1)},${y(s.y[i]).toFixed(1)}`; pen = true;
      }
      el('path', {d: d, fill: 'none', stroke: s.colour, 'stroke-width': s.width, 'stroke-dasharray': s.dash || 'none', class: 'series'}, svg);
    });
    el('text', {x: M.l, y: 13, class: 'title'}, svg).textContent = `${c.title} [${c.unit}]`;
    let lx = W - M.r;
    c.series.slice().reverse().forEach(s => {
      const t = el('text', {x: lx, y: 13, 'text-anchor': 'end', fill: s.colour}, svg);
      t.textContent = s.label; t.style.fill = s.colour;
      lx -= 8 + 6.2 * s.label.length;
    });
    const cur = el('line', {y1: M.t, y2: H - M.b, class: 'cursor'}, svg);
    return {svg: svg, c: c, x: x, cursor: cur, W: W};
  }
  function setCursor(t) {
    cursorT = t;
    charts.forEach(ch => { const px = ch.x(Math.min(Math.max(t, 0), tEnd)); ch.cursor.setAttribute('x1', px); ch.cursor.setAttribute('x2', px); });
    if (!readout) return;
    const leg = (D.charts[0] && D.charts[0].knots || []).find(k => t >= k.t0 && t < k.t1);
    const bits = [`t = ${t.toFixed(2)} s`, leg ? `leg to ${leg.name}` : ''];
    D.charts.forEach(c => {
      const s = c.series[c.series.length - 1], v = valueAt(s, t);
      if (v !== null) bits.push(`${c.id} ${(+v).toPrecision(3)} ${c.unit}`);
    });
    readout.textContent = bits.filter(Boolean).join(' · ');
  }
  function seek(t) {
    t = Math.min(Math.max(t, 0), tEnd);
    if (video) {
      const d = isFinite(video.duration) ? video.duration : tEnd;
      video.currentTime = Math.min(t, Math.max(0, d - 1e-3));
    }
    setCursor(t);
  }
  function render() {
    charts.length = 0;
    document.querySelectorAll('svg.chart').forEach(svg => {
      const ch = draw(svg, D.charts[+svg.dataset.chart]);
      charts.push(ch);
      svg.onclick = ev => {
        const r = svg.getBoundingClientRect(), px = (ev.clientX - r.left) * ch.W / r.width;
        seek((px - M.l) / (ch.W - M.l - M.r) * tEnd);
      };
    });
    setCursor(cursorT);
  }
  render();
  window.addEventListener('resize', render);
  if (video) {
    const follow = () => { setCursor(video.currentTime); if (!video.paused && !video.ended) requestAnimationFrame(follow); };
    video.addEventListener('timeupdate', () => setCursor(video.currentTime));
    video.addEventListener('seeked', () => setCursor(video.currentTime));
    video.addEventListener('play', () => requestAnimationFrame(follow));
  }
  window.longtakeReport = {seek: seek, cursor: () => cursorT, duration: tEnd};
})();
"""
