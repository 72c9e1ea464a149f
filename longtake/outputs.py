"""Writers for the files other programs read (docs/design.md, "Outputs other programs read"), and the
output set they go into.

A command's outputs appear whole or not at all: :func:`output_set` gives the command a hidden
temporary folder beside its output folder, and only when the command's block finishes is that
folder swapped into place in one rename (the old set, if any, is removed after). On an error,
Ctrl-C or SIGTERM (which the command line turns into Ctrl-C) the temporary folder is removed and
the previous set, if any, is left as it was; after SIGKILL only the hidden temporary folder is
left, and the next :func:`output_set` in that folder removes it. Each file is moreover written
to a temporary name and moved into place with ``os.replace`` once complete.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import re
import secrets
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Iterator

import numpy as np

from longtake.errors import OutputError

if TYPE_CHECKING:  # the writers only call its methods: plan.png's worker imports this module, not the planner
    from longtake.planning.polynomial import PiecewisePolynomial

__all__ = [
    "output_set",
    "KNOWN_OUTPUTS",
    "MANIFEST",
    "remove_stale_temporaries",
    "SAMPLES_HEADER",
    "FLIGHT_HEADER",
    "atomic_write_text",
    "atomic_path",
    "check_writable",
    "write_trajectory_json",
    "write_samples_csv",
    "write_metrics_json",
    "write_csv",
    "write_csv_chunks",
    "plan_samples",
    "iter_plan_samples",
]

SAMPLES_HEADER = (
    "t,x,y,z,vx,vy,vz,ax,ay,az,jx,jy,jz,heading_ref_deg,elevation_ref_deg,segment".split(",")
)
FLIGHT_HEADER = (
    "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,p,q,r,cam_heading_deg,cam_elevation_deg,heading_ref_deg,"
    "elevation_ref_deg,framing_error_deg".split(",")
)


#: names a command of longtake writes into an output folder: a folder holding only these (or the
#: names its manifest lists) is longtake's, and ``output_set`` may replace it; anything else in
#: it is the user's, and ``output_set`` refuses to touch the folder
KNOWN_OUTPUTS = {
    "trajectory.json", "samples.csv", "metrics.json", "plan.png", "flight.csv", "flight.png",
    "onboard.mp4", "report.html", "scenario.yaml", "flight.rrd", "motion.csv",
}
#: written last into every committed output set: the files it holds
MANIFEST = ".longtake-set.json"
_TMP_TAG = ".longtake-tmp-"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _reason(e: OSError) -> str:
    """What an OSError says, in the user's words (the path it is about, when not the file itself)."""
    if isinstance(e, (FileExistsError, NotADirectoryError)) and e.filename:
        return f"{e.filename} is a file, not a folder"
    return f"{e.strerror or e}" + (f" ({e.filename})" if e.filename and e.strerror else "")


def check_writable(path: str | os.PathLike, *, folder: bool = False, option: str | None = None) -> Path:
    """Refuse, before any work, an output path that cannot be written: a file path that is a
    folder, a folder path that is a file, or one under a file or in a folder not writable.
    Nothing is created. ``option`` names the flag in the error (``--out``).

    Raises:
        OutputError: naming ``path`` and what was expected.
    """
    path = Path(path)
    if not str(path).strip():
        raise OutputError("expected a path, got an empty one", field=option)
    if path.exists() or path.is_symlink():
        if folder and not path.is_dir():
            raise OutputError("exists and is not a folder; expected a folder", file=str(path), field=option)
        if not folder and path.is_dir():
            raise OutputError("is a folder; expected the path of a file to write", file=str(path), field=option)
    parent = path.parent if not path.is_dir() else path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{parent} is a file, not a folder", file=str(path), field=option)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write in {parent}: permission denied", file=str(path), field=option)
    return path


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ""):
    """Yield a temporary path beside ``path``; move it into place only if the block succeeds.

    Raises:
        OutputError: ``path`` is a folder, or its folder cannot be made or written (the
            block's own errors pass unchanged).
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError("is a folder; expected the path of a file to write", file=str(path))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"cannot create its folder: {_reason(e)}", file=str(path)) from None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or ".tmp", dir=path.parent)
    except OSError as e:
        raise OutputError(f"cannot write in {path.parent}: {e.strerror or e}", file=str(path)) from None
    os.close(fd)
    try:
        yield Path(tmp)
        try:
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual mode
            os.replace(tmp, path)
        except OSError as e:
            raise OutputError(f"cannot write the file: {_reason(e)}", file=str(path)) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` whole or not at all (:func:`atomic_path`).

    Raises:
        OutputError: the file cannot be written (a folder there, a full disk).
    """
    with atomic_path(path) as tmp:
        try:
            tmp.write_text(text)
        except OSError as e:
            raise OutputError(f"cannot write the file: {_reason(e)}", file=str(path)) from None
    return Path(path)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def write_trajectory_json(path, trajectory: PiecewisePolynomial) -> Path:
    """``{"segments": [{"duration", "coefficients": [[x...], [y...], [z...]]}], "basis": ...}``."""
    return atomic_write_text(path, json.dumps(trajectory.to_json(), indent=1))


def write_metrics_json(path, metrics: dict) -> Path:
    """Nested metrics (``{"plan": {...}, "flight": {...}}``); non-finite numbers become null."""
    return atomic_write_text(path, json.dumps(_jsonable(metrics), indent=2, allow_nan=False))


#: rows formatted and written at a time by the CSV writers (bounds their memory)
CSV_CHUNK_ROWS = 20_000

_PAD = 0  # a byte no field holds: what the fixed-width layout of _fixed_point_rows leaves out


def _printf_rows(cols: list[np.ndarray], fmts: list[str]) -> str:
    table = np.column_stack([c.astype(np.int64) if f == "%d" else c.astype(float) for c, f in zip(cols, fmts)])
    # one %-formatting of the whole chunk: the text of np.savetxt (the same row format applied
    # to the same floats) in 0.7-0.8 of its time on samples.csv's 16 columns
    return ((",".join(fmts) + "\n") * table.shape[0]) % tuple(table.ravel().tolist())


def _scaled_integers(x: np.ndarray, decimals: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``(|n|, negative)`` with ``n`` the integer that ``"%.{decimals}f" % x`` writes without its
    point, for every value; None where a value is not finite or too large to hold exactly.

    ``x * 10**decimals`` rounded to the nearest integer is that integer unless the product lies
    within its own rounding error of a half (the decimal value of ``x`` may then round either
    way): those few values (one in two million at |x| = 1e3) are formatted by Python itself."""
    r = x * float(10 ** decimals)
    if not np.all(np.abs(r) < 2.0 ** 52):  # also false for nan and inf
        return None
    n = np.rint(r)
    near_half = np.abs(r - n) >= 0.5 - 2.0 * np.spacing(np.abs(r))
    a = np.abs(n).astype(np.int64)
    for i in np.flatnonzero(near_half):
        a[i] = int(("%.*f" % (decimals, x[i])).lstrip("-").replace(".", ""))
    return a, np.signbit(x)


def _field_bytes(a: np.ndarray, neg: np.ndarray, decimals: int, sep: int) -> np.ndarray:
    """(rows, width) bytes of the fields ``[-]digits[.decimals]`` then ``sep``, right-aligned in
    a width that holds the longest, padded with _PAD on the left."""
    q, f = np.divmod(a, 10 ** decimals) if decimals else (a, None)
    k = np.ones(a.shape, dtype=np.int64)  # digits before the point
    top = 10
    while np.any(q >= top):
        k += q >= top
        top *= 10
    kmax = int(k.max()) if k.size else 1
    frac = decimals + 1 if decimals else 0  # the point and the decimals
    width = 1 + kmax + frac + 1
    out = np.zeros((a.size, width), dtype=np.uint8)
    out[:, -1] = sep
    if decimals:
        out[:, width - 1 - frac] = ord(".")
        g = f
        for j in range(decimals):  # last decimal first
            g, digit = np.divmod(g, 10)
            out[:, width - 2 - j] = digit + 48
    g = q
    for i in range(kmax + 1):  # units first; one more place for a sign
        col = width - 2 - frac - i
        g, digit = np.divmod(g, 10)
        out[:, col] = np.where(i < k, digit + 48, np.where((i == k) & neg, ord("-"), _PAD))
    return out


def _fixed_point_rows(cols: list[np.ndarray], decimals: list[int], read_back: dict[int, list] | None = None
                      ) -> str | None:
    """The text of :func:`_printf_rows` for formats ``%.Nf`` and ``%d`` (``decimals``: N, 0 for
    ``%d``), built from integer digits in numpy: the same bytes as %-formatting, without a Python
    call per value (bench/results/ measures it on samples.csv). None where a value cannot go this
    way (not finite, too large): the caller %-formats it.

    read_back: {column index: list} to which each column is appended as a CSV reader parses the
    text back (the nearest doubles of the decimals written: ``n / 10**N`` divided exactly once,
    which IEEE division rounds as strtod does)."""
    fields, backs = [], {}
    for i, (c, d) in enumerate(zip(cols, decimals)):
        if d == 0:
            v = c.astype(np.int64)
            a, neg = np.abs(v), v < 0
        else:
            got = _scaled_integers(c.astype(float), d)
            if got is None:
                return None
            a, neg = got
        fields.append(_field_bytes(a, neg, d, ord("\n") if i == len(cols) - 1 else ord(",")))
        if read_back is not None and i in read_back:
            back = a / float(10 ** d) if d else a.astype(float)
            backs[i] = np.where(neg, -back, back)
    table = np.concatenate(fields, axis=1)
    for i, back in backs.items():
        read_back[i].append(back)
    return table[table != _PAD].tobytes().decode("ascii")


def _format_rows(cols: list[np.ndarray], fmt: str, read_back: dict[int, list] | None = None) -> str:
    """Rows of equal-length columns as CSV text (integer columns written as integers), the text
    of ``np.savetxt`` with these formats. ``read_back``: as :func:`_fixed_point_rows` (used only
    with a ``%.Nf`` ``fmt``)."""
    fmts = ["%d" if np.issubdtype(c.dtype, np.integer) else fmt for c in cols]
    if not cols:
        return ""
    m = re.fullmatch(r"%\.(\d)f", fmt)
    if m is not None:
        d = int(m.group(1))
        text = _fixed_point_rows(cols, [0 if f == "%d" else d for f in fmts], read_back)
        if text is not None:
            return text
    if read_back is not None:
        read_back[-1] = None  # not known without parsing the text: the reader reads the file
    return _printf_rows(cols, fmts)


def write_csv_chunks(path, header: list[str], chunks: Iterable[list[np.ndarray]], fmt: str = "%.6f", *,
                     read_back: dict[str, np.ndarray | None] | None = None) -> Path:
    """Write the CSV ``header`` then the rows of each chunk (a list of equal-length columns),
    streaming: only one chunk is held at a time. The file appears complete or not at all.

    read_back: a dict naming columns of ``header``; each is set to the column as a reader of the
    file parses it (``read_csv_columns`` of longtake.reports.run_page, to the bit), without reading it
    (for a page built from the file beside it); or to None where a value of the file is not
    finite or too large (the text formatted by Python alone, then: read the file)."""
    wanted = None if read_back is None else {header.index(name): [] for name in read_back}
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(",".join(header) + "\n")
        for cols in chunks:
            cols = [np.asarray(c) for c in cols]
            if len(cols) != len(header):
                raise ValueError(f"a CSV chunk has {len(cols)} columns for {len(header)} names")
            n = len(cols[0])
            if any(len(c) != n for c in cols):
                raise ValueError("all CSV columns must have the same length")
            if n:
                fh.write(_format_rows(cols, fmt, wanted))
    if wanted is not None:
        known = -1 not in wanted
        for i, parts in wanted.items():
            if i >= 0:
                read_back[header[i]] = (np.concatenate(parts) if parts else np.zeros(0)) if known else None
    return Path(path)


def write_csv(path, header: list[str], columns: list[np.ndarray], fmt: str = "%.6f") -> Path:
    """Write equal-length columns under ``header`` (integers written as integers)."""
    cols = [np.asarray(c) for c in columns]
    n = len(cols[0])
    if any(len(c) != n for c in cols):
        raise ValueError("all CSV columns must have the same length")
    step = CSV_CHUNK_ROWS
    return write_csv_chunks(path, header, ([c[i : i + step] for c in cols] for i in range(0, max(n, 1), step)), fmt)


def _samples_at(trajectory: PiecewisePolynomial, camera, t: np.ndarray) -> dict[str, np.ndarray]:
    p, v, a, j = (trajectory.evaluate(t, k) for k in range(4))
    out = {"t": t}
    for name, arr in (("", p), ("v", v), ("a", a), ("j", j)):
        for i, ax in enumerate("xyz"):
            out[f"{name}{ax}"] = arr[:, i]
    out["heading_ref_deg"] = np.degrees(camera.heading(t))
    out["elevation_ref_deg"] = np.degrees(camera.elevation(t))
    out["segment"] = trajectory.segment_index(t).astype(int)
    return out


def iter_plan_samples(trajectory: PiecewisePolynomial, camera, rate_hz: float = 50.0,
                      chunk_rows: int = CSV_CHUNK_ROWS) -> Iterator[dict[str, np.ndarray]]:
    """The columns of samples.csv, ``chunk_rows`` rows at a time (the times of ``trajectory.sample``)."""
    if not rate_hz > 0:
        raise ValueError(f"rate must be > 0 Hz, got {rate_hz}")
    T = trajectory.duration
    n = int(math.floor(T * rate_hz + 1e-9))
    for i0 in range(0, n + 1, chunk_rows):
        t = np.arange(i0, min(i0 + chunk_rows, n + 1)) / rate_hz
        if i0 + chunk_rows > n and t[-1] < T - 1e-12:
            t = np.append(t, T)
        yield _samples_at(trajectory, camera, t)


def plan_samples(trajectory: PiecewisePolynomial, camera, rate_hz: float = 50.0) -> dict[str, np.ndarray]:
    """Fixed-rate samples of the trajectory and camera references (columns of samples.csv)."""
    return _samples_at(trajectory, camera, trajectory.sample(rate_hz))


def write_samples_csv(path, samples, *, read_back: dict[str, np.ndarray | None] | None = None) -> Path:
    """samples.csv from a dict of columns (``plan_samples``) or an iterable of such dicts
    (``iter_plan_samples``, streamed); ``read_back``: as :func:`write_csv_chunks`."""
    chunks = [samples] if isinstance(samples, dict) else samples
    return write_csv_chunks(path, SAMPLES_HEADER, ([c[k] for k in SAMPLES_HEADER] for c in chunks),
                            read_back=read_back)


# --------------------------------------------------------------------------- output sets
def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Remove the hidden temporary folders of output sets in ``folder`` whose process is gone
    (a run killed by SIGKILL or a power cut); returns what was removed."""
    folder = Path(folder)
    removed = []
    try:
        entries = list(folder.iterdir())
    except OSError:
        return removed
    for p in entries:
        name = p.name
        if not (name.startswith(".") and _TMP_TAG in name):
            continue
        try:
            pid = int(name.rsplit(_TMP_TAG, 1)[1].split("-", 1)[0])
        except ValueError:
            continue
        if pid != os.getpid() and _pid_alive(pid):
            continue  # another run in progress
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                p.unlink()
        removed.append(p)
    return removed


def _set_names(target: Path) -> set[str]:
    """The names the output set in ``target`` owns: its manifest's, else the known outputs."""
    names = set(KNOWN_OUTPUTS) | {MANIFEST}
    try:
        doc = json.loads((target / MANIFEST).read_text())
        names |= {str(n).split("/", 1)[0] for n in doc.get("files", [])}
    except (OSError, ValueError, AttributeError, TypeError):
        pass
    return names


def _check_target(target: Path) -> None:
    if target.is_symlink() or (target.exists() and not target.is_dir()):
        raise OutputError("exists and is not a folder; give --out a new folder or one longtake wrote",
                          file=str(target))
    if not target.exists():
        return
    owned = _set_names(target)
    foreign = sorted(p.name for p in target.iterdir()
                     if p.name not in owned
                     and not (p.name.startswith(".") and (p.name.endswith(".tmp") or ".partial." in p.name
                                                          or _TMP_TAG in p.name)))
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise OutputError(f"the folder holds files longtake did not write ({shown}); its outputs replace the "
                          f"whole folder, so give --out a new folder or one longtake wrote", file=str(target))


_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one atomic step (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_fdcwd = -100
    rc = fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    return rc == 0


def _files_of(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and p.name != MANIFEST)


def _commit(tmp: Path, target: Path) -> None:
    mode = 0o777 & ~_umask()
    atomic_write_text(tmp / MANIFEST, json.dumps({"files": _files_of(tmp)}, indent=1))
    os.chmod(tmp, mode)  # mkdtemp makes 0700; give the folder the usual mode
    try:
        os.rename(tmp, target)  # no set there yet (or an empty folder): one rename
        return
    except OSError:
        if not target.is_dir():
            raise
    if _exchange(tmp, target):  # tmp now holds the old set
        shutil.rmtree(tmp, ignore_errors=True)
        return
    old = target.parent / f".{target.name}{_TMP_TAG}{os.getpid()}-old-{secrets.token_hex(4)}"
    os.rename(target, old)  # between these two renames the set is absent, never mixed
    os.rename(tmp, target)
    shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def output_set(target: str | os.PathLike) -> Iterator[Path]:
    """Write a command's outputs into a hidden temporary folder; put it in place as a whole.

    Use::

        with output_set("renders/outdoor_flight") as tmp:
            write_metrics_json(tmp / "metrics.json", ...)   # every output under tmp
        # here renders/outdoor_flight holds the complete new set, and nothing else

    If the block raises (an error, Ctrl-C, or SIGTERM turned into Ctrl-C by the command line),
    the temporary folder is removed and ``target`` is left as it was. Before the block runs,
    hidden temporaries left in the parent folder by killed runs are removed, and a ``target``
    holding files longtake did not write is refused (the whole folder is replaced).

    Args:
        target: the output folder; created with its parents if missing.

    Yields:
        The temporary folder (beside ``target``, hidden) to write the outputs into.

    Raises:
        OutputError: ``target`` is a file, or holds files of the user's.
    """
    target = Path(target)
    _check_target(target)
    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"cannot create the output folder: {_reason(e)}", file=str(target)) from None
    remove_stale_temporaries(parent)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}{_TMP_TAG}{os.getpid()}-", dir=parent))
    except OSError as e:
        raise OutputError(f"cannot write in the output folder: {e.strerror or e}", file=str(parent)) from None
    try:
        try:
            yield tmp
            _commit(tmp, target)
        except OSError as e:  # a full disk, a folder that vanished: the user's to fix
            raise OutputError(f"cannot write the outputs: {e.strerror or e}", file=str(target)) from e
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
