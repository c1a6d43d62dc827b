"""cptlogs: chemical plume tracing mission logs, from ingest to source declaration.

The mission dataset (``docs/dataset.md``) is the contract between every part:
ingest writes it, replay and report read it, the simulator produces it.
"""

__version__ = "0.1.0"

from cptlogs.dataset.mission import Mission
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
