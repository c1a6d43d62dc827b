"""Decoding the messages of a ROS bag's mapped topics, and what was read (:class:`BagContent`).

A bag stores the message definition of each connection (ROS 1 connection records, ROS 2
storage).  Only the definitions of the topics a profile maps are parsed, when their
first message is decoded, so a definition rosbags cannot parse on a topic nobody asked
for (a service event's ``.srv`` text) costs nothing.  A mapped topic whose bag stores no
definition (sqlite3 storage before rosbag2 schema 4), or one that does not parse or does
not fit its messages, is decoded with the standard type of a ROS distribution (ROS 2:
the distribution asked for, :mod:`cptlogs.rosdistro`; ROS 1: Noetic), with a note saying
so.  A topic neither decodes is an error saying why, naming the bag's definition only
when it is at fault.
"""

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from cptlogs.errors import IngestError
from cptlogs.imports import optional_module

IDL_SEPARATOR = "=" * 80 + "\n"
"""Between the IDL files of one ROS 2 definition (as rosbag2 writes ``ros2idl``)."""
SHOWN_CHARS = 160
"""A third-party reason quoted in a message is cut to this many characters."""


@dataclass(frozen=True)
class ConnectionType:
    """One connection's topic, message type (ROS 2 form) and stored definition.

    ``msgdef`` is the definition text, empty when the bag stores none; ``idl`` says it is
    ROS 2 IDL rather than ``.msg`` text.
    """

    topic: str
    msgtype: str
    msgdef: str = ""
    idl: bool = False


@dataclass
class BagContent:
    """What was read from a bag: per topic its message type, the number of messages the
    bag holds (``counts``) and the mapped messages with their bag times; the notes, and
    why not every message the bag holds or states was read (``loss``, ``None`` when all
    were)."""

    types: dict[str, str] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    times: dict[str, list[int]] = field(default_factory=dict)
    messages: dict[str, list[Any]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    loss: str | None = None

    def add(self, topic: str, time_ns: int, message: Any) -> None:
        self.times.setdefault(topic, []).append(time_ns)
        self.messages.setdefault(topic, []).append(message)

    @property
    def complete(self) -> bool:
        return self.loss is None

    def lose(self, note: str) -> None:
        """Note that messages are lost (the first such note is the ``loss``)."""
        self.notes.append(note)
        self.loss = self.loss or note

    def read(self, topic: str) -> int:
        """How many messages of ``topic`` were read."""
        return len(self.times.get(topic, ()))


def shown(err: Exception) -> str:
    """``Type: message`` of a third-party error, on one line and at most SHOWN_CHARS long."""
    text = " ".join(f"{type(err).__name__}: {err}".split())
    return text if len(text) <= SHOWN_CHARS else f"{text[:SHOWN_CHARS - 3]}..."


Decode = Callable[[bytes], Any]


class Decoders:
    """The decoder of each mapped connection, chosen on its first message.

    ``where`` (the bag's path) prefixes errors and notes; ``ros2`` says the payloads
    are CDR (else ROS 1 serialisation); ``distro`` is the ROS 2 distribution whose
    standard types stand in for missing or unusable definitions, ``given`` whether the
    user chose it (else it is the default, assumed).
    """

    def __init__(self, where: str, ros2: bool, distro: str, given: bool = False) -> None:
        self.where, self.ros2 = where, ros2
        self.store_name = f"ros2_{distro}" if ros2 else "ros1_noetic"
        self.label = f"ROS 2 {distro}" if ros2 else "ROS 1 noetic"
        self.distro_was = "given" if given and ros2 else "assumed"
        self.notes: list[str] = []
        self._decoders: dict[ConnectionType, Decode] = {}
        self._standard: Any = None

    def decode(self, conn: ConnectionType, raw: bytes) -> Any:
        """The message of ``raw`` on ``conn``; IngestError when it is not a valid one."""
        decode = self._decoders.get(conn)
        if decode is None:
            return self._first(conn, raw)
        try:
            return decode(raw)
        except Exception as err:  # rosbags' failure on these bytes is bad input
            raise IngestError(f"{self.where}: topic {conn.topic}: a message is not a valid "
                              f"{conn.msgtype} ({shown(err)})") from err

    def _first(self, conn: ConnectionType, raw: bytes) -> Any:
        """Decode the first message of ``conn``: the bag's definition, else the standard one.

        When both fail and the bag's definition parsed, the message is at fault, not it.
        """
        problems, misfit = [], None
        try:
            return self._keep(conn, self._stored(conn), raw)
        except _Unusable as err:
            problems.append(str(err))
        except Exception as err:  # the definition does not fit these bytes
            misfit = err
            problems.append(f"the bag's definition of {conn.msgtype} does not fit its "
                            f"messages ({shown(err)})")
        try:
            message = self._keep(conn, self._standard_type(conn), raw)
        except _Unusable as err:
            problems.append(str(err))
        except Exception as err:  # nor does the standard one
            problems.append(f"the standard {conn.msgtype} of {self.label} does not fit "
                            f"either ({shown(err)})")
        else:
            self.notes.append(f"{self.where}: topic {conn.topic}: {problems[0]}; decoded with "
                              f"the standard {conn.msgtype} of {self.label}, the distribution "
                              f"{self.distro_was}")
            return message
        if misfit is not None:
            raise IngestError(f"{self.where}: topic {conn.topic}: a message is not a valid "
                              f"{conn.msgtype} ({shown(misfit)})") from misfit
        raise IngestError(f"{self.where}: topic {conn.topic} carries {conn.msgtype}, which "
                          f"cannot be decoded: {'; '.join(problems)}",
                          option="ros_distro" if self.ros2 else None)

    def _keep(self, conn: ConnectionType, decode: Decode, raw: bytes) -> Any:
        """``raw`` decoded, and ``decode`` kept for the rest of ``conn``'s messages."""
        message = decode(raw)
        self._decoders[conn] = decode
        return message

    def _stored(self, conn: ConnectionType) -> Decode:
        if not conn.msgdef:
            raise _Unusable(f"the bag stores no definition of {conn.msgtype}")
        typesys = _typesys()
        store = typesys.get_typestore(typesys.Stores.EMPTY)
        try:
            store.register(_parsed(typesys, conn))
        except Exception as err:  # a malformed message definition in the bag
            raise _Unusable(f"the bag's definition of {conn.msgtype} does not parse "
                            f"({shown(err)})") from err
        return self._deserializer(store, conn.msgtype)

    def _standard_type(self, conn: ConnectionType) -> Decode:
        if self._standard is None:
            typesys = _typesys()
            self._standard = typesys.get_typestore(typesys.Stores(self.store_name))
        if conn.msgtype not in self._standard.fielddefs:
            raise _Unusable(f"{self.label} has no standard type {conn.msgtype}")
        return self._deserializer(self._standard, conn.msgtype)

    def _deserializer(self, store: Any, msgtype: str) -> Decode:
        if self.ros2:
            return lambda raw: store.deserialize_cdr(raw, msgtype)
        return lambda raw: store.deserialize_ros1(raw, msgtype)


class _Unusable(Exception):
    """A definition that cannot decode a topic at all (missing, or not parsing)."""


def _typesys() -> Any:
    return optional_module("rosbags.typesys", "rosbags", "ros", "reading ROS bags")


def _parsed(typesys: Any, conn: ConnectionType) -> dict:
    """The types of a stored definition: ``.msg`` text with its dependencies, or ROS 2 IDL."""
    if not conn.idl:
        return typesys.get_types_from_msg(conn.msgdef, conn.msgtype)
    if not conn.msgdef.startswith(f"{IDL_SEPARATOR}IDL: "):
        return typesys.get_types_from_idl(conn.msgdef)
    types: dict = {}
    for part in conn.msgdef.split(IDL_SEPARATOR)[1:]:
        types.update(typesys.get_types_from_idl(part.partition("\n")[2]))
    return types


def connection_type(connection: Any) -> ConnectionType:
    """The :class:`ConnectionType` of a rosbags ``Connection``."""
    fmt = connection.msgdef.format.name
    return ConnectionType(connection.topic, connection.msgtype,
                          connection.msgdef.data if fmt != "NONE" else "", idl=fmt == "IDL")


def read_topics(bag: BagContent, reader: Any, wanted: set[str], decoders: Decoders) -> None:
    """Every message on ``wanted`` topics of an open rosbags reader (ROS 1 bag or ROS 2
    storage file) decoded into ``bag``; ``bag.counts`` gains the messages each topic of
    the reader holds (as its index or storage says).  rosbags' errors pass through."""
    for connection in reader.connections:
        bag.types.setdefault(connection.topic, connection.msgtype)
        bag.counts[connection.topic] = bag.counts.get(connection.topic, 0) + connection.msgcount
    mapped = [c for c in reader.connections if c.topic in wanted]
    if not mapped:  # rosbags reads every topic when given none
        return
    types = {c.id: connection_type(c) for c in mapped}
    for connection, time_ns, raw in reader.messages(connections=mapped):
        bag.add(connection.topic, time_ns, decoders.decode(types[connection.id], raw))


def check_read(bag: BagContent, wanted: set[str], where: str, held_by: str) -> None:
    """An IngestError when a mapped topic yielded fewer or more messages than ``held_by``
    (the bag's index, its storage) says it holds: never a topic read as empty that has
    messages."""
    for topic in sorted(wanted & set(bag.counts)):
        if bag.read(topic) != bag.counts[topic]:
            raise IngestError(f"{where}: topic {topic}: {bag.read(topic)} messages read of the "
                              f"{bag.counts[topic]} {held_by} holds; the bag cannot be read "
                              "whole")
