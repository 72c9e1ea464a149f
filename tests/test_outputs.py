"""Output sets (longtake.outputs.output_set): a command's outputs appear whole or not at all; an
error or an interrupt leaves the previous set as it was; SIGKILL leaves only a hidden temporary,
which the next set in that folder removes; a folder of the user's is never replaced."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from longtake.errors import OutputError
from longtake.outputs import MANIFEST, output_set, remove_stale_temporaries, write_csv, write_csv_chunks


def _listing(folder):
    return sorted(p.name for p in folder.iterdir())


def test_set_appears_whole_with_its_manifest(tmp_path):
    target = tmp_path / "renders" / "x"
    with output_set(target) as tmp:
        assert tmp.parent == target.parent and tmp.name.startswith(".x.")
        (tmp / "a.json").write_text("{}")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "b.csv").write_text("t\n")
        assert not target.exists()  # nothing under the final name until the block ends
    assert _listing(target) == sorted([MANIFEST, "a.json", "sub"])
    assert json.loads((target / MANIFEST).read_text())["files"] == ["a.json", "sub/b.csv"]
    assert _listing(target.parent) == ["x"]  # no temporary left beside it


def test_new_set_replaces_the_old_one_entirely(tmp_path):
    target = tmp_path / "x"
    with output_set(target) as tmp:
        (tmp / "onboard.mp4").write_bytes(b"old")
        (tmp / "metrics.json").write_text("old")
    with output_set(target) as tmp:
        (tmp / "metrics.json").write_text("new")
    assert _listing(target) == sorted([MANIFEST, "metrics.json"])  # the old video went with its set
    assert (target / "metrics.json").read_text() == "new"
    assert _listing(tmp_path) == ["x"]


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_error_or_interrupt_leaves_the_previous_set(tmp_path, exc):
    target = tmp_path / "x"
    with output_set(target) as tmp:
        (tmp / "metrics.json").write_text("first")
    with pytest.raises(type(exc)):
        with output_set(target) as tmp:
            (tmp / "metrics.json").write_text("second")
            (tmp / "trajectory.json").write_text("second")
            raise exc
    assert _listing(target) == sorted([MANIFEST, "metrics.json"])
    assert (target / "metrics.json").read_text() == "first"
    assert _listing(tmp_path) == ["x"]


def test_error_with_no_previous_set_leaves_nothing(tmp_path):
    with pytest.raises(ValueError):
        with output_set(tmp_path / "x") as tmp:
            (tmp / "samples.csv").write_text("half")
            raise ValueError("stop")
    assert _listing(tmp_path) == []


def test_a_folder_of_the_users_is_refused_before_any_work(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "metrics.json").write_text("{}")
    ran = []
    with pytest.raises(OutputError, match=r"holds files longtake did not write \(notes.txt\)"):
        with output_set(tmp_path):
            ran.append(1)
    assert ran == [] and (tmp_path / "notes.txt").read_text() == "mine"
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputError, match="is not a folder"):
        with output_set(f):
            pass


def test_sigkill_leaves_only_a_hidden_temporary_that_the_next_set_removes(tmp_path):
    target = tmp_path / "x"
    code = textwrap.dedent(f"""
        import sys, time
        from longtake.outputs import output_set
        with output_set({str(target)!r}) as tmp:
            (tmp / "samples.csv").write_text("half")
            print("ready", flush=True)
            time.sleep(60)
    """)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    left = _listing(tmp_path)
    assert len(left) == 1 and left[0].startswith(".x.") and not target.exists()
    # a live process's temporary is kept; a dead one's is removed by the next set
    assert remove_stale_temporaries(tmp_path) == [tmp_path / left[0]]
    with output_set(target) as tmp:
        (tmp / "metrics.json").write_text("{}")
    assert _listing(tmp_path) == ["x"]


def test_streamed_csv_equals_the_whole_one(tmp_path):
    rng = np.random.default_rng(3)
    cols = [rng.normal(size=1001), np.arange(1001), rng.normal(size=1001) * 1e6]
    write_csv(tmp_path / "a.csv", ["x", "i", "y"], cols)
    write_csv_chunks(tmp_path / "b.csv", ["x", "i", "y"], ([c[k:k + 77] for c in cols] for k in range(0, 1001, 77)))
    a = (tmp_path / "a.csv").read_text()
    assert a == (tmp_path / "b.csv").read_text()
    lines = a.splitlines()
    assert len(lines) == 1002 and lines[0] == "x,i,y" and lines[5].split(",")[1] == "4"
    assert float(lines[1].split(",")[0]) == pytest.approx(cols[0][0], abs=1e-6)


def test_csv_rows_are_the_text_of_numpy_savetxt():
    """The CSV writers format a chunk in one %-formatting: the same text, byte for byte, as
    np.savetxt with the same formats (negative zeros, large and tiny values, integer columns)."""
    import io

    from longtake.outputs import _format_rows

    rng = np.random.default_rng(3)
    cols = [rng.normal(size=500) * 10.0 ** rng.integers(-9, 9) for _ in range(6)]
    cols[2][:3] = [-0.0, 1e-300, -123456789.1234567]
    cols.append(rng.integers(-5, 300, 500))
    buf = io.StringIO()
    fmts = ["%.6f"] * 6 + ["%d"]
    np.savetxt(buf, np.column_stack([c.astype(float) for c in cols]), fmt=fmts, delimiter=",")
    assert _format_rows(cols, "%.6f") == buf.getvalue()
    assert _format_rows([], "%.6f") == ""


def test_fixed_point_rows_are_the_text_of_printf_and_read_back_to_the_bit(tmp_path):
    """The %.Nf writer builds its text from integer digits: byte for byte the text of Python's
    %-formatting (correctly rounded, half to even on exact ties), on the values where rounding
    x * 10**N could go wrong (dyadic ties such as 0.0078125, near-halves one ulp either side,
    magnitudes from 1e-12 to 1e9, negative zeros); and the columns it reads back are the doubles
    a reader of the file parses, to the bit. A value it cannot vouch for (nan, inf, 1e300) sends
    the chunk through %-formatting, and the read-back is None (the report reads the file)."""
    from longtake.outputs import _printf_rows
    from longtake.reports.run_page import read_csv_columns

    rng = np.random.default_rng(7)
    n = 20_000
    half = (rng.integers(-10**7, 10**7, n) + 0.5) / 1e6
    x = np.concatenate([rng.normal(size=n) * 10.0 ** rng.integers(-12, 10, n),
                        rng.integers(-10**9, 10**9, n) / 2.0 ** rng.integers(0, 30, n),
                        half, np.nextafter(half, np.inf), np.nextafter(half, -np.inf),
                        [-0.0, 0.0, -1e-9, 0.0078125, -0.0078125, 0.0000005, 0.0000015, 4.5e9, -4.5e9]])
    cols = [x, np.arange(x.size) - 7, x[::-1].copy()]
    for d in (6, 2):
        back = {"a": None, "b": None, "i": None}
        path = write_csv_chunks(tmp_path / f"{d}.csv", ["a", "i", "b"], [cols], fmt=f"%.{d}f", read_back=back)
        text = path.read_text()
        assert text == "a,i,b\n" + _printf_rows(cols, [f"%.{d}f", "%d", f"%.{d}f"])
        parsed = read_csv_columns(path)
        for k in "aib":
            assert back[k].dtype == parsed[k].dtype == np.float64
            assert np.array_equal(back[k].view(np.int64), parsed[k].view(np.int64)), (d, k)  # -0.0 included
        assert np.count_nonzero(np.signbit(back["a"]) & (back["a"] == 0)) >= 2
    odd = [np.array([1.0, np.nan, -np.inf, 1e300]), np.arange(4)]
    back = {"x": None}
    path = write_csv_chunks(tmp_path / "odd.csv", ["x", "i"], [odd], read_back=back)
    assert path.read_text() == "x,i\n1.000000,0\nnan,1\n-inf,2\n" + "%.6f,3\n" % 1e300
    assert back == {"x": None}


def test_scenario_lines_are_the_python_emitters():
    """scenario.yaml's flow lines come from libyaml's emitter where there is one: the text of
    PyYAML's own (names with quotes, nulls, booleans, exponents, negative zero)."""
    import yaml

    from longtake.scenario.writer import flow

    for d in ({"name": "W1 'it''s'", "n": None, "b": True, "x": [1.0, -0.0, 1e-9, 123456789.123]},
              {"limits": {"speed_max": 8.0, "drag": 0.35}}, [float("inf"), 2, "a: b"]):
        assert flow(d) == yaml.safe_dump(d, default_flow_style=True, sort_keys=False, width=10**6).strip()
