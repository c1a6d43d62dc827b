"""The moth-inspired plume-tracing controller: Find, Maintain (Track-In/Out), Reacquire, Declare.

One call of :func:`control` per step turns the step's measurements (hit or not,
measured position, measured flow, own heading) into a heading and speed
command, following the paper's section II.A and the protocol of section III;
``docs/simulator.md`` gives the rules and the offsets chosen.  An LCDP becomes
known exactly ``lam`` after its hit, whether or not that step is itself a hit
(the offline rule of ``cptlogs.replay.lcdp``: a gap of ``lam`` or more).  The
declarer is not here: the kernel runs it on every sample
(:func:`cptlogs.replay.dispatch.online_step`, the method's one implementation) and tells
:func:`control` when it first declares.

State: a :data:`CONTROL_STATE` record.
"""

import math
from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np

from cptlogs.replay.lcdp import contact_lost
from cptlogs.sim.vehicle import wrap_pi


class Mode(IntEnum):
    """The controller's behaviour modes; the lower-case name is the ``behavior`` stream's."""

    FIND = 0
    TRACK_IN = 1
    TRACK_OUT = 2
    REACQUIRE = 3
    DECLARE = 4
    RETURN = 5


MODE_NAMES = tuple(mode.name.lower() for mode in Mode)
"""The names of :class:`Mode`, indexed by its value (the ``mode`` of a record)."""
FIND, TRACK_IN, TRACK_OUT, REACQUIRE, DECLARE, RETURN = (int(mode) for mode in Mode)

class ControlParams(NamedTuple):
    """The controller's parameters, as float64 (units in the names; counts and flags as numbers)."""

    find_speed_mps: float
    maintain_speed_mps: float
    reacquire_speed_mps: float
    return_speed_mps: float
    track_in_offset_rad: float
    track_out_offset_rad: float
    lam_steps: float
    d_leaf_m: float
    leaf_angle_rad: float
    subgoal_radius_m: float
    reacquire_timeout_steps: float
    leaves: float
    arrive_radius_m: float
    find_y_min_m: float
    find_y_max_m: float
    find_step_m: float
    x_min_m: float
    x_max_m: float
    start_x_m: float
    start_y_m: float
    observe: float
    speed_over_ground: float



CONTROL_STATE = np.dtype([(name, np.float64) for name in (
    "mode", "k_last", "hit_x", "hit_y", "side_in", "side_hit", "cx", "cy", "up", "leaf", "gx",
    "gy", "ox", "oy", "k_mode", "find_dir", "find_x", "find_step_dir", "done")])
"""The controller's state, a one-row structured array of float64 (:func:`control_init`):
the mode; the last hit's step and measured position; the crossing sides at entry and at
the last hit (+1 left of up-flow, -1 right); the cloverleaf centre, up-flow direction
(rad) and sub-goal index; the current goal and the origin of its leg; the step the mode
began; the Find-Plume sweep (direction across, current x, step direction along); the
done flag."""


def control_params(params, observe: bool) -> ControlParams:
    """The controller's parameters from ``params`` (:class:`cptlogs.sim.params.SimParams`)."""
    p = params
    values = {
        "find_speed_mps": p.find_speed_mps, "maintain_speed_mps": p.maintain_speed_mps,
        "reacquire_speed_mps": p.reacquire_speed_mps, "return_speed_mps": p.return_speed_mps,
        "track_in_offset_rad": math.radians(p.track_in_offset_deg),
        "track_out_offset_rad": math.radians(p.track_out_offset_deg),
        "lam_steps": p.lam_steps, "d_leaf_m": p.d_leaf_m,
        "leaf_angle_rad": math.radians(p.leaf_angle_deg), "subgoal_radius_m": p.subgoal_radius_m,
        "reacquire_timeout_steps": round(p.reacquire_timeout_s / p.dt_s), "leaves": p.leaves,
        "arrive_radius_m": p.arrive_radius_m, "find_y_min_m": p.find_y_min_m,
        "find_y_max_m": p.find_y_max_m, "find_step_m": p.find_step_m, "x_min_m": p.x_min_m,
        "x_max_m": p.x_max_m, "start_x_m": p.start_x_m, "start_y_m": p.start_y_m,
        "observe": float(observe),
        "speed_over_ground": float(p.speed_over_ground),
    }
    return ControlParams(**{name: float(values[name]) for name in ControlParams._fields})


@numba.njit(cache=True)
def control_init(q, x, y):
    """The controller state at the start: Find-Plume, first leg toward the farther edge."""
    state = np.zeros(1, dtype=CONTROL_STATE)
    c = state[0]
    c.mode = FIND
    c.k_last = -1.0
    c.side_in = 1.0
    c.side_hit = 1.0
    _start_find(c, q, x, y, 0)
    c.find_step_dir = -1.0
    return state


@numba.njit(cache=True)
def _start_find(c, q, x, y, k):
    c.mode = FIND
    c.k_mode = k
    c.find_x = x
    middle = 0.5 * (q.find_y_min_m + q.find_y_max_m)
    c.find_dir = 1.0 if y < middle else -1.0
    c.ox = x
    c.oy = y
    c.gx = x
    c.gy = q.find_y_max_m if c.find_dir > 0 else q.find_y_min_m


@numba.njit(cache=True)
def _next_find_leg(c, q):
    step = c.find_step_dir * q.find_step_m
    if not q.x_min_m <= c.find_x + step <= q.x_max_m:
        c.find_step_dir = -c.find_step_dir
        step = -step
    c.ox = c.gx
    c.oy = c.gy
    c.find_x += step
    c.find_dir = -c.find_dir
    c.gx = c.find_x
    c.gy = q.find_y_max_m if c.find_dir > 0 else q.find_y_min_m


@numba.njit(cache=True)
def _leaf_goal(c, q):
    """Set the goal of cloverleaf sub-goal ``c.leaf``: even = a leaf tip, odd = the centre."""
    leaf = int(c.leaf) % (2 * int(q.leaves))
    if leaf % 2 == 1:
        c.gx = c.cx
        c.gy = c.cy
        return
    toward = -c.side_hit  # the side of the plume when it was lost
    a = q.leaf_angle_rad
    tip = leaf // 2
    if tip == 0:
        angle = c.up + toward * a
    elif tip == 1:
        angle = c.up - toward * a
    elif tip == 2:
        angle = c.up + math.pi - toward * a
    else:
        angle = c.up + math.pi + toward * a
    c.gx = c.cx + q.d_leaf_m * math.cos(angle)
    c.gy = c.cy + q.d_leaf_m * math.sin(angle)


@numba.njit(cache=True)
def _goal_reached(c, x, y, radius):
    """Within ``radius`` of the goal, or past it along the leg from the origin."""
    gx = c.gx
    gy = c.gy
    if math.hypot(x - gx, y - gy) <= radius:
        return True
    return (x - gx) * (gx - c.ox) + (y - gy) * (gy - c.oy) > 0.0


@numba.njit(cache=True)
def _advance_leaf(c, q):
    c.ox = c.gx
    c.oy = c.gy
    c.leaf += 1.0
    _leaf_goal(c, q)


@numba.njit(cache=True)
def control(state, q, k, hit, x, y, fe, fn, psi, declared):
    """One controller step at step ``k``; returns ``(direction_cmd_rad, speed_cmd_mps)``.

    The command is a course and speed over the ground when ``speed_over_ground``, else
    a heading and speed through the water (:func:`cptlogs.sim.vehicle.guidance` realises it).
    ``hit``: this step's fluorometer sample is above the threshold; ``x``, ``y``:
    measured position; ``fe``, ``fn``: measured flow; ``psi``: own body heading (math
    rad; it lies on the same side of up-flow as the course, see ``docs/simulator.md``);
    ``declared``: the declarer declared for the first time at this step (the vehicle
    then heads home, unless ``observe``).  Updates the mode in ``c.mode`` and sets
    ``c.done`` when the run ends.
    """
    c = state[0]
    up = math.atan2(-fn, -fe)
    mode = int(c.mode)
    if mode == DECLARE:
        mode = RETURN
        c.mode = RETURN
    if declared and q.observe < 0.5 and mode != RETURN:
        c.mode = DECLARE
        return _track_to(q, x, y, q.start_x_m, q.start_y_m, q.return_speed_mps, fe, fn)
    if mode in (TRACK_IN, TRACK_OUT) and contact_lost(k - c.k_last, q.lam_steps):
        mode = REACQUIRE
        c.mode = REACQUIRE
        c.k_mode = k
        c.cx = c.hit_x
        c.cy = c.hit_y
        c.up = up
        c.leaf = 0.0
        c.ox = x
        c.oy = y
        _leaf_goal(c, q)
    if mode != RETURN and hit:
        cross = 1.0 if math.sin(wrap_pi(psi - up)) >= 0.0 else -1.0
        if mode != TRACK_IN:
            c.side_in = cross
        c.side_hit = cross
        c.k_last = k
        c.hit_x = x
        c.hit_y = y
        c.mode = TRACK_IN
        return up + c.side_in * q.track_in_offset_rad, q.maintain_speed_mps
    if mode in (TRACK_IN, TRACK_OUT):
        c.mode = TRACK_OUT
        return up - c.side_hit * q.track_out_offset_rad, q.maintain_speed_mps
    if mode == REACQUIRE:
        if k - c.k_mode >= q.reacquire_timeout_steps:
            _start_find(c, q, x, y, k)
            c.find_step_dir = 1.0  # the source is up-flow of any plume seen: sweep down-flow
            return _track_to(q, x, y, c.gx, c.gy, q.find_speed_mps, fe, fn)
        for _ in range(8):
            if not _goal_reached(c, x, y, q.subgoal_radius_m):
                break
            _advance_leaf(c, q)
        return _toward(x, y, c.gx, c.gy, q.reacquire_speed_mps)
    if mode == FIND:
        if _goal_reached(c, x, y, q.subgoal_radius_m):
            _next_find_leg(c, q)
        return _track_to(q, x, y, c.gx, c.gy, q.find_speed_mps, fe, fn)
    if math.hypot(x - q.start_x_m, y - q.start_y_m) <= q.arrive_radius_m:
        c.done = 1.0
    return _track_to(q, x, y, q.start_x_m, q.start_y_m, q.return_speed_mps, fe, fn)


@numba.njit(cache=True)
def _toward(x, y, gx, gy, speed):
    """Equation (3): heading straight at the goal ``atan2(gy - y, gx - x)``, at ``speed``."""
    return math.atan2(gy - y, gx - x), speed


@numba.njit(cache=True)
def _track_to(q, x, y, gx, gy, speed, fe, fn):
    """Heading whose ground track points at the goal, compensating the measured current.

    Water velocity ``w = g d - f`` with ``|w| = speed`` (``d`` unit vector to the goal,
    ``f`` measured flow); when the current is too strong, or when speeds are over the
    ground anyway, equation (3).
    """
    dist = math.hypot(gx - x, gy - y)
    if dist == 0.0 or q.speed_over_ground > 0.5:
        return _toward(x, y, gx, gy, speed)
    dx = (gx - x) / dist
    dy = (gy - y) / dist
    along = dx * fe + dy * fn
    disc = speed * speed - (fe * fe + fn * fn) + along * along
    if disc < 0.0:
        return _toward(x, y, gx, gy, speed)
    g = along + math.sqrt(disc)
    if g <= 0.0:
        return _toward(x, y, gx, gy, speed)
    return math.atan2(g * dy - fn, g * dx - fe), speed
