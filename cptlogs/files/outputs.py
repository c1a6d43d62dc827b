"""What an output may replace: the one check every writer and command makes before writing.

An output is a file or a directory.  A new path is always writable.  An
existing one is replaced only with ``force``, and only when cptlogs wrote it:

- a file must be a regular file carrying cptlogs' stamp for its format (a
  Parquet key-value entry, a PNG text chunk, SVG/PDF creator metadata, a GIF
  comment, an HTML ``<meta name="generator">``, the MCAP header's library, a
  Markdown or XML comment, a JSON key, a NetCDF global attribute); :class:`FileOutput`
  knows where to look;
- a directory must carry its kind's marker (a mission's ``mission.json``) and
  hold nothing but the entries listed in its manifest (:data:`MANIFEST`, written
  by :func:`cptlogs.files.atomic.atomic_dir`); an empty directory holds nothing to lose.

Whatever ``force`` says, an output is refused when it is, holds or lies inside
an input of the command, when it is a symbolic link, when it is the current
directory or one of its parents, and when its name is too long for the
temporary sibling it is written into first, and while another process is
replacing it (:mod:`cptlogs.files.journal`).  Every problem raises
:class:`~cptlogs.errors.OutputError` naming the path.
"""

import json
import os
import stat
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from cptlogs.errors import OutputError, OutputExistsError
from cptlogs.files.journal import refuse_if_replacing
from cptlogs.files.textfiles import loads

GENERATOR = "cptlogs"
"""The stamp's value in every file output (no version: outputs stay byte-identical)."""
PARQUET_KEY = b"cptlogs.writer"
"""The Parquet key-value metadata entry holding :data:`GENERATOR`."""
MANIFEST = ".cptlogs-output.json"
"""The file in each directory output listing the entries cptlogs wrote there."""
MAX_NAME_BYTES = 200
"""Longest output name: the temporary siblings add up to 55 bytes to the 255 a name may have."""
SCAN_BYTES = 4096
"""How far from the start (or end, for PDF and Markdown) a stamp is looked for."""


@dataclass(frozen=True)
class FileOutput:
    """A kind of file output: what it is called and how cptlogs' stamp is recognised."""

    description: str
    stamped: Callable[[Path], bool]

    def problem(self, path: Path) -> str | None:
        """Why the existing ``path`` may not be replaced by this output (``None``: it may)."""
        mode = os.lstat(path).st_mode
        if stat.S_ISDIR(mode):
            return "is a directory, not a file"
        if not stat.S_ISREG(mode):
            return "is not a regular file"
        if not self.stamped(path):
            return f"is not {self.description} written by cptlogs"
        return None


@dataclass(frozen=True)
class DirOutput:
    """A kind of directory output: its marker, and the entries one written before
    manifests existed may hold (``legacy``; ``None``: such directories are not ours)."""

    description: str
    marker: Callable[[Path], bool]
    legacy: Callable[[Path], set[str]] | None = None

    def problem(self, path: Path) -> str | None:
        """Why the existing ``path`` may not be replaced by this output (``None``: it may)."""
        if not stat.S_ISDIR(os.lstat(path).st_mode):
            return "is a file, not a directory"
        entries = set(os.listdir(path))
        if not entries:
            return None
        if not self.marker(path):
            return f"is not {self.description} (it holds {_some(sorted(entries))})"
        owned = read_manifest(path)
        if owned is None and self.legacy is not None:
            owned = self.legacy(path)
        if owned is None:
            return f"has no {MANIFEST}, so it is not {self.description} cptlogs wrote"
        foreign = sorted(entries - owned - {MANIFEST})
        if foreign:
            return f"holds {_some(foreign)}, which cptlogs did not write"
        return None


def _some(names: list[str]) -> str:
    """The first of ``names`` and how many more there are."""
    more = f" and {len(names) - 1} more" if len(names) > 1 else ""
    return f"{names[0]!r}{more}"


ANY_FILE = FileOutput("a file", lambda path: True)
"""A file inside a directory output cptlogs owns (e.g. a campaign's parts): any regular file."""


def check_output(target: Path | str, kind: FileOutput | DirOutput, force: bool = False,
                 inputs: Iterable[Path | str] = ()) -> Path:
    """``target`` as a Path if writing it is allowed; raises :class:`OutputError` otherwise.

    ``inputs`` are the paths the command reads: the output may not be, hold or
    lie inside any of them.  A replace of ``target`` in progress raises
    :class:`~cptlogs.errors.ReplaceInProgressError`.  An existing ``target`` raises
    :class:`OutputExistsError` without ``force``, and :class:`OutputError` when it is
    not an output of ``kind`` that cptlogs wrote.
    """
    target = Path(target)
    try:
        _check_name(target)
        check_not_input(target, inputs)
        refuse_if_replacing(target)
        try:
            mode = os.lstat(target).st_mode
        except FileNotFoundError:
            return target
        if stat.S_ISLNK(mode):
            raise OutputError(f"{target} is a symbolic link: cptlogs writes no output through "
                              "a link; give the real path or another one")
        if not force:
            raise OutputExistsError(f"{target} already exists: choose another path, or "
                                    "replace it with force")
        problem = kind.problem(target)
    except OSError as err:
        raise os_error(target, err) from err
    if problem:
        raise OutputError(f"{target} {problem}: cptlogs replaces only {kind.description} "
                          "it wrote itself; move it away or choose another path")
    return target


def check_not_input(target: Path | str, inputs: Iterable[Path | str]) -> None:
    """Raise :class:`OutputError` if ``target`` is, holds or lies inside one of ``inputs``
    (symbolic links resolved), force or not; ``inputs`` may name the command's other
    outputs too."""
    out = Path(target).resolve()
    for given in inputs:
        inp = Path(given).resolve()
        if out == inp or out in inp.parents or inp in out.parents:
            raise OutputError(f"{target} is, holds or lies inside {given}, which this command "
                              "also reads or writes: write the output somewhere else")


def _check_name(target: Path) -> None:
    absolute = Path(os.path.abspath(target))
    cwd = Path.cwd()
    if absolute == cwd or absolute in cwd.parents or not absolute.name:
        raise OutputError(f"{str(target)!r} is the current directory or one of its parents: "
                          "name a new file or directory as the output")
    size = len(os.fsencode(absolute.name))
    if size > MAX_NAME_BYTES:
        raise OutputError(f"{target}: the name is {size} bytes long, more than the "
                          f"{MAX_NAME_BYTES} an output name may have; choose a shorter one")


def os_error(target: Path, err: OSError, doing: str = "write") -> OutputError:
    """The :class:`OutputError` of an operating-system error while ``doing`` ``target``."""
    where = f" ({err.filename})" if err.filename and str(err.filename) != str(target) else ""
    return OutputError(f"cannot {doing} {target}: {err.strerror or err}{where}")


def read_manifest(path: Path) -> set[str] | None:
    """The entries the manifest of directory ``path`` lists, ``None`` without a valid one."""
    try:
        doc = loads((path / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("written_by") != GENERATOR:
        return None
    entries = doc.get("entries")
    if not isinstance(entries, list) or not all(isinstance(e, str) for e in entries):
        return None
    return set(entries)


def write_manifest(path: Path) -> None:
    """List the entries of directory ``path`` in its manifest (sorted: the same bytes each run)."""
    entries = sorted(set(os.listdir(path)) - {MANIFEST})
    text = json.dumps({"written_by": GENERATOR, "entries": entries}, indent=2)
    (path / MANIFEST).write_text(text + "\n", encoding="utf-8")


def stamp_parquet(table: pa.Table) -> pa.Table:
    """``table`` with cptlogs' stamp in its key-value metadata."""
    return table.replace_schema_metadata({**(table.schema.metadata or {}),
                                          PARQUET_KEY: GENERATOR.encode()})


def _parquet_stamped(path: Path) -> bool:
    try:
        meta = pq.read_metadata(path).metadata or {}
    except (OSError, pa.ArrowException):
        return False
    return meta.get(PARQUET_KEY) == GENERATOR.encode()


def _bytes_near(signature: bytes, end: bool = False) -> Callable[[Path], bool]:
    """A stamp check: ``signature`` within :data:`SCAN_BYTES` of the file's start (or end)."""
    def stamped(path: Path) -> bool:
        with open(path, "rb") as f:
            if end:
                f.seek(max(0, os.fstat(f.fileno()).st_size - SCAN_BYTES))
            return signature in f.read(SCAN_BYTES)
    return stamped


HTML_META = f'<meta name="generator" content="{GENERATOR}">'
"""The stamp line of an HTML report's head."""
MARKDOWN_STAMP = f"<!-- written by {GENERATOR} -->"
"""The last line of a Markdown output."""
MCAP_LIBRARY = f"{GENERATOR} export"
"""The library field of an MCAP output's header."""

PARQUET = FileOutput("a Parquet file", _parquet_stamped)
PNG = FileOutput("a PNG figure", _bytes_near(b"tEXtSoftware\0" + GENERATOR.encode()))
SVG = FileOutput("an SVG figure", _bytes_near(f"<dc:title>{GENERATOR}</dc:title>".encode()))
PDF = FileOutput("a PDF figure", _bytes_near(f"/Creator ({GENERATOR})".encode(), end=True))
GIF = FileOutput("a GIF animation",
                 _bytes_near(b"\x21\xfe" + bytes([len(GENERATOR)]) + GENERATOR.encode()))
HTML = FileOutput("an HTML report", _bytes_near(HTML_META.encode()))
MCAP = FileOutput("an MCAP log", _bytes_near(len(MCAP_LIBRARY).to_bytes(4, "little")
                                          + MCAP_LIBRARY.encode()))
MARKDOWN = FileOutput("a Markdown file", _bytes_near(MARKDOWN_STAMP.encode(), end=True))
JSON = FileOutput("a JSON file", _bytes_near(f'"generator": "{GENERATOR}"'.encode()))
KML = FileOutput("a KML file", _bytes_near(MARKDOWN_STAMP.encode()))
"""A KML file: the Markdown stamp, an XML comment, right after the XML declaration."""
