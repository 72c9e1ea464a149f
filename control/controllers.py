"""The heading controllers a user can name: the one table of their names.

A leaf module (no imports), so the scenario loader can check a name without loading the
controllers. :func:`longtake.control.heading.make_heading_controller` builds each variant.
"""
from __future__ import annotations

from types import MappingProxyType

__all__ = ["CONTROLLERS"]

CONTROLLERS = MappingProxyType({"foh_mpc": "foh", "zoh_mpc": "zoh", "full_rate_mpc": "full_rate", "pd": "pd"})
"""Name (scenario ``camera_control.controller``, ``longtake run --controller``) -> variant: the
paper's FOH MPC, the ZOH and full-rate MPC baselines (Sec. IV-D), the PD tracker."""
