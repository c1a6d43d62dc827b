"""The random numbers inside the compiled kernels: xoshiro256++ seeded from a numpy Generator.

A run's :class:`numpy.random.Generator` draws the four 64-bit words of the state
once (:func:`kernel_state`); every draw inside the kernels then comes from that
state, in a fixed order, so a run is determined by its seed.  The state is a
plain array owned by the run (no global RNG state), so runs in threads or
processes never interfere.  Normals come in pairs from Marsaglia's polar method, with
the logarithm of :func:`cptlogs.sim.logarithm.ln` (the same bits in a vector loop and alone,
on every x86-64 processor).
"""

import math

import numba
import numpy as np
from numba import uint64

from cptlogs.sim.logarithm import ln

_TWO_POW_M53 = 1.0 / 9007199254740992.0
_TWO_POW_M31 = 1.0 / 2147483648.0
_LOW32 = uint64(0xFFFFFFFF)


def kernel_state(rng: np.random.Generator) -> np.ndarray:
    """A fresh xoshiro256++ state (four uint64 words, not all zero) drawn from ``rng``."""
    state = rng.integers(0, 2**64, size=4, dtype=np.uint64, endpoint=False)
    if not state.any():
        state[0] = 1
    return state


@numba.njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << uint64(k)) | (x >> uint64(64 - k))


@numba.njit(cache=True, inline="always")
def _xoshiro(s0, s1, s2, s3):
    """One xoshiro256++ step (Blackman & Vigna 2018) on the state words: ``(output, s0, s1,
    s2, s3)``, the state advanced."""
    result = _rotl(s0 + s3, 23) + s0
    t = s1 << uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    return result, s0, s1, s2, s3


@numba.njit(cache=True, inline="always")
def next_u64(s):
    """The next 64-bit output of xoshiro256++; advances ``s``."""
    result, s[0], s[1], s[2], s[3] = _xoshiro(s[0], s[1], s[2], s[3])
    return result


@numba.njit(cache=True, inline="always")
def uniform(s):
    """A uniform double in [0, 1) from the top 53 bits of one output."""
    return (next_u64(s) >> uint64(11)) * _TWO_POW_M53


@numba.njit(cache=True, inline="always")
def _square_point(bits):
    """The polar method's candidate: the two 32-bit halves of ``bits`` as a point ``(a, b)``
    uniform in the square ``[-1, 1)^2``, and ``a^2 + b^2``."""
    a = (bits >> uint64(32)) * _TWO_POW_M31 - 1.0
    b = (bits & _LOW32) * _TWO_POW_M31 - 1.0
    return a, b, a * a + b * b


@numba.njit(cache=True, inline="always")
def _polar_factor(r2):
    """The polar method's scale ``sqrt(-2 ln r2 / r2)`` of an accepted point."""
    return math.sqrt(-2.0 * ln(r2) / r2)


@numba.njit(cache=True, inline="always")
def normal_pair(s):
    """Two independent standard normal numbers (Marsaglia's polar method).

    Points uniform in the square (the two 32-bit halves of one output) are kept
    inside the unit disc (probability pi/4); ``(a, b) sqrt(-2 ln r2 / r2)`` are then
    independent N(0, 1).  About twice as fast as Box-Muller here (no sine, cosine).
    """
    while True:
        a, b, r2 = _square_point(next_u64(s))
        if 0.0 < r2 < 1.0:
            f = _polar_factor(r2)
            return a * f, b * f


@numba.njit(cache=True, inline="always")
def normal(s):
    """One standard normal number (the first of a polar-method pair)."""
    return normal_pair(s)[0]


@numba.njit(cache=True)
def normal_pairs(s, ex, ey, scratch, n):
    """``ex[:n]``, ``ey[:n]`` = ``n`` successive :func:`normal_pair` draws, bit for bit, with
    ``s`` advanced as far; ``scratch`` (a row at least ``n`` long) is work space.

    The accepted points are drawn first (:func:`candidates`), then scaled in a loop of
    their own (:func:`scale_points`).
    """
    candidates(s, ex, ey, scratch[0], n)
    scale_points(ex, ey, scratch[0], n)


@numba.njit(cache=True)
def candidates(s, ex, ey, r2, n):
    """The first ``n`` points the polar method accepts into ``ex``, ``ey``, their ``a^2 +
    b^2`` into ``r2``, with ``s`` advanced as far: the state in registers, every candidate
    stored and the accepted ones kept without a branch."""
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    m = 0
    while m < n:
        bits, s0, s1, s2, s3 = _xoshiro(s0, s1, s2, s3)
        a, b, q = _square_point(bits)
        ex[m] = a
        ey[m] = b
        r2[m] = q
        m += (q > 0.0) & (q < 1.0)
    s[0], s[1], s[2], s[3] = s0, s1, s2, s3


@numba.njit(cache=True, error_model="numpy")
def scale_points(ex, ey, r2, n):
    """Scale the accepted points ``(ex, ey)`` by :func:`_polar_factor`.  Every ``r2`` is in
    (0, 1), so the divisions need no zero check: numpy's error model drops it, and the
    loop vectorises (logarithm, division and square root included)."""
    for j in range(n):
        f = _polar_factor(r2[j])
        ex[j] = ex[j] * f
        ey[j] = ey[j] * f
