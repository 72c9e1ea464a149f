"""longtake.entry's Ctrl-C guard around the CLI's imports: a SIGINT it records ends the start in
one line (exit 130) even where the import's error was swallowed on the way (an optional import's
``except ImportError`` around an extension interrupted in its initialisation), and a process
started with SIGINT ignored (``nohup``, a shell's background job) keeps ignoring it there, as it
does once the command runs (``cli._signals_as_interrupt`` replaces only Python's own handler)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

EXAMPLE1 = Path(__file__).resolve().parents[1] / "scenarios" / "example1.yaml"


def test_a_ctrl_c_whose_error_an_import_swallowed_still_ends_the_start(monkeypatch, capsys):
    from longtake import entry
    from longtake.commands import main as cli

    def preload_swallowing(argv=None):  # the interrupt's ImportError caught by an optional import
        try:
            os.kill(os.getpid(), signal.SIGINT)
        except KeyboardInterrupt:
            pass

    ran, exits = [], []
    monkeypatch.setattr(cli, "preload", preload_swallowing)
    monkeypatch.setattr(cli, "main", lambda argv=None: ran.append(argv) or 0)
    monkeypatch.setattr(entry, "_exit", exits.append)
    assert entry.main(["check", str(EXAMPLE1)]) == 130
    assert ran == [] and exits == [130]
    assert capsys.readouterr().err.strip().splitlines() == ["interrupted while starting; nothing was written"]


def test_a_process_started_with_sigint_ignored_is_not_interrupted_while_it_starts():
    # the SIGINT arrives during the guarded imports (sent by the stand-in preload itself): ignored
    # by the process, the command runs to its end
    code = ("import os, signal, sys\n"
            "from longtake import entry\n"
            "from longtake.commands import main as cli\n"
            "real = cli.preload\n"
            "def preload(argv=None):\n"
            "    os.kill(os.getpid(), signal.SIGINT)\n"
            "    real(argv)\n"
            "cli.preload = preload\n"
            "sys.exit(entry.main(sys.argv[1:]))\n")
    r = subprocess.run([sys.executable, "-c", code, "check", str(EXAMPLE1)], capture_output=True, text=True,
                       timeout=120, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"{EXAMPLE1}: ok") and r.stderr == ""
