"""What a live view of the watch implements: it is fed every declared snapshot.

A :class:`Sink` (the live Foxglove server, the report rewritten every few seconds) gets
the :class:`~cptlogs.watch.replay.LiveReplay` of each snapshot the watch declared on,
the lag gate's horizon (``None`` for the finished files at the end) and the watch's
clock; :meth:`Sink.close` is called once when the watch ends.
"""

from typing import Protocol

from cptlogs.watch.replay import LiveReplay


class Sink(Protocol):
    """A live view fed by :class:`cptlogs.watch.session.Watch`."""

    def update(self, live: LiveReplay, horizon_ns: int | None, now: float) -> None:
        """Show ``live``: the evaluations up to ``horizon_ns`` (ns since the epoch;
        ``None``: the finished files), at the watch's clock ``now`` (s)."""
        ...

    def close(self) -> None:
        """The watch ended: release what the view holds (a server, a file)."""
        ...
