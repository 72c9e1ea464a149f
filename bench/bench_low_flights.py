"""Low plans flown as users fly them: ``longtake run --no-video`` offline and ``--online
--planner-slowdown K``, on seeded random low plans (``bench_ground.low_plan``: lowest waypoint
0.4 m), through the CLI in a subprocess, so that another checkout's planner can be flown too.

Run: ``.venv/bin/python bench/bench_low_flights.py [--seeds 0-9] [--legs 8] [--slowdown 100]
[--repeats 1] [--tree /tmp/old]`` (``--tree``: a checkout with its own ``.venv`` whose
``longtake`` flies the plans, e.g. main before the ground work; default: this one).

Per run: the exit code (3: the flight crashed), whether the hull touched the ground, the lowest
point of the collision hull above the ground over the flight (from flight.csv's poses with this
checkout's :func:`longtake.sim.clearance.hull_lowest_z`, so a checkout without the
``flight.min_height_m`` metric is measured the same way), the lowest z of the planned (flown
online: published) trajectory, the tracking RMS, framing RMS and jolt score, and the online
planner's fallbacks (windows interrupted by their budget, deadline misses, first-piece bounds
dropped). Not a timed test; the figures are recorded in bench/results/ground.md.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bench_ground", ROOT / "bench" / "bench_ground.py")
bench_ground = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("bench_ground", bench_ground)
_spec.loader.exec_module(bench_ground)


def scenario_yaml(plan, horizon: int = 5) -> str:
    """The scenario file of a :class:`FlightPlan` of stop / lock / autonext waypoints (full
    precision, as tests/fixtures/low_pass.yaml)."""
    lines = [f"name: {plan.name}", f"horizon: {horizon}", "waypoints:"]
    for w in plan.waypoints:
        p = ", ".join(repr(float(x)) for x in w.position)
        extra = "" if w.speed is None else f", speed: {float(w.speed)!r}"
        if w.radius is not None and w.radius > 0:
            extra += f", radius: {float(w.radius)!r}"
        lines.append(f"  - {{name: {w.name}, position: [{p}], type: {w.type.value}{extra}}}")
    return "\n".join(lines) + "\n"


def hull_min_height(flight_csv: Path) -> tuple[float, float]:
    """(lowest hull point above the ground [m], when [s]) over the rows of flight.csv."""
    import mujoco

    from longtake.sim.clearance import ground_height, lowest_of_record, vehicle_hull
    from longtake.sim.world import build_world

    with open(flight_csv) as f:
        head = f.readline().strip().split(",")
        d = np.loadtxt(f, delimiter=",", ndmin=2)
    col = {h: d[:, i] for i, h in enumerate(head)}
    q = np.stack([col["qw"], col["qx"], col["qy"], col["qz"]], axis=1)
    R = np.empty((len(q), 9))
    for i, qi in enumerate(q):
        mujoco.mju_quat2Mat(R[i], qi / np.linalg.norm(qi))
    model = build_world(n_buildings=0, dressing=False)
    z, i = lowest_of_record(vehicle_hull(model, "bebop2"), np.stack([col["x"], col["y"], col["z"]], axis=1),
                            R.reshape(-1, 3, 3))
    return z - ground_height(model), float(col["t"][i])


def fly(tree: Path, scenario: Path, out: Path, online_k: float | None) -> dict:
    cmd = [str(tree / ".venv" / "bin" / "longtake"), "run", str(scenario), "--no-video", "--no-progress",
           "--out", str(out)]
    if online_k is not None:
        cmd += ["--online", "--planner-slowdown", f"{online_k:g}"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=tree, capture_output=True, text=True)
    row = {"rc": p.returncode, "wall_s": time.perf_counter() - t0, "err": p.stderr.strip().splitlines()[-1:]}
    row["contact"] = p.returncode == 3 and "touched 'ground'" in p.stderr
    if not (out / "flight.csv").exists():
        return row
    row["min_height_m"], row["min_height_t_s"] = hull_min_height(out / "flight.csv")
    m = json.loads((out / "metrics.json").read_text())
    f, pl = m["flight"], m["plan"]
    row.update(tracking_rms_m=f.get("tracking_rms_m"), framing_rms_deg=f.get("framing_rms_deg"),
               jolt=f.get("jolt_score"), metric_min_height_m=f.get("min_height_m"),
               duration_s=pl.get("duration_s"))
    with open(out / "samples.csv") as fs:
        hs = fs.readline().strip().split(",")
        zs = np.loadtxt(fs, delimiter=",", ndmin=2)[:, hs.index("z")]
    row["plan_min_z_m"] = float(zs.min())
    on = pl.get("online")
    if on:
        row.update(windows=len(on["windows"]), interrupted=on["interrupted"], late=on["deadline_misses"],
                   dropped=on["bound_drops"])
    return row


def _seeds(s: str) -> list[int]:
    out = []
    for part in s.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0-9", help="e.g. 0-9 or 0,5,13")
    ap.add_argument("--legs", type=int, default=8)
    ap.add_argument("--slowdown", type=float, default=100.0)
    ap.add_argument("--repeats", type=int, default=1, help="online flights per plan (the wall clock decides)")
    ap.add_argument("--tree", type=Path, default=ROOT, help="checkout (with .venv) whose longtake flies")
    ap.add_argument("--json", type=Path, help="also write the rows here")
    a = ap.parse_args()
    tree = a.tree.resolve()
    rows = []
    print(f"tree {tree}: {a.legs} legs, K = {a.slowdown:g}")
    print(f"{'seed':>4} {'mode':>7} {'rc':>3} {'contact':>7} {'min h m':>8} {'at s':>6} {'plan z m':>9} "
          f"{'track m':>8} {'framing':>8} {'jolt':>6} {'win':>4} {'int':>4} {'late':>4} {'drop':>4} {'dur s':>6}"
          f" {'wall s':>6}")
    with tempfile.TemporaryDirectory(prefix="low_flights_") as tmp:
        for seed in _seeds(a.seeds):
            scn = Path(tmp) / f"low_{a.legs}_{seed}.yaml"
            scn.write_text(scenario_yaml(bench_ground.low_plan(a.legs, seed)))
            for mode in ["offline"] + [f"K={a.slowdown:g}"] * a.repeats:
                k = None if mode == "offline" else a.slowdown
                out = Path(tmp) / f"run_{seed}_{len(rows)}"
                r = fly(tree, scn, out, k)
                r.update(seed=seed, mode=mode)
                rows.append(r)

                def g(key, spec):
                    v = r.get(key)
                    return format(v, spec) if v is not None else "-"
                print(f"{seed:>4} {mode:>7} {r['rc']:>3} {'YES' if r['contact'] else 'no':>7} "
                      f"{g('min_height_m', '8.3f')} {g('min_height_t_s', '6.2f')} {g('plan_min_z_m', '9.3f')} "
                      f"{g('tracking_rms_m', '8.3f')} {g('framing_rms_deg', '8.3f')} {g('jolt', '6.1f')} "
                      f"{g('windows', '4d')} {g('interrupted', '4d')} {g('late', '4d')} {g('dropped', '4d')} "
                      f"{g('duration_s', '6.1f')} {r['wall_s']:6.1f}"
                      + (f"  {r['err'][0][:120]}" if r["rc"] not in (0,) and r["err"] else ""), flush=True)
    for mode in sorted({r["mode"] for r in rows}):
        sel = [r for r in rows if r["mode"] == mode]
        hs = [r["min_height_m"] for r in sel if r.get("min_height_m") is not None and not r["contact"]]
        print(f"{mode}: {sum(r['contact'] for r in sel)} of {len(sel)} touched the ground, "
              f"{sum(r['rc'] != 0 for r in sel)} failed; lowest hull point of the others "
              f"{min(hs) if hs else float('nan'):.3f} m")
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
