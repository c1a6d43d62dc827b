"""The lag gate: up to which time every stream being logged has data.

A chem sample at ``t`` is stepped through the declarer only once nav, flow and chem
all have data up to ``t``: its position and flow are then interpolated between samples
on both sides, as on the finished log, so the evaluation does not depend on which
stream's file was written first.  A stream more than ``max_lag_s`` (log time) behind
the furthest one is no longer waited for (the step then holds its last value, as
``Mission.position_at`` does past a stream's end); without ``max_lag_s`` the gate waits
for it until the watch ends.  Rows a reader says may still change when records are
appended (``RecordOrder.final_ns``: a PD0 velocity from GGA positions, which takes the
next fix) do not count as data yet: the gate stops before the last row before them, so
that no step reads them.  Either way a stream that far behind (or
:data:`SILENT_S` without ``max_lag_s``) is reported once, and again when it catches up.
:meth:`LagGate.still` tells, from new records' times and streams alone, that they leave
the horizon and the notices where they are.
"""

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from cptlogs.dataset import Mission
from cptlogs.humanfmt import duration
from cptlogs.replay.lcdp import REQUIRED_STREAMS
from cptlogs.timefmt import NS_PER_S

SILENT_S = 60.0
"""Without a lag limit, a stream this far behind the others (s, log time) is reported."""


@dataclass
class LagGate:
    """The gate's state between snapshots: the streams reported behind, and what the
    last :meth:`horizon` saw: each stream's last time and the horizon (ns since the
    epoch)."""

    max_lag_s: float | None = None
    behind: set[str] = field(default_factory=set)
    last_ns: dict[str, int] = field(default_factory=dict)
    horizon_ns: int | None = None

    def horizon(self, mission: Mission, final_ns: Mapping[str, int] | None = None
                ) -> tuple[int | None, list[str]]:
        """The last time (int64 ns since the epoch) up to which every stream waited for
        has data (``None`` while a stream the declarers need has none), and the notices
        of streams falling behind or catching up; ``final_ns``: per stream, the time
        from which its rows may still change (:func:`settled_until`)."""
        final_ns = final_ns or {}
        last = {s: t for s in REQUIRED_STREAMS if s in mission.streams
                and (t := settled_until(mission.column(s, "time"), final_ns.get(s))) is not None}
        self.last_ns, self.horizon_ns = last, None
        if len(last) < len(REQUIRED_STREAMS):
            return None, []
        lead = max(last, key=lambda s: last[s])
        limit = self._limit_s()
        notices = []
        for stream, t in last.items():
            lag_s = (last[lead] - t) / NS_PER_S
            if lag_s > limit and stream not in self.behind:
                self.behind.add(stream)
                what = ("stopped waiting for" if self.max_lag_s is not None
                        else "still waiting for")
                notices.append(f"{what} {stream}: no sample after "
                               f"{(t - mission.meta.t0_ns) / NS_PER_S:.1f} s, "
                               f"{duration(lag_s)} behind {lead}")
            elif lag_s <= limit and stream in self.behind:
                self.behind.discard(stream)
                notices.append(f"{stream} caught up")
        waited = [t for s, t in last.items()
                  if self.max_lag_s is None or s not in self.behind]
        self.horizon_ns = min(waited)
        return self.horizon_ns, notices

    def still(self, records: Iterable[tuple[int, frozenset[str]]]) -> bool:
        """Whether records at these times (int64 ns since the epoch), each feeding these
        streams, appended after those the last :meth:`horizon` saw, leave its horizon
        and notices as they are: each feeds only streams that are not behind (so not the
        behaviour log, whose changes are reported as they arrive), a stream waited for
        whose last time is the horizon gets none (it holds the horizon where it is), and
        none lies so far ahead that a stream would fall behind."""
        if self.horizon_ns is None:
            return False
        records = list(records)
        fed = set().union(*(streams for _, streams in records))
        if not fed <= {s for s in self.last_ns if s not in self.behind}:
            return False
        holding = [s for s, t in self.last_ns.items() if t == self.horizon_ns
                   and (self.max_lag_s is None or s not in self.behind)]
        slowest = min(t for s, t in self.last_ns.items() if s not in self.behind)
        return not set(holding) <= fed and all(
            (t_ns - slowest) / NS_PER_S <= self._limit_s() for t_ns, _ in records)

    def _limit_s(self) -> float:
        """How far behind (s, log time) a stream is reported."""
        return SILENT_S if self.max_lag_s is None else self.max_lag_s


def settled_until(t_ns: np.ndarray, final_ns: int | None) -> int | None:
    """Up to when a stream with rows at ``t_ns`` (ns since the epoch, in order) has data
    no step can see change: its last row, or, when rows from ``final_ns`` on may still
    change, just before its last row before that (a step there reads the next row);
    None without such a row."""
    if final_ns is None:
        return int(t_ns[-1]) if len(t_ns) else None
    before = int(np.searchsorted(t_ns, final_ns, side="left"))
    return int(t_ns[before - 1]) - 1 if before else None
