"""The online dispatch: one compiled step for every online method.

Generated from the registry by ``python -m cptlogs.replay.methods``; do not edit.
A vehicle kernel (``cptlogs.sim.kernel``) and :func:`cptlogs.replay.online.replay_online` call
:func:`online_step` at every chem sample with the method's id
(:attr:`~cptlogs.replay.method.Method.online_id`).
"""

import numba

from cptlogs.replay import likelihood_kernel, siz, upflow_cluster


@numba.njit(cache=True)
def online_step(method_id, s, q, t_ns, hit, value, x, y, fe, fn):
    """Method ``method_id``'s step on one sample: time ``t_ns`` (int64 ns since t0),
    ``hit`` (value above the threshold), chem ``value``, measured position ``x``, ``y``
    (m) and flow ``fe``, ``fn`` (m/s).  Returns True on the method's first declaration."""
    if method_id == 0:  # siz_m
        return siz.online_step(s, q, t_ns, hit, value, x, y, fe, fn)
    if method_id == 1:  # upflow_cluster
        return upflow_cluster.online_step(s, q, t_ns, hit, value, x, y, fe, fn)
    if method_id == 2:  # likelihood
        return likelihood_kernel.online_step(s, q, t_ns, hit, value, x, y, fe, fn)
    return False
