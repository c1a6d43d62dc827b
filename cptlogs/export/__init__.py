"""Get a mission out: ``export(mission, to, path)`` writes it for the tools the field uses.

One module per format, each a ``write_*(mission, path, declaration=None, force=False)``
function (``docs/export.md``):

- ``netcdf`` (:mod:`cptlogs.export.netcdf`): a CF-1.10 trajectory file, through xarray;
- ``geojson`` (:mod:`cptlogs.export.geojson`) and ``kml`` (:mod:`cptlogs.export.kml`):
  the track, LCDPs, SIZ box and sources on a map (:mod:`cptlogs.export.features`);
- ``csv`` (:mod:`cptlogs.export.tables`): one file per stream, the dataset's columns;
- ``mcap`` (:mod:`cptlogs.export.foxglove`): Foxglove's LocationFix and GeoJSON map layers and
  plot topics in the default ingest layout, so ``cptlogs ingest`` reads it back.

:data:`FORMATS` is the one table of them: a format is one entry, its writer and its
output kind imported only when they are used, so the package itself is light (the
command line lists the formats in its help without loading pandas).  The raw-log
writers of the default ingest layouts (:mod:`cptlogs.export.rawlog`: ``write_mcap``,
``write_csv``) are re-exported here, imported on first use.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cptlogs.errors import ExportError
from cptlogs.imports import attribute

if TYPE_CHECKING:
    from cptlogs.dataset.mission import Mission
    from cptlogs.files.outputs import DirOutput, FileOutput
    from cptlogs.replay.declare import Declaration

RAWLOG_NAMES = ("CSV_OUTPUT", "FIELDS", "layout_metadata", "write_csv", "write_mcap")
"""The names of :mod:`cptlogs.export.rawlog` re-exported here."""

__all__ = ["FORMATS", "ExportFormat", "export", "export_format", *RAWLOG_NAMES]


def __getattr__(name: str) -> Any:
    """A re-exported name of :mod:`cptlogs.export.rawlog`, imported on first use."""
    if name in RAWLOG_NAMES:
        return attribute(f"cptlogs.export.rawlog:{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class ExportFormat:
    """One export format: its writer (``"module:function"``), its output kind
    (``"module:attribute"``, a :class:`~cptlogs.files.outputs.FileOutput` or
    :class:`~cptlogs.files.outputs.DirOutput`) and one line describing it."""

    writer: str
    output: str
    summary: str

    def output_kind(self) -> "FileOutput | DirOutput":
        """What the output is (for :func:`cptlogs.files.outputs.check_output`), imported."""
        return attribute(self.output)


FORMATS: dict[str, ExportFormat] = {
    "csv": ExportFormat("cptlogs.export.tables:write_tables", "cptlogs.export.rawlog:CSV_OUTPUT",
                        "a folder of one CSV file per stream, the dataset's columns"),
    "geojson": ExportFormat("cptlogs.export.geojson:write_geojson", "cptlogs.files.outputs:JSON",
                            "RFC 7946 GeoJSON: track, LCDPs, SIZ box, sources"),
    "kml": ExportFormat("cptlogs.export.kml:write_kml", "cptlogs.files.outputs:KML",
                        "KML 2.2: track, LCDPs, SIZ box, sources"),
    "mcap": ExportFormat("cptlogs.export.foxglove:write_foxglove", "cptlogs.files.outputs:MCAP",
                         "Foxglove MCAP: map layers and plot topics, ingestible again"),
    "netcdf": ExportFormat("cptlogs.export.netcdf:write_netcdf", "cptlogs.export.netcdf:NETCDF",
                           "NetCDF-4, CF-1.10 trajectory"),
}
"""Every export format by name (``cptlogs export --to NAME``)."""


def export_format(to: str) -> ExportFormat:
    """The format named ``to``; raises :class:`ExportError` for an unknown name."""
    if to not in FORMATS:
        raise ExportError(f"unknown export format {to!r}: expected one of "
                          f"{', '.join(sorted(FORMATS))}")
    return FORMATS[to]


def export(mission: "Mission", to: str, path: Path | str, declaration: "Declaration | None" = None,
           force: bool = False) -> Path:
    """Write ``mission`` in the format ``to`` (a key of :data:`FORMATS`) to ``path``.

    ``declaration`` (from :func:`cptlogs.replay.declare.declare`, of this mission) gives
    the LCDPs, the SIZ box and the declared source; ``None``: the mission's default SIZ_M
    replay (none when it lacks chem, nav or flow).  The output is written
    atomically; an existing ``path`` is replaced only with ``force``, only when
    cptlogs wrote it (``cptlogs.files.outputs``), and never when it holds a log the mission
    was ingested from (``cptlogs.export.sources``).  Returns ``path``.
    """
    from cptlogs.export.sources import check_not_source
    from cptlogs.files.outputs import check_output

    kind = export_format(to)
    if force:  # a path cptlogs may replace: not if it is a log the mission came from
        check_output(path, kind.output_kind(), force)
        check_not_source(mission, path)
    writer = attribute(kind.writer)
    return writer(mission, path, declaration=declaration, force=force)
