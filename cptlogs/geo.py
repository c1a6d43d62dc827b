"""Local metric coordinates of a mission: metres east/north of a fixed origin.

The projection is azimuthal equidistant on WGS84 centred on the origin (pyproj,
``always_xy=True``): distances from the origin are exact and a round trip
lat/lon -> x/y -> lat/lon is exact to well under a millimetre over kilometres.
"""

import threading
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt
import pyproj

from cptlogs.errors import OriginError


def check_degrees(lat: float, lon: float) -> None:
    """Raise :class:`OriginError` unless ``lat`` in [-90, 90] and ``lon`` in [-180, 360] are
    finite degrees."""
    if not (np.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise OriginError(f"origin latitude {lat!r} is not in [-90, 90] degrees")
    if not (np.isfinite(lon) and -180.0 <= lon <= 360.0):
        raise OriginError(f"origin longitude {lon!r} is not in [-180, 360] degrees")


@dataclass(frozen=True)
class LocalFrame:
    """A local tangent frame centred on (``lat0``, ``lon0``), degrees WGS84."""

    lat0: float
    lon0: float

    def __post_init__(self) -> None:
        check_degrees(self.lat0, self.lon0)

    @property
    def _transformer(self) -> pyproj.Transformer:
        return _transformer(self.lat0, self.lon0, threading.get_ident())

    def to_xy(self, lat: npt.ArrayLike, lon: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Metres east (x) and north (y) of the origin for positions in degrees."""
        x, y = self._transformer.transform(
            np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
        )
        return np.asarray(x, dtype=float), np.asarray(y, dtype=float)

    def to_latlon(self, x_m: npt.ArrayLike, y_m: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Latitude and longitude (degrees) of positions in metres east/north of the origin."""
        lon, lat = self._transformer.transform(
            np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float), direction="INVERSE"
        )
        return np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)


@lru_cache(maxsize=32)
def _transformer(lat0: float, lon0: float, thread: int) -> pyproj.Transformer:
    """The projection of the frame centred on (``lat0``, ``lon0``), one per thread (a
    Transformer is not shared between threads); building one takes milliseconds, so a
    frame made again (every poll of ``cptlogs watch``) reuses it."""
    local = pyproj.CRS.from_proj4(
        f"+proj=aeqd +lat_0={lat0!r} +lon_0={lon0!r} +datum=WGS84 +units=m"
    )
    return pyproj.Transformer.from_crs("EPSG:4326", local, always_xy=True)
