"""Writers for the files other programs read (DESIGN.md, "Outputs other programs read").

Every file is written to a temporary file in its destination folder and moved into place with
``os.replace`` once complete, so a reader never sees a half-written file and a failed run leaves
none behind.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from longtake.planning.polynomial import PiecewisePolynomial

__all__ = [
    "SAMPLES_HEADER",
    "FLIGHT_HEADER",
    "atomic_write_text",
    "atomic_path",
    "write_trajectory_json",
    "write_samples_csv",
    "write_metrics_json",
    "write_csv",
    "plan_samples",
]

SAMPLES_HEADER = (
    "t,x,y,z,vx,vy,vz,ax,ay,az,jx,jy,jz,heading_ref_deg,elevation_ref_deg,segment".split(",")
)
FLIGHT_HEADER = (
    "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,p,q,r,cam_heading_deg,cam_elevation_deg,heading_ref_deg,"
    "elevation_ref_deg,framing_error_deg".split(",")
)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ""):
    """Yield a temporary path beside ``path``; move it into place only if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or ".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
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


def write_csv(path, header: list[str], columns: list[np.ndarray], fmt: str = "%.6f") -> Path:
    """Write equal-length columns under ``header`` (integers written as integers)."""
    n = len(columns[0])
    if any(len(c) != n for c in columns):
        raise ValueError("all CSV columns must have the same length")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    cols = [np.asarray(c) for c in columns]
    is_int = [np.issubdtype(c.dtype, np.integer) for c in cols]
    for i in range(n):
        w.writerow([str(int(c[i])) if isint else (fmt % c[i]) for c, isint in zip(cols, is_int)])
    return atomic_write_text(path, buf.getvalue())


def plan_samples(trajectory: PiecewisePolynomial, camera, rate_hz: float = 50.0) -> dict[str, np.ndarray]:
    """Fixed-rate samples of the trajectory and camera references (columns of samples.csv)."""
    t = trajectory.sample(rate_hz)
    p, v, a, j = (trajectory.evaluate(t, k) for k in range(4))
    out = {"t": t}
    for name, arr in (("", p), ("v", v), ("a", a), ("j", j)):
        for i, ax in enumerate("xyz"):
            out[f"{name}{ax}"] = arr[:, i]
    out["heading_ref_deg"] = np.degrees(camera.heading(t))
    out["elevation_ref_deg"] = np.degrees(camera.elevation(t))
    out["segment"] = trajectory.segment_index(t).astype(int)
    return out


def write_samples_csv(path, samples: dict[str, np.ndarray]) -> Path:
    return write_csv(path, SAMPLES_HEADER, [samples[k] for k in SAMPLES_HEADER])
