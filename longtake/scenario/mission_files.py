"""Mission files of other tools as input formats: QGroundControl ``.plan``, Litchi CSV and DJI
WPML (KMZ), read by :mod:`longtake.missions` (detected by suffix and content), so that
``check``, ``plan`` and ``run`` take them directly."""
from __future__ import annotations

from pathlib import Path

from .formats import register_format

__all__: list[str] = []


def _detector(fmt: str):
    def detect(path: Path, data: bytes) -> bool:
        from ..missions import detect_format

        try:
            return detect_format(path, data) == fmt
        except Exception:  # detect must not raise; the YAML reader then explains what is wrong
            return False

    return detect


def _load(path: Path, data: bytes):
    from ..missions import load_mission_scenario

    return load_mission_scenario(path, data)


for _fmt, _name in (("qgc", "QGroundControl .plan"), ("litchi", "Litchi CSV"), ("wpml", "DJI WPML (KMZ)")):
    register_format(_name, _detector(_fmt), _load)
