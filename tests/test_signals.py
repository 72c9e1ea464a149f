"""Ctrl-C (SIGINT) and SIGTERM during a video run: exit 130 in one line, no traceback, and nothing
under a final name (no output folder, no onboard.mp4, no temporary left beside it).

Both runs are started together (one shared wait for planning and start-up) and each is signalled
once its video is being encoded (the hidden temporary mp4 exists inside the output set's
temporary folder), that is, in the middle of the flight.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _start(out: Path) -> subprocess.Popen:
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    return subprocess.Popen(
        [sys.executable, "-m", "longtake.cli", "run", str(ROOT / "scenarios" / "orbit_short.yaml"), "--out", str(out),
         "--width", "160", "--height", "96", "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT)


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


def test_sigint_and_sigterm_during_a_video_run_leave_nothing(tmp_path):
    runs = {signal.SIGINT: tmp_path / "int" / "orbit", signal.SIGTERM: tmp_path / "term" / "orbit"}
    procs = {sig: _start(out) for sig, out in runs.items()}
    sent, since = {}, {}
    try:
        deadline = time.monotonic() + 300
        while len(sent) < len(procs) and time.monotonic() < deadline:
            for sig, p in procs.items():
                if sig not in sent and _video_started(runs[sig], since):
                    p.send_signal(sig)
                    sent[sig] = time.monotonic()
                assert p.poll() is None or sig in sent, p.communicate()
            time.sleep(0.05)
        assert set(sent) == set(procs), "the video never started"
        results = {sig: p.communicate(timeout=120) + (p.returncode,) for sig, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
    for sig, (stdout, stderr, rc) in results.items():
        out = runs[sig]
        assert rc == 130, (sig, rc, stderr)
        assert "Traceback" not in stderr, stderr
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and "nothing was written under a final name" in lines[0], lines
        assert ("SIGTERM" in lines[0]) == (sig == signal.SIGTERM), lines
        assert not out.exists(), sorted(out.iterdir())
        assert sorted(p.name for p in out.parent.iterdir()) == [], sorted(out.parent.iterdir())
    assert len(results) == 2
