"""REMUS-like vehicle: body heading and speed through the water, and the guidance that drives them.

State array ``veh``: ``x``, ``y`` (m), the body heading ``HEADING`` (math angle, rad,
counter-clockwise from east) and the speed through the water ``WATER_SPEED`` (m/s).
The water velocity is ``WATER_SPEED (cos HEADING, sin HEADING)``; the ground velocity
is the water velocity plus the true local current.  Per step of ``dt``:

- speed: ``s += (min(cmd, max) - s) (1 - exp(-dt / tau))`` (first order, never above
  the maximum speed);
- heading: turns at ``gain * error``, limited to the guidance's turn rate (never above
  the vehicle's hard maximum).

:func:`guidance` turns the controller's command into a heading and water-speed
command.  Over the ground (``over_ground``), the command is a course and a speed over
the ground: the water velocity that realises it is ``w = v (cos c, sin c) - f`` with
``f`` the current the ADCP measures, so the vehicle heads into the current (crabs).
When ``|w|`` exceeds the maximum speed the command cannot be met: the vehicle keeps the
heading of ``w`` and runs at its maximum speed (the current then pushes it off its
course; it does not spin).  Through the water, the command is the heading and speed
themselves.
"""

import math

import numba

X, Y, HEADING, WATER_SPEED = 0, 1, 2, 3
N_STATE = 4


@numba.njit(cache=True, inline="always")
def wrap_pi(a):
    """Angle ``a`` (rad) wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True)
def guidance(command, speed, flow_e, flow_n, max_speed, over_ground, heading):
    """``(heading_cmd_rad, water_speed_cmd_mps)`` realising the controller's command.

    ``command`` (rad) and ``speed`` (m/s): a course and speed over the ground when
    ``over_ground``, else a heading and speed through the water; ``flow_e``,
    ``flow_n``: the measured current (m/s); ``heading``: the body heading, kept when
    the required water velocity is exactly zero.
    """
    if not over_ground:
        return command, min(max(speed, 0.0), max_speed)
    we = speed * math.cos(command) - flow_e
    wn = speed * math.sin(command) - flow_n
    w = math.hypot(we, wn)
    if w == 0.0:
        return heading, 0.0
    return math.atan2(wn, we), min(w, max_speed)


@numba.njit(cache=True)
def vehicle_step(veh, heading_cmd, speed_cmd, current_e, current_n, dt, tau_s, max_speed,
                 max_rate_radps, gain_ps):
    """Advance ``veh`` by ``dt`` toward the commanded heading (rad) and water speed (m/s)."""
    target = min(max(speed_cmd, 0.0), max_speed)
    veh[WATER_SPEED] += (target - veh[WATER_SPEED]) * (1.0 - math.exp(-dt / tau_s))
    rate = gain_ps * wrap_pi(heading_cmd - veh[HEADING])
    rate = min(max(rate, -max_rate_radps), max_rate_radps)
    veh[HEADING] = wrap_pi(veh[HEADING] + rate * dt)
    veh[X] += (veh[WATER_SPEED] * math.cos(veh[HEADING]) + current_e) * dt
    veh[Y] += (veh[WATER_SPEED] * math.sin(veh[HEADING]) + current_n) * dt
