"""cptlogs: chemical plume tracing mission logs, from ingest to source declaration.

The mission dataset (``docs/dataset.md``) is the contract between every part:
ingest writes it, replay and report read it, the simulator produces it.

:class:`Mission` is imported on first use (``cptlogs.Mission``), so that importing
the package for its version or its errors does not load pandas and pyarrow (the
command line's ``--help`` and ``--version`` stay instant).
"""

from typing import TYPE_CHECKING

__version__ = "0.2.0"

from cptlogs.errors import (
    CptlogsError,
    DatasetError,
    IngestError,
    MissingExtraError,
    ProfileError,
    ReplayError,
)

__all__ = [
    "CptlogsError",
    "DatasetError",
    "IngestError",
    "MissingExtraError",
    "Mission",
    "ProfileError",
    "ReplayError",
    "__version__",
]

if TYPE_CHECKING:
    from cptlogs.dataset.mission import Mission


def __getattr__(name: str) -> "type[Mission]":
    if name == "Mission":
        from cptlogs.dataset.mission import Mission

        return Mission
    raise AttributeError(f"module 'cptlogs' has no attribute {name!r}")
