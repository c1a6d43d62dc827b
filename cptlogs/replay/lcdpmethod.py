"""What the LCDP-based methods (``siz_m``, ``upflow_cluster``) share: the LCDP table
offline and the same LCDP rule online, sample by sample.

Offline an LCDP is evaluated at ``t_eval = t_last + lam`` with the flow interpolated
there (:func:`cptlogs.replay.lcdp.lcdp_columns`).  Online, :func:`lcdp_step` finds it at
the first sample at least ``lam`` after the hit, and the evaluation uses that sample's
position and flow; a vehicle sampling chem at every step, with ``lam`` a whole number of
steps, evaluates at ``t_last + lam`` exactly, as offline.
"""

import numba
import numpy as np

from cptlogs.replay.lcdp import contact_lost, lam_ns, lcdp_columns
from cptlogs.replay.method import COMMON_COLUMNS, OnlineState, Streams, online_state

ONLINE_LCDP_COLUMNS = ("t_last_s", "x_m", "y_m", "eval_east_mps", "eval_north_mps")
"""The LCDP's columns of an LCDP method's online rows, after :data:`COMMON_COLUMNS`."""
N_COMMON = len(COMMON_COLUMNS)
LCDP_INTS = 4
"""``n[2]``: 1 while a hit waits for its LCDP test; ``n[3]``: that hit's time (ns)."""
LCDP_FLOATS = 2
"""``f[0]``, ``f[1]``: that hit's position (m)."""
METHOD_BASE = N_COMMON + len(ONLINE_LCDP_COLUMNS)
"""The index of a method's first own column in the online rows."""


def lcdp_table(streams: Streams, lam_s: float) -> dict[str, np.ndarray]:
    """The LCDPs of ``streams`` at ``lam_s``: the columns of ``lcdp.LCDP_COLUMNS``."""
    table, _ = lcdp_columns(streams.mission, lam_s, streams.threshold)
    return table


def lcdp_online_state(lam_s: float, n_samples: int, dt_ns: int, n_columns: int,
                      n_floats: int = 0) -> OnlineState:
    """An :class:`OnlineState` with room for every LCDP ``n_samples`` samples ``dt_ns``
    apart can make (one per ``lam``); ``n_columns``: all of the rows' columns."""
    per_lcdp = max(1, lam_ns(lam_s) // max(int(dt_ns), 1))
    return online_state(LCDP_INTS, LCDP_FLOATS + n_floats, n_samples // per_lcdp + 2, n_columns)


def lcdp_vector(lam_s: float, *values: float) -> np.ndarray:
    """An LCDP method's online ``q``: ``lam`` (ns, what :func:`lcdp_step` reads) then the
    method's ``values``."""
    return np.array([lam_ns(lam_s), *values], dtype=float)


@numba.njit(cache=True)
def lcdp_step(s, q, t_ns, hit, x, y, fe, fn):
    """Feed one sample (``t_ns`` since t0, ``hit``, position, flow) to the LCDP rule with
    ``lam`` ``q[0]`` (ns, :func:`lcdp_vector`).

    Returns True when the pending hit became an LCDP at this sample, before this
    sample's own hit is taken: row ``s.n[0]`` then holds the LCDP's columns
    (:data:`ONLINE_LCDP_COLUMNS`, ``t_eval_s`` this sample) and ``s.n[0]`` is *not* yet
    advanced: the method evaluates it (:func:`lcdp_slots`) and calls :func:`lcdp_done`.
    """
    lam = np.int64(q[0])
    found = False
    i = s.n[0]
    if s.n[2] == 1 and contact_lost(t_ns - s.n[3], lam) and i < s.rows.shape[0]:
        row = s.rows[i]
        row[0] = t_ns / 1e9
        row[N_COMMON] = s.n[3] / 1e9
        row[N_COMMON + 1] = s.f[0]
        row[N_COMMON + 2] = s.f[1]
        row[N_COMMON + 3] = fe
        row[N_COMMON + 4] = fn
        s.n[2] = 0
        found = True
    if hit:
        s.n[2] = 1
        s.n[3] = t_ns
        s.f[0] = x
        s.f[1] = y
    return found


@numba.njit(cache=True)
def lcdp_slots(s):
    """What a method evaluates at the LCDP :func:`lcdp_step` found: ``(k, lcdp_x,
    lcdp_y, out)``, its index, the positions (m) of LCDPs ``0 .. k`` (views of the rows)
    and its row's columns from :data:`METHOD_BASE` on, for the method's own values."""
    k = s.n[0]
    return k, s.rows[:, N_COMMON + 1], s.rows[:, N_COMMON + 2], s.rows[k, METHOD_BASE:]


@numba.njit(cache=True)
def lcdp_done(s, declared, est_x, est_y):
    """Record the evaluation of the LCDP :func:`lcdp_step` found; returns True on the
    first declaration."""
    i = s.n[0]
    row = s.rows[i]
    row[1] = 1.0 if declared else 0.0
    row[2] = est_x
    row[3] = est_y
    s.n[0] = i + 1
    first = declared and s.n[1] == 0
    if first:
        s.n[1] = 1
    return first
