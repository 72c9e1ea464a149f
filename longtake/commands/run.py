"""``longtake run SCENARIO``: plan, fly, film and score; print the flight's summary."""
from __future__ import annotations

import argparse
import sys

from longtake.commands.args import (RESTARTS_HELP, add_budget_argument, default_out, horizon_arg, load_scenario_arg,
                                    output_path, positive_float, warn_violations)
from longtake.errors import EXIT_EXPECT_FAILED, EXIT_OK

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    if args.as_app:  # the mission as its app would fly it (longtake/missions/apps)
        from longtake.commands.run_as import run_as

        return run_as(args)
    from longtake.run import RunOptions, run_scenario

    scn = load_scenario_arg(args.scenario, args.budget)
    out = args.out or default_out(args.scenario)
    opts = RunOptions(video=False if args.no_video else None, controller=args.controller, horizon=args.horizon,
                      restarts=args.restarts, width=args.width, height=args.height, fps=args.fps, quality=True if args.quality else None,
                      progress=not args.no_progress, rerun=args.rerun, online=args.online,
                      planner_slowdown=args.planner_slowdown, camera=args.camera)
    res = run_scenario(scn, out, opts)
    _print_summary(scn, res.metrics, out)
    if args.rerun:
        print(f"wrote {out}/flight.rrd (open it with: rerun {out}/flight.rrd)")
    warn_violations(args.scenario, res.metrics["plan"])
    bad = scn.expect.violations(res.metrics)
    if bad:
        for b in bad:
            print(f"{args.scenario}: expect: {b}", file=sys.stderr)
        return EXIT_EXPECT_FAILED if args.strict else EXIT_OK
    return EXIT_OK


def _fmt(x, spec: str = ".2f") -> str:
    return "-" if x is None else format(x, spec)


def _print_summary(scn, metrics: dict, out: str) -> None:
    p, f = metrics["plan"], metrics["flight"]
    on = p.get("online")
    # run --online: the plan part is the trajectory flown, the kept pieces of the windows planned in
    # flight (compute_s: their planning time), the offline plan's under "offline"; a flight cut short
    # before every window was planned kept the offline plan's outputs
    flown_online = p.get("source") == "online"
    if flown_online:
        first = ("plan duration", f"{p['duration_s']:.2f} s (flown online)", "planned in",
                 f"{p['compute_s'] * 1e3:.0f} ms (the windows)")
    else:
        first = ("offline plan" if on else "plan duration", f"{p['duration_s']:.2f} s", "planned in",
                 f"{p['compute_s'] * 1e3:.0f} ms")
    rows = [
        first,
        ("framing RMS", f"{_fmt(f.get('framing_rms_deg'))} deg", "framing max", f"{_fmt(f.get('framing_max_deg'))} deg"),
        ("framing RMS (POI)", f"{_fmt(f.get('framing_rms_px'), '.1f')} px", "jolt score", f"{_fmt(f.get('jolt_score'), '.1f')} deg/s^3"),
        ("tracking RMS", f"{_fmt(f.get('tracking_rms_m'), '.3f')} m", "real-time factor", f"{_fmt(f.get('real_time_factor'), '.1f')} x"),
    ]
    if f.get("min_height_m") is not None:
        rows.append(("lowest point", f"{f['min_height_m']:.3f} m above the ground", "at", f"{f['min_height_t_s']:.2f} s"))
    img = f.get("image") or {}
    if "marker_vs_projection_rms_px" in img:
        rows.append(("marker vs projection", f"{img['marker_vs_projection_rms_px']:.2f} px RMS",
                     "measured framing", f"{img['framing_rms_px_measured']:.1f} px RMS"))
    if "image_jolt_score" in f:
        rows.append(("image jolt score", f"{f['image_jolt_score']:.1f} deg/s^2", "gimbal clamped",
                     f"{100 * (f.get('clamped_fraction') or 0):.1f} %"))
    if "stability_score" in img:
        err = img.get("rate_rms_error_deg_s") or {}
        rows.append(("image stability", f"{_fmt(img['stability_score'], '.4f')}, ITF {_fmt(img['itf_db'], '.1f')} dB",
                     "image jerk RMS", f"{_fmt(img['angular_jerk_rms_deg_s3'], '.0f')} deg/s^3 (from the pixels)"))
        rows.append(("image rates vs sim", "/".join(_fmt(err.get(k), ".2f") for k in ("yaw", "pitch", "roll"))
                     + " deg/s RMS", "of the range", f"{100 * (img.get('rate_error_fraction_of_range') or 0):.1f} %, "
                     f"{img['frames_failed']} pairs failed"))
    if on:
        windows = f"{len(on['windows'])}, {on['interrupted']} interrupted, {on['deadline_misses']} late"
        if flown_online:
            rows.append(("offline plan", f"{on['offline_duration_s']:.2f} s, planned in "
                         f"{p['offline']['compute_s'] * 1e3:.0f} ms", "online / offline", f"{on['duration_ratio']:.3f} x"))
            rows.append(("windows", windows, "", ""))
        else:
            rows.append(("flown online", f"{on['duration_s']:.2f} s (cut short)", "windows", windows))
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    print(f"{scn.name} [{f['controller']}]")
    for r in rows:
        print("  " + "  ".join(c.ljust(w[i]) for i, c in enumerate(r)))
    files = "trajectory.json, samples.csv, flight.csv, metrics.json, plan.png, flight.png, report.html"
    print(f"wrote {out}/{{{files}{', onboard.mp4' if f.get('video') else ''}}}")


def register(sub: argparse._SubParsersAction) -> None:
    from longtake.control.controllers import CONTROLLERS as CONTROLLER_VARIANTS  # the one table, without the flight loop's imports

    p = sub.add_parser(
        "run", help="plan, fly, film and score a scenario",
        description="Plan the scenario, fly it in MuJoCo under the cascaded controller and the camera "
        "controller, render the onboard video and score framing and jolts. Writes onboard.mp4, "
        "flight.csv, metrics.json, trajectory.json, samples.csv, plan.png and flight.png.")
    p.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    p.add_argument("--out", type=output_path, metavar="DIR", help="output folder (default: renders/<scenario>)")
    p.add_argument("--no-video", action="store_true", help="fly headless (geometric scores only)")
    p.add_argument("--controller", choices=list(CONTROLLER_VARIANTS),
                   help="heading controller (default: the scenario's, else foh_mpc)")
    from longtake.sim.camera import CAMERA_MODELS

    p.add_argument("--camera", choices=list(CAMERA_MODELS),
                   help="camera model (default: the scenario's camera.model, else eis; ideal: the paper's "
                        "virtual gimbal)")
    p.add_argument("--horizon", type=horizon_arg, metavar="N", help="receding horizon override (0: whole plan)")
    p.add_argument("--restarts", action="store_true", help=RESTARTS_HELP)
    p.add_argument("--width", type=int, help="video width [px] (even)")
    p.add_argument("--height", type=int, help="video height [px] (even)")
    p.add_argument("--fps", type=int, help="video frame rate")
    p.add_argument("--quality", action="store_true", help="shadows, reflections and multisampling (slow on a CPU)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--strict", action="store_true", help="exit 1 when a bound of the scenario's expect: block fails")
    p.add_argument("--rerun", action="store_true", help="also write flight.rrd, a Rerun recording (extra: longtake[rerun])")
    p.add_argument("--online", action="store_true",
                   help="plan the receding windows in flight, each when a waypoint is validated (Sec. III-C; "
                        "N_H: --horizon, else the scenario's, else 3)")
    p.add_argument("--planner-slowdown", type=positive_float, default=1.0, metavar="K",
                   help="online: a window costs its wall planning time times K in simulated time (default 1)")
    p.add_argument("--as", dest="as_app", choices=("litchi", "px4", "dji"), metavar="APP",
                   help="fly a mission file as that app would (litchi, px4, dji; docs/app_flight_models.md)")
    add_budget_argument(p)
    p.set_defaults(func=run)
