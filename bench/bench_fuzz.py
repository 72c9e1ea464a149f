"""Robustness figures (issue 10): fresh seeded mutations of the shipped scenarios through
``longtake check``, every accepted one through ``longtake plan`` under a 60 s CPU limit, and
Ctrl-C / SIGTERM in the middle of a video run.

Prints: how many files were accepted and refused, tracebacks, refusals that name no locus or
take more than 3 lines, plans over the limit, half-written output sets, and what each
interrupted run left. The mutator and the runner are ``tests/fuzz_scenarios.py`` (the test
suite's, with another seed).

    .venv/bin/python bench/bench_fuzz.py                 # 1,000 mutations, seed 777, every accepted one planned
    .venv/bin/python bench/bench_fuzz.py --n 200 --plan 20 --workers 2
"""
from __future__ import annotations

import argparse
import collections
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from fuzz_scenarios import (  # noqa: E402
    check_batch,
    has_traceback,
    interrupt_video_runs,
    line_names_a_locus,
    mutations,
    plan_one,
)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="mutations (default 1000)")
    ap.add_argument("--seed", type=int, default=777, help="mutator seed (the test suite uses 20261215)")
    ap.add_argument("--plan", type=int, default=-1, help="plan this many accepted files (-1: all)")
    ap.add_argument("--limit-s", type=int, default=60, help="CPU limit of each plan [s]")
    ap.add_argument("--workers", type=int, default=2, help="plans run side by side")
    ap.add_argument("--no-signals", action="store_true", help="skip the interrupted video runs")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory(prefix="longtake-fuzz-") as tmp:
        tmp = Path(tmp)
        muts = mutations(args.n, args.seed)
        paths = []
        for m in muts:
            p = tmp / "in" / m.name
            p.parent.mkdir(exist_ok=True)
            p.write_bytes(m.data)
            paths.append(p)
        what = {str(p): m.what for p, m in zip(paths, muts)}
        t0 = time.perf_counter()
        results, tracebacks, stray, rcs = [], 0, 0, collections.Counter()
        for i in range(0, len(paths), 250):
            out = check_batch(paths[i:i + 250])
            results += out.results
            tracebacks += out.stderr.count("Traceback (most recent call last)")
            stray += len(out.stray)
            rcs[out.rc] += 1
        check_s = time.perf_counter() - t0
        accepted = [r for r in results if r.accepted]
        refused = [r for r in results if not r.accepted]
        bad_lines = [r for r in refused if len(r.lines) > 3 or not line_names_a_locus(r.lines[0], r.file)]
        loci = collections.Counter(r.lines[0][len(r.file) + 2:].split(": ")[0].split("[")[0].split(".")[0]
                                   for r in refused)
        print(f"check: {len(results)} files in {check_s:.1f} s ({1e3 * check_s / len(results):.1f} ms a file, "
              f"batches of 250): {len(accepted)} accepted, {len(refused)} refused; tracebacks {tracebacks}; "
              f"exit codes {dict(rcs)} (per batch); lines naming no file {stray}; refusals naming no locus "
              f"or over 3 lines {len(bad_lines)}")
        for r in bad_lines[:10]:
            print("   ", what[r.file], "|", r.lines)
        print("  refusals by locus:", ", ".join(f"{k} {v}" for k, v in loci.most_common(12)))

        sample = [Path(r.file) for r in accepted]
        if args.plan >= 0:
            sample = sample[: args.plan]
        t0 = time.perf_counter()
        with ThreadPoolExecutor(args.workers) as pool:
            outs = list(pool.map(lambda kf: plan_one(kf[1], tmp / "out" / f"p{kf[0]}", cpu_s=args.limit_s,
                                                     wall_s=10 * args.limit_s), enumerate(sample)))
        plan_s = time.perf_counter() - t0
        prc = collections.Counter(o.rc for o in outs)
        over = [o for o in outs if o.timed_out]
        half = [o for o in outs if o.out_state != ("complete" if o.rc == 0 else "absent")]
        tb = [o for o in outs if has_traceback(o.stderr)]
        long_err = [o for o in outs if o.rc != 0 and len(o.stderr.strip().splitlines()) > 3]
        noted = sum(1 for o in outs if o.rc == 0 and o.stderr.strip())
        walls = sorted(o.wall_s for o in outs)
        over_wall = sum(w > args.limit_s for w in walls)
        print(f"plan: {len(outs)} accepted files in {plan_s:.0f} s ({args.workers} side by side, {args.limit_s} s CPU "
              f"limit each): exit codes {dict(prc)}; tracebacks {len(tb)}; over the limit {len(over)}; half-written "
              f"sets {len(half)}; refusals over 3 lines {len(long_err)}; plans with notes or warnings {noted}; over {args.limit_s} s of wall time (a loaded "
              f"machine) {over_wall}; wall median "
              f"{walls[len(walls) // 2] if walls else 0:.1f} s, max {walls[-1] if walls else 0:.1f} s")
        refusals = collections.Counter(o.stderr.strip().split(": ")[1] if ": " in o.stderr else "?"
                                       for o in outs if o.rc == 2)
        if refusals:
            print("  plan refusals by locus:", ", ".join(f"{k} {v}" for k, v in refusals.most_common(6)))
        for o in (tb + over + half + long_err)[:10]:
            print("   ", Path(o.file).name, what[o.file], o.rc, o.out_state, o.stderr.strip()[-300:])

        if not args.no_signals:
            for r in interrupt_video_runs(tmp / "sig"):
                lines = r.stderr.strip().splitlines()
                print(f"{r.signal} at {r.signalled_after_s:.1f} s into `longtake run` (video): exit {r.rc}, "
                      f"{len(lines)} line(s) on stderr, traceback {has_traceback(r.stderr)}, left behind: "
                      f"{r.leftovers or 'nothing'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
