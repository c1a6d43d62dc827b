"""The kernels' logarithm: within 1 ulp of the exact value, libm's special values, the same
bits in a vector loop as alone."""

import math
from decimal import Decimal, localcontext

import numba
import numpy as np

from cptlogs.sim.logarithm import ln

TINY = 5e-324
EDGES = np.array([TINY, 2 * TINY, 2.0**-1074 * 3, 2.0**-1023, np.nextafter(2.0**-1022, 0),
                  2.0**-1022, np.nextafter(2.0**-1022, 1), 1e-300, 0.5, math.sqrt(0.5),
                  np.nextafter(math.sqrt(0.5), 0), np.nextafter(math.sqrt(0.5), 1),
                  np.nextafter(1.0, 0), 1.0, np.nextafter(1.0, 2), math.sqrt(2.0),
                  np.nextafter(math.sqrt(2.0), 3), 2.0, math.e, 10.0, 2.0**1023,
                  np.finfo(float).max])


@numba.njit(error_model="numpy")
def _ln_loop(x):
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = ln(x[i])
    return out


@numba.njit
def _ln_one(x):
    return ln(x)


def _inputs(n, seed):
    """Positive finite doubles of every exponent (random bit patterns, subnormals
    included), uniform ones in (0, 1) (the polar method's), values near 1, and the edges."""
    rng = np.random.default_rng(seed)
    bits = rng.integers(1, 0x7FF0000000000000, size=n, dtype=np.int64).view(np.float64)
    subnormal = rng.integers(1, 1 << 52, size=n // 20, dtype=np.int64).view(np.float64)
    near_one = 1.0 + rng.uniform(-1e-6, 1e-6, n // 20)
    return np.concatenate([bits, subnormal, rng.random(n), near_one, EDGES])


def _ulps_from_exact(x, y):
    """``|y - ln x|`` in units of the last place of ``ln x``, with ``ln x`` from decimal
    arithmetic at 50 digits (exact for this purpose)."""
    with localcontext() as ctx:
        ctx.prec = 50
        exact = Decimal(float(x)).ln()
        ulp = Decimal(float(np.spacing(abs(float(exact))))) if exact != 0 else Decimal(TINY)
        return float(abs(Decimal(float(y)) - exact) / ulp)


def test_within_one_ulp_of_the_exact_logarithm():
    x = _inputs(2000, 1)
    y = _ln_loop(x)
    worst = max(_ulps_from_exact(a, b) for a, b in zip(x, y, strict=True))
    assert worst < 1.0


def test_within_one_ulp_of_libm_on_many_inputs():
    x = _inputs(400_000, 2)
    y, want = _ln_loop(x), np.log(x)
    assert (np.abs(y - want) <= np.spacing(np.abs(want))).all()
    assert np.mean(y == want) > 0.95  # most are libm's bits


def test_special_values_are_libms():
    x = np.array([0.0, -0.0, -TINY, -1.0, -np.inf, np.inf, np.nan, 1.0])
    y = _ln_loop(x)
    assert y[0] == -np.inf and y[1] == -np.inf
    assert np.isnan(y[2:5]).all() and np.isnan(y[6])
    assert y[5] == np.inf and y[7] == 0.0 and not np.signbit(y[7])
    assert [_ln_one(v) == w or (math.isnan(_ln_one(v)) and math.isnan(w))
            for v, w in zip(x, y, strict=True)] == [True] * len(x)


def test_powers_of_two_give_libms_correctly_rounded_k_ln2():
    x = np.ldexp(1.0, np.arange(-1074, 1024))
    assert np.array_equal(_ln_loop(x), np.log(x))


def test_a_vector_loop_gives_the_bits_of_single_calls():
    x = _inputs(3000, 3)
    y = _ln_loop(x)
    single = np.array([_ln_one(v) for v in x])
    assert np.array_equal(y.view(np.int64), single.view(np.int64))
