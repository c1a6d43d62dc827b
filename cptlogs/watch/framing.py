"""Where the complete records of a file being written end.

A writer appends records one after another, and a reader that looks in the middle of a
write sees the last one cut.  A :class:`Framer` is told the bytes that followed the
last complete record and answers how many of them are whole records: lines ending in a
newline for text (an alog, CSV, TOML), whole top-level records for MCAP (opcode, length,
body; the footer only with the closing magic), whole ensembles for RDI PD0 (their
length field plus the checksum).  Everything after is held back until it is complete.
A format without framing here (gzip, AD2CP, ROS bags) is passed through as written:
its reader's own handling of a file cut short applies.
"""

import struct

MCAP_MAGIC = b"\x89MCAP0\r\n"
PD0_HEADER = b"\x7f\x7f"
MCAP_FOOTER = 0x02
MCAP_RECORD_HEAD = 9
"""An MCAP record's opcode (1 byte) and body length (uint64 little-endian)."""
MAX_RECORD_BYTES = 1 << 32
"""An MCAP record declaring more than this is damage: from it on the bytes are passed
through as written (the reader's scanner reads through damage)."""
SNIFF_BYTES = 16
"""How many bytes at the start of a file say which format it is."""


class Framer:
    """The complete part of the bytes that follow the last complete record."""

    name = "bytes"

    def complete(self, pending: bytes) -> int:
        """How many leading bytes of ``pending`` are whole records."""
        return len(pending)


class LineFramer(Framer):
    """Text: whole lines, up to the last newline."""

    name = "lines"

    def complete(self, pending: bytes) -> int:
        return pending.rfind(b"\n") + 1


class McapFramer(Framer):
    """MCAP: the magic, then whole top-level records; the footer with the closing magic."""

    name = "mcap"

    def __init__(self) -> None:
        self.started = False
        self.damaged = False

    def complete(self, pending: bytes) -> int:
        if self.damaged:
            return len(pending)
        end = 0
        if not self.started:
            if len(pending) < len(MCAP_MAGIC):
                return 0
            self.started, end = True, len(MCAP_MAGIC)
        while len(pending) - end >= MCAP_RECORD_HEAD:
            opcode, length = struct.unpack_from("<BQ", pending, end)
            if length > MAX_RECORD_BYTES:
                self.damaged = True
                return len(pending)
            stop = end + MCAP_RECORD_HEAD + length
            if opcode == MCAP_FOOTER:
                stop += len(MCAP_MAGIC)
            if stop > len(pending):
                break
            end = stop
        return end


class Pd0Framer(Framer):
    """RDI PD0: whole ensembles (``0x7F 0x7F``, a uint16 length that counts every byte
    but the two of the checksum).  Bytes before an ensemble header pass with it."""

    name = "pd0"

    def complete(self, pending: bytes) -> int:
        end = 0
        while True:
            start = pending.find(PD0_HEADER, end)
            if start < 0 or len(pending) - start < 4:
                return end
            (length,) = struct.unpack_from("<H", pending, start + 2)
            stop = start + max(length, 4) + 2
            if stop > len(pending):
                return end
            end = stop


def framer_for(head: bytes, name: str) -> Framer | None:
    """The framer for a file whose first bytes are ``head`` and whose name is ``name``;
    ``None`` while fewer than :data:`SNIFF_BYTES` bytes say what it is."""
    if head.startswith(MCAP_MAGIC):
        return McapFramer()
    if head.startswith(PD0_HEADER):
        return Pd0Framer()
    if len(head) < SNIFF_BYTES and (MCAP_MAGIC.startswith(head) or PD0_HEADER.startswith(head)):
        return None
    if name.lower().endswith((".gz", ".bag", ".db3", ".ad2cp")) or b"\0" in head:
        return Framer()
    if len(head) < SNIFF_BYTES and b"\n" not in head:
        return None
    return LineFramer()
