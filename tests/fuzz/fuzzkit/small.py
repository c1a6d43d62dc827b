"""A small default-layout MCAP log to fuzz profiles, metadata and options on quickly."""

import json
from pathlib import Path

from mcap.writer import Writer

T0_NS = 1_700_000_000_000_000_000
ROWS = 20


def messages() -> list[tuple[str, int, dict]]:
    """10 s at 2 Hz: nav north-east of an origin, a steady current, a chem ramp."""
    out = []
    for i in range(ROWS):
        t = T0_NS + i * 500_000_000
        out += [("/nav", t, {"lat": 36.0 + i * 1e-5, "lon": -75.0 + i * 1e-5, "heading": 45.0,
                             "depth": 4.0, "speed": 1.0}),
                ("/adcp", t, {"east": 1.0, "north": -0.1}),
                ("/fluorometer", t, {"value": i / ROWS}),
                ("/behavior", t, {"mode": "find"})]
    return out


def write_small_mcap(path: Path, metadata: dict[str, str] | None = None,
                     extra: list[tuple[str, int, bytes]] = ()) -> Path:
    """Write the small log (plus raw ``extra`` payloads) with optional ``cpt`` metadata."""
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start()
        schema = writer.register_schema("obj", "jsonschema", b"{}")
        channels: dict[str, int] = {}
        rows = [(topic, t, json.dumps(m).encode()) for topic, t, m in messages()] + list(extra)
        for topic, t, data in rows:
            if topic not in channels:
                channels[topic] = writer.register_channel(topic, "json", schema)
            writer.add_message(channels[topic], log_time=t, publish_time=t, data=data)
        if metadata is not None:
            writer.add_metadata("cpt", metadata)
        writer.finish()
    return path
