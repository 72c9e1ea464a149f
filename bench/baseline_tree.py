"""A baseline tree of the planner for the benchmarks that compare it in one process.

:func:`baseline_packages` extracts packages of a git revision (``git archive``) into a temporary
folder and imports them beside the current ones as ``longtake.<name>_baseline``, each of the
baseline's ``longtake.<other>`` imports of the packages taken pointing at its own copy
(``bench_window_eval.py``: ``planning`` and ``qp``; ``bench_ratios.py``: ``planning`` alone).
"""
from __future__ import annotations

import importlib
import io
import subprocess
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def baseline_packages(ref: str, packages: tuple[str, ...] = ("planning", "qp"),
                      modules: tuple[str, ...] = ("planner", "times_of_flight", "flight_plan", "polynomial")):
    """The packages ``packages`` of git revision ``ref``, imported as ``longtake.<name>_baseline``
    (the first of them and its ``modules`` loaded); returns the first one's package."""
    data = subprocess.run(["git", "-C", str(ROOT), "archive", ref, *packages], capture_output=True,
                          check=True).stdout
    tmp = Path(tempfile.mkdtemp(prefix="longtake_baseline_"))
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(tmp, filter="data")
    for name in packages:
        (tmp / name).rename(tmp / f"{name}_baseline")
    for name in packages:  # the baseline's imports of the packages taken point at their copies
        for f in (tmp / f"{name}_baseline").rglob("*.py"):
            text = f.read_text()
            for other in packages:
                text = text.replace(f"longtake.{other}", f"longtake.{other}_baseline")
            f.write_text(text)
    import longtake

    longtake.__path__.append(str(tmp))  # subpackages of longtake: their ``..errors`` imports resolve
    for name in reversed(packages):
        importlib.import_module(f"longtake.{name}_baseline")
    pkg = importlib.import_module(f"longtake.{packages[0]}_baseline")
    for name in modules:
        importlib.import_module(f"{pkg.__name__}.{name}")
    return pkg
