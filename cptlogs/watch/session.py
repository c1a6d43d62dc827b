"""The watch loop: poll the inputs, ingest what is complete, step the declarer up to the
lag gate's horizon, report what is new; at the end ingest the finished files.

:class:`Watch` is driven by :meth:`Watch.step` (one poll) or :meth:`Watch.run` (poll
every ``poll_s`` until the inputs stop growing for ``idle_s``, or Ctrl-C).  Time comes
from the ``clock`` it is given and sleeping from ``run``'s ``sleep``, so a test drives
it without waiting.  Every event goes to ``emit`` as it happens.  The events of each
snapshot are recomputed from its data (:func:`cptlogs.watch.events.live_events`); those
already reported (:attr:`Watch.reported`) are only extended, and when the data before
the horizon changed (the log's origin or threshold arrived, a file was replaced) a
``revised`` event says from which event on the earlier ones no longer hold and the new
ones follow.
"""

import functools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from cptlogs.dataset import STREAMS, Mission
from cptlogs.dataset.mission import MISSION_OUTPUT
from cptlogs.errors import WatchError
from cptlogs.files.outputs import check_output
from cptlogs.humanfmt import count, duration
from cptlogs.ingest import IngestResult
from cptlogs.ingest.pipeline import as_input_paths
from cptlogs.replay.method import Method
from cptlogs.replay.methods import DEFAULT_METHOD, get_method
from cptlogs.timefmt import NS_PER_S, seconds_ns
from cptlogs.watch.events import (
    ORDER,
    Event,
    declaration_at,
    live_events,
    notice,
    revised,
)
from cptlogs.watch.gate import LagGate
from cptlogs.watch.live import IngestOptions, LiveInputs, Settled, Snapshot
from cptlogs.watch.replay import Carried, LiveReplay, check_online, continue_replay, live_replay
from cptlogs.watch.sink import Sink

Declarer = Callable[[Mission], tuple[Method, Any]]
"""The method and parameters to declare with on a mission (``cptlogs watch`` gives
``declare``'s resolution of its options)."""


@dataclass(frozen=True)
class WatchParams:
    """How the watch follows: ``idle_s``, seconds without growth of any input that end it
    (``None``: only Ctrl-C); ``max_lag_s``, log seconds a stream may fall behind the
    furthest before it is no longer waited for (``None``: wait to the end;
    :mod:`cptlogs.watch.gate`); ``poll_s``, seconds between polls; ``silent_s``, seconds
    after which an input that stopped growing while another grows is reported;
    ``verbose``: hits and behaviour changes too."""

    idle_s: float | None = None
    max_lag_s: float | None = None
    poll_s: float = 0.25
    silent_s: float = 30.0
    verbose: bool = False

    def __post_init__(self) -> None:
        for name in ("idle_s", "max_lag_s", "poll_s", "silent_s"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise WatchError(f"{name} must be a finite number of seconds above 0, got "
                                 f"{value!r}", option=name)


def default_declarer(mission: Mission) -> tuple[Method, Any]:
    """The default method with its defaults."""
    method = get_method(DEFAULT_METHOD)
    return method, method.defaults()


class Watch:
    """Follow ``inputs`` and report to ``emit``; ``output`` (with ``force``) is the mission
    dataset written at the end (checked at once, as ``ingest`` checks it); ``sinks``
    are live views (:mod:`cptlogs.watch.sink`) fed every declared snapshot, then the
    finished files, and closed with the watch."""

    def __init__(self, inputs: Path | str | Sequence[Path | str], emit: Callable[[Event], None],
                 *, output: Path | str | None = None, force: bool = False,
                 ingest_options: IngestOptions | None = None, params: WatchParams | None = None,
                 declarer: Declarer = default_declarer, sinks: Sequence[Sink] = (),
                 clock: Callable[[], float] = time.monotonic) -> None:
        if output is not None:
            check_output(output, MISSION_OUTPUT, force, inputs=as_input_paths(inputs))
        self.live = LiveInputs(inputs, ingest_options or IngestOptions(), keep_whole=bool(sinks),
                               rows_only=all(sink.rows_only for sink in sinks))
        self.emit, self.output, self.force = emit, output, force
        self.params = params or WatchParams()
        self.declarer, self.clock = declarer, clock
        self.sinks = list(sinks)
        self.gate = LagGate(self.params.max_lag_s)
        self.reported: dict[str, list[Event]] = {"declarer": [], "behaviour": []}
        self.basis: dict[str, Any] | None = None
        self.carried: Carried | None = None
        self.settled: Settled | None = None
        self.waiting: str | None = None
        self.last_growth = clock()
        self.grown: dict[Path, float] = {}
        self.silent: set[Path] = set()
        self.status = "waiting for data"
        self.result: IngestResult | None = None
        """The final ingest, once :meth:`finish` has made it (``output`` then written)."""

    def close(self) -> None:
        """Close the live views and the inputs, and remove the copies."""
        for sink in self.sinks:
            sink.close()
        self.live.close()

    def __enter__(self) -> "Watch":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def step(self) -> bool:
        """Poll the inputs once and report what is new; False once they have not grown
        for ``idle_s``."""
        polls = self.live.poll()
        now = self.clock()
        for path, polled in zip(self.live.paths, polls, strict=True):
            for line in polled.restarts:
                self._say(notice(line, "restart"))
            if polled.read or polled.restarts:
                self.grown[path] = now
        self._silence(now)
        if any(p.read or p.restarts for p in polls):
            self.last_growth = now
        if any(p.added or p.restarts for p in polls):
            windowed = not any(p.restarts for p in polls) and (
                self.params.max_lag_s is None or not self.gate.behind)
            if not (windowed and self._still()):
                self._update(self.live.snapshot(self.settled if windowed else None))
        idle = self.params.idle_s
        return idle is None or now - self.last_growth < idle

    def _still(self) -> bool:
        """Whether the lines read since the last snapshot leave what is reported as it
        is, so that this poll ingests nothing (they are ingested with the first poll
        that can change it): after a declared snapshot, the lines the copies gained are
        known (:meth:`LiveInputs.news`) and cannot move the lag gate's horizon or its
        notices (:meth:`LagGate.still`).  Never with a live view that shows the log past
        the horizon (:attr:`~cptlogs.watch.sink.Sink.settled_only`)."""
        if self.carried is None or not all(sink.settled_only for sink in self.sinks):
            return False
        news = self.live.news(self.settled)
        return news is not None and self.gate.still(news)

    def _silence(self, now: float) -> None:
        """Say once when an input that grew has not grown for ``silent_s`` while another
        has, and when it grows again."""
        if not self.grown:
            return
        latest = max(self.grown.values())
        for path, t in self.grown.items():
            quiet = latest - t >= self.params.silent_s
            if quiet and path not in self.silent:
                self.silent.add(path)
                self._say(notice(f"{path}: no new data for {duration(now - t)} while another "
                                 "log grows", "silent"))
            elif not quiet and path in self.silent:
                self.silent.discard(path)
                self._say(notice(f"{path}: growing again", "silent"))

    def run(self, sleep: Callable[[float], None] = time.sleep) -> IngestResult:
        """Poll until the inputs stop growing for ``idle_s`` or Ctrl-C, then
        :meth:`finish`."""
        try:
            while self.step():
                sleep(self.params.poll_s)
            idle = self.params.idle_s
            reason = "no growth" if idle is None else f"no growth for {duration(idle)}"
        except KeyboardInterrupt:
            reason = "interrupted"
        return self.finish(reason)

    def finish(self, reason: str) -> IngestResult:
        """Ingest the finished files (writing ``output``; :attr:`result` once done), report
        the events of every sample and the end: ``declare``'s summary of the online
        evaluations.  A Ctrl-C here is not caught: it stops the end where it is, and the
        outputs, written atomically, are whole or absent."""
        result = self.live.final(self.output, self.force)
        self.result = result
        mission = result.mission if result.path is None else replace(result.mission,
                                                                     path=result.path)
        method, params = self.declarer(mission)
        live = live_replay(mission, method, params, None)
        self._publish(live_events(live, None, self.params.verbose), mission)
        self._show(live, None)
        declaration = declaration_at(live)
        lines = [f"end ({reason})", declaration.summary()]
        if result.path is not None:
            lines.append(f"wrote {result.path} (mission {mission.meta.mission_id})")
        self._say(Event("end", None, "\n".join(lines),
                        {"reason": reason, "output": None if result.path is None
                         else str(result.path), **declaration.to_json()}))
        return result

    def _say(self, event: Event) -> None:
        self.emit(event)

    def _update(self, snapshot: Snapshot) -> None:
        carried, self.carried, self.settled = self.carried, None, None
        if snapshot.result is None:
            self._wait(snapshot.problem)
            return
        mission = snapshot.result.mission
        horizon, notices = self.gate.horizon(mission, still_changing(snapshot.result))
        for line in notices:
            self._say(notice(line, "lag"))
        if horizon is None:
            missing = sorted({"nav", "flow", "chem"} - set(mission.streams))
            held = sorted({"nav", "flow", "chem"} - set(self.gate.last_ns) - set(missing))
            self._wait(f"no {' and no '.join(missing)} stream yet" if missing else
                       f"no {' and no '.join(held)} row that later records cannot change yet")
            return
        self.waiting = None
        if snapshot.window and carried is not None:
            # the whole log so far made once per snapshot, however many live views ask for it
            live = continue_replay(carried, mission, horizon,
                                   functools.cache(self.live.so_far), self.live.kept_before)
        else:
            method, params = self.declarer(mission)
            check_online(method)
            live = live_replay(mission, method, params, horizon)
        self._publish(live_events(live, horizon, self.params.verbose), mission,
                      continued=snapshot.window)
        self._show(live, horizon)
        self.carried = Carried.of(live)
        self.settled = Settled(_first_needed(mission, horizon), mission.meta,
                               _read_to(mission, horizon))
        t_s = (horizon - mission.meta.t0_ns) / NS_PER_S
        behind = f", behind: {', '.join(sorted(self.gate.behind))}" if self.gate.behind else ""
        self.status = (f"evaluated to {t_s:.1f} s, "
                       f"{count(len(live.evaluations), 'evaluation')}{behind}")

    def _show(self, live: LiveReplay, horizon_ns: int | None) -> None:
        """Feed the live views."""
        now = self.clock()
        for sink in self.sinks:
            sink.update(live, horizon_ns, now)

    def _wait(self, problem: str | None) -> None:
        if problem and problem != self.waiting:
            self._say(notice(f"waiting: {problem}", "waiting"))
        self.waiting = problem
        self.status = f"waiting: {problem}"

    def _publish(self, events: list[Event], mission: Mission, continued: bool = False) -> None:
        """Report ``events`` beyond those reported (``continued``: they are the events
        after those reported, from a replay continued over a window); a ``revised``
        event first when the reported ones are not where they start.  Behaviour changes
        are a list of their own: the behaviour log is not waited for (it records
        changes, not samples), so a change may arrive after later events and is
        reported when it does.  An event counts as reported as it is emitted, not
        before, so a Ctrl-C between two lines loses none (the end reports the rest)."""
        basis = _basis(mission)
        if continued:
            new = events
        else:
            new = [e for group, reported in self.reported.items()
                   for e in self._beyond(reported, [e for e in events if _group(e) == group],
                                         basis)]
        self.basis = basis
        for event in sorted(new, key=lambda e: (e.t_s, ORDER.index(e.kind))):
            self.reported[_group(event)].append(event)
            self._say(event)

    def _beyond(self, reported: list[Event], events: list[Event], basis: dict) -> list[Event]:
        """The events of ``events`` beyond ``reported``, after saying which reported ones
        no longer hold (and dropping them)."""
        same = 0
        for old, new in zip(reported, events, strict=False):
            if old != new:
                break
            same += 1
        if same < len(reported):
            self._say(revised(reported[same], len(reported) - same, _why(self.basis, basis)))
            del reported[same:]
        return events[same:]


def still_changing(result: IngestResult) -> dict[str, int]:
    """Per stream, the time (ns since the epoch, on the mission's clock) from which its
    rows may still change when records are appended: the earliest
    ``RecordOrder.final_ns`` of the inputs it took rows from."""
    records = result.mission.meta.ingest.inputs if result.mission.meta.ingest else ()
    final: dict[str, int] = {}
    if len(records) != len(result.inputs):
        return final
    for report, record in zip(result.inputs, records, strict=True):
        if report.order is None or report.order.final_ns is None:
            continue
        for stream, taken in record.streams.items():
            t_ns = report.order.final_ns + seconds_ns(taken.time_offset_s)
            final[stream] = min(final.get(stream, t_ns), t_ns)
    return final


def _first_needed(mission: Mission, horizon_ns: int) -> int:
    """The earliest of the last nav and flow rows at or before ``horizon_ns`` (a
    stream's first row when none is): where the steps after the horizon start reading."""
    firsts = []
    for stream in ("nav", "flow"):
        t_ns = mission.column(stream, "time")
        i = int(np.searchsorted(t_ns, horizon_ns, side="right")) - 1
        firsts.append(int(t_ns[max(i, 0)]))
    return min(firsts)


def _read_to(mission: Mission, horizon_ns: int) -> dict[str, int]:
    """Per stream, the latest row the steps up to ``horizon_ns`` read: the stream's first
    row after the horizon (the far side of what a step there interpolates), or the
    horizon when it has none."""
    after = {}
    for stream in STREAMS:
        t_ns = mission.column(stream, "time") if stream in mission.streams else np.zeros(0)
        i = int(np.searchsorted(t_ns, horizon_ns, side="right"))
        after[stream] = int(t_ns[i]) if i < len(t_ns) else horizon_ns
    return after


def _group(event: Event) -> str:
    return "behaviour" if event.kind == "behavior" else "declarer"


def _basis(mission: Mission) -> dict[str, Any]:
    """What the events' values rest on besides the samples."""
    meta = mission.meta
    return {"origin": meta.origin, "threshold": meta.chem.threshold, "t0": meta.t0_ns,
            "mission id": meta.mission_id, "source": meta.source}


def _why(old: dict[str, Any] | None, new: dict[str, Any]) -> str:
    changed = [k for k in new if old is not None and old[k] != new[k]]
    if changed:
        return f"the mission's {', '.join(changed)} changed"
    return "the data before the horizon changed"
