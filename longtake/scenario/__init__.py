"""Scenario files (YAML, docs/design.md "Scenario file"): load and validate into typed, frozen objects.

A scenario is a flight plan (waypoints, legs, camera behaviours, limits, POIs, mean wind, the
receding horizon) plus what a run needs around it: gusts and their seed, render settings, the
simulation rates, the camera controller, and the ``expect:`` bounds its regression test holds
it to. Degrees appear only in the file (keys ending in ``_deg``); everything loaded is SI and
radians, and the flight plan is a :class:`longtake.planning.FlightPlan`.

The package, one concept per module:

- ``specs.py``: the frozen, validated dataclasses (:class:`Scenario`, :class:`SimSpec`, ...);
- ``yaml_loader.py``: the safe YAML loader;
- ``reader.py``: typed reads of YAML values, each error naming the field path;
- ``parser.py``: the schema (keys per section) and the parser of a whole document;
- ``formats.py``: :func:`load_scenario` and the registry of input formats
  (:func:`register_format`).

To add a field: the dataclass in ``specs.py`` (attribute + check), the key and its read in
``parser.py``. To add an input format: ``register_format(name, detect, load)`` (``formats.py``).

Why our own validation rather than a schema library: the point of ``longtake check`` is a
message a user can act on, naming the file, the field path (``waypoints[3].radius``), what was
expected and what was found, with a suggestion for a misspelt key. Generic validators report
their own internal paths and phrasing; this schema is small, so a few typed reader functions
give exact messages at no dependency cost. The planning dataclasses validate again on
construction; a :class:`~longtake.planning.PlanError` they raise is re-raised as a
:class:`~longtake.errors.ScenarioError` with the field path.
"""
from __future__ import annotations

from .formats import InputFormat, input_formats, load_scenario, register_format
from . import mission_files  # noqa: F401  (registers the mission formats of longtake.missions)
from .parser import parse_scenario
from .specs import (
    CONTROLLERS,
    EXPECT_METRICS,
    BudgetSpec,
    CameraControlSpec,
    ExpectSpec,
    RenderSpec,
    Scenario,
    SimSpec,
    WindSpec,
)

__all__ = [
    "Scenario",
    "WindSpec",
    "RenderSpec",
    "SimSpec",
    "CameraControlSpec",
    "ExpectSpec",
    "BudgetSpec",
    "CONTROLLERS",
    "EXPECT_METRICS",
    "load_scenario",
    "parse_scenario",
    "register_format",
    "input_formats",
    "InputFormat",
]
