"""Ctrl-C (SIGINT) and SIGTERM during a video run: exit 130 in one line, no traceback, and nothing
under a final name (no output folder, no onboard.mp4, no temporary left beside it).

Both runs are started together (one shared wait for planning and start-up) and each is signalled
once its video is being encoded (the hidden temporary mp4 has data, inside the output set's
temporary folder), that is, in the middle of the flight (``fuzz_scenarios.interrupt_video_runs``).
"""
from __future__ import annotations

import pytest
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


def test_sigint_and_sigterm_while_plan_draws_in_its_worker_leave_nothing(tmp_path):
    # `longtake plan` draws plan.png in a spawned process (longtake.reports.plot_worker): a signal to the
    # command's process group during planning still ends it in one line, exit 130, no output
    # set, and no process of the command left behind (the worker ignores Ctrl-C: no traceback)
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    scn = Path(__file__).resolve().parents[1] / "scenarios" / "long_plan.yaml"
    for sig in (signal.SIGINT, signal.SIGTERM):
        out = tmp_path / sig.name
        p = subprocess.Popen([sys.executable, "-m", "longtake.commands.main", "plan", str(scn), "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        time.sleep(2.0)  # started, its worker spawned, the plan under way
        assert p.poll() is None
        os.killpg(p.pid, sig)
        _, err = p.communicate(timeout=60)
        assert p.returncode == 130, (sig.name, p.returncode, err)
        assert not has_traceback(err), err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "nothing was written under a final name" in lines[0], lines
        assert not out.exists() and not any(tmp_path.glob(f".{sig.name}*"))
        # nothing of the group runs on (the spawn context's resource tracker may linger a moment
        # as a zombie, dead, until it is reaped)
        deadline, running = time.monotonic() + 5.0, ["?"]
        while running and time.monotonic() < deadline:
            ps = subprocess.run(["ps", "-o", "stat=", "-g", str(p.pid)], capture_output=True, text=True).stdout
            running = [st for st in ps.split() if not st.startswith("Z")]
            time.sleep(0.1)
        assert not running, f"a process of the command's group outlived it after {sig.name}: {running}"


def test_ctrl_c_while_the_command_imports_is_one_line(monkeypatch, capsys):
    """The ``longtake`` command (``longtake.entry``) imports the CLI, whose numpy, scipy and
    planner imports take about 0.6 s, under the same rule as a running command: a Ctrl-C there
    is one line and exit 130, not the import machinery's traceback."""
    import importlib.abc
    import sys

    from longtake import entry

    class Interrupted(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "longtake.commands.main":
                raise KeyboardInterrupt
            return None

    exits = []
    monkeypatch.setattr(entry, "_exit", exits.append)
    monkeypatch.delitem(sys.modules, "longtake.commands.main", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Interrupted()] + sys.meta_path)
    assert entry.main(["check", "x.yaml"]) == 130
    assert exits == [130]
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["interrupted while starting; nothing was written"]


def _importing_numpy(pid: int, timeout_s: float = 60.0) -> bool:
    """Wait until process ``pid`` has mapped numpy's extension (it is inside the CLI's import,
    past the interpreter's start and ``longtake.entry``'s guard); False if it never does."""
    import time

    t0 = time.perf_counter()
    while time.perf_counter() - t0 < timeout_s:
        try:
            with open(f"/proc/{pid}/maps") as f:
                if "/numpy/" in f.read():
                    return True
        except OSError:
            return False
        time.sleep(0.005)
    return False


def test_sigint_a_quarter_second_after_start_is_one_line(tmp_path):
    # the same through a real process: SIGINT while `python -m longtake` is still importing the
    # CLI (0, 0.01, 0.15, 0.3 s after numpy's extension is mapped; later the CLI's own handler
    # answers, with its own single line, and since the commands import lazily the whole example1
    # plan may be over by 0.3 s: such a run must have succeeded, and is not counted). Timed
    # from numpy's import, not from the start: on this shared machine the interpreter's own
    # start took over 0.1 s under load, where no Python code of longtake's can catch a Ctrl-C
    import shutil
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    if not Path("/proc/self/maps").exists():
        pytest.skip("needs /proc to see the command's imports")
    scn = Path(__file__).resolve().parents[1] / "scenarios" / "example1.yaml"
    interrupted = 0
    for delay in (0.0, 0.01, 0.15, 0.3):
        p = subprocess.Popen([sys.executable, "-m", "longtake", "plan", str(scn), "--out", str(tmp_path / "o")],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert _importing_numpy(p.pid), p.communicate(timeout=60)
        time.sleep(delay)
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        if delay > 0.1 and p.returncode == 0:  # the whole command was quicker than the delay
            shutil.rmtree(tmp_path / "o")
            continue
        interrupted += 1
        assert p.returncode == 130, (delay, err)
        assert not has_traceback(err), err
        assert len(err.strip().splitlines()) == 1 and "nothing was written" in err, err
        assert not (tmp_path / "o").exists()
    assert interrupted >= 2  # the first two delays always land in the imports


def test_an_error_a_ctrl_c_caused_inside_a_command_is_the_interrupt(monkeypatch, capsys):
    """The commands import numpy and the planner lazily, inside ``cli.main``: a Ctrl-C landing in
    an extension's initialisation comes out as that import's ImportError (numpy's "PyCapsule_Import
    could not import module 'datetime'"), which was reported as an internal error, exit 70. A
    SIGINT received during the command makes any error it raises the interrupt (one line, 130);
    the same error without a SIGINT is still the internal error it is."""
    import signal

    from longtake.commands import check
    from longtake.commands import main as cli

    def interrupted_import(args):
        try:
            signal.raise_signal(signal.SIGINT)  # the handler main installed raises KeyboardInterrupt here
        except KeyboardInterrupt:
            raise ImportError("PyCapsule_Import could not import module 'datetime'") from None
        return 0

    def broken_import(args):
        raise ImportError("a real import error")

    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    for func, rc, words in ((interrupted_import, 130, "interrupted; nothing was written"),
                            (broken_import, 70, "internal error: ImportError: a real import error")):
        monkeypatch.setattr(check, "run", func)  # the parser main builds takes it
        assert cli.main(["check", "x.yaml"]) == rc
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back
