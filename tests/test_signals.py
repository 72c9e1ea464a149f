"""Ctrl-C (SIGINT) and SIGTERM during a video run: exit 130 in one line, no traceback, and nothing
under a final name (no output folder, no onboard.mp4, no temporary left beside it).

Both runs are started together (one shared wait for planning and start-up) and each is signalled
once its video is being encoded (the hidden temporary mp4 has data, inside the output set's
temporary folder), that is, in the middle of the flight (``fuzz_scenarios.interrupt_video_runs``).
"""
from __future__ import annotations

from fuzz_scenarios import has_traceback, interrupt_video_runs


def test_sigint_and_sigterm_during_a_video_run_leave_nothing(tmp_path):
    results = interrupt_video_runs(tmp_path)
    assert [r.signal for r in results] == ["SIGINT", "SIGTERM"]
    for r in results:
        assert r.rc == 130, (r.signal, r.rc, r.stderr)
        assert not has_traceback(r.stderr), r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "nothing was written under a final name" in lines[0], lines
        assert ("SIGTERM" in lines[0]) == (r.signal == "SIGTERM"), lines
        assert r.leftovers == [], (r.signal, r.leftovers)
