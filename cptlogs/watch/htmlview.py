"""The HTML report rewritten as the watch goes (``cptlogs watch --html FILE``).

:class:`HtmlView` is a live view (:mod:`cptlogs.watch.sink`): at a declared snapshot it
writes the report ``cptlogs report`` writes of the mission read so far, with the same
method and parameters (:func:`~cptlogs.report.html.report_html` of ``declare``'s replay,
its interactive replay included when Bokeh is installed), at most every ``every_s``
seconds of the watch's clock, and always for the finished files at the end.  Each
rewrite goes through :func:`~cptlogs.report.html.write_report`, atomically (a temporary
file beside it, renamed over it), so a browser reloading the file reads a whole report,
the last one or the one before.  The file is checked when the view is made, as
``cptlogs report -o`` checks its output: an existing file is replaced only with
``force``, and only if it is a report cptlogs wrote.
"""

import math
from collections.abc import Iterable
from pathlib import Path

from cptlogs.errors import WatchError
from cptlogs.files.outputs import HTML, check_output
from cptlogs.replay.declare import declare
from cptlogs.report.html import REPORT_DPI, report_html, write_report
from cptlogs.watch.choices import DEFAULT_EVERY_S
from cptlogs.watch.live import quiet
from cptlogs.watch.replay import LiveReplay


class HtmlView:
    """The report of the mission so far at ``path``, rewritten at most every ``every_s``
    seconds (``force``: an existing report cptlogs wrote may be replaced; ``inputs``: the
    paths the watch reads or writes besides, which the report may not be, hold or lie
    in; ``dpi``: the figures' resolution, ``cptlogs report``'s by default).  The report
    draws every row read, past the horizon too
    (:attr:`~cptlogs.watch.sink.Sink.settled_only`), and the inputs' provenance and
    ingest record (:attr:`~cptlogs.watch.sink.Sink.rows_only`)."""

    settled_only = False
    rows_only = False

    def __init__(self, path: Path | str, every_s: float = DEFAULT_EVERY_S, force: bool = False,
                 inputs: Iterable[Path | str] = (), dpi: float = REPORT_DPI) -> None:
        if not (math.isfinite(every_s) and every_s > 0):
            raise WatchError(f"every_s must be a finite number of seconds above 0, got "
                             f"{every_s!r}", option="every_s")
        self.path = check_output(path, HTML, force, inputs)
        self.every_s, self.force, self.dpi = every_s, force, dpi
        self.written_at: float | None = None
        """The watch's clock at the last rewrite (``None``: not written yet)."""

    def update(self, live: LiveReplay, horizon_ns: int | None, now: float) -> None:
        """Rewrite the report of the whole log so far if ``every_s`` have passed since the last
        rewrite, or if it is the first, or the finished files' (``horizon_ns`` ``None``)."""
        if (horizon_ns is not None and self.written_at is not None
                and now - self.written_at < self.every_s):
            return
        if horizon_ns is None:
            self._write(live)
        else:
            with quiet():
                self._write(live)
        self.written_at = now

    def _write(self, live: LiveReplay) -> None:
        """The report, replacing the one this view wrote before (``force`` for the first)."""
        mission = live.whole_mission()
        result = declare(mission, live.method, live.params)
        write_report(report_html(mission, result, dpi=self.dpi), self.path,
                     force=self.force or self.written_at is not None)

    def close(self) -> None:
        """Nothing to release: the file stays as last written."""
