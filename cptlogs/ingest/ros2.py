"""ROS 2 messages in MCAP: CDR payloads decoded into Arrow tables of nested records.

Decoding uses ``mcap-ros2-support`` (extra ``cptlogs[ros2]``) with the channel's
``ros2msg`` schema.  Each message becomes one row whose nested messages are
struct columns, so dotted field paths (``header.stamp``,
``pose.pose.position.x``) address it exactly as they address JSON messages;
``builtin_interfaces/Time`` stays a ``{sec, nanosec}`` record.  Shipped profiles
for the common message types are in ``cptlogs/profiles/ros2-*.toml``.
"""

from collections.abc import Callable
from typing import Any

import pyarrow as pa
from mcap.records import Channel, Schema

from cptlogs.errors import IngestError
from cptlogs.imports import optional_module

ROS2MSG = "ros2msg"
SHIPPED_FOR_TYPE = {
    "sensor_msgs/msg/NavSatFix": "ros2-navsat",
    "nav_msgs/msg/Odometry": "ros2-odometry",
    "geometry_msgs/msg/TwistStamped": "ros2-twist",
    "geometry_msgs/msg/Vector3Stamped": "ros2-vector3",
    "std_msgs/msg/Float32": "ros2-fluorometer",
    "std_msgs/msg/Float64": "ros2-fluorometer",
}
"""The shipped profile (``cptlogs/profiles/NAME.toml``) for each common message type."""

Decoder = Callable[[bytes], Any]
_DECODERS: dict[tuple[str, bytes], Decoder] = {}
_PLANS: dict[type, tuple[tuple[str, bool, bool], ...]] = {}


def decode_batch(schema: Schema | None, channel: Channel, payloads: list[bytes],
                 where: str = "") -> pa.Table:
    """One row per CDR payload of ``channel``, messages converted to nested records.

    ``where`` (e.g. the file name) prefixes error messages.
    """
    place = f"{where}: topic {channel.topic!r}" if where else f"topic {channel.topic!r}"
    decoder = decoder_for(schema, place)  # refuses a missing schema
    kind = schema.name if schema is not None else ""
    rows = []
    for i, payload in enumerate(payloads):
        try:
            message = decoder(payload)
        except Exception as err:  # the CDR reader's failure on these bytes is bad input
            raise IngestError(f"{place}: message {i} of this batch is not a valid "
                              f"{kind} CDR payload ({type(err).__name__}: {err})") from err
        rows.append(to_record(message))
    try:
        return pa.Table.from_pylist(rows)
    except (pa.ArrowInvalid, pa.ArrowTypeError) as err:
        raise IngestError(f"{place}: {kind} messages disagree on a field's type: "
                          f"{err}") from err


def decoder_for(schema: Schema | None, place: str) -> Decoder:
    """The cached decoder of a ROS 2 schema (keyed by name and text, not the per-file id)."""
    if schema is None or schema.encoding != ROS2MSG:
        found = "no schema" if schema is None else f"schema encoding {schema.encoding!r}"
        raise IngestError(f"{place}: CDR messages with {found} cannot be decoded; "
                          f"cptlogs needs {ROS2MSG!r} schemas (ROS 2 message definitions)")
    key = (schema.name, bytes(schema.data))
    if key not in _DECODERS:
        _DECODERS[key] = _build_decoder(schema, place)
    return _DECODERS[key]


def _build_decoder(schema: Schema, place: str) -> Decoder:
    decoders = optional_module("mcap_ros2.decoder", "mcap-ros2-support", "ros2",
                               "decoding ROS 2 messages")
    try:
        decoder = decoders.DecoderFactory().decoder_for("cdr", schema)
    except Exception as err:  # a malformed message definition in the file
        raise IngestError(f"{place}: cannot parse the ROS 2 definition of {schema.name!r} "
                          f"({type(err).__name__}: {err})") from err
    if decoder is None:
        raise IngestError(f"{place}: no ROS 2 decoder for schema {schema.name!r}")
    return decoder


def to_record(message: Any) -> dict[str, Any]:
    """A decoded ROS 2 message as nested dicts (field name -> value), recursively."""
    plan = _PLANS.get(type(message)) or _plan(message)
    record = {}
    for name, nested, array in plan:
        value = getattr(message, name)
        if nested:
            value = to_record(value)
        elif array and value and hasattr(value[0], "__slots__"):
            value = [to_record(item) for item in value]
        record[name] = value
    return record


def _plan(message: Any) -> tuple[tuple[str, bool, bool], ...]:
    """Per field of a message class: its name, whether it is a message, whether a list."""
    plan = tuple(
        (name, hasattr(getattr(message, name), "__slots__"),
         isinstance(getattr(message, name), list))
        for name in message.__slots__
    )
    _PLANS[type(message)] = plan
    return plan


def profile_hint(schema: Schema | None) -> str:
    """What to do when a ROS 2 topic does not fit the layout: the shipped profile, if any."""
    return type_hint(schema.name if schema is not None else None)


def type_hint(msgtype: str | None) -> str:
    """The shipped profile for message type ``msgtype`` (ROS 2 name), or how to write one."""
    name = msgtype or "an unknown message type"
    if name in SHIPPED_FOR_TYPE:
        return f"the topic carries {name}: try the shipped profile {SHIPPED_FOR_TYPE[name]}"
    return (f"the topic carries {name}, for which cptlogs ships no profile: write one that "
            "maps its fields (docs/ingest.md, Profiles)")
