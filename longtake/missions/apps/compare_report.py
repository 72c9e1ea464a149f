"""``DIR/report.html`` of ``longtake compare``: the flights side by side, on one clock.

One self-contained page (the bones of :mod:`longtake.reports.html`): the table of compare.json;
every flight's onboard video side by side, played, paused and sought together (one clock: the
first video leads, the others are put back on it whenever they drift by more than 0.08 s; a
video shorter than the clock holds its last frame); the framing error and the camera's
angular jerk of every flight on that clock, a click seeking every video there; the paths in
plan view with the waypoints and POIs, a dot on each flight's position at the clock's time.
Built from the run folders' own files (flight.csv, metrics.json), referenced relatively.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from longtake.reports.html import esc, fmt_value, json_script, page, table

__all__ = ["build_compare_report", "write_compare_report", "COLOURS"]

#: flight colours, in the order of the flights (the apps first, longtake last)
COLOURS = ("#c8552f", "#8a4fc8", "#17803d", "#2f62c8")
_MAX_POINTS = 1500


def _thin(t: np.ndarray, *ys: np.ndarray) -> list:
    step = max(1, int(np.ceil(t.size / _MAX_POINTS)))
    r = lambda a: [None if not np.isfinite(v) else round(float(v), 4) for v in a[::step]]  # noqa: E731
    return [r(t)] + [r(y) for y in ys]


def build_compare_report(out_dir: Path, doc: dict, mission) -> str:
    """The page's HTML for the compare folder ``out_dir`` (its run folders already written)."""
    from longtake.reports.run_page import FLIGHT_COLUMNS, camera_jerk_series, read_csv_columns

    out_dir = Path(out_dir)
    names = list(doc["flights"])
    flights = []
    for i, name in enumerate(names):
        f = read_csv_columns(out_dir / name / "flight.csv", FLIGHT_COLUMNS + ("x", "y"))
        fps = 30.0
        import json

        m = json.loads((out_dir / name / "metrics.json").read_text())
        fps = float((m.get("flight") or {}).get("fps") or fps)
        tj, jn = camera_jerk_series(f, fps)
        t, fe = _thin(f["t"], f["framing_error_deg"])
        tjj, jj = _thin(tj, jn)
        tp, x, y = _thin(f["t"], f["x"], f["y"])
        flights.append({"name": name, "label": doc["flights"][name]["model"], "colour": COLOURS[i % len(COLOURS)],
                        "video": f"{name}/onboard.mp4" if doc.get("video") and (out_dir / name / "onboard.mp4").exists() else None,
                        "framing": {"t": t, "y": fe}, "jerk": {"t": tjj, "y": jj}, "path": {"t": tp, "x": x, "y": y},
                        "duration": float(f["t"][-1]) if f["t"].size else 0.0})
    wps = [[round(float(w.position[0]), 3), round(float(w.position[1]), 3), w.name] for w in mission.waypoints]
    pois = [[round(float(p[0]), 3), round(float(p[1]), 3), k] for k, p in mission.pois.items()]
    data = {"flights": flights, "waypoints": wps, "pois": pois,
            "duration": max((f["duration"] for f in flights), default=1.0)}

    keys = ["model", "duration_s", "flown_s", "framing_rms_deg", "framing_max_deg", "framing_rms_deg_poi",
            "poi_in_frame_fraction", "jolt_score", "tracking_rms_m", "image_jolt_score", "framing_rms_px_measured"]
    rows = [[name] + [doc["flights"][name].get(k) for k in keys] for name in names]
    head = ["flight"] + keys
    notes = "".join(f"<li><b>{esc(n)}</b>: {esc(x)}</li>" for n in names for x in doc["flights"][n].get("notes", []))
    videos = "".join(
        f'<figure><figcaption style="color:{f["colour"]}"><b>{esc(f["name"])}</b> · {esc(f["label"])}</figcaption>'
        + (f'<video id="video-{esc(f["name"])}" class="sync" src="{esc(f["video"])}" muted preload="auto" playsinline></video>'
           if f["video"] else '<p class="meta">(flown without video)</p>') + "</figure>"
        for f in flights)
    body = (
        f"<header><h1>{esc(Path(doc['mission']).name)}: {esc(' vs '.join(names))}</h1>"
        f'<p class="desc">{esc(doc["format"])} mission flown as {esc(", ".join(doc["apps"]))} would, and as longtake '
        f'plans it; same world, wind (mean {esc(doc["wind"]["mean"])} m/s) and seed {esc(doc["seed"])}.</p></header>'
        f'<h2>the shots <span class="meta">(one clock: play, pause or click a curve)</span></h2>'
        f'<div class="videos">{videos}</div>'
        '<div class="controls"><button id="play">play</button> <button id="pause">pause</button> '
        '<span class="readout" id="clock">t = 0.00 s</span></div>'
        '<div class="grid2"><div><svg class="chart" id="chart-framing"></svg><svg class="chart" id="chart-jerk"></svg></div>'
        '<div><svg class="plan" id="plan"></svg></div></div>'
        f"<h2>numbers <span class=\"meta\">(compare.json)</span></h2><div class=\"scroll\">"
        f"{table(head, [[r[0], r[1]] + [fmt_value(v) if not isinstance(v, str) else v for v in r[2:]] for r in rows], left=(0, 1), table_id='compare')}</div>"
        + (f"<h2>what the video shows</h2><ul>{notes}</ul>" if notes else "")
        + '<h2>run folders</h2><p class="meta">' + " · ".join(f'<a href="{esc(n)}/report.html">{esc(n)}/report.html</a>' for n in names)
        + "</p>" + json_script("compare-data", data))
    return page(f"{Path(doc['mission']).name} · longtake compare", _STYLE + body, _SCRIPT)


def write_compare_report(out_dir: Path, doc: dict, mission) -> Path:
    """Write ``out_dir/report.html`` (atomically) and return its path."""
    from longtake.outputs import atomic_write_text

    return atomic_write_text(Path(out_dir) / "report.html", build_compare_report(out_dir, doc, mission))


_STYLE = """<style>
.videos { display: grid; grid-template-columns: repeat(auto-fit, minmax(300px, 1fr)); gap: 12px; }
.videos figure { margin: 0; } .videos video { width: 100%; background: #000; border-radius: 4px; }
.controls { margin: 8px 0; } .plan { width: 100%; height: 344px; display: block; background: var(--panel); border-radius: 4px; }
</style>"""

_SCRIPT = r"""
(function () {
  const D = JSON.parse(document.getElementById('compare-data').textContent);
  const NS = 'http://www.w3.org/2000/svg';
  const vids = [...document.querySelectorAll('video.sync')];
  const lead = vids[0] || null;
  const clock = document.getElementById('clock');
  let t = 0;
  const cursors = [];
  function el(name, attrs, parent) {
    const e = document.createElementNS(NS, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function chart(id, title, unit, key) {
    const svg = document.getElementById(id), W = svg.clientWidth || 600, H = svg.clientHeight || 168;
    svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
    const M = {l: 52, r: 10, t: 22, b: 20};
    let hi = 0;
    D.flights.forEach(f => f[key].y.forEach(v => { if (v !== null && v > hi) hi = v; }));
    hi = hi > 0 ? hi * 1.05 : 1;
    const X = s => M.l + (W - M.l - M.r) * s / D.duration, Y = v => H - M.b - (H - M.t - M.b) * v / hi;
    el('text', {x: M.l, y: 14, class: 'title'}, svg).textContent = `${title} [${unit}]`;
    el('line', {x1: M.l, x2: W - M.r, y1: H - M.b, y2: H - M.b, class: 'axis'}, svg);
    el('text', {x: 4, y: M.t + 8}, svg).textContent = hi.toPrecision(3);
    el('text', {x: W - M.r - 40, y: H - 4}, svg).textContent = `${D.duration.toFixed(1)} s`;
    D.flights.forEach(f => {
      const s = f[key];
      let d = '';
      for (let i = 0; i < s.t.length; i++) if (s.y[i] !== null) d += (d ? 'L' : 'M') + X(s.t[i]).toFixed(1) + ',' + Y(s.y[i]).toFixed(1);
      el('path', {d: d, fill: 'none', stroke: f.colour, 'stroke-width': 1.3, class: 'series'}, svg);
    });
    const c = el('line', {x1: M.l, x2: M.l, y1: M.t, y2: H - M.b, class: 'cursor'}, svg);
    cursors.push(s => { const x = X(s); c.setAttribute('x1', x); c.setAttribute('x2', x); });
    svg.addEventListener('click', ev => {
      const r = svg.getBoundingClientRect();
      const s = (ev.clientX - r.left) * W / r.width;
      seek(Math.max(0, Math.min(D.duration, (s - M.l) / (W - M.l - M.r) * D.duration)));
    });
  }
  function plan() {
    const svg = document.getElementById('plan'), W = svg.clientWidth || 600, H = svg.clientHeight || 344;
    svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
    const xs = [], ys = [];
    D.flights.forEach(f => { f.path.x.forEach(v => xs.push(v)); f.path.y.forEach(v => ys.push(v)); });
    D.waypoints.concat(D.pois).forEach(p => { xs.push(p[0]); ys.push(p[1]); });
    const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
    const k = Math.min((W - 40) / Math.max(x1 - x0, 1e-3), (H - 40) / Math.max(y1 - y0, 1e-3));
    const X = x => 20 + (x - x0) * k, Y = y => H - 20 - (y - y0) * k;
    D.flights.forEach(f => {
      let d = '';
      f.path.x.forEach((x, i) => { d += (i ? 'L' : 'M') + X(x).toFixed(1) + ',' + Y(f.path.y[i]).toFixed(1); });
      el('path', {d: d, fill: 'none', stroke: f.colour, 'stroke-width': 1.6, class: 'series'}, svg);
      const dot = el('circle', {r: 5, fill: f.colour, class: 'here'}, svg);
      cursors.push(s => {
        let i = f.path.t.findIndex(v => v >= s); if (i < 0) i = f.path.t.length - 1;
        dot.setAttribute('cx', X(f.path.x[i])); dot.setAttribute('cy', Y(f.path.y[i]));
      });
    });
    D.waypoints.forEach(p => {
      el('rect', {x: X(p[0]) - 3, y: Y(p[1]) - 3, width: 6, height: 6, fill: '#1d2330'}, svg);
      el('text', {x: X(p[0]) + 5, y: Y(p[1]) - 5}, svg).textContent = p[2];
    });
    D.pois.forEach(p => {
      el('circle', {cx: X(p[0]), cy: Y(p[1]), r: 6, fill: 'none', stroke: '#c62828', 'stroke-width': 2}, svg);
      el('text', {x: X(p[0]) + 7, y: Y(p[1]) + 4, fill: '#c62828'}, svg).textContent = p[2];
    });
    D.flights.forEach((f, i) => {
      el('rect', {x: W - 200, y: H - 14 - 16 * (D.flights.length - i), width: 10, height: 10, fill: f.colour}, svg);
      el('text', {x: W - 186, y: H - 5 - 16 * (D.flights.length - i)}, svg).textContent = `${f.name} (${f.label})`;
    });
  }
  function show(s) {
    t = s;
    clock.textContent = `t = ${s.toFixed(2)} s`;
    cursors.forEach(c => c(s));
  }
  function follow() {  // the followers back on the lead's clock (a shorter one holds its last frame)
    if (!lead) return;
    const s = lead.currentTime;
    vids.slice(1).forEach(v => {
      const want = Math.min(s, isFinite(v.duration) ? v.duration : s);
      if (Math.abs(v.currentTime - want) > 0.08) v.currentTime = want;
      if (lead.paused !== v.paused && want < (v.duration || Infinity)) { if (lead.paused) v.pause(); else v.play(); }
    });
    show(s);
  }
  function seek(s) {
    vids.forEach(v => { v.currentTime = Math.min(s, isFinite(v.duration) ? v.duration : s); });
    show(s);
  }
  function play() { return Promise.all(vids.map(v => v.play())); }
  function pause() { vids.forEach(v => v.pause()); follow(); }
  chart('chart-framing', 'framing error', 'deg', 'framing');
  chart('chart-jerk', 'camera angular jerk', 'deg/s\u00b3', 'jerk');
  plan();
  show(0);
  document.getElementById('play').addEventListener('click', play);
  document.getElementById('pause').addEventListener('click', pause);
  if (lead) {
    lead.addEventListener('timeupdate', follow);
    lead.addEventListener('seeked', follow);
    (function tick() { if (!lead.paused) follow(); requestAnimationFrame(tick); })();
  }
  window.longtakeCompare = {duration: D.duration, play: play, pause: pause, seek: seek, cursor: () => t,
                            times: () => vids.map(v => v.currentTime), videos: vids.length};
})();
"""
