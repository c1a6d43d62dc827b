"""ROS 1 bags and ROS 2 bag folders, read with ``rosbags`` (extra ``cptlogs[ros]``).

A ROS 1 bag (``.bag``, magic ``#ROSBAG V2.0``) is read through its index with rosbags'
ROS 1 reader; a ROS 2 bag folder (a ``metadata.yaml`` of rosbag2 beside its ``.db3``
or ``.mcap`` storage) storage file by storage file (``cptlogs.ingest.rosbag2dir``).
Only the mapped topics' messages are decoded, with the definitions stored in the bag
or, where it stores none, the standard types of a ROS distribution
(``cptlogs.ingest.rosdecode``).  Each message becomes a row of nested records with the
field names of its ``.msg`` definition, exactly as ROS 2 messages in MCAP do
(``cptlogs.ingest.ros2``), so the ``ros2-*`` profiles apply unchanged and the fields go
through the same ``extract_stream``.  Time ``log_time`` is the bag's receive time of
each message.  The number of messages read on each mapped topic is checked against the
bag's own count (ROS 1 index, ROS 2 storage and ``metadata.yaml``).

A ROS 1 bag that rosbags cannot open through its index (cut short while
recording, so unindexed, or damaged) is read record by record by
``cptlogs.ingest.bagscan``: every message up to the first damage is kept, the
file is marked incomplete and a note says what happened.
"""

import dataclasses
import logging
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from cptlogs.errors import CptlogsError, IngestError
from cptlogs.imports import optional_module
from cptlogs.ingest import ros2
from cptlogs.ingest.bagscan import MAGIC, scan_bag
from cptlogs.ingest.extract import extract_stream
from cptlogs.ingest.profile import Profile, StreamSpec
from cptlogs.ingest.rosbag2dir import METADATA, ROSBAG2_KEY, WAL_SUFFIX, read_rosbag2
from cptlogs.ingest.rosdecode import (
    BagContent,
    ConnectionType,
    Decoders,
    check_read,
    read_topics,
    shown,
)
from cptlogs.ingest.source import InputData, Progress, file_provenance
from cptlogs.rosdistro import check_ros_distro

STORAGE_SUFFIXES = (".db3", ".mcap", ".db3.zstd", ".mcap.zstd")
BAG_SUFFIX = ".bag"
log = logging.getLogger(__name__)


def is_rosbag2(path: Path) -> bool:
    """Whether ``path`` is a folder holding a rosbag2 ``metadata.yaml``."""
    meta = path / METADATA
    try:
        with open(meta, "rb") as f:
            return path.is_dir() and ROSBAG2_KEY.encode() in f.read(4096)
    except OSError:
        return False


class RosbagReader:
    """The ROS bag reader (``format = "rosbag"``): ROS 1 bags and ROS 2 bag folders."""

    name = "rosbag"
    description = ("ROS 1 bag or ROS 2 bag folder (metadata.yaml with .db3 or .mcap), "
                   "with cptlogs[ros]")
    suffixes = (BAG_SUFFIX,)

    def sniff(self, path: Path, head: bytes) -> bool:
        return head.startswith(MAGIC) or is_rosbag2(path)

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        specs = [s for s in profile.specs() if not (s.from_profile and s.file and not s.topic)]
        wanted = {s.topic_name() for s in specs}
        folder = path.is_dir()
        if not folder and not _head(path).startswith(MAGIC):
            raise IngestError(f"{path}: not a ROS 1 bag (no '#ROSBAG V2.0' magic at its start) "
                              "and not a ROS 2 bag folder")
        decoders = Decoders(str(path), ros2=folder, distro=check_ros_distro(profile.ros_distro),
                            given=profile.ros_distro is not None)
        bag = (read_rosbag2(path, wanted, decoders) if folder
               else _read_rosbag1(path, wanted, decoders))
        bag.notes.extend(decoders.notes)
        for note in bag.notes:
            log.warning("%s", note)
        streams = _streams(path, specs, bag)
        files = _files(path)
        if progress is not None:
            progress(sum(f.stat().st_size for f in files))
        messages = sum(bag.counts.values())
        ignored = tuple(sorted(set(bag.counts) - {s.topic_name() for s in specs}))
        provenance = [file_provenance(f, self.name, bag.complete, messages if i == 0 else 0,
                                      ignored if i == 0 else ())
                      for i, f in enumerate(files)]
        return InputData(provenance=provenance, streams=streams, notes=list(bag.notes))


def _head(path: Path) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read(len(MAGIC))
    except OSError as err:
        raise IngestError(f"cannot read {path}: {err.strerror}") from err


def _files(path: Path) -> list[Path]:
    """The files of the input: the bag, or a folder's metadata.yaml and storage files
    (with a write-ahead log that holds frames)."""
    if not path.is_dir():
        return [path]
    return [path / METADATA, *sorted(p for p in path.iterdir() if _storage(p))]


def _storage(path: Path) -> bool:
    name = path.name.lower()
    if not name.endswith(WAL_SUFFIX):
        return name.endswith(STORAGE_SUFFIXES)
    return name.removesuffix(WAL_SUFFIX).endswith(STORAGE_SUFFIXES) and path.stat().st_size > 0


def _read_rosbag1(path: Path, wanted: set[str], decoders: Decoders) -> BagContent:
    """Through the index; when rosbags cannot, record by record (incomplete)."""
    rosbag1 = optional_module("rosbags.rosbag1", "rosbags", "ros", "reading ROS bags")
    bag = BagContent()
    try:
        with rosbag1.Reader(path) as reader:
            read_topics(bag, reader, wanted, decoders)
    except CptlogsError:
        raise
    except Exception as err:  # an unindexed or damaged bag: scan it instead
        return _scanned(path, wanted, decoders,
                        f"rosbags cannot read it through its index ({shown(err)})")
    check_read(bag, wanted, str(path), "its index")
    return bag


def _scanned(path: Path, wanted: set[str], decoders: Decoders, why: str) -> BagContent:
    """A ROS 1 bag read by ``bagscan``, its messages decoded with the bag's definitions."""
    msg = optional_module("rosbags.typesys.msg", "rosbags", "ros", "reading ROS bags")
    try:
        scan = scan_bag(path)
    except OSError as err:
        raise IngestError(f"cannot read {path}: {err.strerror}") from err
    bag = BagContent()
    types = {cid: ConnectionType(c.topic, msg.normalize_msgtype(c.msgtype), c.msgdef)
             for cid, c in scan.connections.items()}
    for known in types.values():
        bag.types.setdefault(known.topic, known.msgtype)
        bag.counts.setdefault(known.topic, 0)
    for cid, time_ns, raw in scan.messages:
        conn = types.get(cid)
        if conn is None:
            continue
        bag.counts[conn.topic] += 1
        if conn.topic in wanted:
            bag.add(conn.topic, time_ns, decoders.decode(conn, raw))
    kept = sum(bag.counts.values())
    lost = f"; {scan.damage}" if scan.damage else ""
    bag.lose(f"{path}: read record by record, as {why}{lost}; {kept} messages kept, "
             "how many were lost cannot be counted")
    return bag


def _streams(path: Path, specs: list[StreamSpec], bag: BagContent) -> dict[str, pd.DataFrame]:
    routed = [s for s in specs if s.topic_name() in bag.messages]
    missing = [s for s in specs if s.from_profile and s.topic and s.topic not in bag.types]
    if (missing or not routed) and bag.loss:
        raise IngestError(f"{bag.loss}; no message of the topics asked for could be read")
    if not bag.types:
        raise IngestError(f"{path}: the bag holds no message, on no topic")
    if missing:
        raise IngestError(f"{path}: no topic {missing[0].topic!r} for [{missing[0].stream}]; "
                          f"the bag has topics {sorted(bag.types)}")
    empty = [s for s in specs if s.from_profile and s.topic and s.topic not in bag.messages]
    if not routed and empty:
        raise IngestError(f"{path}: topic {empty[0].topic!r} for [{empty[0].stream}] holds no "
                          f"message (the bag counts {bag.counts.get(empty[0].topic_name(), 0)})")
    if not routed:
        raise IngestError(f"{path}: no message on a topic of the layout "
                          f"({sorted(s.topic_name() for s in specs)}); the bag has topics "
                          f"{sorted(bag.types)}; give a profile", option="profile")
    streams = {}
    for spec in routed:
        topic = spec.topic_name()
        where = f"{path}: topic {topic}"
        table = _table(bag.messages[topic], where)
        clocks = {"log_time": np.asarray(bag.times[topic], dtype=np.int64)}
        try:
            streams[spec.stream] = extract_stream(spec, table, where, clocks)
        except IngestError as err:
            raise IngestError(f"{err}; {ros2.type_hint(bag.types.get(topic))}") from err
    return streams


def _table(messages: list[Any], where: str) -> pa.Table:
    try:
        return pa.Table.from_pylist([to_record(m) for m in messages])
    except (pa.ArrowInvalid, pa.ArrowTypeError) as err:
        raise IngestError(f"{where}: messages disagree on a field's type: {err}") from err


def to_record(message: Any) -> dict[str, Any]:
    """A rosbags message (a dataclass) as nested dicts, arrays as lists, recursively."""
    record = {}
    for f in dataclasses.fields(message):
        if f.name.startswith("__"):  # rosbags' own __msgtype__, not a message field
            continue
        value = getattr(message, f.name)
        if dataclasses.is_dataclass(value):
            value = to_record(value)
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, list) and value and dataclasses.is_dataclass(value[0]):
            value = [to_record(item) for item in value]
        record[f.name] = value
    return record
