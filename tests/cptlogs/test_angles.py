"""Angle conventions, checked on hand-computed cases."""

import numpy as np
import pytest

from cptlogs import angles


@pytest.mark.parametrize(
    ("math_deg", "compass"), [(0, 90), (90, 0), (180, 270), (-90, 180), (45, 45), (360, 90)]
)
def test_math_to_compass(math_deg, compass):
    assert angles.compass_from_math_deg(math_deg) == pytest.approx(compass)


def test_radians_and_wrapping():
    assert angles.to_compass_deg(np.pi / 2, units="rad", ref="math") == pytest.approx(0.0)
    assert angles.to_compass_deg(-10.0) == pytest.approx(350.0)
    assert angles.wrap360(-1e-20) == 0.0


def test_flow_toward_east_and_from_north():
    east, north = angles.flow_components(90.0, 2.0)
    assert (east, north) == pytest.approx((2.0, 0.0), abs=1e-12)
    east, north = angles.flow_components(0.0, 1.0, sense="from")  # from north = toward south
    assert (east, north) == pytest.approx((0.0, -1.0), abs=1e-12)


def test_direction_speed_inverts_components():
    direction, speed = angles.flow_direction_speed([0.0, -1.0, 3.0], [1.0, 0.0, -4.0])
    assert direction == pytest.approx([0.0, 270.0, np.degrees(np.arctan2(3, -4))])
    assert speed == pytest.approx([1.0, 1.0, 5.0])


def test_quaternion_yaw_of_ninety_degrees_math_is_north():
    half = np.radians(90.0) / 2
    assert angles.heading_from_quaternion(0, 0, np.sin(half), np.cos(half)) == pytest.approx(0.0)


def test_rotate_clockwise_quarter_turn():
    east, north = angles.rotate_clockwise([0.0, 1.0], [1.0, 0.0], 90.0)
    assert east == pytest.approx([1.0, 0.0], abs=1e-12)  # north -> east, east -> south
    assert north == pytest.approx([0.0, -1.0], abs=1e-12)
