"""The bones of longtake's self-contained HTML pages: escaping, tables, embedded JSON, the page.

A page is one file with its CSS and scripts inline and nothing fetched from the network; images
and the video are referenced by paths relative to the page, so a folder copied elsewhere still
shows everything. Used by :mod:`longtake.reports.run_page` and :mod:`longtake.reports.sweep_page`.
"""
from __future__ import annotations

import html
import json
import math
from typing import Any, Iterable, Sequence

__all__ = ["esc", "fmt_value", "json_script", "table", "page", "CSS"]

CSS = """
:root { --fg: #1d2330; --muted: #5d6778; --line: #d9dee7; --bg: #ffffff; --panel: #f5f7fa;
        --ok: #17803d; --bad: #c62828; --warn: #a15c00; --accent: #2f62c8; }
* { box-sizing: border-box; }
body { margin: 0; font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
       color: var(--fg); background: var(--bg); }
main { max-width: 1280px; margin: 0 auto; padding: 18px 24px 48px; }
h1 { font-size: 22px; margin: 4px 0 2px; }
h2 { font-size: 16px; margin: 26px 0 8px; padding-bottom: 4px; border-bottom: 1px solid var(--line); }
p.desc { margin: 2px 0 8px; color: var(--muted); }
.meta { color: var(--muted); font-size: 12px; }
.badge { display: inline-block; padding: 1px 9px; border-radius: 10px; font-weight: 600;
         font-size: 12px; color: #fff; vertical-align: middle; margin-left: 6px; }
.badge.ok { background: var(--ok); } .badge.bad { background: var(--bad); }
.badge.none { background: var(--muted); }
table { border-collapse: collapse; font-size: 13px; margin: 4px 0; }
th, td { padding: 3px 10px; border-bottom: 1px solid var(--line); text-align: right; white-space: nowrap; }
th { background: var(--panel); font-weight: 600; position: sticky; top: 0; }
td.l, th.l { text-align: left; }
td.ok { color: var(--ok); font-weight: 600; } td.bad { color: var(--bad); font-weight: 600; }
td.bind { background: #fff1d6; }
td.err { text-align: left; white-space: normal; color: var(--bad); max-width: 640px; }
tr:hover td { background: #eef3fb; }
.grid2 { display: grid; grid-template-columns: minmax(0, 1fr) minmax(0, 1fr); gap: 0 28px; }
.shot { display: grid; grid-template-columns: minmax(320px, 44%) minmax(0, 1fr); gap: 16px; align-items: start; }
.shot video { width: 100%; background: #000; border-radius: 4px; }
.readout { font: 12px/1.5 ui-monospace, SFMono-Regular, Menlo, monospace; color: var(--muted); margin-top: 6px; }
.chart { width: 100%; height: 168px; display: block; cursor: crosshair; user-select: none; }
.chart text { font: 11px system-ui, sans-serif; fill: var(--muted); }
.chart .title { fill: var(--fg); font-weight: 600; }
.chart .axis { stroke: #9aa3b2; stroke-width: 1; }
.chart .gridline { stroke: #eceff4; stroke-width: 1; }
.chart .knot { stroke: #c9cfda; stroke-width: 1; stroke-dasharray: 2 3; }
.chart .limit { stroke: var(--bad); stroke-width: 1; stroke-dasharray: 5 4; fill: none; }
.chart .cursor { stroke: #111; stroke-width: 1.2; }
.plots img { max-width: 100%; border: 1px solid var(--line); border-radius: 4px; margin: 4px 0 10px; }
.scroll { overflow-x: auto; max-height: 560px; overflow-y: auto; }
a { color: var(--accent); }
@media (max-width: 900px) { .grid2, .shot { grid-template-columns: 1fr; } }
"""


def esc(x: Any) -> str:
    """HTML-escaped text of ``x`` (quotes included)."""
    return html.escape(str(x), quote=True)


def fmt_value(x: Any, digits: int = 4) -> str:
    """A number as a person reads it (``digits`` significant digits), ``-`` for None or NaN."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            return "-"
        if x == 0:
            return "0"
        if abs(x) >= 10 ** digits or abs(x) < 10 ** -(digits - 1):
            return f"{x:.{digits - 1}e}"
        return f"{x:.{digits}g}" if abs(x) >= 1 else f"{x:.{digits - 1}f}".rstrip("0").rstrip(".")
    return str(x)


def json_script(element_id: str, obj: Any) -> str:
    """``obj`` as JSON in a ``<script type="application/json">`` element (safe against ``</script>``)."""
    text = json.dumps(obj, separators=(",", ":"), allow_nan=False)
    text = text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    return f'<script type="application/json" id="{esc(element_id)}">{text}</script>'


def table(header: Sequence[str], rows: Iterable[Sequence[Any]], *, left: Iterable[int] = (0,),
          classes: Iterable[Sequence[str]] | None = None, table_id: str | None = None) -> str:
    """An HTML table; cells are escaped text unless given as ``("html", markup)``.

    Args:
        header: column titles.
        rows: cell values (str, numbers through :func:`fmt_value`, or ``("html", markup)``).
        left: indices of left-aligned columns.
        classes: per row, a CSS class per cell ("" for none).
        table_id: the table element's id.
    """
    left = set(left)
    rows = list(rows)
    cls_rows = list(classes) if classes is not None else [[""] * len(r) for r in rows]
    id_attr = f' id="{esc(table_id)}"' if table_id else ""
    out = [f"<table{id_attr}><thead><tr>"]
    out += [f'<th class="{"l" if i in left else ""}">{esc(h)}</th>' for i, h in enumerate(header)]
    out.append("</tr></thead><tbody>")
    for r, cls in zip(rows, cls_rows):
        out.append("<tr>")
        for i, v in enumerate(r):
            c = " ".join(x for x in ("l" if i in left else "", cls[i] if i < len(cls) else "") if x)
            if isinstance(v, tuple) and len(v) == 2 and v[0] == "html":
                text = v[1]
            else:
                text = esc(fmt_value(v) if not isinstance(v, str) else v)
            out.append(f'<td class="{c}">{text}</td>' if c else f"<td>{text}</td>")
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def page(title: str, body: str, script: str = "") -> str:
    """A complete HTML document: inline CSS, ``body`` markup and an inline ``script``."""
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
        # nothing may be fetched from elsewhere: the page works offline and from file://
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'self' data: blob:; "
        "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src 'self' data:; media-src 'self' data: blob:\">"
        f"<title>{esc(title)}</title><style>{CSS}</style></head>\n<body><main>\n{body}\n</main>"
        + (f"<script>{script}</script>" if script else "")
        + "</body></html>\n"
    )
