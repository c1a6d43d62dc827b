"""Get a mission out: ``export(mission, to, path)`` writes it for the tools the field uses,
``write_log(mission, name, path)`` as the raw log a vehicle would record.

One module per format.  The dataset exports, each a ``write_*(mission, path,
declaration=None, force=False)`` function (``docs/export.md``):

- ``netcdf`` (:mod:`cptlogs.export.netcdf`): a CF-1.10 trajectory file, through xarray;
- ``geojson`` (:mod:`cptlogs.export.geojson`) and ``kml`` (:mod:`cptlogs.export.kml`):
  the track, LCDPs, SIZ box and sources on a map (:mod:`cptlogs.export.features`);
- ``csv`` (:mod:`cptlogs.export.tables`): one file per stream, the dataset's columns;
- ``foxglove`` (:mod:`cptlogs.export.foxglove`): Foxglove's LocationFix and GeoJSON map
  layers and plot topics in the default ingest layout, so ``cptlogs ingest`` reads it back.

The raw logs, each a ``write_*(mission, path, force=False)`` function that ingest reads
back: ``mcap-log`` and ``csv-log`` (:mod:`cptlogs.export.rawlog`, the default ingest
layouts), ``alog`` (:mod:`cptlogs.export.alogwrite`), ``bag`` and ``rosbag2``
(:mod:`cptlogs.export.bagwrite`).

:mod:`cptlogs.export.registry` is the one table of them all (:data:`WRITERS`;
:data:`FORMATS` the dataset exports, :data:`RAW_LOGS` the raw logs): a writer is one
entry, imported only when it is used, so the package itself is light (the command line
lists the formats in its help without loading pandas).  The names of
:mod:`cptlogs.export.rawlog` (``write_mcap``, ``write_csv``) are re-exported here,
imported on first use.
"""

from pathlib import Path
from typing import TYPE_CHECKING, Any

from cptlogs.export.registry import EXPORT, RAW_LOG, WRITERS, Writer, lookup, writers
from cptlogs.imports import attribute

if TYPE_CHECKING:
    from cptlogs.dataset.mission import Mission
    from cptlogs.replay.declare import Declaration

RAWLOG_NAMES = ("CSV_OUTPUT", "FIELDS", "layout_metadata", "write_csv", "write_mcap")
"""The names of :mod:`cptlogs.export.rawlog` re-exported here."""

__all__ = ["FORMATS", "RAW_LOGS", "WRITERS", "Writer", "export", "write_log", *RAWLOG_NAMES]

FORMATS = writers(EXPORT)
"""Every dataset export by name (``cptlogs export --to NAME``)."""

RAW_LOGS = writers(RAW_LOG)
"""Every raw-log writer by name (``cptlogs sim run --export NAME``)."""


def __getattr__(name: str) -> Any:
    """A re-exported name of :mod:`cptlogs.export.rawlog`, imported on first use."""
    if name in RAWLOG_NAMES:
        return attribute(f"cptlogs.export.rawlog:{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def export(mission: "Mission", to: str, path: Path | str, declaration: "Declaration | None" = None,
           force: bool = False) -> Path:
    """Write ``mission`` as the dataset export ``to`` (a key of :data:`FORMATS`; the
    deprecated ``"mcap"`` is ``"foxglove"``) to ``path``.

    ``declaration`` (from :func:`cptlogs.replay.declare.declare`, of this mission) gives
    the LCDPs, the SIZ box and the declared source; ``None``: the mission's default SIZ_M
    replay (none when it lacks chem, nav or flow).  The output is written
    atomically; an existing ``path`` is replaced only with ``force``, only when
    cptlogs wrote it (``cptlogs.files.outputs``), and never when it holds a log the mission
    was ingested from (``cptlogs.export.sources``).  Returns ``path``.
    """
    from cptlogs.export.sources import check_not_source
    from cptlogs.files.outputs import check_output

    kind = lookup(to, EXPORT)
    if force:  # a path cptlogs may replace: not if it is a log the mission came from
        check_output(path, kind.output_kind(), force)
        check_not_source(mission, path)
    return kind.function()(mission, path, declaration=declaration, force=force)


def write_log(mission: "Mission", name: str, path: Path | str, force: bool = False) -> Path:
    """Write ``mission`` as the raw log ``name`` (a key of :data:`RAW_LOGS`; the deprecated
    ``"mcap"`` and ``"csv"`` are ``"mcap-log"`` and ``"csv-log"``) to ``path``, which
    ``cptlogs ingest`` reads back with the entry's ``profiles``.  Atomic; an existing
    ``path`` is replaced only with ``force``, and only when cptlogs wrote it.  Returns
    ``path``."""
    return lookup(name, RAW_LOG).function()(mission, path, force=force)
