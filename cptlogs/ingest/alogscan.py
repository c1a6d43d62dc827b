"""The text layout of a MOOS-IvP alog: its ``%%`` header, its lines, gzip, a cut-short end.

pLogger writes a header of ``%%`` lines, one of them ``%% LOGSTART <epoch
seconds>``, then one line per logged publication: ``TIME VARIABLE SOURCE VALUE``
separated by blanks, TIME in seconds after LOGSTART, VALUE the rest of the line
(a number, or text that may hold blanks).  The file is read in blocks of
:data:`BLOCK_BYTES` (decompressed on the fly when it starts with the gzip magic)
and each block of whole lines goes through one numba pass that finds the fields
of every line and keeps the lines of the variables asked for; Arrow parses their
numbers.  Bytes are not decoded here: names and numbers are ASCII, text values
are decoded by the reader.
"""

import gzip
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from cptlogs.errors import IngestError

GZIP_MAGIC = b"\x1f\x8b"
BLOCK_BYTES = 8 << 20
"""Bytes read (and, for gzip, decompressed) at a time."""
HEAD_BYTES = 4096
"""How much of the (decompressed) start is searched for the ``%% LOGSTART`` line."""
LOGSTART = b"LOGSTART"
_NL, _SP, _TAB, _CR = 10, 32, 9, 13


def head_text(path: Path, size: int = HEAD_BYTES) -> bytes:
    """The first ``size`` bytes of ``path``, decompressed when it is gzip; b"" if unreadable."""
    try:
        with open(path, "rb") as f:
            raw = f.read(size)
            if not raw.startswith(GZIP_MAGIC):
                return raw
            f.seek(0)
            with gzip.GzipFile(fileobj=f) as gz:
                return _read_some(gz, size)
    except OSError:
        return b""


def _read_some(gz: gzip.GzipFile, size: int) -> bytes:
    """Up to ``size`` decompressed bytes; what was decompressed before damage or a cut end."""
    out = b""
    try:
        while len(out) < size:
            piece = gz.read(512)
            if not piece:
                break
            out += piece
    except (OSError, EOFError, zlib.error):
        pass
    return out


def is_alog(head: bytes) -> bool:
    """Whether ``head`` opens with ``%%`` header lines, one of which holds ``LOGSTART``."""
    if not head.lstrip(b" \t\r\n").startswith(b"%%"):
        return False
    return any(line.lstrip().startswith(b"%%") and LOGSTART in line
               for line in head.split(b"\n"))


def header_bytes(head: bytes) -> int:
    """The length of the ``%%`` header lines (and blank lines) that open ``head``: what a
    part of the log read alone needs before its lines."""
    end = 0
    while (stop := head.find(b"\n", end)) >= 0:
        line = head[end:stop].strip()
        if line and not line.startswith(b"%%"):
            break
        end = stop + 1
    return end


def logstart_ns(head: bytes, path: Path) -> int:
    """LOGSTART of the header, in integer ns since the epoch (exact in the decimal digits)."""
    for line in head.split(b"\n"):
        words = line.replace(b"%", b" ").replace(b":", b" ").split()
        if len(words) >= 2 and words[0] == LOGSTART:
            return _decimal_ns(words[1], path)
        if line.strip() and not line.lstrip().startswith(b"%%"):
            break
    raise IngestError(f"{path}: not a MOOS alog: no '%% LOGSTART' line in its header")


def _decimal_ns(word: bytes, path: Path) -> int:
    whole, _, frac = word.partition(b".")
    if not (whole.isdigit() and (frac.isdigit() or not frac)) or len(whole) > 11:
        raise IngestError(f"{path}: LOGSTART {word.decode('latin-1')!r} is not epoch seconds")
    return int(whole) * 1_000_000_000 + int((frac + b"000000000")[:9])


@dataclass
class Lines:
    """The kept lines of one block: variable index, line number and field byte ranges."""

    var: np.ndarray
    line: np.ndarray
    time: pa.Array
    source: pa.Array
    value: pa.Array
    numeric: np.ndarray


@dataclass
class ScanResult:
    """What a pass over a file found: the kept lines and every problem, for the notes."""

    blocks: list[Lines] = field(default_factory=list)
    lines: int = 0
    malformed: int = 0
    first_malformed: int = -1
    cut_at: int | None = None
    """The line number (1-based) of an unterminated last line, which is not read."""
    stream_problem: str | None = None


def scan(path: Path, names: list[str], progress=None) -> ScanResult:
    """Every line of ``path`` whose variable is one of ``names``; see :class:`ScanResult`."""
    wanted = [n.encode() for n in names]
    table = np.frombuffer(b"".join(wanted), dtype=np.uint8) if wanted else np.empty(0, np.uint8)
    offsets = np.cumsum([0, *map(len, wanted)]).astype(np.int64)
    result = ScanResult()
    carry, consumed = b"", 0
    try:
        for raw_bytes, data in _blocks(path, result):
            block = carry + data if carry else data
            end = block.rfind(b"\n") + 1
            carry = block[end:]
            if end:
                _scan_block(np.frombuffer(block, np.uint8, count=end), table, offsets, result)
            if progress is not None:
                progress(raw_bytes - consumed)
                consumed = raw_bytes
    except OSError as err:
        raise IngestError(f"cannot read {path}: {err.strerror}") from err
    if carry.strip():
        result.cut_at = result.lines + 1
    return result


def _blocks(path: Path, result: ScanResult) -> Iterator[tuple[int, bytes]]:
    """(raw bytes read so far, next decompressed block) until the end or a gzip problem."""
    with open(path, "rb") as f:
        gzipped = f.read(2) == GZIP_MAGIC
        f.seek(0)
        if not gzipped:
            while data := f.read(BLOCK_BYTES):
                yield f.tell(), data
            return
        yield from _gunzip(f, result)


def _gunzip(f, result: ScanResult) -> Iterator[tuple[int, bytes]]:
    """Decompress member after member; damage or a cut end stops with ``stream_problem`` set."""
    inflate, pending = zlib.decompressobj(wbits=31), False
    while raw := f.read(BLOCK_BYTES // 4):
        while raw:
            try:
                data = inflate.decompress(raw)
            except zlib.error as err:
                result.stream_problem = f"the gzip data is damaged before byte {f.tell()} ({err})"
                return
            pending = not inflate.eof
            yield f.tell(), data
            raw = b""
            if inflate.eof:
                raw = inflate.unused_data
                inflate = zlib.decompressobj(wbits=31)
    if pending:
        result.stream_problem = "the gzip stream ends early (the file is cut short)"


def _scan_block(buf: np.ndarray, table: np.ndarray, offsets: np.ndarray, result: ScanResult
                ) -> None:
    out, counts = _kernel(buf, table, offsets)
    var, line, t0, t1, s0, s1, v0, v1, numeric = out
    if counts[1] and result.first_malformed < 0:
        result.first_malformed = result.lines + int(counts[2]) + 1
    result.malformed += int(counts[1])
    if len(var):
        line = line + result.lines + 1
        result.blocks.append(Lines(var=var, line=line, time=_strings(buf, t0, t1),
                                   source=_strings(buf, s0, s1), value=_strings(buf, v0, v1),
                                   numeric=numeric))
    result.lines += int(counts[0])


def _strings(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> pa.Array:
    """The byte ranges as an Arrow binary array (no decoding)."""
    data, offsets = _gather(buf, starts, ends)
    return pa.LargeBinaryArray.from_buffers(pa.large_binary(), len(starts),
                                            [None, pa.py_buffer(offsets), pa.py_buffer(data)])


def numbers(array: pa.Array) -> np.ndarray:
    """ASCII decimal numbers (checked by the kernel) as float64, correctly rounded."""
    return pc.cast(array.cast(pa.large_string()), pa.float64()).to_numpy(zero_copy_only=False)


@numba.njit(cache=True)
def _is_blank(c: int) -> bool:
    return c in (_SP, _TAB, _CR)


@numba.njit(cache=True)
def _digits(buf: np.ndarray, i: int, b: int) -> int:
    """The end of the run of ASCII digits starting at ``i`` (before ``b``)."""
    while i < b and 48 <= buf[i] <= 57:
        i += 1
    return i


@numba.njit(cache=True)
def _sign(buf: np.ndarray, i: int, b: int) -> int:
    """``i`` past an optional ``+`` or ``-``."""
    return i + 1 if i < b and (buf[i] == 43 or buf[i] == 45) else i


@numba.njit(cache=True)
def _is_number(buf: np.ndarray, a: int, b: int) -> bool:
    """``[+-]? (digits [. digits?] | . digits) ([eE] [+-]? digits)?`` exactly spans a..b."""
    i = _sign(buf, a, b)
    j = _digits(buf, i, b)
    digits = j - i
    if j < b and buf[j] == 46:
        k = _digits(buf, j + 1, b)
        digits += k - j - 1
        j = k
    if digits == 0:
        return False
    if j < b and (buf[j] == 101 or buf[j] == 69):
        i = _sign(buf, j + 1, b)
        j = _digits(buf, i, b)
        if j == i:
            return False
    return j == b


@numba.njit(cache=True)
def _field(buf: np.ndarray, i: int, end: int) -> int:
    """The end of the field starting at ``i`` (the first blank or ``end``)."""
    while i < end and not _is_blank(buf[i]):
        i += 1
    return i


@numba.njit(cache=True)
def _skip(buf: np.ndarray, i: int, end: int) -> int:
    while i < end and _is_blank(buf[i]):
        i += 1
    return i


@numba.njit(cache=True)
def _match(buf: np.ndarray, a: int, b: int, table: np.ndarray, offsets: np.ndarray) -> int:
    """The index of the name buf[a:b] in the table, or -1."""
    for k in range(len(offsets) - 1):
        n = offsets[k + 1] - offsets[k]
        if n != b - a:
            continue
        same = True
        for j in range(n):
            if buf[a + j] != table[offsets[k] + j]:
                same = False
                break
        if same:
            return k
    return -1


@numba.njit(cache=True)
def _kernel(buf, table, offsets):
    """One pass over whole lines: the kept lines' fields and (lines, malformed, first bad)."""
    n_lines = 0
    for c in buf:
        if c == _NL:
            n_lines += 1
    var = np.empty(n_lines, np.int32)
    line = np.empty(n_lines, np.int64)
    pos = np.empty((6, n_lines), np.int64)
    numeric = np.empty(n_lines, np.bool_)
    kept, malformed, first_bad, start, row = 0, 0, -1, 0, 0
    for stop in range(len(buf)):
        if buf[stop] != _NL:
            continue
        i = _skip(buf, start, stop)
        a = i
        if i < stop and not (buf[i] == 37 and i + 1 < stop and buf[i + 1] == 37):
            t1 = _field(buf, a, stop)
            s0 = _skip(buf, t1, stop)
            s1 = _field(buf, s0, stop)
            r0 = _skip(buf, s1, stop)
            r1 = _field(buf, r0, stop)
            if r0 == r1 or not _is_number(buf, a, t1):
                malformed += 1
                if first_bad < 0:
                    first_bad = row
            else:
                k = _match(buf, s0, s1, table, offsets)
                if k >= 0:
                    v0 = _skip(buf, r1, stop)
                    v1 = stop
                    while v1 > v0 and _is_blank(buf[v1 - 1]):
                        v1 -= 1
                    var[kept] = k
                    line[kept] = row
                    pos[0, kept], pos[1, kept], pos[2, kept] = a, t1, r0
                    pos[3, kept], pos[4, kept], pos[5, kept] = r1, v0, v1
                    numeric[kept] = _is_number(buf, v0, v1)
                    kept += 1
        start = stop + 1
        row += 1
    p = pos[:, :kept]
    out = (var[:kept], line[:kept], p[0].copy(), p[1].copy(), p[2].copy(), p[3].copy(),
           p[4].copy(), p[5].copy(), numeric[:kept])
    return out, np.array([n_lines, malformed, first_bad], np.int64)


@numba.njit(cache=True)
def _gather(buf, starts, ends):
    total = 0
    for k in range(len(starts)):
        total += ends[k] - starts[k]
    data = np.empty(total, np.uint8)
    offsets = np.empty(len(starts) + 1, np.int64)
    offsets[0] = 0
    at = 0
    for k in range(len(starts)):
        for j in range(starts[k], ends[k]):
            data[at] = buf[j]
            at += 1
        offsets[k + 1] = at
    return data, offsets
