"""What ``cptlogs watch`` reports: one :class:`Event` per thing that happened, as a line
for people and a JSON object.

:func:`live_events` lists every event of a :class:`~cptlogs.watch.replay.LiveReplay` in
the order they happened: each LCDP as it becomes known (at ``t_eval``) and the method's
evaluation there, the first declaration (the object ``cptlogs declare --json`` prints
for that moment), and with ``verbose`` the first hit of each contact and the behaviour
changes.  Events are a pure function of the settled samples, so the list of a
later snapshot starts with the list of an earlier one unless the data before the
horizon changed (:mod:`cptlogs.watch.session` says so).  :func:`notice` and
:func:`revised` are the other events.
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cptlogs.geo import LocalFrame
from cptlogs.humanfmt import count, latlon
from cptlogs.replay.declare import Declaration, declaration_of
from cptlogs.replay.lcdp import contact_lost, lam_ns
from cptlogs.replay.lcdpmethod import ONLINE_LCDP_COLUMNS
from cptlogs.replay.method import Evaluations
from cptlogs.timefmt import NS_PER_S
from cptlogs.watch.replay import LiveReplay

ORDER = ("hit", "behavior", "lcdp", "evaluation", "declaration")
"""The live events' kinds, in the order events at the same time are listed."""


@dataclass(frozen=True)
class Event:
    """One event: its ``kind``, the log time it happened (s since the mission's ``t0``;
    ``None`` for notices), its line for people and its JSON fields."""

    kind: str
    t_s: float | None
    text: str
    doc: Mapping[str, Any]

    def to_json(self) -> dict[str, Any]:
        """The JSON object: ``event`` (the kind), then the fields."""
        return {"event": self.kind, **self.doc}


def notice(text: str, kind: str) -> Event:
    """A notice of ``kind``: ``restart`` (a file read again), ``lag`` (a stream behind or
    back), ``silent`` (an input not growing, or again), ``waiting`` (what is missing)."""
    return Event(kind, None, text, {"message": text})


def revised(first: Event, n: int, reason: str) -> Event:
    """The events from ``first`` on (``n`` of them) were reported on data that changed."""
    text = f"revised: {count(n, 'event')} from '{first.text}' on no longer hold ({reason})"
    return Event("revised", None, text, {"events": n, "reason": reason})


def live_events(live: LiveReplay, horizon_ns: int | None, verbose: bool = False) -> list[Event]:
    """Every event of ``live`` up to ``horizon_ns`` (ns since the epoch; ``None``: all),
    in the order they happened: for a replay continued from a past
    (:func:`~cptlogs.watch.replay.continue_replay`), those after the past's."""
    events = _evaluation_events(live)
    if verbose:
        events += _hit_events(live) + _behaviour_events(live, horizon_ns)
    return sorted(events, key=lambda e: (e.t_s, ORDER.index(e.kind)))


def _evaluation_events(live: LiveReplay) -> list[Event]:
    columns = live.evaluations.columns
    frame = _frame(live)
    events, first = [], live.evaluations.first
    for i in range(live.past.n_evaluations, len(live.evaluations)):
        row = {name: _value(columns[name][i]) for name in columns}
        if live.method.per_lcdp:
            events.append(_lcdp_event(i, row, frame))
        events.append(_evaluation_event(live, row, frame, first is not None and i > first))
        if i == first:
            events.append(_declaration_event(live, i))
    return events


def _frame(live: LiveReplay) -> LocalFrame | None:
    origin = live.mission.meta.origin
    return None if origin is None else LocalFrame(origin.lat, origin.lon)


def _value(value: Any) -> Any:
    if isinstance(value, bool | np.bool_):
        return bool(value)
    value = float(value)
    return None if math.isnan(value) else value


def _m(value: float) -> str:
    """Metres to a decimal, never ``-0.0``."""
    return f"{round(value, 1) + 0.0:.1f}"


def _place(x: float | None, y: float | None, frame: LocalFrame | None) -> tuple[str, dict]:
    """A position as text (with lat/lon when the mission has an origin) and as JSON."""
    if x is None or y is None:
        return "no position", {}
    text, doc = f"({_m(x)}, {_m(y)}) m", {}
    if frame is not None:
        lat, lon = (float(v) for v in frame.to_latlon(x, y))
        text, doc = f"{text}, {latlon(lat, lon)}", {"lat": lat, "lon": lon}
    return text, doc


def _lcdp_event(i: int, row: dict, frame: LocalFrame | None) -> Event:
    _, ll = _place(row["x_m"], row["y_m"], frame)
    doc = {"lcdp": i + 1, "t_last_s": row["t_last_s"], "x_m": row["x_m"], "y_m": row["y_m"],
           **ll, "t_eval_s": row["t_eval_s"]}
    return Event("lcdp", row["t_eval_s"],
                 f"LCDP {i + 1} at {row['t_last_s']:.1f} s ({_m(row['x_m'])}, "
                 f"{_m(row['y_m'])}) m", doc)


def _evaluation_event(live: LiveReplay, row: dict, frame: LocalFrame | None,
                      again: bool) -> Event:
    own = [n for n in live.method.online_columns if n not in ONLINE_LCDP_COLUMNS]
    doc = {"method": live.method.name, "t_eval": row["t_eval_s"], "est_x_m": row["est_x_m"],
           "est_y_m": row["est_y_m"], **{n: row[n] for n in own}, "declared": row["declared"]}
    t = row["t_eval_s"]
    if "r_m" in row:
        p = live.params
        if row["r_m"] is None:
            head = (f"SIZ at {t:.1f} s: not evaluated (fewer than n_ini {p.n_ini} LCDPs kept, "
                    "or zero flow)")
        else:
            relation = "<=" if row["declared"] else ">"
            head = f"SIZ at {t:.1f} s: R {row['r_m']:.1f} m {relation} eps {p.eps_m:g} m"
    elif row["est_x_m"] is None:
        head = f"{live.method.name} at {t:.1f} s: no estimate"
    else:
        head = (f"{live.method.name} at {t:.1f} s: estimate ({_m(row['est_x_m'])}, "
                f"{_m(row['est_y_m'])}) m")
    if row["declared"]:
        where, _ = _place(row["est_x_m"], row["est_y_m"], frame)
        head += (f": would declare {where}; the first declaration stands" if again
                 else f": declared {where}")
    return Event("evaluation", t, head, doc)


def _declaration_event(live: LiveReplay, i: int) -> Event:
    result = declaration_at(live, i)
    text = "\n".join(result.summary().splitlines()[2:])
    return Event("declaration", result.t_s, text, result.to_json())


def declaration_at(live: LiveReplay, i: int | None = None) -> Declaration:
    """The declaration as of evaluation ``i`` (default: the last one): what ``declare``
    reports for the samples up to it."""
    n = len(live.evaluations) if i is None else i + 1
    columns = {name: values[:n] for name, values in live.evaluations.columns.items()}
    t_ns = live.streams.t_ns
    end = len(t_ns) if i is None else int(
        np.searchsorted(t_ns, round(float(columns["t_eval_s"][-1]) * NS_PER_S), side="right"))
    n_hits = live.past.n_hits + int(np.count_nonzero(live.streams.hit[:end]))
    return declaration_of(live.mission, live.method, live.params, n_hits, Evaluations(columns))


def _hit_events(live: LiveReplay) -> list[Event]:
    """One event per contact's first hit: a hit ``lam_s`` or more after the hit before
    it (the LCDP rule's gap; every hit after a sample without one for a method without
    ``lam_s``)."""
    s = live.streams
    hits = np.flatnonzero(s.hit)
    lam_s = getattr(live.params, "lam_s", None)
    if lam_s is None:
        before = -1 if live.past.hit_at_end else -2
        starts = hits[np.diff(np.concatenate(([before], hits))) > 1]
    else:
        last = live.past.last_hit_ns
        gaps = np.diff(np.concatenate(([np.iinfo(np.int64).min // 2 if last is None else last],
                                       s.t_ns[hits])))
        starts = hits[contact_lost.py_func(gaps, lam_ns(lam_s))]
    units = live.mission.meta.chem.units
    events = []
    for i in starts:
        t, value = s.t_ns[i] / NS_PER_S, float(s.value[i])
        x, y = float(s.x_m[i]), float(s.y_m[i])
        events.append(Event("hit", float(t), f"hit at {t:.1f} s ({_m(x)}, {_m(y)}) m: "
                                            f"{value:.3g} {units}, a new contact",
                            {"t_s": float(t), "value": value, "x_m": x, "y_m": y}))
    return events


def _behaviour_events(live: LiveReplay, horizon_ns: int | None) -> list[Event]:
    """One event per change of the behaviour log's mode up to the horizon."""
    mission = live.mission
    if "behavior" not in mission.streams:
        return []
    t_ns = mission.column("behavior", "time")
    modes = mission.column("behavior", "mode")
    past = live.past
    events, last = [], past.mode
    for t, mode in zip(t_ns, modes, strict=True):
        if horizon_ns is not None and t > horizon_ns:
            break
        if past.mode_ns is not None and t <= past.mode_ns:
            continue
        if mode != last:
            t_s = (int(t) - mission.meta.t0_ns) / NS_PER_S
            events.append(Event("behavior", t_s, f"behaviour {mode} at {t_s:.1f} s",
                                {"t_s": t_s, "mode": str(mode)}))
        last = mode
    return events

