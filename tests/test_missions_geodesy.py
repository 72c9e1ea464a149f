"""Geodesy of imported missions: WGS-84 <-> local ENU about a home (pymap3d), compass headings."""
import math

import numpy as np
import pytest

from longtake.errors import LongtakeError
from longtake.missions.geodesy import GeoHome, parse_home, to_enu, to_geodetic
from longtake.missions.mission import compass_to_enu, enu_to_compass_deg


def test_round_trip_latlon_enu_latlon_within_a_millimetre():
    """lat/lon/height -> ENU -> lat/lon/height comes back within 1 mm (measured in metres on the
    ground: 1 deg of latitude is about 111 km), for seeded homes and points up to 5 km away."""
    rng = np.random.default_rng(7)
    checked = 0
    worst = 0.0
    for _ in range(40):
        home = GeoHome(float(rng.uniform(-80, 80)), float(rng.uniform(-179, 179)), float(rng.uniform(-50, 3000)))
        lat = home.lat_deg + rng.uniform(-0.045, 0.045, 25)
        lon = home.lon_deg + rng.uniform(-0.045, 0.045, 25)
        h = rng.uniform(-20, 300, 25)
        p = to_enu(home, lat, lon, h)
        assert p.shape == (25, 3)
        back = to_geodetic(home, p)
        dn = (back[:, 0] - lat) * 111_320.0
        de = (back[:, 1] - lon) * 111_320.0 * np.cos(np.radians(lat))
        err = np.sqrt(dn**2 + de**2 + (back[:, 2] - h) ** 2)
        worst = max(worst, float(err.max()))
        checked += err.size
    assert checked == 1000
    assert worst < 1e-3


def test_enu_axes_and_scale():
    """East is +x, north +y, up +z; 0.001 deg of latitude at 45 deg is about 111.1 m north, of longitude 78.85 m east (WGS-84)."""
    home = GeoHome(45.0, 7.0, 300.0)
    n = to_enu(home, 45.001, 7.0, 0.0)
    e = to_enu(home, 45.0, 7.001, 0.0)
    u = to_enu(home, 45.0, 7.0, 12.5)
    assert n[1] == pytest.approx(111.13, abs=0.05) and abs(n[0]) < 1e-6
    assert e[0] == pytest.approx(78.85, abs=0.05)  # N cos(lat) pi/180, N the prime vertical radius and abs(e[1]) < 0.01
    assert u == pytest.approx([0.0, 0.0, 12.5], abs=1e-9)
    # a point at the home's height 1 km away lies below the tangent plane by about d^2 / 2R
    far = to_enu(home, 45.0 + 1000 / 111_132.0, 7.0, 0.0)
    assert far[2] == pytest.approx(-1000.0**2 / (2 * 6.37e6), rel=0.05)


@pytest.mark.parametrize("compass, enu_deg", [(0, 90), (90, 0), (180, -90), (270, -180), (45, 45), (315, 135)])
def test_compass_to_enu(compass, enu_deg):
    """Compass headings (0 north, clockwise) -> scenario headings (from east, counter-clockwise)."""
    h = compass_to_enu(compass)
    assert math.cos(h) == pytest.approx(math.cos(math.radians(enu_deg)), abs=1e-12)
    assert math.sin(h) == pytest.approx(math.sin(math.radians(enu_deg)), abs=1e-12)
    assert enu_to_compass_deg(h) == pytest.approx(compass % 360, abs=1e-9)


def test_parse_home():
    assert parse_home("47.1,8.5,488").as_list() == [47.1, 8.5, 488.0]
    assert parse_home("47.1, 8.5").alt_m == 0.0
    for bad in ("47.1", "a,b,c", "91,0,0", "0,181"):
        with pytest.raises(LongtakeError):
            parse_home(bad)
