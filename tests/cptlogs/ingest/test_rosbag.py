"""ROS 1 bags and ROS 2 bag folders: the shipped ros2-* profiles on hand-made bags (rosbags'
writers), recognition, a cut-short bag, garbage."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from cptlogs.errors import IngestError, MissingExtraError
from cptlogs.ingest.formats import detect
from cptlogs.ingest.profile import resolve_profile
from cptlogs.ingest.rosbag import RosbagReader

T0 = 1_700_000_000  # Unix seconds of the first header stamp
LOG_DELAY_NS = 250_000_000  # receive time = stamp + 0.25 s, so the two clocks differ
STORES = {"ros1": get_typestore(Stores.ROS1_NOETIC), "ros2": get_typestore(Stores.ROS2_HUMBLE)}


def stamp_ns(i: int) -> int:
    return (T0 + i) * 1_000_000_000 + 1000 * i


def header(store, i: int):
    t = store.types
    fields = {"stamp": t["builtin_interfaces/msg/Time"](sec=T0 + i, nanosec=1000 * i),
              "frame_id": "map"}
    if "seq" in t["std_msgs/msg/Header"].__dataclass_fields__:
        fields["seq"] = i
    return t["std_msgs/msg/Header"](**fields)


def vector(store, x, y, z=0.0):
    return store.types["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def navsat(store, i):
    t = store.types
    return t["sensor_msgs/msg/NavSatFix"](
        header=header(store, i), status=t["sensor_msgs/msg/NavSatStatus"](status=0, service=1),
        latitude=36.0 + i * 1e-4, longitude=-75.0 - i * 1e-4, altitude=-30.0,
        position_covariance=np.zeros(9), position_covariance_type=0)


def odometry(store, i):
    t = store.types
    yaw = math.radians(30.0)  # ENU yaw 30 deg = compass heading 60 deg
    pose = t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=10.0 + i, y=-5.0 * i, z=-2.0),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                      w=math.cos(yaw / 2)))
    twist = t["geometry_msgs/msg/Twist"](linear=vector(store, 0, 0), angular=vector(store, 0, 0))
    return t["nav_msgs/msg/Odometry"](
        header=header(store, i), child_frame_id="base_link",
        pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))


def twist(store, i):
    t = store.types
    return t["geometry_msgs/msg/TwistStamped"](
        header=header(store, i),
        twist=t["geometry_msgs/msg/Twist"](linear=vector(store, 0.5 + i, -0.25 * i),
                                           angular=vector(store, 9.0, 9.0)))


def vector3(store, i):
    return store.types["geometry_msgs/msg/Vector3Stamped"](
        header=header(store, i), vector=vector(store, 0.5 + i, -0.25 * i))


def float32(store, i):
    return store.types["std_msgs/msg/Float32"](data=0.125 * i)  # exact in 24 bits


def float64(store, i):
    return store.types["std_msgs/msg/Float64"](data=0.1 * i)


CASES = {  # profile, topic, message type, maker
    "navsat": ("ros2-navsat", "/gps/fix", "sensor_msgs/msg/NavSatFix", navsat),
    "odometry": ("ros2-odometry", "/odom", "nav_msgs/msg/Odometry", odometry),
    "twist": ("ros2-twist", "/adcp/twist", "geometry_msgs/msg/TwistStamped", twist),
    "vector3": ("ros2-vector3", "/adcp/velocity", "geometry_msgs/msg/Vector3Stamped", vector3),
    "float32": ("ros2-fluorometer", "/fluorometer", "std_msgs/msg/Float32", float32),
    "float64": ("ros2-fluorometer", "/fluorometer", "std_msgs/msg/Float64", float64),
}
N = 4


def write_bag(kind: str, path: Path, topic: str, msgtype: str, make, n: int = N) -> Path:
    """A ROS 1 bag (``kind`` ros1) or ROS 2 bag folder (ros2, ros2-mcap) of ``n`` messages."""
    store = STORES["ros1" if kind == "ros1" else "ros2"]
    if kind == "ros1":
        with Writer1(path) as writer:
            conn = writer.add_connection(topic, msgtype, typestore=store)
            for i in range(n):
                writer.write(conn, stamp_ns(i) + LOG_DELAY_NS,
                             store.serialize_ros1(make(store, i), msgtype))
        return path
    plugin = StoragePlugin.MCAP if kind == "ros2-mcap" else StoragePlugin.SQLITE3
    with Writer2(path, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(topic, msgtype, typestore=store)
        for i in range(n):
            writer.write(conn, stamp_ns(i) + LOG_DELAY_NS,
                         store.serialize_cdr(make(store, i), msgtype))
    return path


def read(path: Path, profile: str):
    return RosbagReader().read(path, resolve_profile(profile), None)


@pytest.mark.parametrize("kind", ["ros1", "ros2", "ros2-mcap"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_shipped_profiles_read_each_message_type(tmp_path, kind, case):
    profile, topic, msgtype, make = CASES[case]
    name = "b.bag" if kind == "ros1" else "b"
    path = write_bag(kind, tmp_path / name, topic, msgtype, make)
    assert detect(path).name == "rosbag"
    data = read(path, profile)
    stamps = [stamp_ns(i) for i in range(N)]
    logs = [s + LOG_DELAY_NS for s in stamps]
    i = np.arange(N)
    if case == "navsat":
        nav = data.streams["nav"]
        assert nav["time_ns"].tolist() == stamps
        assert nav["lat"].to_numpy() == pytest.approx(36.0 + i * 1e-4, abs=1e-12)
        assert nav["lon"].to_numpy() == pytest.approx(-75.0 - i * 1e-4, abs=1e-12)
        assert "altitude_m" not in nav
    elif case == "odometry":
        nav = data.streams["nav"]
        assert nav["time_ns"].tolist() == stamps
        assert nav["x_m"].tolist() == (10.0 + i).tolist()
        assert nav["y_m"].tolist() == (-5.0 * i).tolist()
        assert nav["heading_deg"].to_numpy() == pytest.approx(60.0, abs=1e-9)
    elif case in ("twist", "vector3"):
        flow = data.streams["flow"]
        assert flow["time_ns"].tolist() == stamps
        assert flow["east_mps"].tolist() == (0.5 + i).tolist()
        assert flow["north_mps"].tolist() == (-0.25 * i).tolist()
    else:
        chem = data.streams["chem"]
        assert chem["time_ns"].tolist() == logs  # no header: the bag's receive time
        step = 0.125 if case == "float32" else 0.1
        assert chem["value"].tolist() == (step * i).tolist()
    assert data.provenance[0].complete and data.provenance[0].format == "rosbag"
    assert data.provenance[0].messages == N


def test_a_ros2_mcap_folder_is_a_rosbag_and_its_mcap_file_alone_is_mcap(tmp_path):
    _, topic, msgtype, make = CASES["twist"]
    folder = write_bag("ros2-mcap", tmp_path / "run", topic, msgtype, make)
    assert detect(folder).name == "rosbag"
    assert detect(next(folder.glob("*.mcap"))).name == "mcap"


def test_a_ros1_bag_without_the_bag_suffix_is_read_by_content(tmp_path):
    _, topic, msgtype, make = CASES["twist"]
    path = write_bag("ros1", tmp_path / "b.bag", topic, msgtype, make)
    renamed = path.rename(tmp_path / "recording.dat")
    assert detect(renamed).name == "rosbag"
    data = read(renamed, "ros2-twist")
    assert data.streams["flow"]["east_mps"].tolist() == [0.5, 1.5, 2.5, 3.5]
    assert data.provenance[0].complete and not data.notes  # through its index, whole


def test_a_cut_short_ros1_bag_keeps_its_whole_messages_and_is_incomplete(tmp_path):
    _, topic, msgtype, make = CASES["float64"]
    store = STORES["ros1"]
    path = tmp_path / "b.bag"
    with Writer1(path) as writer:
        writer.chunk_threshold = 256  # many small chunks, so a cut keeps the first ones
        conn = writer.add_connection(topic, msgtype, typestore=store)
        for i in range(200):
            writer.write(conn, stamp_ns(i), store.serialize_ros1(make(store, i), msgtype))
    data = path.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: len(data) // 2])
    result = read(cut, "ros2-fluorometer")
    values = result.streams["chem"]["value"].tolist()
    assert 50 < len(values) < 200
    assert values == [0.1 * i for i in range(len(values))]  # every kept one whole and in order
    assert not result.provenance[0].complete
    assert "read record by record" in result.notes[0] and "cut short" in result.notes[0]


def test_an_unindexed_ros1_bag_is_read_and_incomplete(tmp_path):
    _, topic, msgtype, make = CASES["float64"]
    path = write_bag("ros1", tmp_path / "b.bag", topic, msgtype, make)
    data = bytearray(path.read_bytes())
    at = data.index(b"index_pos=") + len(b"index_pos=")
    data[at:at + 8] = bytes(8)  # index_pos 0: what a recorder killed before closing leaves
    path.write_bytes(bytes(data))
    result = read(path, "ros2-fluorometer")
    assert result.streams["chem"]["value"].tolist() == [0.1 * i for i in range(N)]
    assert not result.provenance[0].complete
    assert "not indexed" in result.notes[0]


def test_garbage_and_broken_bags_are_ingest_errors(tmp_path):
    noise = tmp_path / "noise.bag"
    noise.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(IngestError, match="not a ROS 1 bag"):
        read(noise, "ros2-twist")
    headless = tmp_path / "headless.bag"
    headless.write_bytes(b"#ROSBAG V2.0\n" + b"\xff" * 100)
    with pytest.raises(IngestError, match="no message of the topics asked for could be read"):
        read(headless, "ros2-twist")
    folder = tmp_path / "bad"
    folder.mkdir()
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: 3\n")
    with pytest.raises(IngestError, match="not a valid rosbag2 metadata file"):
        read(folder, "ros2-twist")


def test_a_missing_topic_names_the_topics_there(tmp_path):
    _, _, msgtype, make = CASES["twist"]
    path = write_bag("ros1", tmp_path / "b.bag", "/current", msgtype, make)
    with pytest.raises(IngestError, match=r"no topic '/adcp/twist' .*\['/current'\]"):
        read(path, "ros2-twist")


def test_a_profile_that_does_not_fit_names_the_shipped_one(tmp_path):
    _, _, msgtype, make = CASES["vector3"]
    path = write_bag("ros2", tmp_path / "b", "/adcp/twist", msgtype, make)
    with pytest.raises(IngestError, match="try the shipped profile ros2-vector3"):
        read(path, "ros2-twist")


@pytest.mark.parametrize("kind", ["ros1", "ros2"])
def test_without_rosbags_the_error_names_the_extra(tmp_path, monkeypatch, kind):
    _, topic, msgtype, make = CASES["twist"]
    path = write_bag(kind, tmp_path / ("b.bag" if kind == "ros1" else "b"), topic, msgtype, make)
    monkeypatch.setitem(sys.modules, "rosbags", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'cptlogs\[ros\]'"):
        read(path, "ros2-twist")


def test_a_cut_short_message_in_a_scanned_bag_is_an_error_naming_the_topic(tmp_path):
    _, topic, msgtype, make = CASES["twist"]
    path = write_bag("ros1", tmp_path / "b.bag", topic, msgtype, make)
    data = bytearray(path.read_bytes())
    at = data.index(b"index_pos=") + len(b"index_pos=")
    data[at:at + 8] = bytes(8)
    frame = data.index(b"map")  # the first message's frame_id: its length field precedes it
    data[frame - 4:frame] = (10**6).to_bytes(4, "little")
    path.write_bytes(bytes(data))
    with pytest.raises(IngestError, match="topic /adcp/twist: a message is not a valid "
                                          "geometry_msgs/msg/TwistStamped"):
        read(path, "ros2-twist")


REAL_ROS1 = Path(__file__).resolve().parents[2] / "data" / "rosbags" / "ros1"
TURTLESIM = REAL_ROS1.parent / "turtlesim.toml"


@pytest.fixture(scope="module")
def turtle_poses():
    """The nav of the plain turtlesim bag, as the reader gives it."""
    return RosbagReader().read(REAL_ROS1 / "example.bag", resolve_profile(TURTLESIM),
                               None).streams["nav"]


@pytest.mark.parametrize("name", ["example.bag", "example-lz4.bag", "example-bz2.bag"])
def test_the_turtlesim_bags_give_1344_poses_at_their_record_times(name, turtle_poses):
    nav = RosbagReader().read(REAL_ROS1 / name, resolve_profile(TURTLESIM), None).streams["nav"]
    assert len(nav) == 1344
    assert nav.equals(turtle_poses)  # LZ4 and BZ2 chunks hold the same poses
    # the first pose record: time 1396293888.056045055 s in its record header, no header
    # in turtlesim/Pose, so the record time is the time; payload 176cb140 176cb140 00000000
    assert nav["time_ns"].iloc[0] == 1_396_293_888_056_045_055
    x = float(np.frombuffer(bytes.fromhex("176cb140"), "<f4")[0])
    assert nav["x_m"].iloc[0] == nav["y_m"].iloc[0] == x
    assert nav["heading_deg"].iloc[0] == 90.0  # theta 0 rad (east, counter-clockwise)


def test_a_bag_with_no_message_is_one_error():
    with pytest.raises(IngestError, match=r"no-messages\.bag: the bag holds no message, on no "
                                          r"topic$"):
        RosbagReader().read(REAL_ROS1 / "no-messages.bag", resolve_profile(TURTLESIM), None)
