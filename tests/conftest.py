"""Fixtures several test modules share. Plain helper functions are in ``support.py``."""
from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def world():
    """The default MuJoCo world (vehicle and scene) with seed 0: built once per module, each
    flight makes its own MjData on it."""
    from longtake.sim.world import build_world

    return build_world(seed=0)
