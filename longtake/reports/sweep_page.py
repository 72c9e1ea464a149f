"""``report.html`` of a sweep folder (``longtake sweep``): the summary, the plots, what failed, every run.

Built from the sweep's files alone: ``results.csv`` (one row per run: ``run_id``, ``scenario``,
one column per axis, ``repeat``, ``status``, ``error``, ``wall_s``, then the metrics as
``plan.*`` / ``flight.*``), ``summary.csv`` (grouped by the axes), the PNGs under ``plots/`` and
each run's folder ``runs/<run_id>/`` (its own ``report.html``, linked by relative path). Like the
run report it is one self-contained file that works offline and from a copied folder.
"""
from __future__ import annotations

import csv
import math
import os
from pathlib import Path

from longtake.errors import LongtakeError
from longtake.reports.html import esc, json_script, page, table

__all__ = ["RESULTS_NAME", "is_sweep_dir", "read_results", "failed_rows", "build_sweep_report", "write_sweep_report"]

RESULTS_NAME = "results.csv"
SUMMARY_NAME = "summary.csv"
REPORT_NAME = "report.html"
#: status values of a run that ended as it should (anything else, or an error text, is a failure)
OK_STATUSES = frozenset({"ok", "done", "success", "skipped", "passed"})
#: the metric columns shown in the table of all runs, when present
KEY_METRICS = ("plan.duration_s", "flight.framing_rms_deg", "flight.framing_max_deg", "flight.jolt_score",
               "flight.tracking_rms_m", "flight.real_time_factor")


def is_sweep_dir(path: str | os.PathLike) -> bool:
    """True when ``path`` is a folder holding a sweep's ``results.csv``."""
    return (Path(path) / RESULTS_NAME).is_file()


def _read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            return list(reader.fieldnames or []), rows
    except FileNotFoundError:
        raise LongtakeError(f"{path}: no such file") from None
    except (csv.Error, UnicodeDecodeError) as e:
        raise LongtakeError(f"{path}: not a readable CSV file ({e})") from None


def read_results(sweep_dir: str | os.PathLike) -> tuple[list[str], list[dict[str, str]]]:
    """The header and rows of ``sweep_dir/results.csv``.

    Raises:
        LongtakeError: the file is missing, unreadable or lacks the ``run_id`` and ``status`` columns.
    """
    path = Path(sweep_dir) / RESULTS_NAME
    header, rows = _read_csv(path)
    missing = [c for c in ("run_id", "status") if c not in header]
    if missing:
        raise LongtakeError(f"{path}: header: expected the columns run_id and status, missing {', '.join(missing)}")
    return header, rows


def failed_rows(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    """The rows of runs that failed: a status outside :data:`OK_STATUSES`, or an error text."""
    return [r for r in rows if (r.get("status") or "").strip().lower() not in OK_STATUSES or (r.get("error") or "").strip()]


def _number(text: str | None):
    if text is None or text == "":
        return None
    try:
        v = float(text)
    except ValueError:
        return text
    if not math.isfinite(v):
        return None
    return int(v) if v.is_integer() and "." not in text and "e" not in text.lower() else v


def _axis_columns(header: list[str]) -> list[str]:
    """The axis columns: between ``scenario`` and ``repeat`` (the column order of results.csv)."""
    if "scenario" in header and "repeat" in header:
        return header[header.index("scenario") + 1: header.index("repeat")]
    fixed = {"run_id", "scenario", "repeat", "status", "error", "wall_s"}
    return [h for h in header if h not in fixed and not h.startswith(("plan.", "flight."))]


def _run_link(sweep_dir: Path, run_id: str) -> tuple[str, str] | str:
    run = Path("runs") / run_id
    if (sweep_dir / run / REPORT_NAME).is_file():
        return ("html", f'<a href="{esc((run / REPORT_NAME).as_posix())}">{esc(run_id)}</a>')
    if (sweep_dir / run).is_dir():
        return ("html", f'<a href="{esc(run.as_posix())}/">{esc(run_id)}</a>')
    return run_id


def build_sweep_report(sweep_dir: str | os.PathLike) -> str:
    """The HTML text of the report of the sweep in ``sweep_dir``.

    Raises:
        LongtakeError: ``sweep_dir`` has no readable ``results.csv``.
    """
    sweep_dir = Path(sweep_dir)
    header, rows = read_results(sweep_dir)
    axes = _axis_columns(header)
    failed = failed_rows(rows)
    name, note = _title(sweep_dir)
    parts = [f"<header><h1>{esc(name)} "
             f'<span class="badge {"bad" if failed else "ok"}">{len(failed)} failed</span></h1>',
             f'<div class="meta">sweep · {len(rows)} runs, {len(failed)} failed'
             + (f" · axes: {esc(', '.join(axes))}" if axes else "") + (f" · {esc(note)}" if note else "")
             + "</div></header>"]

    if (sweep_dir / SUMMARY_NAME).is_file():
        s_header, s_rows = _read_csv(sweep_dir / SUMMARY_NAME)
        n_left = sum(1 for h in s_header if not _is_numeric_column(h, s_rows)) or 1
        parts.append("<h2>summary</h2><div class=\"scroll\">"
                     + table(s_header, [[_number(r.get(h)) if _number(r.get(h)) is not None else "-" for h in s_header]
                                        for r in s_rows], left=range(n_left), table_id="summary")
                     + "</div>")

    plots = sorted((sweep_dir / "plots").glob("*.png")) if (sweep_dir / "plots").is_dir() else []
    if plots:
        imgs = "".join(f'<figure style="margin:0"><img src="plots/{esc(p.name)}" alt="{esc(p.stem)}">'
                       f'<figcaption class="meta">{esc(p.stem)}</figcaption></figure>' for p in plots)
        parts.append(f'<h2>plots</h2><div class="plots grid2">{imgs}</div>')

    if failed:
        f_rows = [(_run_link(sweep_dir, r["run_id"]), r.get("scenario", ""), *[r.get(a, "") for a in axes],
                   r.get("repeat", ""), r.get("status", ""), r.get("error", "") or "-") for r in failed]
        cls = [[""] * (len(r) - 1) + ["err"] for r in f_rows]
        parts.append("<h2>failed runs</h2>" + table(["run", "scenario", *axes, "repeat", "status", "error"], f_rows,
                                                    left=range(len(f_rows[0])), classes=cls, table_id="failed"))

    metrics = [m for m in KEY_METRICS if m in header]
    all_header = ["run", "scenario", *axes, "repeat", "status", "wall_s", *metrics]
    all_rows, all_cls = [], []
    for r in rows:
        bad = r in failed
        all_rows.append((_run_link(sweep_dir, r["run_id"]), r.get("scenario", ""), *[r.get(a, "") for a in axes],
                         _number(r.get("repeat")), r.get("status", ""), _number(r.get("wall_s")),
                         *[_number(r.get(m)) for m in metrics]))
        all_cls.append([""] * (3 + len(axes)) + ["bad" if bad else "ok"] + [""] * (1 + len(metrics)))
    parts.append('<h2>every run <span class="meta">(click a column title to sort)</span></h2><div class="scroll">'
                 + table(all_header, [[c if c is not None else "-" for c in r] for r in all_rows],
                         left=range(3 + len(axes)), classes=all_cls, table_id="runs") + "</div>")
    parts.append(json_script("report-data", {"runs": len(rows), "failed": len(failed)}))
    return page(f"{name} · longtake sweep report", "\n".join(parts), _SCRIPT)


def _title(sweep_dir: Path) -> tuple[str, str]:
    """The sweep's name and a one-line note: summary.md's heading and first paragraph, else the folder's name."""
    md = sweep_dir / "summary.md"
    lines = md.read_text(errors="replace").splitlines() if md.is_file() else []
    if lines and lines[0].startswith("# "):
        note = next((ln.strip() for ln in lines[1:] if ln.strip() and not ln.startswith("|")), "")
        return lines[0][2:].strip(), note.rstrip("; ")
    return sweep_dir.resolve().name, ""


def _is_numeric_column(name: str, rows: list[dict[str, str]]) -> bool:
    vals = [r.get(name) for r in rows if r.get(name) not in (None, "")]
    return bool(vals) and all(isinstance(_number(v), (int, float)) for v in vals)


def write_sweep_report(sweep_dir: str | os.PathLike) -> Path:
    """Write ``sweep_dir/report.html`` (atomically) from the sweep's files and return its path.

    Args:
        sweep_dir: the ``--out`` folder of ``longtake sweep`` (holding ``results.csv``).

    Returns:
        The path of the report.

    Raises:
        LongtakeError: ``sweep_dir`` holds no readable ``results.csv``.
    """
    from longtake.outputs import atomic_write_text

    sweep_dir = Path(sweep_dir)
    return atomic_write_text(sweep_dir / REPORT_NAME, build_sweep_report(sweep_dir))


_SCRIPT = r"""
(function () {
  document.querySelectorAll('table#runs, table#summary').forEach(tbl => {
    tbl.querySelectorAll('th').forEach((th, col) => {
      th.style.cursor = 'pointer';
      th.addEventListener('click', () => {
        const body = tbl.tBodies[0], rows = [...body.rows];
        const dir = th.dataset.dir === 'asc' ? -1 : 1;
        tbl.querySelectorAll('th').forEach(h => delete h.dataset.dir);
        th.dataset.dir = dir === 1 ? 'asc' : 'desc';
        const key = r => { const t = r.cells[col].textContent.trim(), v = parseFloat(t); return isNaN(v) || !/^[-+0-9.eE]+$/.test(t) ? t : v; };
        rows.sort((a, b) => { const x = key(a), y = key(b);
          if (typeof x === typeof y) return (x < y ? -1 : x > y ? 1 : 0) * dir;
          return (typeof x === 'number' ? -1 : 1) * dir; });
        rows.forEach(r => body.appendChild(r));
      });
    });
  });
})();
"""
