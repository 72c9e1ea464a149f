"""Third-party modules bound at import time, loaded on first use.

``scipy.sparse``, ``scipy.sparse.linalg`` and ``osqp`` cost about 0.04 s to import (OSQP brings
jinja2 for its code generation), and the receding-window dense path of the planner calls none
of them (``longtake plan`` of lock200 under N_H = 5: not one call); the whole-plan QPs, OSQP and
the sparse KKT solves do. The modules that use them bind ``sp = lazy_module("scipy.sparse")``:
the first attribute read imports the module and copies its names onto the stand-in, so later
reads are plain attribute reads.
"""
from __future__ import annotations

import importlib
import sys
import types

__all__ = ["lazy_module"]


class _Deferred(types.ModuleType):
    """Stands for a module not imported yet; the first attribute read imports it."""

    def __getattr__(self, attr: str):
        module = importlib.import_module(self.__name__)
        self.__dict__.update(module.__dict__)
        return getattr(module, attr)


def lazy_module(name: str) -> types.ModuleType:
    """The module ``name`` if it is imported already, else a stand-in that imports it on first
    use (an ImportError is raised there, at that first use)."""
    module = sys.modules.get(name)
    return module if module is not None else _Deferred(name)
