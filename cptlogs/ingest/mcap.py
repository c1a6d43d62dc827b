"""MCAP logs: JSON messages (and ROS 2 CDR messages with ``cptlogs[ros2]``).

Messages are streamed in file order by ``cptlogs.ingest.mcapscan``
(``RecordScanner.messages``: chunk sizes bounded, CRCs checked, damage skipped),
batched per channel, decoded a batch at
a time into Arrow tables and reduced to the mapped fields, so memory stays flat
with log length.  A damaged or cut-short file keeps every record that reads;
``cptlogs.ingest.mcaploss`` says what was lost (against the summary's
Statistics when there is one) and marks the file incomplete.  A file that does
not end with its footer record and closing magic is cut short (or still being
written) and incomplete too, even when it ends on a record boundary.  Channel
and schema records lost with a damaged chunk are taken from the summary.

Each row is one message alone, so the reader's :class:`~cptlogs.ingest.source.RecordOrder`
has no reach: its times are the rows' own (each stream's clock: ``log_time`` by
default, or a field such as ``header.stamp``) in file order, its sources the mapped
channels' ``(topic, schema name)`` pairs, and it is local while the file is being
recorded (no footer, so no summary) and nothing was read through damage.
"""

import io
import json
import logging
import os
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.json as pj
from mcap.records import Channel, Metadata, Schema

from cptlogs.errors import IngestError
from cptlogs.ingest import ros2
from cptlogs.ingest.extract import extract_stream
from cptlogs.ingest.jsondepth import MAX_JSON_DEPTH, first_too_deep
from cptlogs.ingest.mcaploss import losses, metadata_loss
from cptlogs.ingest.mcapscan import MAGIC, RecordScanner, Summary, read_summary
from cptlogs.ingest.profile import Profile, StreamSpec
from cptlogs.ingest.source import InputData, Progress, RecordOrder, file_provenance

BATCH_MESSAGES = 65536
METADATA_NAME = "cpt"
log = logging.getLogger(__name__)


@dataclass
class _Route:
    """A mapped channel: its specs and the messages waiting to be decoded."""

    channel: Channel
    schema: Schema | None
    specs: list[StreamSpec]
    payloads: list[bytes] = field(default_factory=list)
    log_time: array = field(default_factory=lambda: array("q"))
    publish_time: array = field(default_factory=lambda: array("q"))
    seq: array = field(default_factory=lambda: array("q"))
    """Each waiting message's place among the mapped messages of the file."""


class McapReader:
    """The MCAP reader (``format = "mcap"``)."""

    name = "mcap"
    description = "MCAP log: JSON messages, ROS 2 CDR messages with cptlogs[ros2]"
    suffixes = (".mcap",)

    def sniff(self, path: Path, head: bytes) -> bool:
        return head.startswith(MAGIC)

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        specs = mapped_specs(profile)
        scan = McapScan(path, specs)
        scan.run(progress)
        notes, frame_lost = scan.notes()
        for note in notes:
            log.warning("%s", note)
        _check_topics(path, specs, scan, notes)
        ignored = tuple(sorted(set(scan.counts) - {r.channel.topic for r in scan.routes.values()}))
        messages = sum(scan.counts.values())
        return InputData(
            provenance=[file_provenance(path, self.name, not notes, messages, ignored)],
            streams={k: pd.concat(v, ignore_index=True) for k, v in scan.parts.items()},
            metadata=scan.metadata,
            notes=notes,
            frame_lost=frame_lost,
            order=scan.order(),
        )


def mapped_specs(profile: Profile) -> list[StreamSpec]:
    """The stream specs the reader maps topics to under ``profile``: all but those the
    profile gives a CSV file of their own."""
    return [s for s in profile.specs() if not (s.from_profile and s.file and not s.topic)]


def by_topic(specs: list[StreamSpec]) -> dict[str, list[StreamSpec]]:
    """The specs of each topic (``StreamSpec.topic_name``)."""
    out: dict[str, list[StreamSpec]] = {}
    for spec in specs:
        out.setdefault(spec.topic_name(), []).append(spec)
    return out


def _check_topics(path: Path, specs: list[StreamSpec], scan: "McapScan", notes: list[str]
                  ) -> None:
    """Raise when a topic the profile names, or every topic of the layout, is absent."""
    found = {s.stream for route in scan.routes.values() for s in route.specs}
    missing = [s for s in specs if s.from_profile and s.topic and s.stream not in found]
    if (missing or not scan.routes) and scan.incomplete:
        raise IngestError(f"{notes[0]}; no message of the topics asked for could be read")
    if missing:
        raise IngestError(f"{path}: no topic {missing[0].topic!r} for [{missing[0].stream}]; "
                          f"the file has topics {sorted(scan.counts)}")
    if not scan.routes:
        raise IngestError(f"{path}: no topic of the layout ({sorted(scan.by_topic)}); "
                          f"the file has topics {sorted(scan.counts)}; give a profile",
                          option="profile")


class McapScan:
    """One pass over the records of a file: the mapped streams, and what was lost.

    ``McapScan(path, []).run(None)`` reads a file without decoding anything;
    :meth:`notes` is then empty exactly when the reader marks the file complete.
    """

    def __init__(self, path: Path, specs: list[StreamSpec]) -> None:
        self.path = path
        self.by_topic = by_topic(specs)
        self.schemas: dict[int, Schema] = {}
        self.routes: dict[int, _Route] = {}
        self.topics: dict[int, str] = {}
        self.counts: dict[str, int] = {}
        self.parts: dict[str, list[pd.DataFrame]] = {}
        self.metadata: dict[str, object] = {}
        self.cpt_read = False
        self.summary: Summary | None = None
        self.scanner: RecordScanner | None = None
        self.bad_times: dict[str, int] = {}
        self.not_json: dict[str, int] = {}
        """Per topic, the JSON messages set aside for not being JSON objects."""
        self.not_json_error: NotJsonObject | None = None
        self.row_times: list[tuple[np.ndarray, np.ndarray]] = []
        """Per stream part, its rows' places among the mapped messages and their times."""
        self.mapped = 0

    def notes(self) -> tuple[list[str], str | None]:
        """The notes on what was damaged, cut off or dropped (none: the file is complete),
        and why the log's origin is surely lost, if it is (see ``mcaploss``)."""
        notes = losses(self.path, self._scanned, self.summary, self.counts,
                       {"bad_times": self.bad_times, "not_json": self.not_json})
        lost_notes, frame_lost = metadata_loss(self.path, self.incomplete, self.summary,
                                               self.cpt_read, METADATA_NAME)
        return notes + lost_notes, frame_lost

    def order(self) -> RecordOrder | None:
        """How the rows' times lie in file order (None: no row); see the module docstring."""
        if not self.row_times:
            return None
        seq = np.concatenate([s for s, _ in self.row_times])
        times = np.concatenate([t for _, t in self.row_times])
        line = times[np.lexsort((times, seq))]
        scanned = self._scanned
        local = (not scanned.ends_with_footer and not self.damaged and not scanned.recovered
                 and not scanned.orphans)
        sources = sorted({(r.channel.topic, r.schema.name if r.schema else "")
                          for r in self.routes.values()})
        return RecordOrder(first_ns=int(line[0]), last_ns=int(line.max()),
                           ordered=bool(np.all(np.diff(line) >= 0)), reach_ns=0,
                           local=local, sources=tuple(sources))

    @property
    def damaged(self) -> bool:
        """Whether the scan found damage: a record that does not read, or a data section
        whose CRC does not match."""
        return bool(self._scanned.damage) or self._scanned.data_crc_mismatch

    @property
    def incomplete(self) -> bool:
        """Whether part of the file could not be read: damaged, or cut short."""
        return self.damaged or not self._scanned.ends_with_footer

    @property
    def _scanned(self) -> RecordScanner:
        """The scanner of :meth:`run` (asking before it is a bug)."""
        if self.scanner is None:
            raise RuntimeError(f"{self.path}: not scanned yet")
        return self.scanner

    def run(self, progress: Progress | None) -> None:
        """Read every record that can be read; what could not is in ``self.scanner.damage``."""
        try:
            with open(self.path, "rb") as f:
                self._records(f, progress)
        except OSError as err:
            raise IngestError(f"cannot read {self.path}: {err.strerror}") from err
        for route in self.routes.values():
            self._flush(route)
        if self.not_json_error is not None and not self.damaged:
            raise self.not_json_error
        for channel in self.summary.channels.values() if self.summary else ():
            self.counts.setdefault(channel.topic, 0)

    def _records(self, f: io.BufferedReader, progress: Progress | None) -> None:
        if f.read(len(MAGIC)) != MAGIC:
            raise IngestError(f"{self.path}: not an MCAP file (not a valid MCAP magic at "
                              "its start)")
        size = os.fstat(f.fileno()).st_size
        self.summary = read_summary(f, size)
        self.scanner = RecordScanner(f, size, self.summary)
        done = 0
        try:
            for i, record in enumerate(self.scanner.messages()):
                if type(record) is tuple:
                    self._message(*record)
                elif type(record) is Channel:
                    self._channel(record)
                elif type(record) is Schema:
                    self.schemas[record.id] = record
                elif type(record) is Metadata and record.name == METADATA_NAME:
                    self.metadata.update(record.metadata)
                    self.cpt_read = True
                if progress is not None and i % 4096 == 0:
                    done = _report(progress, self.scanner.position, done)
        finally:
            if progress is not None:
                _report(progress, size, done)
        if self.scanner.orphans and not self.damaged:
            raise IngestError(f"{self.path}: {self.scanner.orphans} messages on channels that "
                              "no channel record declares; the file is malformed")
        self._moved_metadata()

    def _moved_metadata(self) -> None:
        """The ``cpt`` record the summary indexes, when the scan through damage missed it."""
        if self.cpt_read or self.summary is None:
            return
        for offset, length in self.summary.metadata_index.get(METADATA_NAME, ()):
            record = self._scanned.find_metadata(METADATA_NAME, offset, length)
            if record is not None:
                self.metadata.update(record.metadata)
                self.cpt_read = True
                return

    def _channel(self, channel: Channel) -> None:
        if channel.id in self.topics:  # repeated in the data section
            return
        self.topics[channel.id] = channel.topic
        self.counts.setdefault(channel.topic, 0)
        specs = self.by_topic.get(channel.topic)
        if specs:
            self.routes[channel.id] = _Route(channel, self.schemas.get(channel.schema_id), specs)

    def _message(self, channel: Channel, _sequence: int, log_time: int, publish_time: int,
                 data: bytes) -> None:
        """One :data:`~cptlogs.ingest.mcapscan.RawMessage`, counted and queued for its route."""
        topic = channel.topic
        if (log_time | publish_time) >> 63:
            self.bad_times[topic] = self.bad_times.get(topic, 0) + 1
            return
        self.counts[topic] += 1
        route = self.routes.get(channel.id)
        if route is None:
            return
        route.payloads.append(data)
        route.log_time.append(log_time)
        route.publish_time.append(publish_time)
        route.seq.append(self.mapped)
        self.mapped += 1
        if len(route.payloads) >= BATCH_MESSAGES:
            self._flush(route)

    def _flush(self, route: _Route) -> None:
        if not route.payloads:
            return
        where = f"{self.path}: topic {route.channel.topic}"
        table = self._decode(route)
        clocks = {"log_time": _ns(route.log_time), "publish_time": _ns(route.publish_time)}
        seq = _ns(route.seq)
        for spec in route.specs:
            try:
                part = extract_stream(spec, table, where, clocks)
            except IngestError as err:
                if route.channel.message_encoding != "cdr":
                    raise
                raise IngestError(f"{err}; {ros2.profile_hint(route.schema)}") from err
            self.parts.setdefault(spec.stream, []).append(part)
            self.row_times.append((seq, part["time_ns"].to_numpy(dtype=np.int64)))
        route.payloads.clear()
        route.log_time = array("q")
        route.publish_time = array("q")
        route.seq = array("q")

    def _decode(self, route: _Route) -> pa.Table:
        """The batch as a table.  JSON messages that are not JSON objects, among others
        that are (bit flips), are set aside: counted per topic, their first error kept
        for :meth:`run`, which raises it unless the file proves damaged.  A batch of
        nothing else raises at once (the topic is not JSON)."""
        try:
            return decode(route.channel, route.schema, route.payloads, str(self.path))
        except NotJsonObject as err:
            bad = _not_json_objects(route.payloads)
            if len(bad) == len(route.payloads):
                raise
            self.not_json_error = self.not_json_error or err
            topic = route.channel.topic
            self.not_json[topic] = self.not_json.get(topic, 0) + len(bad)
            self.counts[topic] -= len(bad)
            keep = [i for i in range(len(route.payloads)) if i not in bad]
            route.payloads = [route.payloads[i] for i in keep]
            route.log_time = array("q", [route.log_time[i] for i in keep])
            route.publish_time = array("q", [route.publish_time[i] for i in keep])
            route.seq = array("q", [route.seq[i] for i in keep])
        return decode(route.channel, route.schema, route.payloads, str(self.path))


def _ns(values: array) -> np.ndarray:
    return np.frombuffer(values, dtype=np.int64).copy()


def _report(progress: Progress, position: int, done: int) -> int:
    progress(position - done)
    return position


def decode(channel: Channel, schema: Schema | None, payloads: list[bytes], file: str
           ) -> pa.Table:
    """Decode one channel's message payloads into an Arrow table, one row per message."""
    encoding = channel.message_encoding
    if encoding == "json":
        return decode_json(payloads, f"{file}: topic {channel.topic}")
    if encoding == "cdr":
        return ros2.decode_batch(schema, channel, payloads, file)
    raise IngestError(f"{file}: topic {channel.topic}: message encoding {encoding!r} is not "
                      "supported (supported: json, and cdr with cptlogs[ros2])")


def decode_json(payloads: list[bytes], where: str) -> pa.Table:
    """JSON payloads as a table; a batch Arrow cannot parse is decoded one by one to say why.

    A message nesting deeper than ``MAX_JSON_DEPTH`` levels is refused before parsing.
    """
    joined = b"\n".join(payloads)
    deep = first_too_deep(payloads, joined)
    if deep is not None:
        raise IngestError(f"{where}: message {deep} of this batch nests JSON deeper than "
                          f"{MAX_JSON_DEPTH} levels; refused")
    try:
        joined.decode()  # Arrow would take invalid UTF-8 into field names
        table = pj.read_json(io.BytesIO(joined))
        if table.num_rows == len(payloads):
            return table
    except (pa.ArrowInvalid, UnicodeDecodeError):
        pass
    rows = [_json_object(payload, f"{where}: message {i}") for i, payload in enumerate(payloads)]
    try:
        return pa.Table.from_pylist(rows)
    except (pa.ArrowInvalid, pa.ArrowTypeError) as err:
        raise IngestError(f"{where}: messages disagree on a field's type: {err}") from err


class NotJsonObject(IngestError):
    """A JSON message that does not parse, or is not an object."""


def _json_object(payload: bytes, where: str) -> dict:
    """The JSON object ``payload`` (not too deep: see ``decode_json``); ``where`` names it."""
    try:
        row = json.loads(payload)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise NotJsonObject(f"{where} of this batch is not JSON: {err}") from err
    if not isinstance(row, dict):
        raise NotJsonObject(f"{where} is JSON {type(row).__name__}, expected an object")
    return row


def _not_json_objects(payloads: list[bytes]) -> set[int]:
    """The indices of the payloads that are not JSON objects."""
    bad = set()
    for i, payload in enumerate(payloads):
        try:
            _json_object(payload, "")
        except NotJsonObject:
            bad.add(i)
    return bad
