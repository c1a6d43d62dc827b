"""What a live view of the watch implements: it is fed every declared snapshot.

A :class:`Sink` (the live Foxglove server, the report rewritten every few seconds) gets
the :class:`~cptlogs.watch.replay.LiveReplay` of each snapshot the watch declared on,
the lag gate's horizon (``None`` for the finished files at the end) and the watch's
clock; :meth:`Sink.close` is called once when the watch ends.  A snapshot read over a
window (:mod:`cptlogs.watch.window`) holds only the log's end: its ``mission`` has the
rows from a little before the previous horizon (``live.past.horizon_ns``) on and its
``streams`` the chem samples after it, while ``evaluations`` are all of them.  A view
that draws the whole log calls :meth:`~cptlogs.watch.replay.LiveReplay.whole_mission`:
the whole mission so far, kept across the windows (:mod:`cptlogs.watch.stitch`), and
:meth:`~cptlogs.watch.replay.LiveReplay.kept_before` which of its rows are those of the
whole mission it gave at an earlier update.

A view whose :attr:`Sink.rows_only` is true draws the mission's rows and the log's own
metadata, not the inputs' provenance and ingest record: when every view is one, the
whole mission kept for them follows every input read by windows (a PD0 file too) and
has neither.

A view whose :attr:`Sink.settled_only` is true shows only what the lag gate settled: the
rows up to the horizon and the evaluations made.  A poll whose lines can move neither
(:meth:`~cptlogs.watch.gate.LagGate.still`) changes nothing such a view shows, so when
every view is one, the watch skips it as it does without views.
"""

from typing import Protocol

from cptlogs.watch.replay import LiveReplay


class Sink(Protocol):
    """A live view fed by :class:`cptlogs.watch.session.Watch`."""

    settled_only: bool
    """Whether the view shows nothing past the horizon (see the module docstring)."""

    rows_only: bool
    """Whether the view draws the rows and the log's own metadata alone (see the module
    docstring)."""

    def update(self, live: LiveReplay, horizon_ns: int | None, now: float) -> None:
        """Show ``live``: the evaluations up to ``horizon_ns`` (ns since the epoch;
        ``None``: the finished files), at the watch's clock ``now`` (s)."""
        ...

    def close(self) -> None:
        """The watch ended: release what the view holds (a server, a file)."""
        ...
