"""Write a mission as an MCAP file for Foxglove: its map, its plots, and ingestible again.

:func:`write_foxglove` writes JSON messages (docs/export.md, "Foxglove MCAP", has the topics):

- the plot topics ``/nav``, ``/adcp``, ``/fluorometer``, ``/behavior``: one
  message per row of each stream, its fields named as in the default ingest
  layout (every known column, x/y and lat/lon alike) plus derived ones for
  plotting (flow ``speed`` and ``direction``, the chem ``threshold``), and
  ``/siz``, one message per SIZ_M evaluation;
- the Map panel's layers (``cptlogs.export.foxglovemap``): ``/map/track``
  (``foxglove.LocationFix``), ``/map/lcdps``, ``/map/siz_box``,
  ``/map/declared_source``, ``/map/true_source`` (``foxglove.GeoJSON``);
- the ``cpt`` metadata record of the default layout.

So ``cptlogs ingest`` reads the file with its default MCAP layout (no profile)
and gives back the same streams; the other topics are listed as ignored.  A
mission without an origin has no lat/lon, so it gets no map layers (a warning
says so) and keeps its plot topics.  Message times are the dataset's integer
nanoseconds; the file is written atomically with cptlogs' MCAP stamp.
"""

import heapq
import itertools
import json
import logging
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import Writer

from cptlogs.angles import flow_direction_speed
from cptlogs.dataset import Mission
from cptlogs.export import FIELDS, layout_metadata
from cptlogs.export import foxglovemap as fmap
from cptlogs.export.foxschema import ENCODING, GEOJSON, LOCATION_FIX, PLOT_SCHEMAS, schema_bytes
from cptlogs.export.replayed import declaration_for, has_lcdps, has_siz_boxes
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import MCAP, MCAP_LIBRARY, check_output
from cptlogs.geo import LocalFrame
from cptlogs.ingest.profile import SPECS
from cptlogs.replay.declare import Declaration
from cptlogs.replay.lcdp import lam_ns
from cptlogs.timefmt import series_ns

log = logging.getLogger(__name__)

SIZ_TOPIC = "/siz"
MAP_LAYERS = {
    "/map/lcdps": fmap.lcdp_points,
    "/map/siz_box": fmap.siz_box,
    "/map/declared_source": fmap.declared_source,
}
"""The declaration's GeoJSON topics and the functions that make their messages."""
TRACK_TOPIC = "/map/track"
SOURCE_TOPIC = "/map/true_source"
ROW_TOPICS = frozenset({*(SPECS[stream].DEFAULT_TOPIC for stream in FIELDS), TRACK_TOPIC})
"""The topics whose messages are one per row of a stream, each made of its row alone
(and of the mission's origin and chem threshold)."""

Channel = tuple[str, str, Iterator[fmap.Message]]
"""A channel to write: topic, schema name, and its messages in time order (a channel
without any message is left out)."""


def write_foxglove(mission: Mission, path: Path | str, declaration: Declaration | None = None,
                   force: bool = False) -> Path:
    """Write ``mission`` as a Foxglove MCAP file at ``path`` (see the module docstring).

    ``declaration`` gives the LCDPs, SIZ box and declared source; by default the
    mission is replayed with the default SIZ_M parameters when it has chem, nav
    and flow.  A declaration of another mission raises :class:`~cptlogs.errors.ExportError`;
    an existing ``path`` is replaced only with ``force``, and only when cptlogs
    wrote it.
    """
    path = check_output(path, MCAP, force)  # before the replay: refuse early
    result = declaration_for(mission, declaration)
    missing = map_missing(mission)
    if missing is not None:
        log.warning("mission %r has no %s: the Foxglove MCAP has its plot topics but no map "
                    "layers (the Map panel needs lat/lon)", mission.meta.mission_id, missing)
    with atomic_file(path, force=force, kind=MCAP) as tmp, open(tmp, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library=MCAP_LIBRARY)
        schemas: dict[str, int] = {}
        streams = []
        for topic, name, messages in channels(mission, result):
            first = next(messages, None)
            if first is None:
                continue
            if name not in schemas:
                schemas[name] = writer.register_schema(name, ENCODING, schema_bytes(name))
            channel = writer.register_channel(topic, "json", schemas[name])
            streams.append(_tagged(channel, itertools.chain([first], messages)))
        for t, data, channel in heapq.merge(*streams, key=lambda m: m[0]):
            writer.add_message(channel, log_time=t, data=data, publish_time=t)
        writer.add_metadata("cpt", layout_metadata(mission))
        writer.finish()
    return path


def channels(mission: Mission, result: Declaration | None,
             from_ns: int | None = None) -> list[Channel]:
    """Every channel of the export of ``mission`` with the declaration ``result`` (checked
    to be its replay, or ``None``): the plot topics, then the Map panel's layers (none
    when :func:`map_missing` names what is missing); ``from_ns`` (ns since the epoch):
    the :data:`ROW_TOPICS` with the messages of the rows at or after it alone.  The live
    Foxglove view of ``cptlogs watch`` publishes the same (:mod:`cptlogs.watch.foxglove`)."""
    lcdp_ns = _lcdp_ns(mission, result) if has_lcdps(result) else None
    return [*_plot_channels(mission, result, lcdp_ns, from_ns),
            *_map_channels(mission, result, lcdp_ns, from_ns)]


def map_missing(mission: Mission) -> str | None:
    """What keeps ``mission`` off the Map panel (``"origin"``, ``"nav stream"``), or
    ``None`` when it has its map layers."""
    if mission.meta.origin is None:
        return "origin"
    return "nav stream" if mission.table_or_none("nav") is None else None


def _tagged(channel: int, messages: Iterator[fmap.Message]) -> Iterator[tuple[int, bytes, int]]:
    """``messages`` with their channel id, for merging the channels by time."""
    for t, data in messages:
        yield t, data, channel


def _table_from(mission: Mission, stream: str, from_ns: int | None) -> Any:
    """The table of ``stream``, its rows at or after ``from_ns`` (``None``: all)."""
    table = mission.table(stream)
    if from_ns is None:
        return table
    return table.iloc[int(np.searchsorted(mission.column(stream, "time"), from_ns)):]


def _plot_channels(mission: Mission, result: Declaration | None,
                   lcdp_ns: np.ndarray | None, from_ns: int | None) -> list[Channel]:
    channels = []
    for stream in mission.streams:
        table = _table_from(mission, stream, from_ns)
        fields = {f: table[c].to_numpy() for c, f in FIELDS[stream].items()}
        if stream == "flow":
            fields["direction"], fields["speed"] = flow_direction_speed(
                fields["east"], fields["north"])
        if stream == "chem":
            fields["threshold"] = np.full(len(table), mission.meta.chem.threshold)
        channels.append((SPECS[stream].DEFAULT_TOPIC, PLOT_SCHEMAS[stream]["title"],
                         _rows(series_ns(table["time"]), fields)))
    if lcdp_ns is not None and has_siz_boxes(result):
        channels.append((SIZ_TOPIC, PLOT_SCHEMAS["siz"]["title"], _evaluations(result, lcdp_ns)))
    return channels


def _rows(t_ns: np.ndarray, fields: dict[str, np.ndarray]) -> Iterator[fmap.Message]:
    """One JSON object per time: the fields whose value is known (finite, or text)."""
    values = {name: column.tolist() for name, column in fields.items()}
    for i, t in enumerate(t_ns.tolist()):
        row = {name: v[i] for name, v in values.items() if _known(v[i])}
        yield t, json.dumps(row, allow_nan=False).encode()


def _known(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    return isinstance(value, str | int)


def _evaluations(result: Declaration, lcdp_ns: np.ndarray) -> Iterator[fmap.Message]:
    lam = lam_ns(result.params.lam_s)
    table = result.lcdps
    rows = zip(lcdp_ns.tolist(), table["r_m"].tolist(), table["declared"].tolist(), strict=True)
    for k, (t_last, r_m, declared) in enumerate(rows):
        row = {"lcdp": k + 1, "eps_m": result.params.eps_m, "declared": bool(declared)}
        if math.isfinite(r_m):
            row["r_m"] = r_m
        yield t_last + lam, json.dumps(row, allow_nan=False).encode()


def _map_channels(mission: Mission, result: Declaration | None,
                  lcdp_ns: np.ndarray | None, from_ns: int | None) -> list[Channel]:
    """The Map panel's layers; none without an origin or a nav stream."""
    origin = mission.meta.origin
    if origin is None or map_missing(mission) is not None:
        return []
    frame = LocalFrame(origin.lat, origin.lon)
    channels: list[Channel] = [
        (TRACK_TOPIC, LOCATION_FIX, fmap.track(_table_from(mission, "nav", from_ns), frame))]
    if lcdp_ns is not None and result is not None:
        lam = lam_ns(result.params.lam_s)
        channels += [(topic, GEOJSON, layer(result, frame, lcdp_ns, lam))
                     for topic, layer in MAP_LAYERS.items()]
    channels.append((SOURCE_TOPIC, GEOJSON, fmap.true_source(mission, frame)))
    return channels


def _lcdp_ns(mission: Mission, result: Declaration) -> np.ndarray:
    """The exact time (ns since the epoch) of each LCDP of ``result``, from its
    ``t_last_ns`` (``declaration_for`` has checked that they are ``mission``'s)."""
    return mission.meta.t0_ns + result.lcdps["t_last_ns"].to_numpy(np.int64)
