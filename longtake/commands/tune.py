"""``longtake tune``: the PSO tuning of the heading MPC (Sec. V-A) on a grid of horizons."""
from __future__ import annotations

import argparse

from longtake.commands.args import output_path
from longtake.errors import EXIT_OK

__all__ = ["register", "run"]


def _int_list(text: str) -> list[int]:
    try:
        vals = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from None
    if not vals or any(v < 1 for v in vals):
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return vals


def run(args: argparse.Namespace) -> int:
    from longtake.tune import run_tune

    from longtake.control.tuning import TuningSpec
    from longtake.control.virtual_model import VirtualModelParams

    from longtake.outputs import check_writable

    if args.figures:  # refused before the search, which can take minutes
        check_writable(args.figures, folder=True, option="--figures")
    model = VirtualModelParams.third_order() if args.order == 3 else VirtualModelParams()
    kw = dict(hp_values=args.hp, hu_values=args.hu, particles=args.particles, iterations=args.iterations,
              seed=args.seed, out_path=args.out, workers=args.workers, show_progress=not args.no_progress,
              spec=TuningSpec(model=model))
    if args.engine == "local" and not args.address and args.workers == 1:
        res = run_tune(**kw)  # in this process
    else:  # the sweep's engines: the local pool kept over the whole grid, or Ray
        from longtake.sweep.engines import make_engine

        with make_engine(args.engine, args.workers, args.address) as engine:
            res = run_tune(**kw, engine=engine)
    print(f"{'H_p':>4} {'H_u':>4} {'cost':>10} {'time [s]':>9}")
    for g in res.grid:
        print(f"{g.hp:>4} {g.hu:>4} {g.cost:>10.4g} {g.elapsed_s:>9.1f}")
    b = res.best
    print(f"best: {b.to_dict()} (cost {res.best_cost:.4g}), {res.elapsed_s:.1f} s in all")
    if res.out_path is not None:
        print(f"wrote {res.out_path}")
    if args.figures:
        from longtake.reports.tune_figures import make_figures

        for path in make_figures(args.figures, b):
            print(f"wrote {path}")
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> None:
    from longtake.control import DEFAULT_TUNED_PATH

    p = sub.add_parser(
        "tune", help="PSO tuning of the heading MPC weights (Sec. V-A)",
        description="Tune the four MPC weights by particle swarm optimisation on ideal step and ramp "
        "responses, for each (H_p, H_u) of a grid; write the best settings (used by `run` by default).")
    p.add_argument("--hp", type=_int_list, default=[10], help="prediction horizons, e.g. 8,10,12 (default 10)")
    p.add_argument("--hu", type=_int_list, default=[3], help="control horizons, e.g. 2,3 (default 3)")
    p.add_argument("--particles", type=int, default=32)
    p.add_argument("--iterations", type=int, default=60)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--order", type=int, choices=(2, 3), default=2,
                   help="virtual heading model: 2 (psi, r; D != 0, the default) or 3 (psi, r, r_dot; D = 0)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: every core)")
    from longtake.commands.sweep import add_engine_arguments

    add_engine_arguments(p, workers=False)
    p.add_argument("--out", type=output_path, default=str(DEFAULT_TUNED_PATH), help=f"settings file (default {DEFAULT_TUNED_PATH})")
    p.add_argument("--figures", type=output_path, metavar="DIR", help="also write Fig. 8 and Fig. 9 as PNG into DIR")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)
