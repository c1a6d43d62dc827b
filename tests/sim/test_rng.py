"""The kernels' random numbers: seeded from a Generator, reproducible, right moments and
distribution."""

import numba
import numpy as np
import pytest
from scipy import stats

from cptlogs.sim.rng import kernel_state, normal_pair, normal_pairs, uniform


@numba.njit
def _draws(s, n):
    u = np.empty(n)
    z = np.empty(2 * n)
    for i in range(n):
        u[i] = uniform(s)
        z[2 * i], z[2 * i + 1] = normal_pair(s)
    return u, z


def test_same_seed_same_numbers_different_seed_different():
    a = _draws(kernel_state(np.random.default_rng(7)), 1000)
    b = _draws(kernel_state(np.random.default_rng(7)), 1000)
    c = _draws(kernel_state(np.random.default_rng(8)), 1000)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_moments():
    u, z = _draws(kernel_state(np.random.default_rng(1)), 200_000)
    assert u.min() >= 0.0 and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 0.003 and abs(u.var() - 1 / 12) < 0.002
    assert abs(z.mean()) < 0.01 and abs(z.var() - 1.0) < 0.01
    assert abs(np.corrcoef(z[0::2], z[1::2])[0, 1]) < 0.01
    assert abs(np.mean(z**4) - 3.0) < 0.05  # normal kurtosis


def test_state_is_never_all_zero():
    assert kernel_state(np.random.default_rng(0)).any()


@pytest.mark.parametrize("n", [0, 1, 2, 7, 1000])
def test_batched_pairs_are_successive_pairs_bit_for_bit(n):
    s = kernel_state(np.random.default_rng(n))
    one = s.copy()
    want = np.array([normal_pair(one) for _ in range(n)]).reshape(n, 2)
    ex, ey = np.full(n + 3, 9.0), np.full(n + 3, 9.0)
    normal_pairs(s, ex, ey, np.empty((2, n)), n)
    assert np.array_equal(ex[:n], want[:, 0]) and np.array_equal(ey[:n], want[:, 1])
    assert np.array_equal(s, one)  # the state advanced exactly as far
    assert (ex[n:] == 9.0).all() and (ey[n:] == 9.0).all()


def test_batched_pairs_follow_the_standard_normal_distribution():
    n = 100_000
    ex, ey = np.empty(n), np.empty(n)
    normal_pairs(kernel_state(np.random.default_rng(11)), ex, ey, np.empty((1, n)), n)
    for z in (ex, ey, np.concatenate([ex, ey])):
        assert stats.kstest(z, stats.norm.cdf).pvalue > 1e-3
    assert stats.pearsonr(ex, ey).pvalue > 1e-3  # the two of a pair are uncorrelated
    # the tails: the share beyond 3 sd within 5 standard errors of the normal's
    p3 = 2 * stats.norm.sf(3.0)
    assert abs(np.mean(np.abs(ex) > 3.0) - p3) < 5 * np.sqrt(p3 * (1 - p3) / n)
