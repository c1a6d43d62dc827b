"""The live Foxglove view of the watch: a Foxglove WebSocket server that publishes, as
the logs are written, what the Foxglove export writes of the finished files.

:class:`FoxgloveSink` (a :class:`~cptlogs.watch.sink.Sink`) serves the Foxglove WebSocket
protocol with the ``foxglove-sdk`` package (the ``live`` extra, imported when the sink
starts).  Its channels are the export's (:func:`cptlogs.export.foxglove.channels`): the
same topics, schemas and JSON messages, with the log times as message times.  At each
update they are built from the snapshot's mission and the declaration of its settled
samples (:func:`settled_declaration`), the stream rows up to the lag gate's horizon
(all of them for the finished files), and each topic publishes the messages beyond those
it has published.  When the mission kept the last update's rows before a time
(:meth:`~cptlogs.watch.replay.LiveReplay.kept_before`: a poll over windows), the topics
of rows (:data:`~cptlogs.export.foxglove.ROW_TOPICS`) keep the messages of those rows
and build those of the rows after, and the other topics keep theirs unless the watch
made an evaluation: an update costs what the poll brought.

- **A revision.** When a topic's messages no longer start with those it published (the
  log's origin arrived after the first data, a file was replaced, a smaller SIZ box
  replaced the one drawn), the topic's channel is closed (unadvertised) and advertised
  anew with its current messages: a client drops the old channel and subscribes to the
  new one, which holds exactly what the export of these samples holds.
- **A client that subscribes** to a channel is sent the channel's messages so far at
  once, to it alone (from the server's thread), then what the channel publishes: every
  subscriber gets every message of the channel once, whenever it connects.

The finished files' update publishes the export of the finished mission with the watch's
method and parameters: the messages received on each topic's last channel are then those
of ``cptlogs export --to foxglove`` of the dataset the watch writes.
"""

import bisect
import queue
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from cptlogs.dataset import Mission
from cptlogs.errors import WatchError
from cptlogs.export.foxglove import ROW_TOPICS, channels
from cptlogs.export.foxglovemap import Message
from cptlogs.export.foxschema import ENCODING, schema_bytes
from cptlogs.imports import optional_module
from cptlogs.replay.declare import Declaration, declaration_of
from cptlogs.replay.method import Evaluations, Streams
from cptlogs.watch.live import quiet
from cptlogs.watch.replay import LiveReplay

DEFAULT_HOST = "127.0.0.1"
"""The address served by default: this machine only (``0.0.0.0`` serves every network)."""
DEFAULT_PORT = 8765
"""The Foxglove app's default port for a WebSocket connection."""
SERVER_NAME = "cptlogs watch"
"""The server's name, shown by the Foxglove app."""
BACKLOG_MESSAGES = 10_000_000
"""How many messages the server queues for a client (the SDK's default, 1024, would drop
the oldest of an update's or a new subscriber's burst; the queue takes memory only as it
fills)."""

@dataclass(frozen=True)
class ServeAddress:
    """Where the server listens: ``host`` (a name or an IP address) and ``port`` (0: any
    free port, chosen when the server starts)."""

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT

    def __post_init__(self) -> None:
        if not self.host or any(c.isspace() for c in self.host):
            raise WatchError(f"the host to serve on must be a name or an IP address, got "
                             f"{self.host!r}", option="address")
        if isinstance(self.port, bool) or not isinstance(self.port, int) or not (
                0 <= self.port <= 65535):
            raise WatchError(f"the port to serve on must be a whole number from 0 to 65535 "
                             f"(0: any free port), got {self.port!r}", option="address")

    @classmethod
    def parse(cls, text: str) -> "ServeAddress":
        """``[HOST:]PORT`` (an IPv6 host in brackets, ``[::1]:8765``); the host defaults
        to :data:`DEFAULT_HOST`."""
        host, colon, port = text.strip().rpartition(":")
        if host.startswith("[") and host.endswith("]"):
            host = host[1:-1]
        if not (port.isascii() and port.isdigit()) or (colon and not host):
            raise WatchError(f"the address to serve on must be [HOST:]PORT (PORT from 0 to "
                             f"65535, 0: any free port), got {text!r}", option="address")
        return cls(host if colon else DEFAULT_HOST, int(port))

    @property
    def url(self) -> str:
        """The WebSocket URL a Foxglove client opens."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

def settled_declaration(live: LiveReplay, mission: Mission) -> Declaration:
    """The declaration the export draws for the samples ``live`` has settled: the
    method's offline replay of the snapshot, kept to as many evaluations as the watch
    has made (the offline and online evaluations are of the same LCDPs, in order;
    docs/watch.md, *Live and offline*); ``mission`` is the whole log so far
    (``live.whole_mission()``)."""
    streams = Streams.of(mission, live.streams.threshold)
    with quiet():  # LCDPs past a stream's end in an unfinished snapshot: left out below
        replayed = live.method.replay(streams, live.params)
    n = len(live.evaluations)
    kept = Evaluations({name: values[:n] for name, values in replayed.columns.items()})
    return declaration_of(mission, live.method, live.params,
                          live.past.n_hits + int(np.count_nonzero(live.streams.hit)), kept)

class FoxgloveSink:
    """A Foxglove WebSocket server at ``address`` fed by the watch (see the module
    docstring); it listens from construction (a port in use raises
    :class:`~cptlogs.errors.WatchError` at once) until :meth:`close`.

    :meth:`update` works out what is new on each topic and hands it to a sender thread,
    which also answers the server's subscriptions (the server's callbacks only queue
    them), so that every message reaches every subscriber once and in order; it
    returns when the sender is done.  It publishes nothing past the horizon
    (:attr:`~cptlogs.watch.sink.Sink.settled_only`) and draws the rows alone
    (:attr:`~cptlogs.watch.sink.Sink.rows_only`)."""

    settled_only = True
    rows_only = True

    def __init__(self, address: ServeAddress | None = None) -> None:
        address = address or ServeAddress()
        fox = optional_module("foxglove", "foxglove-sdk", "live",
                              "the live Foxglove view (watch's Foxglove server)")
        self._fox = fox
        self.context = fox.Context()
        self.published: dict[str, list[Message]] = {}
        """The messages published on each topic's current channel, in order (a topic
        closed by a revision and left without messages has an empty list); a channel's
        list is only extended (the sender reads as many as it was told), a new channel
        gets a new one."""
        self.channels: dict[str, Any] = {}
        """Each topic's current channel (a ``foxglove.Channel``; the sender's)."""
        self.revisions = 0
        """How many times a topic's channel was closed by a revision."""
        self._mission: Mission | None = None  # the whole mission of the last update
        self._messages: dict[str, list[Message]] = {}  # every message it made, by topic
        self._declared: tuple[int, Declaration] | None = None  # its evaluations, declaration
        self._subscribers: dict[int, set[int]] = {}  # channel id -> client ids (the sender's)
        # what the sender has published, by topic: the first of a list (``published``'s)
        self._sent: dict[str, tuple[list[Message], int]] = {}
        self._queue: queue.Queue[tuple[Any, ...]] = queue.Queue()
        self._error: BaseException | None = None
        try:
            self.server = fox.start_server(name=SERVER_NAME, host=address.host,
                                           port=address.port, context=self.context,
                                           server_listener=_Listener(self._queue),
                                           message_backlog_size=BACKLOG_MESSAGES)
        except RuntimeError as err:
            detail = str(err).removeprefix("FoxgloveError: ")
            raise WatchError(f"cannot serve Foxglove on {address.host}:{address.port}: "
                             f"{detail}; choose another port or host",
                             option="address") from err
        self.address = ServeAddress(address.host, int(self.server.port))
        self._sender = threading.Thread(target=self._send_all, name="cptlogs-foxglove",
                                        daemon=True)
        self._sender.start()
        self._closed = False

    def __enter__(self) -> "FoxgloveSink":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def update(self, live: LiveReplay, horizon_ns: int | None, now: float) -> None:
        """Publish what is new in ``live`` up to ``horizon_ns`` (``None``: everything)."""
        mission = live.whole_mission()
        from_ns = None if self._mission is None else live.kept_before(self._mission)
        declaration = self._declaration(live, mission, from_ns)
        made: dict[str, list[Message]] = {}
        for topic, schema, messages in channels(mission, declaration, from_ns):
            made[topic], same = self._built(topic, messages, from_ns, declaration)
            self._publish(topic, schema, made[topic], _upto(made[topic], horizon_ns), same)
        for topic in list(self.published):
            if topic not in made:
                self._publish(topic, "", [], 0, 0)
        self._mission, self._messages = mission, made
        self._declared = (len(live.evaluations), declaration)
        self._queue.join()
        if self._error is not None:
            raise self._error

    def _declaration(self, live: LiveReplay, mission: Mission,
                     from_ns: int | None) -> Declaration:
        """:func:`settled_declaration`, or the last update's when the mission kept its
        rows (``from_ns``: :meth:`_built`) and the watch made no evaluation since: the
        evaluations made before a window are carried on as they are."""
        if from_ns is not None and self._declared is not None and \
                self._declared[0] == len(live.evaluations):
            return self._declared[1]
        return settled_declaration(live, mission)

    def _built(self, topic: str, messages: Iterator[Message], from_ns: int | None,
               declaration: Declaration) -> tuple[list[Message], int]:
        """Every message of ``topic`` (past the horizon too) and how many of the first
        are those built at the last update.  When the mission kept the last update's
        rows before ``from_ns`` (``None``: not known), a topic of rows has the messages
        built of those rows followed by ``messages``, those of its rows from ``from_ns``
        on, and another topic, of the declaration and the mission's metadata, the last
        update's messages if the declaration is the last update's; else ``messages``.
        The lists are the sink's own (those of a topic of rows are changed in place)."""
        kept = self._messages.get(topic)
        if from_ns is None or kept is None:
            return list(messages), 0
        if topic in ROW_TOPICS:
            same = bisect.bisect_left(kept, from_ns, key=_time)
            del kept[same:]
            kept.extend(messages)
            return kept, same
        if self._declared is not None and declaration is self._declared[1]:
            return kept, len(kept)
        return list(messages), 0

    def close(self) -> None:
        """Stop the sender and the server (once)."""
        if not self._closed:
            self._closed = True
            self._queue.put(("stop",))
            self._sender.join()
            self.server.stop()

    def _publish(self, topic: str, schema: str, messages: list[Message], upto: int,
                 same: int) -> None:
        """Queue what ``topic`` gains of its first ``upto`` ``messages``; a revision first
        closes its channel.  The first ``same`` messages are known to be those built at
        the last update, so they are not compared with those published."""
        published = self.published.get(topic, [])
        if upto < len(published) or messages[same:len(published)] != published[same:]:
            self._queue.put(("close", topic))
            self.revisions += 1
            published = self.published[topic] = []
        if upto > len(published):
            start = len(published)
            published = self.published.setdefault(topic, published)
            published.extend(messages[start:upto])  # the sender reads its first upto alone
            self._queue.put(("publish_new", topic, schema, published, start, upto))

    def _send_all(self) -> None:
        """The sender: carry out the queued work, one item at a time, until ``stop``."""
        while True:
            work = self._queue.get()
            try:
                if work[0] == "stop":
                    return
                getattr(self, f"_{work[0]}")(*work[1:])
            except BaseException as err:  # re-raised by update, never lost in the thread
                self._error = err
            finally:
                self._queue.task_done()

    def _close(self, topic: str) -> None:
        channel = self.channels.pop(topic)
        self._subscribers.pop(channel.id(), None)
        del self._sent[topic]
        channel.close()

    def _publish_new(self, topic: str, schema: str, messages: list[Message], start: int,
                     end: int) -> None:
        if topic not in self.channels:
            self.channels[topic] = self._fox.Channel(
                topic, schema=self._fox.Schema(name=schema, encoding=ENCODING,
                                               data=schema_bytes(schema)),
                message_encoding="json", context=self.context)
        channel = self.channels[topic]
        self._sent[topic] = (messages, end)
        for client in sorted(self._subscribers.get(channel.id(), ())):
            _send(channel, messages[start:end], client)

    def _subscribe(self, client: int, channel_id: int, topic: str) -> None:
        """A new subscriber gets the channel's messages so far, then what it publishes."""
        channel = self.channels.get(topic)
        if channel is None or channel.id() != channel_id:
            return  # a channel closed since
        messages, end = self._sent[topic]
        _send(channel, messages[:end], client)
        self._subscribers.setdefault(channel_id, set()).add(client)

    def _unsubscribe(self, client: int, channel_id: int) -> None:
        self._subscribers.get(channel_id, set()).discard(client)


def _time(message: Message) -> int:
    return message[0]


def _upto(messages: list[Message], horizon_ns: int | None) -> int:
    """How many of ``messages`` (in time order) are at or before ``horizon_ns``
    (``None``: all)."""
    return len(messages) if horizon_ns is None else bisect.bisect_right(
        messages, horizon_ns, key=_time)


def _send(channel: Any, messages: list[Message], client: int) -> None:
    """``messages`` to one client (the SDK's sink id of a client is its id)."""
    for t, data in messages:
        channel.log(data, log_time=t, sink_id=client)


class _Listener:
    """The server's callbacks (``foxglove.websocket.ServerListener``), on its thread:
    they queue the subscription for the sender."""

    def __init__(self, work: "queue.Queue[tuple[Any, ...]]") -> None:
        self.work = work

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.work.put(("subscribe", client.id, channel.id, channel.topic))

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        self.work.put(("unsubscribe", client.id, channel.id))
