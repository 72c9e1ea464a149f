"""The command line's glue against a baseline revision's (``longtake/`` of a git revision, the
same ``planning/``, ``control/``, ``sim/`` and ``qp/``): start-up, the cost of ``check`` and
``plan``, and whether the two write the same files.

Each command runs as a subprocess, the baseline's with ``PYTHONPATH`` on an export of its
``longtake/`` (found before this checkout's editable install), the trees alternated run by run so
that the machine's drift hits both alike. Printed: per command the median CPU time (user and
system, of the child: on a loaded machine far steadier than its wall time) of each tree and the
median of the paired ratios (this / baseline); ``plan``'s planning is the same code in both, so
its ratio is that of the rest. Then the outputs of ``plan`` (trajectory.json, samples.csv) and
of ``run --no-video`` on orbit_short (also flight.csv) compared byte for byte.

Usage: python bench/bench_glue.py [--base b661568] [--reps 7] [--scenario scenarios/example1.yaml]
"""
from __future__ import annotations

import argparse
import filecmp
import os
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _export(rev: str, into: Path) -> Path:
    """``longtake/`` of ``rev`` under ``into`` (a folder to put on PYTHONPATH)."""
    into.mkdir(parents=True, exist_ok=True)
    archive = into / "base.tar"
    with open(archive, "wb") as f:
        subprocess.run(["git", "archive", rev, "longtake"], cwd=ROOT, stdout=f, check=True)
    with tarfile.open(archive) as t:
        t.extractall(into, filter="data")
    return into


def _run(args: list[str], base: Path | None, cwd: Path) -> tuple[float, str]:
    """The command's CPU time (user + system, the child's: on a loaded machine far steadier than
    its wall time) and what it printed."""
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if base is not None:
        env["PYTHONPATH"] = str(base)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = subprocess.run([sys.executable, "-m", "longtake", *args], capture_output=True, text=True, env=env, cwd=cwd)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(args)} ({'baseline' if base else 'this tree'}) failed: {r.stderr.strip()}")
    return cpu, r.stdout


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="b661568", help="the baseline revision (default: before the glue's move)")
    ap.add_argument("--reps", type=int, default=7, help="runs of each command per tree")
    ap.add_argument("--scenario", default="scenarios/example1.yaml", help="the scenario planned")
    args = ap.parse_args(argv)
    scn = str((ROOT / args.scenario).resolve())
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base = _export(args.base, tmp / "base")
        _run(["--version"], base, tmp)  # the baseline's modules compiled once, outside the timings
        commands = {"--version": ["--version"], "check": ["check", "-q", scn],
                    "plan": ["plan", scn, "--no-plot", "--out", "OUT"]}
        print(f"glue of this checkout against {args.base}'s; {args.reps} runs of each, alternated; "
              f"load average {os.getloadavg()[0]:.1f}")
        print(f"{'command (CPU)':<14} {'this [s]':>9} {'base [s]':>9} {'ratio':>7}")
        for name, cmd in commands.items():
            mine, theirs, ratios = [], [], []
            for k in range(args.reps):
                order = (None, base) if k % 2 == 0 else (base, None)
                got = {}
                for tree in order:
                    c = [str(tmp / f"out_{'b' if tree else 't'}_{k}") if a == "OUT" else a for a in cmd]
                    got[tree] = _run(c, tree, tmp)
                mine.append(got[None][0])
                theirs.append(got[base][0])
                ratios.append(got[None][0] / got[base][0])
            print(f"{name:<14} {statistics.median(mine):>9.3f} {statistics.median(theirs):>9.3f} "
                  f"{statistics.median(ratios):>7.3f}")
        same = []
        for tree, tag in ((None, "t"), (base, "b")):
            _run(["run", str(ROOT / "scenarios" / "orbit_short.yaml"), "--no-video", "--no-progress", "--out",
                  str(tmp / f"run_{tag}")], tree, tmp)
        for f in ("trajectory.json", "samples.csv"):
            same.append((f"plan {f}", filecmp.cmp(tmp / "out_t_0" / f, tmp / "out_b_0" / f, shallow=False)))
        for f in ("trajectory.json", "samples.csv", "flight.csv"):
            same.append((f"run orbit_short {f}", filecmp.cmp(tmp / "run_t" / f, tmp / "run_b" / f, shallow=False)))
        print("outputs: " + "; ".join(f"{n} {'identical' if ok else 'DIFFER'}" for n, ok in same))
    return 0


if __name__ == "__main__":
    sys.exit(main())
