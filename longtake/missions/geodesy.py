"""WGS-84 latitude, longitude and height <-> the scenario's local ENU frame about a home point.

The conversions are pymap3d's ``geodetic2enu`` / ``enu2geodetic`` on the WGS-84 ellipsoid, so
the frame is exact ENU (x east, y north, z up along the home's ellipsoid normal), curvature
included. Heights are taken as heights relative to home: a mission file's heights are either
relative to the take-off point already or above mean sea level, and the difference between
the geoid and the ellipsoid (tens of metres) is the same at home and at every waypoint to well
under a centimetre over a mission's few kilometres, so it cancels; the home's altitude is only
the reference the relative heights are added to.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d

from ..errors import LongtakeError

__all__ = ["GeoHome", "to_enu", "to_geodetic", "parse_home"]


@dataclass(frozen=True)
class GeoHome:
    """The origin of the local ENU frame: WGS-84 latitude and longitude [deg] and altitude [m].

    ``alt_m`` is the home's altitude in the source's reference (AMSL in QGroundControl, the
    WPML take-off point's height); heights relative to home are added to it.
    """

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def __post_init__(self) -> None:
        for name, lo, hi in (("lat_deg", -90.0, 90.0), ("lon_deg", -180.0, 180.0), ("alt_m", -1e4, 1e5)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and lo <= v <= hi):
                raise LongtakeError(f"home {name} must be a number in [{lo:g}, {hi:g}], got {v!r}")
            object.__setattr__(self, name, float(v))

    def as_list(self) -> list[float]:
        return [self.lat_deg, self.lon_deg, self.alt_m]


def to_enu(home: GeoHome, lat_deg, lon_deg, height_rel_m) -> np.ndarray:
    """Local ENU positions [m] of geodetic points with heights relative to home.

    Args:
        home: the frame's origin.
        lat_deg, lon_deg: latitude and longitude [deg] (scalars or arrays of one shape).
        height_rel_m: height above home [m].

    Returns:
        (..., 3) positions x east, y north, z up [m].
    """
    e, n, u = pymap3d.geodetic2enu(np.asarray(lat_deg, float), np.asarray(lon_deg, float),
                                   home.alt_m + np.asarray(height_rel_m, float),
                                   home.lat_deg, home.lon_deg, home.alt_m)
    return np.stack([np.asarray(e, float), np.asarray(n, float), np.asarray(u, float)], axis=-1)


def to_geodetic(home: GeoHome, p_enu) -> np.ndarray:
    """Latitude, longitude [deg] and height relative to home [m] of local ENU positions.

    Args:
        home: the frame's origin.
        p_enu: (..., 3) positions [m].

    Returns:
        (..., 3): lat_deg, lon_deg, height above home [m]; the inverse of :func:`to_enu`.
    """
    p = np.asarray(p_enu, float)
    lat, lon, h = pymap3d.enu2geodetic(p[..., 0], p[..., 1], p[..., 2], home.lat_deg, home.lon_deg, home.alt_m)
    return np.stack([np.asarray(lat, float), np.asarray(lon, float), np.asarray(h, float) - home.alt_m], axis=-1)


def parse_home(text: str) -> GeoHome:
    """``LAT,LON[,ALT]`` (degrees, metres) as given to ``--home``."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) not in (2, 3):
        raise LongtakeError(f"--home: expected LAT,LON or LAT,LON,ALT (degrees, metres), got {text!r}")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise LongtakeError(f"--home: expected numbers LAT,LON[,ALT], got {text!r}") from None
    return GeoHome(*vals)
