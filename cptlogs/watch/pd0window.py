"""Windows of a PD0 file being written: its clock correction pinned, and checked.

The PD0 reader moves every ensemble and fix by GPS UTC minus the ADCP clock, the
median over all the file's GPS fixes (:func:`cptlogs.ingest.pd0.clock_offset_ns`), so
a window read alone would take the median of its own fixes.  :class:`Pd0Clock` keeps
every fix of the PD0 copy (those of the whole snapshot, then those each window
gained: its ``RecordOrder.clock``) and gives the correction the whole copy takes now;
a window is read with it given (``[flow] gps_clock_offset_s``, :meth:`Pd0Clock.pin`)
and holds only when the copy's fixes with the window's still give it
(:meth:`Pd0Clock.holds`): a fix that moves the median moves every row, and takes the
whole copies.  A velocity from GGA positions takes the fix before it, so a window also
needs ``LEAD_FIXES`` fixes before the first row the steps need (the reader's reach
frames it so; :meth:`Pd0Clock.holds` checks it).  A profile that gives the correction
itself is read as it is, nothing pinned.  One PD0 input at most is read by windows.
"""

from dataclasses import replace

import numpy as np

from cptlogs.ingest import IngestResult
from cptlogs.ingest.pd0 import LEAD_FIXES, clock_offset_ns
from cptlogs.ingest.profile import Profile
from cptlogs.ingest.source import RecordOrder

FORMAT = "pd0"


class Pd0Clock:
    """The GPS fixes of the PD0 copy followed (none without one), and the correction
    a window is read with."""

    def __init__(self) -> None:
        self.fixes = np.empty((0, 2), dtype=np.int64)
        """Each fix's ADCP clock time and GPS UTC minus the ADCP clock (ns), in order."""
        self.pinned_ns: int | None = None
        """The correction the last window was read with (None: no fix, or not pinned)."""

    def reset(self) -> None:
        """Forget every fix (the copy read again)."""
        self.fixes, self.pinned_ns = np.empty((0, 2), dtype=np.int64), None

    def settled(self, result: IngestResult, whole: bool) -> None:
        """Keep the fixes of the snapshot ``result``: all of them for a whole one, those
        a window gained otherwise."""
        order = _pd0_order(result)
        if order is None:
            return
        if whole:
            self.fixes = _fixes(order)
        else:
            self.fixes = _joined(self.fixes, _fixes(order))

    def pin(self, profile: Profile) -> Profile:
        """``profile`` for a window's ingest: with the correction the whole copy takes
        now, unless it gives one or the copy has no fix."""
        self.pinned_ns = None
        if profile.flow.gps_clock_offset_s is not None or not len(self.fixes):
            return profile
        self.pinned_ns = clock_offset_ns(self.fixes[:, 1])
        return replace(profile, flow=replace(profile.flow,
                                             gps_clock_offset_s=self.pinned_ns / 1e9))

    def holds(self, result: IngestResult, first_needed_ns: int) -> bool:
        """Whether the PD0 rows of the window ``result`` are the whole copy's from
        ``first_needed_ns`` on: its fixes leave the correction it was read with, and it
        has no fix or ``LEAD_FIXES`` before ``first_needed_ns``."""
        report = next((r for r in result.inputs if r.format == FORMAT), None)
        if report is None or report.order is None:
            return True
        if self.pinned_ns is not None:
            joined = _joined(self.fixes, _fixes(report.order))
            if clock_offset_ns(joined[:, 1]) != self.pinned_ns:
                return False
        nav_ns = report.times.get("nav", np.empty(0, dtype=np.int64))
        return not len(nav_ns) or int(np.count_nonzero(nav_ns < first_needed_ns)) >= LEAD_FIXES


def _pd0_order(result: IngestResult) -> RecordOrder | None:
    return next((r.order for r in result.inputs if r.format == FORMAT), None)


def _fixes(order: RecordOrder) -> np.ndarray:
    return np.array(order.clock, dtype=np.int64).reshape(-1, 2)


def _joined(kept: np.ndarray, window: np.ndarray) -> np.ndarray:
    """``kept`` and the fixes of ``window`` after its latest (by ADCP clock time)."""
    if not len(kept):
        return window
    return np.concatenate([kept, window[window[:, 0] > kept[-1, 0]]])
