"""SIZ_M kernel and parameters against hand-computed cases."""

import math

import numba
import numpy as np
import pytest

from cptlogs.errors import ReplayError
from cptlogs.replay.siz import SizParams, siz_evaluate


def evaluate(xy, k=None, flow=(1.0, 0.0), eps=4.0, n_dec=3, n_m=6, n_ini=3, upflow=False):
    pts = np.asarray(xy, dtype=float)
    k = len(pts) - 1 if k is None else k
    return siz_evaluate(pts[:, 0].copy(), pts[:, 1].copy(), k, flow[0], flow[1],
                        eps, n_dec, n_m, n_ini, upflow)


def test_east_flow_box_is_earth_box_and_mean_estimate():
    declared, r, ex, ey, x0, x1, y0, y1 = evaluate([(0, 0), (1, 0), (2, 1)], eps=3.0)
    assert declared
    assert r == pytest.approx(math.hypot(2, 1))
    assert (ex, ey) == pytest.approx((1.0, 1 / 3))
    assert (x0, x1, y0, y1) == pytest.approx((0, 2, 0, 1))


def test_r_equal_to_eps_declares_and_just_above_does_not():
    pts = [(0, 0), (3, 4), (3, 0)]  # box 3 x 4 m: R = 5 exactly
    assert evaluate(pts, eps=5.0)[0]
    assert evaluate(pts, eps=5.0)[1] == 5.0
    assert not evaluate(pts, eps=float(np.nextafter(5.0, 0.0)))[0]


def test_fewer_than_n_ini_kept_is_not_evaluated():
    result = evaluate([(0, 0), (0.1, 0)], n_ini=3)
    assert result[0] is False
    assert all(math.isnan(v) for v in result[1:])
    assert evaluate([(0, 0), (0.1, 0)], n_ini=2)[0]


def test_n_dec_larger_than_kept_uses_all_kept():
    declared, r, ex, ey, *_ = evaluate([(0, 0), (2, 0)], n_dec=3, n_ini=2)
    assert declared and r == 2.0 and (ex, ey) == (1.0, 0.0)


def test_n_m_drops_the_oldest():
    # LCDP 0 is far up-flow; with n_m=3 at k=3 it is no longer kept.
    pts = [(-100, 0), (0, 0), (1, 0), (2, 0)]
    declared, r, ex, *_ = evaluate(pts, n_m=3, n_dec=3)
    assert declared and r == 2.0 and ex == 1.0
    declared, r, ex, *_ = evaluate(pts, n_m=4, n_dec=3)
    assert not declared and r == 101.0 and ex == pytest.approx(-99 / 3)


def test_only_indices_up_to_k_are_used():
    pts = [(0, 0), (1, 0), (2, 0), (-50, 0)]
    declared, r, *_ = evaluate(pts, k=2)
    assert declared and r == 2.0


def test_flow_turning_90_degrees_changes_the_most_upflow_points():
    pts = [(0, 10), (1, 10), (10, 0), (10, 1)]
    east = evaluate(pts, flow=(1.0, 0.0), n_dec=2, upflow=False)
    assert east[0] and east[1] == pytest.approx(1.0)
    assert east[2:4] == pytest.approx((0.5, 10.0))
    assert east[4:] == pytest.approx((0, 1, 10, 10))
    # Flow toward north: x_flow = y (downstream), y_flow = -x (to the left, west).
    north = evaluate(pts, flow=(0.0, 0.7), n_dec=2, upflow=False)
    assert north[0] and north[1] == pytest.approx(1.0)
    assert north[2:4] == pytest.approx((10.0, 0.5))
    assert north[4:] == pytest.approx((0, 1, -10, -10))


def test_upflow_estimate_is_the_smallest_x_flow():
    pts = [(5, 0), (3, 1), (4, -1)]
    assert evaluate(pts, upflow=True)[2:4] == (3.0, 1.0)
    assert evaluate(pts, upflow=False)[2:4] == pytest.approx((4.0, 0.0))
    # Against the flow (toward west) the most up-flow point is the largest x.
    assert evaluate(pts, flow=(-0.3, 0.0), upflow=True)[2:4] == (5.0, 0.0)


def test_diagonal_flow_frame():
    s = math.sqrt(0.5)
    declared, r, ex, ey, x0, x1, y0, y1 = evaluate(
        [(0, 0), (1, 1), (1, -1)], flow=(s, s), n_dec=2, upflow=True)
    # x_flow = (x + y) / sqrt(2): 0, sqrt(2), 0; y_flow = (y - x) / sqrt(2): 0, 0, -sqrt(2)
    assert (ex, ey) == (0.0, 0.0)
    assert (x0, x1) == pytest.approx((0, 0), abs=1e-12)
    assert (y0, y1) == pytest.approx((-math.sqrt(2), 0))
    assert r == pytest.approx(math.sqrt(2)) and declared


def test_ties_in_x_flow_keep_the_older_lcdp_first():
    assert evaluate([(0, 1), (0, 2), (5, 0)], upflow=True, n_dec=1, n_ini=1)[2:4] == (0.0, 1.0)


def test_flow_speed_does_not_matter():
    pts = [(0, 0), (1, 2), (3, 1), (2, 2)]
    assert evaluate(pts, flow=(0.2, 0.1)) == pytest.approx(evaluate(pts, flow=(2.0, 1.0)))


@pytest.mark.parametrize("flow", [(0.0, 0.0), (np.nan, 0.0), (np.inf, 1.0)])
def test_zero_or_invalid_flow_does_not_declare(flow):
    result = evaluate([(0, 0), (0, 0), (0, 0)], flow=flow)
    assert result[0] is False and all(math.isnan(v) for v in result[1:])


@numba.njit
def _first_declaration(x, y, fe, fn):
    for k in range(len(x)):
        if siz_evaluate(x, y, k, fe, fn, 4.0, 3, 6, 3, False)[0]:
            return k
    return -1


def test_callable_from_other_njit_code():
    # k=3: most up-flow 0, 1, 50 (R=50); k=4: 0, 1, 2 (R=2) declares.
    x = np.array([0.0, 50.0, 100.0, 1.0, 2.0, 1.5])
    y = np.zeros(6)
    assert _first_declaration(x, y, 1.0, 0.0) == 4


def test_params_defaults_are_table_ii():
    p = SizParams()
    assert (p.eps_m, p.n_dec, p.n_m, p.n_ini, p.estimate, p.upflow) == (4.0, 3, 6, 3, "mean", False)
    assert SizParams(estimate="upflow").upflow


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"eps_m": 0.0}, r"eps_m .* got 0\.0"),
    ({"eps_m": -1.0}, r"eps_m .* got -1\.0"),
    ({"eps_m": float("nan")}, "eps_m .* got nan"),
    ({"n_dec": 0}, "n_dec must be a positive integer, got 0"),
    ({"n_m": 2.5}, "n_m must be a positive integer, got 2.5"),
    ({"n_ini": True}, "n_ini must be a positive integer, got True"),
    ({"n_dec": 7}, r"n_dec \(7\) must not exceed n_m \(6\)"),
    ({"n_ini": 4, "n_m": 3, "n_dec": 3}, r"n_ini \(4\) must not exceed n_m \(3\)"),
    ({"estimate": "median"}, "estimate must be one of mean, upflow, got 'median'"),
])
def test_params_validation(kwargs, match):
    with pytest.raises(ReplayError, match=match):
        SizParams(**kwargs)


@pytest.mark.parametrize("phi_deg", [0.0, 37.0, 90.0, 180.0, 251.0, 300.0])
def test_flow_frame_is_the_transpose_of_eq_4_with_the_from_direction(phi_deg):
    # docs/algorithm.md: with f_dir the direction the flow comes from, f_dir + 180 deg
    # is the math angle phi it goes toward, and (x_flow, y_flow) = R(phi)^T (x, y).
    phi = math.radians(phi_deg)
    rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    pts = np.array([(3.0, -1.0), (0.5, 2.0), (-2.0, 0.25)])
    flow = rot.T @ pts.T
    out = evaluate(pts, flow=(0.6 * math.cos(phi), 0.6 * math.sin(phi)), eps=100.0)
    assert out[4:] == pytest.approx((flow[0].min(), flow[0].max(), flow[1].min(),
                                     flow[1].max()))
    up = pts[np.argmin(flow[0])]
    assert evaluate(pts, flow=(math.cos(phi), math.sin(phi)), upflow=True)[2:4] == \
        pytest.approx(tuple(up))


def test_params_accept_numpy_scalars():
    p = SizParams(eps_m=np.float64(2.0), n_dec=np.int64(2), n_m=np.int64(4), n_ini=np.int64(2))
    assert (p.eps_m, p.n_dec) == (2.0, 2)


def hostile_lcdps(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """LCDP positions and flows mixing ordinary values with ties, huge, tiny, zero,
    NaN and infinite ones."""
    special = np.array([0.0, -0.0, 1e-310, 1e300, -1e300, np.inf, -np.inf, np.nan, 2.5])

    def column(scale):
        values = rng.normal(0.0, scale, n)
        odd = rng.random(n) < 0.05
        values[odd] = rng.choice(special, odd.sum())
        ties = rng.random(n) < 0.1
        values[ties] = np.round(values[ties])
        return values

    return column(10.0), column(10.0), column(1.0), column(1.0)


@pytest.mark.parametrize("upflow", [False, True])
@pytest.mark.parametrize(("n_dec", "n_m", "n_ini"), [(3, 6, 3), (1, 1, 0), (8, 5, 2),
                                                     (20, 40, 1)])
def test_the_interpreted_kernel_gives_the_compiled_numbers_bit_for_bit(n_dec, n_m, n_ini,
                                                                       upflow):
    # a short replay runs evaluate_all's own source in the interpreter (cptlogs.jit.tiered):
    # every output must be the compiled one to the last bit, the sign of zero included (a
    # NaN's sign and payload carry no meaning: inf - inf gives either)
    from cptlogs.jit.tiered import interpreted
    from cptlogs.replay.siz import evaluate_all

    args = (*hostile_lcdps(np.random.default_rng(n_dec * 100 + n_m), 3000), 4.0, n_dec, n_m,
            n_ini, upflow)
    compiled = evaluate_all(*args)
    with np.errstate(all="ignore"):  # numpy's scalars warn where compiled code is silent
        slow = interpreted(evaluate_all)(*args)
    assert compiled[0].any() and not compiled[0].all()  # the inputs reach both outcomes
    for a, b in zip(compiled, slow, strict=True):
        assert a.dtype == b.dtype and a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
        if a.dtype.kind == "f":
            numbers = ~np.isnan(a)
            assert np.array_equal(np.signbit(a[numbers]), np.signbit(b[numbers]))


@pytest.mark.parametrize(("lam_s", "n_lcdps"), [(5.0, 7), (0.2, 42)])
def test_a_declare_is_the_same_interpreted_and_compiled(tmp_path, monkeypatch, lam_s, n_lcdps):
    # the whole replay of the duck sample (7 LCDPs at lam 5 s, 42 at 0.2 s), its
    # kernel run by each tier in turn (which tier Tiered picks is tested in test_tiered.py)
    from pathlib import Path

    from cptlogs.dataset import Mission
    from cptlogs.ingest.pipeline import ingest
    from cptlogs.jit.tiered import interpreted
    from cptlogs.replay import siz
    from cptlogs.replay.declare import declare

    sample = Path(__file__).resolve().parents[3] / "data_samples" / "duck_mission.mcap"
    ingest([sample], tmp_path / "duck")
    mission = Mission.open(tmp_path / "duck")
    tiers = {"compiled": siz.evaluate_all, "interpreted": interpreted(siz.evaluate_all)}
    runs = {}
    for name, kernel in tiers.items():
        monkeypatch.setattr(siz, "EVALUATE_ALL", lambda work, *args, k=kernel: k(*args))
        with np.errstate(all="ignore"):
            runs[name] = declare(mission, params=SizParams(lam_s=lam_s))
    compiled, slow = runs["compiled"].replayed.columns, runs["interpreted"].replayed.columns
    assert len(compiled["declared"]) == n_lcdps and compiled.keys() == slow.keys()
    assert compiled.pop("box_members") == slow.pop("box_members")
    for name, values in compiled.items():
        assert np.array_equal(values, slow[name], equal_nan=values.dtype.kind == "f"), name
    assert (runs["compiled"].x_m, runs["compiled"].t_s) == (runs["interpreted"].x_m,
                                                            runs["interpreted"].t_s)
