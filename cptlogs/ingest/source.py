"""The common interface of the input readers (one module per format).

A reader turns one input (file or folder) into an :class:`InputData`: raw
stream tables already in dataset units and conventions, but not yet cleaned,
merged or projected.  ``cptlogs.ingest.formats`` picks the reader by content
(magic bytes) or suffix.
"""

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import pandas as pd

from cptlogs.dataset.meta import Provenance
from cptlogs.ingest.profile import Profile

# Raw stream columns: ``time_ns`` (int64, ns since the Unix epoch, UTC, before
# the profile's ``time_offset_s``) plus, per stream, the dataset-unit columns
# below; nav has lat/lon or x_m/y_m (or both).
RAW_COLUMNS: dict[str, tuple[str, ...]] = {
    "nav": ("lat", "lon", "x_m", "y_m", "depth_m", "altitude_m", "heading_deg", "speed_mps"),
    "flow": ("east_mps", "north_mps"),
    "chem": ("value",),
    "behavior": ("mode",),
}

Progress = Callable[[int], None]
"""Called with the number of input bytes consumed since the last call."""


@dataclass
class InputData:
    """What one input yields: raw streams, its ``cpt`` metadata, provenance and notes.

    ``metadata`` holds the ``[mission]`` keys the input itself carries (an MCAP
    ``cpt`` record, a CSV folder's ``mission.toml``); ``notes`` are one-line
    facts for the ingest summary (dropped ensembles, bins used, ...).
    """

    provenance: Provenance
    streams: dict[str, pd.DataFrame] = field(default_factory=dict)
    metadata: dict[str, object] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


class Reader(Protocol):
    """One input format: a name, a content/suffix test and a read function."""

    name: str
    description: str

    def sniff(self, path: Path, head: bytes) -> bool:
        """Whether ``path`` (whose first bytes are ``head``; empty for folders) is this format."""
        ...

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        """Read every stream of ``profile`` this input holds."""
        ...
