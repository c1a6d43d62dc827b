"""The controller, step by step on hand-made inputs, with the declarer fed as the kernel
feeds it: modes, headings, LCDP timing, SIZ_M."""

import math

import numpy as np
import pytest

from cptlogs.replay.dispatch import online_step
from cptlogs.sim import behaviours as b
from cptlogs.sim.kernel import step_ns
from cptlogs.sim.params import SimParams
from cptlogs.sim.vehicle import wrap_pi

UP = math.pi  # flow toward +x (east): up-flow is west
NORTH = math.pi / 2


def same_angle(a, b):
    return abs(wrap_pi(a - b)) < 1e-9


class Controller:
    """A controller fed by hand; flow (1, 0) m/s unless told otherwise."""

    def __init__(self, observe=False, **changes):
        self.params = SimParams(lam_s=0.05, **changes)  # lam = 5 steps
        self.q = b.control_params(self.params, observe)
        self.states = b.control_init(self.q, self.params.start_x_m, self.params.start_y_m)
        self.method, dparams = self.params.declarer_spec()
        self.dq = self.method.online_vector(dparams)
        self.declarer = self.method.online_init(dparams, 1000, step_ns(self.params))

    def step(self, k, hit, x=50.0, y=0.0, psi=NORTH, fe=1.0, fn=0.0):
        declared = online_step(self.method.online_id, self.declarer, self.dq,
                               np.int64(k * step_ns(self.params)), hit, 1.0 if hit else 0.0,
                               x, y, fe, fn)
        return b.control(self.states, self.q, k, hit, x, y, fe, fn, psi, declared)

    @property
    def lcdp(self):
        """The declarer's evaluations so far (``Method.online_table``)."""
        return self.method.online_table(self.declarer)

    @property
    def declared(self):
        return int(self.declarer.n[1])

    @property
    def state(self):
        """The controller's state record (a view: it follows every step)."""
        return self.states[0]

    @property
    def mode(self):
        return b.MODE_NAMES[int(self.state["mode"])]

    @property
    def n_lcdps(self):
        return int(self.declarer.n[0])


def test_find_plume_first_leg_goes_north_across_the_flow():
    ctl = Controller()  # speeds and headings over the ground: the course itself
    psi, speed = ctl.step(0, False, x=80.0, y=-30.0, psi=NORTH)
    assert ctl.mode == "find" and speed == 2.0 and same_angle(psi, NORTH)


def test_find_plume_through_the_water_crabs_against_the_current():
    ctl = Controller(speed_over_ground=False)
    psi, speed = ctl.step(0, False, x=80.0, y=-30.0, psi=NORTH)
    assert ctl.mode == "find" and speed == 2.0
    # water velocity w = g (0, 1) - (1, 0) with |w| = 2: g = sqrt(3), heading atan2(sqrt 3, -1)
    assert same_angle(psi, math.atan2(math.sqrt(3.0), -1.0))


def test_track_in_then_track_out_offsets():
    ctl = Controller()
    psi, speed = ctl.step(0, True, psi=NORTH)  # crossing to the right of up-flow (north)
    assert ctl.mode == "track_in" and speed == 1.0
    offset_in = math.radians(ctl.params.track_in_offset_deg)
    assert same_angle(psi, UP - offset_in)  # keep crossing the same way
    psi, _ = ctl.step(1, False, psi=NORTH)
    assert ctl.mode == "track_out"
    offset_out = math.radians(ctl.params.track_out_offset_deg)
    assert same_angle(psi, UP + offset_out)  # steer back toward the plume


def test_lcdp_becomes_known_exactly_lam_after_the_last_hit():
    ctl = Controller()
    ctl.step(0, True, x=50.0, y=1.0)
    ctl.step(1, True, x=50.1, y=1.2)
    for k in range(2, 6):
        ctl.step(k, False, x=50.0 + k, y=0.0)
        assert ctl.n_lcdps == 0 and ctl.mode == "track_out"
    ctl.step(6, False, x=57.0, y=0.0, fe=0.9, fn=0.1)  # 6 - 1 = 5 steps = lam
    row = ctl.lcdp.iloc[0]
    assert ctl.n_lcdps == 1 and ctl.mode == "reacquire"
    assert (row.x_m, row.y_m, row.t_last_s, row.t_eval_s) == (50.1, 1.2, 0.01, 0.06)
    # the flow measured at the evaluation step
    assert (row.eval_east_mps, row.eval_north_mps) == (0.9, 0.1)


def test_a_hit_exactly_lam_later_still_ends_the_previous_lcdp():
    # the offline rule (cptlogs.replay.lcdp): a gap of lam or more makes an LCDP
    ctl = Controller()
    ctl.step(0, True)
    for k in range(1, 5):
        ctl.step(k, False)
    ctl.step(5, True, x=60.0)
    assert ctl.n_lcdps == 1 and ctl.mode == "track_in"


def _lcdp_at(ctl, k, x, y):
    ctl.step(k, True, x=x, y=y)
    for j in range(1, 6):
        ctl.step(k + j, False, x=x, y=y)
    return k + 6


def test_declaration_calls_siz_m_and_returns_to_the_start():
    ctl = Controller()
    k = _lcdp_at(ctl, 0, 20.0, 0.0)
    k = _lcdp_at(ctl, k, 21.0, 0.6)
    assert ctl.mode == "reacquire" and ctl.declared == 0  # 2 < n_ini = 3
    k = _lcdp_at(ctl, k, 22.0, -0.3)
    third = ctl.lcdp.iloc[2]
    assert ctl.mode == "declare" and bool(third.declared)
    # flow along +x: the box is 2 m by 0.9 m; the estimate is the mean of the three
    assert third.r_m == pytest.approx(math.hypot(2.0, 0.9))
    assert (third.est_x_m, third.est_y_m) == pytest.approx((21.0, 0.1))
    _, speed = ctl.step(k, True, x=22.0, y=0.0)  # hits no longer matter
    assert ctl.mode == "return" and speed == 2.0
    ctl.step(k + 1, False, x=80.5, y=-29.0)
    assert ctl.state["done"] == 1.0


def test_observe_mode_keeps_tracing_after_a_declaration():
    ctl = Controller(observe=True)
    k = 0
    for x, y in ((20.0, 0.0), (21.0, 0.6), (22.0, -0.3)):
        k = _lcdp_at(ctl, k, x, y)
    assert ctl.declared == 1 and ctl.mode == "reacquire"


def test_wide_lcdps_do_not_declare():
    ctl = Controller()
    k = 0
    for x, y in ((20.0, 0.0), (30.0, 5.0), (40.0, -5.0)):
        k = _lcdp_at(ctl, k, x, y)
    assert ctl.mode == "reacquire" and not ctl.lcdp["declared"][:3].any()


def test_reacquire_flies_the_first_leaf_up_flow_then_times_out_into_find():
    ctl = Controller(reacquire_timeout_s=1.0)
    k = _lcdp_at(ctl, 0, 50.0, 0.0)  # crossing north at the last hit: plume to the south
    tip = (ctl.state["gx"], ctl.state["gy"])
    angle = UP + math.radians(45.0)  # south-west: toward the plume side, 45 deg off up-flow
    leaf = ctl.params.d_leaf_m
    assert tip == pytest.approx((50.0 + leaf * math.cos(angle), leaf * math.sin(angle)))
    _, speed = ctl.step(k, False, x=50.0, y=0.0)
    assert ctl.mode == "reacquire" and speed == 1.4
    ctl.step(k + 100, False, x=45.0, y=0.0)
    assert ctl.mode == "find"
