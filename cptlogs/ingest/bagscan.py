"""A ROS 1 bag (format 2.0) read record by record from its start, without its index.

``rosbags`` reads a bag through the index written when recording stops; a bag
cut short (power lost while recording) has none, and a damaged one may have a
broken one.  :func:`scan_bag` walks the records instead, as ``rosbag reindex``
does: connection records and message data records, inside chunks (``none``,
``bz2``, ``lz4``) or not, and stops at the first record that does not read,
saying where.  Every message before that point is kept.
"""

import bz2
import struct
from dataclasses import dataclass, field
from pathlib import Path

MAGIC = b"#ROSBAG V2.0\n"
OP_MESSAGE, OP_CHUNK, OP_CONNECTION = 0x02, 0x05, 0x07
MAX_RECORD_BYTES = 1 << 30
"""A header or data length past this (1 GiB) is damage, not a record."""


@dataclass(frozen=True)
class BagConnection:
    """A connection record: its id, topic, message type and message definition text."""

    id: int
    topic: str
    msgtype: str
    msgdef: str


@dataclass
class BagScan:
    """What a scan found: connections by id, messages (connection id, time ns, raw bytes),
    and where and why it stopped early (``damage``, ``None`` when it read to the end)."""

    connections: dict[int, BagConnection] = field(default_factory=dict)
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)
    damage: str | None = None


class _Damage(Exception):
    """A record that does not read."""


def scan_bag(path: Path) -> BagScan:
    """Every connection and message of the ROS 1 bag ``path`` up to its first damage."""
    data = path.read_bytes()
    result = BagScan()
    if not data.startswith(MAGIC):
        result.damage = "no ROS 1 bag magic at the start"
        return result
    pos = len(MAGIC)
    while pos < len(data):
        try:
            pos = _record(data, pos, result, inside_chunk=False)
        except _Damage as err:
            result.damage = f"damaged or cut short in the record at byte {pos} ({err})"
            break
    return result


def _record(data: bytes, pos: int, result: BagScan, inside_chunk: bool) -> int:
    header, pos = _block(data, pos, "record header")
    fields = _fields(header)
    body, pos = _block(data, pos, "record data")
    op = fields.get("op", b"\xff")[:1]
    if op == bytes([OP_CHUNK]) and not inside_chunk:
        _chunk(fields, body, result)
    elif op == bytes([OP_CONNECTION]):
        _connection(fields, body, result)
    elif op == bytes([OP_MESSAGE]):
        conn, time_ns = _u32(fields, "conn"), _time(fields)
        result.messages.append((conn, time_ns, body))
    return pos


def _chunk(fields: dict[str, bytes], body: bytes, result: BagScan) -> None:
    compression = fields.get("compression", b"").decode("latin-1")
    try:
        if compression == "bz2":
            body = bz2.decompress(body)
        elif compression == "lz4":
            from lz4.frame import decompress  # a dependency of rosbags

            body = decompress(body)
        elif compression != "none":
            raise _Damage(f"chunk compression {compression!r} is unknown")
    except (OSError, ValueError, RuntimeError) as err:
        raise _Damage(f"chunk does not decompress: {err}") from err
    pos = 0
    while pos < len(body):
        try:
            pos = _record(body, pos, result, inside_chunk=True)
        except _Damage as err:
            raise _Damage(f"its chunk data, at byte {pos}: {err}") from err


def _connection(fields: dict[str, bytes], body: bytes, result: BagScan) -> None:
    info = _fields(body)
    try:
        conn = BagConnection(_u32(fields, "conn"), fields["topic"].decode(),
                             info["type"].decode(), info["message_definition"].decode())
    except (KeyError, UnicodeDecodeError) as err:
        raise _Damage(f"connection record lacks {err}") from err
    result.connections.setdefault(conn.id, conn)


def _block(data: bytes, pos: int, what: str) -> tuple[bytes, int]:
    if pos + 4 > len(data):
        raise _Damage(f"{what} length cut off")
    (size,) = struct.unpack_from("<I", data, pos)
    if size > MAX_RECORD_BYTES or pos + 4 + size > len(data):
        raise _Damage(f"{what} of {size} bytes runs past the end")
    return data[pos + 4:pos + 4 + size], pos + 4 + size


def _fields(header: bytes) -> dict[str, bytes]:
    fields, pos = {}, 0
    while pos < len(header):
        value, pos = _block(header, pos, "header field")
        name, sep, rest = value.partition(b"=")
        if not sep:
            raise _Damage("header field without '='")
        fields[name.decode("latin-1")] = rest
    return fields


def _u32(fields: dict[str, bytes], name: str) -> int:
    value = fields.get(name, b"")
    if len(value) != 4:
        raise _Damage(f"field {name!r} is not 4 bytes")
    return struct.unpack("<I", value)[0]


def _time(fields: dict[str, bytes]) -> int:
    value = fields.get("time", b"")
    if len(value) != 8:
        raise _Damage("field 'time' is not 8 bytes")
    sec, nsec = struct.unpack("<II", value)
    return sec * 1_000_000_000 + nsec
