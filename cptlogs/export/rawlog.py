"""Raw logs of a mission in the default ingest layouts (MCAP or CSV folder).

The inverse of ``cptlogs ingest`` without a profile: ingesting an export gives
the same tables back.  The simulator uses it for ``--export``, the benchmarks
and tests to make logs.
"""

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
from mcap.writer import Writer

from cptlogs.dataset.mission import Mission
from cptlogs.files.atomic import atomic_dir, atomic_file
from cptlogs.files.outputs import MCAP, MCAP_LIBRARY, DirOutput, read_manifest
from cptlogs.ingest.csv import MISSION_FILE
from cptlogs.ingest.profile import SPECS
from cptlogs.timefmt import iso_utc_array, series_ns

TEXT_KEYS = ("mission_id", "units")
CSV_OUTPUT = DirOutput("a CSV export folder", lambda path: read_manifest(path) is not None)
"""A CSV folder as an output: ours when it has cptlogs' manifest (see ``cptlogs.files.outputs``)."""
# dataset column -> default-layout field, per stream
FIELDS = {
    "nav": {"lat": "lat", "lon": "lon", "x_m": "x", "y_m": "y", "depth_m": "depth",
            "altitude_m": "altitude", "heading_deg": "heading", "speed_mps": "speed"},
    "flow": {"east_mps": "east", "north_mps": "north", "reference": "velocity_reference"},
    "chem": {"value": "value"},
    "behavior": {"mode": "mode"},
}


def layout_metadata(mission: Mission) -> dict[str, str]:
    """The ``cpt`` metadata record of a mission (all values as text)."""
    meta = mission.meta
    out = {"mission_id": meta.mission_id, "full_scale": repr(meta.chem.full_scale),
           "threshold": repr(meta.chem.threshold), "units": meta.chem.units}
    if meta.origin is not None:
        out |= {"origin_lat": repr(meta.origin.lat), "origin_lon": repr(meta.origin.lon)}
    source = meta.source
    if source is not None and source.lat is not None and source.lon is not None:
        out |= {"source_lat": repr(source.lat), "source_lon": repr(source.lon)}
    elif source is not None and source.x_m is not None and source.y_m is not None:
        out |= {"source_x": repr(source.x_m), "source_y": repr(source.y_m)}
    return out


def _columns(mission: Mission, stream: str) -> dict[str, str]:
    """The columns worth writing: lat/lon replace x/y when the mission has an origin."""
    table = mission.table(stream)
    cols = {c: f for c, f in FIELDS[stream].items() if table[c].notna().any()}
    if stream == "nav" and mission.meta.origin is not None and "lat" in cols:
        cols.pop("x_m", None)
        cols.pop("y_m", None)
    return cols


def _records(mission: Mission, stream: str) -> Iterator[tuple[int, bytes]]:
    table = mission.table(stream)
    cols = _columns(mission, stream)
    times = series_ns(table["time"])
    values = {f: table[c].to_numpy(dtype=object) for c, f in cols.items()}
    for i, t in enumerate(times):
        row = {f: _plain(v[i]) for f, v in values.items() if not pd.isna(v[i])}
        yield int(t), json.dumps(row).encode()


def _plain(value: object) -> object:
    return value.item() if isinstance(value, np.generic) else value


def write_mcap(mission: Mission, path: Path | str, force: bool = False) -> Path:
    """Write ``mission`` as an MCAP log with JSON messages in the default layout."""
    path = Path(path)
    streams = mission.streams
    with atomic_file(path, force=force, kind=MCAP) as tmp, open(tmp, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library=MCAP_LIBRARY)
        schema = writer.register_schema("cptlogs.json", "jsonschema", b'{"type": "object"}')
        channels = {s: writer.register_channel(SPECS[s].DEFAULT_TOPIC, "json", schema)
                    for s in streams}
        merged = sorted(((t, i, s, data) for i, s in enumerate(streams)
                         for t, data in _records(mission, s)), key=lambda r: (r[0], r[1]))
        for t, _, stream, data in merged:
            writer.add_message(channels[stream], log_time=t, data=data, publish_time=t)
        writer.add_metadata("cpt", layout_metadata(mission))
        writer.finish()
    return path


def write_csv(mission: Mission, folder: Path | str, force: bool = False) -> Path:
    """Write ``mission`` as a CSV folder in the default layout (ISO 8601 times, ns digits)."""
    folder = Path(folder)
    with atomic_dir(folder, CSV_OUTPUT, force=force) as tmp:
        for stream in mission.streams:
            table = mission.table(stream)
            cols = _columns(mission, stream)
            out = pd.DataFrame({"time": iso_utc_array(series_ns(table["time"]))})
            for c, f in cols.items():
                out[f] = table[c]
            out.to_csv(tmp / SPECS[stream].DEFAULT_FILE, index=False)
        (tmp / MISSION_FILE).write_text(_toml(layout_metadata(mission)), encoding="utf-8")
    return folder


def _toml(meta: dict[str, str]) -> str:
    """``mission.toml`` text: numbers as numbers, names as strings."""
    lines = [f"{key} = {json.dumps(value) if key in TEXT_KEYS else repr(float(value))}"
             for key, value in meta.items()]
    return "\n".join(lines) + "\n"
