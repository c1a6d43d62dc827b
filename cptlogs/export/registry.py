"""Every writer cptlogs has, by name: the dataset exports and the raw-log writers.

A mission leaves cptlogs in one of two kinds of output (docs/export.md, *Names*):

- a **dataset export** (:data:`EXPORT`): the mission, with a declaration's LCDPs, SIZ box
  and source, for another tool (NetCDF-CF, GeoJSON, KML, Foxglove, a CSV table per
  stream); ``cptlogs export --to NAME`` and :func:`cptlogs.export.export`;
- a **raw log** (:data:`RAW_LOG`): the mission as the log a vehicle would record, in a
  layout ``cptlogs ingest`` reads back (with the entry's ``profiles``); ``cptlogs sim run
  --export NAME`` and :func:`cptlogs.export.write_log`.

:data:`WRITERS` is the one table of them, and every name in it is unique across both
kinds.  Each entry names its writer and output kind as ``"module:attribute"``
(:func:`cptlogs.imports.attribute`), so listing the table (a command's help) imports
nothing heavy.  :data:`OLD_NAMES` keeps the names used before the two kinds were told
apart: one of them is still accepted, with a logged deprecation warning.
"""

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

from cptlogs.errors import ExportError
from cptlogs.imports import attribute

if TYPE_CHECKING:
    from cptlogs.files.outputs import DirOutput, FileOutput

log = logging.getLogger(__name__)

Kind = Literal["dataset export", "raw log"]
EXPORT: Kind = "dataset export"
"""A writer of the mission dataset in another tool's format (``cptlogs export --to``)."""
RAW_LOG: Kind = "raw log"
"""A writer of a log in a format ingest reads back (``cptlogs sim run --export``)."""


@dataclass(frozen=True)
class Writer:
    """One writer: its ``name``, what it writes (``kind``: :data:`EXPORT` or
    :data:`RAW_LOG`), its function and output kind (``"module:attribute"``, a
    :class:`~cptlogs.files.outputs.FileOutput` or
    :class:`~cptlogs.files.outputs.DirOutput`), the extra it needs (``None``: none), one
    line describing it, and for a raw log the ingest profiles that read it back."""

    name: str
    kind: Kind
    writer: str
    output: str
    extra: str | None
    summary: str
    profiles: tuple[str, ...] = ()

    def output_kind(self) -> "FileOutput | DirOutput":
        """What the output is (for :func:`cptlogs.files.outputs.check_output`), imported."""
        return attribute(self.output)

    def function(self) -> Any:
        """The writer function, imported."""
        return attribute(self.writer)


ROS_PROFILES = ("ros2-odometry", "ros2-twist", "ros2-fluorometer")
"""The profiles that ingest the bags of :mod:`cptlogs.export.bagwrite`."""

WRITERS: dict[str, Writer] = {w.name: w for w in (
    Writer("netcdf", EXPORT, "cptlogs.export.netcdf:write_netcdf",
           "cptlogs.export.netcdf:NETCDF", "export", "NetCDF-4, CF-1.10 trajectory"),
    Writer("geojson", EXPORT, "cptlogs.export.geojson:write_geojson",
           "cptlogs.files.outputs:JSON", None, "RFC 7946 GeoJSON: track, LCDPs, SIZ box, sources"),
    Writer("kml", EXPORT, "cptlogs.export.kml:write_kml", "cptlogs.files.outputs:KML", None,
           "KML 2.2: track, LCDPs, SIZ box, sources"),
    Writer("foxglove", EXPORT, "cptlogs.export.foxglove:write_foxglove",
           "cptlogs.files.outputs:MCAP", None,
           "Foxglove MCAP: map layers and plot topics, ingestible again"),
    Writer("csv", EXPORT, "cptlogs.export.tables:write_tables",
           "cptlogs.export.rawlog:CSV_OUTPUT", None,
           "a folder of one CSV file per stream, the dataset's columns"),
    Writer("mcap-log", RAW_LOG, "cptlogs.export.rawlog:write_mcap", "cptlogs.files.outputs:MCAP",
           None, "an MCAP log (JSON messages) in the default ingest layout"),
    Writer("csv-log", RAW_LOG, "cptlogs.export.rawlog:write_csv",
           "cptlogs.export.rawlog:CSV_OUTPUT", None,
           "a CSV log folder (nav.csv, adcp.csv, fluorometer.csv) in the default ingest layout"),
    Writer("alog", RAW_LOG, "cptlogs.export.alogwrite:write_alog",
           "cptlogs.export.alogwrite:ALOG_OUTPUT", None,
           "a MOOS-IvP alog in the moos-nav profile's variables", ("moos-nav",)),
    Writer("bag", RAW_LOG, "cptlogs.export.bagwrite:write_bag", "cptlogs.export.bagwrite:BAG",
           "ros", "a ROS 1 bag in the ros2-* profiles' topics", ROS_PROFILES),
    Writer("rosbag2", RAW_LOG, "cptlogs.export.bagwrite:write_rosbag2",
           "cptlogs.export.bagwrite:ROSBAG2", "ros",
           "a ROS 2 bag folder (sqlite3) in the ros2-* profiles' topics", ROS_PROFILES),
)}
"""Every writer by name; the names are unique across both kinds."""

OLD_NAMES: dict[Kind, dict[str, str]] = {
    EXPORT: {"mcap": "foxglove"},
    RAW_LOG: {"mcap": "mcap-log", "csv": "csv-log"},
}
"""Per kind, each deprecated name and the writer's name now."""


def writers(kind: Kind) -> dict[str, Writer]:
    """The writers of one ``kind``, by name, in name order."""
    return {name: w for name, w in sorted(WRITERS.items()) if w.kind == kind}


def lookup(name: str, kind: Kind) -> Writer:
    """The writer of ``kind`` called ``name``; a deprecated name (:data:`OLD_NAMES`) is
    logged and resolved, any other unknown one raises :class:`ExportError`."""
    if name in OLD_NAMES[kind]:
        new = OLD_NAMES[kind][name]
        log.warning("%s %r is deprecated: use %r (%s)", kind, name, new, WRITERS[new].summary)
        name = new
    if name not in WRITERS or WRITERS[name].kind != kind:
        raise ExportError(f"unknown {kind} format {name!r}: expected one of "
                          f"{', '.join(writers(kind))}")
    return WRITERS[name]
