"""REMUS-like vehicle dynamics: first-order speed, rate-limited heading, drift with the current.

State array ``veh``: ``x``, ``y`` (m), heading ``psi`` (math angle, rad,
counter-clockwise from east) and speed through the water (m/s).  Per step:
``speed += (min(cmd, max) - speed) (1 - exp(-dt / tau))``; the heading turns at
``gain * error`` limited to the maximum turn rate; the ground velocity is the
water-relative velocity plus the local current.
"""

import math

import numba

X, Y, PSI, SPEED = 0, 1, 2, 3
N_STATE = 4


@numba.njit(cache=True, inline="always")
def wrap_pi(a):
    """Angle ``a`` (rad) wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True)
def vehicle_step(veh, psi_cmd, speed_cmd, current_e, current_n, dt, tau_s, max_speed,
                 max_rate_radps, gain_ps):
    """Advance ``veh`` by ``dt`` toward the commanded heading (rad) and speed (m/s)."""
    target = min(max(speed_cmd, 0.0), max_speed)
    veh[SPEED] += (target - veh[SPEED]) * (1.0 - math.exp(-dt / tau_s))
    rate = gain_ps * wrap_pi(psi_cmd - veh[PSI])
    rate = min(max(rate, -max_rate_radps), max_rate_radps)
    veh[PSI] = wrap_pi(veh[PSI] + rate * dt)
    veh[X] += (veh[SPEED] * math.cos(veh[PSI]) + current_e) * dt
    veh[Y] += (veh[SPEED] * math.sin(veh[PSI]) + current_n) * dt
