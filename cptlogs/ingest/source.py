"""The common interface of the input readers (one module per format).

A reader turns one input (file or folder) into an :class:`InputData`: raw
stream tables already in dataset units and conventions, but not yet cleaned,
merged or projected.  ``cptlogs.ingest.formats`` picks the reader by content
(magic bytes) or suffix.
"""

import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
import pandas as pd

from cptlogs.dataset.meta import Provenance
from cptlogs.errors import IngestError
from cptlogs.ingest.profile import Profile


def file_sha256(path: Path) -> str:
    """The SHA-256 (hex) of the file ``path``, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def file_provenance(path: Path, fmt: str, complete: bool, messages: int,
                    ignored: tuple[str, ...] = ()) -> Provenance:
    """The provenance entry of one file, with its SHA-256."""
    return Provenance(file=str(path), sha256=file_sha256(path), format=fmt,
                      complete=complete, messages=messages, ignored=ignored)


def file_bytes(path: Path) -> np.ndarray:
    """The bytes of ``path`` as a uint8 array; IngestError when it cannot be read."""
    try:
        return np.fromfile(path, dtype=np.uint8)
    except OSError as err:
        raise IngestError(f"cannot read {path}: {err.strerror}") from err


Progress = Callable[[int], None]
"""Called with the number of input bytes consumed since the last call."""


@dataclass(frozen=True)
class RecordOrder:
    """How an input's records lie in its file, which says whether a log being written can
    be read from a point on (``cptlogs.watch.window``).  Times are int64 ns since the
    epoch, before any time offset: ``first_ns``, the first record read; ``last_ns``, the
    latest; ``ordered``: no record is earlier than one before it in the file; ``reach_ns``:
    a row takes values from records at most this long before it; ``local``: nothing is
    chosen from the whole file (each alog variable published by one app only; an MCAP
    file being recorded, read without damage); ``sources``: what the records were taken
    from (an alog's ``(variable, app)`` pairs, a CSV file's ``(file name, "column:type")``
    pairs, an MCAP file's ``(topic, schema name)`` pairs), which a part of the file read
    alone must take alike.  ``files``: for an input of several files (a CSV folder), each
    file's name and its own order; the fields above then sum them up (the earliest
    first, the latest last, all ordered and local, every source).  ``final_ns``: rows
    at or after this time may still change when records are appended (a PD0 file's
    velocity from GGA positions takes the next fix); ``None``: none.  ``clock``: for a
    reader that corrects its clock from the file's GPS fixes (PD0), each fix's
    instrument time and its GPS UTC minus the instrument clock (ns), in file order: the
    correction is the median over all of them
    (:func:`cptlogs.ingest.pd0.clock_offset_ns`), so a part of the file read alone
    takes it pinned (``[flow] gps_clock_offset_s``)."""

    first_ns: int
    last_ns: int
    ordered: bool
    reach_ns: int
    local: bool
    sources: tuple[tuple[str, str], ...] = ()
    files: tuple[tuple[str, "RecordOrder"], ...] = ()
    final_ns: int | None = None
    clock: tuple[tuple[int, int], ...] = ()


@dataclass
class InputData:
    """What one input yields: raw streams, its ``cpt`` metadata, provenance and notes.

    A raw stream is a DataFrame with ``time_ns`` (int64, ns since the Unix epoch,
    UTC, before the profile's ``time_offset_s``) and the stream's dataset-unit
    columns: nav ``lat``, ``lon`` and/or ``x_m``, ``y_m``, optionally ``depth_m``,
    ``altitude_m``, ``heading_deg`` (compass), ``speed_mps``; flow ``east_mps``,
    ``north_mps``; chem ``value`` (in ``chem.units``); behavior ``mode``.

    ``provenance`` has one entry per file read (a CSV folder has several).

    ``metadata`` holds the ``[mission]`` keys the input itself carries (an MCAP
    ``cpt`` record, a CSV folder's ``mission.toml``); ``notes`` are one-line
    facts for the ingest summary (dropped ensembles, bins used, ...).
    Streams named in ``fallback`` are used only when no other input holds them
    (e.g. the GPS fixes of an ADCP file when a vehicle log has its own nav).
    ``flow_profile`` (ADCP files) holds every cell of every ensemble: ``time_ns``,
    ``cell``, ``range_m``, ``east_mps``, ``north_mps``, ``up_mps``, ``good``,
    ``used`` (the ``flow_profile`` table of ``docs/dataset.md`` before cleaning).
    ``frame_lost`` says why the input's own origin is unknown although it had one
    (a damaged metadata record): ingest then needs the origin given explicitly.
    ``order`` says how the records lie in the file (None: the reader does not say).
    """

    provenance: list[Provenance]
    streams: dict[str, pd.DataFrame] = field(default_factory=dict)
    metadata: dict[str, object] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    fallback: frozenset[str] = frozenset()
    frame_lost: str | None = None
    flow_profile: pd.DataFrame | None = None
    order: RecordOrder | None = None


class Reader(Protocol):
    """One input format: a name, a content/suffix test and a read function."""

    name: str
    description: str

    @property
    def suffixes(self) -> tuple[str, ...]:
        """The suffixes of this format's files (read-only, so a reader's own tuple fits)."""
        ...
    def sniff(self, path: Path, head: bytes) -> bool:
        """Whether the content says ``path`` is this format (``head``: its first bytes).

        Suffixes are only a fallback, tried when no reader recognises the content.
        """
        ...

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        """Read every stream of ``profile`` this input holds."""
        ...
