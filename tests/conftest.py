"""Shared test helpers: small missions and raw MCAP logs built in memory or tmp_path."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from mcap.writer import Writer

from cptlogs import Mission
from cptlogs.dataset import Origin, Source
from cptlogs.geo import LocalFrame

T0_NS = 1_700_000_000_000_000_000


def utc(t_ns) -> pd.Series:
    """datetime64[ns, UTC] of int ns."""
    return pd.Series(pd.to_datetime(np.asarray(t_ns, dtype=np.int64), unit="ns", utc=True))


ORIGIN = Origin(36.0, -75.0)


def small_mission(n: int = 60, origin: Origin | None = ORIGIN) -> Mission:
    """A 6 s mission at 10 Hz: straight track north-east, constant current, a ramp of chem.

    ``n`` must be a multiple of 60 (the behaviour log alternates every 30 samples).
    """
    t = T0_NS + np.arange(n) * 100_000_000
    x, y = np.arange(n) * 0.5, np.arange(n) * 0.25
    nav = {"time": utc(t), "x_m": x, "y_m": y, "heading_deg": np.full(n, 63.43),
           "speed_mps": np.full(n, 1.1), "depth_m": np.full(n, 4.0)}
    if origin is not None:
        nav["lat"], nav["lon"] = LocalFrame(origin.lat, origin.lon).to_latlon(x, y)
    return Mission.build(
        "m1",
        nav=pd.DataFrame(nav),
        flow=pd.DataFrame({"time": utc(t[::10]), "east_mps": 1.0, "north_mps": -0.1}),
        chem=pd.DataFrame({"time": utc(t), "value": np.linspace(0.0, 1.0, n)}),
        behavior=pd.DataFrame({"time": utc(t[::30]),
                               "mode": ["find", "track_in"] * (len(t[::30]) // 2)}),
        origin=origin,
        source=Source(lat=None, lon=None, x_m=20.0, y_m=0.0),
    )


@pytest.fixture
def mission() -> Mission:
    return small_mission()


def write_json_mcap(path: Path, messages: list[tuple[str, int, dict]],
                    metadata: dict[str, str] | None = None, publish_ns: int = 0,
                    chunked: bool = True, chunk_size: int = 1024 * 1024) -> Path:
    """An MCAP file of JSON ``(topic, log_time_ns, message)`` records."""
    with open(path, "wb") as f:
        writer = Writer(f, use_chunking=chunked, chunk_size=chunk_size)
        writer.start()
        schema = writer.register_schema("obj", "jsonschema", b"{}")
        channels: dict[str, int] = {}
        for topic, t, message in messages:
            if topic not in channels:
                channels[topic] = writer.register_channel(topic, "json", schema)
            writer.add_message(channels[topic], log_time=t, publish_time=t + publish_ns,
                               data=json.dumps(message).encode())
        if metadata:
            writer.add_metadata("cpt", metadata)
        writer.finish()
    return path


@pytest.fixture
def make_mission():
    """The ``small_mission`` factory."""
    return small_mission


@pytest.fixture
def json_mcap():
    """The ``write_json_mcap`` helper."""
    return write_json_mcap
