"""The inputs being written, ingested as they stand: exactly what ``ingest`` makes of them.

:class:`LiveInputs` follows every input (:mod:`cptlogs.watch.tail`) into a private
folder holding, under the same file names, the complete records of each, and
:meth:`LiveInputs.snapshot` runs the ingest pipeline over those copies: the same
readers, profiles, units, cleaning, merge and checks as ``cptlogs ingest``, so what is
declared live is what ``declare`` gives on an ingest of the same bytes; the snapshot's
mission names the real inputs, not the copies.  Given the settled past
(:class:`Settled`), a snapshot ingests only a window of the copies
(:mod:`cptlogs.watch.window`) with the past's basis pinned (origin, mission id, ``t0``),
and falls back to the whole copies when the window does not read as they would;
:meth:`LiveInputs.news` tells, without an ingest, what the copies' lines gained since
the last snapshot feed (the streams of each line, by the reader's mapping).  A
snapshot that does not ingest yet (a stream still missing, a file still empty) is not
an error while the logs grow: its one-line reason, naming the real inputs, is kept.
:meth:`LiveInputs.so_far` gives the live views the mission of the whole copies at the last
snapshot, kept across windows without ingesting them again (:mod:`cptlogs.watch.stitch`)
when asked to keep it.  :meth:`LiveInputs.final` ingests the real files themselves once
the watch ends.
"""

import logging
import math
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from cptlogs.dataset import Mission
from cptlogs.dataset.meta import MissionMeta
from cptlogs.errors import CptlogsError
from cptlogs.ingest import IngestResult, ingest
from cptlogs.ingest.alog import MAX_OFFSET_S, variable_streams
from cptlogs.ingest.alogscan import head_text, logstart_ns
from cptlogs.ingest.clock import check_distinct
from cptlogs.ingest.mcap import by_topic, mapped_specs
from cptlogs.ingest.pipeline import as_input_paths
from cptlogs.ingest.profile import Profile, as_profile
from cptlogs.ingest.source import RecordOrder
from cptlogs.replay.lcdp import REQUIRED_STREAMS
from cptlogs.watch import csvwindow
from cptlogs.watch.stitch import SoFar
from cptlogs.watch.tail import Poll, TailedPath
from cptlogs.watch.window import NEWS_READ, Checkpoint, Windows


@dataclass(frozen=True)
class IngestOptions:
    """What :func:`cptlogs.ingest.ingest` takes besides the inputs, the output and
    ``force`` (the same names and meanings)."""

    profile: Any = None
    origin: Any = None
    mission_id: str | None = None
    time_offsets: Mapping[str, float] = field(default_factory=dict)
    declination_deg: float | None = None
    ros_distro: str | None = None
    reference: str | None = None
    allow_disjoint: bool = False
    strict: bool = False

    def kwargs(self, offsets: Mapping[str, float] | None = None,
               live: bool = False) -> dict[str, Any]:
        """The keyword arguments of ``ingest``, ``time_offsets`` replaced by ``offsets``;
        ``live``: for a snapshot of files still being written, which are cut short by
        nature, so ``strict`` applies to the finished files alone."""
        return dict(profile=self.profile, origin=self.origin, mission_id=self.mission_id,
                    time_offsets=dict(self.time_offsets if offsets is None else offsets),
                    declination_deg=self.declination_deg, ros_distro=self.ros_distro,
                    reference=self.reference, allow_disjoint=self.allow_disjoint,
                    strict=self.strict and not live)


@dataclass(frozen=True)
class Snapshot:
    """One ingest of the inputs' complete records: its result, or why there is none yet;
    ``window``: the result is of a window (its mission holds the rows from the settled
    past's first needed one on, with the past's ``t0``)."""

    result: IngestResult | None
    problem: str | None = None
    window: bool = False


@dataclass(frozen=True)
class Settled:
    """The past a snapshot may leave out: its first row still needed (ns since the epoch),
    the metadata its events rest on (a window must give the same) and, per stream, the
    time of the latest row the steps up to the horizon read (ns since the epoch): a
    record at or before it may change them, one after it cannot."""

    first_needed_ns: int
    meta: MissionMeta
    read_to_ns: Mapping[str, int] = field(default_factory=dict)


Gained = list[list[tuple[int, frozenset[str]]] | None] | None
"""Per copy, the records it gained (:meth:`LiveInputs.news`), ``None`` for a copy whose
records are checked on its window; ``None`` in all when they cannot be told."""


class LiveInputs:
    """Every input followed, and ingested on demand (close it, or use it as a context
    manager, to close the files and remove the copies); ``keep_whole``: keep the whole
    mission so far for :meth:`so_far` (a watch with live views), with ``rows_only`` its
    rows and the log's own metadata alone (:class:`~cptlogs.watch.stitch.SoFar`)."""

    def __init__(self, inputs: Path | str | Sequence[Path | str], options: IngestOptions,
                 keep_whole: bool = False, rows_only: bool = False) -> None:
        self.paths = as_input_paths(inputs)
        check_distinct(self.paths)
        self.options = options
        self.folder = Path(tempfile.mkdtemp(prefix="cptlogs-watch-"))
        self.copies = [self.folder / str(i) / p.name for i, p in enumerate(self.paths)]
        self.tailed = [TailedPath(p, c) for p, c in zip(self.paths, self.copies, strict=True)]
        self.offsets = {_copy_key(key, self.paths, self.copies): s
                        for key, s in options.time_offsets.items()}
        self.windows = Windows(self.copies, self.folder / "window")
        self.kept = SoFar(self.copies, rows_only) if keep_whole else None
        self.snapshots = 0
        """How many snapshots were taken."""
        self.whole_ingests = 0
        """How many snapshots ingested the whole copies."""
        self.profile: Profile | None = None
        """The profile option resolved (read once, on the first snapshot that ingests)."""
        self._told: tuple[Settled, Checkpoint, Gained] | None = None
        """The last :meth:`_gained`, with the settled past and checkpoint it was told
        against (read once per poll: a poll asks for it twice)."""

    def __enter__(self) -> "LiveInputs":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close every input and remove the copies."""
        for t in self.tailed:
            t.close()
        shutil.rmtree(self.folder, ignore_errors=True)

    def poll(self) -> list[Poll]:
        """Read what every input gained: one :class:`Poll` per input."""
        polls = [t.poll() for t in self.tailed]
        self._told = None
        if any(p.restarts for p in polls):
            self.windows.reset()
        return polls

    def snapshot(self, settled: Settled | None = None) -> Snapshot:
        """The ingest of the complete records read so far (nothing written): of a window
        when ``settled`` is given and the window reads as the whole copies would."""
        self.snapshots += 1
        missing = [p for p, t in zip(self.paths, self.tailed, strict=True) if not t.exists]
        if missing:
            self._keep(SoFar.reset)
            return Snapshot(None, f"{missing[0]}: waiting for the file")
        if settled is not None:
            window = self._window(settled)
            if window is not None:
                return window
        try:
            self.whole_ingests += 1
            result = self._ingest(self.copies)
        except CptlogsError as err:
            self.windows.reset()
            self._keep(SoFar.reset)
            return Snapshot(None, self._real_names(" ".join(str(err).split())))
        self.windows.settled(result, whole=True)
        self._keep(SoFar.restart, result)
        return Snapshot(result)

    def news(self, settled: Settled | None) -> list[tuple[int, frozenset[str]]] | None:
        """Each line (row, message) the copies gained since the last snapshot that the
        reader reads: its time (int64 ns since the epoch) and the streams it feeds.
        ``None`` when that cannot be told or the line may change what the settled past
        rests on: the last snapshot was not of plain alogs, CSV folders or MCAP files
        being recorded that a window follows, or a line is not a plain ``TIME VARIABLE
        SOURCE`` line from a source the snapshot pinned, or it is not after
        ``settled.read_to_ns`` of every stream it feeds (a line written late), or a CSV
        file's rows do not read in time order from its last one
        (:func:`cptlogs.watch.csvwindow.gained`), or an MCAP file gained more than
        messages of the channels it had (:mod:`cptlogs.watch.mcapnews`), or a file of
        another format (a PD0 file) gained anything."""
        gained = self._gained(settled)
        if gained is None or None in gained:
            return None
        return [line for lines in gained if lines is not None for line in lines]

    def _gained(self, settled: Settled | None) -> Gained:
        """Per copy, :meth:`news` of its own, or ``None`` for a copy whose news cannot be
        told and whose window checks its own records' order (an MCAP file, a PD0 file
        that gained ensembles, :meth:`~cptlogs.watch.window.Windows.holds`); ``None`` in
        all when an alog's or a CSV folder's records cannot be told or may change the
        settled past."""
        windows = self.windows
        if (settled is None or windows.pinned is None or not windows.checkpoints
                or self.profile is None):
            return None
        last = windows.checkpoints[-1]
        told = self._told
        if told is not None and told[0] is settled and told[1] is last:
            return told[2]
        out = self._read_gained(settled, last, windows.pinned, self.profile)
        self._told = (settled, last, out)
        return out

    def _read_gained(self, settled: Settled, last: Checkpoint, pinned: list[RecordOrder],
                     profile: Profile) -> Gained:
        """:meth:`_gained` read from the copies, since the checkpoint ``last``."""
        streams = variable_streams(profile)
        topics = by_topic(mapped_specs(profile))
        out: list[list[tuple[int, frozenset[str]]] | None] = []
        for copy, size, order, files, fmt in zip(self.copies, last.sizes, pinned, last.files,
                                                 self.windows.formats, strict=True):
            if files is None and copy.stat().st_size == size:  # a file that gained nothing
                out.append([])
                continue
            if fmt == "mcap":
                out.append(self.windows.mcap_news.gained(copy, size, set(order.sources),
                                                         topics, settled.read_to_ns))
                continue
            if fmt not in NEWS_READ:
                out.append(None)
                continue
            gained = _lines(copy, size, set(order.sources), streams, settled.read_to_ns) \
                if files is None else csvwindow.gained(copy, files, profile, settled.read_to_ns)
            if gained is None:
                return None
            out.append(gained)
        return out

    def whole(self) -> Mission:
        """The mission of the whole copies as they stand (an ingest of all they hold)."""
        return self._ingest(self.copies).mission

    def so_far(self) -> Mission:
        """The mission of the whole copies at the last snapshot: :meth:`whole`'s, kept
        from the snapshots when it can be (``keep_whole``), else that ingest."""
        if self.kept is not None:
            with quiet():
                mission = self.kept.mission()
            if mission is not None:
                return mission
        return self.whole()

    def kept_before(self, earlier: Mission, mission: Mission) -> int | None:
        """The time (ns since the epoch) before which the rows of ``mission``, given by
        :meth:`so_far`, are those of ``earlier``, given before (``None``: not known;
        :meth:`cptlogs.watch.stitch.SoFar.kept_before`)."""
        return None if self.kept is None else self.kept.kept_before(earlier, mission)

    def _keep(self, action: Callable[..., None], *args: Any) -> None:
        """Tell the kept mission so far of a snapshot (when one is kept)."""
        if self.kept is not None:
            with quiet():
                action(self.kept, *args)

    def _ingest(self, paths: list[Path], **pinned: Any) -> IngestResult:
        """``ingest`` of ``paths`` (the copies, or their windows), quietly, the options
        replaced by ``pinned``, its mission naming the real inputs."""
        if self.profile is None:
            self.profile = as_profile(self.options.profile)
        with quiet():
            return self._named(ingest(paths, None, **{
                **self.options.kwargs(self.offsets, live=True), "profile": self.profile,
                **pinned}))

    def _window(self, settled: Settled) -> Snapshot | None:
        """The snapshot of a window over ``settled`` (None: take the whole copies)."""
        if self._gained(settled) is None or self.profile is None:
            return None
        paths = self.windows.frame(settled.first_needed_ns)
        if paths is None:
            return None
        meta = settled.meta
        try:
            result = self._ingest(paths, origin=meta.origin, mission_id=meta.mission_id,
                                  profile=self.windows.pd0.pin(self.profile))
        except CptlogsError:
            return None
        own = result.mission.meta
        if not self.windows.holds(result) or (own.origin, own.chem, own.source) != (
                meta.origin, meta.chem, meta.source) or own.t0_ns < meta.t0_ns \
                or not set(REQUIRED_STREAMS) <= set(result.mission.streams):
            return None
        self.windows.settled(result, whole=False)
        self._keep(SoFar.extend, result, settled.first_needed_ns, self.windows.start)
        return Snapshot(replace(result, mission=result.mission.with_meta(t0_ns=meta.t0_ns)),
                        window=True)

    def final(self, output: Path | str | None, force: bool = False) -> IngestResult:
        """``ingest`` of the real files as they are now, written to ``output`` (if given)."""
        return ingest(self.paths, output, force=force, **self.options.kwargs())

    def _named(self, result: IngestResult) -> IngestResult:
        """``result`` with its mission's provenance and ingest record naming the real
        inputs instead of their copies."""
        meta, name = result.mission.meta, self._real_names
        provenance = tuple(replace(p, file=name(p.file)) for p in meta.provenance)
        record = meta.ingest
        if record is not None:
            inputs = tuple(replace(i, path=name(i.path), notes=tuple(map(name, i.notes)))
                           for i in record.inputs)
            record = replace(record, inputs=inputs, notes=tuple(map(name, record.notes)))
        return replace(result, mission=result.mission.with_meta(provenance=provenance,
                                                                ingest=record))

    def _real_names(self, text: str) -> str:
        for path, copy in zip(self.paths, self.copies, strict=True):
            text = text.replace(str(copy), str(path))
        return text


def _lines(copy: Path, size: int, sources: set[tuple[str, str]],
           streams: dict[str, frozenset[str]],
           read_to_ns: Mapping[str, int]) -> list[tuple[int, frozenset[str]]] | None:
    """The lines of the alog ``copy`` after its first ``size`` bytes whose variable
    feeds ``streams``, as (time, streams); ``None`` unless every line is a plain line
    and each line read comes from its variable's pinned source (``sources``: the
    (variable, app) pairs) and lies after ``read_to_ns`` of every stream it feeds."""
    start_ns = logstart_ns(head_text(copy), copy)
    with open(copy, "rb") as f:
        f.seek(size)
        data = f.read()
    out = []
    for line in data.splitlines():
        words = line.split(None, 3)
        try:
            seconds = float(words[0]) if len(words) >= 3 else math.nan
        except ValueError:
            return None
        if not abs(seconds) < MAX_OFFSET_S:
            return None
        name = words[1].decode("utf-8", "replace")
        if name not in streams:
            continue
        t_ns, fed = start_ns + round(seconds * 1e9), streams[name]
        if (name, words[2].decode("utf-8", "replace")) not in sources or not all(
                s in read_to_ns and t_ns > read_to_ns[s] for s in fed):
            return None
        out.append((t_ns, fed))
    return out


def _copy_key(key: str, paths: list[Path], copies: list[Path]) -> str:
    """A time offset's input as the copies are named: a path of an input becomes its
    copy's; a file name alone stays (the copies keep the names)."""
    for path, copy in zip(paths, copies, strict=True):
        if Path(key).resolve() == path.resolve():
            return str(copy)
    return key


@contextmanager
def quiet() -> Iterator[None]:
    """Warnings about a snapshot are not printed (its ingest's, a live view's): the files
    are unfinished by nature; the final ingest prints its own."""
    logging.disable(logging.WARNING)
    try:
        yield
    finally:
        logging.disable(logging.NOTSET)
