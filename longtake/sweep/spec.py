"""Sweep files (YAML): read and validate them, and expand them into runs.

A sweep names scenario files and the values some of their fields take::

    name: wind_study
    scenarios: [../orbit_short.yaml]          # paths or globs, relative to this file
    axes:                                      # every combination; keys are scenario field paths
      camera_control.controller: [foh_mpc, zoh_mpc, pd]
      wind.mean: [[0, 0, 0], [3, 1, 0]]
    random:                                    # seeded samples per repeat
      sim.mass_error: {uniform: [-0.15, 0.15]}
    repeats: 5                                 # repeat k sets seed and wind.gusts.seed to base_seed + k
    base_seed: 0
    video: false

Any field of a scenario file is an axis: its value is written into the scenario's YAML mapping
at the field path (``wind.gusts.intensity``, ``limits.speed_max``, ``waypoints[2].speed``) and
the result is validated by the scenario parser, so a bad value is reported as one line naming
the sweep file, the axis and the scenario field. The random fields of repeat k are drawn from a
``numpy.random.Generator`` seeded with ``(base_seed + k, crc32(field path))``: the same draws in
every combination of the axes (common random numbers, so controllers are compared on the same
disturbances). A run's id is a hash of its resolved scenario mapping (and the video flag).
"""
from __future__ import annotations

import copy
import glob
import hashlib
import itertools
import json
import math
import re
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from longtake.errors import LongtakeError

__all__ = ["SweepError", "SweepSpec", "RunSpec", "RandomSpec", "load_sweep", "parse_sweep", "expand_runs",
           "set_field", "run_id", "run_count", "check_run_count", "RUNS_MAX"]

SWEEP_KEYS = ("name", "description", "scenarios", "axes", "random", "repeats", "base_seed", "video", "plots")
DISTRIBUTIONS = ("uniform", "normal")
#: fields each repeat sets (from base_seed + k): not axes
SEED_FIELDS = ("seed", "wind.gusts.seed")
#: the most runs a sweep expands into: each resolved scenario is validated before any run flies,
#: and a study this large of 15 s flights is days of two cores' time
RUNS_MAX = 100_000
#: the largest scenario seed (a numpy seed of 64 bits, signed)
SEED_MAX = 2**63 - 1
_PATH_RE = re.compile(r"^[A-Za-z_]\w*(\[\d+\])*(\.[A-Za-z_]\w*(\[\d+\])*)*$")
_PART_RE = re.compile(r"([A-Za-z_]\w*)((?:\[\d+\])*)")


class SweepError(LongtakeError):
    """A sweep file that cannot be read, does not follow the schema, or sets a bad scenario value."""


@dataclass(frozen=True)
class RandomSpec:
    """A random scenario field: ``uniform`` on [a, b] or ``normal`` with mean a, standard deviation b."""

    path: str
    distribution: str
    a: float
    b: float

    def sample(self, base_seed: int, repeat: int) -> float:
        """The value of repeat ``repeat`` (the same for every combination of the axes)."""
        rng = np.random.default_rng([int(base_seed) + int(repeat), zlib.crc32(self.path.encode())])
        if self.distribution == "uniform":
            return float(rng.uniform(self.a, self.b))
        return float(rng.normal(self.a, self.b))


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file. ``scenarios``: the scenario files (resolved globs, sorted, each once);
    ``axes``: (field path, values) in file order; ``random``: the random fields."""

    name: str
    description: str
    path: Path
    scenarios: tuple[Path, ...]
    axes: tuple[tuple[str, tuple], ...]
    random: tuple[RandomSpec, ...]
    repeats: int
    base_seed: int
    video: bool
    plots: bool

    @property
    def axis_paths(self) -> tuple[str, ...]:
        return tuple(p for p, _ in self.axes)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its id, scenario file and name, the axis values, repeat, random draws
    and the resolved scenario (its YAML text, parsed again in the worker)."""

    run_id: str
    scenario_file: Path
    scenario_name: str
    axis_values: tuple[tuple[str, Any], ...]
    repeat: int
    random_values: tuple[tuple[str, float], ...]
    text: str
    video: bool
    plots: bool


# --------------------------------------------------------------------------- field paths
def _split_path(path: str) -> list[str | int]:
    """``waypoints[2].speed`` -> ``['waypoints', 2, 'speed']``."""
    out: list[str | int] = []
    for part in path.split("."):
        m = _PART_RE.fullmatch(part)
        assert m is not None  # checked by _PATH_RE
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return out


def set_field(doc: dict, path: str, value: Any) -> None:
    """Write ``value`` into the scenario mapping ``doc`` at the field path (in place).

    Missing mappings on the way are created; a wind given as a bare mean ``[x, y, z]`` becomes
    ``{mean: [x, y, z]}`` first; a list index must exist. Raises ``KeyError`` with a message
    when the path cannot be followed.
    """
    keys = _split_path(path)
    node: Any = doc
    for i, key in enumerate(keys[:-1]):
        nxt = keys[i + 1]
        if isinstance(key, int):
            if not isinstance(node, list) or not -len(node) <= key < len(node):
                raise KeyError(f"{_show_prefix(keys[:i + 1])}: no such list element")
            child = node[key]
        else:
            if not isinstance(node, dict):
                raise KeyError(f"{_show_prefix(keys[:i])} is not a mapping")
            child = node.get(key)
            if key == "wind" and i == 0 and isinstance(child, list):
                child = {"mean": child}      # the bare-mean shorthand, as a mapping
            if child is None:
                child = [] if isinstance(nxt, int) else {}
            node[key] = child
        if isinstance(nxt, int) and not isinstance(child, list):
            raise KeyError(f"{_show_prefix(keys[:i + 1])} is not a list")
        node = child
    last = keys[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or not -len(node) <= last < len(node):
            raise KeyError(f"{_show_prefix(keys)}: no such list element")
        node[last] = value
    else:
        if not isinstance(node, dict):
            raise KeyError(f"{_show_prefix(keys[:-1])} is not a mapping")
        node[last] = value


def _show_prefix(keys: list) -> str:
    text = ""
    for k in keys:
        text += f"[{k}]" if isinstance(k, int) else (f".{k}" if text else k)
    return text or "(top level)"


def run_id(resolved: dict, video: bool) -> str:
    """12 hex digits of the SHA-256 of the resolved scenario mapping (canonical JSON) and ``video``."""
    blob = json.dumps({"scenario": resolved, "video": bool(video)}, sort_keys=True, separators=(",", ":"),
                      default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


# --------------------------------------------------------------------------- reading
def _yaml_load(text: str, file: str) -> Any:
    """YAML through the scenario files' own loader (the same numbers, duplicate keys rejected)."""
    from longtake.errors import ScenarioError
    from longtake.scenario.yaml_loader import load_yaml

    try:
        return load_yaml(text, file)
    except ScenarioError as e:
        raise SweepError(e.message, file=file, field=e.field) from None


def _show(x: Any) -> str:
    text = repr(x)
    return text if len(text) <= 60 else text[:57] + "..."


def _number(x: Any, file: str, field: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not np.isfinite(x):
        raise SweepError(f"expected a finite number, got {_show(x)}", file=file, field=field)
    return float(x)


def _integer(x: Any, file: str, field: str, ge: int) -> int:
    if isinstance(x, bool) or not isinstance(x, int) or x < ge:
        raise SweepError(f"expected a whole number >= {ge}, got {_show(x)}", file=file, field=field)
    return int(x)


def _field_path(key: Any, file: str, where: str) -> str:
    if not isinstance(key, str) or not _PATH_RE.fullmatch(key):
        raise SweepError(f"expected a scenario field path such as wind.gusts.intensity or waypoints[2].speed, "
                         f"got {_show(key)}", file=file, field=f"{where}.{key}" if isinstance(key, str) else where)
    if key in SEED_FIELDS:
        raise SweepError(f"{key} is set by repeats and base_seed (repeat k: base_seed + k), not an axis",
                         file=file, field=f"{where}.{key}")
    return key


def parse_sweep(text: str, file: str = "<sweep>", base_dir: Path | str = ".") -> SweepSpec:
    """Validate a sweep given as YAML text (``file`` names it in errors; scenario paths are relative
    to ``base_dir``). Every scenario file is found and the expanded runs are not checked here:
    :func:`expand_runs` does that."""
    import difflib

    doc = _yaml_load(text, file)
    if not isinstance(doc, dict):
        raise SweepError(f"expected a mapping of {', '.join(SWEEP_KEYS)}, got {_show(doc)}", file=file)
    for key in doc:
        if key not in SWEEP_KEYS:
            close = difflib.get_close_matches(str(key), SWEEP_KEYS, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise SweepError(f"unknown key{hint}; expected one of {', '.join(SWEEP_KEYS)}", file=file, field=str(key))
    base = Path(base_dir)
    name = doc.get("name", Path(file).stem if not file.startswith("<") else "sweep")
    if not isinstance(name, str) or not name.strip():
        raise SweepError(f"expected a non-empty text, got {_show(name)}", file=file, field="name")
    description = doc.get("description") or ""
    if not isinstance(description, str):
        raise SweepError(f"expected a text, got {_show(description)}", file=file, field="description")

    scn = doc.get("scenarios")
    if isinstance(scn, str):
        scn = [scn]
    if not isinstance(scn, list) or not scn:
        raise SweepError(f"required: a list of scenario files or globs (relative to the sweep file), got {_show(scn)}",
                         file=file, field="scenarios")
    files: list[Path] = []
    for i, pat in enumerate(scn):
        if not isinstance(pat, str) or not pat.strip():
            raise SweepError(f"expected a path or glob, got {_show(pat)}", file=file, field=f"scenarios[{i}]")
        full = Path(pat) if Path(pat).is_absolute() else base / pat
        hits = sorted(Path(p) for p in glob.glob(str(full), recursive=True) if Path(p).is_file()) \
            if glob.has_magic(pat) else ([full] if full.is_file() else [])
        if not hits:
            raise SweepError(f"no scenario file matches {pat!r} (looked for {full})", file=file, field=f"scenarios[{i}]")
        for h in hits:
            if h.resolve() not in {f.resolve() for f in files}:
                files.append(h)

    axes_node = doc.get("axes") or {}
    if not isinstance(axes_node, dict):
        raise SweepError(f"expected a mapping of scenario field paths to lists of values, got {_show(axes_node)}",
                         file=file, field="axes")
    axes = []
    for key, values in axes_node.items():
        path = _field_path(key, file, "axes")
        if not isinstance(values, list) or not values:
            raise SweepError(f"expected a non-empty list of values, got {_show(values)}", file=file, field=f"axes.{path}")
        axes.append((path, tuple(values)))

    rnd_node = doc.get("random") or {}
    if not isinstance(rnd_node, dict):
        raise SweepError(f"expected a mapping of scenario field paths to {{uniform: [a, b]}} or {{normal: [mean, std]}}, "
                         f"got {_show(rnd_node)}", file=file, field="random")
    rnd = []
    for key, dist in rnd_node.items():
        path = _field_path(key, file, "random")
        where = f"random.{path}"
        if path in dict(axes):
            raise SweepError("this field is already an axis; a field is either an axis or random", file=file, field=where)
        if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in DISTRIBUTIONS:
            raise SweepError(f"expected {{uniform: [low, high]}} or {{normal: [mean, std]}}, got {_show(dist)}",
                             file=file, field=where)
        kind, ab = next(iter(dist.items()))
        if not isinstance(ab, list) or len(ab) != 2:
            raise SweepError(f"expected two numbers, got {_show(ab)}", file=file, field=f"{where}.{kind}")
        a, b = (_number(x, file, f"{where}.{kind}[{j}]") for j, x in enumerate(ab))
        if kind == "uniform" and not a <= b:
            raise SweepError(f"expected low <= high, got [{a:g}, {b:g}]", file=file, field=f"{where}.{kind}")
        if kind == "uniform" and not np.isfinite(b - a):
            raise SweepError(f"expected a range high - low within the float range, got [{a:g}, {b:g}]", file=file,
                             field=f"{where}.{kind}")
        if kind == "normal" and not b >= 0:
            raise SweepError(f"expected a standard deviation >= 0, got {b:g}", file=file, field=f"{where}.{kind}[1]")
        rnd.append(RandomSpec(path, kind, a, b))

    repeats = _integer(doc.get("repeats", 1), file, "repeats", 1)
    base_seed = _integer(doc.get("base_seed", 0), file, "base_seed", 0)
    if base_seed + repeats - 1 > SEED_MAX:
        raise SweepError(f"expected a whole number <= {SEED_MAX - repeats + 1} (repeat k's seed, base_seed + k, is a "
                         f"scenario seed, at most 2^63 - 1), got {_show(base_seed)}", file=file, field="base_seed")
    flags = {}
    for key in ("video", "plots"):
        v = doc.get(key, False)
        if not isinstance(v, bool):
            raise SweepError(f"expected true or false, got {_show(v)}", file=file, field=key)
        flags[key] = v
    spec = SweepSpec(name=name, description=description, path=Path(file), scenarios=tuple(files), axes=tuple(axes),
                     random=tuple(rnd), repeats=repeats, base_seed=base_seed, **flags)
    check_run_count(spec)
    return spec


def run_count(spec: SweepSpec) -> int:
    """The runs ``spec`` expands into before duplicates are dropped: scenarios x the product of
    the axes' lengths x repeats."""
    return len(spec.scenarios) * math.prod(len(v) for _, v in spec.axes) * spec.repeats


def check_run_count(spec: SweepSpec) -> None:
    """Refuse a sweep of more than :data:`RUNS_MAX` runs (a typo in ``repeats`` or an axis of
    thousands of values), before anything is expanded.

    Raises:
        SweepError: naming the sweep file and ``repeats`` or ``axes``.
    """
    n = run_count(spec)
    if n > RUNS_MAX:
        field = "repeats" if len(spec.scenarios) * spec.repeats > RUNS_MAX or not spec.axes else "axes"
        raise SweepError(f"the sweep expands into {n:,} runs ({len(spec.scenarios)} scenarios x "
                         f"{math.prod(len(v) for _, v in spec.axes):,} axis combinations x {spec.repeats:,} repeats), "
                         f"above the {RUNS_MAX:,} a sweep may have: fewer axis values or repeats",
                         file=str(spec.path), field=field)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file; raises :class:`SweepError` naming the file and the field."""
    file = str(path)
    p = Path(path)
    if not p.is_file():
        raise SweepError("file not found" if not p.exists() else "not a file", file=file)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise SweepError(f"cannot read the file: {e}", file=file) from None
    return parse_sweep(text, file=file, base_dir=p.parent)


# --------------------------------------------------------------------------- expansion
def _plain(x: Any) -> Any:
    """Numbers from numpy as Python numbers (YAML and JSON write them plainly)."""
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def expand_runs(spec: SweepSpec) -> list[RunSpec]:
    """Every run of the sweep, in order: scenario, then the axes' cartesian product (the first
    axis varying slowest), then the repeats. Each resolved scenario is validated here.

    Raises:
        SweepError: a value does not fit its scenario field (one line: the sweep file, the axis
            and its value's index, the scenario file and field, what was expected).
    """
    from longtake.scenario import parse_scenario

    check_run_count(spec)  # again: ``--repeats`` replaces the file's
    file = str(spec.path)
    runs: list[RunSpec] = []
    seen: set[str] = set()
    combos = list(itertools.product(*[list(enumerate(v)) for _, v in spec.axes])) if spec.axes else [()]
    for scn_file in spec.scenarios:
        base_text = _scenario_text(scn_file, file)
        parse_scenario(base_text, file=str(scn_file), base_dir=scn_file.parent)  # the file itself is valid
        raw = _yaml_load(base_text, str(scn_file))
        for combo in combos:
            for k in range(spec.repeats):
                doc = copy.deepcopy(raw)
                where = {}
                values = []
                for (path, _), (j, value) in zip(spec.axes, combo):
                    _set(doc, path, _plain(value), file, f"axes.{path}[{j}]", scn_file)
                    where[path] = f"axes.{path}[{j}]"
                    values.append((path, value))
                draws = []
                for r in spec.random:
                    x = r.sample(spec.base_seed, k)
                    _set(doc, r.path, x, file, f"random.{r.path}", scn_file)
                    where[r.path] = f"random.{r.path} (repeat {k}: {x:.6g})"
                    draws.append((r.path, x))
                seed = spec.base_seed + k
                doc["seed"] = seed
                wind = doc.get("wind")
                if isinstance(wind, dict) and isinstance(wind.get("gusts"), dict):
                    wind["gusts"]["seed"] = seed
                if not spec.video:
                    render = doc.get("render")
                    doc["render"] = {**(render if isinstance(render, dict) else {}), "enabled": False}
                text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
                try:
                    scn = parse_scenario(text, file=str(scn_file), base_dir=scn_file.parent)
                except LongtakeError as e:
                    field = e.field or ""
                    axis = next((w for p, w in where.items() if field == p or field.startswith(p + ".")
                                 or field.startswith(p + "[")), None)
                    if axis is None and where:
                        axis = ", ".join(where.values())
                    raise SweepError(f"{scn_file}: {field + ': ' if field else ''}{e.message}", file=file,
                                     field=axis or "scenarios") from None
                rid = run_id(doc, spec.video)
                if rid in seen:
                    continue
                seen.add(rid)
                runs.append(RunSpec(run_id=rid, scenario_file=scn_file, scenario_name=scn.name,
                                    axis_values=tuple(values), repeat=k, random_values=tuple(draws),
                                    text=text, video=spec.video, plots=spec.plots))
    return runs


def _scenario_text(scn_file: Path, file: str) -> str:
    """The YAML text of a swept scenario file; a mission file (which ``check`` and ``run`` read
    directly) is refused: its fields are not the scenario's, so no axis could set them.

    Raises:
        SweepError: a mission file, or one that cannot be read; ScenarioError: not UTF-8.
    """
    from longtake.scenario.formats import decode_text, input_formats

    try:
        data = scn_file.read_bytes()
    except OSError as e:
        raise SweepError(f"cannot read {scn_file}: {e.strerror or e}", file=file, field="scenarios") from None
    fmt = next((f for f in input_formats() if f.detect(scn_file, data)), None)
    if fmt is not None:
        raise SweepError(f"{scn_file} is a {fmt.name} mission; a sweep sets the fields of scenario YAML files: write "
                         f"one with `longtake import {scn_file} --out FILE.yaml` and sweep that", file=file,
                         field="scenarios")
    return decode_text(data, str(scn_file))


def _set(doc: dict, path: str, value: Any, file: str, where: str, scn_file: Path) -> None:
    try:
        set_field(doc, path, value)
    except KeyError as e:
        raise SweepError(f"{scn_file}: {path}: cannot set it: {e.args[0]}", file=file, field=where) from None
