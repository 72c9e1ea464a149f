"""The shape of the code: no import circles among longtake's modules (deferred imports, the ones
inside functions, included), no module over 600 lines and no function over 120 in the glue
(longtake/), nothing that points outside the repository. Read from the source with ``ast``;
nothing is imported."""
from __future__ import annotations

import ast
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the import package's folders (pyproject's package-dir map)
FOLDERS = {"longtake": ROOT / "longtake", "longtake.qp": ROOT / "qp", "longtake.planning": ROOT / "planning",
           "longtake.control": ROOT / "control", "longtake.sim": ROOT / "sim"}
MODULE_LINES_MAX = 600
FUNCTION_LINES_MAX = 120


def _modules() -> dict[str, Path]:
    out = {}
    for pkg, folder in FOLDERS.items():
        for p in folder.rglob("*.py"):
            rel = p.relative_to(folder).with_suffix("")
            parts = [x for x in rel.parts if x != "__init__"]
            out[".".join([pkg, *parts])] = p
    return out


def _is_glue(name: str) -> bool:
    """A module of longtake/ (not of the folders mapped into the package)."""
    return not any(name == pkg or name.startswith(pkg + ".") for pkg in FOLDERS if pkg != "longtake")


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The longtake modules ``name`` imports, at any depth of its code."""
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:
                mod = ".".join(base[: len(base) - node.level + 1] + ([mod] if mod else []))
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        for t in targets:
            while t and t not in modules:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        # a package's __init__ is imported by each of its modules: an edge to it is not a circle
        # of the code's own (``longtake.flight.loop`` -> ``longtake.flight``)
        graph[name] = {m for m in _imports(name, path, modules) if not name.startswith(m + ".")}
    return graph


def test_the_checker_finds_a_circle_and_follows_relative_and_deferred_imports():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    modules = _modules()
    # longtake.scenario.mission_files reads missions inside functions (``from ..missions import``)
    assert "longtake.missions" in _imports("longtake.scenario.mission_files",
                                           modules["longtake.scenario.mission_files"], modules)


def test_no_import_circles_in_the_glue():
    assert [c for c in _cycles(_graph()) if any(_is_glue(m) for m in c)] == []


#: subpackages that are a layer of their own, above their parent package: the app flight models
#: fly a mission through the flight loop and the run, the mission readers below them do not
_OWN_UNITS = ("longtake.missions.apps",)


def _unit(name: str) -> str:
    """The package or top-level module of the glue ``name`` belongs to."""
    own = next((u for u in _OWN_UNITS if name == u or name.startswith(u + ".")), None)
    return own or ".".join(name.split(".")[:2])


def test_the_glue_packages_depend_one_way():
    """Between the glue's packages and top-level modules (``longtake.flight``, ``longtake.reports``,
    ``longtake.planned``, ...) too: ``scenario`` reads ``missions`` and never the other way, the
    reports draw from ``scoring`` and not from ``flight``, ``run`` is above the online planner."""
    graph: dict[str, set[str]] = {}
    for name, deps in _graph().items():
        if not _is_glue(name) or name == "longtake":
            continue
        top = _unit(name)
        graph.setdefault(top, set()).update(_unit(d) for d in deps
                                            if _is_glue(d) and d != "longtake" and _unit(d) != top)
    for deps in list(graph.values()):
        for d in deps:
            graph.setdefault(d, set())
    assert _cycles(graph) == []
    assert "longtake.scenario" not in graph["longtake.missions"] and "longtake.flight" not in graph["longtake.reports"]


def test_no_module_of_the_glue_over_600_lines_nor_a_function_over_120():
    long_modules, long_functions = [], []
    for name, path in _modules().items():
        if not _is_glue(name):
            continue
        text = path.read_text()
        if text.count("\n") > MODULE_LINES_MAX:
            long_modules.append((name, text.count("\n")))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > FUNCTION_LINES_MAX:
                    long_functions.append((f"{name}.{node.name}", n))
    assert long_modules == [] and long_functions == []


def test_nothing_points_outside_the_repository():
    """The design lives in docs/design.md: no file of the repository cites a document beside it,
    in the folder above the repository."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    outside = "../" + "shared"
    design = "DESIGN" + ".md"
    hits = []
    for f in files:
        p = ROOT / f
        if p.suffix not in (".py", ".md", ".toml", ".txt", ".yaml", ".cfg", "") or not p.is_file():
            continue
        try:
            text = p.read_text()
        except UnicodeDecodeError:
            continue
        hits += [f"{f}:{i}" for i, line in enumerate(text.splitlines(), 1) if outside in line or design in line]
    assert hits == []


def test_every_metric_the_report_shows_is_documented_with_its_unit():
    """docs/metrics.md is the one place metrics.json's keys are explained: each key the report
    gives a unit (``METRIC_UNITS``) is there with that unit, in its table row or beside it."""
    import re

    from longtake.reports.run_page import METRIC_UNITS

    text = (ROOT / "docs" / "metrics.md").read_text()
    rows = {m.group(1): m.group(2).strip() for m in re.finditer(r"^\| `([\w.\[\]*]+)` \| ([^|]*) \|", text, re.M)}
    missing = []
    for key, unit in METRIC_UNITS.items():
        row = next((u for k, u in rows.items() if k == key or k.endswith("." + key)), None)
        inline = f"`{key}` ({unit}" in text if unit else f"`{key}`" in text
        if not (row == unit or inline):
            missing.append((key, unit, row))
    assert missing == []
