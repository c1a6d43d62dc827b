"""Online replay: a mission's samples fed one by one through a method's online step.

A vehicle kernel (``cptlogs.sim.kernel``) calls :func:`cptlogs.replay.dispatch.online_step` at
every chem sample with the method's integer id (:attr:`Method.online_id`), its state
record (:class:`~cptlogs.replay.method.OnlineState`, from :attr:`Method.online_init`) and
its parameter vector (:attr:`Method.online_vector`).  Numba cannot cache kernels that take
a function as argument, so the dispatch has one branch per online method, generated from
the registry (:func:`cptlogs.replay.methods.dispatch_source`).  :func:`replay_online`
feeds a mission's samples through the same step: what a vehicle that sampled exactly
those streams would have declared online.  The dispatch imports every online method: the
simulator needs it, an offline replay does not.
"""

import numba
import numpy as np
import pandas as pd

from cptlogs import replay
from cptlogs.replay.dispatch import online_step
from cptlogs.replay.method import Method, OnlineState, Streams


@numba.njit(cache=True)
def _replay_samples(method_id, s, q, t_ns, hit, value, x, y, fe, fn):
    for i in range(len(t_ns)):
        online_step(method_id, s, q, t_ns[i], hit[i], value[i], x[i], y[i], fe[i], fn[i])


def replay_online(method: Method, params, streams: Streams) -> pd.DataFrame:
    """``method``'s online evaluations over the samples of ``streams``, one step per chem
    sample with the position and flow interpolated there."""
    return method.online_table(continue_online(method, params, start_online(method, params,
                                                                            streams), streams))


def start_online(method: Method, params, streams: Streams) -> OnlineState:
    """The empty online state of ``method`` sized for the samples of ``streams``."""
    if not method.online or method.online_init is None or method.online_vector is None:
        raise ValueError(f"method {method.name} has no online step")
    dt_ns = int(np.min(np.diff(streams.t_ns))) if len(streams.t_ns) > 1 else 1
    return method.online_init(params, len(streams.t_ns), max(dt_ns, 1))


def continue_online(method: Method, params, state: OnlineState, streams: Streams
                    ) -> OnlineState:
    """``state`` stepped on through the samples of ``streams`` (which follow those it has
    seen): what stepping all of them from the start would give.  Its evaluation rows grow
    when the samples could fill them (a step records at most one row), so a state can be
    carried from one part of a log to the next (``cptlogs watch``)."""
    if method.online_vector is None:
        raise ValueError(f"method {method.name} has no online step")
    replay.announce_if_stale()
    q = method.online_vector(params)
    arrays = (streams.t_ns, streams.hit, streams.value, streams.x_m, streams.y_m,
              streams.east_mps, streams.north_mps)
    done = 0
    while done < len(streams.t_ns):
        free = state.rows.shape[0] - int(state.n[0])
        if free < MIN_FREE_ROWS:
            state = _grown(state)
            continue
        end = min(len(streams.t_ns), done + free - 1)
        _replay_samples(method.online_id, state, q, *(a[done:end] for a in arrays))
        done = end
    return state


MIN_FREE_ROWS = 64
"""Evaluation rows kept free before stepping on (a step records at most one row)."""


def _grown(state: OnlineState) -> OnlineState:
    """``state`` with twice the evaluation rows (and :data:`MIN_FREE_ROWS` more)."""
    rows = np.full((2 * state.rows.shape[0] + MIN_FREE_ROWS, state.rows.shape[1]), np.nan)
    rows[:state.rows.shape[0]] = state.rows
    return state._replace(rows=rows)
