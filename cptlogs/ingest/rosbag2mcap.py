"""A ROS 2 bag's MCAP storage file whose QoS metadata is damaged in topics not mapped,
read with cptlogs' own MCAP record scanner.

rosbags parses the offered QoS profiles (YAML in the metadata of each channel record) of
every channel when it opens an MCAP storage file, so one flipped bit there stops the
whole bag, even in a topic nobody asked for; cptlogs needs no QoS.  When rosbags cannot
open a storage file, :func:`damaged_qos` finds the topics whose ``offered_qos_profiles``
do not parse as rosbags parses them (in the summary section, which rosbags reads without
checking its CRC, and in the data section).  When there are some, none of them mapped,
:func:`scanned_storage` reads the file with
:class:`~cptlogs.ingest.mcapscan.RecordScanner`, the MCAP reader's scanner (which uses
the summary only when its CRC proves it), provided that it finds no other damage.
"""

import io
import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from mcap.records import Channel, Schema

from cptlogs.errors import IngestError
from cptlogs.imports import optional_module
from cptlogs.ingest.mcapscan import MAGIC, RecordScanner, read_summary
from cptlogs.ingest.rosdecode import shown

QOS_KEY = "offered_qos_profiles"
"""The channel metadata key under which rosbag2 stores a topic's QoS profiles (YAML)."""
IDL_ENCODINGS = ("ros2idl", "omgidl")


def damaged_qos(path: Path) -> dict[str, str]:
    """Per topic of the MCAP file ``path`` with a channel record whose QoS profiles rosbags
    cannot parse, the reason (empty when every one parses or none can be read)."""
    metadata = optional_module("rosbags.rosbag2.metadata", "rosbags", "ros", "reading ROS bags")
    with open(path, "rb") as f:
        scanner = _scanner(f)
        records = scanner.messages() if scanner else ()
        channels = [*_summary_channels(path), *(r for r in records if type(r) is Channel)]
    damaged: dict[str, str] = {}
    for channel in channels:
        try:
            metadata.parse_qos(channel.metadata.get(QOS_KEY) or [])
        except Exception as err:  # rosbags' ReaderError, or what its YAML parser raises
            damaged.setdefault(channel.topic, shown(err))
    return damaged


def _summary_channels(path: Path) -> list[Channel]:
    """The summary section's channels as the ``mcap`` library reads them (no CRC check)."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
    except Exception:  # an unreadable summary holds no channel to blame
        return []
    return list(summary.channels.values()) if summary else []


def _scanner(f: io.BufferedReader) -> RecordScanner | None:
    """The record scanner of the open MCAP file ``f`` (None without the MCAP magic)."""
    if f.read(len(MAGIC)) != MAGIC:
        return None
    size = os.fstat(f.fileno()).st_size
    return RecordScanner(f, size, read_summary(f, size))


class ScannedStorage:
    """An MCAP storage file as cptlogs' scanner reads it, in the shape of an open rosbags
    reader (``connections``, ``messages(connections=...)``), for
    :func:`~cptlogs.ingest.rosdecode.read_topics`."""

    def __init__(self, path: Path, connections: list[Any]) -> None:
        self.path = path
        self.connections = connections

    def messages(self, connections: Iterable[Any]) -> Iterator[tuple[Any, int, bytes]]:
        """``(connection, log time ns, data)`` of every message on ``connections``, in file
        order (the file is scanned again)."""
        by_id = {c.id: c for c in connections}
        with open(self.path, "rb") as f:
            scanner = _scanner(f)
            if scanner is None:  # it scanned without damage when the storage was opened
                raise IngestError(f"{self.path}: the file changed while it was read")
            for record in scanner.messages():
                if type(record) is tuple and record[0].id in by_id:
                    yield by_id[record[0].id], record[2], record[4]


def scanned_storage(path: Path) -> ScannedStorage | None:
    """``path`` read by cptlogs' scanner, or None when the scan finds damage of its own (a
    damaged or recovered record, a message without a channel, the data section's CRC, no
    footer)."""
    with open(path, "rb") as f:
        scanner = _scanner(f)
        if scanner is None:
            return None
        channels: dict[int, Channel] = {}
        schemas: dict[int, Schema] = {}
        counts: dict[int, int] = {}
        for record in scanner.messages():
            if type(record) is tuple:
                counts[record[0].id] = counts.get(record[0].id, 0) + 1
            elif type(record) is Channel:
                channels.setdefault(record.id, record)
            elif type(record) is Schema:
                schemas.setdefault(record.id, record)
    if (scanner.damage or scanner.recovered or scanner.orphans or scanner.data_crc_mismatch
            or not scanner.ends_with_footer):
        return None
    return ScannedStorage(path, [_connection(c, schemas.get(c.schema_id), counts.get(c.id, 0))
                                 for c in channels.values()])


def _connection(channel: Channel, schema: Schema | None, count: int) -> Any:
    """The rosbags ``Connection`` of a channel record, as rosbags' MCAP storage makes it
    (no QoS: cptlogs reads none)."""
    interfaces = optional_module("rosbags.interfaces", "rosbags", "ros", "reading ROS bags")
    formats = interfaces.MessageDefinitionFormat
    fmt = (formats.NONE if schema is None or not schema.encoding
           else formats.IDL if schema.encoding in IDL_ENCODINGS else formats.MSG)
    msgdef = interfaces.MessageDefinition(fmt, schema.data.decode() if schema else "")
    return interfaces.Connection(channel.id, channel.topic, schema.name if schema else "",
                                 msgdef, "", count,
                                 interfaces.ConnectionExtRosbag2(channel.message_encoding, []),
                                 None)
