"""The planner's scipy.sparse, scipy.sparse.linalg and osqp are imported on first use
(longtake.qp.lazy): a receding-horizon plan of the dense windows does not import them (0.04 s of
``longtake plan``'s start), the whole plan, which uses them, still gets them."""
from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from longtake.qp.lazy import lazy_module

SCN = Path(__file__).resolve().parents[1] / "scenarios"
DEFERRED = ("scipy.sparse", "scipy.sparse.linalg", "osqp", "jinja2")


def test_a_stand_in_imports_its_module_on_first_use():
    import json

    assert lazy_module("json") is json  # imported already: the module itself
    name = "longtake.missions.wpml"
    sys.modules.pop(name, None)
    m = lazy_module(name)
    assert name not in sys.modules
    assert callable(m.read_wpml) and name in sys.modules  # read, imported, the real function
    assert m.read_wpml is sys.modules[name].read_wpml and "read_wpml" in vars(m)
    with pytest.raises(ModuleNotFoundError, match="no_such_module_of_longtake"):
        lazy_module("no_such_module_of_longtake").anything


def test_the_receding_windows_plan_without_scipy_sparse_or_osqp_and_the_whole_plan_with_them():
    code = textwrap.dedent(f"""
        import sys
        from longtake.planned import plan_scenario
        from longtake.scenario import load_scenario
        deferred = {DEFERRED!r}
        assert not [m for m in deferred if m in sys.modules]
        scn = load_scenario({str(SCN / "long_plan.yaml")!r})
        r = plan_scenario(scn, 5).result
        print(r.horizon, r.trajectory.n_segments, [m for m in deferred if m in sys.modules])
        r = plan_scenario(load_scenario({str(SCN / "example1.yaml")!r}), 0).result
        print(r.horizon, r.trajectory.n_segments, "scipy.sparse" in sys.modules)
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    receding, whole = r.stdout.splitlines()
    assert receding == "5 55 []"
    assert whole.split()[1:] == ["5", "True"] and whole.split()[0] in ("None", "0")


def test_preload_imports_the_planner_for_a_command_only():
    # longtake.entry preloads the command's modules under its Ctrl-C guard; --version, --help or
    # no command run nothing of the planner, and preloading it cost them 0.13 s
    code = textwrap.dedent("""
        import sys
        from longtake.commands import main as cli
        for argv in (["--version"], ["--help"], [], ["bogus"]):
            cli.preload(argv)
            assert "longtake.planned" not in sys.modules, argv
        cli.preload(["check", "x.yaml"])
        assert "longtake.planned" in sys.modules
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
