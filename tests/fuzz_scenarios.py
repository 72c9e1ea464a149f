"""A seeded mutator of the shipped scenarios, and the runner that feeds them to the command line.

Used by ``tests/test_fuzz.py`` (a few hundred files in the default run, thousands under the slow
marker) and by ``bench/bench_fuzz.py`` (1,000 fresh mutations, the figures of bench/results/fuzz_online.md).
Each mutation is what a hostile or careless user writes: wrong types, typos, missing keys, huge,
tiny, NaN and inf numbers, huge integers, truncated files, bad encodings, deep nesting, alias
bombs, several documents, and extreme but valid values.

The runner calls ``longtake check -q`` on many files per process (one line per bad file on
stderr, each starting with the file's path, so every result is attributable), and ``longtake
plan`` one file per process under a CPU-time and address-space limit (``resource.setrlimit``
in the child).
"""
from __future__ import annotations

import codecs
import copy
import dataclasses
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))

# --------------------------------------------------------------------------- the mutator
_NUMBERS = [
    0, -0.0, 1e-300, 5e-324, -1e-9, 1e-6, 1e6, 1e19, -1e19, 1e300, -1.0e308, 1.7e308,
    float("nan"), float("inf"), float("-inf"), 2**63, 2**64 + 1, 2**1024, -(2**1024) - 7, 10**400, 10**5000,
    -1, 3, 0.5, 359.9, 720, 1e-3, 7681, 241,
]
_WRONG = ["x", "", "tangent", [1, 2], [1, 2, 3, 4], [], {}, {"mode": "poi"}, True, None, "1e-3", [[1, 2, 3]]]


def _paths(node: Any, path: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys / indices) to a node of the document, the root excluded."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append(path + (k,))
            out.extend(_paths(v, path + (k,)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append(path + (i,))
            out.extend(_paths(v, path + (i,)))
    return out


def _parent(doc: Any, path: tuple):
    node = doc
    for k in path[:-1]:
        node = node[k]
    return node


def _leaf_paths(doc, pred: Callable[[Any], bool]) -> list[tuple]:
    return [p for p in _paths(doc) if pred(_parent(doc, p)[p[-1]])]


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _scaled(x, f: float):
    """``x * f`` for a number that fits a float, else ``x`` unchanged."""
    if not _is_number(x):
        return x
    try:
        return float(x) * f
    except OverflowError:
        return x


def _typo(key: str, rng: np.random.Generator) -> str:
    if not key:
        return "x"
    i = int(rng.integers(len(key)))
    op = int(rng.integers(4))
    letters = "abcdefghijklmnopqrstuvwxyz_"
    if op == 0:
        return key[:i] + key[i + 1:] or "y"
    if op == 1:
        return key[:i] + letters[int(rng.integers(len(letters)))] + key[i:]
    if op == 2 and len(key) > 1:
        j = min(i + 1, len(key) - 1)
        lst = list(key)
        lst[i], lst[j] = lst[j], lst[i]
        return "".join(lst) if "".join(lst) != key else key + "s"
    return key.upper() if key.upper() != key else key + "_"


def _dump(doc) -> bytes:
    return yaml.safe_dump(doc, sort_keys=False, width=4096).encode()


def _doc_mutation(doc, rng: np.random.Generator) -> tuple[Any, str]:
    """One structural change of a parsed scenario; returns the new document and what was done."""
    doc = copy.deepcopy(doc)
    kind = str(rng.choice(["wrong_type", "typo", "missing", "number", "huge_int", "extreme_valid",
                           "drop_waypoints", "swap_waypoints", "scale_plan"]))
    paths = _paths(doc)
    if kind == "wrong_type" and paths:
        p = paths[int(rng.integers(len(paths)))]
        val = copy.deepcopy(_WRONG[int(rng.integers(len(_WRONG)))])
        _parent(doc, p)[p[-1]] = val
        return doc, f"{kind} {p} = {val!r}"
    if kind == "typo":
        keys = [p for p in paths if isinstance(p[-1], str)]
        if keys:
            p = keys[int(rng.integers(len(keys)))]
            parent = _parent(doc, p)
            new = _typo(p[-1], rng)
            items = [(new if k == p[-1] else k, v) for k, v in parent.items()]
            parent.clear()
            parent.update(items)
            return doc, f"{kind} {p} -> {new!r}"
    if kind == "missing" and paths:
        p = paths[int(rng.integers(len(paths)))]
        parent = _parent(doc, p)
        del parent[p[-1]]
        return doc, f"{kind} {p}"
    nums = _leaf_paths(doc, _is_number)
    if kind in ("number", "huge_int", "extreme_valid") and nums:
        p = nums[int(rng.integers(len(nums)))]
        parent = _parent(doc, p)
        old = parent[p[-1]]
        if kind == "number":
            val = _NUMBERS[int(rng.integers(len(_NUMBERS)))]
        elif kind == "huge_int":
            val = int(rng.choice([1, -1])) * 2 ** int(rng.choice([53, 63, 64, 100, 1023, 1024, 1030, 4000]))
        else:
            val = _scaled(old, float(rng.choice([1e-3, 1e-2, 0.1, 10.0, 100.0, 1e3]))) if old else 1e-3
        parent[p[-1]] = val
        return doc, f"{kind} {p}: {old!r} -> {val if not isinstance(val, int) or abs(val) < 1e20 else 'int'}"
    wps = doc.get("waypoints") if isinstance(doc, dict) else None
    if kind == "drop_waypoints" and isinstance(wps, list) and wps:
        k = int(rng.integers(len(wps)))
        del wps[k]
        return doc, f"{kind} waypoints[{k}]"
    if kind == "swap_waypoints" and isinstance(wps, list) and len(wps) > 1:
        i, j = (int(x) for x in rng.choice(len(wps), 2, replace=False))
        wps[i], wps[j] = wps[j], wps[i]
        return doc, f"{kind} {i} <-> {j}"
    if kind == "scale_plan" and isinstance(wps, list):
        f = float(rng.choice([1e-4, 1e-2, 10.0, 100.0, 1e3, 1e4]))
        for w in wps:
            if isinstance(w, dict) and isinstance(w.get("position"), list):
                w["position"] = [_scaled(x, f) for x in w["position"]]
        return doc, f"{kind} positions x {f:g}"
    # nothing applicable: a wrong type at the top
    doc["waypoints" if isinstance(doc, dict) else 0] = "none"
    return doc, "wrong_type waypoints"


def _raw_mutation(text: str, rng: np.random.Generator) -> tuple[bytes, str]:
    """One change of the file's bytes."""
    data = text.encode()
    kind = str(rng.choice(["truncate", "bad_bytes", "latin1", "utf16", "bom", "deep_nesting",
                           "alias_bomb", "multi_doc", "char_noise", "empty", "tabs"]))
    if kind == "truncate":
        k = int(rng.integers(0, max(1, len(data))))
        return data[:k], f"{kind} at byte {k}"
    if kind == "bad_bytes":
        k = int(rng.integers(0, max(1, len(data))))
        junk = bytes(int(b) for b in rng.integers(0x80, 0x100, int(rng.integers(1, 4))))
        return data[:k] + junk + data[k:], f"{kind} at byte {k}"
    if kind == "latin1":
        return text.replace("name:", "name: café ñ").encode("latin-1", "replace"), kind
    if kind == "utf16":
        return text.encode("utf-16"), kind
    if kind == "bom":
        return codecs.BOM_UTF8 + data, kind
    if kind == "deep_nesting":
        n = int(rng.choice([70, 500, 5000, 100_000]))
        key = str(rng.choice(["wind", "name", "pois", "horizon"]))
        return data + f"\n{key}: {'[' * n}1{']' * n}\n".encode(), f"{kind} {n}"
    if kind == "alias_bomb":
        lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x", "x"]']
        for i in range(1, 10):
            lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
        return ("\n".join(lines) + "\nname: *a9\n").encode() + data, kind
    if kind == "multi_doc":
        return data + b"\n---\n" + data, kind
    if kind == "char_noise":
        chars = list(text)
        for _ in range(int(rng.integers(1, 6))):
            if not chars:
                break
            i = int(rng.integers(len(chars)))
            op = int(rng.integers(3))
            if op == 0:
                del chars[i]
            elif op == 1:
                chars.insert(i, str(rng.choice(list(":-[]{}&*!|>'\"#%@`, \n\t0123456789.e"))))
            else:
                chars[i] = str(rng.choice(list("xyz:[]{} \n-")))
        return "".join(chars).encode(), kind
    if kind == "empty":
        return str(rng.choice(["", "\n", "# nothing\n", "~\n", "[]\n", "42\n", "'text'\n"])).encode(), kind
    return text.replace("  ", "\t", 3).encode(), kind


@dataclasses.dataclass(frozen=True)
class Mutation:
    name: str          # file name (m00001.yaml)
    data: bytes
    source: str        # the shipped scenario it came from
    what: str          # what was changed


def mutations(n: int, seed: int) -> list[Mutation]:
    """``n`` seeded mutations of the shipped scenarios (1 to 3 changes each)."""
    rng = np.random.default_rng(seed)
    texts = {p.name: p.read_text() for p in SCENARIOS}
    docs = {k: yaml.safe_load(v) for k, v in texts.items()}
    names = sorted(texts)
    out = []
    for i in range(n):
        src = names[int(rng.integers(len(names)))]
        doc = docs[src]
        what = []
        if rng.random() < 0.3:
            data, w = _raw_mutation(texts[src], rng)
            what.append(w)
        else:
            for _ in range(int(rng.integers(1, 4))):
                doc, w = _doc_mutation(doc, rng)
                what.append(w)
            try:
                data = _dump(doc)
            except (yaml.YAMLError, ValueError):  # a value safe_dump cannot write
                data = texts[src].encode()
                what.append("unchanged")
        out.append(Mutation(f"m{i:05d}.yaml", data, src, "; ".join(what)))
    return out


# --------------------------------------------------------------------------- the runner
def longtake_cmd() -> list[str]:
    return [sys.executable, "-m", "longtake.commands.main"]


def _env() -> dict:
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    env["OPENBLAS_NUM_THREADS"] = env["OMP_NUM_THREADS"] = "1"
    env["PYTHONWARNINGS"] = "default"
    return env


@dataclasses.dataclass
class CheckResult:
    file: str
    lines: list[str]              # its lines on stderr
    accepted: bool


@dataclasses.dataclass
class BatchOutcome:
    rc: int
    stderr: str
    results: list[CheckResult]
    stray: list[str]              # stderr lines that name no file of the batch
    wall_s: float


def check_batch(paths: list[Path], timeout_s: float = 600.0) -> BatchOutcome:
    """``longtake check -q`` on ``paths`` in one process; each stderr line attributed to its file."""
    t0 = time.perf_counter()
    p = subprocess.run(longtake_cmd() + ["check", "-q", *map(str, paths)], capture_output=True, text=True,
                       errors="replace", timeout=timeout_s, env=_env(), cwd=ROOT)
    wall = time.perf_counter() - t0
    by_file: dict[str, list[str]] = {str(f): [] for f in paths}
    stray = []
    for line in p.stderr.splitlines():
        owner = None
        for f in by_file:
            if line.startswith(f + ": "):
                owner = f
                break
        (by_file[owner] if owner else stray).append(line)
    results = [CheckResult(f, lines, not lines) for f, lines in by_file.items()]
    return BatchOutcome(p.returncode, p.stderr, results, stray, wall)


def line_names_a_locus(line: str, file: str) -> bool:
    """``file: locus: message``, the locus a field path, ``line N``, a budget key or a leg."""
    rest = line[len(file) + 2:]
    locus, sep, message = rest.partition(": ")
    if not sep or not message.strip() or locus.startswith("internal error"):
        return False
    return bool(re.match(r"^(line \d+|leg \d+.*|--budget|\(top level\)|[A-Za-z_][\w-]*(\[\d+\])?([.\[].*)?)$", locus))


def _limits(cpu_s: int, mem_bytes: int):
    def apply():
        import resource

        resource.setrlimit(resource.RLIMIT_CPU, (cpu_s, cpu_s + 5))
        resource.setrlimit(resource.RLIMIT_AS, (mem_bytes, mem_bytes))
    return apply


@dataclasses.dataclass
class PlanOutcome:
    file: str
    rc: int
    stderr: str
    wall_s: float
    timed_out: bool
    out_state: str       # "complete", "absent" or "half-written: ..."


def plan_one(path: Path, out_dir: Path, *, cpu_s: int = 60, mem_bytes: int = 4 * 1024**3,
             wall_s: float = 120.0) -> PlanOutcome:
    """``longtake plan --no-plot`` on one file, limited to ``cpu_s`` of CPU and ``mem_bytes`` of
    address space; reports whether its output folder is complete, absent or half-written."""
    t0 = time.perf_counter()
    timed_out = False
    try:
        p = subprocess.run(longtake_cmd() + ["plan", str(path), "--no-plot", "--out", str(out_dir)],
                           capture_output=True, text=True, errors="replace", timeout=wall_s, env=_env(), cwd=ROOT,
                           preexec_fn=_limits(cpu_s, mem_bytes))
        rc, err = p.returncode, p.stderr
    except subprocess.TimeoutExpired as e:
        rc, err, timed_out = -9, (e.stderr or b"").decode(errors="replace") if isinstance(e.stderr, bytes) else (e.stderr or ""), True
    wall = time.perf_counter() - t0
    if rc in (-signal_number("SIGXCPU"), -9, 137, 152):
        timed_out = True
    return PlanOutcome(str(path), rc, err, wall, timed_out, output_state(out_dir, rc == 0))


def signal_number(name: str) -> int:
    import signal

    return int(getattr(signal, name))


PLAN_FILES = ("trajectory.json", "samples.csv", "metrics.json", ".longtake-set.json")


def output_state(out_dir: Path, expect_complete: bool, files=PLAN_FILES) -> str:
    """"complete" (every file of the set), "absent" (no folder, no hidden temporary beside it),
    or "half-written: ..." (anything else)."""
    hidden = [p.name for p in out_dir.parent.glob(f".{out_dir.name}*")] if out_dir.parent.exists() else []
    if not out_dir.exists():
        return "absent" if not hidden else f"half-written: temporaries left {hidden}"
    have = sorted(p.name for p in out_dir.iterdir())
    missing = [f for f in files if f not in have]
    if missing or hidden:
        return f"half-written: has {have}, missing {missing}, temporaries {hidden}"
    return "complete" if expect_complete else f"half-written: a complete set after a failure {have}"


def has_traceback(text: str) -> bool:
    return "Traceback (most recent call last)" in text


# --------------------------------------------------------------------------- interrupting a run
@dataclasses.dataclass
class InterruptOutcome:
    signal: str
    rc: int
    stderr: str
    leftovers: list[str]      # what is in the output folder's parent afterwards (should be nothing)
    signalled_after_s: float  # from the start of the process


def _video_started(out: Path, since: dict) -> bool:
    """The temporary mp4 exists and has data (or has existed for 3 s: x264 buffers frames)."""
    tmp = list(out.parent.glob(f".{out.name}.*/.onboard.*"))
    if not tmp:
        return False
    since.setdefault(out, time.monotonic())
    try:
        size = tmp[0].stat().st_size
    except FileNotFoundError:
        return False
    return size > 0 or time.monotonic() - since[out] > 3.0


def _default_sigint() -> None:
    """In the child: SIGINT back to its default. A shell starts background jobs (``make test &``)
    with SIGINT ignored, the children inherit that, and Python then leaves it ignored: the run
    would not see the Ctrl-C this test sends, whatever longtake does with it."""
    import signal as _signal

    _signal.signal(_signal.SIGINT, _signal.SIG_DFL)


def interrupt_video_runs(folder: Path, signals=("SIGINT", "SIGTERM"), scenario: str = "orbit_short.yaml",
                         timeout_s: float = 300.0) -> list[InterruptOutcome]:
    """Start ``longtake run`` (with a small video) once per signal, all together; send each its
    signal once its video is being encoded (mid-flight); return what each left behind."""
    import signal as _signal

    runs = {name: folder / name.lower() / "out" for name in signals}
    t0 = time.monotonic()
    procs = {name: subprocess.Popen(longtake_cmd() + ["run", str(ROOT / "scenarios" / scenario), "--out", str(out),
                                                      "--width", "160", "--height", "96", "--no-progress"],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(), cwd=ROOT,
                                    preexec_fn=_default_sigint)
             for name, out in runs.items()}
    sent, since = {}, {}
    try:
        deadline = time.monotonic() + timeout_s
        while len(sent) < len(procs) and time.monotonic() < deadline:
            for name, p in procs.items():
                if name in sent:
                    continue
                if p.poll() is not None:
                    raise AssertionError(f"the run ended before its video started: {p.communicate()}")
                if _video_started(runs[name], since):
                    p.send_signal(getattr(_signal, name))
                    sent[name] = time.monotonic() - t0
            time.sleep(0.05)
        if len(sent) < len(procs):
            raise AssertionError("the video never started")
        out = []
        for name, p in procs.items():
            _, err = p.communicate(timeout=120)
            parent = runs[name].parent
            out.append(InterruptOutcome(name, p.returncode, err, sorted(x.name for x in parent.iterdir()), sent[name]))
        return out
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
