"""The input formats and how an input's format is recognised (content first, then suffix)."""

from pathlib import Path

from cptlogs.errors import IngestError
from cptlogs.ingest.ad2cp import Ad2cpReader
from cptlogs.ingest.alog import AlogReader
from cptlogs.ingest.csv import CsvReader
from cptlogs.ingest.mcap import McapReader
from cptlogs.ingest.pd0 import Pd0Reader
from cptlogs.ingest.rosbag import RosbagReader
from cptlogs.ingest.source import Reader

READERS: tuple[Reader, ...] = (McapReader(), Pd0Reader(), Ad2cpReader(), RosbagReader(),
                               CsvReader(), AlogReader())
"""In the order their content tests are tried: a ROS 2 bag folder before any folder (CSV)."""
HEAD_BYTES = 16


def detect(path: Path) -> Reader:
    """The reader of ``path``: by magic bytes, then by suffix; IngestError if none fits."""
    if not path.exists():
        raise IngestError(f"input {path} does not exist")
    head = b""
    if path.is_file():
        try:
            with open(path, "rb") as f:
                head = f.read(HEAD_BYTES)
        except OSError as err:
            raise IngestError(f"cannot read input {path}: {err.strerror}") from err
    for reader in READERS:
        if reader.sniff(path, head):
            return reader
    for reader in READERS:
        if path.name.lower().endswith(reader.suffixes):
            return reader
    names = ", ".join(r.name for r in READERS)
    raise IngestError(f"{path}: format not recognised (known: {names}); "
                      "see `cptlogs formats`")
