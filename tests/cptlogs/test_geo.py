"""LocalFrame: projection round trips and distances against independent geodesy."""

import numpy as np
import pyproj
import pytest

from cptlogs.errors import CptlogsError
from cptlogs.geo import LocalFrame


def test_round_trip_is_exact_to_a_millimetre_over_2_km():
    frame = LocalFrame(36.18, -75.75)
    rng = np.random.default_rng(1)
    x = rng.uniform(-2000, 2000, 500)
    y = rng.uniform(-2000, 2000, 500)
    lat, lon = frame.to_latlon(x, y)
    x2, y2 = frame.to_xy(lat, lon)
    assert np.max(np.hypot(x2 - x, y2 - y)) < 1e-3


def test_distance_from_origin_matches_the_geodesic():
    frame = LocalFrame(-33.9, 151.2)
    geod = pyproj.Geod(ellps="WGS84")
    lon, lat, _ = geod.fwd(151.2, -33.9, 30.0, 1500.0)
    x, y = frame.to_xy(lat, lon)
    assert np.hypot(x, y) == pytest.approx(1500.0, abs=1e-3)
    assert np.degrees(np.arctan2(x, y)) == pytest.approx(30.0, abs=1e-3)


def test_a_point_north_of_the_origin_has_positive_y_and_zero_x():
    frame = LocalFrame(10.0, 20.0)
    x, y = frame.to_xy(10.001, 20.0)
    assert abs(x) < 1e-6
    assert y == pytest.approx(110.6, abs=0.5)  # one millidegree of latitude ~ 110.6 m at 10 N


def test_bad_origin_is_rejected():
    with pytest.raises(CptlogsError, match="latitude 95"):
        LocalFrame(95.0, 0.0)
