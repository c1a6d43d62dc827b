"""The random numbers inside the compiled kernels: xoshiro256++ seeded from a numpy Generator.

A run's :class:`numpy.random.Generator` draws the four 64-bit words of the state
once (:func:`kernel_state`); every draw inside the kernels then comes from that
state, in a fixed order, so a run is determined by its seed.  The state is a
plain array owned by the run (no global RNG state), so runs in threads or
processes never interfere.  Normals come in pairs from Marsaglia's polar method.
"""

import math

import numba
import numpy as np
from numba import uint64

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
def next_u64(s):
    """The next 64-bit output of xoshiro256++ (Blackman & Vigna 2018); advances ``s``."""
    result = _rotl(s[0] + s[3], 23) + s[0]
    t = s[1] << uint64(17)
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = _rotl(s[3], 45)
    return result


@numba.njit(cache=True, inline="always")
def uniform(s):
    """A uniform double in [0, 1) from the top 53 bits of one output."""
    return (next_u64(s) >> uint64(11)) * _TWO_POW_M53


@numba.njit(cache=True, inline="always")
def normal_pair(s):
    """Two independent standard normal numbers (Marsaglia's polar method).

    Points uniform in the square (the two 32-bit halves of one output) are kept
    inside the unit disc (probability pi/4); ``(a, b) sqrt(-2 ln r2 / r2)`` are then
    independent N(0, 1).  About twice as fast as Box-Muller here (no sine, cosine).
    """
    while True:
        bits = next_u64(s)
        a = (bits >> uint64(32)) * _TWO_POW_M31 - 1.0
        b = (bits & _LOW32) * _TWO_POW_M31 - 1.0
        r2 = a * a + b * b
        if 0.0 < r2 < 1.0:
            f = math.sqrt(-2.0 * math.log(r2) / r2)
            return a * f, b * f


@numba.njit(cache=True, inline="always")
def normal(s):
    """One standard normal number (the first of a polar-method pair)."""
    return normal_pair(s)[0]
