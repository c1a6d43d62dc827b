"""The declarer's online step over the chem samples settled so far.

:func:`live_replay` feeds the samples up to the lag gate's horizon
(:mod:`cptlogs.watch.gate`) through :func:`cptlogs.replay.online.replay_online`'s step,
the step the simulated vehicle runs (one implementation per method): what a vehicle
that had logged exactly those samples would have evaluated by now.  The step is causal,
so the evaluations of a longer prefix of the same samples start with those of a shorter
one; watching a log and replaying its finished file give the same evaluations.
:func:`continue_replay` carries the declarer's state on from an earlier replay through
the samples after its horizon alone, given a window of the log that holds them
(:mod:`cptlogs.watch.window`): a poll then costs what arrived, not the log so far.
"""

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cptlogs.dataset import Mission
from cptlogs.errors import WatchError
from cptlogs.replay.method import Evaluations, Method, OnlineState, Streams
from cptlogs.replay.online import continue_online, start_online


@dataclass(frozen=True)
class Past:
    """What the samples before a replay's own left for its events: ``n_hits``, the hits;
    ``last_hit_ns``, the last one (ns since ``t0``; ``None``: none); ``hit_at_end``:
    the last sample was a hit; ``mode``, the
    behaviour's mode at ``horizon_ns`` (ns since the epoch; ``None``: the start), from
    its row at ``mode_ns`` (ns since the epoch; ``None``: none yet): the behaviour log
    is not waited for, so a row written late (a CSV folder's ``behavior.csv`` behind the
    other files) is told by its time after that row's, not after the horizon;
    ``n_evaluations``, the evaluations already made."""

    n_hits: int = 0
    last_hit_ns: int | None = None
    hit_at_end: bool = False
    mode: str | None = None
    horizon_ns: int | None = None
    mode_ns: int | None = None
    n_evaluations: int = 0


@dataclass(frozen=True, eq=False)
class LiveReplay:
    """``method``'s online evaluations up to ``horizon_ns`` (``params`` with the
    threshold used filled in).  ``streams`` are the chem samples this replay stepped:
    every settled sample of ``mission``, or, for a replay continued over a window, those
    after the ``past``'s horizon, ``mission`` then holding only the log's end (the
    rows from a little before that horizon on).  :meth:`whole_mission` gives the whole
    log so far either way (for a window, :func:`continue_replay`'s ``whole``), and
    :meth:`kept_before` which of its rows a view was given before (``kept``).
    ``evaluations`` are all of them, from the first sample; ``state`` the declarer's
    state after the last sample stepped."""

    mission: Mission
    method: Method
    params: Any
    streams: Streams
    evaluations: Evaluations
    state: OnlineState
    horizon_ns: int | None = None
    past: Past = Past()
    whole: Callable[[], Mission] | None = None
    kept: Callable[[Mission, Mission], int | None] | None = None

    def whole_mission(self) -> Mission:
        """The mission of the whole log so far (``mission`` itself unless a window)."""
        return self.mission if self.whole is None else self.whole()

    def kept_before(self, earlier: Mission) -> int | None:
        """The time (ns since the epoch) before which the rows of :meth:`whole_mission`
        are those of ``earlier``, the whole mission of an earlier replay (``None``: not
        known; :meth:`cptlogs.watch.stitch.SoFar.kept_before`)."""
        return None if self.kept is None else self.kept(earlier, self.whole_mission())

    def after(self) -> Past:
        """What this replay leaves for the one continued from it."""
        s = self.streams
        hits = np.flatnonzero(s.hit)
        mode, mode_ns = self.past.mode, self.past.mode_ns
        if "behavior" in self.mission.streams:
            t_ns = self.mission.column("behavior", "time")
            n = len(t_ns) if self.horizon_ns is None else int(
                np.searchsorted(t_ns, self.horizon_ns, side="right"))
            if n and (mode_ns is None or t_ns[n - 1] > mode_ns):
                mode = str(self.mission.column("behavior", "mode")[n - 1])
                mode_ns = int(t_ns[n - 1])
        return Past(n_hits=self.past.n_hits + len(hits),
                    last_hit_ns=int(s.t_ns[hits[-1]]) if len(hits) else self.past.last_hit_ns,
                    hit_at_end=bool(s.hit[-1]) if len(s.hit) else self.past.hit_at_end,
                    mode=mode, horizon_ns=self.horizon_ns, mode_ns=mode_ns,
                    n_evaluations=len(self.evaluations))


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
    streams = _settled(full, None, horizon_ns)
    state = continue_online(method, params, start_online(method, params, streams), streams)
    return LiveReplay(mission, method, params, streams, method.online_evaluations(state),
                      state, horizon_ns)


@dataclass(frozen=True, eq=False)
class Carried:
    """What a replay hands on to the next poll, the log itself left behind: the method,
    its ``params`` and ``threshold``, the declarer's ``state`` at ``horizon_ns`` (ns
    since the epoch) and the :class:`Past` there."""

    method: Method
    params: Any
    threshold: float
    state: OnlineState
    horizon_ns: int
    past: Past

    @classmethod
    def of(cls, live: LiveReplay) -> "Carried":
        """What ``live`` hands on (a replay up to a horizon)."""
        if live.horizon_ns is None:
            raise ValueError("a replay of the finished files is not continued")
        return cls(live.method, live.params, live.streams.threshold, live.state,
                   live.horizon_ns, live.after())


def continue_replay(carried: Carried, window: Mission, horizon_ns: int,
                    whole: Callable[[], Mission],
                    kept: Callable[[Mission, Mission], int | None] | None = None) -> LiveReplay:
    """The replay ``carried`` on through the chem samples of ``window`` after its
    horizon, up to ``horizon_ns``: the replay :func:`live_replay` gives on the whole log,
    when ``window`` holds the log's rows from before that horizon on (with its ``t0``);
    ``whole`` gives the whole log's mission, ``kept`` what :meth:`LiveReplay.kept_before`
    tells of it."""
    method, params = carried.method, carried.params
    horizon_ns = max(horizon_ns, carried.horizon_ns)
    streams = _settled(Streams.of(window, carried.threshold), carried.horizon_ns, horizon_ns)
    state = continue_online(method, params, carried.state, streams)
    return LiveReplay(window, method, params, streams, method.online_evaluations(state),
                      state, horizon_ns, carried.past, whole, kept)


def _settled(full: Streams, after_ns: int | None, until_ns: int | None) -> Streams:
    """The samples of ``full`` after ``after_ns`` and at or before ``until_ns`` (ns since
    the epoch; ``None``: from the first, to the last)."""
    t0 = full.mission.meta.t0_ns
    a = 0 if after_ns is None else int(np.searchsorted(full.t_ns, after_ns - t0, side="right"))
    b = len(full.t_ns) if until_ns is None else int(
        np.searchsorted(full.t_ns, until_ns - t0, side="right"))
    b = max(a, b)
    return Streams(full.mission, full.threshold, full.t_ns[a:b], full.value[a:b],
                   full.hit[a:b])
