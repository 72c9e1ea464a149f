"""Helpers several test modules share (not a test module: pytest collects nothing here).

Fixtures live in ``conftest.py``; what is here are plain functions and tables: seeded random
plans, mission and sweep folders built by hand, distances to a path.
"""
from __future__ import annotations

import csv
import zipfile
from pathlib import Path

import numpy as np

from longtake.planning.flight_plan import FlightPlan, Waypoint


# ------------------------------------------------------------------------------ plans
def random_walk_plan(rng, n_legs, *, corridor_every=2, autonext=0.5, z0=5.0, z_min=None):
    """A seeded random walk: legs 6-14 m, autonext or lock waypoints, tight corridors on some legs;
    from ``z0`` up, kept at ``z_min`` or above where given."""
    p = np.array([0.0, 0.0, z0])
    wps = [Waypoint("W0", p.copy())]
    heading = 0.0
    for i in range(1, n_legs + 1):
        heading += rng.uniform(-2.0, 2.0)
        p = p + rng.uniform(6.0, 14.0) * np.array([np.cos(heading), np.sin(heading), rng.uniform(-0.2, 0.2)])
        if z_min is not None:
            p[2] = max(p[2], z_min)
        last = i == n_legs
        kind = "stop" if last else ("autonext" if rng.uniform() < autonext else "lock")
        wps.append(Waypoint(f"W{i}", p.copy(), kind, radius=rng.uniform(0.8, 2.0) if kind == "autonext" else None,
                            speed=rng.uniform(3.0, 7.0), corridor=0.6 if i % corridor_every == 0 else None))
    return FlightPlan(tuple(wps))


def low_walk_plan(rng, n_legs, autonext):
    """A seeded random walk of 6-14 m legs, autonext or lock waypoints, tight corridors on every
    second leg, low enough in places for ground rows (from 3 m up, at 1 m or above)."""
    return random_walk_plan(rng, n_legs, corridor_every=2, autonext=autonext, z0=3.0, z_min=1.0)


# ------------------------------------------------------------------------------ paths
def dense_path(traj, dt=0.02):
    """The trajectory's positions every ``dt`` [s], its end included."""
    t = np.arange(0.0, traj.duration, dt)
    return np.asarray(traj.evaluate(np.append(t, traj.duration)))


def dist_to_polyline(P, Q):
    """For each point of P, its distance to the polyline Q."""
    a, b = Q[:-1], Q[1:]
    d = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
    out = np.empty(len(P))
    for k, p in enumerate(P):
        s = np.clip(np.einsum("ij,ij->i", p - a, d) / L2, 0, 1)
        out[k] = np.min(np.linalg.norm(a + s[:, None] * d - p, axis=1))
    return out


# ------------------------------------------------------------------------------ mission files
def make_kmz(src: Path, out: Path, **replace: str) -> Path:
    """Zip a fixture folder (wpmz/...) into a KMZ; ``replace`` edits text in waylines.wpml."""
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(src.rglob("*")):
            if f.is_file():
                text = f.read_text()
                if f.name == "waylines.wpml":
                    for a, b in replace.items():
                        assert a in text
                        text = text.replace(a, b)
                z.writestr(f.relative_to(src).as_posix(), text)
    return out


# ------------------------------------------------------------------------------ a sweep folder
#: results.csv of the sweep folder :func:`make_sweep_dir` builds (the file format of longtake sweep)
RESULTS_HEADER = ["run_id", "scenario", "camera_control.controller", "wind.mean", "repeat", "status", "error",
                  "wall_s", "plan.duration_s", "flight.framing_rms_deg", "flight.jolt_score"]
RESULTS = [
    ["a1b2c3", "orbit_short", "foh_mpc", "[0, 0, 0]", "0", "ok", "", "3.2", "13.33", "0.25", "2.6"],
    ["d4e5f6", "orbit_short", "pd", "[3, 1, 0]", "0", "ok", "", "3.4", "13.33", "1.91", "8.75"],
    ["0badf1", "orbit_short", "zoh_mpc", "[3, 1, 0]", "1", "failed", "flight failed: diverged <at> t = 2 s & more",
     "0.8", "13.33", "", ""],
]


def make_sweep_dir(root: Path, run_dirs: dict[str, Path] | None = None) -> Path:
    """A sweep folder: results.csv, summary.csv, summary.md, plots/*.png, runs/<id>/ (one with a report)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = root / "sweep"
    (d / "plots").mkdir(parents=True)
    with open(d / "results.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(RESULTS_HEADER)
        w.writerows(RESULTS)
    with open(d / "summary.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["scenario", "camera_control.controller", "runs", "failures", "flight.framing_rms_deg.median",
                    "flight.framing_rms_deg.p90", "flight.framing_rms_deg.max"])
        w.writerow(["orbit_short", "foh_mpc", "1", "0", "0.25", "0.25", "0.25"])
        w.writerow(["orbit_short", "pd", "1", "0", "1.91", "1.91", "1.91"])
        w.writerow(["orbit_short", "zoh_mpc", "1", "1", "", "", ""])
    (d / "summary.md").write_text("# wind_study\n\n1 repeats (seed base_seed + k, base_seed 0); \n\n"
                                  "| scenario | controller |\n|---|---|\n")
    for name in ("framing_rms_deg_vs_wind", "jolt_score_vs_wind"):
        fig, ax = plt.subplots(figsize=(3, 2))
        ax.plot([0, 1, 2], [0.2, 0.5, 1.1])
        fig.savefig(d / "plots" / f"{name}.png", dpi=60)
        plt.close(fig)
    for row in RESULTS:
        (d / "runs" / row[0]).mkdir(parents=True)
    (d / "runs" / "a1b2c3" / "report.html").write_text("<!DOCTYPE html><title>run</title>")
    for run_id, src in (run_dirs or {}).items():
        import shutil

        shutil.rmtree(d / "runs" / run_id)
        shutil.copytree(src, d / "runs" / run_id)
    return d
