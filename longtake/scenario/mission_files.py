"""Mission files of other tools as input formats: QGroundControl ``.plan``, Litchi CSV and DJI
WPML (KMZ), read by :mod:`longtake.missions` (detected by suffix and content), so that
``check``, ``plan`` and ``run`` take them directly."""
from __future__ import annotations

from pathlib import Path

from .formats import register_format

__all__ = ["load_mission_scenario"]


def _detector(fmt: str):
    def detect(path: Path, data: bytes) -> bool:
        from ..missions import detect_format

        try:
            return detect_format(path, data) == fmt
        except Exception:  # detect must not raise; the YAML reader then explains what is wrong
            return False

    return detect


def load_mission_scenario(path: Path, data: bytes):
    """The scenario of a mission file (the format registry's ``load(path, data)``): read,
    converted to scenario YAML and validated; the reader's warnings are logged."""
    from ..missions import log_warnings, read_mission
    from .parser import parse_scenario
    from .writer import mission_scenario_yaml

    mission = read_mission(path, data=data)
    log_warnings(mission)
    return parse_scenario(mission_scenario_yaml(mission), file=str(path), base_dir=Path(path).parent)


for _fmt, _name in (("qgc", "QGroundControl .plan"), ("litchi", "Litchi CSV"), ("wpml", "DJI WPML (KMZ)")):
    register_format(_name, _detector(_fmt), load_mission_scenario)
