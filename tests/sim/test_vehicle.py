"""Vehicle dynamics and guidance: first-order water speed, 10 deg/s heading rate, crabbing."""

import math

import numpy as np
import pytest

from cptlogs.sim.vehicle import VehicleParams, guidance, vehicle_init, vehicle_step, wrap_pi

RATE = math.radians(10.0)
OVER_GROUND = VehicleParams(max_speed_mps=2.6, speed_tau_s=1.0, max_turn_rate_radps=RATE,
                            heading_gain_ps=1.0, over_ground=1.0)
THROUGH_WATER = OVER_GROUND._replace(over_ground=0.0)


def _vehicle(x=0.0, y=0.0, heading=0.0, speed=0.0):
    """A state record (its fields read and written in place)."""
    veh = vehicle_init(x, y, heading)[0]
    veh["water_speed_mps"] = speed
    return veh


def _step_n(veh, n, heading_cmd, speed_cmd, ce=0.0, cn=0.0, dt=0.01):
    for _ in range(n):
        vehicle_step(veh, heading_cmd, speed_cmd, ce, cn, dt, OVER_GROUND)


def _fly(veh, n, course, speed, ce, cn, dt=0.01):
    """Fly a course over the ground for ``n`` steps; returns the headings (rad) per step."""
    headings = np.empty(n)
    for k in range(n):
        h_cmd, w_cmd = guidance(course, speed, ce, cn, OVER_GROUND, veh["heading_rad"])
        vehicle_step(veh, h_cmd, w_cmd, ce, cn, dt, OVER_GROUND)
        headings[k] = veh["heading_rad"]
    return headings


def test_speed_is_first_order_and_capped():
    veh = _vehicle()
    _step_n(veh, 100, 0.0, 2.0)  # one time constant
    assert veh["water_speed_mps"] == pytest.approx(2.0 * (1 - math.exp(-1.0)), rel=1e-9)
    _step_n(veh, 3000, 0.0, 5.0)
    assert veh["water_speed_mps"] == pytest.approx(2.6)


def test_heading_rate_is_limited_to_ten_degrees_per_second():
    veh = _vehicle()
    _step_n(veh, 100, math.pi / 2, 0.0)  # a 90 degree error: saturated for the whole second
    assert veh["heading_rad"] == pytest.approx(RATE, rel=1e-9)
    _step_n(veh, 4000, -math.pi / 2, 0.0)
    assert veh["heading_rad"] == pytest.approx(-math.pi / 2, abs=1e-6)


def test_ground_velocity_is_water_velocity_plus_current():
    veh = _vehicle(heading=math.pi / 2, speed=1.0)  # heading north at 1 m/s through the water
    vehicle_step(veh, math.pi / 2, 1.0, 0.5, 0.0, 0.1, OVER_GROUND)
    assert (veh["x_m"], veh["y_m"]) == pytest.approx((0.05, 0.1))


def test_guidance_crabs_into_a_constant_current():
    # course north at 1 m/s over the ground, current 0.5 m/s toward east: by hand, the
    # body must point arctan(0.5 / 1) = 26.565 deg west of north (compass 333.435 deg) at
    # sqrt(1 + 0.25) = 1.1180 m/s through the water
    crab = math.degrees(math.atan(0.5))
    assert crab == pytest.approx(26.565, abs=1e-3)
    heading, speed = guidance(math.pi / 2, 1.0, 0.5, 0.0, OVER_GROUND, 0.0)
    assert math.degrees(heading) == pytest.approx(90.0 + crab)
    assert speed == pytest.approx(1.1180, abs=1e-4)
    # flown from a heading north at rest: it settles on the crab heading and holds x
    veh = _vehicle(heading=math.pi / 2, speed=0.0)
    _fly(veh, 6000, math.pi / 2, 1.0, 0.5, 0.0)
    assert math.degrees(veh["heading_rad"]) == pytest.approx(90.0 + crab, abs=1e-6)
    assert veh["water_speed_mps"] == pytest.approx(math.hypot(1.0, 0.5), abs=1e-6)
    x0, y0 = veh["x_m"], veh["y_m"]
    _fly(veh, 100, math.pi / 2, 1.0, 0.5, 0.0)
    assert (veh["x_m"] - x0, veh["y_m"] - y0) == pytest.approx((0.0, 1.0), abs=1e-6)


def test_an_unmet_command_keeps_the_heading_and_saturates():
    # course west at 2 m/s against a 1 m/s current: 3 m/s through the water needed, more
    # than 2.6: the vehicle heads west at full speed and makes 1.6 m/s over the ground
    veh = _vehicle(heading=math.pi, speed=2.6)
    headings = _fly(veh, 1000, math.pi, 2.0, 1.0, 0.0)
    assert np.all(np.abs(wrap_pi(headings - math.pi)) < 1e-12)  # no turn at all
    assert veh["water_speed_mps"] == pytest.approx(2.6)
    assert veh["x_m"] == pytest.approx(-16.0) and veh["y_m"] == pytest.approx(0.0, abs=1e-9)


def test_an_unmet_command_across_a_strong_current_does_not_spin():
    # course north at 2 m/s in a 3 m/s current toward east: heading toward the north-west
    # water velocity (-3, 2) at 2.6 m/s; the vehicle is swept east but holds that heading
    veh = _vehicle(heading=math.pi / 2, speed=2.6)
    headings = _fly(veh, 3000, math.pi / 2, 2.0, 3.0, 0.0)
    settled = headings[-1000:]
    assert np.ptp(settled) < 1e-6
    assert settled[-1] == pytest.approx(math.atan2(2.0, -3.0), abs=1e-6)


def test_through_the_water_the_command_is_the_heading():
    assert guidance(0.3, 1.4, 1.0, 0.0, THROUGH_WATER, 0.0) == (0.3, 1.4)
    assert guidance(0.3, 4.0, 1.0, 0.0, THROUGH_WATER, 0.0) == (0.3, 2.6)


def test_wrap_pi():
    assert wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_pi(-math.pi) == pytest.approx(-math.pi)
