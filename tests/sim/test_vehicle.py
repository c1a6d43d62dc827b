"""Vehicle dynamics: first-order speed, 10 deg/s turn limit, drift with the current."""

import math

import numpy as np
import pytest

from sim.vehicle import HEADING, PSI, SPEED, WATER_SPEED, X, Y, vehicle_step, wrap_pi

RATE = math.radians(10.0)


def _step_n(veh, n, psi_cmd, speed_cmd, ce=0.0, cn=0.0, dt=0.01):
    for _ in range(n):
        vehicle_step(veh, psi_cmd, speed_cmd, ce, cn, dt, 1.0, 2.6, RATE, 1.0, False)


def test_speed_is_first_order_and_capped():
    veh = np.zeros(6)
    _step_n(veh, 100, 0.0, 2.0)  # one time constant
    assert veh[SPEED] == pytest.approx(2.0 * (1 - math.exp(-1.0)), rel=1e-9)
    _step_n(veh, 3000, 0.0, 5.0)
    assert veh[SPEED] == pytest.approx(2.6)


def test_turn_rate_is_limited_to_ten_degrees_per_second():
    veh = np.zeros(6)
    _step_n(veh, 100, math.pi / 2, 0.0)  # a 90 degree error: saturated for the whole second
    assert veh[PSI] == pytest.approx(RATE, rel=1e-9)
    _step_n(veh, 4000, -math.pi / 2, 0.0)
    assert veh[PSI] == pytest.approx(-math.pi / 2, abs=1e-6)


def test_ground_velocity_is_water_velocity_plus_current():
    veh = np.array([0.0, 0.0, math.pi / 2, 1.0, 0.0, 0.0])  # heading north at 1 m/s
    vehicle_step(veh, math.pi / 2, 1.0, 0.5, 0.0, 0.1, 1.0, 2.6, RATE, 1.0, False)
    assert (veh[X], veh[Y]) == pytest.approx((0.05, 0.1))
    assert veh[HEADING] == pytest.approx(math.pi / 2) and veh[WATER_SPEED] == pytest.approx(1.0)


def test_over_ground_the_current_is_compensated():
    # course north at 1 m/s over ground in a 0.5 m/s current toward east: the body
    # heads into the current, water velocity (-0.5, 1)
    veh = np.array([0.0, 0.0, math.pi / 2, 1.0, 0.0, 0.0])
    vehicle_step(veh, math.pi / 2, 1.0, 0.5, 0.0, 0.1, 1.0, 2.6, RATE, 1.0, True)
    assert (veh[X], veh[Y]) == pytest.approx((0.0, 0.1))
    assert veh[HEADING] == pytest.approx(math.atan2(1.0, -0.5))
    assert veh[WATER_SPEED] == pytest.approx(math.hypot(0.5, 1.0))


def test_over_ground_gives_way_when_the_current_is_too_strong():
    # course west (against a 2 m/s current) at 1 m/s: needs 3 m/s through the water,
    # more than the 2.6 m/s maximum: the vehicle makes 0.6 m/s over ground
    veh = np.array([0.0, 0.0, math.pi, 1.0, 0.0, 0.0])
    vehicle_step(veh, math.pi, 1.0, 2.0, 0.0, 0.1, 1.0, 2.6, RATE, 1.0, True)
    assert veh[X] == pytest.approx(-0.06) and veh[WATER_SPEED] == pytest.approx(2.6)


def test_wrap_pi():
    assert wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_pi(-math.pi) == pytest.approx(-math.pi)
