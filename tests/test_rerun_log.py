"""flight.rrd read back with Rerun's own reader (rerun.chunk.RrdReader): entities, counts, values."""
from __future__ import annotations

import json
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from longtake.reports.rerun import ENTITIES, RRD_NAME
from longtake.reports.run_page import read_csv_columns

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rrd_run(tmp_path_factory):
    """orbit_short flown 3 s with video at 160 x 90, 10 fps, through `longtake run --rerun`."""
    from longtake.run import RunOptions, run_scenario
    from longtake.scenario import load_scenario

    out = tmp_path_factory.mktemp("rrd") / "orbit"
    run_scenario(load_scenario(ROOT / "scenarios" / "orbit_short.yaml"), out,
                 RunOptions(video=True, width=160, height=90, fps=10, progress=False, plots=False,
                            max_duration_s=3.0, rerun=True))
    return out


def _read(path: Path) -> dict[str, dict[str, list]]:
    """Per entity (without the leading /), per component column: the values of every row."""
    out: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    for chunk in reader.stream():
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            col = batch.column(name)
            if pa.types.is_duration(col.type):  # the time index, in integer nanoseconds
                col = col.cast(pa.int64())
            out[chunk.entity_path.lstrip("/")][name].extend(col.to_pylist())
    return out


def test_rrd_entities_and_counts(rrd_run):
    """Every entity is there; the poses and frame references one per video frame; the framing
    error one per control step and equal to flight.csv's; the camera is a pinhole of the video's
    size; corridors, autonext spheres, waypoints and POIs as the scenario has them."""
    data = _read(rrd_run / RRD_NAME)
    metrics = json.loads((rrd_run / "metrics.json").read_text())
    flight = read_csv_columns(rrd_run / "flight.csv")
    frames = metrics["flight"]["compute"]["frames"]
    assert set(ENTITIES) <= set(data), sorted(set(ENTITIES) - set(data))

    assert frames == 31  # 3 s at 10 fps, frames at 0 .. 3 s
    assert len(data["world/drone"]["Transform3D:translation"]) == frames
    assert len(data["world/camera"]["Transform3D:mat3x3"]) == frames
    refs = [v for v in data["world/camera/image"]["VideoFrameReference:timestamp"] if v is not None]
    assert len(refs) == frames
    times = np.array(data["world/drone"]["time"], dtype=float) * 1e-9
    assert np.allclose(times, np.arange(frames) / 10.0, atol=0.003)  # on the frame clock (T_S = 5 ms)
    # the drone's pose at each frame time is the flight's row there
    k = np.clip(np.searchsorted(flight["t"], times - 1e-9), 0, flight["t"].size - 1)
    pos = np.array([v for v in data["world/drone"]["Transform3D:translation"]], dtype=float).reshape(-1, 3)
    assert np.allclose(pos, np.column_stack([flight["x"], flight["y"], flight["z"]])[k], atol=1e-5)

    fe = np.array([v[0] for v in data["metrics/framing_error_deg"]["Scalars:scalars"]])
    assert fe.size == flight["t"].size
    assert np.allclose(fe, flight["framing_error_deg"], atol=1e-5)
    jerk = np.array([v[0] for v in data["metrics/camera_jerk_deg_s3"]["Scalars:scalars"]])
    assert np.sqrt(np.mean(jerk ** 2)) == pytest.approx(metrics["flight"]["jolt_score"], rel=1e-9)
    assert len(data["metrics/speed_m_s"]["Scalars:scalars"]) == flight["t"].size

    res = data["world/camera"]["Pinhole:resolution"]
    assert [v for v in res if v is not None] == [[[160.0, 90.0]]]
    # image_from_camera: focal length from the vertical field of view, principal point at the centre
    K = np.array([v for v in data["world/camera"]["Pinhole:image_from_camera"] if v is not None]).reshape(3, 3).T
    f = 45.0 / np.tan(0.5 * np.radians(50.0))  # models/bebop2.xml: the onboard camera's fovy is 50 deg
    assert (K[0, 0], K[1, 1]) == pytest.approx((f, f), rel=1e-6)
    assert (K[0, 2], K[1, 2]) == pytest.approx((80.0, 45.0))
    radii = [v for v in data["world/plan/corridors"]["Cylinders3D:radii"] if v is not None]
    assert radii == [[4.0, 4.0]]  # both legs of orbit_short have a 4 m corridor
    half = [v for v in data["world/plan/autonext"]["Ellipsoids3D:half_sizes"] if v is not None]
    assert half == [[[2.5, 2.5, 2.5]]]
    labels = [v for v in data["world/plan/waypoints"]["Points3D:labels"] if v is not None]
    assert labels == [["W0", "W1", "W2"]]
    pois = [v for v in data["world/pois"]["Points3D:positions"] if v is not None]
    assert pois == [[[0.0, 0.0, 1.5]]]


def test_run_rerun_flag_headless(tmp_path):
    """`longtake run --rerun --no-video`: the recording holds everything but the frames."""
    out = tmp_path / "ex"
    r = subprocess.run([sys.executable, "-m", "longtake.commands.main", "run", str(ROOT / "scenarios" / "orbit_short.yaml"),
                        "--out", str(out), "--no-video", "--no-progress", "--rerun"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert f"wrote {out}/flight.rrd" in r.stdout
    data = _read(out / RRD_NAME)
    assert "world/camera/image" not in data
    assert set(ENTITIES) - {"world/camera/image"} <= set(data)
    metrics = json.loads((out / "metrics.json").read_text())
    n = len(data["world/drone"]["Transform3D:translation"])
    assert n == pytest.approx(metrics["flight"]["flown_s"] * 30 + 1, abs=1)  # the scenario's 30 fps
