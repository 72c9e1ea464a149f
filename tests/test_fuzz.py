"""Fuzz: seeded mutations of the shipped scenarios through ``longtake check`` and ``longtake plan``
in subprocesses (``tests/fuzz_scenarios.py``).

Every mutated file is either accepted or refused in at most 3 lines (one, in practice) that
start with its path and name a locus (a field path, ``line N``, a budget key or a leg); the
exit code is 0 or 2, never a traceback. A sample of the accepted ones is planned under a CPU and
memory limit: exit 0 with a complete output set, or 2 with none.
"""
from __future__ import annotations

import numpy as np
import pytest

from fuzz_scenarios import check_batch, has_traceback, line_names_a_locus, mutations, plan_one

SEED = 20261215


def _write(muts, folder):
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for m in muts:
        p = folder / m.name
        p.write_bytes(m.data)
        paths.append(p)
    return paths


def _check_all(muts, folder, batch: int):
    """Check every mutation (``batch`` files a process); returns (accepted paths, refused count)."""
    paths = _write(muts, folder)
    what = {str(p): m.what for p, m in zip(paths, muts)}
    accepted, refused, checked = [], 0, 0
    for i in range(0, len(paths), batch):
        out = check_batch(paths[i:i + batch])
        assert not has_traceback(out.stderr), out.stderr[-3000:]
        assert out.rc in (0, 2), (out.rc, out.stderr[-2000:])
        assert out.stray == [], out.stray[:5]
        for r in out.results:
            checked += 1
            assert len(r.lines) <= 3, (what[r.file], r.lines)
            if r.accepted:
                accepted.append(r.file)
            else:
                refused += 1
                assert line_names_a_locus(r.lines[0], r.file), (what[r.file], r.lines)
        assert out.rc == (2 if any(not r.accepted for r in out.results) else 0)
    assert checked == len(muts)
    return accepted, refused


def _plan_sample(accepted, n: int, tmp_path, seed: int, cpu_s: int):
    rng = np.random.default_rng(seed)
    sample = [accepted[int(i)] for i in rng.choice(len(accepted), size=min(n, len(accepted)), replace=False)]
    outcomes = []
    for k, f in enumerate(sample):
        o = plan_one(__import__("pathlib").Path(f), tmp_path / "out" / f"p{k}", cpu_s=cpu_s, wall_s=4 * cpu_s)
        assert not has_traceback(o.stderr), o.stderr[-3000:]
        assert not o.timed_out, (f, o.wall_s)
        assert o.rc in (0, 2), (f, o.rc, o.stderr[-2000:])
        if o.rc != 0:  # a refusal is one line (a plan that succeeds may print the planner's notes)
            assert len(o.stderr.strip().splitlines()) <= 3, o.stderr
        assert o.out_state == ("complete" if o.rc == 0 else "absent"), (f, o.out_state)
        outcomes.append(o)
    assert len(outcomes) == len(sample) == min(n, len(accepted))
    return outcomes


def test_fuzz_check_and_plan(tmp_path):
    """300 mutations through check (3 processes), 4 of the accepted through plan."""
    muts = mutations(300, SEED)
    accepted, refused = _check_all(muts, tmp_path / "in", batch=100)
    assert refused >= 150 and len(accepted) >= 20, (refused, len(accepted))  # both sides exercised
    _plan_sample(accepted, 4, tmp_path, SEED, cpu_s=60)


@pytest.mark.slow
def test_fuzz_check_and_plan_many(tmp_path):
    """3,000 mutations through check, 40 of the accepted through plan (60 s CPU, 4 GiB each)."""
    muts = mutations(3000, SEED + 1)
    accepted, refused = _check_all(muts, tmp_path / "in", batch=250)
    assert refused >= 1500 and len(accepted) >= 200, (refused, len(accepted))
    _plan_sample(accepted, 40, tmp_path, SEED + 1, cpu_s=60)
