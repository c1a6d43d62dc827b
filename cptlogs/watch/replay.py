"""The declarer's online step over the chem samples settled so far.

:func:`live_replay` feeds the samples up to the lag gate's horizon
(:mod:`cptlogs.watch.gate`) through :func:`cptlogs.replay.online.replay_online`, the
step the simulated vehicle runs (one implementation per method): what a vehicle that
had logged exactly those samples would have evaluated by now.  The step is causal, so
the evaluations of a longer prefix of the same samples start with those of a shorter
one; watching a log and replaying its finished file give the same evaluations.
"""

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cptlogs.dataset import Mission
from cptlogs.errors import WatchError
from cptlogs.replay.method import COMMON_COLUMNS, Evaluations, Method, Streams
from cptlogs.replay.online import replay_online


@dataclass(frozen=True, eq=False)
class LiveReplay:
    """``method``'s online evaluations over ``streams``, the settled chem samples of
    ``mission`` (``params`` with the threshold used filled in)."""

    mission: Mission
    method: Method
    params: Any
    streams: Streams
    evaluations: Evaluations


def check_online(method: Method) -> None:
    """A :class:`WatchError` unless ``method`` has an online step."""
    if not method.online:
        raise WatchError(f"method {method.name} has no online step; watch declares with the "
                         "step the vehicle runs", option="method")


def live_replay(mission: Mission, method: Method, params: Any,
                horizon_ns: int | None) -> LiveReplay:
    """The evaluations over the chem samples at or before ``horizon_ns`` (ns since the
    epoch; ``None``: every sample)."""
    check_online(method)
    full = Streams.of(mission, getattr(params, "threshold", None))
    if hasattr(params, "threshold"):
        params = replace(params, threshold=full.threshold)
    n = len(full.t_ns) if horizon_ns is None else int(
        np.searchsorted(full.t_ns, horizon_ns - mission.meta.t0_ns, side="right"))
    streams = Streams(mission, full.threshold, full.t_ns[:n], full.value[:n], full.hit[:n])
    if n == 0:
        names = COMMON_COLUMNS + method.online_columns
        return LiveReplay(mission, method, params, streams,
                          Evaluations({name: np.zeros(0) for name in names}))
    table = replay_online(method, params, streams)
    return LiveReplay(mission, method, params, streams,
                      Evaluations({name: table[name].to_numpy() for name in table.columns}))
