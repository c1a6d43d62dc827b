"""REMUS-like vehicle dynamics: first-order speed, rate-limited heading, drift with the current.

State array ``veh``: ``x``, ``y`` (m); the controlled direction ``psi`` (math angle,
rad, counter-clockwise from east) and controlled speed (m/s); the resulting body
heading ``HEADING`` and speed through the water ``WATER_SPEED``.  Per step:
``speed += (min(cmd, max) - speed) (1 - exp(-dt / tau))``; ``psi`` turns at
``gain * error`` limited to the maximum turn rate.

Two speed references (``speed_over_ground``):

- water (the default): ``psi``/speed are the heading and speed through the water;
  ground velocity = water velocity + local current;
- ground: ``psi``/speed are course and speed over the ground (a DVL-aided
  guidance loop); the water velocity is ground velocity - current, and when that
  would exceed the maximum speed the vehicle gives way along its course.
"""

import math

import numba

X, Y, PSI, SPEED, HEADING, WATER_SPEED = 0, 1, 2, 3, 4, 5
N_STATE = 6


@numba.njit(cache=True, inline="always")
def wrap_pi(a):
    """Angle ``a`` (rad) wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True)
def vehicle_step(veh, psi_cmd, speed_cmd, current_e, current_n, dt, tau_s, max_speed,
                 max_rate_radps, gain_ps, over_ground):
    """Advance ``veh`` by ``dt`` toward the commanded direction (rad) and speed (m/s)."""
    target = min(max(speed_cmd, 0.0), max_speed)
    veh[SPEED] += (target - veh[SPEED]) * (1.0 - math.exp(-dt / tau_s))
    rate = gain_ps * wrap_pi(psi_cmd - veh[PSI])
    rate = min(max(rate, -max_rate_radps), max_rate_radps)
    veh[PSI] = wrap_pi(veh[PSI] + rate * dt)
    cx = math.cos(veh[PSI])
    cy = math.sin(veh[PSI])
    if over_ground:
        ge, gn = _ground_velocity(veh[SPEED], cx, cy, current_e, current_n, max_speed)
        we = ge - current_e
        wn = gn - current_n
    else:
        we = veh[SPEED] * cx
        wn = veh[SPEED] * cy
        ge = we + current_e
        gn = wn + current_n
    veh[HEADING] = math.atan2(wn, we) if we != 0.0 or wn != 0.0 else veh[PSI]
    veh[WATER_SPEED] = math.hypot(we, wn)
    veh[X] += ge * dt
    veh[Y] += gn * dt


@numba.njit(cache=True)
def _ground_velocity(speed, cx, cy, ce, cn, max_speed):
    """Ground velocity ``g (cx, cy)`` with ``g <= speed`` and ``|g (cx, cy) - c| <= max_speed``."""
    along = cx * ce + cy * cn
    disc = max_speed * max_speed - (ce * ce + cn * cn) + along * along
    if disc < 0.0:  # the current is stronger than the vehicle across its course
        return ce + max_speed * cx, cn + max_speed * cy
    root = math.sqrt(disc)
    g = min(max(speed, along - root), along + root)
    return g * cx, g * cy
