"""Vehicle dynamics and guidance: first-order water speed, 10 deg/s heading rate, crabbing."""

import math

import numpy as np
import pytest

from sim.vehicle import HEADING, N_STATE, WATER_SPEED, X, Y, guidance, vehicle_step, wrap_pi

RATE = math.radians(10.0)


def _step_n(veh, n, heading_cmd, speed_cmd, ce=0.0, cn=0.0, dt=0.01):
    for _ in range(n):
        vehicle_step(veh, heading_cmd, speed_cmd, ce, cn, dt, 1.0, 2.6, RATE, 1.0)


def _fly(veh, n, course, speed, ce, cn, dt=0.01):
    """Fly a course over the ground for ``n`` steps; returns the headings (rad) per step."""
    headings = np.empty(n)
    for k in range(n):
        h_cmd, w_cmd = guidance(course, speed, ce, cn, 2.6, True, veh[HEADING])
        vehicle_step(veh, h_cmd, w_cmd, ce, cn, dt, 1.0, 2.6, RATE, 1.0)
        headings[k] = veh[HEADING]
    return headings


def test_speed_is_first_order_and_capped():
    veh = np.zeros(N_STATE)
    _step_n(veh, 100, 0.0, 2.0)  # one time constant
    assert veh[WATER_SPEED] == pytest.approx(2.0 * (1 - math.exp(-1.0)), rel=1e-9)
    _step_n(veh, 3000, 0.0, 5.0)
    assert veh[WATER_SPEED] == pytest.approx(2.6)


def test_heading_rate_is_limited_to_ten_degrees_per_second():
    veh = np.zeros(N_STATE)
    _step_n(veh, 100, math.pi / 2, 0.0)  # a 90 degree error: saturated for the whole second
    assert veh[HEADING] == pytest.approx(RATE, rel=1e-9)
    _step_n(veh, 4000, -math.pi / 2, 0.0)
    assert veh[HEADING] == pytest.approx(-math.pi / 2, abs=1e-6)


def test_ground_velocity_is_water_velocity_plus_current():
    veh = np.array([0.0, 0.0, math.pi / 2, 1.0])  # heading north at 1 m/s through the water
    vehicle_step(veh, math.pi / 2, 1.0, 0.5, 0.0, 0.1, 1.0, 2.6, RATE, 1.0)
    assert (veh[X], veh[Y]) == pytest.approx((0.05, 0.1))


def test_guidance_crabs_into_a_constant_current():
    # course north at 1 m/s over the ground, current 0.5 m/s toward east: by hand, the
    # body must point arctan(0.5 / 1) = 26.565 deg west of north (compass 333.435 deg) at
    # sqrt(1 + 0.25) = 1.1180 m/s through the water
    crab = math.degrees(math.atan(0.5))
    assert crab == pytest.approx(26.565, abs=1e-3)
    heading, speed = guidance(math.pi / 2, 1.0, 0.5, 0.0, 2.6, True, 0.0)
    assert math.degrees(heading) == pytest.approx(90.0 + crab)
    assert speed == pytest.approx(1.1180, abs=1e-4)
    # flown from a heading north at rest: it settles on the crab heading and holds x
    veh = np.array([0.0, 0.0, math.pi / 2, 0.0])
    _fly(veh, 6000, math.pi / 2, 1.0, 0.5, 0.0)
    assert math.degrees(veh[HEADING]) == pytest.approx(90.0 + crab, abs=1e-6)
    assert veh[WATER_SPEED] == pytest.approx(math.hypot(1.0, 0.5), abs=1e-6)
    x0, y0 = veh[X], veh[Y]
    _fly(veh, 100, math.pi / 2, 1.0, 0.5, 0.0)
    assert (veh[X] - x0, veh[Y] - y0) == pytest.approx((0.0, 1.0), abs=1e-6)


def test_an_unmet_command_keeps_the_heading_and_saturates():
    # course west at 2 m/s against a 1 m/s current: 3 m/s through the water needed, more
    # than 2.6: the vehicle heads west at full speed and makes 1.6 m/s over the ground
    veh = np.array([0.0, 0.0, math.pi, 2.6])
    headings = _fly(veh, 1000, math.pi, 2.0, 1.0, 0.0)
    assert np.all(np.abs(wrap_pi(headings - math.pi)) < 1e-12)  # no turn at all
    assert veh[WATER_SPEED] == pytest.approx(2.6)
    assert veh[X] == pytest.approx(-16.0) and veh[Y] == pytest.approx(0.0, abs=1e-9)


def test_an_unmet_command_across_a_strong_current_does_not_spin():
    # course north at 2 m/s in a 3 m/s current toward east: heading toward the north-west
    # water velocity (-3, 2) at 2.6 m/s; the vehicle is swept east but holds that heading
    veh = np.array([0.0, 0.0, math.pi / 2, 2.6])
    headings = _fly(veh, 3000, math.pi / 2, 2.0, 3.0, 0.0)
    settled = headings[-1000:]
    assert np.ptp(settled) < 1e-6
    assert settled[-1] == pytest.approx(math.atan2(2.0, -3.0), abs=1e-6)


def test_through_the_water_the_command_is_the_heading():
    assert guidance(0.3, 1.4, 1.0, 0.0, 2.6, False, 0.0) == (0.3, 1.4)
    assert guidance(0.3, 4.0, 1.0, 0.0, 2.6, False, 0.0) == (0.3, 2.6)


def test_wrap_pi():
    assert wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_pi(-math.pi) == pytest.approx(-math.pi)
