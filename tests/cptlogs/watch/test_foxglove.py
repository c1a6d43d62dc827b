"""The live Foxglove view: a WebSocket client decodes what the watch's server sends while
a sample is written in chunks, and it is what the Foxglove export writes of the finished
file (read with the ``mcap`` library), with ``declare``'s LCDPs and declaration and the
dataset's nav rows.

The client follows the Foxglove WebSocket protocol's specification (ws-protocol,
``docs/spec.md``): JSON text frames (``serverInfo``, ``advertise``, ``unadvertise``;
``subscribe`` sent back) and binary ``messageData`` frames (opcode 0x01, the
subscription id as a little-endian uint32, the log time as a little-endian uint64 of
ns, then the payload, JSON here).  foxglove-sdk 0.30 accepts the subprotocol
``foxglove.sdk.v1`` alone (the specification's ``foxglove.websocket.v1`` gets HTTP 400).
"""

import json
import math
import socket
import struct
import sys
from contextlib import ExitStack
from pathlib import Path

import mcap.reader
import numpy as np
import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect

from cptlogs.errors import MissingExtraError, WatchError
from cptlogs.export.foxglove import write_foxglove
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.timefmt import series_ns
from cptlogs.watch.foxglove import FoxgloveSink, ServeAddress
from cptlogs.watch.session import Watch
from tests.cptlogs.watch.chunks import sources, write_in_chunks
from tests.cptlogs.watch.test_session import DUCK, SCI, FakeClock

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01
WAIT_S = 30.0
"""How long a frame the server owes may take (a failure, not a measurement)."""


class Client:
    """A Foxglove WebSocket client that subscribes to every channel advertised and
    keeps, by subscription, the (log time, payload) of each message."""

    def __init__(self, url: str, stack: ExitStack) -> None:
        self.ws: ClientConnection = stack.enter_context(connect(url, subprotocols=[SUBPROTOCOL]))
        self.info = json.loads(self.ws.recv(timeout=WAIT_S))
        self.current: dict[str, int] = {}  # topic -> its channel's subscription id
        self.channels: dict[int, dict] = {}  # subscription id -> the advertised channel
        self.received: dict[int, list[tuple[int, bytes]]] = {}
        self.unadvertised: list[int] = []

    def handle(self, frame: str | bytes) -> None:
        if isinstance(frame, bytes):
            opcode, subscription, t_ns = struct.unpack_from("<BIQ", frame)
            assert opcode == MESSAGE_DATA
            self.received[subscription].append((t_ns, frame[13:]))
            return
        op = json.loads(frame)
        if op["op"] == "advertise":
            for channel in op["channels"]:
                subscription = len(self.channels) + 1
                self.channels[subscription] = channel
                self.received[subscription] = []
                self.current[channel["topic"]] = subscription
                self.ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": subscription, "channelId": channel["id"]}]}))
        elif op["op"] == "unadvertise":
            self.unadvertised += op["channelIds"]
            for topic, subscription in list(self.current.items()):
                if self.channels[subscription]["id"] in op["channelIds"]:
                    del self.current[topic]

    def catch_up(self, sink: FoxgloveSink) -> None:
        """Read until this client has the sink's channels and all their messages."""
        while True:
            ids = {topic: self.channels[s]["id"] for topic, s in self.current.items()}
            if ids == {t: c.id() for t, c in sink.channels.items()} and all(
                    len(self.received[s]) == len(sink.published[t])
                    for t, s in self.current.items()):
                return
            self.handle(self.ws.recv(timeout=WAIT_S))

    def messages(self) -> dict[str, list[tuple[int, bytes]]]:
        """Each topic's messages on its current channel."""
        return {topic: self.received[s] for topic, s in self.current.items()}

    def drain(self) -> None:
        """Read what is left until the server closes the connection."""
        try:
            while True:
                self.handle(self.ws.recv(timeout=WAIT_S))
        except ConnectionClosed:
            pass


def watch_live(log: Path, tmp: Path, seed: int, chunks: int, late_step: int | None = None):
    """Write ``log`` in chunks under a watch with a Foxglove sink; a client connected
    from the start (and one from step ``late_step``), caught up after every step."""
    target = tmp / "live" / log.name
    sink = FoxgloveSink(ServeAddress(port=0))
    stack = ExitStack()
    clients = [Client(sink.address.url, stack)]
    steps = []

    def step() -> None:
        watch.step()
        steps.append(1)
        if len(steps) == late_step:
            clients.append(Client(sink.address.url, stack))
        for client in clients:
            client.catch_up(sink)

    with Watch([target], lambda event: None, sinks=[sink], clock=FakeClock()) as watch:
        write_in_chunks(sources(log, target), np.random.default_rng(seed), chunks, step)
        watch.finish("test")
        for client in clients:
            client.catch_up(sink)
    with stack:
        for client in clients:
            client.drain()
    return sink, clients


def exported(log: Path, tmp: Path):
    """The finished log's mission and its Foxglove export's schemas and messages, by
    topic, as the ``mcap`` library reads them."""
    mission = ingest(log, None).mission
    path = write_foxglove(mission, tmp / "export.mcap")
    schemas, messages = {}, {}
    with open(path, "rb") as f:
        for schema, channel, message in mcap.reader.make_reader(f).iter_messages():
            schemas[channel.topic] = (schema.name, schema.encoding, schema.data.decode(),
                                      channel.message_encoding)
            messages.setdefault(channel.topic, []).append((message.log_time, message.data))
    return mission, schemas, messages


def geojson_points(messages: list[tuple[int, bytes]]) -> list[list[float]]:
    """The [lon, lat] of each one-point FeatureCollection of a ``foxglove.GeoJSON`` topic."""
    return [json.loads(json.loads(data)["geojson"])["features"][0]["geometry"]["coordinates"]
            for _, data in messages]


def test_live_view_is_the_export_of_the_finished_file(tmp_path):
    sink, (first, late) = watch_live(DUCK, tmp_path, seed=3, chunks=16, late_step=8)
    mission, schemas, messages = exported(DUCK, tmp_path)
    assert first.info["op"] == "serverInfo" and first.info["name"] == "cptlogs watch"
    for client in (first, late):
        assert client.messages() == messages  # the late client got the history once
        for topic, subscription in client.current.items():
            channel = client.channels[subscription]
            assert (channel["schemaName"], channel["schemaEncoding"], channel["schema"],
                    channel["encoding"]) == schemas[topic]
    # the duck's cpt record (origin, threshold) follows its first data: the topics of the
    # first snapshots (x/y from the first fix, the default threshold) were advertised anew
    revised = {c["topic"] for c in first.channels.values() if c["id"] in first.unadvertised}
    assert sink.revisions == len(first.unadvertised) and "/nav" in revised  # x, y

    result = declare(mission)
    got = first.messages()
    lcdps = geojson_points(got["/map/lcdps"])
    assert len(lcdps) == len(result.lcdps) == 7
    assert np.allclose(lcdps, result.lcdps[["lon", "lat"]].to_numpy(), rtol=0, atol=1e-9)
    (declared,) = geojson_points(got["/map/declared_source"])
    assert result.declared and math.isclose(declared[0], result.lon, abs_tol=1e-9) and \
        math.isclose(declared[1], result.lat, abs_tol=1e-9)
    assert [json.loads(d)["lcdp"] for _, d in got["/siz"]] == list(range(1, 8))
    assert [t for t, _ in got["/siz"]] == (mission.meta.t0_ns
                                           + result.lcdps["t_eval_ns"]).tolist()
    nav = mission.table("nav")
    rows = [json.loads(d) for _, d in got["/nav"]]
    assert [t for t, _ in got["/nav"]] == series_ns(nav["time"]).tolist()
    assert [r["x"] for r in rows] == nav["x_m"].tolist()
    assert [r["y"] for r in rows] == nav["y_m"].tolist()
    assert len(got["/map/track"]) == int(np.isfinite(nav["lat"]).sum())


def test_each_message_is_sent_once_without_revision(tmp_path):
    sink, (client,) = watch_live(SCI, tmp_path, seed=5, chunks=6)
    _, _, messages = exported(SCI, tmp_path)
    assert sink.revisions == 0 and client.unadvertised == []
    assert client.messages() == messages
    assert sum(map(len, client.received.values())) == sum(map(len, messages.values()))
    assert not any(topic.startswith("/map/") for topic in messages)  # no origin: no map


@pytest.mark.parametrize(("text", "host", "port"), [
    ("8765", "127.0.0.1", 8765), ("0.0.0.0:9000", "0.0.0.0", 9000),
    ("localhost:0", "localhost", 0), ("[::1]:8765", "::1", 8765)])
def test_address(text, host, port):
    address = ServeAddress.parse(text)
    assert (address.host, address.port) == (host, port)
    assert address.url == (f"ws://[{host}]:{port}" if ":" in host else f"ws://{host}:{port}")


@pytest.mark.parametrize("text", ["", "abc", "host:", ":8765", "65536", "-1", "1.5",
                                  "a b:80", "127.0.0.1:８７"])
def test_bad_address(text):
    with pytest.raises(WatchError, match=r"\[HOST:\]PORT|port|host") as err:
        ServeAddress.parse(text)
    assert err.value.option == "address"


def test_a_port_in_use_is_refused(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(WatchError, match=f"cannot serve Foxglove on 127.0.0.1:{port}: "
                                             ".*in use"):
            FoxgloveSink(ServeAddress(port=port))


def test_close_stops_the_server_and_may_be_repeated():
    sink = FoxgloveSink(ServeAddress(port=0))
    with ExitStack() as stack:
        client = Client(sink.address.url, stack)
        sink.close()
        sink.close()
        client.drain()  # the server closed the connection
    with pytest.raises(OSError), connect(sink.address.url, subprotocols=[SUBPROTOCOL]):
        pass


def test_without_the_sdk_the_error_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "foxglove", None)  # import foxglove: ImportError
    with pytest.raises(MissingExtraError, match=r"'foxglove-sdk'.*cptlogs\[live\]"):
        FoxgloveSink(ServeAddress(port=0))
