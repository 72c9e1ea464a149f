"""Studies, not single runs: a sweep of scenarios over axes of their fields, on a local process
pool or a Ray cluster (``longtake sweep FILE --out DIR``).

- :mod:`.spec`: the sweep file, its validation and the expansion into runs (ids: a hash of
  the resolved scenario);
- :mod:`.engines`: where runs are evaluated (``LocalEngine``, ``RayEngine``);
- :mod:`.runner`: ``run_sweep`` (skips finished runs; a failed run is a row);
- :mod:`.results`: ``results.csv``, ``summary.csv``, ``summary.md``, ``plots/``;
- :mod:`.command`: the ``sweep`` subcommand.
"""
from .engines import ENGINES, Engine, EngineError, LocalEngine, RayEngine, make_engine
from .runner import SweepResult, execute_run, flatten_metrics, run_sweep
from .spec import RunSpec, SweepError, SweepSpec, expand_runs, load_sweep, parse_sweep

__all__ = ["ENGINES", "Engine", "EngineError", "LocalEngine", "RayEngine", "make_engine", "SweepResult",
           "execute_run", "flatten_metrics", "run_sweep", "RunSpec", "SweepError", "SweepSpec", "expand_runs",
           "load_sweep", "parse_sweep"]
