"""Angle conventions: compass headings and oceanographic flow directions.

Everything stored in a mission dataset uses *compass* angles: degrees clockwise
from true north in [0, 360).  Flow directions are the direction the water flows
*toward* (oceanographic convention); a "from" direction is 180 degrees away.
"math" angles are counter-clockwise from east, as in ROS/ENU.
"""

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike


def wrap360(deg: ArrayLike) -> np.ndarray:
    """Angles in degrees wrapped into [0, 360)."""
    wrapped = np.mod(np.asarray(deg, dtype=float), 360.0)
    return np.where(wrapped >= 360.0, 0.0, wrapped)


def compass_from_math_deg(math_deg: ArrayLike) -> np.ndarray:
    """Compass angle (clockwise from north) of a math angle (counter-clockwise from east)."""
    return wrap360(90.0 - np.asarray(math_deg, dtype=float))


def to_compass_deg(angle: ArrayLike, units: str = "deg", ref: str = "compass") -> np.ndarray:
    """Convert angles given in ``units`` (deg|rad) and ``ref`` (compass|math) to compass degrees."""
    deg = np.asarray(angle, dtype=float)
    if units == "rad":
        deg = np.degrees(deg)
    if ref == "math":
        return compass_from_math_deg(deg)
    return wrap360(deg)


def flow_components(
    direction_deg: ArrayLike, speed_mps: ArrayLike, sense: str = "toward"
) -> tuple[np.ndarray, np.ndarray]:
    """East and north velocity (m/s) of a flow with compass ``direction_deg``.

    ``sense`` says whether the direction is where the water goes (``toward``)
    or where it comes from (``from``).
    """
    rad = np.radians(np.asarray(direction_deg, dtype=float))
    speed = np.asarray(speed_mps, dtype=float)
    sign = -1.0 if sense == "from" else 1.0
    return sign * speed * np.sin(rad), sign * speed * np.cos(rad)


def flow_direction_speed(
    east_mps: ArrayLike, north_mps: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Direction the water flows toward (compass degrees) and speed (m/s)."""
    east = np.asarray(east_mps, dtype=float)
    north = np.asarray(north_mps, dtype=float)
    return wrap360(np.degrees(np.arctan2(east, north))), np.hypot(east, north)


def heading_from_quaternion(
    qx: ArrayLike, qy: ArrayLike, qz: ArrayLike, qw: ArrayLike
) -> np.ndarray:
    """Compass heading (degrees) of an ENU orientation quaternion (yaw about +z from east)."""
    x, y, z, w = (np.asarray(q, dtype=float) for q in (qx, qy, qz, qw))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return compass_from_math_deg(np.degrees(yaw))


def rotate_clockwise(
    east: ArrayLike, north: ArrayLike, deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """Vectors (east, north) turned clockwise by ``deg`` degrees (magnetic to true north
    when ``deg`` is the local declination, positive east)."""
    rad = np.radians(deg)
    e, n = np.asarray(east, dtype=float), np.asarray(north, dtype=float)
    return e * np.cos(rad) + n * np.sin(rad), -e * np.sin(rad) + n * np.cos(rad)
