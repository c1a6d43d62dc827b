"""The flow grid: boundary interpolation, the explicit update, bilinear velocity, Fig. 5(a) span."""

import numpy as np
import pytest

from cptlogs.sim.flowfield import (
    flow_at_point,
    interior_step,
    set_boundary,
    velocities,
    velocity_at,
)
from cptlogs.sim.params import SimParams


def test_boundary_is_mean_plus_corners_linear_along_edges():
    n = 5
    u = np.zeros((n, n))
    v = np.zeros((n, n))
    noise = np.zeros((8, 2))
    noise[[0, 2, 4, 6], 0] = [0.4, 0.8, -0.4, 0.0]  # u at (x0,y0), (x1,y0), (x0,y1), (x1,y1)
    noise[[1, 3, 5, 7], 0] = [0.1, 0.1, 0.1, 0.1]
    set_boundary(u, v, 1.0, 0.0, noise)
    assert u[0, 0] == pytest.approx(1.4) and u[4, 0] == pytest.approx(1.8)
    assert u[2, 0] == pytest.approx(1.6)  # half way along the south edge
    assert u[0, 2] == pytest.approx(1.0)  # half way along the west edge: (0.4 - 0.4) / 2
    assert u[4, 1] == pytest.approx(1.0 + 0.75 * 0.8)
    assert np.allclose(v[[0, -1], :], 0.1) and np.allclose(v[:, [0, -1]], 0.1)
    assert u[2, 2] == 0.0  # interior untouched


def test_uniform_field_is_steady():
    n = 6
    u = np.full((n, n), 1.0)
    v = np.full((n, n), -0.2)
    un, vn = u.copy(), v.copy()
    interior_step(u, v, un, vn, 0.01, 5.0, 5.0, 5.0)
    assert np.array_equal(un, u) and np.array_equal(vn, v)


def test_interior_step_on_a_hand_computed_field():
    # u = 1 + 0.1 x, v = 0.05 y (x, y in metres, node spacing 5 m): at node (2, 2),
    # x = y = 10: du/dt = -(u du/dx + v du/dy) = -(2 * 0.1) = -0.2; the Laplacian of a
    # linear field vanishes.  dv/dt = -(v dv/dy) = -(0.5 * 0.05) = -0.025.
    n, h, dt = 5, 5.0, 0.01
    xs = np.arange(n) * h
    u = 1.0 + 0.1 * xs[:, None] + 0 * xs[None, :]
    v = 0.05 * xs[None, :] + 0 * xs[:, None]
    un, vn = u.copy(), v.copy()
    interior_step(u, v, un, vn, dt, 5.0, h, h)
    assert un[2, 2] == pytest.approx(u[2, 2] - 0.2 * dt)
    assert vn[2, 2] == pytest.approx(v[2, 2] - 0.025 * dt)


def test_diffusion_term():
    # u = x^2 / 2: Laplacian 1, advection u du/dx with v = 0; at x = 10: u = 50, du/dx = 10.
    n, h, dt, half_k = 5, 5.0, 0.001, 5.0
    xs = np.arange(n) * h
    u = (xs[:, None] ** 2 / 2) + 0 * xs[None, :]
    v = np.zeros((n, n))
    un, vn = u.copy(), v.copy()
    interior_step(u, v, un, vn, dt, half_k, h, h)
    assert un[2, 2] == pytest.approx(u[2, 2] + dt * (-50.0 * 10.0 + half_k * 1.0))


def test_interior_step_is_the_node_by_node_update_bit_for_bit():
    """The flat loop gives every interior node the bits of the update written out in plain
    Python, node by node; the south and north edges (rows 0 and n - 1) stay untouched."""
    rng = np.random.default_rng(4)
    n, dt, half_k, dx, dy = 7, 0.01, 5.0, 5.0, 4.0
    u, v = rng.normal(1.0, 0.5, (n, n)), rng.normal(0.0, 0.5, (n, n))
    un, vn = np.full((n, n), 9.0), np.full((n, n), 9.0)
    interior_step(u, v, un, vn, dt, half_k, dx, dy)
    ax, ay, lx, ly = 1.0 / (2.0 * dx), 1.0 / (2.0 * dy), half_k / dx**2, half_k / dy**2
    for i in range(1, n - 1):
        for j in range(1, n - 1):
            uc, vc = u[i, j], v[i, j]
            for f, got in ((u, un), (v, vn)):
                e, w, no, so, c = f[i + 1, j], f[i - 1, j], f[i, j + 1], f[i, j - 1], f[i, j]
                d = -(uc * (e - w) * ax + vc * (no - so) * ay)
                d += lx * (e - 2.0 * c + w)
                d += ly * (no - 2.0 * c + so)
                assert got[i, j] == c + dt * d
    assert (un[[0, -1], :] == 9.0).all() and (vn[[0, -1], :] == 9.0).all()


def test_bilinear_velocity_is_exact_on_bilinear_fields_and_clamps():
    n, h = 5, 5.0
    xs = np.arange(n) * h
    u = xs[:, None] + 2 * xs[None, :] + 0.01 * xs[:, None] * xs[None, :]
    v = -u
    e, nn = velocity_at(u, v, 7.5, 12.0, 0.0, 0.0, h, h)
    assert e == pytest.approx(7.5 + 24.0 + 0.01 * 90.0) and nn == pytest.approx(-e)
    assert velocity_at(u, v, -3.0, 50.0, 0.0, 0.0, h, h)[0] == pytest.approx(u[0, -1])


def _bilinear(u, v, x, y, x0, y0, h):
    """The bilinear velocity, written out in plain Python (floats are IEEE doubles here too)."""
    n = u.shape[0]
    fx = min(max((x - x0) / h, 0.0), n - 1.0)
    fy = min(max((y - y0) / h, 0.0), n - 1.0)
    i, j = min(int(fx), n - 2), min(int(fy), n - 2)
    a, b = fx - i, fy - j
    w00, w10, w01, w11 = (1.0 - a) * (1.0 - b), a * (1.0 - b), (1.0 - a) * b, a * b
    return (w00 * u[i, j] + w10 * u[i + 1, j] + w01 * u[i, j + 1] + w11 * u[i + 1, j + 1],
            w00 * v[i, j] + w10 * v[i + 1, j] + w01 * v[i, j + 1] + w11 * v[i + 1, j + 1])


def test_batched_and_single_velocities_are_the_plain_formula_bit_for_bit():
    """Inside, on grid lines, on and beyond every edge and corner: the same bits."""
    rng = np.random.default_rng(3)
    n, h = 21, 5.0
    u, v = rng.normal(1.0, 0.5, (n, n)), rng.normal(0.0, 0.5, (n, n))
    xs = np.concatenate([rng.uniform(-10, 110, 500), np.arange(-5.0, 106.0, 2.5), [100.0, 0.0]])
    ys = np.concatenate([rng.uniform(-60, 60, 500), np.arange(-55.0, 56.0, 2.5), [50.0, -50.0]])
    k = len(xs)
    ue, vn = np.empty(k), np.empty(k)
    velocities(u, v, xs, ys, k, 0.0, -50.0, h, h, ue, vn, np.empty((2, k)),
               np.empty(k, dtype=np.int32))
    want = np.array([_bilinear(u, v, x, y, 0.0, -50.0, h) for x, y in zip(xs, ys, strict=True)])
    assert np.array_equal(ue, want[:, 0]) and np.array_equal(vn, want[:, 1])
    one = [velocity_at(u, v, x, y, 0.0, -50.0, h, h) for x, y in zip(xs, ys, strict=True)]
    assert np.array_equal(np.array(one), want)
    i, j = 3, 17  # a node: its own value
    assert velocity_at(u, v, i * h, -50.0 + j * h, 0.0, -50.0, h, h) == (u[i, j], v[i, j])


def test_flow_speed_span_at_a_fixed_point_matches_fig_5a():
    """Paper Fig. 5(a): the speed seen in a run spans about [0.86, 1.17] m/s.

    G is calibrated on that range at the vehicle's positions (tests/sim/test_vehicle_runs.py
    checks it); at this fixed point the span is narrower (0.18 m/s with G = 0.6)."""
    params = SimParams()
    spans, lows, highs = [], [], []
    for seed in range(5):
        f = flow_at_point(params, np.random.default_rng(seed), 50.0, 0.0, 200.0)
        speed = np.hypot(f[:, 0], f[:, 1])
        lows.append(speed.min())
        highs.append(speed.max())
        spans.append(speed.max() - speed.min())
    assert 0.15 <= np.mean(spans) <= 0.45
    assert 0.8 <= np.mean(lows) <= 0.98 and 1.08 <= np.mean(highs) <= 1.35
