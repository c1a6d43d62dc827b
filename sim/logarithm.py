"""The natural logarithm inside the compiled kernels: fdlibm's algorithm, without branches.

:func:`ln` is the logarithm of FreeBSD's and musl's ``log`` (fdlibm ``e_log.c``, Sun
Microsystems 1993: error below 1 ulp), written with selects instead of branches so
that a loop of it vectorises (LLVM emits no vector call for libm's scalar ``log``).
It uses only IEEE-754 additions, multiplications, one division, integer operations on
the bits and exact conversions, with no fused multiply-add (numba contracts none
without ``fastmath``), so its result is the same to the last bit on every x86-64
processor, in a vector loop or alone.  The random normal numbers of
:mod:`cptlogs.sim.rng` take their logarithms from it.

``x = 2^k m`` with ``m`` in ``[sqrt(2)/2, sqrt(2))`` (subnormal ``x`` scaled by ``2^54``
first); with ``f = m - 1`` and ``s = f / (2 + f)``, ``ln m = 2 atanh s = f - f^2/2 +
s (f^2/2 + R(s^2))`` with fdlibm's degree-14 minimax polynomial ``R``, and
``ln x = k ln2_hi + (ln m + k ln2_lo)`` (``ln2_hi`` has 32 trailing zero bits, so
``k ln2_hi`` is exact).
"""

import struct

import numba
import numpy as np


def _from_words(high: int, low: int) -> float:
    """The double whose high and low 32-bit words are ``high``, ``low`` (as fdlibm lists them)."""
    return struct.unpack("<d", struct.pack("<Q", high << 32 | low))[0]


_LN2_HI = _from_words(0x3FE62E42, 0xFEE00000)
_LN2_LO = _from_words(0x3DEA39EF, 0x35793C76)
_LG1 = _from_words(0x3FE55555, 0x55555593)
_LG2 = _from_words(0x3FD99999, 0x9997FA04)
_LG3 = _from_words(0x3FD24924, 0x94229359)
_LG4 = _from_words(0x3FCC71C5, 0x1D8E78AF)
_LG5 = _from_words(0x3FC74664, 0x96CB03DE)
_LG6 = _from_words(0x3FC39A09, 0xD078C69F)
_LG7 = _from_words(0x3FC2F112, 0xDF3E5244)
_SMALLEST_NORMAL = 2.0**-1022
_TWO_POW_54 = 2.0**54
_TO_REDUCED = (0x3FF00000 - 0x3FE6A09E) << 32  # moves [sqrt(2)/2, 1) to the next exponent
_REDUCED_BASE = 0x3FE6A09E << 32  # the bits of sqrt(2)/2, low word cleared
_MANTISSA = (1 << 52) - 1
_EXP_AS_DOUBLE = 0x4330000000000000  # the bits of 2^52: ``2^52 + e`` for a 52-bit integer e
_BIAS_AS_DOUBLE = 2.0**52 + 1023.0


@numba.njit(cache=True, inline="always")
def ln(x):
    """The natural logarithm of the float64 ``x``, within 1 ulp (``-inf`` at 0, ``nan`` below
    0 and at ``nan``, ``inf`` at ``inf``), the same bits wherever it runs."""
    tiny = x < _SMALLEST_NORMAL
    xs = x * _TWO_POW_54 if tiny else x
    ix = np.float64(xs).view(np.int64) + _TO_REDUCED
    e = (ix >> 52) & 0xFFF  # xs's biased exponent counted from sqrt(2)/2 (a logical shift)
    m = np.int64((ix & _MANTISSA) + _REDUCED_BASE).view(np.float64)
    dk = np.int64(e | _EXP_AS_DOUBLE).view(np.float64) - _BIAS_AS_DOUBLE
    dk = dk - 54.0 if tiny else dk
    f = m - 1.0
    hfsq = 0.5 * f * f
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    r = t2 + t1
    out = s * (hfsq + r) + dk * _LN2_LO - hfsq + f + dk * _LN2_HI
    out = -np.inf if x == 0.0 else out
    out = x if x == np.inf else out
    return np.nan if (x < 0.0) | (x != x) else out
