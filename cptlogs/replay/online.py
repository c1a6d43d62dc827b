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
from cptlogs.replay.method import Method, Streams


@numba.njit(cache=True)
def _replay_samples(method_id, s, q, t_ns, hit, value, x, y, fe, fn):
    for i in range(len(t_ns)):
        online_step(method_id, s, q, t_ns[i], hit[i], value[i], x[i], y[i], fe[i], fn[i])


def replay_online(method: Method, params, streams: Streams) -> pd.DataFrame:
    """``method``'s online evaluations over the samples of ``streams``, one step per chem
    sample with the position and flow interpolated there."""
    if not method.online or method.online_init is None or method.online_vector is None:
        raise ValueError(f"method {method.name} has no online step")
    replay.announce_if_stale()
    dt_ns = int(np.min(np.diff(streams.t_ns))) if len(streams.t_ns) > 1 else 1
    state = method.online_init(params, len(streams.t_ns), max(dt_ns, 1))
    _replay_samples(method.online_id, state, method.online_vector(params), streams.t_ns,
                    streams.hit, streams.value, streams.x_m, streams.y_m, streams.east_mps,
                    streams.north_mps)
    return method.online_table(state)
