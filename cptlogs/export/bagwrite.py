"""Write a mission as a ROS 1 bag or a ROS 2 bag folder, in the topics of the ``ros2-*`` profiles.

The inverse of ``cptlogs ingest BAG --profile ros2-odometry --profile ros2-twist
--profile ros2-fluorometer`` (and ``ros2-navsat``): nav as
``nav_msgs/msg/Odometry`` on ``/odom`` (x/y metres east/north, the heading as
an ENU yaw quaternion) and, when the mission has lat/lon, as
``sensor_msgs/msg/NavSatFix`` on ``/gps/fix``; flow as
``geometry_msgs/msg/TwistStamped`` on ``/adcp/twist``; chem as
``std_msgs/msg/Float64`` on ``/fluorometer`` (Float64, not Float32: 24 bits
would round volts and could move a sample across the threshold).  Header
stamps and the bag's receive times are the mission times.  Written with
``rosbags`` (extra ``cptlogs[ros]``), atomically.

The stamp that lets force replace an output: in a ROS 1 bag, the padding of the
bag header record (which readers skip) holds :data:`BAG_STAMP`; a ROS 2 bag
folder has ``custom_data`` ``cptlogs.writer: cptlogs`` in its ``metadata.yaml``
and cptlogs' manifest.
"""

import math
import os
import shutil
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from cptlogs.dataset.mission import Mission
from cptlogs.files.atomic import atomic_dir, atomic_file
from cptlogs.files.outputs import GENERATOR, SCAN_BYTES, DirOutput, FileOutput
from cptlogs.imports import optional_module
from cptlogs.ingest.bagscan import MAGIC
from cptlogs.ingest.rosbag import METADATA
from cptlogs.timefmt import NS_PER_S, series_ns

BAG_STAMP = f"written by {GENERATOR} export".encode()
"""Held in the padding of a ROS 1 bag's header record (its first 4 kB)."""
CUSTOM_KEY = "cptlogs.writer"
"""The rosbag2 ``custom_data`` key whose value :data:`GENERATOR` marks a folder as ours."""


def _bag_stamped(path: Path) -> bool:
    with open(path, "rb") as f:
        head = f.read(SCAN_BYTES)
    return head.startswith(MAGIC) and BAG_STAMP in head


BAG = FileOutput("a ROS 1 bag", _bag_stamped)
ROSBAG2 = DirOutput("a ROS 2 bag folder",
                    lambda path: f"{CUSTOM_KEY}: {GENERATOR}" in _text(path / METADATA))
TOPICS = {"odom": "/odom", "fix": "/gps/fix", "flow": "/adcp/twist", "chem": "/fluorometer"}
"""The topics written: those of the shipped ros2-* profiles."""
TYPES = {"odom": "nav_msgs/msg/Odometry", "fix": "sensor_msgs/msg/NavSatFix",
         "flow": "geometry_msgs/msg/TwistStamped", "chem": "std_msgs/msg/Float64"}
FRAME, CHILD_FRAME = "map", "base_link"


def _text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""


def _rosbags() -> Any:
    return optional_module("rosbags.typesys", "rosbags", "ros", "writing ROS bags")


def write_bag(mission: Mission, path: Path | str, force: bool = False) -> Path:
    """Write ``mission`` as a ROS 1 bag at ``path``, atomically."""
    typesys = _rosbags()
    from rosbags.rosbag1 import Writer

    store = typesys.get_typestore(typesys.Stores.ROS1_NOETIC)
    path = Path(path)
    with atomic_file(path, force=force, kind=BAG) as tmp:
        tmp.unlink()
        with Writer(tmp) as writer:
            conns = {k: writer.add_connection(TOPICS[k], TYPES[k], typestore=store)
                     for k in _kinds(mission)}
            for kind, time_ns, message in _messages(mission, store):
                writer.write(conns[kind], time_ns, store.serialize_ros1(message, TYPES[kind]))
        _stamp(tmp)
    return path


def _stamp(path: Path) -> None:
    """Put :data:`BAG_STAMP` at the start of the bag header record's padding."""
    with open(path, "r+b") as f:
        f.seek(len(MAGIC))
        (header_len,) = struct.unpack("<I", f.read(4))
        f.seek(header_len, os.SEEK_CUR)
        (pad_len,) = struct.unpack("<I", f.read(4))
        if pad_len < len(BAG_STAMP):
            raise RuntimeError(f"bag header padding of {pad_len} bytes cannot hold the stamp")
        f.write(BAG_STAMP)


def write_rosbag2(mission: Mission, folder: Path | str, force: bool = False,
                  storage: str = "sqlite3") -> Path:
    """Write ``mission`` as a ROS 2 bag folder (``sqlite3`` or ``mcap`` storage), atomically."""
    typesys = _rosbags()
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    folder = Path(folder)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with atomic_dir(folder, ROSBAG2, force=force) as tmp:
        inner = tmp / folder.name
        with Writer(inner, version=9, storage_plugin=plugin) as writer:
            writer.set_custom_data(CUSTOM_KEY, GENERATOR)
            conns = {k: writer.add_connection(TOPICS[k], TYPES[k], typestore=store)
                     for k in _kinds(mission)}
            for kind, time_ns, message in _messages(mission, store):
                writer.write(conns[kind], time_ns, store.serialize_cdr(message, TYPES[kind]))
        for entry in inner.iterdir():
            shutil.move(entry, tmp / entry.name)
        inner.rmdir()
    return folder


def _kinds(mission: Mission) -> list[str]:
    kinds = ["odom"] if "nav" in mission.streams else []
    if "nav" in mission.streams and mission.table("nav")["lat"].notna().any():
        kinds.append("fix")
    return kinds + [k for k in ("flow", "chem") if k in mission.streams]


def _messages(mission: Mission, store: Any) -> Iterator[tuple[str, int, Any]]:
    """(kind, time ns, message) of every message, in time order."""
    found = []
    for kind in _kinds(mission):
        table = mission.table("nav" if kind in ("odom", "fix") else kind)
        times = series_ns(table["time"])
        make = {"odom": _odometry, "fix": _navsat, "flow": _twist, "chem": _float}[kind]
        found += [(int(t), i, kind, make(store, _header(store, int(t)), row))
                  for i, (t, row) in enumerate(zip(times, table.itertuples(index=False),
                                                   strict=True))]
    found.sort(key=lambda m: (m[0], m[1]))
    for time_ns, _, kind, message in found:
        yield kind, time_ns, message


def _header(store: Any, time_ns: int) -> Any:
    types = store.types
    stamp = types["builtin_interfaces/msg/Time"](sec=time_ns // NS_PER_S,
                                                 nanosec=time_ns % NS_PER_S)
    fields = {"stamp": stamp, "frame_id": FRAME}
    if "seq" in types["std_msgs/msg/Header"].__dataclass_fields__:
        fields["seq"] = 0
    return types["std_msgs/msg/Header"](**fields)


def _odometry(store: Any, header: Any, row: Any) -> Any:
    t = store.types
    heading = getattr(row, "heading_deg", math.nan)
    yaw = math.radians(90.0 - heading) if math.isfinite(heading) else 0.0
    pose = t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=float(row.x_m), y=float(row.y_m), z=0.0),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                      w=math.cos(yaw / 2)))
    vector = t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    twist = t["geometry_msgs/msg/Twist"](linear=vector, angular=vector)
    covariance = np.zeros(36)
    return t["nav_msgs/msg/Odometry"](
        header=header, child_frame_id=CHILD_FRAME,
        pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=covariance),
        twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=covariance))


def _navsat(store: Any, header: Any, row: Any) -> Any:
    t = store.types
    status = t["sensor_msgs/msg/NavSatStatus"](status=0, service=1)
    return t["sensor_msgs/msg/NavSatFix"](
        header=header, status=status, latitude=float(row.lat), longitude=float(row.lon),
        altitude=0.0, position_covariance=np.zeros(9), position_covariance_type=0)


def _twist(store: Any, header: Any, row: Any) -> Any:
    t = store.types
    linear = t["geometry_msgs/msg/Vector3"](x=float(row.east_mps), y=float(row.north_mps), z=0.0)
    angular = t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    return t["geometry_msgs/msg/TwistStamped"](
        header=header, twist=t["geometry_msgs/msg/Twist"](linear=linear, angular=angular))


def _float(store: Any, header: Any, row: Any) -> Any:
    return store.types["std_msgs/msg/Float64"](data=float(row.value))
